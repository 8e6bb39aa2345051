"""Digests of what the bake writes, for a refactor that promises "behaviour unchanged, byte for byte": for every
shipped preset and every generator at its defaults, the two CSVs, the .blend F-curves (keys, handles, handle types,
interpolation, easing) of both key modes and the .glb animation accessors of both key modes.

    .venv/bin/python tools/golden_outputs.py OUT.json          # before the change
    .venv/bin/python tools/golden_outputs.py NEW.json --compare OUT.json   # after: lists every difference, exit 1

Not a test: float results can differ across numpy builds and machines; this compares two trees on one machine.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import struct
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "blender_scripts"))
import bake_preset as bp  # noqa: E402

from canned_animations.core import library  # noqa: E402
from canned_animations.core.animation import preset_files  # noqa: E402
from canned_animations.formats.samples_csv import write_csv  # noqa: E402

KEY_FIELDS = ("co", "handle_left", "handle_right")
ENUM_FIELDS = ("interpolation", "handle_left_type", "handle_right_type", "easing")


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]


def fcurve_digest(actions) -> str:
    from canned_animations.blender import compat

    h = hashlib.sha256()
    for action in sorted(actions, key=lambda a: a.name):
        for fc in sorted(compat.action_fcurves(action), key=lambda f: (f.data_path, f.array_index)):
            h.update(f"{action.name}|{fc.data_path}|{fc.array_index}|{fc.extrapolation}|{len(fc.modifiers)}".encode())
            for point in fc.keyframe_points:
                values = [tuple(getattr(point, f)) for f in KEY_FIELDS] + [getattr(point, f) for f in ENUM_FIELDS]
                h.update(repr(values).encode())
    return h.hexdigest()[:16]


def glb_accessors_digest(path: Path) -> str:
    """The bytes of every accessor an animation sampler reads (times and values), in order."""
    data = path.read_bytes()
    json_len = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20 : 20 + json_len])
    binary = data[20 + json_len + 8 :]
    h = hashlib.sha256()
    for animation in doc.get("animations", []):
        h.update(animation["name"].encode())
        for sampler in animation["samplers"]:
            h.update(sampler.get("interpolation", "LINEAR").encode())
            for accessor_index in (sampler["input"], sampler["output"]):
                accessor = doc["accessors"][accessor_index]
                view = doc["bufferViews"][accessor["bufferView"]]
                start = view.get("byteOffset", 0) + accessor.get("byteOffset", 0)
                h.update(json.dumps({k: accessor[k] for k in ("count", "type", "componentType")}).encode())
                h.update(binary[start : start + view["byteLength"] - accessor.get("byteOffset", 0)])
        for channel in animation["channels"]:
            h.update(json.dumps(channel, sort_keys=True).encode())
    return h.hexdigest()[:16]


def digests(job, folder: Path) -> dict:
    out = {}
    for variant in bp.VARIANTS:
        path = folder / f"{job.name}.{variant}.csv"
        write_csv(job.samples[variant], path, overwrite=True)
        out[f"csv.{variant}"] = _sha(path.read_bytes())
    for key_mode in ("sampled", "exact"):
        bp.fresh_file()
        baked = bp.bake_job(job, key_mode=key_mode, avatar=None)
        out[f"fcurves.{key_mode}"] = fcurve_digest(baked.actions.values())
        glb = folder / f"{job.name}.{key_mode}.glb"
        bp.OUTPUTS["glb"].write(baked, {".glb": glb}, True, None)  # as the bake writes it
        out[f"glb.{key_mode}"] = glb_accessors_digest(glb)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--compare", type=Path, help="a previous OUT.json: print the differences, exit 1 on any")
    args = parser.parse_args()
    jobs = {f"preset {p.stem}": bp.load_presets([p])[0] for p in preset_files(REPO / "presets")}
    jobs |= {f"generator {n}": bp.load_generated(n, [], name=None) for n in library.GENERATORS}
    bp.start_blender()
    result = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, job in jobs.items():
            result[label] = digests(job, Path(tmp))
    args.out.write_text(json.dumps(result, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    print(f"golden_outputs: {len(result)} animations, {sum(len(v) for v in result.values())} digests in {args.out}")
    if args.compare is None:
        return 0
    before = json.loads(args.compare.read_text(encoding="utf-8"))
    differ = [
        f"{label}: {key}" for label in sorted(set(before) | set(result))
        for key in sorted(set(before.get(label, {})) | set(result.get(label, {})))
        if before.get(label, {}).get(key) != result.get(label, {}).get(key)
    ]  # fmt: skip
    for line in differ:
        print(f"  differs: {line}")
    print(f"golden_outputs: {len(differ)} of {sum(len(v) for v in before.values())} digests differ from {args.compare}")
    return 1 if differ else 0


if __name__ == "__main__":
    import bootstrap

    bootstrap.exit_with(main())
