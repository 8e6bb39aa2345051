"""Clips as samplers written into a GLB (formats.gltf.clips): NativeSampler's output and axes, and add_animations on
a hand-made file (read back with the test readers, checked against the channel's meaning and the validator; its
refusals leave the file)."""

from __future__ import annotations

import numpy as np
import pytest
from fixtures import readers
from fixtures.native import FLOAT32_TIMES, dense, make_channel, meaning

from canned_animations.formats.gltf import exact, fixups
from canned_animations.formats.gltf.clips import Y_UP, NativeSampler, add_animations
from canned_animations.formats.gltf.container import GlbError


def test_cubicspline_output_and_y_up():
    sampler = exact.native_sampler(make_channel(("curve", "curve")))
    out = sampler.output()
    assert out.dtype == np.float32 and out.shape == (3 * len(sampler), 3)
    np.testing.assert_array_equal(out[1::3], sampler.values.astype(np.float32))
    np.testing.assert_array_equal(out[0::3], sampler.in_tangents.astype(np.float32))
    y_up = sampler.mapped(Y_UP["translation"])
    np.testing.assert_array_equal(y_up.values, readers.y_up(sampler.values))
    np.testing.assert_array_equal(y_up.out_tangents, readers.y_up(sampler.out_tangents))
    np.testing.assert_array_equal(sampler.mapped(Y_UP["scale"]).values, readers.y_up_scale(sampler.values))
    with pytest.raises(ValueError, match="strictly increasing"):
        NativeSampler("LINEAR", [0.0, 0.0], [[0.0], [1.0]])
    with pytest.raises(ValueError, match="tangents"):
        NativeSampler("CUBICSPLINE", [0.0, 1.0], [[0.0], [1.0]])


# --------------------------------------------------------------------------------------------------------------------
# Appending clips to a file


def toy_glb(*, nodes=("toy",)):
    """A file with nodes named ``nodes`` and no animation, as Blender's exporter writes an avatar with
    ``export_animations=False`` (here without a mesh: its data would only sit in front of the clips' in BIN)."""
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": list(range(len(nodes)))}],
        "nodes": [{"name": name} for name in nodes],
        "buffers": [{"byteLength": 4}],
        "bufferViews": [],
        "accessors": [],
    }
    return doc, b"\0\0\0\0"  # 4 bytes of someone's data before ours: offsets must account for it


def toy_clips(channel, *, fps=24):
    """Both clips of node ``toy``: the channel's exact translation (CUBICSPLINE) and a LINEAR rotation at every frame,
    the same rotation in both clips (one shared accessor)."""
    frames = np.arange(0, round(channel.chain.times[-1] * fps) + 1)
    angle = np.linspace(0.0, 2.0, len(frames))
    xyzw = np.column_stack([0 * angle, np.sin(angle / 2), 0 * angle, np.cos(angle / 2)])
    rotation = NativeSampler("LINEAR", frames / fps, xyzw)
    translation = exact.native_sampler(channel).mapped(Y_UP["translation"])
    clip = {("toy", "translation"): translation, ("toy", "rotation"): rotation}
    return {"toy.interpolating": clip, "toy.approximating": dict(clip)}


def test_add_animations_appends_the_clips_as_the_samplers_say(tmp_path):
    channel = make_channel()
    path = readers.write_glb(tmp_path / "toy.glb", *toy_glb())
    clips = toy_clips(channel)
    add_animations(path, clips)
    doc, binary = readers.load_glb(path)
    assert [a["name"] for a in doc["animations"]] == list(clips)
    # times and outputs stored once: two inputs (the channel's keys, the frames), two outputs
    assert len(doc["accessors"]) == 4 and doc["buffers"][0]["byteLength"] == len(binary)
    anims = readers.animations(doc, binary)
    t = dense(channel)
    for name in clips:
        times, values, interpolation = anims[name][("toy", "translation")]
        got = readers.sample_channel(times, values, interpolation, t)
        assert interpolation == "CUBICSPLINE" and np.abs(got - readers.y_up(meaning(channel, t))).max() < FLOAT32_TIMES
        times, values, interpolation = anims[name][("toy", "rotation")]
        rotation = clips[name][("toy", "rotation")]
        assert interpolation == "LINEAR" and np.array_equal(times, rotation.times.astype(np.float32))
        assert np.array_equal(values, rotation.values.astype(np.float32))
    if readers.gltf_validator_dir() is not None:
        issues = readers.validate_gltf(path)["issues"]
        assert (issues["numErrors"], issues["numWarnings"]) == (0, 0), issues["messages"]  # info: the node is empty
    # the rotation pass accepts the file and leaves the CUBICSPLINE translation alone
    before = readers.load_glb(path)[1]
    assert fixups.fix_glb(path).flipped_samples == 0 and readers.load_glb(path)[1] == before


def test_add_animations_refuses_what_it_cannot_place_and_leaves_the_file(tmp_path):
    clips = toy_clips(make_channel())
    translation = clips["toy.interpolating"][("toy", "translation")]
    rotation = clips["toy.interpolating"][("toy", "rotation")]
    external = toy_glb()[0] | {"buffers": [{"byteLength": 4, "uri": "data.bin"}]}
    cases = [
        (toy_glb(nodes=("other",)), clips, GlbError, "toy: not exactly one node of that name"),
        (toy_glb(nodes=("toy", "toy")), clips, GlbError, "toy: not exactly one node"),
        ((external, b""), clips, GlbError, "not all in the GLB's BIN chunk"),
        (toy_glb(), {"toy.x": {("toy", "rotation"): translation}}, ValueError, "a 3-wide sampler"),
        (toy_glb(), {"toy.x": {("toy", "weights"): rotation}}, ValueError, "toy.x / toy / weights"),
    ]
    for i, ((doc, binary), given, error, words) in enumerate(cases):
        path = readers.write_glb(tmp_path / f"case{i}.glb", doc, binary)
        before = path.read_bytes()
        with pytest.raises(error) as caught:
            add_animations(path, given)
        assert words in str(caught.value) and str(path) in str(caught.value), caught.value
        assert path.read_bytes() == before
