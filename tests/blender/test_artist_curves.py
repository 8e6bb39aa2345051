"""The artist's own curves, exactly (issue 22): an artist's action read by Keys from Action is the artist's motion at
the keys and between them, with Blender's own evaluation as the judge (``frame_set`` at quarter frames, the object's
``matrix_basis``); the exact bake writes it back as Blender's keys; the exact .glb plays it between the frames; and
every shipped preset baked in exact key mode, read back and baked again, is unchanged between the frames."""

from __future__ import annotations

import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from fixtures import readers  # noqa: E402

from canned_animations.blender import bake, compat, export, from_action  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.core import motion as core_motion  # noqa: E402
from canned_animations.core import rotations  # noqa: E402

pytestmark = pytest.mark.blender

#: The issue's figures: the artist's motion from the preset, at every quarter frame.
LOCATION_TOL = 1e-4  # metres
ANGLE_TOL = 0.01  # degrees
SCALE_TOL = 1e-4
#: Our own output read back and baked again (exact key mode), at every quarter frame.
ROUND_TRIP_LOCATION_TOL = 1e-5
#: The exact .glb's location / scale samplers against the core's motion at ten samples a frame.
GLB_TOL = 1e-5
FPS = 24
MODES = ("XYZ", "ZYX", "QUATERNION", "AXIS_ANGLE")
INTERPOLATIONS = ("BEZIER", "BEZIER", "BEZIER", "LINEAR", "CONSTANT", "SINE", "BACK", "ELASTIC", "BOUNCE", "EXPO")
HANDLE_TYPES = ("FREE", "ALIGNED", "VECTOR", "AUTO", "AUTO_CLAMPED")


def artist_object(scene, mode: str, seed: int):
    """An Empty keyed the way artists key: each channel on its own frames, then its keys' interpolations, handle
    types and weighted handles (FREE / ALIGNED of uneven length) edited, one channel linearly extrapolated and one
    with a Cycles modifier."""
    rng = np.random.default_rng(seed)
    obj = bpy.data.objects.new(f"Artist{seed}", None)
    scene.collection.objects.link(obj)
    obj.rotation_mode = mode
    path = from_action.rotation_path(obj)
    width = {"rotation_euler": 3, "rotation_quaternion": 4, "rotation_axis_angle": 4}[path]
    for prop, count, spread in (("location", 3, 2.0), (path, width, 1.5), ("scale", 3, 0.3)):
        for index in range(count):
            frames = np.sort(rng.choice(np.arange(1, 48), size=rng.integers(2, 6), replace=False)).astype(float)
            frames += rng.choice([0.0, 0.5, 0.25], size=len(frames))
            for frame in frames:
                base = 2.0 if prop == "scale" else 1.0 if prop == "rotation_quaternion" and index == 0 else 0.0
                getattr(obj, prop)[index] = base + spread * rng.normal()
                obj.keyframe_insert(prop, index=index, frame=frame)
    for number, fcurve in enumerate(compat.action_fcurves(obj.animation_data.action, obj)):
        edit_keys(fcurve, rng)
        if number == 1:
            fcurve.extrapolation = "LINEAR"
        if number == 4:
            fcurve.modifiers.new("CYCLES").mode_after = "REPEAT_OFFSET"
        fcurve.update()
    return obj


def edit_keys(fcurve, rng) -> None:
    for point in fcurve.keyframe_points:
        point.interpolation = str(rng.choice(INTERPOLATIONS))
        point.easing = str(rng.choice(["AUTO", "EASE_IN", "EASE_OUT", "EASE_IN_OUT"]))
        for side in ("left", "right"):
            kind = str(rng.choice(HANDLE_TYPES))
            setattr(point, f"handle_{side}_type", kind)
            if kind in ("FREE", "ALIGNED"):  # dragged: a weighted handle, not a third of the interval
                sign = -1.0 if side == "left" else 1.0
                x, y = point.co
                setattr(point, f"handle_{side}", (x + sign * rng.uniform(0.3, 4.0), y + rng.normal()))


def blender_poses(scene, obj, frames) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Blender's location, rotation (wxyz) and scale of ``obj`` at ``frames`` (sub-frames through the subframe)."""
    out = []
    for frame in frames:
        whole = math.floor(frame)
        scene.frame_set(whole, subframe=float(frame - whole))
        location, rotation, scale = obj.matrix_basis.decompose()
        out.append((*location, *rotation, *scale))
    out = np.array(out)
    return out[:, :3], out[:, 3:7], out[:, 7:]


def worst(got, want) -> dict[str, float]:
    (l1, r1, s1), (l2, r2, s2) = got, want
    angles = [math.degrees(rotations.angle_between(a, b)) for a, b in zip(r1, r2, strict=True)]
    return {"location": float(np.abs(l1 - l2).max()), "angle": max(angles), "scale": float(np.abs(s1 - s2).max())}


def quarter_frames(first: float, last: float) -> np.ndarray:
    return np.arange(first * 4, last * 4 + 1) / 4


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("mode", MODES)
def test_keys_from_action_is_the_artists_motion_between_the_keys(scene, mode, seed):
    obj = artist_object(scene, mode, seed)
    frames = quarter_frames(1, 50)
    want = blender_poses(scene, obj, frames)
    data = from_action.keys_from_action(obj, scene=scene)
    animation = core_animation.from_dict(data, source="artist")
    assert core_animation.dumps(core_animation.loads(core_animation.dumps(animation))) == core_animation.dumps(
        animation
    )
    samples = core_motion.compile(animation).sample(frames / FPS)["interpolating"]
    # frames 1 .. 50 reach past the keys: the curves go on there as Blender's do (extrapolation, Cycles)
    inside = np.ones(len(frames), dtype=bool)
    got = (samples.location, samples.rotation, samples.scale)
    errors = worst([g[inside] for g in got], [w[inside] for w in want])
    assert errors["location"] <= LOCATION_TOL and errors["angle"] <= ANGLE_TOL and errors["scale"] <= SCALE_TOL, errors

    result = bake.bake_animation(animation, obj=obj, key_mode="exact")  # the artist's keys written back
    assert not result.sampled_fallback
    baked = blender_poses(scene, obj, frames[inside])
    errors = worst(baked, [w[inside] for w in want])
    assert errors["location"] <= LOCATION_TOL and errors["angle"] <= ANGLE_TOL and errors["scale"] <= SCALE_TOL, errors


def test_the_exact_glb_plays_the_artists_curves_between_the_frames(scene, tmp_path):
    obj = artist_object(scene, "QUATERNION", 7)
    animation = from_action.animation_from_action(obj, scene=scene)
    motion = core_motion.compile(animation)
    result = bake.bake_animation(motion, key_mode="exact")  # on a new avatar
    path = export.export_glb(
        tmp_path / "artist.glb", [result.object], fps=FPS, motions={result.object.name: motion}, exact=True
    )
    samplers = export.glb_native_samplers([result.object], {result.object.name: motion})
    clip = animation.action_name("interpolating")
    assert (clip, result.object.name, "translation") in samplers and (clip, result.object.name, "scale") in samplers
    channels = readers.animations(*readers.load_glb(path))[clip]
    first, last = result.frame_range
    t = np.arange(first * 10, last * 10 + 1) / 10 / FPS
    want = motion.sample(t)["interpolating"]
    for gltf_path, field, to_y_up in (
        ("translation", "location", readers.y_up),
        ("scale", "scale", readers.y_up_scale),
    ):
        times, values, interpolation = channels[(result.object.name, gltf_path)]
        assert interpolation == "CUBICSPLINE"
        error = np.abs(readers.sample_channel(times, values, interpolation, t) - to_y_up(getattr(want, field))).max()
        assert error <= GLB_TOL, (gltf_path, error)


@pytest.mark.parametrize(
    "path", core_animation.preset_files(core_animation.shipped_presets_dir()), ids=lambda p: p.stem
)
def test_every_shipped_preset_baked_exact_and_read_back_is_unchanged_between_frames(path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    first_bake = bake.bake_animation(core_animation.load(path), scene=scene, key_mode="exact")
    first, last = first_bake.frame_range
    frames = quarter_frames(first, last)
    want = blender_poses(scene, first_bake.object, frames)
    read_back = from_action.animation_from_action(first_bake.object, scene=scene)
    assert read_back.curves is not None
    second = bake.bake_animation(read_back, scene=scene, key_mode="exact")  # a new avatar: the name differs
    assert second.object != first_bake.object and not second.sampled_fallback
    errors = worst(blender_poses(scene, second.object, frames), want)
    assert errors["location"] <= ROUND_TRIP_LOCATION_TOL and errors["angle"] <= ANGLE_TOL, errors
    assert errors["scale"] <= ROUND_TRIP_LOCATION_TOL, errors
