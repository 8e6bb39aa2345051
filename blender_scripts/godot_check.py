"""What a Godot 4 game receives: load each preset's .glb and .fbx in a real Godot and compare with the CSV samples.

    python blender_scripts/godot_check.py [PRESET.json ...] [--out-dir out/godot] [--formats glb,fbx] [--bake]
                                          [--oversample N] [--key-mode sampled|exact]

Run from anywhere; the repository is bound at /project inside the real-blender chroot, so --out-dir must be inside
it. The exports must exist (make them with bake_preset.py --formats glb,fbx,csv, or pass --bake to do that first).
For every preset and format it runs blender_scripts/godot_check.gd in Godot (``real-blender exec godot --headless``),
which plays every animation and seeks (with update) to every frame time, reading back the avatar's global transform:
what a game renders. The JSON it writes goes to OUT_DIR/godot/NAME.FORMAT.json.

The CSV (Blender's Z-up frame, quaternion wxyz) is converted to glTF / Godot Y-up: position (x, y, z) -> (x, z, -y),
quaternion (w, x, y, z) -> (w, x, z, -y) (Godot stores xyzw), scale (sx, sy, sz) -> (sx, sz, sy). FBX takes start at
time 0 (Blender's FBX exporter shifts each take), so FBX samples are compared at CSV time - first CSV time.

Printed per preset / format / animation: the animation's name and length in Godot, its loop mode as imported (Godot
loops a clip whose name begins or ends with "loop" or "cycle"; a note where that does not fit the preset's loop mode,
not a failure), the max position error (m), max rotation error (degrees, q and -q alike), max scale error; per
file, whether the avatar stands upright at unit scale (no rotation or scale on the nodes above it, rest pose = first
CSV sample, so no -90 degree X root rotation and no 100x; mesh box = the preset's avatar size). Exit 0 when every
error is within 1e-4 m / 0.01 degrees / 1e-4 and every name, length and rest check passes, 1 otherwise, 2 on bad
arguments. A developer check (needs the chroot), not CI.

Between frames (``--oversample N``, e.g. 10): Godot imports with ``generate_scene(state, bake_fps)`` at N x the
preset's fps (Godot re-samples every track at bake_fps on import and plays linear between those keys, so at the
default it would replace a curve by chords of its own), and every animation is also seeked to each k / (N * fps)
over the clip; the avatar's location, rotation and scale there are compared with the core's
``motion.compile(animation).sample(times)`` at the same times (Y-up as above; FBX times shifted like the CSV's),
which godot_check.py writes to OUT_DIR/godot/NAME.FORMAT.expected.json for the .gd script. Printed per animation:
the max location error at N x the frame rate and its time, rotation and scale likewise, and how the .glb holds the
location (per-frame LINEAR samples, or the curves: CUBICSPLINE / STEP / LINEAR keys at the pieces). A channel held as
curves must be within 1e-5 m (scale 1e-5) between frames of the core at those times or at those times rounded to
float32 (Godot evaluates the file's curves at float32 times: a point moving at v m/s is off by up to v * ulp(t) / 2,
1.3e-5 m at 14 m/s near 27 s, the key tour's fastest stretch), or the check fails; a per-frame channel (every .fbx, a
sampled .glb) shows its chord error, reported, not checked. A last line per file, "between NAME FORMAT ...", gives
both animations' figures for a table (docs/engines.md).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the blender binary puts no script folder on sys.path
import bootstrap  # noqa: I001  (first: `import canned_animations` finds addon/, also under the blender binary)

import numpy as np

from canned_animations.core import animation as core_animation
from canned_animations.core import motion as core_motion
from canned_animations.core.animation import preset_files
from canned_animations.formats.gltf import container as gltf_container

REPO = Path(__file__).resolve().parents[1]
GD = REPO / "blender_scripts" / "godot_check.gd"
REAL_BLENDER = Path(os.environ.get("REAL_BLENDER", REPO.parent / "shared" / "tools" / "real-blender"))
VARIANTS = core_animation.VARIANTS
TOL_POS, TOL_ROT_DEG, TOL_SCALE = 1e-4, 0.01, 1e-4
TOL_TIME = 1e-6
TOL_BETWEEN = 1e-5  # m (and scale) between frames for a channel the .glb holds as the core's curves


# --------------------------------------------------------------------------------------------------------------------
# Conversions and errors


def csv_to_godot(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """CSV rows (frame, time, x, y, z, qw, qx, qy, qz, sx, sy, sz) -> times, Y-up positions, xyzw quaternions,
    scales."""
    t = rows[:, 1]
    x, y, z = rows[:, 2], rows[:, 3], rows[:, 4]
    qw, qx, qy, qz = rows[:, 5], rows[:, 6], rows[:, 7], rows[:, 8]
    sx, sy, sz = rows[:, 9], rows[:, 10], rows[:, 11]
    pos = np.stack([x, z, -y], axis=1)
    quat = np.stack([qx, qz, -qy, qw], axis=1)  # Godot's order: x, y, z, w
    scale = np.stack([sx, sz, sy], axis=1)
    return t, pos, quat, scale


def core_to_godot(samples) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A core ``Samples`` (Blender's Z up, wxyz) -> Y-up positions, xyzw quaternions, scales (as ``csv_to_godot``)."""
    x, y, z = samples.location.T
    qw, qx, qy, qz = samples.rotation.T
    sx, sy, sz = samples.scale.T
    return (
        np.stack([x, z, -y], axis=1),
        np.stack([qx, qz, -qy, qw], axis=1),
        np.stack([sx, sz, sy], axis=1),
    )


def rotation_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between unit quaternions per row, degrees, q and -q the same rotation (stable for small angles)."""
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    flip = np.sum(a * b, axis=-1) < 0
    b = np.where(flip[..., None], -b, b)
    return np.degrees(2 * np.arctan2(np.linalg.norm(a - b, axis=-1), np.linalg.norm(a + b, axis=-1)))


def load_csv(path: Path) -> np.ndarray:
    return np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


# --------------------------------------------------------------------------------------------------------------------
# Running Godot


def project_path(path: Path) -> str:
    try:
        return "/project/" + path.resolve().relative_to(REPO).as_posix()
    except ValueError:
        raise SystemExit(f"godot_check.py: {path} is not inside {REPO} (the chroot only sees the repository)") from None


def run_godot(
    model: Path,
    out_json: Path,
    fps: float,
    retries: int = 6,
    bake_fps: float | None = None,
    expected: Path | None = None,
) -> tuple[dict | None, str]:
    """Run godot_check.gd on ``model``; (its JSON or None, the log). Retries while the chroot is busy."""
    cmd = [str(REAL_BLENDER), "exec", "godot", "--headless", "--script", project_path(GD), "--"]
    cmd += [project_path(model), project_path(out_json), repr(float(fps))]
    if bake_fps is not None or expected is not None:
        cmd.append(repr(float(fps if bake_fps is None else bake_fps)))
    if expected is not None:
        cmd.append(project_path(expected))
    log = ""
    for attempt in range(retries):
        out_json.unlink(missing_ok=True)
        proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=300)
        log = proc.stdout + proc.stderr
        if out_json.exists():
            return json.loads(out_json.read_text()), log
        if "target is busy" in log and attempt + 1 < retries:
            time.sleep(3 + 2 * attempt)
            continue
        break
    return None, log


# --------------------------------------------------------------------------------------------------------------------
# Comparing


def find_animation(animations: list[dict], wanted: str) -> dict | None:
    """Godot's animation for the action ``wanted`` ("NAME.interpolating"): the same name, or with Godot's
    sanitising ('.' -> '_'), or any name ending in it (an FBX take "object|action")."""
    for candidate in (wanted, wanted.replace(".", "_")):
        for anim in animations:
            if anim["name"] == candidate:
                return anim
    for anim in animations:
        if anim["name"].endswith(wanted) or anim["name"].endswith(wanted.replace(".", "_")):
            return anim
    return None


def compare_animation(anim: dict, csv_rows: np.ndarray, fps: float, shift_to_zero: bool, key: str) -> dict:
    """Max errors of Godot's samples ``anim[key]`` against the CSV at the same times."""
    t, pos, quat, scale = csv_to_godot(csv_rows)
    if shift_to_zero:
        t = t - t[0]
    g = np.asarray(anim[key], dtype=float)
    index = np.rint(t * fps).astype(int)
    ok = (index >= 0) & (index < len(g))
    missing = int(np.count_nonzero(~ok))
    index = index[ok]
    gt = g[index, 0]
    time_err = float(np.max(np.abs(gt - t[ok]))) if len(index) else float("inf")
    return {
        "pos": float(np.max(np.linalg.norm(g[index, 1:4] - pos[ok], axis=1))) if len(index) else float("inf"),
        "rot": float(np.max(rotation_deg(g[index, 4:8], quat[ok]))) if len(index) else float("inf"),
        "scale": float(np.max(np.abs(g[index, 8:11] - scale[ok]))) if len(index) else float("inf"),
        "missing": missing,
        "time": time_err,
    }


def glb_channels(model: Path) -> dict[tuple[str, str], tuple[str, int]]:
    """(animation name, "translation" / "rotation" / "scale") -> (interpolation, key count) of the .glb's samplers."""
    gltf = gltf_container.read_glb(model).doc
    out = {}
    for anim in gltf.get("animations", []):
        for channel in anim["channels"]:
            sampler = anim["samplers"][channel["sampler"]]
            count = gltf["accessors"][sampler["input"]]["count"]
            out[(anim.get("name", ""), channel["target"]["path"])] = (sampler.get("interpolation", "LINEAR"), count)
    return out


def held_as(channels: dict, action: str, path: str, frames: int) -> tuple[bool, str]:
    """(True when the .glb holds ``path`` of ``action`` as curves, not per-frame LINEAR samples; a note)."""
    if (action, path) not in channels:
        return False, "no channel"
    interpolation, count = channels[(action, path)]
    curves = not (interpolation == "LINEAR" and count == frames)
    return curves, f"{interpolation} {count} keys" + ("" if curves else " (per frame)")


def expected_between(motion, csvs: dict[str, np.ndarray], fps: float, oversample: int, shift: bool) -> dict:
    """The core's samples at oversample x fps over each clip (the CSV's span), in Godot's frame and clock."""
    out = {}
    step = 1.0 / (oversample * fps)
    for variant, rows in csvs.items():
        t0, t1 = rows[0, 1], rows[-1, 1]
        count = int(round((t1 - t0) / step))
        local = np.arange(count + 1) * step
        core_times = t0 + local
        pos, quat, scale = core_to_godot(motion.sample(core_times)[variant])
        godot_times = local if shift else core_times
        # Godot's glTF importer keeps key times and evaluates the file's curves at float32 times: the core there too
        rounded = godot_times.astype(np.float32).astype(float) + (core_times - godot_times)
        pos32, _, scale32 = core_to_godot(motion.sample(rounded)[variant])
        out[f"{motion.animation.name}.{variant}"] = {
            "times": godot_times.tolist(),
            "location": pos.tolist(),
            "rotation": quat.tolist(),
            "scale": scale.tolist(),
            "location_t32": pos32.tolist(),
            "scale_t32": scale32.tolist(),
        }
    return out


def compare_between(anim: dict, want: dict) -> dict:
    """Max errors of Godot's samples at the expected times (and the time of the worst location)."""
    g = np.asarray(anim["between"], dtype=float)
    t = np.asarray(want["times"], dtype=float)
    if g.shape[0] != len(t):
        return {"pos": float("inf"), "time": float("nan"), "rot": float("inf"), "scale": float("inf"), "n": 0}
    dpos = np.linalg.norm(g[:, 1:4] - np.asarray(want["location"]), axis=1)
    worst = int(np.argmax(dpos))
    return {
        "pos": float(dpos[worst]),
        "pos_t32": float(np.max(np.linalg.norm(g[:, 1:4] - np.asarray(want["location_t32"]), axis=1))),
        "scale_t32": float(np.max(np.abs(g[:, 8:11] - np.asarray(want["scale_t32"])))),
        "time": float(t[worst]),
        "rot": float(np.max(rotation_deg(g[:, 4:8], np.asarray(want["rotation"])))),
        "scale": float(np.max(np.abs(g[:, 8:11] - np.asarray(want["scale"])))),
        "n": len(t),
        "godot_pos": float(anim.get("between_pos_max", float("nan"))),
        "clock": float(np.max(np.abs(g[:, 0] - t))),
    }


def report_between(
    anim: dict, want: dict, channels: dict, action: str, frames: int, oversample: int, data: dict
) -> tuple[bool, str, str]:
    """One animation between frames: (within tolerance, the printed line, a short summary). ``channels`` is the
    .glb's samplers ({} for an .fbx: per-frame keys, so its figures are its chord error and not checked)."""
    if "between" not in anim:
        return False, f"    between frames: FAIL Godot sampled no times for {anim['name']!r}", "none"
    b = compare_between(anim, want)
    loc_curves, loc_note = held_as(channels, action, "translation", frames) if channels else (False, "per-frame keys")
    scale_curves, scale_note = held_as(channels, action, "scale", frames) if channels else (False, "")
    # within 1e-5 of the core at the time, or at that time in float32 (Godot's clock for the file's curves)
    pos_ok = min(b["pos"], b["pos_t32"]) <= TOL_BETWEEN
    scale_ok = min(b["scale"], b["scale_t32"]) <= TOL_BETWEEN
    good = (not loc_curves or pos_ok) and (not scale_curves or scale_ok) and b["clock"] <= TOL_TIME
    line = (
        f"    between frames ({oversample}x, bake_fps {data.get('bake_fps', 0):g}, {b['n']} times): "
        f"{'ok  ' if good else 'FAIL'} pos {b['pos']:.1e} m at {b['time']:.4f} s (Godot's own figure "
        f"{b['godot_pos']:.1e}; at float32 times {b['pos_t32']:.1e} m), rot {b['rot']:.1e} deg, "
        f"scale {b['scale']:.1e}; location {loc_note}" + (f", scale {scale_note}" if scale_note else "")
    )
    kind = "curves" if loc_curves else "sampled"
    short = (
        f"{kind} pos {b['pos']:.2g} m (float32 times {b['pos_t32']:.2g}) rot {b['rot']:.2g} deg scale {b['scale']:.2g}"
    )
    return good, line, short


def rest_checks(data: dict, first_rows: list[np.ndarray], size: float) -> tuple[bool, str]:
    """Upright at unit scale: nodes above the avatar carry no rotation / scale, the avatar's rest pose (global) is the
    first CSV sample's (so no extra -90 degree X, no 100x), its mesh box the preset's avatar size in metres."""
    chain = data["rest_chain"]
    notes, ok = [], True
    parents = chain[:-1]
    for node in parents:
        local = np.asarray(node["local"], dtype=float)
        rot = float(rotation_deg(local[3:7], np.array([0.0, 0.0, 0.0, 1.0])))
        if rot > TOL_ROT_DEG or np.max(np.abs(local[7:10] - 1)) > TOL_SCALE:
            ok = False
            notes.append(f"parent {node['name']} rot {rot:.3f} deg scale {np.round(local[7:10], 5).tolist()}")
    avatar = np.asarray(chain[-1]["global"], dtype=float)
    # the rest pose is the object's transform when exported: the first sample of one of the animations (the presets
    # may scale the avatar, so its rest scale is that sample's, the unit scale shows in the parents and the mesh box)
    firsts = [[x[0] for x in csv_to_godot(rows)[1:]] for rows in first_rows]
    rest_pos = min(float(np.linalg.norm(avatar[0:3] - pos)) for pos, _, _ in firsts)
    rest_rot = min(float(rotation_deg(avatar[3:7], quat)) for _, quat, _ in firsts)
    rest_scale = min(float(np.max(np.abs(avatar[7:10] - scale))) for _, _, scale in firsts)
    if rest_pos > TOL_POS or rest_rot > TOL_ROT_DEG or rest_scale > TOL_SCALE:
        ok = False
    notes.append(f"rest pose vs first sample: {rest_pos:.1e} m, {rest_rot:.1e} deg, scale {rest_scale:.1e}")
    for mesh in data.get("meshes", [])[:1]:
        box = np.asarray(mesh["aabb_local"], dtype=float)
        centre = box[:3] + box[3:] / 2
        box_err = float(max(np.max(np.abs(box[3:] - size)), np.max(np.abs(centre))))
        if box_err > 0.01 * size:
            ok = False
        notes.append(f"mesh {mesh['class']} box {np.round(box[3:], 4).tolist()} m (size {size})")
    if not data.get("meshes"):
        notes.append("no mesh found")
        ok = False
    return ok, "; ".join(notes)


def check_file(
    preset: dict, fmt: str, out_dir: Path, json_dir: Path, oversample: int = 1, path: Path | None = None
) -> bool:
    name, fps = preset["name"], float(preset["fps"])
    model = out_dir / f"{name}.{fmt}"
    csvs = {v: out_dir / f"{name}.{v}.csv" for v in VARIANTS}
    missing = [p for p in [model, *csvs.values()] if not p.exists()]
    if missing:
        print(f"{name} {fmt}: FAIL missing {', '.join(str(p) for p in missing)} (run with --bake)")
        return False
    rows = {v: load_csv(p) for v, p in csvs.items()}
    animation = core_animation.load(path if path is not None else REPO / "presets" / f"{name}.json")
    between, expected_path = {}, None
    if oversample > 1:
        motion = core_motion.compile(animation)
        between = expected_between(motion, rows, fps, oversample, fmt == "fbx")
        expected_path = json_dir / f"{name}.{fmt}.expected.json"
        expected_path.write_text(json.dumps({"animations": between}))
    data, log = run_godot(
        model,
        json_dir / f"{name}.{fmt}.json",
        fps,
        bake_fps=oversample * fps if oversample > 1 else None,
        expected=expected_path,
    )
    if data is None or data.get("error"):
        why = data["error"] if data else "no JSON from Godot:\n" + log[-2000:]
        print(f"{name} {fmt}: FAIL {why}")
        return False
    ok = True
    channels = glb_channels(model) if fmt == "glb" else {}
    summary = []
    names = [f"{a['name']} ({a['length']:.4f} s)" for a in data["animations"]]
    print(
        f"{name} {fmt}: {data['importer']} in Godot {data['godot']}, avatar node {data['avatar_path']!r}, "
        f"animations {', '.join(names)}"
    )
    for variant in VARIANTS:
        wanted = f"{name}.{variant}"
        anim = find_animation(data["animations"], wanted)
        if anim is None:
            print(f"  {variant}: FAIL no animation named like {wanted!r}")
            ok = False
            continue
        r = rows[variant]
        csv_len = r[-1, 1] - r[0, 1]
        length_ok = abs(anim["length"] - csv_len) <= TOL_TIME
        err = compare_animation(anim, r, fps, fmt == "fbx", "samples")
        direct = compare_animation(anim, r, fps, fmt == "fbx", "tracks_direct")
        good = (
            err["pos"] <= TOL_POS
            and err["rot"] <= TOL_ROT_DEG
            and err["scale"] <= TOL_SCALE
            and err["missing"] == 0
            and err["time"] <= TOL_TIME
            and length_ok
        )
        ok &= good
        loop = {0: "none", 1: "linear", 2: "pingpong"}.get(anim["loop_mode"], anim["loop_mode"])
        keys = "/".join(str(tr["keys"]) for tr in anim["tracks"])
        print(
            f"  {variant}: {'ok  ' if good else 'FAIL'} {anim['name']!r} length {anim['length']:.4f} s "
            f"(CSV {csv_len:.4f}{'' if length_ok else ' MISMATCH'}), loop {loop}, first key {anim['first_key']:.4f} s, "
            f"keys {keys}; pos {err['pos']:.1e} m, rot {err['rot']:.1e} deg, scale {err['scale']:.1e}"
            + (f", {err['missing']} CSV rows past the end" if err["missing"] else "")
            + f" [tracks direct: pos {direct['pos']:.1e} m, rot {direct['rot']:.1e} deg]"
        )
        note = loop_import_note(anim, animation, r)
        if note:
            print(note)
        if between:
            good, line, short = report_between(anim, between[wanted], channels, wanted, len(r), oversample, data)
            ok &= good
            print(line)
            summary.append(f"{variant} {short}")
    rest_ok, notes = rest_checks(data, [rows[v] for v in VARIANTS], float(preset["avatar"]["size"]))
    print(f"  upright at unit scale, no -90 deg root: {'yes' if rest_ok else 'NO'} ({notes})")
    if summary:
        print(f"  between {name} {fmt}: " + "; ".join(summary))
    return ok and rest_ok


def loop_import_note(anim: dict, animation, rows: np.ndarray) -> str:
    """A note when Godot's imported loop mode does not fit the clip: Godot loops an animation whose name begins or
    ends with "loop" or "cycle" (any case) and imports every other with loop mode None. The clips of cycle and
    ping_pong presets end on their first pose (loop them: Linear); offset and single-pass clips do not."""
    seamless = animation.loop_mode in ("cycle", "ping_pong")
    _, pos, quat, _ = csv_to_godot(rows)
    jump = float(np.linalg.norm(pos[-1] - pos[0]))
    turn = float(rotation_deg(quat[-1], quat[0]))
    if anim["loop_mode"] and not seamless:
        return (
            f"    NOTE: Godot imports {anim['name']!r} looping (by its name: 'loop' / 'cycle' at its start or end) but "
            f"the clip ({animation.loop_mode}) ends {jump:.3g} m / {turn:.3g} deg from its first pose: a game jumps "
            "back at every wrap unless Loop Mode is set to None"
        )
    if not anim["loop_mode"] and seamless:
        return (
            f"    note: {animation.loop_mode} clip imported with loop mode None; set Linear to loop it "
            f"(its last pose is {jump:.1e} m / {turn:.1e} deg from its first)"
        )
    return ""


def loop_note(preset: dict, out_dir: Path) -> str:
    """For loop presets: how far the CSV's last sample is from its first."""
    notes = []
    for v in VARIANTS:
        path = out_dir / f"{preset['name']}.{v}.csv"
        if not path.exists():
            continue
        _, pos, quat, _ = csv_to_godot(load_csv(path))
        dp = float(np.linalg.norm(pos[-1] - pos[0]))
        dr = float(rotation_deg(quat[-1], quat[0]))
        notes.append(f"{v} last-first {dp:.1e} m / {dr:.1e} deg")
    return ", ".join(notes)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="godot_check.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("presets", nargs="*", type=Path, help="preset files (default: presets/*.json)")
    parser.add_argument("--out-dir", type=Path, default=REPO / "out" / "godot")
    parser.add_argument("--formats", default="glb,fbx")
    parser.add_argument("--bake", action="store_true", help="run bake_preset.py --formats glb,fbx,csv --force first")
    parser.add_argument(
        "--oversample",
        "--between-frames",
        type=int,
        default=1,
        metavar="N",
        help="also compare with the core between frames: Godot bakes at N x fps, samples at N x fps (e.g. 10)",
    )
    parser.add_argument(
        "--key-mode",
        choices=("sampled", "exact"),
        default=None,
        help="with --bake: bake_preset.py's key mode (default: its own)",
    )
    args = parser.parse_args(bootstrap.script_argv(argv))
    if args.oversample < 1:
        parser.error("--oversample: a whole number >= 1")
    paths = args.presets or _preset_files()
    formats = [f.strip() for f in args.formats.split(",") if f.strip()]
    if not set(formats) <= {"glb", "fbx"}:
        parser.error(f"--formats: only glb and fbx (got {args.formats})")
    if not REAL_BLENDER.exists():
        print(f"godot_check.py: no {REAL_BLENDER} (set REAL_BLENDER)", file=sys.stderr)
        return 2
    out_dir = args.out_dir.resolve()
    project_path(out_dir)
    if args.bake:
        bake = bootstrap.script_command(REPO / "blender_scripts" / "bake_preset.py", *paths)
        bake += ["--out-dir", str(out_dir), "--formats", "glb,fbx,csv", "--force"]
        if args.key_mode:
            bake += ["--key-mode", args.key_mode]
        if subprocess.run(bake, cwd=REPO, capture_output=True, text=True).returncode != 0:
            print("godot_check.py: bake_preset.py failed", file=sys.stderr)
            return 1
    json_dir = out_dir / "godot"
    json_dir.mkdir(parents=True, exist_ok=True)
    ok = True
    for path in paths:
        preset = json.loads(path.read_text())
        if preset.get("loop"):
            print(f"{preset['name']}: loop preset; {loop_note(preset, out_dir)}")
        for fmt in formats:
            ok &= check_file(preset, fmt, out_dir, json_dir, args.oversample, path)
    print("all within tolerance" if ok else "FAILED: see the lines above")
    return 0 if ok else 1


def _preset_files() -> list[Path]:
    """The shipped presets (the JSON Schema beside them is not one), found the way the scripts find them."""
    return preset_files(REPO / "presets")


if __name__ == "__main__":
    bootstrap.exit_with(main())
