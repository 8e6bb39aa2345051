"""bake_preset.py --apply-to: a preset's animation onto the objects of a .blend file, run as users run it (a separate
process), its .blend evaluated by Blender against the closed form, its refusals checked (exit 2, nothing written)."""

from __future__ import annotations

import hashlib
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

bpy = pytest.importorskip("bpy", reason="needs the bpy module (real Blender)")

from mathutils import Quaternion, Vector  # noqa: E402

from canned_animations.blender import compat  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.core import motion as core_motion  # noqa: E402

pytestmark = [pytest.mark.blender, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
BAKE_PRESET = REPO / "blender_scripts" / "bake_preset.py"
PRESET = REPO / "presets" / "tumbling_cube.json"
RUN_TIMEOUT = 300
#: Blender's evaluation of the saved float32 keys vs the float64 closed form (metres, radians).
LOCATION_TOL = 2e-5
ANGLE_TOL = 5e-5


def run(*args) -> subprocess.CompletedProcess:
    cmd = [sys.executable, str(BAKE_PRESET), *map(str, args)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=RUN_TIMEOUT, cwd=REPO)


def last_line(proc: subprocess.CompletedProcess) -> str:
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    return lines[-1] if lines else ""


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory) -> Path:
    """A user's file: a keyed mesh "Cube" (its own action), a ZXY empty "Target.001", an armature "Rig"."""
    path = tmp_path_factory.mktemp("input") / "scene.blend"
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    mesh = bpy.data.meshes.new("tri")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    cube = bpy.data.objects.new("Cube", mesh)
    scene.collection.objects.link(cube)
    cube.rotation_mode = "XYZ"
    cube.rotation_euler = (0.3, -0.2, 1.0)
    cube.location = (1, 2, 3)
    cube.keyframe_insert("location", frame=1)
    cube.animation_data.action.name = "cube_own"
    target = bpy.data.objects.new("Target.001", None)
    scene.collection.objects.link(target)
    target.rotation_mode = "ZXY"
    target.location = (-1, 0, 0.5)
    target.rotation_euler = (0.0, 0.5, -2.0)
    target.scale = (2, 2, 2)
    rig = bpy.data.objects.new("Rig", bpy.data.armatures.new("Rig"))
    scene.collection.objects.link(rig)
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


@pytest.fixture(scope="module")
def applied(scene_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("applied") / "out"
    before = digest(scene_file)
    proc = run(
        PRESET, "--apply-to", scene_file, "--objects", "Target.001", "Cube", "Rig", "--relative",
        "--stagger", "0.25", "--out-dir", out,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert digest(scene_file) == before, "the input file changed"
    return {"out": out, "proc": proc, "input": scene_file}


def test_writes_the_file_and_the_exports(applied):
    assert sorted(p.name for p in applied["out"].iterdir()) == [f"tumbling_cube{s}" for s in (".blend", ".fbx", ".glb")]
    assert "done: tumbling_cube applied to 3 object(s), 3 file(s)" in last_line(applied["proc"])


def test_the_saved_file_is_the_closed_form(applied, scene_file):
    """The saved objects evaluate to L + R·q0⁻¹(p(t) - p0), R·q0⁻¹·q(t), S·s(t)/s0, each starting 0.25 s after the
    one before it in name order (Cube, Rig, Target.001); the Cube's own action is kept."""
    bpy.ops.wm.open_mainfile(filepath=str(scene_file))
    bases = {o.name: (o.location.copy(), o.matrix_basis.to_quaternion(), o.scale.copy()) for o in bpy.data.objects}
    bpy.ops.wm.open_mainfile(filepath=str(applied["out"] / "tumbling_cube.blend"))
    motion = core_motion.compile(core_animation.load(PRESET))
    first = motion.sample(motion.key_times[:1])["interpolating"]
    p0, q0 = Vector(first.location[0]), Quaternion(first.rotation[0])
    fps = bpy.context.scene.render.fps / bpy.context.scene.render.fps_base
    for rank, name in enumerate(("Cube", "Rig", "Target.001")):
        obj = bpy.data.objects[name]
        assert obj.animation_data.action.name == f"tumbling_cube.{name.lower().replace('.', '_')}.interpolating"
        L, R, S = bases[name]
        for frame in (0, 10, 31, 55, 80):
            t = float(np.clip(frame / fps - 0.25 * rank, motion.key_times[0], motion.key_times[-1]))
            s = motion.sample([t])["interpolating"]
            carry = R @ q0.inverted()
            want_location = L + carry @ (Vector(s.location[0]) - p0)
            want_rotation = carry @ Quaternion(s.rotation[0])
            bpy.context.scene.frame_set(frame)
            location, rotation, _scale = obj.matrix_basis.decompose()
            assert (location - want_location).length < LOCATION_TOL, (name, frame)
            difference = rotation.rotation_difference(want_rotation).angle
            assert min(difference, 2 * math.pi - difference) < ANGLE_TOL, (name, frame)
    assert "cube_own" in bpy.data.actions and bpy.data.objects["Cube"]["canim_previous_action"] == "cube_own"
    rig = bpy.data.objects["Rig"]
    assert [t.name for t in rig.animation_data.nla_tracks] == ["canim.approximating"]
    paths = sorted({fc.data_path for fc in compat.action_fcurves(rig.animation_data.action, rig)})
    assert paths == ["location", "rotation_euler", "scale"]  # its own rotation mode (XYZ)


def test_the_glb_holds_the_meshs_clips(applied):
    """The mesh's two clips, the translation sampled every frame from the saved .blend's keys: the first key where
    the Cube starts (its own location, relative mode), the last where the motion ends, moved by the Cube's frame."""
    from fixtures import readers

    doc, binary = readers.load_glb(applied["out"] / "tumbling_cube.glb")
    clips = readers.animations(doc, binary)
    assert sorted(clips) == ["tumbling_cube.cube.approximating", "tumbling_cube.cube.interpolating"]
    times, values, _ = clips["tumbling_cube.cube.interpolating"][("Cube", "translation")]
    np.testing.assert_allclose(readers.z_up(values[:1])[0], (1, 2, 3), atol=1e-5)
    assert times[0] == pytest.approx(0.0) and len(times) > 30


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--objects", "Cube", "Nope"], r"no object 'Nope' in the scene Scene \(its objects: Cube, Rig, Target\.001\)"),
        (["--objects", "Rig"], "export meshes and none of --objects is one"),
        (["--objects", "Cube", "--formats", "blend,csv"], "--formats csv: --apply-to writes blend,fbx,glb only"),
        (["--objects", "Cube", "--stagger", "-1"], "must be a finite number of seconds"),
        (["--objects", "Cube", "Rig", "--stagger", "100000"], "Blender's frames end"),
        ([], "name the objects to animate with --objects"),
    ],
)
def test_refusals_write_nothing(scene_file, tmp_path, args, message):
    out = tmp_path / "out"
    proc = run(PRESET, "--apply-to", scene_file, "--out-dir", out, *args)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert re.search(message, last_line(proc)), last_line(proc)
    assert not out.exists() or not any(out.iterdir())


def test_a_generated_animation_applies(scene_file, tmp_path):
    """--generate makes the animation (core.library) that --apply-to puts on the objects."""
    proc = run(
        "--generate", "hover", "--param", "amplitude=0.4", "--apply-to", scene_file, "--objects", "Cube",
        "--formats", "blend", "--out-dir", tmp_path,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    bpy.ops.wm.open_mainfile(filepath=str(tmp_path / "hover.blend"))
    cube = bpy.data.objects["Cube"]
    assert cube.animation_data.action.name == "hover.cube.interpolating"
    heights = [k.co[1] for fc in compat.action_fcurves(cube.animation_data.action, cube) for k in fc.keyframe_points
               if fc.data_path == "location" and fc.array_index == 2]  # fmt: skip
    assert max(heights) - min(heights) == pytest.approx(0.8, abs=0.02)  # the bob: twice the amplitude


def test_refuses_to_write_over_its_input(scene_file, tmp_path):
    source = tmp_path / "tumbling_cube.blend"
    source.write_bytes(scene_file.read_bytes())
    before = digest(source)
    proc = run(PRESET, "--apply-to", source, "--objects", "Cube", "--out-dir", tmp_path, "--force")
    assert proc.returncode == 2 and "is the input file" in last_line(proc), proc.stderr[-2000:]
    assert digest(source) == before


def test_apply_options_need_apply_to(tmp_path):
    proc = run(PRESET, "--relative", "--stagger", "0.5", "--out-dir", tmp_path / "out")
    assert proc.returncode == 2 and "--relative --stagger: only with --apply-to" in last_line(proc)
