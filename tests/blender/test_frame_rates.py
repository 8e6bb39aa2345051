"""Every frame rate gives one clip: the same length and the same samples in the .blend, the .fbx, the .glb and the
CSV, at integer and fractional rates alike (issue 15, item 2).

Blender's scene rate is an integer ``render.fps`` over a float ``render.fps_base`` (12.5 fps is 12 / 0.96), and its
glTF exporter divides frames by ``fps * fps_base``: unfixed, a 12.5 fps clip played 8 % slow and a 0.5 fps one four
times too fast. Each rate is baked once (module-scoped) from a small preset, exported to every format and read back
by readers: Blender's own evaluation of the reopened .blend, assimp for the .fbx, the test readers and the Khronos
validator for the .glb, numpy for the CSV. All are compared with the core's ``sample()``. (The re-timing itself, on
hand-made files: tests/core/test_gltf_fixups.py.)
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

bpy = pytest.importorskip("bpy", reason="needs the bpy module (real Blender)")

from fixtures import readers  # noqa: E402

from canned_animations.blender import bake, compat, export  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.core import motion  # noqa: E402
from canned_animations.formats.samples_csv import write_csv  # noqa: E402

pytestmark = pytest.mark.blender

#: Fractional rates (bases 2, 0.96 and 1.001) and 24 fps, whose base is 1, as the control.
RATES = (0.5, 12.5, 23.976, 29.97, 59.94, 24.0)
#: Seconds (key times) and metres (locations): float32 files and Blender's float32 keys.
TOL = 1e-5
#: Rotation components: the FBX stores Euler angles.
ROT_TOL = 1e-4
NAME = "rate"
NODE = f"{NAME}_avatar"
VARIANTS = core_animation.VARIANTS


def _preset(fps: float) -> dict:
    """2.6 s, three keys off the frame grid at most rates (the clip's frames cover them), a turn and a stretch."""
    return {
        "format": "canned-animation",
        "version": 1,
        "name": NAME,
        "fps": fps,
        "avatar": {"shape": "cube", "size": 0.5},
        "keys": [
            {"time": 0.0, "location": [0.0, 0.0, 0.0]},
            {"time": 1.1, "location": [2.0, 1.0, 0.5], "rotation": {"euler": [0.0, 0.0, 90.0]}},
            {"time": 2.6, "location": [4.0, -1.0, 1.0], "rotation": {"euler": [30.0, 0.0, 200.0]}, "scale": [1, 2, 1]},
        ],
    }


@pytest.fixture(scope="module", params=RATES, ids=lambda f: f"{f:g}fps")
def baked(request, tmp_path_factory):
    """One bake per rate, exported to all four formats; the files read back where that needs no open scene."""
    fps = request.param
    out = tmp_path_factory.mktemp(f"rate{fps:g}")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    animation = core_animation.from_dict(_preset(fps), source=f"{fps:g} fps")
    result = bake.bake_animation(animation, scene=bpy.context.scene)
    render = bpy.context.scene.render
    paths = {
        "fbx": export.export_fbx(out / f"{NAME}.fbx", [result.object]),
        "glb": export.export_glb(out / f"{NAME}.glb", [result.object]),
        "blend": export.save_blend(out / f"{NAME}.blend"),
    }
    for variant in VARIANTS:
        paths[variant] = write_csv(result.samples[variant], out / f"{NAME}.{variant}.csv")
    return SimpleNamespace(
        fps=fps,
        out=out,
        paths=paths,
        scene_rate=(render.fps, render.fps_base),
        want=motion.sample(animation),  # the truth, sampled afresh
    )


def _check(label: str, times, locations, rotations, want) -> None:
    """Same number of samples, same times (so the same clip length) and the same poses as the core's samples."""
    assert len(times) == len(want.time), f"{label}: {len(times)} samples for {len(want.time)} frames"
    assert abs(times[-1] - want.time[-1]) < TOL, f"{label}: the clip lasts {times[-1]:.6f} s, not {want.time[-1]:.6f} s"
    time_err = float(np.abs(np.asarray(times) - want.time).max())
    loc_err = float(np.abs(np.asarray(locations) - want.location).max())
    rot_err = readers.quat_error(np.asarray(rotations), want.rotation)
    assert time_err < TOL, f"{label}: sample times off by {time_err:.3g} s"
    assert loc_err < TOL, f"{label}: locations off by {loc_err:.3g} m"
    assert rot_err < ROT_TOL, f"{label}: rotations off by {rot_err:.3g}"


def test_the_scene_plays_the_presets_rate(baked):
    fps, base = baked.scene_rate
    assert isinstance(fps, int) and fps >= 1
    assert abs(fps / base - baked.fps) <= 1e-6 * baked.fps, f"{fps} / {base} is not {baked.fps} fps"


def test_csv_is_the_core_samples(baked):
    for variant in VARIANTS:
        csv = readers.read_samples_csv(baked.paths[variant])
        want = baked.want[variant]
        np.testing.assert_array_equal(csv["frame"], want.frame)
        _check(f"csv {variant}", csv["time"], csv["location"], csv["rotation"], want)


def test_reopened_blend_plays_the_samples_at_its_rate(baked):
    bpy.ops.wm.open_mainfile(filepath=str(baked.paths["blend"]))
    scene = bpy.context.scene
    rate = scene.render.fps / scene.render.fps_base
    assert abs(rate - baked.fps) <= 1e-6 * baked.fps
    obj = bpy.data.objects[NODE]
    for variant in VARIANTS:
        want = baked.want[variant]
        action = bpy.data.actions[f"{NAME}.{variant}"]
        (slot,) = compat.action_slots(action) or (None,)  # 4.4+: the avatar's one slot; 4.2: no slots
        compat.assign_action(obj, action, slot=slot)
        frames = np.arange(round(action.frame_range[0]), round(action.frame_range[1]) + 1)
        locations, rotations = [], []
        for frame in frames:
            scene.frame_set(int(frame))
            locations.append(tuple(obj.location))
            rotations.append(tuple(obj.rotation_quaternion))
        _check(f"blend {variant}", frames / rate, locations, rotations, want)
    assert abs(scene.frame_end / rate - baked.want["interpolating"].time[-1]) < TOL


def test_fbx_read_by_assimp_has_the_samples(baked):
    if readers.assimp() is None:
        pytest.skip(f"assimp not found ({readers.INSTALL_HINT})")
    gltf = readers.assimp_to_gltf(baked.paths["fbx"], baked.out / "assimp" / f"{NAME}.gltf")
    anims = readers.animations(*readers.load_gltf(gltf))
    for variant in VARIANTS:
        want = baked.want[variant]
        assert want.time[0] == 0.0  # FBX takes start at 0; so does this preset, so the times compare as they are
        channels = anims[f"{NAME}.{variant}"]
        times, loc, _ = channels[(NODE, "translation")]
        rtimes, rot, _ = channels[(NODE, "rotation")]
        np.testing.assert_allclose(rtimes, times, atol=TOL)
        _check(f"fbx {variant}", times, readers.z_up(loc), readers.z_up_quat(readers.xyzw_to_wxyz(rot)), want)


def test_glb_has_the_samples_at_frame_over_fps(baked):
    doc, binary = readers.load_glb(baked.paths["glb"])
    anims = readers.animations(doc, binary)
    for variant in VARIANTS:
        want = baked.want[variant]
        channels = anims[f"{NAME}.{variant}"]
        times, loc, interp = channels[(NODE, "translation")]
        assert interp == "LINEAR"
        for path in ("rotation", "scale"):
            np.testing.assert_allclose(channels[(NODE, path)][0], times, atol=TOL)
        rot = readers.z_up_quat(readers.xyzw_to_wxyz(channels[(NODE, "rotation")][1]))
        _check(f"glb {variant}", times, readers.z_up(loc), rot, want)
    for acc in {s["input"] for a in doc["animations"] for s in a["samplers"]}:
        values = readers.accessor(doc, binary, acc)[:, 0]
        assert doc["accessors"][acc]["min"] == [values.min()] and doc["accessors"][acc]["max"] == [values.max()]


def test_glb_passes_the_khronos_validator(baked):
    if readers.gltf_validator_dir() is None:
        pytest.skip(f"gltf-validator (npm) or node not found ({readers.INSTALL_HINT})")
    issues = readers.validate_gltf(baked.paths["glb"])["issues"]
    assert (issues["numErrors"], issues["numWarnings"]) == (0, 0), issues["messages"][:10]
