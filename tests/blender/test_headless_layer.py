"""bake_preset.py --apply-to FILE --objects ... --layer combine|replace [--start S] [--stagger S], run as users run it:
the saved .blend evaluated by Blender against each object's base pose (its own action alone, evaluated in the input
file) mixed with the clip by the NLA's math at every frame; the .glb read back holds that combined motion; the
refusals exit 2 and write nothing."""

from __future__ import annotations

import hashlib
import json
import re

import numpy as np
import pytest

bpy = pytest.importorskip("bpy", reason="needs the bpy module (real Blender)")

from fixtures import readers  # noqa: E402
from fixtures.layering import FPS, errors, evaluated, expected, keyed_object  # noqa: E402
from fixtures.script_output import message, run_bake_preset  # noqa: E402

from canned_animations.core import animation, motion, rotations  # noqa: E402
from canned_animations.core.animation import VARIANTS  # noqa: E402

pytestmark = [pytest.mark.blender, pytest.mark.slow]

TIMELINE = {
    "format": "canned-animation",
    "version": 3,
    "name": "hover_spin",
    "fps": FPS,
    "timeline": [{"generator": "hover"}, {"generator": "spin", "blend": "combine", "at": "<+0.5"}],
}
STAGGER = 0.25
#: The .glb (float32) against the NLA's math in float64, at the frames Blender evaluated.
GLB_LOCATION_TOL = 2e-5
#: Combine in quaternion mode: Blender's pow_qt_fl_normalized resolves a change's angle to 0.0396 deg (float32 acos).
GLB_ROTATION_TOL_DEG = 0.045


def digest(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _new_object(name, data=None):
    obj = bpy.data.objects.new(name, data)
    bpy.context.scene.collection.objects.link(obj)
    obj.rotation_mode = "QUATERNION"
    return obj


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """The preset, and a file with two keyed meshes (their own actions) and an unkeyed one; each mesh's base poses."""
    folder = tmp_path_factory.mktemp("layer_input")
    preset = folder / "hover_spin.json"
    preset.write_text(json.dumps(TIMELINE))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps = FPS
    mesh = bpy.data.meshes.new("tri")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    keyed_object(lambda name: _new_object("Crate", mesh), "QUATERNION")
    second = keyed_object(lambda name: _new_object("Crate.001", mesh), "QUATERNION")
    second.animation_data.action.name = "crate_001_own"
    _new_object("Bare", mesh)
    path = folder / "shot.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return {"preset": preset, "blend": path}


def base_poses(path, names, frames) -> dict:
    bpy.ops.wm.open_mainfile(filepath=str(path))
    scene = bpy.context.scene
    return {name: evaluated(scene, scene.objects[name], frames) for name in names}


@pytest.mark.parametrize(("blend", "start"), [("combine", None), ("replace", "0.3")])
def test_the_layered_file_and_glb_are_base_and_clip(inputs, tmp_path, blend, start):
    out = tmp_path / "out"
    before = digest(inputs["blend"])
    extra = ["--start", start] if start else []
    proc = run_bake_preset(
        inputs["preset"], "--apply-to", inputs["blend"], "--objects", "Crate", "Crate.001",
        "--layer", blend, "--stagger", STAGGER, *extra, "--out-dir", out,
    )  # fmt: skip
    assert proc.returncode == 0, message(proc)
    assert "layered" in message(proc)
    assert digest(inputs["blend"]) == before, "the input file changed"
    names = {p.name for p in out.iterdir()}
    assert names == {f"hover_spin{s}" for s in (".blend", ".glb", ".interpolating.fbx", ".approximating.fbx")}
    compiled = motion.compile(animation.load(inputs["preset"]))
    frames = np.arange(1, 80)
    base = base_poses(inputs["blend"], ["Crate", "Crate.001"], frames)
    first = 1.0 if start is None else float(start) * FPS
    starts = {"Crate": first, "Crate.001": first + STAGGER * FPS}
    bpy.ops.wm.open_mainfile(filepath=str(out / "hover_spin.blend"))
    scene = bpy.context.scene
    doc, binary = readers.load_glb(out / "hover_spin.glb")
    clips = readers.animations(doc, binary)
    assert list(clips) == ["hover_spin.interpolating", "hover_spin.approximating"]
    for name, start_frame in starts.items():
        obj = scene.objects[name]
        want = expected(compiled, obj, base[name], frames, blend=blend, start_frame=start_frame)
        found = errors(evaluated(scene, obj, frames), want)
        print(f"{bpy.app.version_string} --layer {blend} {name} .blend: {found}")
        assert found["location"] <= 1e-5 and found["rotation"] <= GLB_ROTATION_TOL_DEG and found["scale"] <= 1e-5
        assert obj.animation_data.nla_tracks["canim.base"].strips[0].action.name in ("keyed_own", "crate_001_own")
        assert obj.animation_data.nla_tracks["canim.layer.hover_spin.approximating"].mute
        # the .glb's interpolating clip: the same combined motion, sampled at the scene's frames
        channels = clips["hover_spin.interpolating"]
        times, translation, _ = channels[(name, "translation")]
        _, rotation, _ = channels[(name, "rotation")]
        glb_frames = np.rint(times * FPS).astype(int)
        rows = np.searchsorted(frames, glb_frames)
        keep = (rows < len(frames)) & (frames[np.minimum(rows, len(frames) - 1)] == glb_frames)
        assert keep.sum() >= 60
        location = readers.z_up(translation)[keep]
        quaternion = readers.z_up_quat(readers.xyzw_to_wxyz(rotation))[keep]
        glb = {
            "location": float(np.abs(location - want[0][rows[keep]]).max()),
            "rotation": float(np.degrees(rotations.angle_between(quaternion, want[1][rows[keep]])).max()),
        }
        print(f"{bpy.app.version_string} --layer {blend} {name} .glb: {glb}")
        assert glb["location"] <= GLB_LOCATION_TOL, glb
        assert glb["rotation"] <= GLB_ROTATION_TOL_DEG, glb
        moved = errors(evaluated(scene, obj, frames), base[name])
        assert moved["rotation"] > 10 or moved["location"] > 0.05  # the layer moved it: the comparison can fail


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--layer", "combine"], "--layer: only with --apply-to FILE.blend"),
        (["APPLY", "--objects", "Crate", "--layer", "combine", "--relative"], "--layer combine and --relative:"),
        (["APPLY", "--objects", "Crate", "--start", "1"], "--start: only with --layer combine|replace"),
        (["APPLY", "--objects", "Crate", "--layer", "add"], "argument --layer: invalid choice: 'add'"),
        (["APPLY", "--objects", "Crate", "--layer", "combine", "--start", "-2"], "must be a finite number of seconds"),
        (
            ["APPLY", "--objects", "Crate", "Bare", "--layer", "combine"],
            r"shot\.blend: Bare: has no action of its own: a layer goes over the object's animation",
        ),
        (["APPLY", "--objects", "Bare", "--layer", "replace"], r"shot\.blend: Bare: has no action of its own"),
    ],
)
def test_layer_refusals_write_nothing(inputs, tmp_path, args, words):
    out = tmp_path / "out"
    args = [{"APPLY": "--apply-to"}.get(a, a) for a in args]
    if "--apply-to" in args:
        args.insert(args.index("--apply-to") + 1, inputs["blend"])
    proc = run_bake_preset(inputs["preset"], *args, "--out-dir", out)
    assert proc.returncode == 2, message(proc)
    assert re.search(words, message(proc)), message(proc)
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.skipif(readers.assimp() is None, reason="needs assimp (its own FBX reader)")
def test_each_variants_fbx_and_glb_clip_is_base_and_that_variants_clip(inputs, tmp_path):
    """NAME.<variant>.fbx (assimp reading its one take back) and the .glb's clip of that variant: every mesh's pose at
    the scene's frames is its base pose combined with that variant of the clip (the approximating one too, which
    waits on its muted layer in the .blend)."""
    out = tmp_path / "out"
    proc = run_bake_preset(
        inputs["preset"], "--apply-to", inputs["blend"], "--objects", "Crate", "Crate.001",
        "--layer", "combine", "--stagger", STAGGER, "--out-dir", out,
    )  # fmt: skip
    assert proc.returncode == 0, message(proc)
    compiled = motion.compile(animation.load(inputs["preset"]))
    frames = np.arange(1, 80)
    base = base_poses(inputs["blend"], ["Crate", "Crate.001"], frames)
    bpy.ops.wm.open_mainfile(filepath=str(out / "hover_spin.blend"))
    scene = bpy.context.scene
    glb = readers.animations(*readers.load_glb(out / "hover_spin.glb"))
    worst = {}
    for variant in ("interpolating", "approximating"):
        fbx = out / f"hover_spin.{variant}.fbx"
        takes = readers.animations(*readers.load_gltf(readers.assimp_to_gltf(fbx, tmp_path / f"{variant}.gltf")))
        assert list(takes) == [f"hover_spin.{variant}"]
        (take,) = takes.values()
        for index, name in enumerate(("Crate", "Crate.001")):
            start_frame = 1.0 + index * STAGGER * FPS
            obj = scene.objects[name]
            want = expected(
                compiled, obj, base[name], frames, blend="combine", start_frame=start_frame, variant=variant
            )
            times = frames / FPS
            for label, channels in (("fbx", take), ("glb", glb[f"hover_spin.{variant}"])):
                location = readers.sample_channel(*channels[(name, "translation")], times)
                rtimes, rotation, rinterp = channels[(name, "rotation")]
                quaternion = readers.sample_channel(rtimes, readers.xyzw_to_wxyz(rotation), rinterp, times)
                scale = readers.sample_channel(*channels[(name, "scale")], times)
                found = {
                    "location": float(np.abs(location - readers.y_up(want[0])).max()),
                    "rotation": float(
                        np.degrees(
                            rotations.angle_between(rotations.normalize(quaternion), readers.y_up_quat(want[1]))
                        ).max()
                    ),
                    "scale": float(np.abs(scale - readers.y_up_scale(want[2])).max()),
                }
                worst[f"{label} {variant} {name}"] = found
    print(f"{bpy.app.version_string} --layer combine exports:", worst)
    for label, found in worst.items():
        assert found["location"] <= 1e-4 and found["scale"] <= 1e-4, (label, found)
        assert found["rotation"] <= GLB_ROTATION_TOL_DEG, (label, found)
    # the two variants' clips differ: the comparison tells them apart
    a, b = (readers.sample_channel(*glb[f"hover_spin.{v}"][("Crate", "translation")], frames / FPS) for v in VARIANTS)
    assert np.abs(a - b).max() > 1e-3
