"""Per-key tangents ``auto_clamped`` and ``vector`` (format 3): a key list typed in the panel and the same keys
keyframe_insert-ed in Blender (BEZIER, AUTO_CLAMPED, the F-curve's default auto smoothing; VECTOR set on some keys)
give the same curve, compared at every quarter frame against Blender's own ``fcurve.evaluate``; the exact bake writes
them as Blender's keys of those handle types."""

from __future__ import annotations

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from canned_animations.blender import compat  # noqa: E402
from canned_animations.core import motion as core_motion  # noqa: E402
from canned_animations.ui import preset_conversion  # noqa: E402

pytestmark = pytest.mark.blender

FPS = 24
#: Relative to the curve's largest value (Blender computes in float32, the panel holds float32 times and values).
REL_TOL = 1e-6
FRAMES = (1, 7, 16, 22, 35, 41)
LOCATIONS = ((0.0, 0.0, 0.0), (1.5, 2.0, -0.5), (1.7, -1.0, 2.5), (4.0, -1.2, 2.4), (2.0, 3.0, 0.0), (2.1, 3.5, 1.0))


def blender_keys(scene, vector: set[int]):
    """The keys keyframe_insert-ed (Blender's defaults), keys ``vector`` then given VECTOR handles."""
    obj = bpy.data.objects.new("Keyed", None)
    scene.collection.objects.link(obj)
    for frame, location in zip(FRAMES, LOCATIONS, strict=True):
        obj.location = location
        obj.keyframe_insert("location", frame=frame)
    curves = [fc for fc in compat.action_fcurves(obj.animation_data.action, obj) if fc.data_path == "location"]
    for fcurve in curves:
        for i in vector:
            point = fcurve.keyframe_points[i]
            point.handle_left_type = point.handle_right_type = "VECTOR"
        fcurve.update()
    return obj, sorted(curves, key=lambda fc: fc.array_index)


def panel_keys(canim, tangents: list[str]):
    canim.fps = FPS
    for frame, location, tangent in zip(FRAMES, LOCATIONS, tangents, strict=True):
        key = canim.keys.add()
        key.time = frame / FPS
        key.location = location
        key.tangent = tangent  # the user's choice: marked given


def evaluate(curves, frames) -> np.ndarray:
    return np.array([[fc.evaluate(f) for fc in curves] for f in frames])


def assert_same_curve(got, want, where):
    off = np.abs(got - want).max() / np.abs(want).max()
    assert off <= REL_TOL, f"{where}: {off:.3g} of the curve's size apart"


@pytest.mark.parametrize(
    "vector", [set(), {2}, {0, 3, 5}, set(range(len(FRAMES)))], ids=["auto_clamped", "one_vector", "mixed", "vector"]
)
def test_panel_keys_with_blenders_tangents_are_blenders_curve(canim, vector):
    scene = canim.id_data
    scene.render.fps = FPS
    obj, curves = blender_keys(scene, vector)
    tangents = ["vector" if i in vector else "auto_clamped" for i in range(len(FRAMES))]
    panel_keys(canim, tangents)
    data = preset_conversion.settings_to_dict(canim)
    assert data["version"] == 3 and [k["tangent"] for k in data["keys"]] == tangents
    quarter = np.arange(FRAMES[0], FRAMES[-1] + 1e-9, 0.25)
    want = evaluate(curves, quarter)
    motion = core_motion.compile(preset_conversion.animation_from_settings(canim))
    got = motion.sample(quarter / FPS)["interpolating"].location
    assert_same_curve(got, want, "the panel's motion")

    canim.avatar = obj
    canim.key_mode = "exact"
    assert bpy.ops.canim.bake() == {"FINISHED"}
    baked = [fc for fc in compat.action_fcurves(obj.animation_data.action, obj) if fc.data_path == "location"]
    baked = sorted(baked, key=lambda fc: fc.array_index)
    assert_same_curve(evaluate(baked, quarter), want, "the exact bake")
    types = [p.handle_left_type for p in baked[0].keyframe_points]
    assert types == [t.upper() for t in tangents]
    assert all(fc.auto_smoothing == "CONT_ACCEL" for fc in baked)


def test_other_tangents_beside_blenders_keep_their_hermite_pieces(canim):
    """Keys with the family's tangent (Catmull-Rom) next to auto_clamped ones: FREE handles at thirds, so the bake
    and the motion agree, and a segment between two family keys is the family's own piece."""
    scene = canim.id_data
    scene.render.fps = FPS
    panel_keys(canim, ["auto", "auto", "auto", "auto_clamped", "auto", "vector"])
    animation = preset_conversion.animation_from_settings(canim)
    motion = core_motion.compile(animation)
    quarter = np.arange(FRAMES[0], FRAMES[-1] + 1e-9, 0.25)
    got = motion.sample(quarter / FPS)["interpolating"].location
    family = core_motion.compile(
        preset_conversion.core_animation.from_dict(
            {**preset_conversion.settings_to_dict(canim), "keys": [dict(k) for k in _without_tangents(canim)]},
            source="test",
        )
    )
    inside = quarter <= FRAMES[2]  # keys 1 to 3: their segments lie between family keys
    plain = family.sample(quarter / FPS)["interpolating"].location
    # up to Blender's key snap (a key's own value within 1e-4 frames of it, with the panel's float32 key times)
    np.testing.assert_allclose(got[inside], plain[inside], rtol=0, atol=1e-6)
    assert np.abs(got - plain).max() > 1e-3  # the Blender tangents change the rest
    obj = bpy.data.objects.new("Avatar", None)
    scene.collection.objects.link(obj)
    canim.avatar, canim.key_mode = obj, "exact"
    assert bpy.ops.canim.bake() == {"FINISHED"}
    baked = sorted(
        (fc for fc in compat.action_fcurves(obj.animation_data.action, obj) if fc.data_path == "location"),
        key=lambda fc: fc.array_index,
    )
    assert_same_curve(evaluate(baked, quarter), got, "the exact bake")


def _without_tangents(canim):
    data = preset_conversion.settings_to_dict(canim)
    for key in data["keys"]:
        key.pop("tangent", None)
    return data["keys"]


# --------------------------------------------------------------------------------------------------------------------
# Weighted (free-length) handles typed in the panel


def test_weighted_handles_in_the_panel_are_blenders_free_handles(canim):
    """Keys keyframe_insert-ed with key 3's handles then made FREE and dragged far (uneven lengths), against the same
    keys typed in the panel (auto_clamped) with key 3's weighted handles: the same curve at every quarter frame."""
    scene = canim.id_data
    scene.render.fps = FPS
    obj, curves = blender_keys(scene, set())
    lengths = (4.0, 9.0)  # frames before / after key 3 (the neighbouring segments are 9 and 6 frames long)
    offsets = ((-0.8, 0.4, -1.5), (0.3, 1.0, 2.0))  # metres from the key
    frame, location = FRAMES[2], LOCATIONS[2]
    for j, fcurve in enumerate(curves):
        point = fcurve.keyframe_points[2]
        point.handle_left_type = point.handle_right_type = "FREE"
        point.handle_left = (frame - lengths[0], location[j] + offsets[0][j])
        point.handle_right = (frame + lengths[1], location[j] + offsets[1][j])
        fcurve.update()
    quarter = np.arange(FRAMES[0], FRAMES[-1] + 1e-9, 0.25)
    want = evaluate(curves, quarter)

    panel_keys(canim, ["auto_clamped"] * len(FRAMES))
    before = core_motion.compile(preset_conversion.animation_from_settings(canim))
    key = canim.keys[2]
    key.use_handles = True  # starts from the curve's own handles: nothing moves
    after = core_motion.compile(preset_conversion.animation_from_settings(canim))
    t = quarter / FPS
    np.testing.assert_allclose(
        after.sample(t)["interpolating"].location, before.sample(t)["interpolating"].location, atol=1e-6
    )
    key.handle_left_time, key.handle_right_time = lengths[0] / FPS, lengths[1] / FPS
    key.handle_left, key.handle_right = offsets
    data = preset_conversion.settings_to_dict(canim)
    assert (
        data["version"] == 3 and [c["keys"][2]["handle_left_type"] for c in data["curves"]["location"]] == ["free"] * 3
    )
    assert all("tangent" not in k for k in data["keys"])  # folded into the location's F-curves
    motion = core_motion.compile(preset_conversion.animation_from_settings(canim))
    assert_same_curve(motion.sample(t)["interpolating"].location, want, "the panel's weighted handles")
    off = np.abs(before.sample(t)["interpolating"].location - want).max()
    assert off > 0.05  # the handles matter

    canim.avatar, canim.key_mode = bpy.data.objects.new("Avatar", None), "exact"
    scene.collection.objects.link(canim.avatar)
    assert bpy.ops.canim.bake() == {"FINISHED"}
    baked = sorted(
        (
            fc
            for fc in compat.action_fcurves(canim.avatar.animation_data.action, canim.avatar)
            if fc.data_path == "location"
        ),
        key=lambda fc: fc.array_index,
    )
    assert_same_curve(evaluate(baked, quarter), want, "the exact bake of the weighted handles")
    assert baked[0].keyframe_points[2].handle_right_type == "FREE"

    canim.keys[1].easing = "ease_in"  # the location is F-curves: no per-key easing with them
    with pytest.raises(RuntimeError, match=r"cannot bake: key 2\.easing: the weighted handles of key 3 make"):
        bpy.ops.canim.bake()


def test_weighted_handles_are_markers_the_user_drags_in_the_viewport(canim):
    """With the guides shown, each weighted handle's end is a selectable marker; moving it (as G does: the depsgraph
    handler reads it) moves the key's handle end, and the preset's F-curve handle with it."""
    from canned_animations.blender import guides

    scene = canim.id_data
    scene.render.fps = FPS
    panel_keys(canim, ["auto"] * len(FRAMES))
    key = canim.keys[2]
    key.use_handles = True
    key.handle_right = (0.5, 0.5, 0.0)
    canim.show_guides = True
    handles = [o for o in guides.guides_collection(scene).objects if guides.HANDLE_PROPERTY in o]
    assert sorted(o[guides.HANDLE_PROPERTY] for o in handles) == ["2.left", "2.right"]
    right = next(o for o in handles if o[guides.HANDLE_PROPERTY] == "2.right")
    np.testing.assert_allclose(tuple(right.location), np.add(LOCATIONS[2], (0.5, 0.5, 0.0)), atol=1e-6)
    assert not right.hide_select and guides.is_guide(right)
    right.location = (LOCATIONS[2][0] + 1.0, LOCATIONS[2][1] - 2.0, LOCATIONS[2][2] + 0.25)
    bpy.context.view_layer.update()  # the depsgraph handler reads the drag
    np.testing.assert_allclose(tuple(key.handle_right), (1.0, -2.0, 0.25), atol=1e-6)
    data = preset_conversion.settings_to_dict(canim)
    handle = [c["keys"][2]["handle_right"][1] for c in data["curves"]["location"]]
    np.testing.assert_allclose(handle, np.add(LOCATIONS[2], (1.0, -2.0, 0.25)), atol=1e-6)
    key.use_handles = False
    canim.show_guides = False
    canim.show_guides = True
    assert not [o for o in guides.guides_collection(scene).objects if guides.HANDLE_PROPERTY in o]
