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

import bake_preset  # noqa: E402
from fixtures import readers, script_output  # noqa: E402
from mathutils import Quaternion, Vector  # noqa: E402

from canned_animations.blender import compat  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.core import library as core_library  # noqa: E402
from canned_animations.core import motion as core_motion  # noqa: E402
from canned_animations.core import placement  # noqa: E402

pytestmark = [pytest.mark.blender, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
BAKE_PRESET = REPO / "blender_scripts" / "bake_preset.py"
PRESET = REPO / "presets" / "tumbling_cube.json"
RUN_TIMEOUT = 300
#: Blender's evaluation of the saved float32 keys vs the float64 closed form (metres, radians).
LOCATION_TOL = 2e-5
ANGLE_TOL = 5e-5
#: A .glb translation (float32, a few metres) against Blender's evaluation of the saved keys at the same frame.
GLB_TRANSLATION_TOL = 1e-5
#: An .fbx take's pose (through assimp) against the saved .blend's matrix_world at the same frame: metres (and
#: quaternion components, scale factors); FBX keys are float32, rotations float32 Euler degrees.
FBX_POSE_TOL = 1e-4
#: A take's key times on the scene's frames: seconds (FBX time is integer ticks, 1/46186158000 s).
FBX_TIME_TOL = 1e-6
VARIANTS = core_animation.VARIANTS


def run(*args) -> subprocess.CompletedProcess:
    cmd = [sys.executable, str(BAKE_PRESET), *map(str, args)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=RUN_TIMEOUT, cwd=REPO)


def last_line(proc: subprocess.CompletedProcess) -> str:
    return script_output.message(proc)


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
    suffixes = (".approximating.fbx", ".blend", ".glb", ".interpolating.fbx")
    assert sorted(p.name for p in applied["out"].iterdir()) == [f"tumbling_cube{s}" for s in suffixes]
    assert "done: tumbling_cube applied to 3 object(s), 4 file(s)" in last_line(applied["proc"])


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
    """The mesh's two clips, named as a single bake's, the translation sampled every frame from the saved .blend's
    keys: the first key where the Cube starts (its own location, relative mode), the last where the motion ends,
    moved by the Cube's frame."""
    doc, binary = readers.load_glb(applied["out"] / "tumbling_cube.glb")
    clips = readers.animations(doc, binary)
    assert list(clips) == ["tumbling_cube.interpolating", "tumbling_cube.approximating"]
    assert {node for clip in clips.values() for node, _ in clip} == {"Cube"}  # the empty and the rig are no meshes
    times, values, _ = clips["tumbling_cube.interpolating"][("Cube", "translation")]
    np.testing.assert_allclose(readers.z_up(values[:1])[0], (1, 2, 3), atol=1e-5)
    assert times[0] == pytest.approx(0.0) and len(times) > 30


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--objects", "Cube", "Nope"], r"no object 'Nope' in the scene Scene \(its objects: Cube, Rig, Target\.001\)"),
        (["--objects", "Rig"], "export meshes and none of --objects is one"),
        (["--objects", "Cube", "--formats", "blend,csv"], "--formats csv: --apply-to writes blend,fbx,glb only"),
        (["--objects", "Cube", "--stagger", "-1"], "must be a finite number of seconds"),
        (["--objects", "Cube", "Rig", "--stagger", "100000"], "--stagger 100000: 2 objects would start up to 100000 s"),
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


def test_an_existing_variant_fbx_needs_force(scene_file, tmp_path):
    """plan() knows the apply's per-variant .fbx names before Blender starts: an existing one is refused, untouched."""
    existing = tmp_path / "tumbling_cube.approximating.fbx"
    existing.write_bytes(b"mine")
    proc = run(PRESET, "--apply-to", scene_file, "--objects", "Cube", "--out-dir", tmp_path)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert f"{existing}: output: exists; pass --force" in last_line(proc), last_line(proc)
    assert sorted(p.name for p in tmp_path.iterdir()) == [existing.name] and existing.read_bytes() == b"mine"


def test_apply_options_need_apply_to(tmp_path):
    proc = run(PRESET, "--relative", "--stagger", "0.5", "--out-dir", tmp_path / "out")
    assert proc.returncode == 2 and "--relative --stagger: only with --apply-to" in last_line(proc)


# --------------------------------------------------------------------------------------------------------------------
# Several meshes: one .glb clip per variant for the whole group


@pytest.fixture(scope="module")
def group_file(tmp_path_factory) -> Path:
    """Three meshes in three rotation modes and an empty, none animated."""
    path = tmp_path_factory.mktemp("group") / "group.blend"
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    for name, mode, location in (("Crate", "XYZ", (0, 0, 0)), ("Crate.001", "QUATERNION", (2, 0, 0)),
                                 ("Ball", "AXIS_ANGLE", (0, 3, 1))):  # fmt: skip
        mesh = bpy.data.meshes.new(name)
        mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
        obj = bpy.data.objects.new(name, mesh)
        scene.collection.objects.link(obj)
        obj.rotation_mode = mode
        obj.location = location
    scene.collection.objects.link(bpy.data.objects.new("Marker", None))
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


GROUP_RUNS = {
    # two meshes (and the empty, which no export holds), relative, whole-frame stagger in name order: Ball, Crate
    "2 meshes": (["Crate", "Ball", "Marker"], ["--relative", "--stagger", "0.25"], {"Ball": 0.0, "Crate": 0.25}),
    # three meshes, absolute, by distance from Crate, random parts off the frame grid (offsets not checked)
    "3 meshes": (
        ["Crate", "Crate.001", "Ball"],
        ["--stagger", "0.1", "--stagger-order", "distance", "--random-offset", "0.05", "--seed", "2"],
        None,
    ),
}


@pytest.fixture(scope="module", params=list(GROUP_RUNS))
def group(request, group_file, tmp_path_factory):
    names, options, offsets = GROUP_RUNS[request.param]
    out = tmp_path_factory.mktemp("group_out") / "out"
    proc = run(PRESET, "--apply-to", group_file, "--objects", *names, *options, "--out-dir", out)
    assert proc.returncode == 0, proc.stderr[-3000:]
    meshes = [n for n in names if n != "Marker"]
    return {"out": out, "meshes": meshes, "offsets": offsets}


def variant_action(obj, variant: str):
    """The applied action of ``variant``: the active one (interpolating) or the muted NLA track's strip."""
    adt = obj.animation_data
    action = adt.action if variant == "interpolating" else adt.nla_tracks["canim.approximating"].strips[0].action
    assert action["canim_variant"] == variant
    return action


def test_the_glb_has_one_clip_per_variant_driving_every_mesh(group):
    """Exactly the two clips a single bake has, each with every mesh's translation, rotation and scale, each node on
    its own key times (its stagger), its translation at them Blender's evaluation of the saved .blend's keys."""
    doc, binary = readers.load_glb(group["out"] / "tumbling_cube.glb")
    clips = readers.animations(doc, binary)
    assert list(clips) == [f"tumbling_cube.{v}" for v in VARIANTS]
    if readers.gltf_validator_dir() is not None:
        issues = readers.validate_gltf(group["out"] / "tumbling_cube.glb")["issues"]
        assert issues["numErrors"] == 0, issues["messages"]
    bpy.ops.wm.open_mainfile(filepath=str(group["out"] / "tumbling_cube.blend"))
    render = bpy.context.scene.render
    fps = render.fps / render.fps_base
    for variant, clip in zip(VARIANTS, clips.values(), strict=True):
        assert sorted(clip) == sorted((n, p) for n in group["meshes"] for p in ("translation", "rotation", "scale"))
        for name in group["meshes"]:
            times, values, interpolation = clip[(name, "translation")]
            frames = times * fps
            assert interpolation == "LINEAR" and np.abs(frames - np.rint(frames)).max() < 1e-3
            curves = {f.array_index: f for f in compat.action_fcurves(variant_action(bpy.data.objects[name], variant))
                      if f.data_path == "location"}  # fmt: skip
            want = np.array([[curves[i].evaluate(f) for i in range(3)] for f in np.rint(frames)])
            got = readers.z_up(values)
            np.testing.assert_allclose(got, want, atol=GLB_TRANSLATION_TOL, err_msg=f"{variant} {name}")
        if group["offsets"] is not None:  # whole frames: each node's keys start its offset after the first one's
            starts = {name: clip[(name, "translation")][0][0] for name in group["offsets"]}
            first = min(starts.values())
            assert {n: t - first for n, t in starts.items()} == pytest.approx(group["offsets"], abs=1e-6)


def saved_poses(blend: Path, meshes: list[str], variant: str, frames) -> dict[str, dict[str, np.ndarray]]:
    """``{mesh: {"location", "rotation", "scale": (len(frames), k)}}``, Y up: the saved .blend as Blender plays it,
    ``variant`` made each mesh's playing one as the add-on's variant switch does (``bake.set_playing``), each frame
    set on the scene (``frame_set``) and the object's ``matrix_world`` read."""
    from canned_animations.blender import bake

    bpy.ops.wm.open_mainfile(filepath=str(blend))
    scene = bpy.context.scene
    objects = [bpy.data.objects[name] for name in meshes]
    for obj in objects:
        bake.set_playing(obj, variant)
    rows = {name: [] for name in meshes}
    for frame in frames:
        scene.frame_set(int(frame))
        for obj in objects:
            location, rotation, scale = obj.matrix_world.decompose()
            rows[obj.name].append((*location, *rotation, *scale))
    poses = {}
    for name, values in rows.items():
        values = np.array(values)
        poses[name] = {
            "location": readers.y_up(values[:, :3]),
            "rotation": readers.y_up_quat(values[:, 3:7]),
            "scale": readers.y_up_scale(values[:, 7:]),
        }
    return poses


def check_frames(ranges: dict[str, tuple[int, int]]) -> np.ndarray:
    """The frames a take is checked at: its ends, each object's first key, the frame after it and one inside, its
    last key and the frame after: for a staggered group, frames where one object has not started (or has ended) while
    another moves."""
    first = min(a for a, _ in ranges.values())
    last = max(b for _, b in ranges.values())
    picks = {first, last}
    for a, b in ranges.values():
        picks |= {a, a + 1, a + 3, (a + b) // 2, b, b + 1}
    return np.array(sorted(f for f in picks if first <= f <= last))


def fbx_take_errors(channels: dict, name: str, want: dict, times: np.ndarray) -> dict[str, float]:
    """The largest difference of ``name``'s pose in a take (assimp's channels) from ``want`` at ``times`` (s)."""
    got = {path: readers.sample_channel(*channels[(name, path)], times) for path in ("translation", "scale")}
    rtimes, rotation, rinterp = channels[(name, "rotation")]
    # the FBX's keys are on the frames checked, so a component lerp of the rotation there is the key itself
    got_rotation = readers.sample_channel(rtimes, readers.xyzw_to_wxyz(rotation), rinterp, times)
    return {
        "location": float(np.abs(got["translation"] - want["location"]).max()),
        "rotation": readers.quat_error(got_rotation, want["rotation"]),
        "scale": float(np.abs(got["scale"] - want["scale"]).max()),
    }


@pytest.mark.skipif(readers.assimp() is None, reason="needs assimp (its own FBX reader)")
@pytest.mark.parametrize("variant", VARIANTS)
def test_each_fbx_is_one_take_of_the_whole_group(group, variant, tmp_path):
    """What docs/apply.md tells a Unity user: NAME.<variant>.fbx holds one take, NAME.<variant>, in which every mesh
    moves as in the saved .blend, staggered: at the frames checked (one object not started yet, or ended, while
    another moves) each mesh's location, rotation and scale, read back with assimp, are the saved file's
    ``matrix_world`` (Y up), the key times the scene's frames / fps."""
    fbx = group["out"] / f"tumbling_cube.{variant}.fbx"
    doc, binary = readers.load_gltf(readers.assimp_to_gltf(fbx, tmp_path / "fbx.gltf"))
    takes = readers.animations(doc, binary)
    assert list(takes) == [f"tumbling_cube.{variant}"]
    (channels,) = takes.values()
    assert {node for node, _ in channels} == set(group["meshes"])
    bpy.ops.wm.open_mainfile(filepath=str(group["out"] / "tumbling_cube.blend"))
    render = bpy.context.scene.render
    fps = render.fps / render.fps_base
    ranges = {}
    for name in group["meshes"]:
        first, last = variant_action(bpy.data.objects[name], variant).frame_range
        ranges[name] = (math.floor(first), math.ceil(last))
    frames = check_frames(ranges)
    starts = [a for a, _ in ranges.values()]
    assert any(a > frames[0] + 1 for a in starts), "no frame where one object waits for its start"
    for name in group["meshes"]:
        times = channels[(name, "translation")][0]
        span = (min(starts) / fps, max(b for _, b in ranges.values()) / fps)
        assert (times[0], times[-1]) == pytest.approx(span, abs=FBX_TIME_TOL), name
        assert np.abs(times * fps - np.rint(times * fps)).max() < FBX_TIME_TOL * fps, name
    want = saved_poses(group["out"] / "tumbling_cube.blend", group["meshes"], variant, frames)
    errors = {name: fbx_take_errors(channels, name, want[name], frames / fps) for name in group["meshes"]}
    bad = {name: e for name, e in errors.items() if not max(e.values()) < FBX_POSE_TOL}
    assert not bad, f"{variant}: off the saved .blend by more than {FBX_POSE_TOL} at frames {frames.tolist()}: {bad}"


def test_export_fbx_take_puts_the_scene_back_and_refuses_bad_actions(group, tmp_path):
    """The scene's name and frame range (the take's, while exporting), each object's active action, slot and NLA
    switch are as before; an action the object does not hold, an object not exported, an animated object without an
    action and a take name another scene has are refused before anything is written."""
    from canned_animations.blender import export

    bpy.ops.wm.open_mainfile(filepath=str(group["out"] / "tumbling_cube.blend"))
    scene = bpy.context.scene
    objects = [bpy.data.objects[name] for name in group["meshes"]]
    approximating = {o.name: variant_action(o, "approximating") for o in objects}
    before = (scene.name, scene.frame_start, scene.frame_end, scene.frame_current)
    states = [(o.animation_data.action, compat.get_action_slot(o.animation_data), o.animation_data.use_nla)
              for o in objects]  # fmt: skip
    export.export_fbx_take(tmp_path / "a.fbx", objects, actions=approximating, take="take.a")
    assert (scene.name, scene.frame_start, scene.frame_end, scene.frame_current) == before
    after = [(o.animation_data.action, compat.get_action_slot(o.animation_data), o.animation_data.use_nla)
             for o in objects]  # fmt: skip
    assert after == states
    first, other = objects[0], objects[1]
    refused = {
        "neither plays nor holds": {**approximating, first.name: variant_action(other, "approximating")},
        "not exported: Nope": {**approximating, "Nope": approximating[first.name]},
        f"no action named for the animated objects {first.name}": {
            n: a for n, a in approximating.items() if n != first.name
        },
    }
    for message, actions in refused.items():
        with pytest.raises(ValueError, match=re.escape(message)):
            export.export_fbx_take(tmp_path / "b.fbx", objects, actions=actions, take="take.b")
    bpy.data.scenes.new("take.c")
    with pytest.raises(ValueError, match="another scene has that name"):
        export.export_fbx_take(tmp_path / "c.fbx", objects, actions=approximating, take="take.c")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.fbx"]
    assert scene.name == before[0]


def test_the_stagger_orders_are_the_placements():
    parser = bake_preset.build_parser()
    for order in placement.ORDERS:
        args = parser.parse_args([str(PRESET), "--apply-to", "x.blend", "--objects", "A", "--stagger-order", order])
        assert args.stagger_order == order
    with pytest.raises(bake_preset.BadInput, match="invalid choice: 'nope'"):
        parser.parse_args([str(PRESET), "--stagger-order", "nope"])


# --------------------------------------------------------------------------------------------------------------------
# --write-preset with --generate, files Blender cannot read


def test_a_generated_preset_is_written_with_the_apply(scene_file, tmp_path):
    """--generate ... --apply-to ... --write-preset PATH writes the generated preset too: the generator's own."""
    preset = tmp_path / "hover.json"
    proc = run(
        "--generate", "hover", "--param", "amplitude=0.4", "--apply-to", scene_file, "--objects", "Cube",
        "--formats", "blend", "--write-preset", preset, "--out-dir", tmp_path / "out",
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert (tmp_path / "out" / "hover.blend").is_file()
    want = core_library.get("hover").animation({"amplitude": 0.4}, source="test")
    assert core_animation.to_dict(core_animation.load(preset)) == core_animation.to_dict(want)


@pytest.mark.parametrize(
    ("where", "objects", "message"),
    [
        ("beside", ["Nope"], "no object 'Nope' in the scene"),  # found only once Blender has the file open
        ("input", ["Cube"], "--write-preset: is the input file"),
        ("output", ["Cube"], "--write-preset: is also an output of the bake"),
    ],
)
def test_a_refused_apply_writes_no_preset(scene_file, tmp_path, where, objects, message):
    source = tmp_path / "scene.blend"
    source.write_bytes(scene_file.read_bytes())
    before = digest(source)
    out = tmp_path / "out"
    out.mkdir()  # else --write-preset's missing folder is refused first
    preset = {"beside": tmp_path / "hover.json", "input": source, "output": out / "hover.blend"}[where]
    proc = run(
        "--generate", "hover", "--apply-to", source, "--objects", *objects, "--formats", "blend",
        "--write-preset", preset, "--out-dir", out, "--force",
    )  # fmt: skip
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert message in last_line(proc), last_line(proc)
    assert digest(source) == before
    assert not (tmp_path / "hover.json").exists() and not any(out.iterdir())


@pytest.mark.parametrize("kind", ["text", "truncated"])
def test_a_file_blender_cannot_read_is_refused(scene_file, tmp_path, kind):
    source = tmp_path / "x.blend"
    if kind == "text":
        source.write_text("not a blend file\n")
    else:  # the file's DNA block (its type catalogue) is at its end
        data = scene_file.read_bytes()
        source.write_bytes(data[: len(data) // 2])
    out = tmp_path / "out"
    proc = run(PRESET, "--apply-to", source, "--objects", "Cube", "--out-dir", out)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert f"{source}: --apply-to: cannot be read as a .blend file (" in last_line(proc), last_line(proc)
    assert "Traceback" not in proc.stderr
    assert not out.exists() or not any(out.iterdir())


def test_the_glb_of_a_parented_mesh_with_delta_transforms_is_what_blender_shows(tmp_path):
    """The apply's clips are written from its poses: a mesh under a turned, scaled parent (an empty, which the .glb
    does not hold: the mesh is a root node there) with delta location, rotation and scale gets, at every keyed
    frame, the TRS of Blender's own matrix_world there."""
    from canned_animations.blender import apply, export

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    parent = bpy.data.objects.new("Parent", None)
    scene.collection.objects.link(parent)
    parent.location, parent.rotation_euler, parent.scale = (1.0, -2.0, 0.5), (0.3, 0.0, 1.1), (2.0, 2.0, 2.0)
    mesh = bpy.data.meshes.new("tri")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    cube = bpy.data.objects.new("Cube", mesh)
    scene.collection.objects.link(cube)
    cube.parent = parent
    cube.rotation_mode = "ZXY"
    cube.delta_location, cube.delta_rotation_euler, cube.delta_scale = (0.5, 0.0, 0.25), (0.0, 0.4, 0.0), (1, 1, 3)
    result = apply.apply_motion(core_motion.compile(core_animation.load(PRESET)), [cube], relative=True, variant="both")
    path = export.export_glb(tmp_path / "parented.glb", [cube], clips=export.applied_clips(result, [cube], fps=24.0))
    doc, binary = readers.load_glb(path)
    clip = readers.animations(doc, binary)["tumbling_cube.interpolating"]
    times, translation, _ = clip[("Cube", "translation")]
    _, rotation, _ = clip[("Cube", "rotation")]
    _, scale, _ = clip[("Cube", "scale")]
    for row in range(0, len(times), 7):
        scene.frame_set(round(times[row] * 24.0))
        location, quaternion, size = cube.matrix_world.decompose()
        np.testing.assert_allclose(readers.z_up(translation[row : row + 1])[0], location, atol=GLB_TRANSLATION_TOL)
        np.testing.assert_allclose(readers.y_up_scale(scale[row : row + 1])[0], size, atol=GLB_TRANSLATION_TOL)
        got = readers.z_up_quat(np.roll(rotation[row : row + 1], 1, axis=1))[0]  # stored xyzw
        assert abs(abs(float(np.dot(got, quaternion))) - 1.0) < 1e-6, (row, got, quaternion)


def test_export_glb_takes_clips_or_motions_not_both(applied, tmp_path):
    from canned_animations.blender import export

    bpy.ops.wm.open_mainfile(filepath=str(applied["out"] / "tumbling_cube.blend"))
    cube = bpy.data.objects["Cube"]
    with pytest.raises(ValueError, match="clips or motions, not both"):
        export.export_glb(tmp_path / "x.glb", [cube], clips={}, motions={"Cube": object()})
    assert not any(tmp_path.iterdir())
