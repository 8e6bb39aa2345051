"""The core's native channels as glTF samplers (formats.gltf.exact.native_sampler): CUBICSPLINE / LINEAR / STEP,
checked against the channel's own meaning between the keys with readers.sample_channel (the spec's formulas)."""

from __future__ import annotations

import numpy as np
import pytest
from fixtures import readers
from fixtures.native import FLOAT32_TIMES, Easing, dense, make_channel, meaning

from canned_animations.formats.gltf import exact


def test_every_piece_kind_plays_the_channel_between_the_keys():
    channel = make_channel()
    sampler = exact.native_sampler(channel)
    assert sampler.interpolation == "CUBICSPLINE" and not sampler.exact  # the sine and the elastic are dense
    assert 0 < sampler.fit_error <= exact.DENSE_TOLERANCE and sampler.unresolved == 0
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
    sampler = exact.native_sampler(channel)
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
    sampler = exact.native_sampler(channel)
    assert sampler is not None and not sampler.exact
    t = dense(channel, 960)
    error = np.abs(sampler.evaluate(t) - meaning(channel, t)).max()
    if easing.startswith("circ"):  # an infinite slope (its middle, its end): off by more over float32's last ticks
        assert 0 < sampler.unresolved < 1e-4
    else:
        assert sampler.unresolved == 0 and sampler.fit_error <= exact.DENSE_TOLERANCE
    assert error < FLOAT32_TIMES
    assert exact.native_sampler(channel, max_depth=1) is None  # too few bisections: the channel is sampled


def test_whole_channels_of_one_kind_use_that_interpolation():
    linear = make_channel(("linear",) * 4)
    sampler = exact.native_sampler(linear)
    assert sampler.interpolation == "LINEAR" and len(sampler) == 5 and sampler.in_tangents is None
    np.testing.assert_array_equal(sampler.times, linear.chain.times)
    step = make_channel(("step",) * 3)
    sampler = exact.native_sampler(step)
    assert sampler.interpolation == "STEP" and len(sampler) == 4
    t = dense(step)
    got = readers.sample_channel(sampler.times, sampler.output(), "STEP", t)
    np.testing.assert_allclose(got, meaning(step, t), atol=1e-6)
    with_a_step = make_channel(("linear", "step", "linear"))  # a jump: cubic pieces (straight ones) around it
    assert exact.native_sampler(with_a_step).interpolation == "CUBICSPLINE"
