"""The glTF post-pass without Blender (formats.gltf_fixups): native channels as CUBICSPLINE / LINEAR / STEP samplers
(checked against the channel's own meaning between the keys, with readers.sample_channel, the spec's formulas), the
sampler replacement on a hand-made GLB (compaction, the check against the exported samples, refusals) and the
rotation fix-up on CUBICSPLINE and STEP samplers."""

from __future__ import annotations

import numpy as np
import pytest
from fixtures import readers
from fixtures.native import native_channel

from canned_animations.core import easing as core_easing
from canned_animations.formats import gltf_fixups

Easing = core_easing.Easing
KINDS = ("curve", "linear", "step", "eased", "curve", "eased", "eased", "eased", "eased", "step", "eased", "linear")
EASINGS = {
    3: Easing("quad_in"),  # a cubic: exact
    5: Easing("sine_in_out"),  # no cubic: dense
    6: Easing("back_out", overshoot=2.5),  # a cubic: exact
    7: Easing("bounce_out"),  # four parabolas: exact between their joints
    8: Easing("elastic_out", period=0.25),  # no cubic, and its resting end jumps by amplitude * 2^-10
    10: Easing("ease_in_out"),  # v1: two cubic halves
}


#: What the samplers may be off by: float32 values and key times (a key time float32 does not hold is up to half a
#: tick off, which moves a curve by its velocity times that: these random channels move at up to ~30 m/s).
FLOAT32_TIMES = 5e-6


def make_channel(kinds=KINDS, easings=None, *, seed=3, grid=24):
    """A NativeChannel as the core builds one: a Catmull-Rom chain whose linear and eased pieces lie on the chord
    (P1, P2 at its thirds) and whose steps hold their start. Key times on multiples of 1 / ``grid`` s (whole frames
    at 24 fps: most of them are no float32)."""
    rng = np.random.default_rng(seed)
    easings = EASINGS if easings is None else easings
    n = len(kinds)
    times = np.concatenate([[0], np.cumsum(np.round(rng.uniform(0.5, 1.5, n) * grid))]) / grid  # k / grid exactly
    points = rng.normal(size=(n + 1, 3))
    return native_channel(times, points, kinds, easings)


def meaning(channel, t):
    """What the channel means at ``t``: the chain's cubic (curve, linear), P0 held until the next key's time (step),
    p0 + change * easing(u) (eased); the last key's value from its time on."""
    chain = channel.chain
    t = np.clip(t, chain.times[0], chain.times[-1])
    out = np.array(chain.evaluate(t))
    cps = chain.control_points
    piece = np.clip(np.searchsorted(chain.times, t, side="right") - 1, 0, len(channel.kinds) - 1)
    for i, kind in enumerate(channel.kinds):
        mask = piece == i
        u = (t[mask] - chain.times[i]) / (chain.times[i + 1] - chain.times[i])
        if kind == "step":
            out[mask] = np.where((u >= 1.0)[:, None], cps[i, 3], cps[i, 0])
        elif kind == "eased":
            out[mask] = cps[i, 0] + (cps[i, 3] - cps[i, 0]) * channel.easings[i](u)[:, None]
    return out


def dense(channel, per_second=240):
    return np.arange(0, round(channel.chain.times[-1] * per_second) + 1) / per_second


def test_every_piece_kind_plays_the_channel_between_the_keys():
    channel = make_channel()
    sampler = gltf_fixups.native_sampler(channel)
    assert sampler.interpolation == "CUBICSPLINE" and not sampler.exact  # the sine and the elastic are dense
    assert 0 < sampler.fit_error <= gltf_fixups.DENSE_TOLERANCE and sampler.unresolved == 0
    # both steps' ends and the elastic's resting end: each a jump over one float32 tick before the key
    assert sampler.jumps == 3
    t = dense(channel)
    want = meaning(channel, t)
    got = readers.sample_channel(sampler.times.astype(np.float32), sampler.output(), "CUBICSPLINE", t)
    assert np.abs(got - want).max() < FLOAT32_TIMES
    np.testing.assert_allclose(sampler.evaluate(t), got, atol=1e-12)  # its own evaluator is the spec's
    keys = channel.chain.times  # at each key time the key's value (a step shows the next pose at its end)
    np.testing.assert_allclose(sampler.evaluate(keys), meaning(channel, keys), atol=1e-6)


@pytest.mark.parametrize(
    "easing", ["quad_in", "cubic_out", "ease_in_out", "smoothstep", "back_in_out", "bounce_in_out", "bounce_in"]
)
def test_easings_that_are_cubics_are_exact_with_a_key_per_stretch(easing):
    channel = make_channel(("curve", "eased", "curve"), {1: Easing(easing)})
    sampler = gltf_fixups.native_sampler(channel)
    breaks = {"quad_in": 0, "cubic_out": 0, "ease_in_out": 1, "smoothstep": 0, "back_in_out": 1}.get(easing, None)
    assert sampler.exact and sampler.fit_error == 0.0 and sampler.jumps == 0
    if breaks is not None:
        assert len(sampler) == 4 + breaks
    t = dense(channel, 960)
    assert np.abs(sampler.evaluate(t) - meaning(channel, t)).max() < FLOAT32_TIMES


@pytest.mark.parametrize("easing", ["sine_in", "expo_out", "quart_in_out", "circ_in", "elastic_in", "circ_in_out"])
def test_other_easings_are_denser_cubics_within_the_tolerance(easing):
    # key times float32 holds: circ's infinite slope at a key, read at a time float32 rounds, would be off
    channel = make_channel(("linear", "eased", "linear"), {1: Easing(easing)}, grid=8)
    sampler = gltf_fixups.native_sampler(channel)
    assert sampler is not None and not sampler.exact
    t = dense(channel, 960)
    error = np.abs(sampler.evaluate(t) - meaning(channel, t)).max()
    if easing.startswith("circ"):  # an infinite slope (its middle, its end): off by more over float32's last ticks
        assert 0 < sampler.unresolved < 1e-4
    else:
        assert sampler.unresolved == 0 and sampler.fit_error <= gltf_fixups.DENSE_TOLERANCE
    assert error < FLOAT32_TIMES
    assert gltf_fixups.native_sampler(channel, max_depth=1) is None  # too few bisections: the channel is sampled


def test_whole_channels_of_one_kind_use_that_interpolation():
    linear = make_channel(("linear",) * 4)
    sampler = gltf_fixups.native_sampler(linear)
    assert sampler.interpolation == "LINEAR" and len(sampler) == 5 and sampler.in_tangents is None
    np.testing.assert_array_equal(sampler.times, linear.chain.times)
    step = make_channel(("step",) * 3)
    sampler = gltf_fixups.native_sampler(step)
    assert sampler.interpolation == "STEP" and len(sampler) == 4
    t = dense(step)
    got = readers.sample_channel(sampler.times, sampler.output(), "STEP", t)
    np.testing.assert_allclose(got, meaning(step, t), atol=1e-6)
    with_a_step = make_channel(("linear", "step", "linear"))  # a jump: cubic pieces (straight ones) around it
    assert gltf_fixups.native_sampler(with_a_step).interpolation == "CUBICSPLINE"


def test_cubicspline_output_and_y_up():
    sampler = gltf_fixups.native_sampler(make_channel(("curve", "curve")))
    out = sampler.output()
    assert out.dtype == np.float32 and out.shape == (3 * len(sampler), 3)
    np.testing.assert_array_equal(out[1::3], sampler.values.astype(np.float32))
    np.testing.assert_array_equal(out[0::3], sampler.in_tangents.astype(np.float32))
    y_up = sampler.mapped(gltf_fixups.Y_UP["translation"])
    np.testing.assert_array_equal(y_up.values, readers.y_up(sampler.values))
    np.testing.assert_array_equal(y_up.out_tangents, readers.y_up(sampler.out_tangents))
    np.testing.assert_array_equal(sampler.mapped(gltf_fixups.Y_UP["scale"]).values, readers.y_up_scale(sampler.values))
    with pytest.raises(ValueError, match="strictly increasing"):
        gltf_fixups.NativeSampler("LINEAR", [0.0, 0.0], [[0.0], [1.0]])
    with pytest.raises(ValueError, match="tangents"):
        gltf_fixups.NativeSampler("CUBICSPLINE", [0.0, 1.0], [[0.0], [1.0]])


# --------------------------------------------------------------------------------------------------------------------
# Replacing samplers in a file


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
    rotation = gltf_fixups.NativeSampler("LINEAR", frames / fps, xyzw)
    translation = gltf_fixups.native_sampler(channel).mapped(gltf_fixups.Y_UP["translation"])
    clip = {("toy", "translation"): translation, ("toy", "rotation"): rotation}
    return {"toy.interpolating": clip, "toy.approximating": dict(clip)}


def test_add_animations_appends_the_clips_as_the_samplers_say(tmp_path):
    channel = make_channel()
    path = readers.write_glb(tmp_path / "toy.glb", *toy_glb())
    clips = toy_clips(channel)
    gltf_fixups.add_animations(path, clips)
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
    assert gltf_fixups.fix_glb(path).flipped_samples == 0 and readers.load_glb(path)[1] == before


def test_add_animations_refuses_what_it_cannot_place_and_leaves_the_file(tmp_path):
    clips = toy_clips(make_channel())
    translation = clips["toy.interpolating"][("toy", "translation")]
    rotation = clips["toy.interpolating"][("toy", "rotation")]
    external = toy_glb()[0] | {"buffers": [{"byteLength": 4, "uri": "data.bin"}]}
    cases = [
        (toy_glb(nodes=("other",)), clips, gltf_fixups.GlbFixupError, "toy: not exactly one node of that name"),
        (toy_glb(nodes=("toy", "toy")), clips, gltf_fixups.GlbFixupError, "toy: not exactly one node"),
        ((external, b""), clips, gltf_fixups.GlbFixupError, "not all in the GLB's BIN chunk"),
        (toy_glb(), {"toy.x": {("toy", "rotation"): translation}}, ValueError, "a 3-wide sampler"),
        (toy_glb(), {"toy.x": {("toy", "weights"): rotation}}, ValueError, "toy.x / toy / weights"),
    ]
    for i, ((doc, binary), given, error, words) in enumerate(cases):
        path = readers.write_glb(tmp_path / f"case{i}.glb", doc, binary)
        before = path.read_bytes()
        with pytest.raises(error) as caught:
            gltf_fixups.add_animations(path, given)
        assert words in str(caught.value) and str(path) in str(caught.value), caught.value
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
    report = gltf_fixups.fix_glb(path)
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
    with pytest.raises(gltf_fixups.GlbFixupError, match="not 3 × 3"):
        gltf_fixups.fix_glb(path)


# --------------------------------------------------------------------------------------------------------------------
# Merging animations: one clip for several objects


def staggered_glb(tmp_path):
    """A file as Blender's exporter writes an animation applied to nodes ``a`` and ``b`` (one animation per object and
    variant, named ``walk.<object>.<variant>``; ``b`` starts 0.25 s later and has fewer keys) with another animation
    ``idle`` between them."""
    path = readers.write_glb(tmp_path / "walk.glb", *toy_glb(nodes=("a", "b")))
    rng = np.random.default_rng(5)

    def clip(node, start, frames):
        times = start + np.arange(frames) / 24
        angle = np.linspace(0.0, 1.0, frames)
        xyzw = np.column_stack([np.sin(angle / 2), 0 * angle, 0 * angle, np.cos(angle / 2)])
        return {
            (node, "translation"): gltf_fixups.NativeSampler("LINEAR", times, rng.normal(size=(frames, 3))),
            (node, "rotation"): gltf_fixups.NativeSampler("LINEAR", times, xyzw),
        }

    clips = {
        "walk.a.interpolating": clip("a", 0.0, 20),
        "idle": {("a", "scale"): gltf_fixups.NativeSampler("STEP", [0.0, 1.0], np.ones((2, 3)))},
        "walk.b.interpolating": clip("b", 0.25, 14),
        "walk.a.approximating": clip("a", 0.0, 21),
        "walk.b.approximating": clip("b", 0.25, 15),
    }
    gltf_fixups.add_animations(path, clips)
    return path


WALK_GROUPS = {
    "walk.interpolating": ["walk.a.interpolating", "walk.b.interpolating"],
    "walk.approximating": ["walk.a.approximating", "walk.b.approximating"],
}


def test_merge_animations_makes_one_clip_per_group_with_every_channel(tmp_path):
    path = staggered_glb(tmp_path)
    before = readers.animations(*readers.load_glb(path))
    gltf_fixups.merge_animations(path, WALK_GROUPS)
    doc, binary = readers.load_glb(path)
    # each group where its first animation was; the others keep their places
    assert [a["name"] for a in doc["animations"]] == ["walk.interpolating", "idle", "walk.approximating"]
    after = readers.animations(doc, binary)
    for new, olds in WALK_GROUPS.items():
        want = {key: channel for old in olds for key, channel in before[old].items()}
        assert sorted(after[new]) == sorted(want)  # a and b, translation and rotation
        for key, (times, values, interpolation) in want.items():  # each channel reads its own sampler
            got_times, got_values, got_interpolation = after[new][key]
            assert got_interpolation == interpolation
            np.testing.assert_array_equal(got_times, times)
            np.testing.assert_array_equal(got_values, values)
        assert len(doc["animations"][list(after).index(new)]["samplers"]) == 4
    times, values, interpolation = after["idle"][("a", "scale")]
    was_times, was_values, _ = before["idle"][("a", "scale")]
    assert interpolation == "STEP" and np.array_equal(times, was_times) and np.array_equal(values, was_values)
    if readers.gltf_validator_dir() is not None:
        issues = readers.validate_gltf(path)["issues"]
        assert (issues["numErrors"], issues["numWarnings"]) == (0, 0), issues["messages"]
    assert gltf_fixups.fix_glb(path).animation_order == ("walk.interpolating", "walk.approximating", "idle")


def test_merge_animations_renames_a_single_animation(tmp_path):
    path = staggered_glb(tmp_path)
    gltf_fixups.merge_animations(path, {"still": ["idle"]})
    names = [a["name"] for a in readers.load_glb(path)[0]["animations"]]
    assert names[:3] == ["walk.a.interpolating", "still", "walk.b.interpolating"] and len(names) == 5


def test_merge_animations_refuses_and_leaves_the_file(tmp_path):
    path = staggered_glb(tmp_path)
    doc, binary = readers.load_glb(path)
    doubled = doc | {"animations": doc["animations"] + doc["animations"][:1]}  # two animations of one name
    twice = readers.write_glb(tmp_path / "twice.glb", doubled, binary)
    cases = [
        (path, {"walk.interpolating": ["walk.a.interpolating", "run.b"]}, gltf_fixups.GlbFixupError,
         "'run.b': not exactly one animation of that name"),
        (twice, {"walk.interpolating": ["walk.a.interpolating"]}, gltf_fixups.GlbFixupError,
         "'walk.a.interpolating': not exactly one animation"),
        (path, {"x": ["idle"], "y": ["idle"]}, ValueError, "animation 'idle': listed for 'x' and 'y'"),
        (path, {"x": []}, ValueError, "merge into 'x': give a list of animation names"),
        (path, {"x": "idle"}, ValueError, "merge into 'x': give a list of animation names"),
        (path, {"idle": ["walk.a.interpolating"]}, gltf_fixups.GlbFixupError,
         "'idle': already the name of an animation not merged"),
        (path, {"walk.a": ["walk.a.interpolating", "walk.a.approximating"]}, gltf_fixups.GlbFixupError,
         "'walk.a.approximating' and 'walk.a.interpolating' both animate node 'a' translation"),
    ]  # fmt: skip
    for target, groups, error, words in cases:
        before = target.read_bytes()
        with pytest.raises(error) as caught:
            gltf_fixups.merge_animations(target, groups)
        assert words in str(caught.value) and str(target) in str(caught.value), caught.value
        assert target.read_bytes() == before
