"""The headless scripts end to end: blender_scripts/bake_preset.py and bake_all.py run as separate processes (the
way CI, the Makefile and users run them), their files read back by independent readers, their refusals checked.
"""

from __future__ import annotations

import copy
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest

bpy = pytest.importorskip("bpy", reason="needs the bpy module (real Blender)")

from fixtures import readers, script_hooks, script_output  # noqa: E402

from canned_animations.blender import compat  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402

pytestmark = [pytest.mark.blender, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
BAKE_PRESET = REPO / "blender_scripts" / "bake_preset.py"
BAKE_ALL = REPO / "blender_scripts" / "bake_all.py"
VARIANTS = core_animation.VARIANTS
SUFFIXES = (".blend", ".fbx", ".glb", ".interpolating.csv", ".approximating.csv")
#: Blender's evaluation of the saved actions vs the CSV (F-curve keys are float32).
BLEND_TOL = 1e-5
#: FBX / glTF values (float32 files; FBX goes through Euler angles) vs the CSV.
FILE_TOL = 1e-4
TIME_TOL = 1e-5
#: Seconds one script run may take (a run is about a second; CI machines are slower).
RUN_TIMEOUT = 300
PROGRESS = re.compile(r"^\[(\d+)/(\d+)\] (\S+) (\S+) ([0-9.]+) s(: .*)?$")

HOP = {
    "format": "canned-animation",
    "version": 1,
    "name": "hop",
    "fps": 24,
    "avatar": {"shape": "cube"},
    "keys": [
        {"time": 0, "location": [0, 0, 0]},
        {"time": 0.5, "location": [1, 0, 1], "rotation": {"euler": [0, 0, 90]}},
        {"time": 1.0, "location": [2, 1, 0], "rotation": {"euler": [0, 45, 200]}, "scale": [1, 1, 2]},
        {"time": 1.5, "location": [3, 0, 0.5], "rotation": {"quaternion": [0, 1, 0, 0]}},
    ],
}
SPIN = {
    "format": "canned-animation",
    "version": 1,
    "name": "spin",
    "fps": 30,
    "loop": True,
    "avatar": {"shape": "sphere", "size": 0.5},
    "keys": [
        {"time": 0, "location": [0, 0, 0]},
        {"time": 1, "location": [0, 2, 0], "rotation": {"euler": [0, 0, 170]}},
        {"time": 2, "location": [2, 2, 1], "rotation": {"euler": [90, 0, 300]}},
        {"time": 3, "location": [0, 0, 0], "rotation": {"euler": [0, 0, 0]}},
    ],
}
PRESETS = {"hop": HOP, "spin": SPIN}


def write_preset(folder: Path, data: dict | str, name: str | None = None) -> Path:
    name = name or (data["name"] if isinstance(data, dict) else "preset")
    path = folder / f"{name}.json"
    path.write_text(data if isinstance(data, str) else json.dumps(data, indent=1), encoding="utf-8")
    return path


def run(script: Path, *args, python: list[str] | None = None) -> subprocess.CompletedProcess:
    cmd = (python or [sys.executable]) + [str(script), *map(str, args)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=RUN_TIMEOUT, cwd=REPO)


def snapshot(folder: Path) -> dict[str, tuple[bytes, int]]:
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in sorted(folder.iterdir())} if folder.exists() else {}


def message(proc: subprocess.CompletedProcess) -> str:
    return script_output.message(proc)


@pytest.fixture(scope="module")
def baked(tmp_path_factory):
    presets = tmp_path_factory.mktemp("presets")
    out = tmp_path_factory.mktemp("baked") / "out"  # not there yet: the script makes it
    files = [write_preset(presets, data) for data in PRESETS.values()]
    proc = run(BAKE_PRESET, *files, "--out-dir", out)
    assert proc.returncode == 0, proc.stderr[-3000:]
    csv = {name: {v: readers.read_samples_csv(out / f"{name}.{v}.csv") for v in VARIANTS} for name in PRESETS}
    return {"presets": presets, "files": files, "out": out, "proc": proc, "csv": csv}


# --------------------------------------------------------------------------------------------------------------------
# A good run


def test_every_file_is_written_with_progress_and_summary(baked):
    names = sorted(p.name for p in baked["out"].iterdir())
    assert names == sorted(f"{n}{s}" for n in PRESETS for s in SUFFIXES), "missing files or temporaries left"
    stages = [PROGRESS.match(line) for line in baked["proc"].stdout.splitlines()]
    seen = {(m[3], m[4]) for m in stages if m}
    assert seen == {(n, stage) for n in PRESETS for stage in ("reset", "bake", "blend", "fbx", "glb", "csv")}
    assert re.search(r"done: 2 preset\(s\), 10 file\(s\)", message(baked["proc"]))


def test_blend_files_evaluate_to_the_csv(baked):
    for name in PRESETS:
        bpy.ops.wm.open_mainfile(filepath=str(baked["out"] / f"{name}.blend"))
        obj = bpy.data.objects[f"{name}_avatar"]
        adt = obj.animation_data
        assert adt.action.name == f"{name}.interpolating"
        assert [t.mute for t in adt.nla_tracks if t.name == "canim.approximating"] == [True]
        for variant in VARIANTS:
            action = bpy.data.actions[f"{name}.{variant}"]
            assert action.use_fake_user and action.asset_data is not None
            assert action.preview is not None and action.preview.image_size[0] > 0
            adt.action = action
            csv = baked["csv"][name][variant]
            got = []
            for frame in csv["frame"].astype(int):
                bpy.context.scene.frame_set(int(frame))
                got.append([*obj.location, *obj.rotation_quaternion, *obj.scale])
            got = np.array(got)
            want = np.column_stack([csv["location"], csv["rotation"], csv["scale"]])
            err = np.abs(got - want).max(axis=0)
            assert err.max() < BLEND_TOL, f"{name}.{variant}: per-column errors {err}"


def test_fbx_files_read_by_assimp_match_the_csv(baked, tmp_path):
    if readers.assimp() is None:
        pytest.skip(f"assimp not found ({readers.INSTALL_HINT})")
    for name in PRESETS:
        doc, binary = readers.load_gltf(readers.assimp_to_gltf(baked["out"] / f"{name}.fbx", tmp_path / f"{name}.gltf"))
        readers.check_y_up_channels(
            readers.animations(doc, binary),
            baked["csv"][name],
            f"{name}.fbx",
            name=name,
            node=f"{name}_avatar",
            zero_start=True,
            tol=FILE_TOL,
            time_tol=TIME_TOL,
        )


@pytest.mark.parametrize("name", list(PRESETS))
def test_fbx_reimported_into_blender_has_both_takes_matching_the_csv(baked, name):
    """Blender's own FBX importer reads both takes; every frame of each matches the CSV (location, rotation, scale)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.fbx(filepath=str(baked["out"] / f"{name}.fbx"), bake_space_transform=True, anim_offset=0.0)
    avatar = f"{name}_avatar"
    assert [o.name for o in bpy.data.objects] == [avatar]
    assert sorted(a.name for a in bpy.data.actions) == sorted(f"{avatar}|{name}.{v}" for v in VARIANTS)
    obj = bpy.data.objects[avatar]
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = PRESETS[name]["fps"], 1.0  # the take's key times are at this rate
    for variant in VARIANTS:
        csv = baked["csv"][name][variant]
        action = bpy.data.actions[f"{avatar}|{name}.{variant}"]
        # 4.4+: the importer makes one slot per take; 4.5 names it "OBobject|take", which Blender does not pick itself
        (slot,) = compat.action_slots(action) or (None,)
        compat.assign_action(obj, action, slot=slot)
        got = {"location": [], "rotation": [], "scale": []}
        for frame in csv["frame"].astype(int):
            scene.frame_set(int(frame - csv["frame"][0]))  # an FBX take starts at time 0
            location, rotation, scale = obj.matrix_basis.decompose()
            got["location"].append(tuple(location))
            got["rotation"].append(tuple(rotation))
            got["scale"].append(tuple(scale))
        errors = {
            "location": float(np.abs(np.array(got["location"]) - csv["location"]).max()),
            "rotation": readers.quat_error(np.array(got["rotation"]), csv["rotation"]),
            "scale": float(np.abs(np.array(got["scale"]) - csv["scale"]).max()),
        }
        assert len(got["location"]) == len(csv["frame"]) > 1
        bad = {k: v for k, v in errors.items() if not v < FILE_TOL}
        assert not bad, f"{name}.fbx {variant}: errors over {FILE_TOL} on some frame: {bad}"


def test_glb_files_validate_and_match_the_csv(baked):
    have_validator = readers.gltf_validator_dir() is not None
    for name in PRESETS:
        path = baked["out"] / f"{name}.glb"
        doc, binary = readers.load_glb(path)
        readers.check_y_up_channels(
            readers.animations(doc, binary),
            baked["csv"][name],
            f"{name}.glb",
            name=name,
            node=f"{name}_avatar",
            zero_start=False,
            tol=FILE_TOL,
            time_tol=TIME_TOL,
        )
        assert [a["name"] for a in doc["animations"]] == [f"{name}.{v}" for v in VARIANTS], "interpolating first"
        for key, dots in readers.rotation_dots(readers.animations(doc, binary)).items():
            assert dots.min() >= 0.0, f"{name}.glb {key}: q -> -q after samples {np.flatnonzero(dots < 0).tolist()}"
        if have_validator:
            issues = readers.validate_gltf(path)["issues"]
            assert issues["numErrors"] == 0, issues["messages"][:10]
    if not have_validator:
        pytest.skip(f"channels match; gltf-validator not found ({readers.INSTALL_HINT})")


def test_exact_keys_evaluate_to_the_csv(tmp_path):
    preset = write_preset(tmp_path, HOP)
    out = tmp_path / "out"
    proc = run(
        BAKE_PRESET, preset, "--out-dir", out, "--key-mode", "exact", "--formats", "blend,csv", "--avatar", "sphere"
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert sorted(p.name for p in out.iterdir()) == ["hop.approximating.csv", "hop.blend", "hop.interpolating.csv"]
    bpy.ops.wm.open_mainfile(filepath=str(out / "hop.blend"))
    obj = bpy.data.objects["hop_avatar"]
    assert len(obj.data.vertices) > 8, "--avatar sphere was not applied"
    for variant in VARIANTS:
        csv = readers.read_samples_csv(out / f"hop.{variant}.csv")
        obj.animation_data.action = bpy.data.actions[f"hop.{variant}"]
        got = []
        for frame in csv["frame"].astype(int):
            bpy.context.scene.frame_set(int(frame))
            got.append(tuple(obj.location))
        assert np.abs(np.array(got) - csv["location"]).max() < BLEND_TOL, variant


# --------------------------------------------------------------------------------------------------------------------
# Refusals: exit 2, one message naming file, field and reason, nothing written


def _edit(change) -> dict:
    """HOP with ``change(preset)`` applied (a copy)."""
    data = copy.deepcopy(HOP)
    change(data)
    return data


def _set(path: str, value):
    """A change that sets ``preset[a][b]...`` for ``path`` ``"a.b..."`` (list indices as numbers)."""
    *parents, last = [int(p) if p.isdigit() else p for p in path.split(".")]

    def change(data):
        for part in parents:
            data = data[part]
        data[last] = value

    return change


def _loop_of_two(data):
    data["loop"] = True
    data["keys"] = [{"time": 0, "location": [0, 0, 0]}, {"time": 1, "location": [0, 0, 0]}]


class Bad(NamedTuple):
    """A refused run: the preset (a dict, or the file's text), extra CLI arguments, the field the message must name
    (after the file, as ``FILE: FIELD: reason``; for a CLI option just the option), and words of the reason."""

    preset: dict | str
    field: str
    words: tuple[str, ...] = ()
    extra: tuple[str, ...] = ()


TOP = "(top level)"
BAD_CASES = {
    # The file as a whole
    "empty file": Bad("", TOP, ("empty",)),
    "blank file": Bad("  \n", TOP, ("empty",)),
    "invalid json": Bad('{"format": "canned-animation", "version": 1,', TOP, ("invalid JSON", "line 1 column")),
    "not an object": Bad("[1, 2]", TOP, ("object",)),
    # NaN / Infinity (which Python's json writes) are refused at their field.
    "nan": Bad(json.dumps(_edit(_set("keys.1.location", [1, float("nan"), 0]))), "keys[1].location[1]", ("finite",)),
    "infinity": Bad(json.dumps(_edit(_set("keys.2.scale", [1, float("inf"), 1]))), "keys[2].scale[1]", ("finite",)),
    # Header fields
    "wrong version": Bad(_edit(_set("version", 4)), "version", ("unsupported version 4",)),
    "wrong format": Bad(_edit(_set("format", "animation")), "format", ("canned-animation",)),
    "bad name": Bad(_edit(_set("name", "../Hop Hop")), "name", ("[a-z0-9_]+",)),
    "unknown field": Bad(_edit(_set("colour", "red")), "colour", ("unknown field",)),
    "fps zero": Bad(_edit(_set("fps", 0)), "fps", ("out of range", "0 fps")),
    "fps negative": Bad(_edit(_set("fps", -24)), "fps", ("out of range", "-24 fps")),
    "fps not a number": Bad(_edit(_set("fps", "24")), "fps", ("number",)),
    "unknown avatar shape": Bad(_edit(_set("avatar.shape", "teapot")), "avatar.shape", ("teapot", "sphere, cube")),
    "unknown curve family": Bad(_edit(_set("position", {"interpolating": "spline9"})), "position.interpolating"),
    "unknown near family": Bad(_edit(_set("position", {"approximating": "nurbs"})), "position.approximating"),
    "unknown rotation mode": Bad(_edit(_set("rotation", {"interpolation": "lerp"})), "rotation.interpolation"),
    "unknown easing": Bad(_edit(_set("timing", {"easing": "wobbly"})), "timing.easing", ("wobbly",)),
    # Keys
    "no keys": Bad(_edit(_set("keys", [])), "keys", ("at least 2",)),
    "fewer than 2 keys": Bad(_edit(lambda d: d.__setitem__("keys", d["keys"][:1])), "keys", ("at least 2", "got 1")),
    "duplicate time": Bad(_edit(_set("keys.2.time", 0.5)), "keys[2].time", ("duplicates", "strictly increase")),
    "times not increasing": Bad(_edit(_set("keys.2.time", 0.25)), "keys[2].time", ("strictly increase",)),
    "negative time": Bad(_edit(_set("keys.0.time", -1)), "keys[0].time"),
    "time not a number": Bad(_edit(_set("keys.1.time", "soon")), "keys[1].time", ("must be a number",)),
    "time missing": Bad(_edit(lambda d: d["keys"][1].pop("time")), "keys[1].time", ("missing",)),
    "location too short": Bad(_edit(_set("keys.1.location", [1, 0])), "keys[1].location", ("3 numbers", "got 2")),
    "location too long": Bad(_edit(_set("keys.1.location", [1, 0, 0, 0])), "keys[1].location", ("3 numbers",)),
    "scale too short": Bad(_edit(_set("keys.2.scale", [1, 2])), "keys[2].scale", ("3 numbers",)),
    "euler too short": Bad(_edit(_set("keys.1.rotation.euler", [0, 90])), "keys[1].rotation.euler", ("3 numbers",)),
    "quaternion too short": Bad(
        _edit(_set("keys.3.rotation.quaternion", [0, 1, 0])), "keys[3].rotation.quaternion", ("4 numbers",)
    ),
    "zero quaternion": Bad(
        _edit(_set("keys.3.rotation.quaternion", [0, 0, 0, 0])), "keys[3].rotation.quaternion", ("zero quaternion",)
    ),
    "unknown euler order": Bad(_edit(_set("keys.1.rotation.order", "XXY")), "keys[1].rotation.order", ("XXY",)),
    "unknown key field": Bad(_edit(_set("keys.1.colour", "red")), "keys[1].colour", ("unknown field",)),
    # Loops: the last key is the seam
    "loop of 2 keys": Bad(_edit(_loop_of_two), "keys", ("loop",)),
    "loop not closed": Bad(_edit(_set("loop", True)), "keys[3].location", ("seam", "keys[0]")),
    # Command line
    "unknown option": Bad(HOP, "--bogus", extra=("--bogus",)),
    "unknown format": Bad(HOP, "--formats", ("obj",), extra=("--formats", "blend,obj")),
    "unknown avatar option": Bad(HOP, "--avatar", ("teapot",), extra=("--avatar", "teapot")),
    "unknown key mode": Bad(HOP, "--key-mode", ("fuzzy",), extra=("--key-mode", "fuzzy")),
}


@pytest.mark.parametrize("case", list(BAD_CASES))
def test_bad_input_exits_2_with_one_message_and_writes_nothing(tmp_path, case):
    bad = BAD_CASES[case]
    preset = write_preset(tmp_path, bad.preset, name="hop")
    good = write_preset(tmp_path, SPIN)  # a good preset first: it must not be baked either
    out = tmp_path / "out"
    proc = run(BAKE_PRESET, good, preset, "--out-dir", out, *bad.extra)
    assert proc.returncode == 2, proc.stderr[-3000:]
    msg = message(proc)
    assert msg.startswith("bake_preset.py: error: "), msg
    if bad.extra:  # a command-line problem names the option
        assert bad.field in msg, f"{bad.field!r} not in {msg!r}"
    else:  # a preset problem names the file, then the field: FILE: FIELD: reason
        assert f"{preset}: {bad.field}: " in msg, msg
    for word in bad.words:
        assert word in msg, f"{word!r} not in {msg!r}"
    assert "Traceback" not in proc.stderr
    assert not out.exists() or list(out.iterdir()) == []


def test_an_existing_output_without_force_exits_2_and_writes_nothing(tmp_path):
    preset = write_preset(tmp_path, HOP)
    good = write_preset(tmp_path, SPIN)
    out = tmp_path / "out"
    out.mkdir()
    target = out / "hop.interpolating.csv"
    target.write_text("mine")
    before = snapshot(out)
    proc = run(BAKE_PRESET, good, preset, "--out-dir", out)
    assert proc.returncode == 2, proc.stderr[-3000:]
    msg = message(proc)
    assert msg.startswith("bake_preset.py: error: ") and f"{target}: output: " in msg and "--force" in msg, msg
    assert "Traceback" not in proc.stderr
    assert snapshot(out) == before, "only the file that was there, untouched"


def test_an_out_dir_that_is_a_file_exits_2(tmp_path):
    preset = write_preset(tmp_path, HOP)
    out = tmp_path / "out"
    out.write_text("a file")
    proc = run(BAKE_PRESET, preset, "--out-dir", out)
    assert proc.returncode == 2, proc.stderr[-3000:]
    assert f"{out}: --out-dir: " in message(proc)
    assert out.read_text() == "a file"


def test_a_missing_preset_file_exits_2(tmp_path):
    out = tmp_path / "out"
    proc = run(BAKE_PRESET, tmp_path / "nope.json", "--out-dir", out)
    assert proc.returncode == 2
    assert "nope.json" in message(proc) and "cannot read" in message(proc)
    assert not out.exists()


def test_a_second_run_without_force_changes_nothing(baked):
    before = snapshot(baked["out"])
    proc = run(BAKE_PRESET, *baked["files"], "--out-dir", baked["out"])
    assert proc.returncode == 2
    assert "exists" in message(proc) and "--force" in message(proc) and str(baked["out"]) in message(proc)
    assert snapshot(baked["out"]) == before  # same names, same bytes, same modification times


def test_one_existing_target_blocks_the_whole_run(tmp_path):
    preset = write_preset(tmp_path, HOP)
    out = tmp_path / "out"
    out.mkdir()
    (out / "hop.glb").write_bytes(b"keep me")
    proc = run(BAKE_PRESET, preset, "--out-dir", out)
    assert proc.returncode == 2 and "hop.glb" in message(proc)
    assert snapshot(out) and [p.name for p in out.iterdir()] == ["hop.glb"]
    assert (out / "hop.glb").read_bytes() == b"keep me"
    proc = run(BAKE_PRESET, preset, "--out-dir", out, "--force", "--formats", "glb,csv")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert (out / "hop.glb").read_bytes()[:4] == b"glTF"
    assert sorted(p.name for p in out.iterdir()) == ["hop.approximating.csv", "hop.glb", "hop.interpolating.csv"]


def test_any_other_failure_exits_1(tmp_path, monkeypatch):
    """A failure that is not the input's fault (here a CSV writer that breaks mid-run) exits 1, leaves no file."""
    preset = write_preset(tmp_path, HOP)
    script_hooks.patch_child_python(
        tmp_path,
        monkeypatch,
        "import canned_animations.formats.samples_csv as m\n"
        "def write_csv(*args, **kwargs):\n"
        "    raise RuntimeError('disk controller on fire')\n"
        "m.write_csv = write_csv\n",
    )
    out = tmp_path / "out"
    proc = run(BAKE_PRESET, preset, "--out-dir", out, "--formats", "csv")
    assert proc.returncode == 1, proc.stderr[-3000:]
    line = message(proc)
    assert line.startswith("bake_preset.py: failed: RuntimeError: disk controller on fire (traceback in "), line
    assert "Traceback" not in proc.stderr and "Warning" not in proc.stderr
    log = Path(line.split("(traceback in ")[1].split(";")[0])
    assert out not in log.parents and "disk controller on fire" in log.read_text() and "Traceback" in log.read_text()
    assert not out.exists(), "the --out-dir this run made is left behind"
    debug = run(BAKE_PRESET, preset, "--out-dir", out, "--formats", "csv", "--debug")
    assert debug.returncode == 1 and "Traceback" in debug.stderr
    assert message(debug) == "bake_preset.py: failed: RuntimeError: disk controller on fire"


# --------------------------------------------------------------------------------------------------------------------
# bake_all.py


def test_bake_all_with_library(tmp_path):
    presets = tmp_path / "presets"
    presets.mkdir()
    for data in PRESETS.values():
        write_preset(presets, data)
    (presets / "schema.json").write_text('{"$schema": "not a preset"}')
    out = tmp_path / "out"
    proc = run(BAKE_ALL, "--presets-dir", presets, "--out-dir", out, "--library", "--formats", "blend,glb")
    assert proc.returncode == 0, proc.stderr[-3000:]
    expected = ["canned_animations.blend"] + [f"{n}{s}" for n in PRESETS for s in (".blend", ".glb")]
    assert sorted(p.name for p in out.iterdir()) == sorted(expected)
    bpy.ops.wm.open_mainfile(filepath=str(out / "canned_animations.blend"))
    assets = sorted(a.name for a in bpy.data.actions if a.asset_data is not None)
    assert assets == sorted(f"{n}.{v}" for n in PRESETS for v in VARIANTS)
    assert sorted(o.name for o in bpy.data.objects) == sorted(f"{n}_avatar" for n in PRESETS)
    # the library target is checked before anything is written, like every other
    before = snapshot(out)
    (out / "hop.glb").unlink()
    proc = run(BAKE_ALL, "--presets-dir", presets, "--out-dir", out, "--library", "--formats", "glb")
    assert proc.returncode == 2 and "spin.glb" in message(proc)
    assert not (out / "hop.glb").exists()
    del before["hop.glb"]
    assert snapshot(out) == before


def test_bake_all_refuses_an_invalid_preset_in_the_folder(tmp_path):
    presets = tmp_path / "presets"
    presets.mkdir()
    write_preset(presets, HOP)
    write_preset(presets, "[1, 2]", name="broken")
    out = tmp_path / "out"
    proc = run(BAKE_ALL, "--presets-dir", presets, "--out-dir", out)
    assert proc.returncode == 2 and "broken.json" in message(proc)
    assert not out.exists()


SHIPPED = sorted(p for p in (REPO / "presets").glob("*.json") if p.name != "schema.json")


@pytest.mark.skipif(not SHIPPED, reason="no shipped presets in presets/ yet")
def test_bake_all_shipped_presets_to_every_format(tmp_path):
    out = tmp_path / "out"
    proc = run(BAKE_ALL, "--out-dir", out, "--library")
    assert proc.returncode == 0, proc.stderr[-3000:]
    names = [json.loads(p.read_text())["name"] for p in SHIPPED]
    expected = {"canned_animations.blend"} | {f"{n}{s}" for n in names for s in SUFFIXES}
    assert {p.name for p in out.iterdir()} == expected
    for name in names:
        # every rotation channel sign-continuous (the exporter flips crawling_bug, figure_eight, tumbling_cube), the
        # through-the-keys clip first, and the channels still the CSV's
        doc, binary = readers.load_glb(out / f"{name}.glb")
        assert [a["name"] for a in doc["animations"]] == [f"{name}.{v}" for v in VARIANTS]
        anims = readers.animations(doc, binary)
        dots = readers.rotation_dots(anims)
        assert sorted(dots) == sorted((f"{name}.{v}", f"{name}_avatar") for v in VARIANTS)
        for key, d in dots.items():
            assert len(d) > 0 and d.min() >= 0.0, f"{name}.glb {key}: q -> -q after samples {np.flatnonzero(d < 0)}"
        csv = {v: readers.read_samples_csv(out / f"{name}.{v}.csv") for v in VARIANTS}
        readers.check_y_up_channels(
            anims,
            csv,
            f"{name}.glb",
            name=name,
            node=f"{name}_avatar",
            zero_start=False,
            tol=FILE_TOL,
            time_tol=TIME_TOL,
        )
    if readers.gltf_validator_dir() is not None:
        for name in names:
            issues = readers.validate_gltf(out / f"{name}.glb")["issues"]
            assert issues["numErrors"] == 0, (name, issues["messages"][:5])


def test_a_shell_glob_over_presets_skips_the_schema(tmp_path):
    """`bake_preset.py presets/*.json` matches presets/schema.json too: it is skipped with a note, not refused."""
    shutil.copyfile(REPO / "presets" / "schema.json", tmp_path / "schema.json")
    shutil.copyfile(REPO / "presets" / "pendulum.json", tmp_path / "pendulum.json")
    out = tmp_path / "out"
    result = run(BAKE_PRESET, *sorted(tmp_path.glob("*.json")), "--out-dir", out, "--formats", "csv")
    assert result.returncode == 0, result.stderr
    assert "skipping" in result.stdout and "JSON Schema" in result.stdout
    assert sorted(p.name for p in out.iterdir()) == ["pendulum.approximating.csv", "pendulum.interpolating.csv"]
    only_schema = run(BAKE_PRESET, tmp_path / "schema.json", "--out-dir", tmp_path / "none")
    assert only_schema.returncode == 2 and "no preset" in only_schema.stderr
