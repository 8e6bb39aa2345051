"""Apply a canned animation to any objects — meshes, empties, curves, armatures, cameras — one or a thousand at once.

``apply_motion(motion, objects, ...)`` samples the motion once for every object and frame (``core.placement`` does
the math, vectorised over objects x frames) and writes each object's keys in bulk, in the object's own rotation mode.

- **Absolute** (default): the object takes the animation's location, rotation and scale.
- **Relative** (``relative=True``): the animation's motion on top of the object's own transform, in its own frame.
  With M(t) = (p, q, s) the animation's pose at t and M0 = (p0, q0, s0) its pose at the first key (the interpolating
  variant there: the first key's location and scale, its rotation — with Follow Path in the path's frame), the
  motion relative to the first pose is the rigid motion D(t) = M0⁻¹ · M(t) (rotation ``q0⁻¹ q(t)``, translation
  ``q0⁻¹ (p(t) - p0)``) and the scale ratio ``s(t) / s0``. An object whose basis (``matrix_basis`` when the
  animation is first applied) has location L, rotation R and scale S gets ``location = L + R · D_translation``,
  ``rotation = R · D_rotation``, ``scale = S * s(t) / s0`` (per component): at the first key it is where it was.
  Both variants use the same M0, so they keep their relation.
- **Time offsets**: ``stagger`` seconds per object in ``order`` (``"name"``, or ``"distance"`` from ``active``:
  Blender does not record the order of a selection) plus a seeded draw in ``[0, random_offset)``. An object holds
  the first pose until its start (keys from the frame before it) and the last after its end.
- **Rotation mode**: an Euler object gets continuous Euler keys in its own order (never a turn's jump from frame to
  frame; the first frame next to its own angles), a quaternion object sign-continuous quaternions, an axis-angle
  object axis-angle keys with the axis kept on one side and the angle unwrapped.
- **Existing animation is kept**: the object's previous action gets a fake user (it survives a save) and its name in
  the object's ``canim_previous_action``; the object's NLA tracks stay. Our actions are separate, one per object and
  variant, named ``<animation>.<object>.<variant>`` (the object's name lower-cased, other characters than
  ``[a-z0-9_]`` made ``_``; a name taken by another object's or anyone's action gets ``_2``, ``_3``, ... after the
  object's part). ``variant="both"``: the interpolating action plays, the approximating one waits on the muted NLA
  track ``canim.approximating``, as after a bake (``bake.set_playing`` switches them).
- **Re-applying replaces**: the same object's actions of the same animation and variant are rewritten in place, and
  a relative re-apply starts from the basis stored at the first apply (``canim_base`` on the object: the object's
  own transform is the animation's while an applied action plays). An object renamed since gets its actions
  renamed after its new name where that name is free. Undo (the operator's) restores everything.
- **Guides are left out**: key markers and the other guides (``guides.is_guide``) may be in the selection; they are
  skipped and named in ``ApplyResult.skipped`` (a selection of guides alone is refused).
- **Checked first**: every option, the objects and the poses are computed before the first write (the stored basis
  included), so a refused apply changes nothing.

Keys are sampled LINEAR, one per frame, at the scene's frame rate (the scene's fps is not changed; the animation's
seconds stay seconds). The channels written are the object's own ``location``, rotation and ``scale``: a parent or
delta transforms stay on top, as for any keyed object. A Cycle loop plays its baked repeats and then holds (no Cycles
modifier: a staggered object's keys do not start on the loop's seam).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass, field

import bpy
import numpy as np

from ..core import animation as core_animation
from ..core import limits, placement, rotations
from ..core import motion as core_motion
from . import bake, compat, guides, keys

VARIANT_CHOICES = (*core_animation.VARIANTS, "both")
#: On our actions: the name of the object the action was applied to (its animation and variant: bake's properties).
APPLIED_PROPERTY = "canim_applied_to"
ANIMATION_PROPERTY = "canim_animation"
#: On objects: the basis a relative apply starts from ({"location", "rotation_mode", "rotation", "scale"}).
BASE_PROPERTY = "canim_base"
#: On objects: the action the object played before the first apply (it keeps a fake user).
PREVIOUS_PROPERTY = "canim_previous_action"
#: Blender's longest ID name in bytes (63 before 5.0, 255 since).
MAX_ID_NAME = bpy.types.ID.bl_rna.properties["name"].length_max - 1


@dataclass
class ApplyResult:
    objects: list  # bpy.types.Object, in start order
    actions: dict  # object name -> {variant: bpy.types.Action}
    offsets: dict  # object name -> seconds it starts late
    keys_written: int
    frame_range: tuple[int, int]  # the first and last key over all objects
    relative: bool
    animation: core_animation.Animation
    replaced: int = 0  # actions rewritten in place (an earlier apply's)
    kept: list = field(default_factory=list)  # names of previous actions given a fake user
    skipped: list = field(default_factory=list)  # names of the objects given that are our guides (left alone)
    #: object name -> {variant: (frames (N,), location (N, 3), rotation (N, 4) wxyz, scale (N, 3))}: what its
    #: channels were keyed with, one row per keyed frame (the exports write their clips from these)
    poses: dict = field(default_factory=dict)

    def summary(self) -> str:
        mode = "relative" if self.relative else "absolute"
        first, last = self.frame_range
        variants = " and ".join(next(iter(self.actions.values()), {}).keys()) or "no"
        text = (
            f"applied {self.animation.name} ({mode}, {variants}) to {len(self.objects)} objects: "
            f"{self.keys_written} keys, frames {first}-{last}"
        )
        return text + (f"; skipped {_guides_text(self.skipped)}" if self.skipped else "")


def _guides_text(names: list[str], shown: int = 3) -> str:
    """``N guides (a, b, c, ...)``: the first few names of the guides left out."""
    listed = ", ".join(names[:shown]) + (", ..." if len(names) > shown else "")
    return f"{len(names)} guide{'s' if len(names) != 1 else ''} ({listed})"


# --------------------------------------------------------------------------------------------------------------------
# names


def object_stem(name: str) -> str:
    """An object's name as it appears in our action names: lower-cased, each character not in [a-z0-9_] made _."""
    return re.sub(r"[^a-z0-9_]", "_", name.lower())


def action_name(animation: str, obj_name: str, variant: str, number: int = 1) -> str:
    """``<animation>.<object>.<variant>`` (``number`` > 1: ``_<number>`` after the object's part), cut to fit
    Blender's name length: the object's part first, then the animation's."""
    part = object_stem(obj_name)
    suffix = "" if number == 1 else f"_{number}"
    room = MAX_ID_NAME - len(animation) - len(variant) - len(suffix) - 2
    if room < 1:
        animation = animation[: len(animation) + room - 1]
        room = 1
    return f"{animation}.{part[:room]}{suffix}.{variant}"


def _owned_actions(variants: Iterable[str], animation: str) -> dict:
    """``{(object name, variant): action}`` of the earlier applies of ``animation`` (one pass over the actions)."""
    wanted = set(variants)
    owned = {}
    for action in bpy.data.actions:
        if action.get(ANIMATION_PROPERTY) == animation and action.get(bake.VARIANT_PROPERTY) in wanted:
            target = action.get(APPLIED_PROPERTY)
            if target:
                owned[(target, action[bake.VARIANT_PROPERTY])] = action
    return owned


class _Names:
    """The action of each (object, variant): an earlier apply's, else a new one under the first free name."""

    def __init__(self, animation: core_animation.Animation, variants):
        self.animation = animation
        self.owned = _owned_actions(variants, animation.name)
        self.taken: set[str] = set()

    def action(self, obj: bpy.types.Object, variant: str) -> tuple[bpy.types.Action, bool]:
        """The action and whether it is an earlier apply's (rewritten in place; renamed after the object's current
        name where that name is free: the object may have been renamed since)."""
        action = self._playing(obj, variant) or self._unused(self.owned.get((obj.name, variant)))
        if action is not None and action.name not in self.taken:
            name = action_name(self.animation.name, obj.name, variant)
            if action.name != name and self._free(name):
                action.name = name
            self.taken.add(action.name)
            return action, True
        number = 1
        while not self._free(name := action_name(self.animation.name, obj.name, variant, number)):
            number += 1
        self.taken.add(name)
        return compat.new_action(name), False

    def _free(self, name: str) -> bool:
        return name not in self.taken and name not in bpy.data.actions

    @staticmethod
    def _unused(action):
        """An earlier apply's action no object plays or holds any more (another animation replaced it); one still in
        use belongs to another object (one that was renamed away from this name)."""
        return action if action is not None and action.users - int(action.use_fake_user) == 0 else None

    def _playing(self, obj, variant):
        """The object's own applied action of this animation and variant (found even after the object's rename)."""
        adt = obj.animation_data
        if adt is None:
            return None
        candidates = [adt.action] + [s.action for t in adt.nla_tracks for s in t.strips]
        for action in candidates:
            if (
                action is not None
                and action.get(APPLIED_PROPERTY)
                and action.get(ANIMATION_PROPERTY) == self.animation.name
                and action.get(bake.VARIANT_PROPERTY) == variant
            ):
                return action
        return None


# --------------------------------------------------------------------------------------------------------------------
# checks


def _variants(variant: str) -> tuple[str, ...]:
    if variant not in VARIANT_CHOICES:
        raise ValueError(f"variant must be one of {', '.join(VARIANT_CHOICES)}, got {variant!r}")
    return core_animation.VARIANTS if variant == "both" else (variant,)


def _checked_objects(objects) -> tuple[list[bpy.types.Object], list[str]]:
    """``(objects to animate, names of the guides left out)``: each object once, in the order given; our guides (key
    markers, paths: :func:`guides.is_guide`) are drawings of an animation, never animated by one."""
    objects = list(dict.fromkeys(objects))
    if not objects:
        raise ValueError("objects: none given (select the objects to animate)")
    for obj in objects:
        if not isinstance(obj, bpy.types.Object):
            raise ValueError(f"objects: {obj!r} is not a Blender object")
        if obj.library is not None:
            raise ValueError(f"objects: {obj.name} is linked from {obj.library.filepath}: it cannot be keyed here")
    chosen = [obj for obj in objects if not guides.is_guide(obj)]
    skipped = [obj.name for obj in objects if guides.is_guide(obj)]
    if not chosen:
        raise ValueError(f"objects: {_guides_text(skipped)} and nothing else (select the objects to animate)")
    return chosen, skipped


def scene_fps(scene: bpy.types.Scene) -> float:
    return scene.render.fps / scene.render.fps_base


def _distances(objects, active) -> np.ndarray:
    if active is None:
        raise ValueError("order 'distance' needs the active object (the distances are measured from it)")
    bpy.context.view_layer.update()  # world matrices of objects just made or moved are stale until then
    origin = np.array(active.matrix_world.translation)
    return np.array([np.linalg.norm(np.array(o.matrix_world.translation) - origin) for o in objects])


def check_span(frames: np.ndarray, offsets: np.ndarray, fps: float, start: int) -> None:
    """The staggered keys fit Blender's frames: checked in floating point before any frame becomes an integer (a
    huge stagger would overflow it)."""
    latest = float(frames[-1]) + start + float(np.max(offsets, initial=0.0)) * fps + 1.0
    earliest = float(frames[0]) + start - 1.0
    if not (-limits.MAX_FRAME <= earliest and latest <= limits.MAX_FRAME):
        raise ValueError(
            f"the keys would run from frame {earliest:.0f} to {latest:.6g}: Blender's frames end at "
            f"±{limits.MAX_FRAME:,} (a smaller stagger or random offset)"
        )


def check_scene(scene: bpy.types.Scene) -> None:
    """The scene's frame rate and frame range as a preset's fields are checked; ValueError ``scene NAME: FIELD:
    reason`` (a file's scene is input like any other)."""
    where = f"scene {scene.name}"
    render = scene.render
    rate = render.fps / render.fps_base if render.fps_base > 0 else float("inf")
    if not (limits.MIN_FPS <= rate <= limits.MAX_FPS):
        raise ValueError(
            f"{where}: render.fps / render.fps_base: {render.fps} / {render.fps_base:g} is {rate:.6g} frames per "
            f"second; {limits.MIN_FPS:g} to {limits.MAX_FPS:g} are baked"
        )
    for name in ("frame_start", "frame_end"):
        value = getattr(scene, name)
        if abs(value) > limits.MAX_FRAME:
            raise ValueError(f"{where}: {name}: {value} is past Blender's frames (±{limits.MAX_FRAME:,})")


#: (field, |limit|, lower bound of |value| or None) of an object's own transform, as a preset key's.
_TRANSFORM_LIMITS = {
    "location": (limits.MAX_COORDINATE, None),
    "rotation_euler": (np.radians(limits.MAX_EULER_DEGREES), None),
    "rotation_quaternion": (limits.MAX_SCALE, None),
    "rotation_axis_angle": (np.radians(limits.MAX_EULER_DEGREES), None),
    "scale": (limits.MAX_SCALE, limits.MIN_SCALE),
}


def check_transforms(objects: Iterable[bpy.types.Object], *, relative: bool) -> None:
    """Each object's own transform, where the apply reads it, as a preset key's fields are checked: finite and in
    the limits (a relative apply also needs a non-zero scale); ValueError ``OBJECT: FIELD[i]: reason``."""
    for obj in objects:
        fields = ["location", keys.rotation_path(obj.rotation_mode), "scale"]
        for name in fields:
            values = np.array(getattr(obj, name), dtype=float)
            limit, least = _TRANSFORM_LIMITS[name]
            found = limits.first_past(values, limit)
            if found is not None:
                (i,) = found
                what = f"is past ±{limit:g}" if np.isfinite(values[i]) else "is not finite"
                raise ValueError(f"{obj.name}: {name}[{i}]: {values[i]:g} {what}")
            if relative and least is not None and (np.abs(values) < least).any():
                i = int(np.argmax(np.abs(values) < least))
                raise ValueError(
                    f"{obj.name}: {name}[{i}]: {values[i]:g}; a relative apply scales by it: at least {least:g}"
                )


def _check_poses(objects, poses: dict, grid: np.ndarray) -> None:
    """A relative apply adds each object's own transform: the result over the whole motion keeps the limits."""
    for variant, (location, _, scale) in poses.items():
        for name, values, limit in (("location", location, limits.MAX_COORDINATE), ("scale", scale, limits.MAX_SCALE)):
            found = limits.first_past(values, limit)
            if found is not None:
                j, frame, axis = found
                raise ValueError(
                    f"{objects[j].name}: {name}[{axis}]: with the {variant} motion on top of it, it reaches "
                    f"{values[j, frame, axis]:.6g} at frame {grid[j, frame]}; the limit is ±{limit:g}"
                )


# --------------------------------------------------------------------------------------------------------------------
# the objects' own transforms


def _raw_rotation(obj: bpy.types.Object) -> list[float]:
    mode = obj.rotation_mode
    if mode == "QUATERNION":
        return list(obj.rotation_quaternion)
    if mode == "AXIS_ANGLE":
        return list(obj.rotation_axis_angle)
    return list(obj.rotation_euler)


def _base_quaternions(bases: list[dict]) -> np.ndarray:
    """``(M, 4)`` the bases' rotations, converted per rotation mode at once."""
    out = np.empty((len(bases), 4))
    by_mode: dict[str, list[int]] = {}
    for j, base in enumerate(bases):
        by_mode.setdefault(base["rotation_mode"], []).append(j)
    for mode, rows in by_mode.items():
        out[rows] = placement.quaternions_of([bases[j]["rotation"] for j in rows], mode)
    return out


def _plays_applied(obj: bpy.types.Object) -> bool:
    adt = obj.animation_data
    return adt is not None and adt.action is not None and bool(adt.action.get(APPLIED_PROPERTY))


def _base(obj: bpy.types.Object) -> dict:
    """The basis a relative apply starts from: stored at the first apply, while an applied action plays (the
    object's transform is then the animation's), else the object's own now (stored by :func:`_store_bases` once
    the apply is sure to go ahead)."""
    stored = obj.get(BASE_PROPERTY)
    if stored is not None and _plays_applied(obj):
        return {key: (str(value) if key == "rotation_mode" else list(value)) for key, value in stored.items()}
    return {
        "location": list(obj.location),
        "rotation_mode": obj.rotation_mode,
        "rotation": _raw_rotation(obj),
        "scale": list(obj.scale),
    }


def _store_bases(objects, bases: list[dict]) -> None:
    for obj, base in zip(objects, bases, strict=True):
        obj[BASE_PROPERTY] = base


def _reference(obj: bpy.types.Object, base: dict) -> np.ndarray:
    """What the first frame's rotation stays next to: the basis's raw value in the object's mode."""
    mode = obj.rotation_mode
    if base["rotation_mode"] == mode:
        return np.asarray(base["rotation"], dtype=float)
    q = placement.quaternions_of(base["rotation"], base["rotation_mode"])
    if mode == "QUATERNION":
        return q
    axis, angle = rotations.to_axis_angle(q)
    return np.concatenate([[angle], axis]) if mode == "AXIS_ANGLE" else rotations.to_euler(q, order=mode)


# --------------------------------------------------------------------------------------------------------------------
# poses


def _first_pose(motion: core_motion.Motion) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    first = motion.sample(motion.key_times[:1])["interpolating"]
    return first.location[0], first.rotation[0], first.scale[0]


def _poses(motion, times: np.ndarray, variants, *, relative: bool, bases: list[dict]) -> dict:
    """``{variant: (location (M, N, 3), rotation (M, N, 4), scale (M, N, 3))}``: one sampling for every object (of
    the distinct instants only)."""
    shape = times.shape
    instants, index = placement.shared_times(times)
    samples = motion.sample(instants)
    first = _first_pose(motion) if relative else None
    if relative:
        base = (
            np.array([b["location"] for b in bases], dtype=float),
            _base_quaternions(bases),
            np.array([b["scale"] for b in bases], dtype=float),
        )
    poses = {}
    for variant in variants:
        s = samples[variant]
        pose = tuple(channel[index].reshape(*shape, -1) for channel in (s.location, s.rotation, s.scale))
        poses[variant] = placement.relative_poses(*pose, first=first, base=base) if relative else pose
    return poses


def _rotation_channels(objects, rotation: np.ndarray, references: list[np.ndarray]) -> list[tuple[str, np.ndarray]]:
    """Each object's rotation ``(data path, (N, k))`` in its own mode, continuous; vectorised per mode."""
    out: list = [None] * len(objects)
    by_mode: dict[str, list[int]] = {}
    for j, obj in enumerate(objects):
        by_mode.setdefault(obj.rotation_mode, []).append(j)
    for mode, rows in by_mode.items():
        q, ref = rotation[rows], np.array([references[j] for j in rows])
        q = placement.continuous_quaternions(q, ref if mode == "QUATERNION" else q[:, 0])
        if mode == "QUATERNION":
            values = q
        elif mode == "AXIS_ANGLE":
            values = placement.continuous_axis_angle(q, ref)
        else:
            values = placement.continuous_euler(q, mode, ref)
        path = keys.rotation_path(mode)
        for i, j in enumerate(rows):
            out[j] = (path, values[i])
    return out


# --------------------------------------------------------------------------------------------------------------------
# writing


def _prepare_action(action, obj, animation, variant: str, frames: np.ndarray) -> None:
    action.use_fake_user = True
    action[bake.VARIANT_PROPERTY] = variant
    action[ANIMATION_PROPERTY] = animation.name
    action["canim_description"] = animation.description
    action[APPLIED_PROPERTY] = obj.name
    action.use_frame_range = True
    action.frame_range = (float(frames[0]), float(max(frames[-1], frames[0] + 1)))


def _keep_previous(obj: bpy.types.Object) -> str | None:
    """Give the object's own (not applied) action a fake user and remember its name; returns it."""
    adt = obj.animation_data
    if adt is None or adt.action is None or adt.action.get(APPLIED_PROPERTY):
        return None
    adt.action.use_fake_user = True
    obj[PREVIOUS_PROPERTY] = adt.action.name
    return adt.action.name


def _write_object(obj, actions: dict, frames, poses: dict, rotation_channel, j: int) -> int:
    """Write every variant's channels of object ``j``; the interpolating (or only) variant plays."""
    written = 0
    for variant, action in actions.items():
        location, _rotation, scale = poses[variant]
        path, values = rotation_channel[variant][j]
        compat.clear_action(action, obj)
        written += keys.write_sampled(action, obj, "location", frames, location[j], group=keys.GROUP)
        written += keys.write_sampled(action, obj, path, frames, values, group=keys.GROUP)
        written += keys.write_sampled(action, obj, "scale", frames, scale[j], group=keys.GROUP)
    if obj.animation_data is None:
        obj.animation_data_create()
    bake.remove_our_tracks(obj)  # an earlier "both" (or a bake's) track: this apply decides what waits there
    if "approximating" in actions and "interpolating" in actions:
        bake.park_on_muted_track(obj, actions["approximating"], "approximating")
    playing = actions.get("interpolating", actions.get("approximating"))
    compat.assign_action(obj, playing)
    obj.animation_data.action_extrapolation = "HOLD"
    return written


def apply_motion(
    motion: core_motion.Motion | core_animation.Animation,
    objects: Iterable[bpy.types.Object],
    *,
    relative: bool = False,
    stagger: float = 0.0,
    order: str = "name",
    active: bpy.types.Object | None = None,
    random_offset: float = 0.0,
    seed: int = 0,
    variant: str = "interpolating",
    start_frame: int | None = None,
    scene: bpy.types.Scene | None = None,
) -> ApplyResult:
    """Bake ``motion`` (an animation is compiled here) onto ``objects`` (see the module's docstring).

    ``start_frame``: where the animation's first frame goes on the timeline (default: its own, time x fps).
    Everything is checked before anything changes; ValueError names the option."""
    scene = scene or bpy.context.scene
    motion = core_motion.of(motion)
    animation = motion.animation
    variants = _variants(variant)
    objects, skipped = _checked_objects(objects)
    distances = _distances(objects, active) if order == "distance" else None
    offsets = placement.time_offsets(
        [o.name for o in objects],
        stagger=stagger,
        order=order,
        distances=distances,
        random_offset=random_offset,
        seed=seed,
    )
    check_scene(scene)
    check_transforms(objects, relative=relative)
    fps = scene_fps(scene)
    frames, _ = core_motion.frames_of(animation, fps)
    start = 0 if start_frame is None else int(start_frame) - int(frames[0])
    check_span(frames, offsets, fps, start)
    grid, times = placement.frame_grid(frames, offsets, fps, start=start)
    bases = [_base(obj) for obj in objects]
    poses = _poses(motion, times, variants, relative=relative, bases=bases)
    _check_poses(objects, poses, grid)
    references = [_reference(obj, base) for obj, base in zip(objects, bases, strict=True)]
    rotation_channel = {v: _rotation_channels(objects, poses[v][1], references) for v in variants}

    # Everything is computed: from here on the objects and actions change.
    _store_bases(objects, bases)
    names = _Names(animation, variants)
    ranked = np.argsort(offsets, kind="stable")
    result = ApplyResult([], {}, {}, 0, (int(grid.min()), int(grid.max())), bool(relative), animation)
    result.skipped = skipped
    for j in (int(i) for i in ranked):
        obj = objects[j]
        kept = _keep_previous(obj)
        if kept:
            result.kept.append(kept)
        actions = {}
        for v in variants:
            action, replaced = names.action(obj, v)
            result.replaced += replaced
            _prepare_action(action, obj, animation, v, grid[j])
            actions[v] = action
        result.keys_written += _write_object(obj, actions, grid[j], poses, rotation_channel, j)
        result.objects.append(obj)
        result.actions[obj.name] = actions
        result.offsets[obj.name] = float(offsets[j])
        result.poses[obj.name] = {v: (grid[j], *(channel[j] for channel in poses[v])) for v in variants}
    # The objects show the animation at the next depsgraph update (the window's redraw, a frame change): evaluating
    # it here would cost a third of the whole apply for a thousand objects.
    scene.frame_end = max(scene.frame_end, result.frame_range[1])
    return result
