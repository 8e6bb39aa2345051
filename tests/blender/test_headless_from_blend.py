"""bake_preset.py --from-blend FILE.blend --objects NAME run as a separate process: the preset it writes
(--write-preset) and the files it bakes (--out-dir) pass through the artist's keys as Blender evaluates them in the
artist's own file; the file is only read; bad input exits 2 naming the file and object, with nothing written."""

from __future__ import annotations

import hashlib
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

bpy = pytest.importorskip("bpy", reason="needs the bpy module (real Blender)")

from fixtures import readers, script_output  # noqa: E402

from canned_animations.blender import from_action  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402

pytestmark = [pytest.mark.blender, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
BAKE_PRESET = REPO / "blender_scripts" / "bake_preset.py"
RUN_TIMEOUT = 300
EXIT_BAD_INPUT = 2
#: Blender's pose from our float32 keys vs from the artist's (matrix entries); CSV values vs that pose.
POSE_TOL = 1e-5
FRAME_TOL = 1e-9
FPS = 24
KEY_FRAMES = {"Hopper": [1, 5, 10, 15, 20], "Spinner": [1, 8, 12.5, 30]}


def run(*args) -> subprocess.CompletedProcess:
    cmd = [sys.executable, str(BAKE_PRESET), *map(str, args)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=RUN_TIMEOUT, cwd=REPO)


def last_line(proc: subprocess.CompletedProcess) -> str:
    return script_output.message(proc)


def keyframes(obj, path: str, frames: dict) -> None:
    for frame, value in frames.items():
        setattr(obj, path, value)
        obj.keyframe_insert(path, frame=frame)


def add_object(name: str, mode: str = "XYZ"):
    obj = bpy.data.objects.new(name, None)
    bpy.context.scene.collection.objects.link(obj)
    obj.rotation_mode = mode
    return obj


def poses(obj, frames) -> np.ndarray:
    scene = bpy.context.scene
    out = []
    for frame in frames:
        whole = math.floor(frame)
        scene.frame_set(whole, subframe=float(frame - whole))
        out.append(np.array(obj.matrix_basis))
    return np.array(out)


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def artist(tmp_path_factory):
    """An artist's file: Hopper (ZXY Euler; location, rotation and scale keyed on different frames), Spinner
    (quaternion, a key at frame 12.5), Flat (keys on one frame only), Static (no action); with each animated
    object's pose at its key frames as Blender evaluates it there."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    hopper = add_object("Hopper", "ZXY")
    keyframes(hopper, "location", {1: (0, 0, 0), 10: (2, 1, -1), 20: (1, 3, 2)})
    keyframes(hopper, "rotation_euler", {1: (0, 0, 0), 15: (0.5, 1.0, 4.4)})
    keyframes(hopper, "scale", {5: (1, 1, 1), 20: (2, 0.5, 1.5)})
    spinner = add_object("Spinner", "QUATERNION")
    keyframes(spinner, "rotation_quaternion", {1: (1, 0, 0, 0), 12.5: (0.5, 0.5, 0.5, -0.5), 30: (0, 0, 1, 0)})
    keyframes(spinner, "location", {8: (0, 1, 0), 30: (3, 1, 0)})
    keyframes(add_object("Flat"), "location", {4: (1, 2, 3)})
    add_object("Static")
    folder = tmp_path_factory.mktemp("artist")
    path = folder / "scene.blend"
    expected = {name: poses(bpy.data.objects[name], frames) for name, frames in KEY_FRAMES.items()}
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return {"path": path, "expected": expected, "digest": digest(path)}


def test_write_preset_is_the_objects_keys_and_the_file_is_only_read(artist, tmp_path):
    preset = tmp_path / "hop.json"
    proc = run("--from-blend", artist["path"], "--objects", "Hopper", "--write-preset", preset)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert f"done: 1 preset written to {preset}" in last_line(proc)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hop.json"]  # no temporaries, no outputs
    assert digest(artist["path"]) == artist["digest"]
    written = core_animation.load(preset)
    np.testing.assert_allclose(written.times * FPS, KEY_FRAMES["Hopper"], rtol=0, atol=FRAME_TOL)
    bpy.ops.wm.open_mainfile(filepath=str(artist["path"]))
    here = from_action.animation_from_action(bpy.data.objects["Hopper"])
    assert core_animation.to_dict(written) == core_animation.to_dict(here)
    assert written.name == "hopper" and written.rotation_mode == "euler" and written.euler_order == "ZXY"


def test_straight_to_outputs_through_the_artists_keys(artist, tmp_path):
    out, preset = tmp_path / "out", tmp_path / "spin.json"
    proc = run(
        *("--from-blend", artist["path"], "--objects", "Spinner", "--out-dir", out, "--formats", "blend,csv"),
        *("--write-preset", preset),
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert sorted(p.name for p in out.iterdir()) == [
        "spinner.approximating.csv",
        "spinner.blend",
        "spinner.interpolating.csv",
    ]
    assert core_animation.load(preset).name == "spinner"
    assert digest(artist["path"]) == artist["digest"]
    frames = KEY_FRAMES["Spinner"]
    bpy.ops.wm.open_mainfile(filepath=str(out / "spinner.blend"))
    avatar = bpy.data.objects["spinner_avatar"]
    assert avatar.animation_data.action.name == "spinner.interpolating"
    whole = [i for i, f in enumerate(frames) if float(f).is_integer()]  # sampled keys: one per whole frame
    np.testing.assert_allclose(poses(avatar, frames)[whole], artist["expected"]["Spinner"][whole], atol=POSE_TOL)
    csv = readers.read_samples_csv(out / "spinner.interpolating.csv")
    rows = np.searchsorted(csv["frame"], [frames[i] for i in whole])
    np.testing.assert_allclose(csv["location"][rows], artist["expected"]["Spinner"][whole, :3, 3], atol=POSE_TOL)


def test_exact_keys_pass_through_a_fractional_frame(artist, tmp_path):
    out = tmp_path / "out"
    proc = run(
        *("--from-blend", artist["path"], "--objects", "Spinner", "--out-dir", out, "--formats", "blend"),
        *("--key-mode", "exact"),
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    bpy.ops.wm.open_mainfile(filepath=str(out / "spinner.blend"))
    avatar = bpy.data.objects["spinner_avatar"]
    # location is exact between frames (Bezier keys at the key times); the rotation is sampled per frame
    got = poses(avatar, KEY_FRAMES["Spinner"])[:, :3, 3]
    np.testing.assert_allclose(got, artist["expected"]["Spinner"][:, :3, 3], rtol=0, atol=POSE_TOL)


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["--objects", "Nope"],
            "{blend}: --objects: no object 'Nope' in the file (its objects: Flat, Hopper, Spinner, Static)",
        ),
        (
            ["--objects", "Static"],
            "{blend}: --objects: Static has no action (objects with an action: Flat, Hopper, Spinner)",
        ),
        (["--objects", "Flat"], "{blend}: Flat: Flat's action FlatAction: every key is at frame 4"),
        (["--objects", "Hopper", "Spinner"], "{blend}: --from-blend: give exactly one object with --objects NAME"),
        ([], "{blend}: --from-blend: give exactly one object with --objects NAME (got: none)"),
    ],
)
def test_refusals_name_the_file_and_the_object(artist, tmp_path, args, message):
    out = tmp_path / "out"
    proc = run("--from-blend", artist["path"], *args, "--out-dir", out)
    assert proc.returncode == EXIT_BAD_INPUT, proc.stderr[-3000:]
    assert message.format(blend=artist["path"]) in last_line(proc)
    assert not out.exists()
    assert digest(artist["path"]) == artist["digest"]


def test_refusals_of_the_file_and_the_targets(artist, tmp_path):
    out = tmp_path / "out"
    missing = tmp_path / "missing.blend"
    proc = run("--from-blend", missing, "--objects", "Hopper", "--out-dir", out)
    assert proc.returncode == EXIT_BAD_INPUT and f"{missing}: --from-blend: no such file" in last_line(proc)
    text = tmp_path / "notes.blend"
    text.write_text("not a blend file")
    proc = run("--from-blend", text, "--objects", "Hopper", "--out-dir", out)
    assert proc.returncode == EXIT_BAD_INPUT
    assert f"{text}: --from-blend: cannot be read as a .blend file" in last_line(proc)
    assert not out.exists()

    preset = tmp_path / "taken.json"
    preset.write_text("{}")
    proc = run("--from-blend", artist["path"], "--objects", "Hopper", "--write-preset", preset)
    assert proc.returncode == EXIT_BAD_INPUT and f"{preset}: --write-preset: exists; pass --force" in last_line(proc)
    assert preset.read_text() == "{}"
    proc = run(REPO / "presets" / "pendulum.json", "--write-preset", tmp_path / "p.json", "--out-dir", out)
    assert proc.returncode == EXIT_BAD_INPUT and "--write-preset: writes the preset --from-blend makes" in last_line(
        proc
    )
    proc = run("--from-blend", artist["path"], "--objects", "Hopper")
    assert proc.returncode == EXIT_BAD_INPUT and "--out-dir: required (or --write-preset PATH" in last_line(proc)

    # an output named like the artist's file (hopper.blend next to it) is refused, --force or not
    source = tmp_path / "hopper.blend"
    source.write_bytes(artist["path"].read_bytes())
    proc = run("--from-blend", source, "--objects", "Hopper", "--out-dir", tmp_path, "--formats", "blend", "--force")
    assert proc.returncode == EXIT_BAD_INPUT, proc.stderr[-3000:]
    assert f"{source}: output: is the input file of --from-blend, only ever read" in last_line(proc)
    assert digest(source) == artist["digest"]
