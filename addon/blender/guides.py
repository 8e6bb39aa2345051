"""Viewport guides: both paths, the keys and the Bezier control polygons drawn as objects in ``CANIM_guides``.

Everything lives in one collection per scene, named ``CANIM_guides`` (Blender may append ``.001``), marked with a
custom property, excluded from render (``hide_render``) and never exported (the exporters skip ``CANIM_guides*``).
Nothing is computed here: the paths are poly splines through the core's samples, the polygons are the core curves'
control points. Colours are :data:`canned_animations.viz.COLOURS`, set as material colour *and* object colour, so
they show in Solid mode with either colour type.

- :func:`show_guides` draws (replacing any guides the scene had: never stacks).
- :func:`remove_guides` removes the objects and the curve, mesh and material data they used (no orphans).

Drawing again over guides of the same animation updates them in place: each guide object carries its role
(:data:`ROLE_PROPERTY`), so its curve or mesh is refilled (bulk ``foreach_set`` where the point counts hold) and
only the guides no longer wanted are removed. The key markers are updated in place while the key count holds (a
marker being dragged is never deleted under the transform) and rebuilt when keys are added or removed.

The key markers are the keys' handles in the viewport: each is selectable (the other guides are not), carries its
key's index (:data:`MARKER_PROPERTY`) and stands at the key's pose as the key gives it: location, rotation in the
key's own representation (Euler angles in its order, or a quaternion) and scale, its own size in ``delta_scale``;
it has the avatar's parent, so its transform is the key's in the space the avatar is animated in. Moving, rotating
or scaling one is read back by :func:`marker_edits` (against the pose it was placed at, :func:`remember_pose`), so
only what the user changed goes into the key.

Each key marker is named ``key I @ T s`` (I from 1, as the panel's key list) and draws its name (``show_name``), so no
text geometry is needed and the label always faces the view. Dense presets stay readable: each marker is no bigger
than a share of the steps to its neighbouring keys and of the avatar (:func:`marker_radii`), the lines are thinner
than most markers, and only a subset of at most :data:`MAX_LABELS` markers shows its label (:func:`labelled_keys`:
the first and the last key and every k-th, one per cluster); the others keep their name with ``show_name`` off.
Tangent handles are thinner than the paths, with a small dot at each free end; they are drawn in front
(``show_in_front``), so every key's in and out handle shows even where it is shorter than the key's marker. A step
segment has no handles (it holds, then jumps: its chain piece is only the chord).

Corners and steps of the path through the keys are marked (:func:`key_kinds`): a corner key (its arriving and
leaving handles not aligned: a corner tangent, broken velocities, a linear neighbour) gets a small cross through its
marker, a step key (its segment holds the pose) a frame round its marker; each variant's path breaks where a step
jumps, and the jump (from the held pose to the next key's) is drawn as a thin line of its own. Both in the palette's
``c0`` colour, the one for junctions where the motion is not smooth.

With ``frames`` the path frame shows too (:func:`frame_axes`): the avatar's forward, up and side axes as the bake
turns it, small thin lines every few frames along the path through the keys (from the motion's samples: their
rotation applied to the avatar's own axes), in the three colours of :data:`FRAME_COLOURS`, drawn in front, so an
artist sees the orientation (follow_path's above all) before baking.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import bmesh
import bpy
import numpy as np
from mathutils import Matrix

from ..core import animation as core_animation
from ..core import motion as core_motion
from ..core import placement
from ..core import rotations as core_rotations
from ..viz import COLOURS
from .avatar import find_avatar

#: What is named (or collected under a collection named) so is helper geometry: never exported, never rendered.
GUIDES_PREFIX = "CANIM_guides"
COLLECTION_NAME = GUIDES_PREFIX
#: Custom property on the guides' collection, objects and data: the animation's name. What carries it is ours to delete.
GUIDE_PROPERTY = "canim_guide"
#: Custom property on each guide object: its role (the name it was made with), so drawing again finds and refills it.
ROLE_PROPERTY = "canim_role"
#: Custom properties of a weighted-handle marker (the end of a key's free handle, which the user drags): its key and
#: side (``"3.left"``), and the location it was placed at (what :func:`handle_edit` compares with).
HANDLE_PROPERTY = "canim_handle"
HANDLE_AT_PROPERTY = "canim_handle_at"
#: A handle marker's radius, as a share of its key marker's.
HANDLE_MARKER_FRACTION = 0.5
#: Custom property on each key marker: the index (from 0) of its key in the animation's (and the panel's) key list.
MARKER_PROPERTY = "canim_key"
#: Custom property on each key marker: the pose it was placed at (location, rotation values, scale: 10 floats), what
#: :func:`marker_edits` compares the marker with.
POSE_PROPERTY = "canim_pose"
#: The paths are sampled this many times per frame (smooth lines also where the avatar moves fast).
OVERSAMPLE = 4
#: Line thickness (bevel radius) and key marker radius, as fractions of the path's largest extent (before the caps).
LINE_FRACTION = 0.004
MARKER_FRACTION = 0.015
#: Marker radius caps: this share of the distance to the previous and to the next key (markers never merge, the path
#: shows between them) and of the avatar's size (a marker never hides the avatar).
MARKER_SPACING_FRACTION = 0.3
MARKER_AVATAR_FRACTION = 0.25
#: The paths are at most this share of the median marker radius thick (the markers stand out of the line).
LINE_MARKER_FRACTION = 0.5
#: Thickness of the control polygon and of the tangent handles, and radius of the handles' end dots, per path thickness.
POLYGON_LINE_FRACTION = 0.5
HANDLE_LINE_FRACTION = 0.3
HANDLE_DOT_FRACTION = 1.0
#: Corner crosses: each arm reaches this far from the key, per its marker's radius; step frames are cubes of this
#: half-size per marker radius; both of the control polygon's thickness. The colour of corners, steps and jumps.
CORNER_ARM_FRACTION = 1.8
STEP_FRAME_FRACTION = 1.4
MARK_COLOUR = "c0"
#: At most this many key markers show their label in the viewport (more pile up into an unreadable block), and no two
#: labelled keys closer than this share of the keys' largest extent (a cluster of keys gets one label).
MAX_LABELS = 16
LABEL_SPACING_FRACTION = 0.12
#: Path-frame axes: one set every this many frames (farther apart where there would be more than MAX_FRAME_AXES
#: sets), each axis this share of the avatar's size long but at most FRAME_AXIS_EXTENT_FRACTION of the keys' extent.
FRAME_AXES_EVERY = 4
MAX_FRAME_AXES = 64
FRAME_AXIS_AVATAR_FRACTION = 0.75
FRAME_AXIS_EXTENT_FRACTION = 0.08
#: The path frame's axes: the avatar's forward (follow_path's forward axis, else local +Y), its up (local +Z; local +Y
#: when the forward axis is ±Z) and its side (forward × up: its right), in colours no other guide uses.
FRAME_AXIS_NAMES = ("forward", "up", "side")
FRAME_COLOURS: dict[str, tuple[float, float, float]] = {
    "frame_forward": (0.95, 0.78, 0.08),
    "frame_up": (0.05, 0.72, 0.78),
    "frame_side": (0.62, 0.28, 0.88),
}


@dataclass
class Guides:
    """What :func:`show_guides` made: the collection and its objects by role."""

    collection: bpy.types.Collection
    paths: dict = field(default_factory=dict)  # variant -> curve object
    polygons: dict = field(default_factory=dict)  # variant -> curve object (control polygon)
    handles: dict = field(default_factory=dict)  # variant -> curve object (tangent handles), when asked for
    handle_dots: dict = field(default_factory=dict)  # variant -> mesh object (a dot at each handle's free end)
    handle_markers: list = field(default_factory=list)  # the weighted handles' end markers (draggable)
    handle_lines: bpy.types.Object | None = None  # the lines from each key to its weighted handles' ends
    jumps: dict = field(default_factory=dict)  # variant -> curve object (a step's jump), when there are steps
    corners: bpy.types.Object | None = None  # crosses through the corner keys' markers, when there are any
    steps: bpy.types.Object | None = None  # frames round the step keys' markers, when there are any
    frames: dict = field(default_factory=dict)  # "forward" / "up" / "side" -> curve object (path frame), when asked
    frame_numbers: tuple = ()  # the frames whose path frame is drawn
    markers: list = field(default_factory=list)  # key markers, in key order
    marker_radii: list = field(default_factory=list)  # per key, in key order
    key_kinds: tuple = ()  # per key: "smooth", "corner" or "step" (key_kinds)
    line: float = 0.0  # the paths' bevel radius

    @property
    def objects(self) -> list[bpy.types.Object]:
        return [
            *self.paths.values(),
            *self.polygons.values(),
            *self.handles.values(),
            *self.handle_dots.values(),
            *self.jumps.values(),
            *(obj for obj in (self.corners, self.steps) if obj is not None),
            *self.frames.values(),
            *self.markers,
            *self.handle_markers,
            *(obj for obj in (self.handle_lines,) if obj is not None),
        ]


# --------------------------------------------------------------------------------------------------------------------
# Finding and removing


def is_guide(obj: bpy.types.Object) -> bool:
    """Whether ``obj`` is one of our guides (a line, a dot, a key marker): marked by us, named so, or in a collection
    named so (a renamed marker, the user's own object moved in among them). Guides are drawings of an animation,
    never objects to animate (apply) or export: the one rule for both."""
    if GUIDE_PROPERTY in obj or MARKER_PROPERTY in obj or obj.name.startswith(GUIDES_PREFIX):
        return True
    return any(c.name.startswith(GUIDES_PREFIX) for c in obj.users_collection)


def guides_collection(scene: bpy.types.Scene) -> bpy.types.Collection | None:
    """The scene's guides collection (a child of the scene's master collection), if any."""
    for child in scene.collection.children:
        if child.name.startswith(GUIDES_PREFIX) and GUIDE_PROPERTY in child:
            return child
    return None


def key_markers_in(scene: bpy.types.Scene) -> list[bpy.types.Object]:
    """The key markers among ``scene``'s guides (none when no guides are shown)."""
    collection = guides_collection(scene)
    return [] if collection is None else [o for o in collection.objects if MARKER_PROPERTY in o]


def remove_guides(scene: bpy.types.Scene) -> int:
    """Remove the scene's guides: objects, collection and the data only they used. Returns the objects removed."""
    collection = guides_collection(scene)
    if collection is None:
        return 0
    objects = list(collection.all_objects)
    _remove_objects(objects)
    bpy.data.collections.remove(collection)
    return len(objects)


def _remove_objects(objects: list[bpy.types.Object]) -> None:
    """Remove guide objects and the curve / mesh / material data only they used; in one batch (removing objects one
    by one re-scans the file's data each time: 0.19 s for 1,000 markers against 0.01 s)."""
    if not objects:
        return  # a batch removal of nothing still makes Blender re-sync every collection and object
    data = {obj.data for obj in objects if obj.data is not None}
    materials = {slot.material for obj in objects for slot in obj.material_slots if slot.material is not None}
    bpy.data.batch_remove(objects)
    for block in data:
        _remove_if_ours(block)
    for material in materials:
        _remove_if_ours(material)


def _remove_if_ours(block: bpy.types.ID) -> None:
    """Remove a curve / mesh / material that we made and nothing else uses any more."""
    if GUIDE_PROPERTY not in block or block.users > 0:
        return
    for kind, blocks in ((bpy.types.Curve, bpy.data.curves), (bpy.types.Mesh, bpy.data.meshes)):
        if isinstance(block, kind):
            blocks.remove(block)
            return
    if isinstance(block, bpy.types.Material):
        bpy.data.materials.remove(block)


# --------------------------------------------------------------------------------------------------------------------
# Drawing


def show_guides(
    scene: bpy.types.Scene,
    motion: core_motion.Motion | core_animation.Animation,
    obj: bpy.types.Object | None = None,
    *,
    handles: bool = False,
    frames: bool = False,
    oversample: int = OVERSAMPLE,
    weighted: dict | None = None,
) -> Guides:
    """Draw the guides of ``motion`` (an animation is compiled here) into the scene's ``CANIM_guides`` collection:
    the guides it holds of the same animation are updated in place (those no longer wanted removed), any others
    replaced, so guides never stack.

    Per variant a path (poly splines through the samples, broken where a step jumps; the jumps drawn apart) and the
    control polygon of its Bezier pieces; one marker per key, named ``key I @ T s`` (I from 1), of
    :func:`marker_radii`, the :func:`labelled_keys` showing that label in the viewport; the corner and step keys of
    :func:`key_kinds` marked (a cross, a frame); with ``handles`` also each key's tangent handles (the segments from a
    piece's end points to their inner control points, thinner than the paths, drawn in front; none on a step piece)
    with a dot at each inner control point; with ``frames`` the path frame of :func:`frame_axes` (three curve objects,
    one per axis, drawn in front). ``obj`` (default: the scene's avatar of this animation) only places the
    guides: when the avatar has a parent, they sit in the parent's space, as the avatar's path does. ``weighted``:
    ``{(key index, "left" | "right"): location}``, the ends of the keys' weighted handles, each drawn as a small
    selectable marker the user drags (:func:`handle_edit` reads it back) and a line to its key, drawn in front.
    """
    if isinstance(oversample, bool) or not isinstance(oversample, int) or oversample < 1:
        raise ValueError(f"oversample must be a positive integer, got {oversample!r}")
    motion = core_motion.of(motion)
    animation = motion.animation
    obj = obj if obj is not None else find_avatar(scene, animation.name)
    samples = motion.sample_frames(fps=animation.fps * oversample)
    curves, polygons = motion.curves, motion.control_polygons()
    key_points = np.array([k.location for k in animation.keys])
    extent = max(float(np.ptp(key_points, axis=0).max()), animation.avatar_size, 1e-3)
    radii = marker_radii(animation)
    line = min(LINE_FRACTION * extent, LINE_MARKER_FRACTION * float(np.median(radii)))
    kinds = key_kinds(motion)

    collection, old, old_markers, strays = _collection_for(scene, animation.name)
    result = Guides(collection, marker_radii=radii.tolist(), key_kinds=kinds, line=line)

    def curve(role: str, polylines, colour: str, bevel: float) -> bpy.types.Object:
        name = f"{GUIDES_PREFIX}.{role}"
        return poly_curve(name, polylines, colour, collection, bevel=bevel, reuse=old.pop(name, None))

    for variant in core_animation.VARIANTS:
        tag = f"{animation.name}.{variant}"
        runs, jumps = path_runs(motion, variant, samples[variant])
        result.paths[variant] = curve(f"path.{tag}", runs, variant, line)
        if jumps:
            result.jumps[variant] = curve(f"jumps.{tag}", jumps, MARK_COLOUR, HANDLE_LINE_FRACTION * line)
        result.polygons[variant] = curve(f"control.{tag}", [polygons[variant]], "control", POLYGON_LINE_FRACTION * line)
        if handles:
            # The pieces of the chain through the keys are its segments: a step's piece is only its chord.
            pieces = None if variant != "interpolating" else [i for i, s in enumerate(motion.segments) if s != "step"]
            segments = handle_segments(curves[variant], pieces=pieces)
            result.handles[variant] = curve(f"handles.{tag}", segments, "handles", HANDLE_LINE_FRACTION * line)
            name = f"{GUIDES_PREFIX}.handle_ends.{tag}"
            result.handle_dots[variant] = dots(
                name,
                np.array([seg[-1] for seg in segments]).reshape(-1, 3),
                "handles",
                collection,
                radius=HANDLE_DOT_FRACTION * line,
                reuse=old.pop(name, None),
            )
            for guide in (result.handles[variant], result.handle_dots[variant]):
                guide.show_in_front = True  # a handle shorter than its key's marker shows through it
    marks = POLYGON_LINE_FRACTION * line
    corner_keys = [i for i, kind in enumerate(kinds) if kind == "corner"]
    if corner_keys:
        crosses = [bar for i in corner_keys for bar in _cross(key_points[i], CORNER_ARM_FRACTION * float(radii[i]))]
        result.corners = curve(f"corners.{animation.name}", crosses, MARK_COLOUR, marks)
    step_keys = [i for i, kind in enumerate(kinds) if kind == "step"]
    if step_keys:
        edges = [edge for i in step_keys for edge in _cube_edges(key_points[i], STEP_FRAME_FRACTION * float(radii[i]))]
        result.steps = curve(f"steps.{animation.name}", edges, MARK_COLOUR, marks)
    if frames:
        numbers, axes = frame_axes(motion)
        result.frame_numbers = tuple(int(f) for f in numbers)
        for axis, segments in axes.items():
            colour = f"frame_{axis}"
            guide = curve(f"{colour}.{animation.name}", list(segments), colour, HANDLE_LINE_FRACTION * line)
            guide.show_in_front = True  # the axes inside the avatar show through it
            result.frames[axis] = guide
    result.handle_markers = _handle_markers(collection, old, weighted or {}, key_points, radii, obj)
    if weighted:
        lines = [np.array([key_points[i], point], dtype=float) for (i, _side), point in sorted(weighted.items())]
        result.handle_lines = curve(f"weighted.{animation.name}", lines, "handles", HANDLE_LINE_FRACTION * line)
        result.handle_lines.show_in_front = True
    if len(old_markers) != len(animation.keys):  # keys added or removed: new markers, numbered afresh
        strays += old_markers
        old_markers = None
    _remove_objects([*old.values(), *strays])  # the guides no longer wanted (a step or a toggle gone)
    result.markers = key_markers(animation, collection, radii=radii, markers=old_markers, avatar=obj)
    space = _parent_space(obj)
    space = space if space is not None else Matrix.Identity(4)
    # Each written only when it changes: hide_select re-syncs the view layer's bases, a transform re-evaluates.
    for guide in result.objects:
        if guide.get(GUIDE_PROPERTY) != animation.name:
            guide[GUIDE_PROPERTY] = animation.name
        if MARKER_PROPERTY in guide or HANDLE_PROPERTY in guide:
            continue
        if not guide.hide_select:
            guide.hide_select = True  # a click in the viewport picks the avatar or a key marker, not a line
        # The lines' points are in the avatar's parent space: their object transform is that space.
        if guide.matrix_world != space:
            guide.matrix_world = space
    return result


def _handle_markers(collection, old: dict, weighted: dict, key_points, radii, avatar) -> list[bpy.types.Object]:
    """One small selectable sphere at each weighted handle's end (``weighted``: ``{(index, side): location}``), reused
    by role where drawn before (one being dragged stays), placed only where its handle moved."""
    markers = []
    for (index, side), point in sorted(weighted.items()):
        role = f"{GUIDES_PREFIX}.handle.{index}.{side}"
        marker = old.pop(role, None)
        if marker is None:
            marker = bpy.data.objects.new(f"key {index + 1} {'in' if side == 'left' else 'out'} handle", _marker_mesh())
            marker[ROLE_PROPERTY] = role
            marker.color = (*COLOURS["handles"], 1.0)
            marker.show_in_front = True
            collection.objects.link(marker)
        marker[HANDLE_PROPERTY] = f"{index}.{side}"
        size = float(np.float32(HANDLE_MARKER_FRACTION * float(radii[index])))
        if tuple(marker.delta_scale) != (size,) * 3:
            marker.delta_scale = (size,) * 3
        _follow_parent(marker, avatar)
        want = np.float32(point).tolist()
        if list(marker.location) != want or list(marker.get(HANDLE_AT_PROPERTY, ())) != want:
            marker.location = want
            marker[HANDLE_AT_PROPERTY] = list(marker.location)
        markers.append(marker)
    return markers


def handle_edit(marker: bpy.types.Object) -> tuple[int, str, tuple[float, float, float]] | None:
    """``(key index, side, location)`` of a weighted-handle marker the user moved since it was placed, else None."""
    if HANDLE_PROPERTY not in marker or HANDLE_AT_PROPERTY not in marker:
        return None
    now = list(marker.location)
    if now == list(marker[HANDLE_AT_PROPERTY]):
        return None
    index, side = str(marker[HANDLE_PROPERTY]).split(".")
    return int(index), side, tuple(now)


def remember_handle(marker: bpy.types.Object) -> None:
    marker[HANDLE_AT_PROPERTY] = list(marker.location)


def _collection_for(scene: bpy.types.Scene, name: str) -> tuple[bpy.types.Collection, dict, list, list]:
    """``(collection, {role: object}, markers, strays)``: the guides collection to draw ``name``'s guides into and
    what it holds: the guides by role, the key markers in key order and objects of no known role. Guides of another
    animation are removed first (an empty collection is made when there are none)."""
    collection = guides_collection(scene)
    if collection is not None and collection.get(GUIDE_PROPERTY) != name:
        remove_guides(scene)
        collection = None
    if collection is None:
        collection = bpy.data.collections.new(COLLECTION_NAME)
        collection[GUIDE_PROPERTY] = name
        collection.hide_render = True
        scene.collection.children.link(collection)
        return collection, {}, [], []
    if collection.hide_select:  # guides drawn before the markers could be picked: now only the lines are unselectable
        collection.hide_select = False
    roles, markers, strays = {}, [], []
    for guide in collection.all_objects:
        role = guide.get(ROLE_PROPERTY)
        if MARKER_PROPERTY in guide:
            markers.append(guide)
        elif isinstance(role, str) and role not in roles:
            roles[role] = guide
        else:
            strays.append(guide)
    markers.sort(key=lambda marker: marker[MARKER_PROPERTY])
    return collection, roles, markers, strays


def frame_axes(
    motion: core_motion.Motion | core_animation.Animation,
    *,
    every: int | None = None,
    length: float | None = None,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """``(frames, {"forward": (m, 2, 3), "up": ..., "side": ...})``: the avatar's axes along the path through the keys,
    each a segment from the avatar's location at a frame to ``length`` along the axis as the sample's rotation turns
    it (``motion.sample_frames()``, so every cycle of a loop and follow_path's frame with its bank and offsets).

    The axes are the avatar's own: with follow_path its forward axis and up (``PathFrame.local_axes``), else local +Y
    and +Z; the side is forward × up. Drawn at every ``every``-th frame (default :data:`FRAME_AXES_EVERY`, more apart
    where that would give more than :data:`MAX_FRAME_AXES`) from the first, and at the last frame when that is at
    least half a step on. ``length`` defaults to :data:`FRAME_AXIS_AVATAR_FRACTION` of the avatar's size, at most
    :data:`FRAME_AXIS_EXTENT_FRACTION` of the keys' extent."""
    motion = core_motion.of(motion)
    animation = motion.animation
    samples = motion.sample_frames()["interpolating"]
    n = len(samples)
    if every is None:
        every = max(FRAME_AXES_EVERY, -(-n // MAX_FRAME_AXES))
    if isinstance(every, bool) or not isinstance(every, (int, np.integer)) or every < 1:
        raise ValueError(f"every must be a positive integer, got {every!r}")
    if length is None:
        extent = float(np.ptp(motion.key_locations, axis=0).max())
        length = FRAME_AXIS_AVATAR_FRACTION * animation.avatar_size
        if extent > 0:
            length = min(length, FRAME_AXIS_EXTENT_FRACTION * extent)
    picked = np.arange(0, n, every)
    if n - 1 - picked[-1] >= every / 2:
        picked = np.append(picked, n - 1)
    if animation.path_frame is not None:
        forward, up = animation.path_frame.local_axes
    else:
        forward, up = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    local = {"forward": forward, "up": up, "side": np.cross(forward, up)}
    location = np.asarray(samples.location, dtype=np.float64)[picked]
    rotation = np.asarray(samples.rotation, dtype=np.float64)[picked]
    axes = {}
    for name in FRAME_AXIS_NAMES:
        tip = location + length * core_rotations.rotate_vectors(rotation, local[name])
        axes[name] = np.stack([location, tip], axis=1)
    return np.asarray(samples.frame)[picked], axes


def key_kinds(motion: core_motion.Motion | core_animation.Animation) -> tuple[str, ...]:
    """Per key of the path through the keys: ``"step"`` (its segment holds the pose until the next key),
    ``"corner"`` (its arriving and leaving handles are not aligned: a kink) or ``"smooth"``.

    The corners are ``motion.native_channels("interpolating")``'s where the location has Bezier keys, else read off
    the chain's control points the same way; either way a side that is a step piece counts as no side (a step's
    piece is only its chord: the key it ends is reached by a jump, not a kink), and in a loop the seam's two sides
    are the last piece's and the first one's.
    """
    motion = core_motion.of(motion)
    chain = motion.curves["interpolating"]
    segments = motion.segments
    n = len(motion.key_times)
    cp = np.asarray(chain.control_points, dtype=np.float64)
    closed = bool(chain.closed)
    leave = [cp[k, 1] - cp[k, 0] if k < n - 1 and segments[k] != "step" else None for k in range(n)]
    arrive = [cp[k - 1, 3] - cp[k - 1, 2] if k > 0 and segments[k - 1] != "step" else None for k in range(n)]
    if closed:
        leave[-1], arrive[0] = leave[0], arrive[-1]
    native = motion.native_channels("interpolating")["location"]
    kinds = []
    for k in range(n):
        if k < n - 1 and segments[k] == "step":
            kinds.append("step")
            continue
        if leave[k] is None or arrive[k] is None:
            kinds.append("smooth")
            continue
        seam = closed and k in (0, n - 1)
        corner = native.corners[k] if native is not None and not seam else not _aligned(arrive[k], leave[k])
        kinds.append("corner" if corner else "smooth")
    return tuple(kinds)


def _aligned(a: np.ndarray, b: np.ndarray) -> bool:
    """Two handle directions along one line and one way (a zero handle has no direction: aligned), as the core's
    native channels judge corners."""
    cross = float(np.linalg.norm(np.cross(a, b)))
    scale = float(np.linalg.norm(a) * np.linalg.norm(b))
    return cross <= 1e-9 * max(scale, 1e-300) and float(np.dot(a, b)) >= 0.0


def path_runs(motion: core_motion.Motion, variant: str, samples) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """``(runs, jumps)``: the sampled path of ``variant`` as the polylines between its steps' jumps (one polyline when
    there is no step), and each jump as a 2-point segment from the held pose to where the curve goes on (the curve at
    the next key's time). A run after a jump starts where the jump lands."""
    location = np.asarray(samples.location, dtype=np.float64)
    segments = motion.segments
    if "step" not in segments:
        return [location], []
    times = motion.key_times
    curve = motion.curves[variant]

    def at(t: float) -> np.ndarray:
        if not curve.closed:
            t = min(max(t, curve.start), curve.end)
        return np.asarray(curve.position(np.array([t])), dtype=np.float64)[0]

    steps = np.array([s == "step" for s in segments])
    jumps = [np.array([at(times[i]), at(times[i + 1])]) for i in np.flatnonzero(steps)]
    seg = np.clip(np.searchsorted(times, samples.time, side="right") - 1, 0, len(times) - 2)
    cuts = np.flatnonzero(steps[seg[:-1]] & (seg[1:] != seg[:-1])) + 1  # the first sample after a jump
    runs, start = [], 0
    for cut in [*cuts.tolist(), len(location)]:
        run = location[start:cut]
        if start > 0:  # lands where the jump does: the curve at the time the step ends
            run = np.vstack([at(times[seg[start - 1] + 1]), run])
        if len(run):
            runs.append(run)
        start = cut
    return runs, jumps


def _cross(centre: np.ndarray, arm: float) -> list[np.ndarray]:
    """Three bars through ``centre`` along the axes, each reaching ``arm`` either way."""
    return [np.array([centre - arm * axis, centre + arm * axis]) for axis in np.eye(3)]


def _cube_edges(centre: np.ndarray, half: float) -> list[np.ndarray]:
    """The 12 edges of the axis-aligned cube of half-size ``half`` round ``centre``."""
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float64)
    edges = []
    for a in range(8):
        for b in range(a + 1, 8):
            if np.count_nonzero(corners[a] != corners[b]) == 1:
                edges.append(centre + half * corners[[a, b]])
    return edges


def marker_radii(animation: core_animation.Animation) -> np.ndarray:
    """Each key marker's radius ``(n,)``: :data:`MARKER_FRACTION` of the keys' largest extent, but at most
    :data:`MARKER_SPACING_FRACTION` of the distance to the previous and to the next key (where that key is at another
    place) and :data:`MARKER_AVATAR_FRACTION` of the avatar's size. Dense stretches get small markers, sparse ones
    keep readable ones."""
    points = np.array([k.location for k in animation.keys], dtype=np.float64)
    extent = max(float(np.ptp(points, axis=0).max()), animation.avatar_size, 1e-3)
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    steps[steps <= 1e-9 * extent] = np.inf  # a key that holds the previous one's place shares its marker's spot
    nearest = np.full(len(points), np.inf)
    nearest[:-1] = steps
    nearest[1:] = np.minimum(nearest[1:], steps)
    radius = np.minimum(MARKER_FRACTION * extent, MARKER_SPACING_FRACTION * nearest)
    return np.minimum(radius, MARKER_AVATAR_FRACTION * animation.avatar_size)


def labelled_keys(points, *, limit: int = MAX_LABELS, spacing: float | None = None) -> list[int]:
    """The 0-based keys whose marker shows its label, sorted: the first, the last and every k-th key (k = 1 up to
    ``limit`` keys, else the smallest k that keeps the count within ``limit``), but none within ``spacing`` (default
    :data:`LABEL_SPACING_FRACTION` of the points' largest extent) of a key labelled before it, the first and the last
    taking precedence: a cluster of keys (a bounce's contact, a loop's seam on its first key) gets one label, as two
    labels in one spot are unreadable."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    n = len(points)
    if isinstance(limit, bool) or not isinstance(limit, int) or limit < 2:
        raise ValueError(f"limit must be an integer of at least 2 (the first and the last key), got {limit!r}")
    if n == 0:
        return []
    if spacing is None:
        spacing = LABEL_SPACING_FRACTION * float(np.ptp(points, axis=0).max())
    step = 1 if n <= limit else -(-(n - 1) // (limit - 2))  # ceil: multiples of step in [0, n-1], plus n-1
    shown: list[int] = []
    for i in dict.fromkeys([0, n - 1, *range(step, n - 1, step)]):
        if all(np.linalg.norm(points[i] - points[j]) > spacing for j in shown):
            shown.append(i)
    return sorted(shown)


def dots(
    name: str,
    centres: np.ndarray,
    colour: str,
    collection: bpy.types.Collection,
    *,
    radius: float,
    reuse: bpy.types.Object | None = None,
) -> bpy.types.Object:
    """One mesh object with a small sphere of ``radius`` at each of ``centres`` ``(m, 3)``, coloured like a guide;
    ``reuse``: a mesh object made so before, whose mesh is refilled instead."""
    bm = bmesh.new()
    try:
        for centre in np.asarray(centres, dtype=np.float64).reshape(-1, 3):
            bmesh.ops.create_icosphere(bm, subdivisions=1, radius=radius, matrix=Matrix.Translation(centre.tolist()))
        if reuse is not None and reuse.type == "MESH":
            bm.to_mesh(reuse.data)
            reuse.data.update()
            return reuse
        mesh = bpy.data.meshes.new(name)
        mesh[GUIDE_PROPERTY] = True
        bm.to_mesh(mesh)
    finally:
        bm.free()
    mesh.materials.append(guide_material(colour))
    obj = bpy.data.objects.new(name, mesh)
    obj[ROLE_PROPERTY] = name
    obj.color = (*palette(colour), 1.0)
    collection.objects.link(obj)
    return obj


def handle_segments(curve, *, pieces=None) -> list[np.ndarray]:
    """Each piece's two tangent handles as 2-point segments (end point -> inner control point): the out handle of the
    key the piece starts at and the in handle of the key it ends at. ``pieces``: only these (indices; default all)."""
    cp = np.asarray(curve.control_points)
    if cp.ndim == 2:
        return [cp[:2], cp[-2:][::-1]]
    chosen = range(len(cp)) if pieces is None else pieces
    return [seg for piece in cp[list(chosen)] for seg in (piece[:2], piece[2:][::-1])]


def poly_curve(
    name: str,
    polylines: list[np.ndarray],
    colour: str,
    collection: bpy.types.Collection,
    *,
    bevel: float = 0.0,
    reuse: bpy.types.Object | None = None,
) -> bpy.types.Object:
    """A curve object with one POLY spline per ``(m, 3)`` array, coloured ``palette(colour)``, linked to
    ``collection``. ``bevel`` > 0 gives the lines a round section of that radius (visible in solid shading).
    ``reuse``: a curve object made so before, refilled instead of making one."""
    if reuse is not None and reuse.type == "CURVE":
        reuse.data.bevel_depth = bevel
        set_polylines(reuse.data, polylines)
        return reuse
    curve = bpy.data.curves.new(name, "CURVE")
    curve.dimensions = "3D"
    curve.bevel_depth = bevel
    curve.bevel_resolution = 2
    curve[GUIDE_PROPERTY] = True
    set_polylines(curve, polylines)
    curve.materials.append(guide_material(colour))
    obj = bpy.data.objects.new(name, curve)
    obj[ROLE_PROPERTY] = name
    obj.color = (*palette(colour), 1.0)
    collection.objects.link(obj)
    return obj


def set_polylines(curve: bpy.types.Curve, polylines: list[np.ndarray]) -> None:
    """Make ``curve``'s splines one POLY spline per ``(m, 3)`` array: the points are written in place (one
    ``foreach_set`` per spline) where the spline and point counts are those already there, else the splines are
    made afresh (a spline's points can be added to, never removed)."""
    polylines = [np.asarray(points, dtype=np.float64).reshape(-1, 3) for points in polylines]
    splines = curve.splines
    if len(splines) != len(polylines) or any(
        spline.type != "POLY" or len(spline.points) != len(points)
        for spline, points in zip(splines, polylines, strict=True)
    ):
        splines.clear()
        for points in polylines:
            splines.new("POLY").points.add(len(points) - 1)
    for spline, points in zip(splines, polylines, strict=True):
        co = np.ones((len(points), 4))
        co[:, :3] = points
        spline.points.foreach_set("co", co.ravel())
    curve.update_tag()  # foreach_set tells the depsgraph nothing: the line is re-evaluated only when tagged


def palette(colour: str) -> tuple[float, float, float]:
    """The RGB of a guide colour: :data:`canned_animations.viz.COLOURS`' or, for the path frame's axes,
    :data:`FRAME_COLOURS`'."""
    return COLOURS[colour] if colour in COLOURS else FRAME_COLOURS[colour]


def guide_material(colour: str) -> bpy.types.Material:
    """The shared guide material of ``palette(colour)`` (made once, reused by every guide of that colour)."""
    name = f"{GUIDES_PREFIX}.{colour}"
    material = bpy.data.materials.get(name)
    if material is None or GUIDE_PROPERTY not in material:
        material = bpy.data.materials.new(name)
        material[GUIDE_PROPERTY] = True
    material.diffuse_color = (*palette(colour), 1.0)
    return material


def marker_name(index: int, key: core_animation.Key) -> str:
    """The name, and viewport label, of the marker of key ``index`` (0-based): numbered from 1 like the panel's list."""
    return f"key {index + 1} @ {key.time:.3f} s"


def key_markers(
    animation: core_animation.Animation,
    collection,
    *,
    radii,
    markers: list[bpy.types.Object] | None = None,
    avatar: bpy.types.Object | None = None,
) -> list[bpy.types.Object]:
    """One small sphere per key (a shared unit sphere of its radius in ``radii``: ``delta_scale``) at its pose
    (:func:`place_marker`), named :func:`marker_name`; the markers of :func:`labelled_keys` show that name in the
    viewport. ``markers``: one marker per key made so before, renamed and placed in place instead of made;
    ``avatar``: whose parent the markers take (so they stand where its keys put it)."""
    names = [marker_name(index, key) for index, key in enumerate(animation.keys)]
    if markers is None:
        mesh = _marker_mesh()
        markers = []
        for name in names:
            marker = bpy.data.objects.new(name, mesh)
            marker.color = (*COLOURS["keys"], 1.0)
            collection.objects.link(marker)
            markers.append(marker)
    else:
        _rename(markers, names)
    labelled = set(labelled_keys([k.location for k in animation.keys]))
    sizes = np.float32(radii).tolist()  # as delta_scale holds them, so an unchanged size compares equal
    for index, (marker, key) in enumerate(zip(markers, animation.keys, strict=True)):
        # Each written only when it changes: a write makes the depsgraph evaluate the marker again.
        if marker.get(MARKER_PROPERTY) != index:
            marker[MARKER_PROPERTY] = index
        # The number and time, drawn beside the marker (viewport only, never rendered), for a readable subset.
        if marker.show_name != (index in labelled):
            marker.show_name = index in labelled
        if tuple(marker.delta_scale) != (sizes[index],) * 3:
            marker.delta_scale = (sizes[index],) * 3
        _follow_parent(marker, avatar)
        place_marker(marker, key, animation)
    return markers


def _marker_mesh() -> bpy.types.Mesh:
    """The unit sphere every key marker shows, in the keys' colour."""
    mesh = bpy.data.meshes.new(f"{GUIDES_PREFIX}.key_marker")
    mesh[GUIDE_PROPERTY] = True
    bm = bmesh.new()
    try:
        bmesh.ops.create_icosphere(bm, subdivisions=2, radius=1.0)
        bm.to_mesh(mesh)
    finally:
        bm.free()
    mesh.materials.append(guide_material("keys"))
    return mesh


def _rename(objects: list[bpy.types.Object], names: list[str]) -> None:
    """Give each object its name; through a temporary name first where another of them holds it still (Blender would
    suffix the second holder's name)."""
    changed = [(obj, name) for obj, name in zip(objects, names, strict=True) if obj.name != name]
    for obj, _name in changed:
        obj.name = f"{obj.name}~"
    for obj, name in changed:
        obj.name = name


def _follow_parent(marker: bpy.types.Object, avatar: bpy.types.Object | None) -> None:
    """Give ``marker`` the parent relation of ``avatar`` (none without one): its location, rotation and scale are
    then the key's, in the space the avatar's keys are in."""
    parent = avatar.parent if avatar is not None else None
    if marker.parent != parent:
        marker.parent = parent
    if parent is None:
        if marker.matrix_parent_inverse != Matrix.Identity(4):
            marker.matrix_parent_inverse = Matrix.Identity(4)
        return
    if marker.parent_type != avatar.parent_type:
        marker.parent_type = avatar.parent_type
    if avatar.parent_type == "BONE" and marker.parent_bone != avatar.parent_bone:
        marker.parent_bone = avatar.parent_bone
    if marker.matrix_parent_inverse != avatar.matrix_parent_inverse:
        marker.matrix_parent_inverse = avatar.matrix_parent_inverse


def marker_rotation(key: core_animation.Key, animation: core_animation.Animation) -> tuple[str, tuple[float, ...]]:
    """``(rotation mode, values)`` that show ``key``'s orientation as the key gives it: ``("QUATERNION", wxyz)`` for a
    quaternion, else ``(Euler order, radians)`` (a held orientation as the held Euler angles, the way the panel shows
    it)."""
    order = key.euler_order or animation.euler_order
    if key.rotation_given and key.euler is None:
        return "QUATERNION", tuple(float(c) for c in key.rotation)
    degrees = key.euler if key.euler is not None else np.degrees(core_rotations.to_euler(key.rotation, order=order))
    return order, tuple(float(a) for a in np.radians(degrees))


def place_marker(marker: bpy.types.Object, key: core_animation.Key, animation: core_animation.Animation) -> None:
    """Put ``marker`` at ``key``'s pose (location, rotation in the key's representation, scale) and remember it."""
    mode, rotation = marker_rotation(key, animation)
    want = np.float32([*key.location, *rotation, *(0.0,) * (4 - len(rotation)), *key.scale]).tolist()
    if marker.rotation_mode == mode and _pose(marker) == want and list(marker.get(POSE_PROPERTY, ())) == want:
        return  # already there: no write, so the depsgraph has nothing to update
    marker.location = key.location
    marker.rotation_mode = mode
    if mode == "QUATERNION":
        marker.rotation_quaternion = rotation
    else:
        marker.rotation_euler = rotation
    marker.scale = key.scale
    remember_pose(marker)


def _pose(marker: bpy.types.Object) -> list[float]:
    """The marker's location, rotation values in its mode (an Euler's padded with 0) and scale: 10 floats."""
    mode = marker.rotation_mode
    if mode == "QUATERNION":
        rotation = list(marker.rotation_quaternion)
    elif mode == "AXIS_ANGLE":
        rotation = list(marker.rotation_axis_angle)
    else:
        rotation = [*marker.rotation_euler, 0.0]
    return [*marker.location, *rotation, *marker.scale]


def remember_pose(marker: bpy.types.Object) -> None:
    """Take the marker's current pose as the one it was placed at (what :func:`marker_edits` compares with)."""
    marker[POSE_PROPERTY] = _pose(marker)


@dataclass(frozen=True)
class MarkerEdit:
    """What the user changed of a key marker since it was placed: each part None where it is unchanged.
    ``rotation`` is ``(mode, values)`` as the marker holds it (an Euler order with radians, ``"QUATERNION"`` with
    wxyz or ``"AXIS_ANGLE"`` with angle and axis); :func:`edit_quaternion` turns it into a quaternion."""

    index: int
    location: tuple[float, float, float] | None = None
    rotation: tuple[str, tuple[float, ...]] | None = None
    scale: tuple[float, float, float] | None = None


def marker_edits(marker: bpy.types.Object) -> MarkerEdit | None:
    """How ``marker`` (a key marker) differs from the pose it was placed at, or None when it does not (or is not a
    key marker, or is animated: its transform then changes every frame, which is no edit of the user's). Parts
    compare exactly: placing stores what the marker holds, float32 and all."""
    if MARKER_PROPERTY not in marker or POSE_PROPERTY not in marker or _animated(marker):
        return None
    now, placed = _pose(marker), list(marker[POSE_PROPERTY])
    if now == placed:
        return None
    parts = {}
    if now[:3] != placed[:3]:
        parts["location"] = tuple(now[:3])
    if now[3:7] != placed[3:7]:
        mode = marker.rotation_mode
        parts["rotation"] = (mode, tuple(now[3:6] if mode not in ("QUATERNION", "AXIS_ANGLE") else now[3:7]))
    if now[7:] != placed[7:]:
        parts["scale"] = tuple(now[7:])
    return MarkerEdit(int(marker[MARKER_PROPERTY]), **parts)


def _animated(obj: bpy.types.Object) -> bool:
    """Whether an action or an unmuted NLA strip sets ``obj``'s transform as the frame changes."""
    adt = obj.animation_data
    if adt is None:
        return False
    return adt.action is not None or any(not t.mute and len(t.strips) for t in adt.nla_tracks)


def edit_quaternion(rotation: tuple[str, tuple[float, ...]]) -> np.ndarray:
    """The unit quaternion (wxyz) of a :class:`MarkerEdit`'s ``rotation``."""
    mode, values = rotation
    return placement.quaternions_of(values, mode)


def _parent_space(obj: bpy.types.Object | None):
    """The matrix that takes the avatar's animated location to world space, or None when that is the identity."""
    if obj is None or obj.parent is None:
        return None
    return obj.parent.matrix_world @ obj.matrix_parent_inverse
