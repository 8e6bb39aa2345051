"""Loop modes in Blender: a cycle plays on past its baked range (a Cycles modifier on every F-curve, the seam exact);
the other modes hold their baked cycles."""

from __future__ import annotations

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from canned_animations.blender import bake, compat  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.core import motion  # noqa: E402

#: Blender's float32 keys and evaluation keep these presets' values to this.
BLENDER_TOL = 1e-5


def load(name):
    return core_animation.load(core_animation.shipped_presets_dir() / f"{name}.json")


@pytest.mark.parametrize("key_mode", ["sampled", "exact"])
def test_a_cycle_plays_on_past_its_baked_range(scene, key_mode):
    animation = load("crawling_bug")
    assert animation.loop_mode == "cycle"
    result = bake.bake_animation(motion.compile(animation), scene=scene, key_mode=key_mode)
    first, last = result.frame_range
    period = last - first
    for action in result.actions.values():
        fcurves = compat.action_fcurves(action, result.object)
        assert fcurves and all(any(m.type == "CYCLES" for m in fc.modifiers) for fc in fcurves)
        for fc in fcurves:
            inside = np.array([fc.evaluate(f) for f in np.arange(first + 0.25, last, 7.5)])
            beyond = np.array([fc.evaluate(f + 2 * period) for f in np.arange(first + 0.25, last, 7.5)])
            np.testing.assert_allclose(beyond, inside, atol=BLENDER_TOL)


@pytest.mark.parametrize("name", ["crawling_bug_offset", "ping_pong_platform"])
def test_offset_and_ping_pong_bake_every_cycle_and_no_cycles_modifier(scene, name):
    animation = load(name)
    result = bake.bake_animation(motion.compile(animation), scene=scene)
    samples = result.samples["interpolating"]
    assert result.frame_range == (int(samples.frame[0]), int(samples.frame[-1]))
    assert samples.time[-1] == pytest.approx(animation.clip_end)
    action = result.actions["interpolating"]
    fcurves = {(fc.data_path, fc.array_index): fc for fc in compat.action_fcurves(action, result.object)}
    assert not any(m.type == "CYCLES" for fc in fcurves.values() for m in fc.modifiers)
    location = np.column_stack([[fcurves[("location", i)].evaluate(float(f)) for f in samples.frame] for i in range(3)])
    np.testing.assert_allclose(location, samples.location, atol=BLENDER_TOL)
