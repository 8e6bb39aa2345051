"""A timeline (``core.timeline``) as NLA strips: one track per clip, so the artist keeps editing it in the NLA editor.

Each clip becomes a track (``canim.nla.<timeline>.<i>.<clip>``, bottom first) holding one strip with the clip's
blend type (Replace / Combine), repeat, scale (1 / speed), reverse, blend in / out and extrapolation (the first clip
Hold, the others Hold Forward); an influence below 1 is the strip's animated influence (``use_animated_influence``
with LINEAR keys of influence times the blend ramps, as the NLA ignores the blend in / out then). The strip's action
is the clip's sampled pose (a Combine clip's: its change from its first pose, location ``L - L0``, rotation
``q0^-1 q``, scale ``S / S0``), keyed at each of the clip's own frames and at every time of the clip a scene frame
plays, so Blender's NLA evaluates, at every frame, to the poses ``core.timeline`` composes
(``tests/blender/test_timeline_nla.py`` compares them).
"""

from __future__ import annotations

from dataclasses import dataclass

import bpy
import numpy as np

from ..core import animation as core_animation
from ..core import rotations as core_rotations
from ..core import timeline as core_timeline
from . import compat, keys

TRACK_PREFIX = "canim.nla."
BLEND_TYPES = {"replace": "REPLACE", "combine": "COMBINE"}


@dataclass(frozen=True)
class NlaResult:
    tracks: tuple  # bpy.types.NlaTrack, bottom first
    strips: tuple  # bpy.types.NlaStrip, one per clip
    actions: tuple  # bpy.types.Action, one per clip


def clip_keys(composer, index: int, variant: str, fps: float, frames: np.ndarray):
    """``(local frames, location, rotation, scale)`` of clip ``index``'s strip action: the clip's poses (a Combine
    clip's change from its first pose) at its own frames and at every clip time that scene ``frames`` play."""
    sampler = composer.samplers[index]
    clip = sampler.clip
    time = np.asarray(frames, dtype=float) / fps
    tau, _ = clip.local(time, holds_back=True)
    own = np.minimum(np.arange(int(np.ceil(clip.duration * fps - 1e-9)) + 1) / fps, clip.duration)
    tau = np.concatenate([tau, own, [0.0, clip.duration]])
    local = np.unique(np.round(tau * fps, 6).astype(np.float32)).astype(np.float64)
    tau = local / fps
    location, rotation, scale = sampler.poses(tau)[variant]
    if clip.blend == "combine":
        l0, q0, s0 = sampler.first[variant]
        location = location - l0
        rotation = core_rotations.multiply(core_rotations.conjugate(q0), rotation)
        rotation /= np.linalg.norm(rotation, axis=1, keepdims=True)
        scale = scale / s0
    return local, location, rotation, scale


def build_tracks(motion, obj: bpy.types.Object, *, variant: str = "interpolating", frames=None) -> NlaResult:
    """Write ``motion``'s timeline (a ``core.timeline.TimelineMotion``) as NLA tracks on ``obj`` (its rotation mode
    QUATERNION), replacing tracks an earlier call made for the same timeline and variant; ``frames``: the scene
    frames the strips' actions must reproduce exactly (default: the timeline's frames). The object's active action
    is left as it is (it plays over the NLA: unassign it to see the strips alone)."""
    if not isinstance(motion, core_timeline.TimelineMotion):
        raise ValueError("NLA strips are made from a timeline's motion (a preset with a timeline of clips)")
    if variant not in core_animation.VARIANTS:
        raise ValueError(f"variant must be one of {', '.join(core_animation.VARIANTS)}, got {variant!r}")
    if obj.rotation_mode != "QUATERNION":
        raise ValueError(
            f"{obj.name}: NLA strips of a timeline key rotation_quaternion; the object is {obj.rotation_mode}"
        )
    animation = motion.animation
    fps = float(animation.fps)
    if frames is None:
        frames = core_animation.frame_span(motion.timeline.start, motion.timeline.end, fps)
        frames = np.arange(frames[0], frames[1] + 1)
    adt = obj.animation_data or obj.animation_data_create()
    prefix = f"{TRACK_PREFIX}{animation.name}.{variant}."
    for track in list(adt.nla_tracks):
        if track.name.startswith(prefix):
            adt.nla_tracks.remove(track)
    tracks, strips, actions = [], [], []
    for index, clip in enumerate(motion.timeline.clips):
        name = f"{animation.name}.{variant}.{index}.{clip.animation.name}"
        action = bpy.data.actions.get(name) or compat.new_action(name)
        compat.clear_action(action)
        action.use_fake_user = True
        local, location, rotation, scale = clip_keys(motion.composer, index, variant, fps, frames)
        keys.write_sampled(action, obj, "location", local, location, group="Object Transforms")
        keys.write_sampled(action, obj, "rotation_quaternion", local, rotation, group="Object Transforms")
        keys.write_sampled(action, obj, "scale", local, scale, group="Object Transforms")
        track = adt.nla_tracks.new()
        track.name = f"{prefix}{index}.{clip.animation.name}"
        strip = track.strips.new(name, int(np.floor(clip.start * fps)), action)
        compat.assign_strip_action(strip, action, obj)
        _place(strip, clip, fps, first=index == 0)
        tracks.append(track)
        strips.append(strip)
        actions.append(action)
    return NlaResult(tuple(tracks), tuple(strips), tuple(actions))


def _place(strip: bpy.types.NlaStrip, clip: core_timeline.Clip, fps: float, *, first: bool) -> None:
    """The strip's timing and mixing from the clip (times in scene frames at ``fps``)."""
    strip.use_auto_blend = False
    strip.use_sync_length = False
    strip.action_frame_start = 0.0
    strip.action_frame_end = clip.duration * fps
    strip.scale = 1.0
    strip.repeat = 1.0
    start = clip.start * fps
    # frame_start_ui moves the whole strip (frame_start alone would stretch it); then scale and repeat set its end
    strip.frame_start_ui = start
    strip.scale = 1.0 / clip.speed
    strip.repeat = clip.repeat
    strip.use_reverse = clip.reverse
    strip.blend_type = BLEND_TYPES[clip.blend]
    strip.extrapolation = "HOLD" if first else "HOLD_FORWARD"
    strip.blend_in = clip.blend_in * fps
    strip.blend_out = clip.blend_out * fps
    if clip.influence < 1.0:
        _animated_influence(strip, clip, fps)


def _animated_influence(strip: bpy.types.NlaStrip, clip: core_timeline.Clip, fps: float) -> None:
    """``influence × ramp`` as the strip's influence F-curve (LINEAR keys at the ramps' corners)."""
    strip.use_animated_influence = True
    times = [clip.start, clip.start + clip.blend_in, clip.end - clip.blend_out, clip.end]
    times = np.unique(np.clip(times, clip.start, clip.end))
    _, w = clip.local(times, holds_back=True)
    fcurve = strip.fcurves.find("influence")
    points = fcurve.keyframe_points
    while len(points):
        points.remove(points[0], fast=True)
    points.add(len(times))
    co = np.empty((len(times), 2), dtype=np.float32)
    co[:, 0], co[:, 1] = times * fps, w
    points.foreach_set("co", co.ravel())
    for point in points:  # a handful of keys
        point.interpolation = "LINEAR"
    fcurve.update()
