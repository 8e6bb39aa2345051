"""Saving baked canned animations for later use: a .blend asset file, a Unity-ready .fbx and a .glb.

Every file goes through :func:`canned_animations.core.fileio.atomic_output` (temp file beside the target, renamed on
success), so a target is either complete or absent. The exporters run Blender's own operators, which read the
selection and the objects' animation state; each function puts that state back afterwards (selection, active object,
active action and slot, NLA mute/solo flags, the current frame), so exporting never changes the scene.

Anything named ``CANIM_guides*`` (or in a collection so named) is helper geometry and is never exported.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path

import bpy
import numpy as np

from ..core import placement, rotations
from ..core.animation import VARIANTS
from ..core.fileio import atomic_output
from ..formats import integrity
from ..formats.gltf import clips as gltf_clips
from ..formats.gltf import exact as gltf_exact
from ..formats.gltf import fixups as gltf_fixups
from . import compat
from .guides import is_guide

#: Side of the square preview drawn for each action asset, pixels.
PREVIEW_SIZE = 128
#: Names of the temporary NLA tracks the FBX export adds (one take per strip); removed again afterwards.
_FBX_TRACK_PREFIX = "canim.fbx_take."

FBX_OPTIONS = dict(
    # Unity: Y up, -Z forward, metres at scale 1, the conversion baked into the data so the root carries no -90° X.
    axis_forward="-Z",
    axis_up="Y",
    global_scale=1.0,
    apply_unit_scale=True,
    apply_scale_options="FBX_SCALE_ALL",
    bake_space_transform=True,
    object_types={"MESH"},
    use_mesh_modifiers=True,
    mesh_smooth_type="FACE",  # Unity warns about missing smoothing groups otherwise
    add_leaf_bones=False,
    use_custom_props=False,
    path_mode="AUTO",
    embed_textures=False,
    # Animation: every frame sampled, nothing simplified away; one take per NLA strip, named by the strip (set up by
    # export_fbx so each strip is named after its action). All-actions mode would name takes "object|action" and give
    # every object every compatible action in the file.
    bake_anim=True,
    bake_anim_use_all_bones=False,
    bake_anim_use_nla_strips=True,
    bake_anim_use_all_actions=False,
    bake_anim_force_startend_keying=True,
    bake_anim_step=1.0,
    bake_anim_simplify_factor=0.0,
)

GLB_OPTIONS = dict(
    export_format="GLB",
    export_yup=True,
    export_apply=False,
    export_cameras=False,
    export_lights=False,
    export_extras=False,
    export_animations=True,
    # ACTIONS: the active action and every *unmuted strip* (its track may be muted) become one glTF animation each,
    # named by the action; that is exactly the bake's arrangement.
    export_animation_mode="ACTIONS",
    export_force_sampling=True,
    export_frame_step=1,
    export_frame_range=False,
    export_sampling_interpolation_fallback="LINEAR",
    export_optimize_animation_size=False,  # it drops "duplicate" keys: a hold would lose its samples
    export_optimize_animation_keep_anim_object=True,
    export_anim_slide_to_zero=False,
    export_bake_animation=False,
    export_merge_animation="ACTION",
    export_current_frame=False,
)


def known_options(operator, options: dict) -> dict:
    """The options this Blender's exporter knows. Older exporters (4.2 LTS) lack some newer options, whose defaults
    there already behave as we ask (e.g. 4.2's glTF exporter has no sampling-interpolation fallback: it samples
    LINEAR)."""
    known = set(operator.get_rna_type().properties.keys())
    return {name: value for name, value in options.items() if name in known}


@contextlib.contextmanager
def _operator_stderr() -> Iterator[None]:
    """Run an operator with stderr (fd 2) captured: Blender prints the traceback of a Python operator that fails (the
    exporters on a full disk) itself. On failure the captured text becomes a note of the exception (logs and
    ``--debug`` show it); on success it is let through as it was."""
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as captured:
        os.dup2(captured.fileno(), 2)
        try:
            yield
        except Exception as exc:
            exc.add_note(_read_back(captured, saved))
            raise
        else:
            text = _read_back(captured, saved)
            if text:
                sys.stderr.write(text)
        finally:
            os.dup2(saved, 2)
            os.close(saved)


def _read_back(captured, saved: int) -> str:
    sys.stderr.flush()
    os.dup2(saved, 2)
    captured.seek(0)
    return captured.read().decode("utf-8", "replace")


# --------------------------------------------------------------------------------------------------------------------
# What is exported


def exportable(objects: Iterable[bpy.types.Object], *, kinds=("MESH",)) -> list[bpy.types.Object]:
    result = []
    for obj in objects:
        if obj is None or obj in result or is_guide(obj) or obj.type not in kinds:
            continue
        result.append(obj)
    if not result:
        raise ValueError(f"nothing to export: no {'/'.join(kinds)} object among the given ones (guides never count)")
    return result


def object_actions(obj: bpy.types.Object) -> list[tuple[bpy.types.Action, object]]:
    """The actions ``obj`` plays or holds: its active action first, then those of its NLA strips; with their slots."""
    adt = obj.animation_data
    if adt is None:
        return []
    found: list[tuple[bpy.types.Action, object]] = []
    if adt.action is not None:
        found.append((adt.action, compat.get_action_slot(adt)))
    for track in adt.nla_tracks:
        for strip in track.strips:
            if strip.action is not None and all(strip.action != a for a, _ in found):
                found.append((strip.action, compat.get_action_slot(strip)))
    return found


# --------------------------------------------------------------------------------------------------------------------
# Scene state kept across an exporter run


@contextlib.contextmanager
def selected(objects: list[bpy.types.Object]) -> Iterator[None]:
    """Select exactly ``objects`` (the first active) for an operator's ``use_selection``; restore afterwards."""
    view_layer = bpy.context.view_layer
    view_layer.update()  # its object list syncs lazily: an object linked just now is missing until then
    in_layer = set(view_layer.objects)
    missing = [o.name for o in objects if o not in in_layer]
    if missing:
        raise ValueError(f"not in the current view layer, cannot be exported: {', '.join(missing)}")
    was_selected = [o for o in view_layer.objects if o.select_get()]
    was_active = view_layer.objects.active
    try:
        for o in was_selected:
            o.select_set(False)
        for o in objects:
            o.select_set(True)
        view_layer.objects.active = objects[0]
        yield
    finally:
        for o in view_layer.objects:
            o.select_set(False)
        for o in was_selected:
            with contextlib.suppress(ReferenceError, RuntimeError):
                o.select_set(True)
        view_layer.objects.active = was_active


@contextlib.contextmanager
def _animation_state(objects: list[bpy.types.Object]) -> Iterator[None]:
    """Record active action/slot, NLA flags and names, object transforms and the frame; put them all back."""
    scene = bpy.context.scene
    frame = (scene.frame_current, scene.frame_subframe)
    saved = []
    for obj in objects:
        adt = obj.animation_data
        if adt is None:
            saved.append((obj, None))
            continue
        tracks = [(t, t.mute, t.is_solo, t.name, [(s, s.mute, s.name) for s in t.strips]) for t in adt.nla_tracks]
        slot = compat.get_action_slot(adt)
        saved.append((obj, (adt.action, slot, adt.use_tweak_mode, adt.use_nla, tracks)))
    transforms = [(o, o.matrix_basis.copy()) for o in objects]
    try:
        yield
    finally:
        for obj, state in saved:
            adt = obj.animation_data
            if state is None:
                continue
            action, slot, tweak, use_nla, tracks = state
            kept = {t.as_pointer() for t, *_ in tracks}
            for track in list(adt.nla_tracks):
                if track.as_pointer() not in kept:
                    adt.nla_tracks.remove(track)
            for track, mute, _solo, name, strips in tracks:
                track.mute, track.name = mute, name
                for strip, s_mute, s_name in strips:
                    strip.mute, strip.name = s_mute, s_name
            # is_solo is exclusive: setting one clears the others, so set only the one that was solo.
            for track, _mute, solo, *_ in tracks:
                if solo:
                    track.is_solo = True
            adt.use_nla = use_nla
            if adt.action != action:
                adt.action = action
            if action is not None:
                compat.set_action_slot(adt, slot)
            if adt.use_tweak_mode != tweak:
                adt.use_tweak_mode = tweak
        for obj, matrix in transforms:
            obj.matrix_basis = matrix
        scene.frame_set(frame[0], subframe=frame[1])


def _takes_as_strips(objects: list[bpy.types.Object]) -> list[str]:
    """Arrange each object's actions as one unmuted single-strip NLA track each, strip named after the action, every
    other track muted: the FBX exporter's NLA mode then writes exactly one take per action, named by it.

    Must run inside :func:`_animation_state`, which undoes all of it. Returns the take names.
    """
    names = []
    for obj in objects:
        adt = obj.animation_data
        if adt is None:
            continue
        actions = object_actions(obj)
        wanted = {a.name for a, _ in actions}
        for track in adt.nla_tracks:
            for number, strip in enumerate(track.strips):
                if strip.name in wanted:  # strip names are unique per object: free the action names for the takes
                    # short, so a 63-byte action name is never cut (the restore puts the name back)
                    strip.name = f"canim~{number}"
            track.mute = True
            if track.is_solo:  # a solo track would silence the take tracks
                track.is_solo = False
        if adt.use_tweak_mode:
            adt.use_tweak_mode = False
        # The active action stays: the exporter sets it aside while it samples the strips and puts it back before it
        # writes the objects' rest transforms, which so show the active action's pose (else the top strip's).
        for action, slot in actions:
            track = adt.nla_tracks.new()
            track.name = _FBX_TRACK_PREFIX + action.name
            start = action.frame_range[0]
            strip = track.strips.new(action.name, math.floor(start), action)
            compat.set_action_slot(strip, slot)
            strip.name = action.name
            if strip.name != action.name:
                raise RuntimeError(f"{obj.name}: cannot name the FBX take {action.name!r} (got {strip.name!r})")
            names.append(action.name)
        adt.use_nla = True
    return names


# --------------------------------------------------------------------------------------------------------------------
# .blend


def save_blend(
    path: str | os.PathLike,
    *,
    overwrite: bool = False,
    actions: Iterable[bpy.types.Action] = (),
    objects: Iterable[bpy.types.Object] | None = None,
) -> Path:
    """Save a copy of the current file to ``path`` with the canned actions (and their avatars) marked as assets.

    ``actions`` defaults to every action the avatars play or hold. Each gets a fake user and a preview: a drawing of
    its motion path (``asset_generate_preview`` renders only pose actions and needs a camera and a GPU context, which
    a headless Blender lacks). The avatars, marked as assets with a preview too, are ``objects`` (an apply's own
    objects: nothing else of an artist's file is touched), by default every animated object of the scene but the
    guides. The session keeps its own file name (``copy=True``).
    """
    scene = bpy.context.scene
    actions = list(actions)
    candidates = scene.objects if objects is None else objects
    avatars = [o for o in candidates if not is_guide(o) and object_actions(o)]
    if not actions:
        for obj in avatars:
            actions.extend(a for a, _ in object_actions(obj) if a not in actions)
    if not actions:
        raise ValueError("save_blend: no action to save (bake an animation first)")
    for action in actions:
        action.use_fake_user = True
        if action.asset_data is None:
            action.asset_mark()
        _draw_preview(action, action_locations(action))
        action.asset_data.description = action.asset_data.description or f"Canned animation {action.name}"
    for obj in avatars:
        if obj.asset_data is None:
            obj.asset_mark()
        first = object_actions(obj)[0][0]
        _draw_preview(obj, action_locations(first))
    target = Path(path)
    with atomic_output(target, overwrite=overwrite, verify=integrity.check_blend) as tmp:
        # Blender would rename an existing file to .blend1 first; the empty placeholder must go.
        tmp.unlink()
        with _operator_stderr():
            result = bpy.ops.wm.save_as_mainfile(filepath=str(tmp), copy=True, check_existing=False, compress=True)
        if "FINISHED" not in result:
            raise RuntimeError(f"{target}: Blender did not save the file ({result})")
        with contextlib.suppress(FileNotFoundError):
            Path(str(tmp) + "1").unlink()
    return target


#: Keyframe.interpolation as ``foreach_get`` reads it (the enum's value).
_LINEAR = bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items["LINEAR"].value


def fcurve_values(fcurve: bpy.types.FCurve, frames) -> np.ndarray:
    """``fcurve`` at ``frames``, ``(n,)``, as Blender evaluates it.

    A sampled bake (LINEAR keys, constant extrapolation, no modifiers) is read in one ``foreach_get`` of the keys and
    interpolated with numpy, which is what Blender's LINEAR evaluation is; anything else (exact Bezier keys, modifiers,
    other interpolations) goes through Blender's own ``FCurve.evaluate``, one call per frame."""
    frames = np.asarray(frames, dtype=float).reshape(-1)
    points = fcurve.keyframe_points
    n = len(points)
    if n and not fcurve.modifiers and fcurve.extrapolation == "CONSTANT":
        kinds = np.empty(n, dtype=np.int32)
        points.foreach_get("interpolation", kinds)
        if n == 1 or (kinds[:-1] == _LINEAR).all():  # a key's interpolation is that of the segment it starts
            co = np.empty(2 * n, dtype=np.float32)
            points.foreach_get("co", co)
            co = co.reshape(n, 2).astype(float)
            return np.interp(frames, co[:, 0], co[:, 1])  # holds the end values outside, like CONSTANT extrapolation
    return np.array([fcurve.evaluate(f) for f in frames], dtype=float)


def action_locations(
    action: bpy.types.Action,
    frames=None,
    *,
    obj: bpy.types.ID | None = None,
    default=(0.0, 0.0, 0.0),
) -> np.ndarray:
    """The action's ``location`` at ``frames`` (default: every frame of its range), ``(n, 3)``, through
    :func:`fcurve_values`; channels it does not animate read as ``default``. ``obj``: only the F-curves of its slot."""
    if frames is None:
        start, end = action.frame_range
        frames = np.arange(math.floor(start), math.ceil(end) + 1, dtype=float)
    frames = np.asarray(frames, dtype=float).reshape(-1)
    out = np.tile(np.asarray(default, dtype=float), (len(frames), 1))
    for fc in compat.action_fcurves(action, obj):
        if fc.data_path == "location" and 0 <= fc.array_index < 3:
            out[:, fc.array_index] = fcurve_values(fc, frames)
    return out


def preview_pixels(locations: np.ndarray, size: int = PREVIEW_SIZE) -> np.ndarray:
    """RGBA float pixels ``(size, size, 4)`` (bottom row first, as Blender stores them) drawing the motion path seen
    along the axis it varies least in: a line shading from blue (start) to orange (end), a dot at each end."""
    img = np.empty((size, size, 4), dtype=np.float32)
    img[...] = (0.08, 0.08, 0.1, 1.0)
    pts = np.asarray(locations, dtype=float).reshape(-1, 3)
    if len(pts) == 0:
        return img
    spread = np.ptp(pts, axis=0)
    axes = np.sort(np.argsort(spread)[1:])  # the two axes it moves most along, in x-before-y-before-z order
    p2 = pts[:, axes]
    lo, hi = p2.min(axis=0), p2.max(axis=0)
    extent = max(float((hi - lo).max()), 1e-9)
    margin = 0.12 * size
    xy = (p2 - (lo + hi) / 2) / extent * (size - 2 * margin) + size / 2
    # dense resampling so the polyline has no gaps between frames
    seg = np.linalg.norm(np.diff(xy, axis=0), axis=1) if len(xy) > 1 else np.zeros(0)
    u = np.concatenate([[0.0], np.cumsum(seg)])
    n = max(int(u[-1] * 2), 1) + 1
    s = np.linspace(0.0, u[-1], n) if u[-1] > 0 else np.zeros(1)
    dense = np.column_stack([np.interp(s, u, xy[:, 0]), np.interp(s, u, xy[:, 1])]) if u[-1] > 0 else xy[:1]
    frac = s / u[-1] if u[-1] > 0 else np.zeros(len(dense))
    start_rgb, end_rgb = np.array([0.25, 0.55, 1.0]), np.array([1.0, 0.6, 0.15])
    _dots(img, dense, 1.2, start_rgb + (end_rgb - start_rgb) * frac[:, None])
    _dots(img, dense[:1], 4.0, start_rgb[None])
    _dots(img, dense[-1:], 4.0, end_rgb[None])
    return img


def _dots(img: np.ndarray, centres: np.ndarray, radius: float, rgb: np.ndarray) -> None:
    """Paint a disc at each centre (later ones on top), all at once: a stencil of pixel offsets per centre."""
    r = int(np.ceil(radius))
    oy, ox = np.mgrid[-r : r + 1, -r : r + 1]
    ox, oy = ox.ravel(), oy.ravel()
    base = np.floor(centres).astype(int)
    px = base[:, 0:1] + ox  # (n, k)
    py = base[:, 1:2] + oy
    inside = ((px + 0.5 - centres[:, 0:1]) ** 2 + (py + 0.5 - centres[:, 1:2]) ** 2 <= radius**2) & (
        (px >= 0) & (px < img.shape[1]) & (py >= 0) & (py < img.shape[0])
    )
    colours = np.broadcast_to(rgb[:, None, :], (*px.shape, 3))
    img[py[inside], px[inside], :3] = colours[inside]


def _draw_preview(id_block: bpy.types.ID, locations: np.ndarray) -> None:
    preview = id_block.preview_ensure()
    preview.image_size = (PREVIEW_SIZE, PREVIEW_SIZE)
    preview.image_pixels_float.foreach_set(preview_pixels(locations).ravel())


# --------------------------------------------------------------------------------------------------------------------
# .fbx and .glb


def export_fbx(path: str | os.PathLike, objects: Iterable[bpy.types.Object], *, overwrite: bool = False) -> Path:
    """Export ``objects`` (meshes; guides skipped) to a Unity-ready FBX: one take per action, named by the action."""
    objects = exportable(objects)
    target = Path(path)
    with atomic_output(target, overwrite=overwrite, verify=integrity.check_fbx) as tmp:
        with _animation_state(objects), selected(objects):
            takes = _takes_as_strips(objects)
            if not takes:
                raise ValueError(f"{target}: the objects have no action to export")
            with _operator_stderr():
                result = bpy.ops.export_scene.fbx(
                    filepath=str(tmp), use_selection=True, **known_options(bpy.ops.export_scene.fbx, FBX_OPTIONS)
                )
        if "FINISHED" not in result:
            raise RuntimeError(f"{target}: the FBX exporter failed ({result})")
    return target


#: One take of the whole scene: every exported object sampled together over the scene's frames, key times frame / fps
#: (not moved to 0). The exporter names it after the scene (it has no option for the name).
FBX_SCENE_TAKE_OPTIONS = {**FBX_OPTIONS, "bake_anim_use_nla_strips": False, "bake_anim_use_all_actions": False}


def export_fbx_take(
    path: str | os.PathLike,
    objects: Iterable[bpy.types.Object],
    *,
    actions: Mapping[str, bpy.types.Action],
    take: str,
    overwrite: bool = False,
) -> Path:
    """Export ``objects`` (meshes; guides skipped) to a Unity-ready FBX with ONE take, named ``take``, in which every
    object plays its action of ``actions`` (``{object name: action}``, one the object plays or holds) together: an
    animation applied to several objects (``blender.apply``), one take per variant, each object on its own key times
    (its stagger kept).

    The take spans the frames of the actions (the first one's start to the last one's end, whole frames), key times
    ``frame / fps`` of the scene; before its first key and after its last an object holds its end pose, as in Blender.
    Every exported object that has animation must be named. :func:`export_fbx` instead writes one take per action,
    each starting at 0, and keys the other objects at the identity in each: right for one object only."""
    objects = exportable(objects)
    playing = _scene_take_actions(objects, actions)
    first = math.floor(min(action.frame_range[0] for action, _ in playing.values()))
    last = math.ceil(max(action.frame_range[1] for action, _ in playing.values()))
    scene = bpy.context.scene
    target = Path(path)
    with atomic_output(target, overwrite=overwrite, verify=integrity.check_fbx) as tmp:
        with _animation_state(objects), selected(objects), _scene_as_take(scene, take, first, last):
            for obj in objects:
                if obj.name in playing:
                    _play_alone(obj, *playing[obj.name])
            with _operator_stderr():
                result = bpy.ops.export_scene.fbx(
                    filepath=str(tmp),
                    use_selection=True,
                    **known_options(bpy.ops.export_scene.fbx, FBX_SCENE_TAKE_OPTIONS),
                )
        if "FINISHED" not in result:
            raise RuntimeError(f"{target}: the FBX exporter failed ({result})")
    return target


def _scene_take_actions(objects: list[bpy.types.Object], actions: Mapping[str, bpy.types.Action]) -> dict:
    """``{object name: (action, slot)}`` of ``actions``; refuses a name not exported, an action the object neither
    plays nor holds, and an animated object with no action named (the take would play whatever it plays now)."""
    by_name = {obj.name: obj for obj in objects}
    unknown = sorted(set(actions) - set(by_name))
    if unknown:
        raise ValueError(f"actions for objects that are not exported: {', '.join(unknown)}")
    unnamed = [o.name for o in objects if o.name not in actions and object_actions(o)]
    if unnamed:
        raise ValueError(f"no action named for the animated objects {', '.join(unnamed)}")
    if not actions:
        raise ValueError("export_fbx_take: name an action for at least one object")
    playing = {}
    for name, action in actions.items():
        slots = {a.name: (a, slot) for a, slot in object_actions(by_name[name])}
        if action is None or action.name not in slots or slots[action.name][0] != action:
            raise ValueError(f"{name}: neither plays nor holds the action {getattr(action, 'name', action)!r}")
        playing[name] = slots[action.name]
    return playing


def _play_alone(obj: bpy.types.Object, action: bpy.types.Action, slot) -> None:
    """Make ``action`` (its ``slot``) ``obj``'s active action with the NLA off: the object plays it and nothing else.
    Must run inside :func:`_animation_state`, which puts the action, slot, NLA and tweak mode back."""
    adt = obj.animation_data
    if adt.use_tweak_mode:  # the active action is read-only in tweak mode
        adt.use_tweak_mode = False
    adt.use_nla = False
    if adt.action != action:
        adt.action = action
    compat.set_action_slot(adt, slot)


@contextlib.contextmanager
def _scene_as_take(scene: bpy.types.Scene, name: str, first: int, last: int) -> Iterator[None]:
    """Name ``scene`` ``name`` and set its frame range to ``first``..``last`` for the exporter's scene take (named
    after the scene, over its frame range); both put back afterwards."""
    saved = (scene.name, scene.frame_start, scene.frame_end)
    clash = bpy.data.scenes.get(name)
    if clash is not None and clash != scene:
        raise ValueError(f"cannot name the FBX take {name!r}: another scene has that name")
    try:
        scene.name = name
        scene.frame_start = first  # first: a start past the old end moves the end along, an end before it the start
        scene.frame_end = last
        if scene.name != name or (scene.frame_start, scene.frame_end) != (first, last):
            got = f"{scene.name!r}, frames {scene.frame_start}-{scene.frame_end}"
            raise ValueError(f"cannot make the scene the FBX take {name!r}, frames {first}-{last} (got {got})")
        yield
    finally:
        scene.name = saved[0]
        scene.frame_start = saved[1]
        scene.frame_end = saved[2]


#: The channels a motion gives the glTF file exactly: Blender's data path and the glTF target path.
_NATIVE_GLTF_PATHS = (("location", "translation"), ("scale", "scale"))
#: A baked avatar's channels: its Samples field, Blender's data path, the glTF path and the Z-up -> Y-up map.
_BAKED_CHANNELS = (
    ("location", "location", "translation", gltf_clips.Y_UP["translation"]),
    ("rotation", "rotation_quaternion", "rotation", gltf_clips.ROTATION_Y_UP),
    ("scale", "scale", "scale", gltf_clips.Y_UP["scale"]),
)
#: How far (relative to the values) the baked keys may be from the motion written in their place.
BAKE_CHECK_TOLERANCE = 1e-4


def _plain_object(name: str, obj: bpy.types.Object) -> None:
    """Refuse an object whose glTF node transform is not its ``location`` / ``rotation`` / ``scale``."""
    if obj.parent is not None:
        raise ValueError(f"{name}: glTF clips from a motion need an object without a parent (it has {obj.parent.name})")
    deltas = (
        tuple(obj.delta_location) != (0.0, 0.0, 0.0)
        or tuple(obj.delta_scale) != (1.0, 1.0, 1.0)
        or tuple(obj.delta_rotation_quaternion) != (1.0, 0.0, 0.0, 0.0)
        or tuple(obj.delta_rotation_euler) != (0.0, 0.0, 0.0)
    )
    if deltas:
        raise ValueError(f"{name}: glTF clips from a motion need an object without delta transforms")
    if obj.rotation_mode != "QUATERNION":  # the bake keyed it in its own mode; check_baked reads quaternion keys
        raise ValueError(
            f"{name}: glTF clips from a motion need a quaternion avatar (its rotation mode is {obj.rotation_mode}); "
            "export it without motions"
        )


def _motion_objects(objects: Iterable[bpy.types.Object], motions: Mapping[str, object]) -> dict:
    """``{name: object}`` of the objects ``motions`` names (each exported, plain)."""
    by_name = {obj.name: obj for obj in objects}
    unknown = sorted(set(motions) - set(by_name))
    if unknown:
        raise ValueError(f"motions for objects that are not exported: {', '.join(unknown)}")
    for name in motions:
        _plain_object(name, by_name[name])
    return {name: by_name[name] for name in motions}


def glb_native_samplers(objects: Iterable[bpy.types.Object], motions: Mapping[str, object]) -> dict:
    """``{(animation name, node name, glTF path): gltf.clips.NativeSampler}`` (Y up) for the location and scale of
    each object named in ``motions`` (``{object name: core Motion}``; the motion's bake is on that object), both
    variants: the exact channels. A channel the core samples (``motion.native_channels`` gives None) or that needs
    more keys than ``gltf.exact.DENSE_MAX_DEPTH`` allows is left out (it stays sampled).

    The object must have no parent and no delta transforms: the glTF node's translation and scale are then the
    object's ``location`` and ``scale``."""
    _motion_objects(objects, motions)
    samplers = {}
    for name, motion in motions.items():
        for variant in VARIANTS:
            channels = motion.native_channels(variant)
            for channel, path in _NATIVE_GLTF_PATHS:
                native = channels.get(channel)
                dense = native is not None and native.dense  # keys at frames in a segment: sampled is as good
                sampler = None if native is None or dense else gltf_exact.native_sampler(native)
                if sampler is not None:
                    key = (motion.animation.action_name(variant), name, path)
                    samplers[key] = sampler.mapped(gltf_clips.Y_UP[path])
    return samplers


def glb_clips(
    objects: Iterable[bpy.types.Object], motions: Mapping[str, object], *, fps: float, exact: bool = False
) -> dict:
    """``{animation name: {(node name, glTF path): NativeSampler}}``: both clips of each object named in ``motions``
    (``{object name: core Motion}``, each baked on that object), written from the motion: every channel sampled once
    per frame (LINEAR, times ``frame / fps``; rotations sign-continuous, the first with w >= 0); with ``exact``,
    location and scale from :func:`glb_native_samplers` where the motion has them exactly.

    Each object's baked actions are checked against its motion first (:func:`check_baked`)."""
    plain = _motion_objects(objects, motions)
    native = glb_native_samplers(objects, motions) if exact else {}
    clips: dict = {}
    for name, motion in motions.items():
        check_baked(plain[name], motion)
        for variant, samples in motion.sample_frames().items():
            action = motion.animation.action_name(variant)
            times = samples.frame / float(fps)
            rotation = samples.rotation * (1.0 if samples.rotation[0, 0] >= 0 else -1.0)
            values = {"location": samples.location, "rotation": rotation, "scale": samples.scale}
            clip = clips.setdefault(action, {})
            for field, _, path, to_y_up in _BAKED_CHANNELS:
                sampled = gltf_clips.NativeSampler("LINEAR", times, values[field] @ to_y_up.T)
                clip[(name, path)] = native.get((action, name, path), sampled)
    return clips


def applied_clips(applied, objects: Iterable[bpy.types.Object], *, fps: float) -> dict:
    """``{clip name: {(node name, glTF path): NativeSampler}}`` of an apply (``blender.apply.ApplyResult``): one clip
    per variant, named as a single bake's (``NAME.interpolating``), with every one of ``objects`` in it on its own
    keyed frames (its stagger kept; times ``frame / fps``), written from the poses the apply keyed. Each node's
    transform is what Blender shows: the keyed channels with the object's delta transforms, under its (static) parent
    relation to the nearest exported ancestor."""
    objects = list(objects)
    bpy.context.view_layer.update()  # world matrices of objects just keyed or moved are stale until then
    clips: dict = {}
    for obj in objects:
        to_node = _node_from_basis(obj, objects)
        for variant, (frames, location, rotation, scale) in applied.poses[obj.name].items():
            clip = clips.setdefault(applied.animation.action_name(variant), {})
            values = _node_values(obj, to_node, location, rotation, scale)
            times = np.asarray(frames, dtype=float) / float(fps)
            for field, _, path, to_y_up in _BAKED_CHANNELS:
                clip[(obj.name, path)] = gltf_clips.NativeSampler("LINEAR", times, values[field] @ to_y_up.T)
    return clips


def _node_from_basis(obj: bpy.types.Object, exported: list) -> np.ndarray | None:
    """The 4x4 matrix from ``obj``'s basis to its glTF node's local transform (the nearest exported ancestor's
    space), or None when it is the identity (no parent: the node is the basis)."""
    if obj.parent is None:
        return None
    ancestor = obj.parent
    while ancestor is not None and ancestor not in exported:
        ancestor = ancestor.parent
    above = np.eye(4) if ancestor is None else np.linalg.inv(np.array(ancestor.matrix_world))
    return above @ np.array(obj.matrix_world) @ np.linalg.inv(np.array(obj.matrix_basis))


def _node_values(obj, to_node, location, rotation, scale) -> dict[str, np.ndarray]:
    """The node's translation, rotation (wxyz, sign-continuous, the first with w >= 0) and scale per frame: Blender's
    basis T(location + delta) R(delta ⊗ rotation) S(scale * delta), then ``to_node``."""
    delta = placement.quaternions_of(_delta_rotation(obj), _delta_mode(obj))
    location = np.asarray(location) + np.array(obj.delta_location)
    rotation = rotations.multiply(delta, np.asarray(rotation))
    scale = np.asarray(scale) * np.array(obj.delta_scale)
    if to_node is not None:
        location, rotation, scale = _compose(to_node, location, rotation, scale)
    rotation = rotations.make_sign_continuous(rotation)
    return {"location": location, "rotation": rotation * np.where(rotation[:1, :1] >= 0, 1.0, -1.0), "scale": scale}


def _delta_mode(obj) -> str:
    return obj.rotation_mode if obj.rotation_mode != "AXIS_ANGLE" else "QUATERNION"


def _delta_rotation(obj) -> list[float]:
    """The object's delta rotation in :func:`_delta_mode` (axis-angle objects have none)."""
    if obj.rotation_mode == "QUATERNION":
        return list(obj.delta_rotation_quaternion)
    if obj.rotation_mode == "AXIS_ANGLE":
        return [1.0, 0.0, 0.0, 0.0]
    return list(obj.delta_rotation_euler)


def _compose(matrix: np.ndarray, location, rotation, scale) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """TRS of ``matrix @ T(location) R(rotation) S(scale)`` per row (no shear: a parent relation that scales unevenly
    under a rotation is refused, as no TRS holds it)."""
    linear = rotations.to_matrix(rotation) * np.asarray(scale)[:, None, :]
    linear = matrix[:3, :3] @ linear
    translation = location @ matrix[:3, :3].T + matrix[:3, 3]
    lengths = np.linalg.norm(linear, axis=1)  # column lengths
    signs = np.where(np.linalg.det(linear) < 0, -1.0, 1.0)
    lengths[:, 0] *= signs
    unit = linear / lengths[:, None, :]
    if not np.allclose(unit.transpose(0, 2, 1) @ unit, np.eye(3), atol=1e-6):
        raise ValueError("the object's parent relation shears it (uneven scale under a rotation): no glTF TRS holds it")
    return translation, rotations.from_matrix(unit), lengths


def check_baked(obj: bpy.types.Object, motion) -> None:
    """Refuse (ValueError) when ``obj``'s baked actions are not ``motion``'s: at each key of their location,
    quaternion and scale F-curves the value must be the motion's there (to :data:`BAKE_CHECK_TOLERANCE`, relative;
    quaternions up to sign). A motion edited after its bake would otherwise be exported under the bake's name."""
    actions = {action.name: action for action, _ in object_actions(obj)}
    keyed = {}  # (variant, field) -> [(n, 2) frame and value per component]
    rotation_curves = {}  # variant -> its four quaternion F-curves
    for variant in VARIANTS:
        name = motion.animation.action_name(variant)
        if name not in actions:
            raise ValueError(f"{obj.name}: no baked {name} action to export (bake the animation first)")
        curves = {(f.data_path, f.array_index): f for f in compat.action_fcurves(actions[name], obj)}
        for field, data_path, _, _ in _BAKED_CHANNELS:
            width = 4 if field == "rotation" else 3
            found = [curves[(data_path, i)] for i in range(width) if (data_path, i) in curves]
            if len(found) != width:
                raise ValueError(f"{obj.name}: {name} has no {data_path} keys to check against the motion")
            keyed[variant, field] = [_keys(fcurve) for fcurve in found]
            rotation_curves[variant] = found if field == "rotation" else rotation_curves.get(variant)
    frames = np.unique(np.concatenate([k[:, 0] for parts in keyed.values() for k in parts]))
    expected = motion.sample(frames / motion.animation.fps)  # once for every key of both actions
    for (variant, field), parts in keyed.items():
        if field == "rotation" and not all(np.array_equal(k[:, 0], parts[0][:, 0]) for k in parts):
            parts = _on_common_frames(rotation_curves[variant], frames)  # the artist's own channels: each its frames
        off = _largest_difference(getattr(expected[variant], field), frames, field, parts)
        if off > BAKE_CHECK_TOLERANCE:
            name = f"{motion.animation.action_name(variant)}.{field}"
            raise ValueError(f"{obj.name}: {name} is {off:.3g} off the motion to export: re-bake it")


def _on_common_frames(fcurves: list, frames: np.ndarray) -> list[np.ndarray]:
    """Each F-curve's ``(n, 2)`` frame and Blender's value at every one of ``frames``."""
    return [np.column_stack([frames, [fcurve.evaluate(f) for f in frames]]) for fcurve in fcurves]


def _keys(fcurve: bpy.types.FCurve) -> np.ndarray:
    """``(n, 2)`` frame and value of each key."""
    co = np.empty(2 * len(fcurve.keyframe_points), dtype=np.float64)
    fcurve.keyframe_points.foreach_get("co", co)
    return co.reshape(-1, 2)


def _largest_difference(expected: np.ndarray, frames: np.ndarray, field: str, parts: list[np.ndarray]) -> float:
    """The motion's values (``expected`` at ``frames``) against the keyed ones, relative to their size; a
    quaternion's four components are keyed on the same frames and compared whole, up to sign."""
    at = [np.searchsorted(frames, k[:, 0]) for k in parts]
    if field == "rotation":
        if not all(np.array_equal(a, at[0]) for a in at):
            return math.inf
        q = np.column_stack([k[:, 1] for k in parts])
        q = q / np.maximum(np.linalg.norm(q, axis=1, keepdims=True), 1e-300)  # as Blender turns the object
        return float(np.abs(1.0 - np.abs(np.einsum("ij,ij->i", q, expected[at[0]]))).max(initial=0.0))
    off = 0.0
    for component, (keys, index) in enumerate(zip(parts, at, strict=True)):
        scale = 1.0 + float(np.abs(keys[:, 1]).max(initial=0.0))
        off = max(off, float(np.abs(expected[index, component] - keys[:, 1]).max(initial=0.0)) / scale)
    return off


def export_glb(
    path: str | os.PathLike,
    objects: Iterable[bpy.types.Object],
    *,
    overwrite: bool = False,
    fps: float | None = None,
    motions: Mapping[str, object] | None = None,
    exact: bool = False,
    clips: Mapping[str, Mapping] | None = None,
) -> Path:
    """Export ``objects`` (meshes; guides skipped) to a binary glTF: one animation per action, named by the action,
    sampled every frame with LINEAR interpolation, key times ``frame / fps``, rotations as sign-continuous
    quaternions, each preset's ``NAME.interpolating`` clip before its ``NAME.approximating`` one (see
    :mod:`canned_animations.formats.gltf.fixups`).

    ``fps``: the clips' frame rate; default the scene's, ``render.fps / render.fps_base`` (what Blender plays and the
    FBX exporter writes). A bake's own ``animation.fps`` differs from it by float32 rounding of the base only.

    ``motions`` (``{object name: core Motion}``, the motions baked on those objects; every exported object that has
    an action must be named): the clips are written from the motions (:func:`glb_clips`, the same per-frame values
    the bake keyed, checked against the bake first) and Blender's exporter writes the rest of the file without
    animation: a third of the time, the exporter's per-frame Python being most of an export. With ``exact``, location
    and scale come from the motion's curves (CUBICSPLINE, or LINEAR / STEP where a whole channel is so); rotations
    stay sampled LINEAR. Without ``motions`` (the default) Blender's exporter samples every channel.

    ``clips`` (``{clip name: {(node name, glTF path): NativeSampler}}``, e.g. :func:`applied_clips`): the clips
    written as given, the exporter writing the rest without animation (not with ``motions``)."""
    objects = exportable(objects)
    if clips is not None and motions:
        raise ValueError("export_glb: clips or motions, not both")
    target = Path(path)
    render = bpy.context.scene.render
    written_rates = gltf_fixups.exporter_rates(render.fps, render.fps_base)
    if fps is None:
        fps = render.fps / render.fps_base
    if exact and not motions:
        raise ValueError("an exact .glb needs the motions baked on the objects")
    if motions:
        clips = glb_clips(objects, motions, fps=fps, exact=exact)
        _every_animated_object_named(objects, motions)
    options = known_options(bpy.ops.export_scene.gltf, GLB_OPTIONS)
    if clips is not None:
        options["export_animations"] = False
    with atomic_output(target, overwrite=overwrite, verify=integrity.check_glb) as tmp:
        with _animation_state(objects), selected(objects):
            if clips is None:
                _unmute_strips_for_gltf(objects, by_track="export_merge_animation" not in options)
            with _operator_stderr():
                result = bpy.ops.export_scene.gltf(filepath=str(tmp), use_selection=True, **options)
        if "FINISHED" not in result:
            raise RuntimeError(f"{target}: the glTF exporter failed ({result})")
        # Before the rename: the exporter's key times made frame / fps (it divides by fps * fps_base, wrong whenever
        # the base is not 1: 12.5 fps played at 11.52), or the motions' clips added; rotations made sign-continuous
        # (the exporter canonicalises each sample on its own, so q and -q alternate), and the interpolating clip put
        # first (the one engines play by default).
        if clips is None:
            gltf_fixups.retime_glb(tmp, fps, written_rates=written_rates)
        else:
            gltf_clips.add_animations(tmp, clips)
        gltf_fixups.fix_glb(tmp)
    return target


def _every_animated_object_named(objects: list[bpy.types.Object], motions: Mapping[str, object]) -> None:
    """Refuse a file whose clips come from motions when another exported object has an action of its own (the
    exporter runs without animation then, and would drop it)."""
    unnamed = [o.name for o in objects if o.name not in motions and object_actions(o)]
    if unnamed:
        raise ValueError(f"no motion given for the animated objects {', '.join(unnamed)}; give one for each or none")


def _unmute_strips_for_gltf(objects: list[bpy.types.Object], *, by_track: bool) -> None:
    """ACTIONS mode skips muted strips (not muted tracks): unmute ours (``_animation_state`` mutes them back). 4.2's
    exporter (``by_track``: no export_merge_animation) merges NLA animations by track name and names them after the
    track; a track named after its action makes that the same as 4.4+'s merge by action."""
    for obj in objects:
        adt = obj.animation_data
        for track in adt.nla_tracks if adt is not None else ():
            for strip in track.strips:
                strip.mute = False
            if by_track and len(track.strips) > 0 and track.strips[0].action is not None:
                track.name = track.strips[0].action.name  # _animation_state puts the name back
