"""Bake a compiled :class:`~canned_animations.core.motion.Motion` into Blender: both actions on the avatar.

The one code path shared by the panel's operator and the headless scripts. Nothing about curves or rotations is
computed here: the core samples, this module writes keys.

Layout after a bake (what the exporters rely on):
- the avatar plays ``<name>.interpolating`` as its active action, its rotation keyed in its own rotation mode: an
  avatar we create is QUATERNION (``rotation_quaternion`` keys), an artist's object keeps its Euler order
  (``rotation_euler``) or AXIS_ANGLE (``rotation_axis_angle``), the angles continuous and starting next to what the
  object showed at the first frame;
- ``<name>.approximating`` is a strip on a **muted** NLA track ``canim.approximating``, so both are saved and exported;
- both actions have a fake user; re-baking rewrites their F-curves in place (never stacks new actions or tracks);
- an action the object played before that is not ours gets a fake user (it is unassigned, never lost on save).
"""

from __future__ import annotations

from dataclasses import dataclass

import bpy
import numpy as np

from ..core import animation as core_animation
from ..core import motion as core_motion
from . import compat, keys
from .avatar import AVATAR_PROPERTY, create_avatar, find_avatar
from .keys import KEY_MODES

TRACK_PREFIX = "canim."
VARIANT_PROPERTY = "canim_variant"
#: A cycle's Euler or axis-angle channel whose last key differs from its first by whole turns, each angle to this
#: (radians; float32 keys of angles up to a hundred turns are at most ~5e-5 off), repeats with that offset. A branch
#: change over the loop leaves an angle π off: far from it.
TURN_TOL = 1e-4


@dataclass
class BakeResult:
    object: bpy.types.Object
    actions: dict  # variant -> bpy.types.Action
    samples: dict  # variant -> core Samples
    keys_written: int
    frame_range: tuple[int, int]
    key_mode: str
    animation: core_animation.Animation | None = None  # what was baked
    motion: core_motion.Motion | None = None  # its curves (plots and guides draw them)
    # "variant.channel" entries ("interpolating.scale") written sampled although exact keys were asked for
    sampled_fallback: tuple[str, ...] = ()

    def summary(self) -> str:
        frames = self.frame_range[1] - self.frame_range[0] + 1
        names = " and ".join(a.name for a in self.actions.values())
        note = f" (sampled, no exact keys: {', '.join(self.sampled_fallback)})" if self.sampled_fallback else ""
        return f"baked {names} on {self.object.name}: {self.keys_written} keys, {frames} frames{note}"


def bake_animation(
    motion: core_motion.Motion | core_animation.Animation,
    *,
    scene: bpy.types.Scene | None = None,
    obj: bpy.types.Object | None = None,
    key_mode: str = "sampled",
    avatar_shape: str | None = None,
    samples: dict | None = None,
) -> BakeResult:
    """Make (or replace) both actions of ``motion`` (an animation is compiled here) on ``obj`` (default: the scene's
    avatar of this animation, created if missing) and set the scene's fps and frame range; ``samples``:
    ``motion.sample_frames()`` when the caller has it already. Returns what was made."""
    if key_mode not in KEY_MODES:
        raise ValueError(f"key mode must be one of {', '.join(KEY_MODES)}, got {key_mode!r}")
    scene = scene or bpy.context.scene
    motion = core_motion.of(motion)
    animation = motion.animation
    samples = samples if samples is not None else motion.sample_frames()

    if obj is None:
        obj = find_avatar(scene, animation.name)
    if obj is None:
        obj = create_avatar(
            scene,
            shape=avatar_shape or animation.avatar_shape,
            size=animation.avatar_size,
            name=f"{animation.name}_avatar",
        )
    obj[AVATAR_PROPERTY] = animation.name
    mode = obj.rotation_mode  # kept: an avatar we create is QUATERNION, an artist's object keeps its own
    first = float(samples["interpolating"].frame[0])
    rotation = {"rotation_mode": mode, "rotation_reference": rotation_reference(obj, first)}

    actions = {}
    total = 0
    fallback = {}  # variant -> its "variant.channel" entries
    adt = obj.animation_data or obj.animation_data_create()
    _keep_own_action(adt)
    # Each action is written while assigned to the avatar, so that its slot is the avatar's.
    for variant in reversed(core_animation.VARIANTS):  # approximating first: interpolating ends up active
        action = _ensure_action(animation.action_name(variant), variant, animation)
        compat.assign_action(obj, action)
        fps = samples[variant].fps
        artist = motion.artist_channels(variant) if key_mode == "exact" else {}
        native = _native_channels(motion, variant, fps, skip=artist) if key_mode == "exact" else {}
        fallback[variant] = [
            f"{variant}.{name}" for name, value in native.items() if value is None and name not in artist
        ]
        total += keys.write_samples(
            action, obj, samples[variant], key_mode=key_mode, native=native, fps=fps, artist=artist, **rotation
        )
        if animation.loop_mode == "cycle":
            cycle_endlessly(action, obj)
        actions[variant] = action
    actions = {variant: actions[variant] for variant in core_animation.VARIANTS}
    remove_our_tracks(obj)  # after set_playing the other variant's track may exist: a bake always starts clean
    park_on_muted_track(obj, actions["approximating"], "approximating")
    compat.assign_action(obj, actions["interpolating"])
    adt.action_extrapolation = "HOLD"

    first, last = int(samples["interpolating"].frame[0]), int(samples["interpolating"].frame[-1])
    _set_scene_timing(scene, animation.fps, first, last)
    scene.frame_set(first)
    return BakeResult(
        object=obj,
        actions=actions,
        samples=samples,
        keys_written=total,
        frame_range=(first, last),
        key_mode=key_mode,
        animation=animation,
        motion=motion,
        sampled_fallback=tuple(entry for variant in core_animation.VARIANTS for entry in fallback[variant]),
    )


def _keep_own_action(adt: bpy.types.AnimData) -> None:
    """The object's own action (not one of ours), which the bake unassigns, gets a fake user: an action without
    users is not saved, so an artist's action baked over (keys from an action, an animated avatar) would be lost."""
    action = adt.action
    if action is not None and action.library is None and VARIANT_PROPERTY not in action:
        action.use_fake_user = True


def _native_channels(motion: core_motion.Motion, variant: str, fps: float, *, skip=()) -> dict:
    """``{"location": NativeChannel | None, "scale": ...}`` of ``variant``: the channels written as exact keys; None
    for those sampled (the core's choice, or an easing Blender does not have) and for those in ``skip`` (the
    artist's own F-curves, written as they are)."""
    return {
        name: None if name in skip or channel is None or keys.native_problem(channel, fps, name) else channel
        for name, channel in motion.native_channels(variant).items()
    }


def rotation_reference(obj: bpy.types.Object, frame: float) -> np.ndarray | None:
    """What the baked rotation's first frame stays next to: ``obj``'s raw Euler or axis-angle value at ``frame`` (its
    playing action's F-curves there, else its own value), so that an artist's object keeps its turns and a re-bake
    starts where the last one did, wherever the playhead is. None for a quaternion object (its samples as they are)."""
    mode = obj.rotation_mode
    if mode == "QUATERNION":
        return None
    path = keys.rotation_path(mode)
    value = np.array(getattr(obj, path), dtype=np.float64)
    adt = obj.animation_data
    if adt is not None and adt.action is not None:
        for fcurve in compat.action_fcurves(adt.action, obj):
            if fcurve.data_path == path and fcurve.array_index < len(value) and len(fcurve.keyframe_points):
                value[fcurve.array_index] = fcurve.evaluate(frame)
    return value


def cycle_endlessly(action: bpy.types.Action, obj: bpy.types.Object) -> None:
    """A Cycles modifier on every F-curve: the loop plays on past the baked cycles on the timeline (the keys' range
    repeats, and a loop's last key is its seam, so the seam is exact). Exporters sample the baked range only.

    An angle that ends whole turns from where it started (a spin's Euler angle, 2π on) repeats with that offset
    (REPEAT_OFFSET): the angles go on turning instead of jumping back a turn at the seam."""
    fcurves = compat.action_fcurves(action, obj)
    offset = _turning_curves(fcurves)
    for fcurve in fcurves:
        cycles = next((m for m in fcurve.modifiers if m.type == "CYCLES"), None) or fcurve.modifiers.new("CYCLES")
        mode = "REPEAT_OFFSET" if fcurve in offset else "REPEAT"
        if (cycles.mode_before, cycles.mode_after) != (mode, mode):
            cycles.mode_before = cycles.mode_after = mode


def _turning_curves(fcurves) -> list:
    """The angle F-curves of the rotation channel (Euler angles; axis-angle's angle, the axis back where it started)
    whose last key is a nonzero whole number of turns from the first while every other component of the channel
    ends where it started, to :data:`TURN_TOL`: what REPEAT_OFFSET continues exactly."""
    turning = []
    for path, angles in (("rotation_euler", (0, 1, 2)), ("rotation_axis_angle", (0,))):
        curves = [f for f in fcurves if f.data_path == path and len(f.keyframe_points)]
        if not curves:
            continue
        change = np.array([f.keyframe_points[-1].co[1] - f.keyframe_points[0].co[1] for f in curves])
        is_angle = np.array([f.array_index in angles for f in curves])
        turns = np.where(is_angle, np.round(change / (2.0 * np.pi)), 0.0)
        if np.all(np.abs(change - 2.0 * np.pi * turns) <= TURN_TOL):
            turning += [f for f, k in zip(curves, turns, strict=True) if k != 0]
    return turning


def _ensure_action(name: str, variant: str, animation) -> bpy.types.Action:
    action = bpy.data.actions.get(name)
    if action is None:
        action = compat.new_action(name)
    else:
        compat.clear_action(action)
    action.use_fake_user = True
    action[VARIANT_PROPERTY] = variant
    action["canim_animation"] = animation.name
    action["canim_description"] = animation.description
    # Blender's own frame range of the action (exporters that export per action read it).
    first, last = core_motion.frames_of(animation)[0][[0, -1]]
    action.use_frame_range = True
    action.frame_range = (float(first), float(max(last, first + 1)))
    return action


def park_on_muted_track(obj: bpy.types.Object, action: bpy.types.Action, variant: str) -> None:
    """Put ``action`` alone on the muted track ``canim.<variant>`` (replacing what the track held)."""
    adt = obj.animation_data
    track_name = TRACK_PREFIX + variant
    track = adt.nla_tracks.get(track_name)
    if track is None:
        track = adt.nla_tracks.new()
        track.name = track_name
    for strip in list(track.strips):
        track.strips.remove(strip)
    start = int(action.frame_range[0])
    strip = track.strips.new(action.name, start, action)
    compat.assign_strip_action(strip, action, obj)
    strip.extrapolation = "HOLD"
    track.mute = True
    track.is_solo = False


def remove_our_tracks(obj: bpy.types.Object) -> None:
    adt = obj.animation_data
    for track in list(adt.nla_tracks):
        if track.name.startswith(TRACK_PREFIX):
            adt.nla_tracks.remove(track)


def set_playing(obj: bpy.types.Object, variant: str) -> bpy.types.Action:
    """Make ``variant`` the avatar's active action; the other variant moves to its muted NLA track."""
    if variant not in core_animation.VARIANTS:
        raise ValueError(f"variant must be one of {', '.join(core_animation.VARIANTS)}, got {variant!r}")
    adt = obj.animation_data
    if adt is None:
        raise ValueError(f"{obj.name} has no baked animation")
    found = {}
    candidates = [adt.action] + [s.action for t in adt.nla_tracks if t.name.startswith(TRACK_PREFIX) for s in t.strips]
    for action in candidates:
        if action is not None and action.get(VARIANT_PROPERTY) in core_animation.VARIANTS:
            found[action[VARIANT_PROPERTY]] = action
    if set(found) != set(core_animation.VARIANTS):
        raise ValueError(
            f"{obj.name} does not hold both baked animations (found: {', '.join(sorted(found)) or 'none'})"
        )
    other = "approximating" if variant == "interpolating" else "interpolating"
    remove_our_tracks(obj)
    park_on_muted_track(obj, found[other], other)
    compat.assign_action(obj, found[variant])
    return found[variant]


def playing_variant(obj: bpy.types.Object) -> str | None:
    adt = obj.animation_data
    if adt is None or adt.action is None:
        return None
    return adt.action.get(VARIANT_PROPERTY)


def _set_scene_timing(scene: bpy.types.Scene, fps: float, first: int, last: int) -> None:
    # Blender stores fps as an integer over a float base (29.97 = 30 / 1.001).
    rounded = max(1, round(fps))
    scene.render.fps = rounded
    scene.render.fps_base = rounded / fps
    scene.frame_start = first
    scene.frame_end = max(last, first)
