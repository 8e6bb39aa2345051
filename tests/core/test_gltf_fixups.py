"""Repairs of the clips Blender's exporter samples (formats.gltf.fixups), on hand-made files read back with the test
readers: rotations made sign-continuous (LINEAR in interleaved and offset views, CUBICSPLINE keys with their
tangents, STEP), the interpolating clip first, the refusals that leave the file as it was; sample times re-timed to
``frame / fps`` whatever rate wrote them."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest
from fixtures import readers

from canned_animations.formats.gltf import fixups
from canned_animations.formats.gltf.container import GlbError

# --------------------------------------------------------------------------------------------------------------------
# The rotation pass on LINEAR samplers in interleaved and offset views

#: Rotation samples (xyzw, unit): a smooth turn whose samples 2, 4 and 5 are stored negated, as the exporter does.
_TURN = np.array([[0, 0, np.sin(a / 2), np.cos(a / 2)] for a in np.linspace(0.0, 5.0, 7)], dtype=np.float32)
_STORED_SIGNS = np.array([1, 1, -1, 1, -1, -1, 1], dtype=np.float32)


def _toy_glb(rotation: np.ndarray, near_rotation: np.ndarray) -> tuple[dict, bytes]:
    """Two clips, the approximating one first. ``toy.interpolating``'s translation and rotation share one interleaved
    buffer view (byteStride 28: VEC3 at 0, VEC4 at 12); ``toy.approximating``'s rotation sits 16 bytes into a packed
    view that itself starts after 8 unrelated bytes (view and accessor byteOffset both count)."""
    n = len(rotation)
    times = np.arange(n, dtype="<f4") / 24
    translation = np.column_stack([times, times**2, -times]).astype("<f4")
    interleaved = np.zeros(n, dtype=[("t", "<f4", 3), ("r", "<f4", 4)])
    interleaved["t"], interleaved["r"] = translation, rotation
    assert interleaved.itemsize == 28
    filler = np.full(2, 7.5, dtype="<f4").tobytes()  # bytes no accessor reads: they must stay as they are
    packed = np.arange(4, dtype="<f4").tobytes() + np.asarray(near_rotation, dtype="<f4").tobytes()
    binary = interleaved.tobytes() + times.tobytes() + filler + packed
    o_times, o_packed = 28 * n, 28 * n + 4 * n + 8
    doc = {
        "asset": {"version": "2.0", "generator": "test_export"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "toy"}],
        "buffers": [{"byteLength": len(binary)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 28 * n, "byteStride": 28},
            {"buffer": 0, "byteOffset": o_times, "byteLength": 4 * n},
            {"buffer": 0, "byteOffset": o_packed, "byteLength": len(packed)},
        ],
        "accessors": [
            {"bufferView": 1, "componentType": 5126, "count": n, "type": "SCALAR", "min": [0.0], "max": [(n - 1) / 24]},
            {"bufferView": 0, "byteOffset": 0, "componentType": 5126, "count": n, "type": "VEC3"},
            {"bufferView": 0, "byteOffset": 12, "componentType": 5126, "count": n, "type": "VEC4"},
            {"bufferView": 2, "byteOffset": 16, "componentType": 5126, "count": n, "type": "VEC4"},
        ],
        "animations": [
            {
                "name": "toy.approximating",
                "samplers": [{"input": 0, "output": 3, "interpolation": "LINEAR"}],
                "channels": [{"sampler": 0, "target": {"node": 0, "path": "rotation"}}],
            },
            {
                "name": "toy.interpolating",
                "samplers": [{"input": 0, "output": 1}, {"input": 0, "output": 2, "interpolation": "LINEAR"}],
                "channels": [
                    {"sampler": 0, "target": {"node": 0, "path": "translation"}},
                    {"sampler": 1, "target": {"node": 0, "path": "rotation"}},
                ],
            },
        ],
    }
    return doc, binary


def test_fixups_make_rotations_sign_continuous_in_an_interleaved_view(tmp_path):
    stored = _TURN * _STORED_SIGNS[:, None]
    doc, binary = _toy_glb(stored, -stored)  # the second clip starts negated: its first sample's sign is kept
    path = readers.write_glb(tmp_path / "toy.glb", doc, binary)
    assert min(d.min() for d in readers.rotation_dots(readers.animations(*readers.load_glb(path))).values()) < 0

    report = fixups.fix_glb(path)
    assert report.rotation_accessors == 2 and report.flipped_samples == 6 and report.min_dot_before < -0.5
    assert report.animation_order == ("toy.interpolating", "toy.approximating")

    fixed_doc, fixed_binary = readers.load_glb(path)  # checks header length and 4-byte chunks
    assert [a["name"] for a in fixed_doc["animations"]] == ["toy.interpolating", "toy.approximating"]
    anims = readers.animations(fixed_doc, fixed_binary)
    np.testing.assert_array_equal(anims["toy.interpolating"][("toy", "rotation")][1], _TURN)
    np.testing.assert_array_equal(anims["toy.approximating"][("toy", "rotation")][1], -_TURN)
    for key, d in readers.rotation_dots(anims).items():
        assert d.min() >= 0.0, key
    # every other byte as it was: the translations interleaved with the rotations, the times, the filler
    _, want = _toy_glb(_TURN, -_TURN)
    assert fixed_binary == want
    # the JSON chunk: only the animations' order changed; padded with spaces; the header's lengths add up
    assert fixed_doc == {**doc, "animations": doc["animations"][::-1]}
    data = path.read_bytes()
    json_size, bin_size = struct.unpack_from("<I", data, 12)[0], len(fixed_binary)
    assert json_size % 4 == 0 and data[20 : 20 + json_size].rstrip(b" ").endswith(b"}")
    assert len(data) == struct.unpack_from("<I", data, 8)[0] == 12 + 8 + json_size + 8 + bin_size
    # fixing twice changes nothing more
    again = fixups.fix_glb(path)
    assert again.flipped_samples == 0 and again.min_dot_before >= 0 and path.read_bytes() == data
    # (no validator run here: glTF forbids byteStride on animation data, which is the point of this file; the real
    # exports, fixed the same way, are validated above)


def test_fixups_keep_a_continuous_file_and_recompute_min_max(tmp_path):
    doc, binary = _toy_glb(_TURN, _TURN)
    path = readers.write_glb(tmp_path / "a.glb", doc, binary)
    assert fixups.fix_glb(path).flipped_samples == 0
    assert readers.load_glb(path)[1] == binary
    stored = _TURN * _STORED_SIGNS[:, None]
    doc, binary = _toy_glb(stored, _TURN)
    doc["accessors"][2]["min"] = [float(v) for v in stored.min(axis=0)]
    doc["accessors"][2]["max"] = [float(v) for v in stored.max(axis=0)]
    path = readers.write_glb(tmp_path / "b.glb", doc, binary)
    fixups.fix_glb(path)
    fixed = readers.load_glb(path)[0]["accessors"][2]
    np.testing.assert_array_equal(fixed["min"], _TURN.min(axis=0))
    np.testing.assert_array_equal(fixed["max"], _TURN.max(axis=0))


def _normalized_int16(doc):
    doc["accessors"][2].update(componentType=5122, normalized=True)


def _sparse(doc):
    doc["accessors"][3]["sparse"] = {"count": 1, "indices": {}, "values": {}}


def _cubic(doc):
    doc["animations"][0]["samplers"][0]["interpolation"] = "CUBICSPLINE"


def _aliased(doc):  # a SCALAR reading the rotations' first component
    doc["accessors"].append({"bufferView": 0, "byteOffset": 12, "componentType": 5126, "count": 7, "type": "SCALAR"})


def _narrow_stride(doc):
    doc["bufferViews"][0]["byteStride"] = 8


def _too_many(doc):
    doc["accessors"][3]["count"] = 40


def _external(doc):
    doc["buffers"][0]["uri"] = "toy.bin"


@pytest.mark.parametrize(
    ("spoil", "words"),
    [
        (_normalized_int16, "int16 normalized, not float32"),
        (_sparse, "sparse"),
        (_cubic, "CUBICSPLINE"),
        (_aliased, "shares bytes"),
        (_narrow_stride, "byteStride 8"),
        (_too_many, "past its buffer view"),
        (_external, "not in the GLB's BIN chunk"),
    ],
)
def test_fixups_refuse_what_they_cannot_rewrite_and_leave_the_file(tmp_path, spoil, words):
    doc, binary = _toy_glb(_TURN * _STORED_SIGNS[:, None], _TURN)
    spoil(doc)
    path = readers.write_glb(tmp_path / "toy.glb", doc, binary)
    before = path.read_bytes()
    with pytest.raises(GlbError, match="refusing") as caught:
        fixups.fix_glb(path)
    assert words in str(caught.value) and str(path) in str(caught.value)
    assert path.read_bytes() == before


# --------------------------------------------------------------------------------------------------------------------
# The rotation pass on CUBICSPLINE and STEP samplers


def cubic_rotation_glb(signs, interpolation="CUBICSPLINE"):
    n = len(signs)
    times = (np.arange(n) / 24).astype("<f4")
    angle = np.linspace(0.0, 1.0, n)
    q = np.column_stack([0 * angle, 0 * angle, np.sin(angle / 2), np.cos(angle / 2)])
    dq = np.column_stack([0 * angle, 0 * angle, np.cos(angle / 2), -np.sin(angle / 2)]) / 2
    s = np.asarray(signs, float)[:, None]
    if interpolation == "CUBICSPLINE":
        out = np.stack([dq * s, q * s, dq * s], axis=1).reshape(-1, 4).astype("<f4")
    else:
        out = (q * s).astype("<f4")
    doc = {
        "asset": {"version": "2.0"},
        "nodes": [{"name": "toy"}],
        "buffers": [{"byteLength": 4 * n + out.nbytes}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 4 * n},
            {"buffer": 0, "byteOffset": 4 * n, "byteLength": out.nbytes},
        ],
        "accessors": [
            {
                "bufferView": 0,
                "componentType": 5126,
                "count": n,
                "type": "SCALAR",
                "min": [0.0],
                "max": [float(times[-1])],
            },
            {"bufferView": 1, "componentType": 5126, "count": len(out), "type": "VEC4"},
        ],
        "animations": [
            {
                "name": "toy.interpolating",
                "samplers": [{"input": 0, "output": 1, "interpolation": interpolation}],
                "channels": [{"sampler": 0, "target": {"node": 0, "path": "rotation"}}],
            }
        ],
    }
    return doc, times.tobytes() + out.tobytes(), out


@pytest.mark.parametrize("interpolation", ["CUBICSPLINE", "STEP"])
def test_fix_glb_makes_cubic_and_step_rotations_sign_continuous(tmp_path, interpolation):
    signs = [1, 1, -1, -1, 1, -1]
    doc, binary, stored = cubic_rotation_glb(signs, interpolation)
    path = readers.write_glb(tmp_path / "toy.glb", doc, binary)
    report = fixups.fix_glb(path)
    assert report.rotation_accessors == 1 and report.flipped_samples == 3 and report.min_dot_before < 0
    _, fixed_binary = readers.load_glb(path)
    fixed = readers.accessor(doc, fixed_binary, 1)
    per_key = 3 if interpolation == "CUBICSPLINE" else 1
    # each flipped key negated with its tangents: (in, value, out) as one
    np.testing.assert_array_equal(fixed, stored * np.repeat(signs, per_key)[:, None])


def test_fix_glb_refuses_a_cubic_rotation_without_three_elements_a_key(tmp_path):
    doc, binary, _ = cubic_rotation_glb([1, -1, 1], "CUBICSPLINE")
    doc["accessors"][1]["count"] = 6
    path = readers.write_glb(tmp_path / "toy.glb", doc, binary)
    with pytest.raises(GlbError, match="not 3 × 3"):
        fixups.fix_glb(path)


# --------------------------------------------------------------------------------------------------------------------
# Re-timing


def _timed_glb(tmp_path: Path, times: np.ndarray, name: str = "t.glb") -> Path:
    """One clip, one translation channel sampled at ``times`` (float32), followed by 8 bytes nothing reads."""
    times = np.asarray(times, dtype="<f4")
    n = len(times)
    values = np.column_stack([times, -times, times**2]).astype("<f4")
    binary = times.tobytes() + values.tobytes() + np.full(2, 7.5, dtype="<f4").tobytes()
    doc = {
        "asset": {"version": "2.0", "generator": "test_frame_rates"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "toy"}],
        "buffers": [{"byteLength": len(binary)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 4 * n},
            {"buffer": 0, "byteOffset": 4 * n, "byteLength": 12 * n},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": n, "type": "SCALAR"},
            {"bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3"},
        ],
        "animations": [
            {
                "name": "toy.interpolating",
                "samplers": [{"input": 0, "output": 1, "interpolation": "LINEAR"}],
                "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}],
            }
        ],
    }
    doc["accessors"][0].update(min=[float(times.min())], max=[float(times.max())])
    return readers.write_glb(tmp_path / name, doc, binary)


@pytest.mark.parametrize(
    ("fps", "fps_int", "base", "writer"),
    [
        (12.5, 12, 0.96, "fps * fps_base"),  # Blender 4.1+
        (12.5, 12, 0.96, "fps"),  # before 4.1
        (12.5, 12, 0.96, "fps / fps_base"),  # right already: only re-rounded
        (0.5, 1, 2.0, "fps / fps_base"),  # 2 and 1 fit a 0.5 fps clip too (as frames 4k, 2k): the slowest wins
        (0.5, 1, 2.0, "fps * fps_base"),
        (29.97, 30, 1.001, "fps * fps_base"),
        (0.1, 1, 10.0, "fps * fps_base"),  # the slowest rate the loader takes
        (999.9, 1000, 1.0001, "fps * fps_base"),  # the fastest fractional one: rates 0.01 % apart
    ],
)
def test_retime_recovers_the_frames_whatever_rate_wrote_them(tmp_path, fps, fps_int, base, writer):
    base = float(np.float32(base))  # Blender's fps_base is a float32
    written = {"fps * fps_base": fps_int * base, "fps": float(fps_int), "fps / fps_base": fps_int / base}[writer]
    frames = np.arange(3, 40)
    path = _timed_glb(tmp_path, frames / written)
    _, before = readers.load_glb(path)
    report = fixups.retime_glb(path, fps, written_rates=fixups.exporter_rates(fps_int, base))
    assert report.written_fps == pytest.approx(written, rel=1e-6) and report.input_accessors == 1
    doc, binary = readers.load_glb(path)
    times = readers.accessor(doc, binary, 0)[:, 0]
    np.testing.assert_array_equal(times, (frames / fps).astype(np.float32))
    assert doc["accessors"][0]["min"] == [times[0]] and doc["accessors"][0]["max"] == [times[-1]]
    assert report.end_time == times[-1]
    assert binary[4 * len(frames) :] == before[4 * len(frames) :], "only the times change"
    again = fixups.retime_glb(path, fps, written_rates=fixups.exporter_rates(fps_int, base))
    assert again.max_shift == 0.0 and again.written_fps == pytest.approx(fps, rel=1e-6)


def test_retime_refuses_times_between_frames_and_leaves_the_file(tmp_path):
    path = _timed_glb(tmp_path, (np.arange(10) + 0.3) / 24.0)
    before = path.read_bytes()
    with pytest.raises(GlbError, match="not whole frames") as caught:
        fixups.retime_glb(path, 24.0, written_rates=fixups.exporter_rates(24, 1.0))
    assert str(path) in str(caught.value)
    assert path.read_bytes() == before
