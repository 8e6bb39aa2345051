"""Re-bake in place: a changed animation written over the avatar's baked actions as sampled keys, for the panel's
Live mode, which re-bakes on every step of a drag.

:func:`bake.bake_animation` makes the layout (both actions, the one not playing on a muted NLA track) and sets the
scene's frame. Calling it on every step would assign the actions and remake the NLA track each time, which makes
Blender rebuild the depsgraph's relations (50 ms a step with 1,000 key markers in the scene, a fifth of that without
them) and jumps the playhead to the first frame. Where the avatar holds the layout a sampled bake of the same frames
and loop left (:func:`baked_layout`), :func:`rebake` writes the new samples into the same F-curves (one
``foreach_set`` per channel) and touches nothing else; in every other case it is ``bake_animation``.
"""

from __future__ import annotations

import bpy

from ..core import animation as core_animation
from ..core import motion as core_motion
from . import bake, compat, keys

#: The scene's frame rate may differ from the animation's by this (frames per second) and still be the same.
FPS_TOL = 1e-6


def channels(rotation_mode: str) -> tuple[tuple[str, int], ...]:
    """The channels a sampled bake writes on an object in ``rotation_mode``, with their sizes: location, the mode's
    rotation path and scale (10 F-curves per action for a quaternion or axis-angle object, 9 for an Euler one)."""
    return (("location", 3), (keys.rotation_path(rotation_mode), keys.rotation_width(rotation_mode)), ("scale", 3))


def rebake(
    motion: core_motion.Motion | core_animation.Animation,
    *,
    scene: bpy.types.Scene,
    obj: bpy.types.Object,
    samples: dict | None = None,
) -> tuple[bake.BakeResult, bool]:
    """Bake ``motion`` onto ``obj`` as sampled keys: ``(result, in_place)``, in place (the same actions, F-curves,
    NLA track and current frame) when :func:`baked_layout` finds the layout to keep, else by
    :func:`bake.bake_animation`. ``samples``: ``motion.sample_frames()`` when the caller has it already."""
    motion = core_motion.of(motion)
    animation = motion.animation
    samples = samples if samples is not None else motion.sample_frames()
    actions = baked_layout(obj, animation, samples, scene=scene)
    if actions is None:
        result = bake.bake_animation(motion, scene=scene, obj=obj, key_mode="sampled", samples=samples)
        return result, False
    written = 0
    rotation = {"rotation_mode": obj.rotation_mode}
    rotation["rotation_reference"] = bake.rotation_reference(obj, float(samples["interpolating"].frame[0]))
    for variant, action in actions.items():
        values = keys.sampled_channels(samples[variant], **rotation)
        for path, array in values.items():
            written += keys.write_sampled(action, obj, path, samples[variant].frame, array, group=keys.GROUP)
        if animation.loop_mode == "cycle":
            bake.cycle_endlessly(action, obj)  # a spin's angles repeat with an offset of whole turns (or no longer)
        if action.get("canim_description") != animation.description:
            action["canim_description"] = animation.description
    frames = samples["interpolating"].frame
    result = bake.BakeResult(
        object=obj,
        actions=actions,
        samples=samples,
        keys_written=written,
        frame_range=(int(frames[0]), int(frames[-1])),
        key_mode="sampled",
        animation=animation,
        motion=motion,
    )
    return result, True


def baked_actions(obj: bpy.types.Object) -> dict:
    """``{variant: action}`` of the baked actions ``obj`` plays or holds on its ``canim.*`` NLA tracks."""
    adt = obj.animation_data
    if adt is None:
        return {}
    found = {}
    strips = [s for t in adt.nla_tracks if t.name.startswith(bake.TRACK_PREFIX) for s in t.strips]
    for action in [adt.action, *(strip.action for strip in strips)]:
        if action is not None and action.get(bake.VARIANT_PROPERTY) in core_animation.VARIANTS:
            found.setdefault(action[bake.VARIANT_PROPERTY], action)
    return found


def baked_layout(
    obj: bpy.types.Object, animation: core_animation.Animation, samples: dict, *, scene: bpy.types.Scene
) -> dict | None:
    """``{variant: action}`` when ``obj`` holds ``animation``'s two actions as a sampled bake of the same frames left
    them, so that writing ``samples`` into their F-curves is the whole re-bake; else None.

    Checked: each variant's action by its name, one playing and the other alone on its muted track, their
    F-curves for ``obj`` exactly the sampled channels with one LINEAR key per sample from the same first to the
    same last frame, the rotation's in the avatar's rotation mode (:func:`channels`: one changed since the bake
    needs another data path, so a full bake), a Cycles modifier on each exactly when the loop is a cycle, the
    actions' frame range and the scene's frame rate and range as a bake of ``samples`` sets them."""
    actions = baked_actions(obj)
    if set(actions) != set(core_animation.VARIANTS):
        return None
    adt = obj.animation_data
    if any(actions[v].name != animation.action_name(v) for v in core_animation.VARIANTS):
        return None
    parked = [v for v in core_animation.VARIANTS if actions[v] != adt.action]
    if len(parked) != 1 or not _parked_alone(adt, actions[parked[0]], parked[0]):
        return None
    first, last = core_motion.frames_of(animation)[0][[0, -1]]
    if tuple(actions["interpolating"].frame_range) != (float(first), float(max(last, first + 1))):
        return None
    if not all(_sampled_channels(actions[v], obj, samples[v], animation) for v in core_animation.VARIANTS):
        return None
    frames = samples["interpolating"].frame
    if (scene.frame_start, scene.frame_end) != (int(frames[0]), int(frames[-1])):
        return None
    if abs(scene.render.fps / scene.render.fps_base - animation.fps) > FPS_TOL:
        return None
    return {variant: actions[variant] for variant in core_animation.VARIANTS}


def _parked_alone(adt, action: bpy.types.Action, variant: str) -> bool:
    """``action`` is the only strip of the muted track ``canim.<variant>``, and no other ``canim.*`` track is there."""
    ours = [t for t in adt.nla_tracks if t.name.startswith(bake.TRACK_PREFIX)]
    if len(ours) != 1 or ours[0].name != bake.TRACK_PREFIX + variant or not ours[0].mute:
        return False
    return len(ours[0].strips) == 1 and ours[0].strips[0].action == action


def _sampled_channels(action: bpy.types.Action, obj: bpy.types.Object, samples, animation) -> bool:
    """The action's F-curves for ``obj`` are the sampled channels over ``samples``' frames (see
    :func:`baked_layout`)."""
    fcurves = compat.action_fcurves(action, obj)
    wanted = {(path, i) for path, size in channels(obj.rotation_mode) for i in range(size)}
    if len(fcurves) != len(wanted) or {(f.data_path, f.array_index) for f in fcurves} != wanted:
        return False
    n, first, last = len(samples.frame), float(samples.frame[0]), float(samples.frame[-1])
    cycle = animation.loop_mode == "cycle"
    for fcurve in fcurves:
        points = fcurve.keyframe_points
        if len(points) != n or points[0].co[0] != first or points[-1].co[0] != last:
            return False
        if points[0].interpolation != "LINEAR" or any(m.type == "CYCLES" for m in fcurve.modifiers) != cycle:
            return False
    return True
