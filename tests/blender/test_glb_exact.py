"""The exact .glb (``export_glb(..., motions=..., exact=True)``, ``bake_preset.py --key-mode exact``): every shipped
preset baked in exact key mode and exported three times: sampled by Blender's exporter, sampled from the motion (the
clips written by ``export.glb_clips``, what bake_preset writes in sampled mode) and exact. The two sampled files hold
the same clips (to float32 rounding); every file passes the Khronos validator with no error and no warning; the
exact file's location and scale samplers, evaluated here by the glTF spec's formulas
(``readers.sample_channel``), give the core's curve at ten times the frame rate within 1e-5, where the sampled file
shows the chord error of its per-frame LINEAR keys; rotations stay sampled LINEAR, one key a frame, sign-continuous.

``FIGURES`` collects the numbers docs/engines.md quotes (run with ``-s`` to print them)."""

from __future__ import annotations

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from fixtures import readers  # noqa: E402

from canned_animations.blender import bake, export  # noqa: E402
from canned_animations.core import animation as anim  # noqa: E402
from canned_animations.core import motion as core_motion  # noqa: E402
from canned_animations.core.library import timelines  # noqa: E402

pytestmark = pytest.mark.blender

PRESETS = {path.stem: path for path in anim.preset_files(anim.shipped_presets_dir())}
BETWEEN_FRAMES = 10  # samples per frame the exact file is checked at
EXACT_TOL = 1e-5  # metres (location) and scale factor, between frames too
PATHS = {"translation": ("location", readers.y_up), "scale": ("scale", readers.y_up_scale)}
#: Channels that stay sampled (the core samples them: key_tour's approximating curve is re-timed by its easings) and
#: channels written as denser cubic pieces within gltf.exact.DENSE_TOLERANCE (easings that are no cubic); every
#: other location and scale channel of the shipped presets is exact.
SAMPLED = (
    {("key_tour", "approximating", "translation"), ("key_tour", "approximating", "scale")}
    | {
        # repeated cycles (offset, ping_pong) have no exact curves: the core samples them (a constant scale is 2 keys)
        (name, variant, "translation")
        for name in ("crawling_bug_offset", "ping_pong_platform")
        for variant in anim.VARIANTS
    }
    | {
        # a timeline's channels are all sampled (core.timeline.TimelineMotion.native_channels)
        (name, variant, path)
        for name in timelines.TIMELINES
        for variant in anim.VARIANTS
        for path in ("translation", "scale")
    }
)
DENSE = {("key_tour", "interpolating", "translation")}
#: name -> {"sampled bytes", "exact bytes", (variant, path) -> (exact error, sampled error, interpolation, keys)}
FIGURES: dict[str, dict] = {}


@pytest.fixture(scope="module")
def exports(tmp_path_factory):
    """Every preset baked in exact key mode, exported sampled and exact (with the samplers the exact file got)."""
    out = tmp_path_factory.mktemp("glb_exact")
    made = {}
    for name, path in PRESETS.items():
        bpy.ops.wm.read_factory_settings(use_empty=True)
        motion = core_motion.compile(anim.load(path))
        result = bake.bake_animation(motion, key_mode="exact")
        fps = motion.animation.fps
        motions = {result.object.name: motion}
        sampled = export.export_glb(out / f"{name}.sampled.glb", [result.object], fps=fps)
        from_motion = export.export_glb(out / f"{name}.from_motion.glb", [result.object], fps=fps, motions=motions)
        exact = export.export_glb(out / f"{name}.glb", [result.object], fps=fps, motions=motions, exact=True)
        samplers = export.glb_native_samplers([result.object], motions)
        made[name] = dict(motion=motion, node=result.object.name, samplers=samplers)
        made[name].update(sampled=sampled, from_motion=from_motion, exact=exact)
    return made


def _dense_times(motion) -> np.ndarray:
    frames, _ = core_motion.frames_of(motion.animation)
    fps = motion.animation.fps
    steps = np.arange(frames[0] * BETWEEN_FRAMES, frames[-1] * BETWEEN_FRAMES + 1)
    return steps / (fps * BETWEEN_FRAMES)


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_every_file_passes_the_validator(exports, name):
    if readers.gltf_validator_dir() is None:
        pytest.skip(f"gltf-validator not installed ({readers.INSTALL_HINT})")
    for kind in ("sampled", "from_motion", "exact"):
        issues = readers.validate_gltf(exports[name][kind])["issues"]
        assert (issues["numErrors"], issues["numWarnings"]) == (0, 0), f"{name} {kind}: {issues['messages'][:5]}"


#: The clips written from the motion against the exporter's samples of the bake: float32 rounding of the values
#: (metres, scale factors, quaternion components); the key times are the same float32 numbers.
SAME_CLIP_TOL = 2e-6


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_the_clips_written_from_the_motion_are_the_exporters_samples(exports, name):
    """Independent of our writer: Blender's exporter sampling the baked actions gives the same clips (names, order,
    channels, interpolation, times, values) as ``export.glb_clips`` writes from the motion."""
    exporter, ours = (readers.animations(*readers.load_glb(exports[name][kind])) for kind in ("sampled", "from_motion"))
    assert list(ours) == list(exporter)
    for clip, channels in exporter.items():
        assert sorted(ours[clip]) == sorted(channels), clip
        for key, (times, values, interpolation) in channels.items():
            our_times, our_values, our_interpolation = ours[clip][key]
            assert (our_interpolation, our_values.shape) == (interpolation, values.shape), (clip, key)
            assert np.array_equal(our_times, times), (clip, key)
            assert np.abs(our_values - values).max() <= SAME_CLIP_TOL * (1 + np.abs(values).max()), (clip, key)


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_exact_channels_are_the_core_curve_between_frames(exports, name):
    made = exports[name]
    motion, node = made["motion"], made["node"]
    t = _dense_times(motion)
    want = motion.sample(t)
    files = {kind: readers.animations(*readers.load_glb(made[kind])) for kind in ("sampled", "exact")}
    frames = len(core_motion.frames_of(motion.animation)[0])
    figures = FIGURES.setdefault(name, {})
    figures["sampled bytes"] = made["sampled"].stat().st_size
    figures["from motion bytes"] = made["from_motion"].stat().st_size
    figures["exact bytes"] = made["exact"].stat().st_size
    for variant in anim.VARIANTS:
        clip = motion.animation.action_name(variant)
        for path, (field, to_y_up) in PATHS.items():
            expected = to_y_up(getattr(want[variant], field))
            errors = {}
            for kind, anims in files.items():
                times, values, interpolation = anims[clip][(node, path)]
                errors[kind] = float(np.abs(readers.sample_channel(times, values, interpolation, t) - expected).max())
            label = f"{name} {variant} {path}"
            s_times, _, s_interp = files["sampled"][clip][(node, path)]
            assert s_interp == "LINEAR" and len(s_times) == frames, f"{label}: the sampled file, one key a frame"
            e_times, _, e_interp = files["exact"][clip][(node, path)]
            written = (clip, node, path) in made["samplers"]
            assert written == ((name, variant, path) not in SAMPLED), f"{label}: written from the motion: {written}"
            if written:
                sampler = made["samplers"][(clip, node, path)]
                assert sampler.exact == ((name, variant, path) not in DENSE), f"{label}: exact {sampler.exact}"
                assert (e_interp, len(e_times)) == (sampler.interpolation, len(sampler)), label
                assert errors["exact"] < EXACT_TOL, f"{label}: {errors['exact']:.3g} off the core between frames"
                if errors["sampled"] > 1e-4:  # a moving channel: the per-frame chords cut its curve
                    assert errors["exact"] < errors["sampled"] / 10, f"{label}: {errors}"
            else:
                assert (e_interp, len(e_times)) == ("LINEAR", frames), f"{label}: sampled in the exact file too"
            figures[(variant, path)] = (errors["exact"], errors["sampled"], e_interp, len(e_times))


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_rotations_stay_sampled_linear_and_sign_continuous(exports, name):
    made = exports[name]
    motion, node = made["motion"], made["node"]
    frames, times = core_motion.frames_of(motion.animation)
    want = motion.sample_frames()
    exact = readers.animations(*readers.load_glb(made["exact"]))
    sampled = readers.animations(*readers.load_glb(made["from_motion"]))
    for variant in anim.VARIANTS:
        clip = motion.animation.action_name(variant)
        r_times, rotation, interpolation = exact[clip][(node, "rotation")]
        assert interpolation == "LINEAR" and len(r_times) == len(frames)
        np.testing.assert_allclose(r_times, times, atol=1e-6)
        got = readers.xyzw_to_wxyz(rotation)
        assert readers.quat_error(got, readers.y_up_quat(want[variant].rotation)) < 1e-5
        np.testing.assert_array_equal(rotation, sampled[clip][(node, "rotation")][1])  # as in the sampled file
    assert all(d.min() >= 0 for d in readers.rotation_dots(exact).values())
    assert [a for a in exact] == [motion.animation.action_name(v) for v in anim.VARIANTS]  # interpolating first


def test_the_exact_file_is_checked_against_the_bake(tmp_path):
    """A motion that is not the one baked on the object (an edited preset) is refused before anything is written."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    animation = anim.load(PRESETS["figure_eight"])
    result = bake.bake_animation(animation, key_mode="exact")
    data = anim.to_dict(animation)
    data["keys"][1]["location"] = [v + 0.25 for v in data["keys"][1]["location"]]
    other = core_motion.compile(anim.from_dict(data, source="edited"))
    for exact in (True, False):
        with pytest.raises(ValueError, match="off the motion to export"):
            export.export_glb(tmp_path / "x.glb", [result.object], motions={result.object.name: other}, exact=exact)
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ValueError, match="not exported"):
        export.export_glb(tmp_path / "x.glb", [result.object], motions={"someone else": other})


def test_print_figures():
    """The per-preset figures docs/engines.md quotes (``pytest -s``); runs after the checks above in file order."""
    for name, figures in sorted(FIGURES.items()):
        sizes = f"{figures['sampled bytes']} B sampled by Blender, {figures['from motion bytes']} B from the motion"
        rows = [f"{name}: {sizes}, {figures['exact bytes']} B exact"]
        for key, value in figures.items():
            if isinstance(key, tuple):
                exact, sampled, interpolation, keys = value
                rows.append(f"  {key[0]} {key[1]}: {interpolation} {keys} keys, {exact:.2g} exact vs {sampled:.2g}")
        print("\n".join(rows))


def test_clips_from_a_motion_need_a_quaternion_avatar(tmp_path):
    """An artist's Euler object keeps its mode in a bake (rotation_euler keys): the clips written from the motion
    would not be checked against its keys, so such an object is refused; without motions Blender's exporter samples
    it."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    obj = bpy.data.objects.new("euler_cube", bpy.data.meshes.new("euler_cube"))
    bpy.context.scene.collection.objects.link(obj)
    obj.rotation_mode = "ZXY"
    motion = core_motion.compile(anim.load(PRESETS["tumbling_cube"]))
    bake.bake_animation(motion, obj=obj)
    with pytest.raises(ValueError, match="need a quaternion avatar"):
        export.export_glb(tmp_path / "x.glb", [obj], motions={obj.name: motion})
    assert list(tmp_path.iterdir()) == []
    assert export.export_glb(tmp_path / "y.glb", [obj]).exists()
