"""Every shipped preset bakes in real Blender to both actions, and Blender's own evaluation of them (``frame_set`` and
``matrix_world.decompose()``) reproduces the core's samples at every frame."""

from __future__ import annotations

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from canned_animations.blender import bake  # noqa: E402
from canned_animations.core import animation as anim  # noqa: E402
from canned_animations.core import library, motion, rotations  # noqa: E402

pytestmark = pytest.mark.blender

BLENDER_TOL = 1e-5  # Blender stores key values as float32: ~1e-7 relative on values of a few metres
PRESETS = anim.shipped_presets_dir()


def evaluated(obj, scene, frames) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The object's world location, rotation (wxyz) and scale at each frame, as Blender evaluates them."""
    location, rotation, scale = [], [], []
    for frame in frames:
        scene.frame_set(int(frame))
        loc, rot, sca = obj.matrix_world.decompose()
        location.append(tuple(loc))
        rotation.append((rot.w, rot.x, rot.y, rot.z))
        scale.append(tuple(sca))
    return np.array(location), np.array(rotation), np.array(scale)


@pytest.fixture
def fresh_scene():
    """A factory-fresh empty scene for each test (no objects, actions or frame left over from another)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    return bpy.context.scene


@pytest.mark.parametrize("key_mode", bake.KEY_MODES)
@pytest.mark.parametrize("name", sorted(library.SHIPPED))
def test_preset_bakes_and_blender_plays_the_core_samples(fresh_scene, name, key_mode):
    """Both key modes: one LINEAR key per frame, or (where the location is a cubic chain without easing) the chain's
    exact Bezier keys; either way Blender's F-curves must give the core's samples."""
    animation = anim.load(PRESETS / f"{name}.json")
    result = bake.bake_animation(animation, scene=fresh_scene, key_mode=key_mode)
    obj = result.object
    assert set(result.actions) == set(anim.VARIANTS)
    assert {a.name for a in result.actions.values()} == {f"{name}.interpolating", f"{name}.approximating"}
    expected = motion.sample(animation)
    assert (fresh_scene.frame_start, fresh_scene.frame_end) == (
        expected["interpolating"].frame[0],
        result.frame_range[1],
    )
    for variant in anim.VARIANTS:
        bake.set_playing(obj, variant)
        assert bake.playing_variant(obj) == variant
        samples = expected[variant]
        location, rotation, scale = evaluated(obj, fresh_scene, samples.frame)
        assert np.abs(location - samples.location).max() <= BLENDER_TOL, variant
        assert np.abs(scale - samples.scale).max() <= BLENDER_TOL, variant
        # q and -q are one rotation; compare as the angle between them
        angle = rotations.angle_between(rotation, samples.rotation)
        assert angle.max() <= BLENDER_TOL, variant
    # the two variants really differ in Blender too (through vs near the keys)
    bake.set_playing(obj, "interpolating")
    interpolating = evaluated(obj, fresh_scene, expected["interpolating"].frame)[0]
    bake.set_playing(obj, "approximating")
    approximating = evaluated(obj, fresh_scene, expected["approximating"].frame)[0]
    assert np.abs(interpolating - approximating).max() > 1e-3
