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

import math
from dataclasses import dataclass

import bpy
import numpy as np

from ..core import animation as core_animation
from ..core import limits, placement
from ..core import motion as core_motion
from ..core import rotations as core_rotations
from ..core import timeline as core_timeline
from . import apply, compat, keys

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


# --------------------------------------------------------------------------------------------------------------------
# A canned clip layered over an object's own animation

LAYER_PREFIX = "canim.layer."
#: The track that holds the object's own action once a layer goes above it (the active action plays above every
#: track, so it moves down into the stack, its strip spanning the frames it is evaluated at).
BASE_TRACK = "canim.base"
#: The track that holds the object's own values of the channels nothing else keys (the NLA starts a channel that no
#: lower strip keys from the property's default, not from the object's value).
STATIC_TRACK = "canim.static"
LAYER_BLENDS = ("combine", "replace")
#: On a layer's action: the object it was layered onto, its blend (the animation and variant: bake's properties).
LAYER_PROPERTY = "canim_layer_of"


@dataclass(frozen=True)
class LayerPlan:
    """Everything :func:`apply_as_layer` writes, computed (and checked) before anything changes."""

    obj: bpy.types.Object
    animation: core_animation.Animation
    variant: str
    blend: str
    base: bpy.types.Action | None  # the action to move down onto BASE_TRACK (None: it is there already)
    start_frame: float  # the strip's first frame (float: a start in seconds need not fall on a frame)
    length: float  # the strip's length in frames
    local: np.ndarray  # the strip action's key frames, from 0
    values: dict  # data path -> (N, k) values of the strip's action
    static: dict  # data path -> {index: value} of the channels nothing keys (the object's own values)
    span: tuple[float, float]  # the frames the base strip spans


def _transform_paths(obj) -> tuple[tuple[str, int], ...]:
    return (
        ("location", 3),
        (keys.rotation_path(obj.rotation_mode), keys.rotation_width(obj.rotation_mode)),
        ("scale", 3),
    )


def layered_base(obj: bpy.types.Object) -> bpy.types.Action | None:
    """The object's own action a layer goes over: its active action, or the one an earlier layer moved onto the
    ``canim.base`` track; None when it has neither."""
    adt = obj.animation_data
    if adt is None:
        return None
    track = adt.nla_tracks.get(BASE_TRACK)
    if track is not None and len(track.strips) and track.strips[0].action is not None:
        return track.strips[0].action
    return adt.action


def _keyed_channels(obj, skip=()) -> set[tuple[str, int]]:
    """``(data path, index)`` of every F-curve the object's animation keys: its action and its NLA strips' actions
    (except the tracks named in ``skip``)."""
    adt = obj.animation_data
    if adt is None:
        return set()
    actions = [adt.action] + [s.action for t in adt.nla_tracks if t.name not in skip for s in t.strips]
    return {(f.data_path, f.array_index) for a in actions if a is not None for f in compat.action_fcurves(a, obj)}


def plan_layer(
    obj: bpy.types.Object,
    motion,
    *,
    blend: str,
    start: float | None = None,
    scene: bpy.types.Scene | None = None,
    variant: str = "interpolating",
) -> LayerPlan:
    """Check a layer of ``motion`` on ``obj`` and compute its strip's keys (nothing changes); ValueError naming the
    object and the reason (see :func:`apply_as_layer`)."""
    scene = scene or bpy.context.scene
    if blend not in LAYER_BLENDS:
        raise ValueError(f"blend must be one of {', '.join(LAYER_BLENDS)}, got {blend!r}")
    if variant not in core_animation.VARIANTS:
        raise ValueError(f"variant must be one of {', '.join(core_animation.VARIANTS)}, got {variant!r}")
    if not isinstance(obj, bpy.types.Object):
        raise ValueError(f"{obj!r} is not a Blender object")
    if obj.library is not None:
        raise ValueError(f"{obj.name}: is linked from {obj.library.filepath}: it cannot be keyed here")
    mode = obj.rotation_mode
    if mode == "AXIS_ANGLE":
        raise ValueError(
            f"{obj.name}: rotation mode AXIS_ANGLE: Blender's NLA does not layer axis-angle rotations; set it to "
            "Quaternion or an Euler order"
        )
    adt = obj.animation_data
    if adt is not None and adt.use_tweak_mode:
        raise ValueError(f"{obj.name}: its NLA is in tweak mode; leave tweak mode first")
    base = layered_base(obj)
    if base is None:
        raise ValueError(
            f"{obj.name}: has no action of its own: a layer goes over the object's animation (key it first, or "
            "apply the animation without a layer)"
        )
    if adt.nla_tracks.get(BASE_TRACK) is not None and adt.action is not None and adt.action != base:
        raise ValueError(
            f"{obj.name}: plays the action {adt.action.name} above its layered base {base.name}; push it onto the "
            "NLA or unassign it first"
        )
    apply.check_scene(scene)
    fps = apply.scene_fps(scene)
    motion = core_motion.of(motion)
    animation = motion.animation
    if start is None:
        start_frame = float(scene.frame_start)
    else:
        start = float(start)
        if not (math.isfinite(start) and start >= 0):
            raise ValueError(f"start: {start:g} must be a finite number of seconds >= 0")
        start_frame = start * fps
    first = animation.keys[0].time
    duration = animation.clip_end - first
    length = duration * fps
    if start_frame + length + 1 > limits.MAX_FRAME:
        raise ValueError(
            f"start: the layer would end at frame {start_frame + length:.6g}, past Blender's last frame "
            f"{limits.MAX_FRAME:,}"
        )
    # the strip action's keys: its own frames and every strip time a scene frame plays
    scene_frames = np.arange(math.floor(start_frame), math.ceil(start_frame + length) + 1) - start_frame
    own = np.minimum(np.arange(math.ceil(length - 1e-9) + 1), length)
    local = np.concatenate([own, scene_frames[(scene_frames >= 0) & (scene_frames <= length)], [0.0, length]])
    local = np.unique(np.round(local, 6).astype(np.float32)).astype(np.float64)
    samples = motion.sample(first + np.minimum(local / fps, duration), fps=fps)[variant]
    location, rotation, scale = samples.location, samples.rotation, samples.scale
    if blend == "combine":
        location = location - location[0]
        rotation = core_rotations.multiply(core_rotations.conjugate(rotation[0]), rotation)
        scale = scale / scale[0]
    rotation = rotation / np.linalg.norm(rotation, axis=1, keepdims=True)
    if mode == "QUATERNION":
        reference = np.array([1.0, 0.0, 0.0, 0.0]) if blend == "combine" else np.array(obj.rotation_quaternion)
        values = placement.continuous_quaternions(rotation[None], reference[None])[0]
    else:
        reference = np.zeros(3) if blend == "combine" else np.array(obj.rotation_euler)
        values = placement.continuous_euler(rotation[None], mode, reference[None])[0]
        if blend == "combine":  # Combine adds Euler angles: the change from the first pose's angles
            values = values - values[0]
    paths = _transform_paths(obj)
    strip_values = dict(zip((p for p, _ in paths), (location, values, scale), strict=True))
    # the object's own values of the channels nothing keys (once: later the object shows its animated values)
    keyed = _keyed_channels(obj, skip={f"{LAYER_PREFIX}{animation.name}.{variant}"})
    static = {}
    for path, width in paths if adt.nla_tracks.get(STATIC_TRACK) is None else ():
        missing = {i: float(getattr(obj, path)[i]) for i in range(width) if (path, i) not in keyed}
        if missing:
            static[path] = missing
    frames = [base.frame_range[0], base.frame_range[1], scene.frame_start, scene.frame_end]
    lo = math.floor(min(*frames, start_frame)) - 1
    hi = math.ceil(max(*frames, start_frame + length)) + 1
    moved = None if adt.nla_tracks.get(BASE_TRACK) is not None else base
    return LayerPlan(obj, animation, variant, blend, moved, start_frame, length, local, strip_values, static, (lo, hi))


def apply_as_layer(
    obj: bpy.types.Object,
    motion,
    *,
    blend: str = "combine",
    start: float | None = None,
    scene: bpy.types.Scene | None = None,
    variant: str = "interpolating",
    mute: bool = False,
) -> bpy.types.NlaStrip:
    """Layer ``motion`` (a preset's or a timeline's compiled motion, or an Animation) over ``obj``'s own animation,
    in one call (one undo step for an operator): returns the layer's strip.

    - The object's own action stays its base, its keys untouched: it moves from the active slot (which plays above
      every NLA track) onto the track ``canim.base``, one strip spanning the scene's frames, the action's and the
      layer's (scale 1: the action is evaluated at the very frames it played at; outside them it holds), with the
      active action's blend type and influence; it keeps a fake user.
    - The clip's ``variant`` (the interpolating motion by default; a layer holds one variant, ``variant=
      "approximating"`` layers the other) goes on the track ``canim.layer.<animation>.<variant>`` above it, one strip
      from the scene's first frame (``start``: seconds) for the clip's length, Hold Forward (nothing before it, its
      last pose after it), blend ``combine`` (the clip's change from its first pose, as Blender's NLA Combine layers
      it: location added, rotation multiplied on the right in quaternion mode or Euler angles added in an Euler
      mode, scale multiplied) or ``replace`` (the clip's poses). ``mute``: the track is made muted (a second
      variant waiting to be switched on).
    - The NLA starts every channel that no strip below keys from the property's default, not the object's value: the
      channels neither the base action nor another strip keys get the object's own values on the track
      ``canim.static`` (one key each), so a clip that turns an object whose action keys only its location turns it
      from where it stands.

    Layering the same animation and variant again replaces that layer's keys and strip. Refused (ValueError naming
    the object) before any change: no action of its own to layer over, axis-angle rotation, tweak mode, a start past
    Blender's frames."""
    scene = scene or bpy.context.scene
    plan = plan_layer(obj, motion, blend=blend, start=start, scene=scene, variant=variant)
    return write_layer(plan, scene=scene, mute=mute)


def _one_strip_track(adt, name: str, action, obj, frame: float):
    track = adt.nla_tracks.get(name)
    if track is not None:
        adt.nla_tracks.remove(track)
    track = adt.nla_tracks.new()
    track.name = name
    strip = track.strips.new(action.name[:60], int(math.floor(frame)), action)
    compat.assign_strip_action(strip, action, obj)
    strip.use_auto_blend = False
    strip.use_sync_length = False
    return track, strip


def _span_strip(strip, lo: float, hi: float) -> None:
    """The strip plays its action's frames ``lo``..``hi`` at the same scene frames (scale 1, repeat 1)."""
    strip.scale = 1.0
    strip.repeat = 1.0
    strip.action_frame_end = hi  # the end first: it is past the action's own start
    strip.action_frame_start = lo
    strip.frame_start_ui = lo


def write_layer(plan: LayerPlan, *, scene: bpy.types.Scene, mute: bool = False) -> bpy.types.NlaStrip:
    """Write a :func:`plan_layer` (every check done): the base moved down, the static values, the layer's strip."""
    obj = plan.obj
    adt = obj.animation_data
    animation = plan.animation
    if plan.base is not None:  # the object's own action moves down into the stack, above its other tracks
        base = plan.base
        blend_type, influence = adt.action_blend_type, adt.action_influence
        base.use_fake_user = True
        compat.assign_action(obj, None)
        lo, hi = plan.span
        _, strip = _one_strip_track(adt, BASE_TRACK, base, obj, lo)
        _span_strip(strip, lo, hi)
        strip.blend_type = blend_type
        strip.extrapolation = "HOLD"
        if influence < 1.0:
            strip.use_animated_influence = True
            strip.influence = influence
    if plan.static:
        name = f"canim.static.{obj.name}"[:60]
        action = bpy.data.actions.get(name) or compat.new_action(name)
        compat.clear_action(action)
        action.use_fake_user = True
        for path, components in plan.static.items():
            for index, value in components.items():
                fcurve = compat.ensure_fcurve(action, obj, path, index, group=keys.GROUP)
                fcurve.keyframe_points.insert(0.0, value, options={"FAST"})
        # anywhere below the layer: it keys only channels no other strip keys
        _, strip = _one_strip_track(adt, STATIC_TRACK, action, obj, 0.0)
        strip.extrapolation = "HOLD"
    track_name = f"{LAYER_PREFIX}{animation.name}.{plan.variant}"
    name = f"{animation.name}.{obj.name}.layer.{plan.variant}"[:60]
    action = bpy.data.actions.get(name)
    if action is None or action.get(LAYER_PROPERTY) != obj.name:
        action = compat.new_action(name)
    compat.clear_action(action)
    action.use_fake_user = True
    action[LAYER_PROPERTY] = obj.name
    action["canim_animation"] = animation.name
    action["canim_variant"] = plan.variant
    action["canim_blend"] = plan.blend
    for path, values in plan.values.items():
        keys.write_sampled(action, obj, path, plan.local, values, group=keys.GROUP)
    track, strip = _one_strip_track(adt, track_name, action, obj, plan.start_frame)
    strip.action_frame_start = 0.0
    strip.action_frame_end = plan.length
    strip.scale = 1.0
    strip.repeat = 1.0
    strip.frame_start_ui = plan.start_frame
    strip.blend_type = BLEND_TYPES[plan.blend]
    strip.extrapolation = "HOLD_FORWARD"
    track.mute = mute
    scene.frame_end = max(scene.frame_end, math.ceil(plan.start_frame + plan.length))
    return strip


def layer_tracks(obj: bpy.types.Object, animation_name: str) -> dict:
    """``{variant: track}`` of the layers of ``animation_name`` on ``obj``."""
    adt = obj.animation_data
    if adt is None:
        return {}
    found = {v: adt.nla_tracks.get(f"{LAYER_PREFIX}{animation_name}.{v}") for v in core_animation.VARIANTS}
    return {v: track for v, track in found.items() if track is not None}


def play_layer(obj: bpy.types.Object, animation_name: str, variant: str) -> None:
    """Unmute the layer of ``variant`` and mute the animation's other layer (one variant plays at a time)."""
    for name, track in layer_tracks(obj, animation_name).items():
        track.mute = name != variant


def evaluated_channels(scene: bpy.types.Scene, objects, frames) -> dict:
    """``{object name: (location (N, 3), rotation (N, k) in the object's mode, quaternion (N, 4) wxyz, scale (N,
    3))}``: what Blender evaluates for each object's own channels at each of ``frames`` (``scene.frame_set``: the
    NLA, its layers, as the viewport shows it). The scene's current frame is put back."""
    objects = list(objects)
    frames = [int(f) for f in frames]
    saved = scene.frame_current
    location = np.empty((len(objects), len(frames), 3))
    scale = np.empty_like(location)
    raw = [np.empty((len(frames), keys.rotation_width(o.rotation_mode))) for o in objects]
    try:
        for i, frame in enumerate(frames):  # one depsgraph evaluation per frame, for every object at once
            scene.frame_set(frame)
            for j, obj in enumerate(objects):
                location[j, i] = obj.location
                scale[j, i] = obj.scale
                raw[j][i] = getattr(obj, keys.rotation_path(obj.rotation_mode))
    finally:
        scene.frame_set(saved)
    result = {}
    for j, obj in enumerate(objects):
        quaternion = rotations_of(raw[j], obj.rotation_mode)
        result[obj.name] = (location[j], raw[j], quaternion, scale[j])
    return result


def rotations_of(values: np.ndarray, mode: str) -> np.ndarray:
    """Unit wxyz quaternions of raw rotation values in ``mode``, sign-continuous."""
    return core_rotations.make_sign_continuous(placement.quaternions_of(values, mode))
