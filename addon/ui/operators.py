"""The panel's operators: avatar, key list, bake, which variant plays.

Every input is checked here and a problem becomes an ERROR report plus ``{"CANCELLED"}`` (never a traceback).
The bake goes through :func:`preset_conversion.animation_from_settings` (the preset validator) and
:func:`bake.bake_animation`: the same code path as the headless scripts.
"""

from __future__ import annotations

import math
import traceback

import bpy
import numpy as np
from bpy.props import EnumProperty, IntProperty

from ..blender import bake, from_action, guides
from ..blender.avatar import create_avatar
from ..core import animation as core_animation
from ..core import motion as core_motion
from ..core import rotations
from ..core.animation import PresetError
from . import live
from .preset_conversion import (
    animation_from_settings,
    apply_animation,
    curves_summary,
    handle_points,
    hold_curves,
    panel_error,
)
from .properties import frame_label, sort_keys
from .values import animation_fps, euler_degrees, quiet

#: Two key times closer than this (seconds) are the same time.
TIME_EPSILON = 1e-6
#: What a key carries besides its time (a move swaps these and leaves the times sorted): its pose and how it shapes
#: the curve (segment, easing, tangent, velocities, TCB, each with its "given" flag).
POSE_PROPERTIES = (
    *("location", "rotation_input", "euler_order", "euler", "quaternion", "use_scale", "scale"),
    *("easing", "easing_overshoot", "easing_amplitude", "easing_period"),
    *("interpolation", "interpolation_given", "tangent", "tangent_given"),
    *("use_velocity", "velocity", "velocity_broken", "use_in_velocity", "in_velocity"),
    *("use_out_velocity", "out_velocity", "use_scale_velocity", "scale_velocity"),
    *(name for tcb in core_animation.TCB for name in (tcb, f"{tcb}_given")),
    *("use_handles", "handle_left_time", "handle_left", "handle_right_time", "handle_right"),
)


def _fail(operator, message: str) -> set[str]:
    operator.report({"ERROR"}, message)
    return {"CANCELLED"}


def _avatar(context):
    """The panel's avatar if it is usable in this scene, else (None, why)."""
    obj = context.scene.canim.avatar
    if obj is None:
        return None, "no avatar: create one or use the active object (Avatar panel)"
    if context.scene.objects.get(obj.name) != obj:
        return None, f"the avatar {obj.name} is not in the scene {context.scene.name}"
    return obj, ""


class CANIM_OT_avatar_create(bpy.types.Operator):
    """Create a cube or sphere avatar (the panel's shape and size) at the 3D cursor"""

    bl_idname = "canim.avatar_create"
    bl_label = "Create Avatar"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        settings = context.scene.canim
        shape, size = settings.avatar_shape, settings.avatar_size
        base = settings.name if core_animation.NAME_PATTERN.fullmatch(settings.name) else "canim"
        try:
            obj = create_avatar(
                context.scene, shape=shape, size=size, name=f"{base}_avatar", location=context.scene.cursor.location
            )
        except ValueError as exc:
            return _fail(self, f"cannot create the avatar: {exc}")
        for other in context.view_layer.objects:
            other.select_set(False)
        obj.select_set(True)
        context.view_layer.objects.active = obj
        settings.avatar = obj
        self.report({"INFO"}, f"created {shape} avatar {obj.name} (size {size:g} m) at the 3D cursor")
        return {"FINISHED"}


class CANIM_OT_avatar_use_active(bpy.types.Operator):
    """Use the active object as the avatar"""

    bl_idname = "canim.avatar_use_active"
    bl_label = "Use Active Object"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        obj = context.view_layer.objects.active
        if obj is None:
            return _fail(self, "no active object: select the object to animate first")
        context.scene.canim.avatar = obj
        self.report({"INFO"}, f"{obj.name} is the avatar")
        return {"FINISHED"}


class CANIM_OT_key_add(bpy.types.Operator):
    """Add a key from the avatar's current transform at the current frame (time = frame / the animation's FPS)"""

    bl_idname = "canim.key_add"
    bl_label = "Add Key"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        scene = context.scene
        settings = scene.canim
        obj, why = _avatar(context)
        if obj is None:
            return _fail(self, f"cannot add a key: {why}")
        # The animation's rate, not the scene's: the bake plays the key at this same frame (it sets the scene's fps).
        fps = animation_fps(settings)
        time = scene.frame_current / fps
        if time < 0:
            return _fail(self, f"frame {scene.frame_current} is before 0 s: keys start at frame 0")
        for i, key in enumerate(settings.keys):
            if abs(key.time - time) < TIME_EPSILON:
                return _fail(
                    self,
                    f"key {i + 1} is at {time:.3f} s ({frame_label(time, fps)} at {fps:g} fps) already: "
                    "go to another frame first",
                )
        try:
            pose = _pose_of(obj, settings.euler_order)
        except ValueError as exc:
            return _fail(self, f"cannot read the orientation of {obj.name}: {exc}")
        with quiet():
            item = settings.keys.add()
            item.time = time
            for name, value in pose.items():
                setattr(item, name, value)
        new = len(settings.keys) - 1
        sort_keys(settings, follow=new)
        settings.key_index = next(i for i, k in enumerate(settings.keys) if abs(k.time - time) < TIME_EPSILON)
        live.keys_changed(scene)  # in this step: the markers renumbered, with Live on the bake too
        where = f"{time:.3f} s ({frame_label(time, fps)} at {fps:g} fps)"
        self.report({"INFO"}, f"added key {settings.key_index + 1} at {where} from {obj.name}")
        return {"FINISHED"}


def _pose_of(obj: bpy.types.Object, default_order: str) -> dict:
    """The key properties of ``obj``'s current local transform, in its own rotation mode where that is an Euler one."""
    mode = obj.rotation_mode
    if mode in core_animation.EULER_ORDERS:
        euler = [math.degrees(a) for a in obj.rotation_euler]
        quaternion = rotations.from_euler(np.radians(euler), order=mode).tolist()
        rotation = {"rotation_input": "EULER", "euler_order": mode, "euler": euler, "quaternion": quaternion}
    else:
        if mode == "QUATERNION":
            q = np.array(tuple(obj.rotation_quaternion), dtype=float)
            if not np.linalg.norm(q) > 1e-12:
                raise ValueError("its quaternion is zero")
            q = rotations.normalize(q)
        else:  # AXIS_ANGLE: (angle, x, y, z)
            angle, *axis = tuple(obj.rotation_axis_angle)
            q = rotations.from_axis_angle(np.array(axis), angle)
        quaternion = np.asarray(q, dtype=float).tolist()
        rotation = {
            "rotation_input": "QUATERNION",
            "euler_order": default_order,
            "euler": euler_degrees(quaternion, default_order),
            "quaternion": quaternion,
        }
    scale = tuple(obj.scale)
    return {
        "location": tuple(obj.location),
        **rotation,
        "use_scale": any(abs(s - 1.0) > 1e-9 for s in scale),
        "scale": scale,
        "easing": "DEFAULT",
    }


class CANIM_OT_key_remove(bpy.types.Operator):
    """Remove the active key"""

    bl_idname = "canim.key_remove"
    bl_label = "Remove Key"
    bl_options = {"REGISTER", "UNDO"}

    index: IntProperty(
        name="Index", description="Key to remove (-1: the active key)", default=-1, options={"SKIP_SAVE"}
    )

    def execute(self, context):
        settings = context.scene.canim
        index = settings.key_index if self.index < 0 else self.index
        if not 0 <= index < len(settings.keys):
            return _fail(self, "no key to remove" if not settings.keys else f"there is no key {index + 1}")
        time = settings.keys[index].time
        settings.keys.remove(index)
        settings.key_index = min(index, max(len(settings.keys) - 1, 0))
        live.keys_changed(context.scene)
        self.report({"INFO"}, f"removed key {index + 1} (at {time:.3f} s); {len(settings.keys)} keys left")
        return {"FINISHED"}


class CANIM_OT_key_move(bpy.types.Operator):
    """Move the active key's pose up or down the list; the times stay where they are, so the list stays sorted"""

    bl_idname = "canim.key_move"
    bl_label = "Move Key"
    bl_options = {"REGISTER", "UNDO"}

    direction: EnumProperty(name="Direction", items=[("UP", "Up", "Earlier"), ("DOWN", "Down", "Later")], default="UP")

    def execute(self, context):
        settings = context.scene.canim
        index = settings.key_index
        if not 0 <= index < len(settings.keys):
            return _fail(self, "no key selected")
        other = index - 1 if self.direction == "UP" else index + 1
        if not 0 <= other < len(settings.keys):
            where = "first" if self.direction == "UP" else "last"
            return _fail(self, f"key {index + 1} is the {where} key already")
        a, b = settings.keys[index], settings.keys[other]
        # Swap everything but the time: the poses trade places, the time sequence is untouched.
        with quiet():
            values = {name: _copy(getattr(a, name)) for name in POSE_PROPERTIES}
            for name in POSE_PROPERTIES:
                setattr(a, name, _copy(getattr(b, name)))
            for name, value in values.items():
                setattr(b, name, value)
        settings.key_index = other
        live.keys_changed(context.scene)
        self.report({"INFO"}, f"moved the pose of key {index + 1} to key {other + 1} (at {b.time:.3f} s)")
        return {"FINISHED"}


def _copy(value):
    return value if isinstance(value, (str, bool, int, float)) else tuple(value)


def _no_action_reason(obj) -> str:
    """Why keys cannot be read from ``obj``'s action ("" when they can be tried)."""
    if obj is None:
        return "no active object: select the animated object first"
    if from_action.object_action(obj) is None:
        return f"the active object {obj.name} has no action"
    return ""


class CANIM_OT_keys_from_action(bpy.types.Operator):
    """Fill the key list from the active object's action: a key at every frame one of its location, rotation or
    scale channels has a key, with the pose Blender evaluates there (the action itself is left as it is)"""

    bl_idname = "canim.keys_from_action"
    bl_label = "Keys from Action"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        why = _no_action_reason(context.view_layer.objects.active)
        if why:
            cls.poll_message_set(why)
        return not why

    def execute(self, context):
        obj = context.view_layer.objects.active
        action = from_action.object_action(obj)
        try:
            animation = from_action.animation_from_action(obj, scene=context.scene)
        except from_action.ActionKeysError as exc:
            return _fail(self, f"cannot read keys: {exc}")
        except PresetError as exc:  # a value the preset cannot hold (a zero scale, a huge angle): named by key
            return _fail(self, f"cannot use the keys of {action.name}: {panel_error(exc)}")
        settings = context.scene.canim
        apply_animation(settings, animation)
        avatar = ""
        if _avatar(context)[0] is None:  # keep a chosen avatar; else the bake goes onto the artist's object
            settings.avatar = obj
            avatar = f"; {obj.name} is the avatar"
        live.keys_changed(context.scene)
        first, last = animation.times[[0, -1]] * animation.fps
        curves = ""
        if settings.artist_curves:
            curves = f"; the interpolating motion is its curves ({curves_summary(settings)})"
        self.report(
            {"INFO"},
            f"{len(animation.keys)} keys from {action.name} (frames {first:g} to {last:g} at {animation.fps:g} fps)"
            f"{curves}, the action left as it is{avatar}",
        )
        return {"FINISHED"}


class CANIM_OT_curves_drop(bpy.types.Operator):
    """Drop the artist's curves: the keys' own curves (the Curves panel's) interpolate them again. Undo brings the
    artist's curves back"""

    bl_idname = "canim.curves_drop"
    bl_label = "Drop Curves"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        if not context.scene.canim.artist_curves:
            cls.poll_message_set("the panel holds no artist's curves")
            return False
        return True

    def execute(self, context):
        settings = context.scene.canim
        source = settings.artist_source
        hold_curves(settings, None)
        live.keys_changed(context.scene)
        family = settings.interpolating.replace("_", " ")
        self.report({"INFO"}, f"dropped the artist's curves from {source}: {family} through the keys interpolates")
        return {"FINISHED"}


class CANIM_OT_bake(bpy.types.Operator):
    """Bake both animations (through the keys and near the keys) onto the avatar; baking again replaces them"""

    bl_idname = "canim.bake"
    bl_label = "Bake Both Animations"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        settings = context.scene.canim
        obj, why = _avatar(context)
        if obj is None:
            return _fail(self, f"cannot bake: {why}")
        # The validator's refusal in the panel's words (keys from 1, fields by name); whatever the core raises for
        # keys the validator accepted is a bug (a property test of loader and sampler says there is none).
        try:
            motion, samples = core_motion.compile_checked(animation_from_settings(settings))
        except PresetError as exc:
            return _fail(self, f"cannot bake: {panel_error(exc)}")
        try:
            result = bake.bake_animation(
                motion, scene=context.scene, obj=obj, key_mode=settings.key_mode, samples=samples
            )
        except Exception as exc:  # a bug, not an input error: keep the traceback for the console, report in the UI
            traceback.print_exc()
            return _fail(self, f"bake failed ({type(exc).__name__}: {exc}); see the console")
        settings.avatar = result.object
        settings.last_report = result.summary()
        if settings.show_guides:  # guides follow re-bakes
            settings.guides_error = ""
            guides.show_guides(
                context.scene,
                motion,
                result.object,
                handles=settings.show_handles,
                frames=settings.show_frames,
                weighted=handle_points(settings),
            )
        self.report({"INFO"}, result.summary())
        return {"FINISHED"}


class CANIM_OT_remove_guides(bpy.types.Operator):
    """Remove the viewport guides (paths, key markers, control polygons) and everything they created"""

    bl_idname = "canim.remove_guides"
    bl_label = "Remove Guides"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        settings = context.scene.canim
        if settings.show_guides:
            settings.show_guides = False  # its update callback removes the guides
        guides.remove_guides(context.scene)
        self.report({"INFO"}, "guides removed")
        return {"FINISHED"}


class CANIM_OT_set_playing(bpy.types.Operator):
    """Choose which baked animation the avatar plays; the other waits on a muted NLA track"""

    bl_idname = "canim.set_playing"
    bl_label = "Set Playing Animation"
    bl_options = {"REGISTER", "UNDO"}

    variant: EnumProperty(
        name="Play",
        items=[
            ("TOGGLE", "Toggle", "Switch to the other animation"),
            ("interpolating", "Interpolating", "The animation through the keys"),
            ("approximating", "Approximating", "The animation near the keys"),
        ],
        default="TOGGLE",
    )

    def execute(self, context):
        obj, why = _avatar(context)
        if obj is None:
            return _fail(self, f"cannot switch: {why}")
        variant = self.variant
        if variant == "TOGGLE":
            playing = bake.playing_variant(obj)
            if playing is None:
                return _fail(self, f"{obj.name} plays no baked animation: bake first")
            variant = "approximating" if playing == "interpolating" else "interpolating"
        try:
            action = bake.set_playing(obj, variant)
        except ValueError as exc:
            return _fail(self, f"cannot switch: {exc}; bake first")
        self.report({"INFO"}, f"{obj.name} plays {action.name}; the other is on the muted NLA track")
        return {"FINISHED"}


CLASSES = (
    CANIM_OT_avatar_create,
    CANIM_OT_avatar_use_active,
    CANIM_OT_key_add,
    CANIM_OT_key_remove,
    CANIM_OT_key_move,
    CANIM_OT_keys_from_action,
    CANIM_OT_curves_drop,
    CANIM_OT_bake,
    CANIM_OT_set_playing,
    CANIM_OT_remove_guides,
)
