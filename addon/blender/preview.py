"""Preview renders of a baked avatar, headless with Workbench: an onion-skin contact sheet and a looping GIF.

- :func:`render_contact_sheet` → ``NAME.preview.png``: one render in which copies of the avatar ("ghosts") stand at
  evenly spaced frames, fading in from the first to the last, with the avatar's path drawn in.
  With ``layout="strip"`` (a motion that stays in place: a spin, a pulse, a wobble) the ghosts stand side by side
  instead, each in its own pose, read like text (left to right, then the next row).
- :func:`render_gif` → ``NAME.gif``: the avatar every ``step`` frames over the scene's frame range (path drawn in),
  rendered with Workbench and assembled with PIL into a GIF that loops at the animation's speed. When the last frame
  repeats the first pose (a loop's seam) it is left out: the GIF starts over there, and would show that pose twice.

Both frame the path with a temporary orthographic camera (and a sun, for engines that use lights), render with
``BLENDER_WORKBENCH`` and put the scene back as it was: render settings, camera, current frame, the avatar's colour
and visibility; every temporary object and its data are removed. Files go through ``core.fileio.atomic_output``.
The path is where the avatar *is* at each frame (its world location), as Blender evaluates it frame by frame.
"""

from __future__ import annotations

import contextlib
import math
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

import bpy
import numpy as np
from mathutils import Matrix, Vector

from ..core.fileio import atomic_output
from ..formats import integrity
from . import guides

DEFAULT_SHEET_RESOLUTION = (640, 360)
DEFAULT_GIF_RESOLUTION = (320, 180)
#: The default step keeps a GIF to at most this many frames (a 12 s animation at 24 fps: every 4th frame).
MAX_GIF_FRAMES = 96
#: GIF frames use FXAA (about 2x faster than 8 samples; the palette quantisation hides the difference).
GIF_ANTIALIAS = "FXAA"
#: Direction from the path's centre towards the camera (front-left, above): paths in x–z and x–y both read well.
VIEW_DIRECTION = (0.45, -1.0, 0.6)  # for a path with no plane of its own (a point, a straight line)
VIEW_TILT = 0.35  # how far the camera leans out of the path's plane normal, for a sense of depth
#: Free space around the framed path, as a factor on its projected size.
MARGIN = 1.18
#: Ghost opacity from the first to the last frame of the contact sheet.
GHOST_ALPHA = (0.22, 1.0)
AVATAR_COLOUR = (0.78, 0.78, 0.80)
BACKGROUND = (0.93, 0.93, 0.92)  # linear RGB; the view transform is "Standard"
TEMP_COLLECTION = "CANIM_preview"
#: A ghost is left out when its centre is closer than this share of the avatar's radius to an earlier ghost's.
GHOST_SPACING = 0.3
PATH_COLOUR = "interpolating"
#: Contact sheet layouts: ghosts where the avatar is ("path"), or side by side in time ("strip").
LAYOUTS = ("path", "strip")
#: In a strip the ghosts stand this many of the avatar's largest diameters apart, seen from the front, a little above.
STRIP_SPACING = 1.3
STRIP_VIEW = (0.0, -1.0, 0.3)
#: The last frame is a loop's seam when its world matrix differs from the first frame's by less than this (float32
#: keys of the same pose; any real motion differs by far more).
SEAM_TOL = 1e-5


# --------------------------------------------------------------------------------------------------------------------
# Public


def render_contact_sheet(
    scene: bpy.types.Scene,
    obj: bpy.types.Object,
    path: str | os.PathLike,
    *,
    frames: int = 8,
    resolution: tuple[int, int] = DEFAULT_SHEET_RESOLUTION,
    overwrite: bool = False,
    layout: str = "path",
) -> Path:
    """Render the onion-skin contact sheet of ``obj`` over the scene's frame range to ``path`` (PNG); ``layout``
    ``"strip"`` puts the ghosts side by side (see the module's docstring)."""
    if isinstance(frames, bool) or not isinstance(frames, int) or frames < 1:
        raise ValueError(f"frames must be a positive integer, got {frames!r}")
    if layout not in LAYOUTS:
        raise ValueError(f"layout must be one of {', '.join(LAYOUTS)}, got {layout!r}")
    width, height = _resolution(resolution)
    target = Path(path)
    if layout == "strip":
        with atomic_output(target, overwrite=overwrite, verify=integrity.check_png) as tmp:
            _render_strip(scene, obj, tmp, frames, (width, height))
        return target
    with atomic_output(target, overwrite=overwrite, verify=integrity.check_png) as tmp:
        with _stage(scene, obj, (width, height)) as stage:
            picks = _distinct_poses(scene, obj, np.linspace(scene.frame_start, scene.frame_end, frames))
            alphas = np.linspace(*GHOST_ALPHA, len(picks)) if len(picks) > 1 else [1.0]
            for frame, alpha in zip(picks, alphas, strict=True):
                stage.ghost(frame, float(alpha))
            obj.hide_render = True  # the ghosts stand in for it (restored by the stage)
            _render_still(scene, tmp)
    return target


def stays_in_place(scene: bpy.types.Scene, obj: bpy.types.Object) -> bool:
    """Whether the avatar's path over the scene's range is shorter than the avatar is wide (a contact sheet would
    stack its ghosts: a strip shows the motion)."""
    frame = scene.frame_current
    try:
        points = _evaluated_path(scene, obj)
        return float(np.ptp(points, axis=0).max()) < 2 * _radius(obj)
    finally:
        scene.frame_set(frame)


def _render_strip(scene: bpy.types.Scene, obj: bpy.types.Object, path: Path, frames: int, resolution) -> None:
    """The ghosts at ``frames`` evenly spaced frames, each moved by its place in the strip (along x; from 6 ghosts on,
    in two rows)."""
    picks = list(dict.fromkeys(int(f) for f in np.round(np.linspace(scene.frame_start, scene.frame_end, frames))))
    centres, widest = [], 0.0
    for frame in picks:
        scene.frame_set(frame)
        centres.append(np.array(obj.matrix_world.translation))
        widest = max(widest, 2 * _radius(obj))
    columns = len(picks) if len(picks) < 6 else math.ceil(len(picks) / 2)  # two rows fill a wide picture better
    step = STRIP_SPACING * widest
    shifts = [Vector(((i % columns) * step, 0.0, -(i // columns) * step)) for i in range(len(picks))]
    points = np.array([c + np.array(s) for c, s in zip(centres, shifts, strict=True)])
    with _stage(scene, obj, resolution, points=points, direction=STRIP_VIEW) as stage:
        for frame, shift in zip(picks, shifts, strict=True):
            ghost = stage.ghost(frame, 1.0)
            ghost.matrix_world = Matrix.Translation(shift) @ ghost.matrix_world
        obj.hide_render = True  # the ghosts stand in for it (restored by the stage)
        _render_still(scene, path)


def render_gif(
    scene: bpy.types.Scene,
    obj: bpy.types.Object,
    path: str | os.PathLike,
    *,
    step: int | None = None,
    resolution: tuple[int, int] = DEFAULT_GIF_RESOLUTION,
    overwrite: bool = False,
    loop: bool | None = None,
) -> Path:
    """Render every ``step``-th frame of the scene's range and write a looping GIF to ``path`` (real-time speed).

    ``step`` None: every second frame, fewer for long animations (at most :data:`MAX_GIF_FRAMES` frames).
    ``loop``: the animation is a loop whose last frame (the seam) repeats the first, so the GIF leaves it out and
    plays the period seamlessly; None (default) tells from the avatar: its pose at the last frame is its first's."""
    from PIL import Image  # deferred: the optional "plots" extra

    if step is None:
        step = max(2, math.ceil((scene.frame_end - scene.frame_start + 1) / MAX_GIF_FRAMES))
    if isinstance(step, bool) or not isinstance(step, int) or step < 1:
        raise ValueError(f"step must be a positive integer, got {step!r}")
    width, height = _resolution(resolution)
    fps = scene.render.fps / scene.render.fps_base
    if loop is None:
        loop = repeats_first_pose(scene, obj)
    last = scene.frame_end - 1 if loop and scene.frame_end > scene.frame_start else scene.frame_end
    step = min(step, max(1, last - scene.frame_start))  # a step past the end would leave one frame: keep two
    target = Path(path)
    with (
        atomic_output(target, overwrite=overwrite, verify=integrity.check_gif) as tmp,
        tempfile.TemporaryDirectory(prefix="canim_gif_") as work,
    ):
        with _stage(scene, obj, (width, height), antialias=GIF_ANTIALIAS):
            files = []
            for frame in gif_frames(scene.frame_start, last, step):
                scene.frame_set(frame)
                files.append(Path(work) / f"{frame:06d}.png")
                _render_still(scene, files[-1])
        images = [Image.open(f).convert("RGB") for f in files]
        palette = images[0].quantize(colors=255)  # one palette for all frames: no flicker between frames
        frames = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in images]
        frames[0].save(
            tmp,
            format="GIF",
            save_all=True,
            append_images=frames[1:],
            duration=max(20, round(1000 * step / fps)),
            loop=0,
        )
    return target


def gif_frames(first: int, last: int, step: int) -> range:
    """The frames a GIF shows: every ``step``-th from ``first`` up to ``last`` (included)."""
    return range(first, last + 1, step)


def repeats_first_pose(scene: bpy.types.Scene, obj: bpy.types.Object) -> bool:
    """Whether ``obj`` stands at the scene's last frame exactly as at its first (location, rotation and scale: its
    world matrix within :data:`SEAM_TOL`), as a loop's seam does. The current frame is put back."""
    if scene.frame_end <= scene.frame_start:
        return False
    frame = (scene.frame_current, scene.frame_subframe)
    try:
        scene.frame_set(scene.frame_start)
        first = np.array(obj.matrix_world)
        scene.frame_set(scene.frame_end)
        last = np.array(obj.matrix_world)
    finally:
        scene.frame_set(frame[0], subframe=frame[1])
    return bool(np.abs(last - first).max() <= SEAM_TOL)


# --------------------------------------------------------------------------------------------------------------------
# The stage: camera, light, path and render settings for the duration of a preview


class _Stage:
    def __init__(self, scene: bpy.types.Scene, obj: bpy.types.Object, collection: bpy.types.Collection):
        self.scene, self.obj, self.collection = scene, obj, collection

    def ghost(self, frame: int, alpha: float) -> bpy.types.Object:
        """A still copy of the avatar (sharing its mesh) where the avatar is at ``frame``, with opacity ``alpha``."""
        self.scene.frame_set(frame)
        matrix = self.obj.matrix_world.copy()
        ghost = self.obj.copy()
        ghost.animation_data_clear()
        for key in list(ghost.keys()):
            del ghost[key]  # not an avatar: find_avatar must never pick a ghost
        ghost.name = f"{TEMP_COLLECTION}.ghost.{frame}"
        ghost.parent = None
        ghost.matrix_world = matrix
        ghost.color = (*AVATAR_COLOUR, alpha)
        ghost.hide_render = False
        self.collection.objects.link(ghost)
        return ghost


@contextlib.contextmanager
def _stage(
    scene: bpy.types.Scene,
    obj: bpy.types.Object,
    resolution: tuple[int, int],
    *,
    antialias: str = "8",
    points: np.ndarray | None = None,
    direction=None,
) -> Iterator[_Stage]:
    """Set up the preview (path, camera, light, Workbench settings) and undo all of it afterwards; ``points``: what
    the camera frames instead of the avatar's path, which is then not drawn (a strip), seen from ``direction``
    (default: :func:`view_direction` of the points)."""
    frame = scene.frame_current
    settings = _render_settings(scene, resolution, antialias)
    saved = [(owner, attr, getattr(owner, attr)) for owner, attr, _ in settings]
    saved += [(obj, "color", tuple(obj.color)), (obj, "hide_render", obj.hide_render)]
    saved += [(scene, "camera", scene.camera), (scene, "world", scene.world)]
    collection = bpy.data.collections.new(TEMP_COLLECTION)
    scene.collection.children.link(collection)
    try:
        if points is None:
            points = _evaluated_path(scene, obj)
            guides.poly_curve(
                f"{TEMP_COLLECTION}.path", [points], PATH_COLOUR, collection, bevel=0.006 * _extent(points, obj)
            )
        camera = _camera(collection, points, obj, resolution, direction)
        _sun(collection, camera)
        for owner, attr, value in settings:
            setattr(owner, attr, value)
        scene.camera = camera
        scene.world = _world()
        obj.color = (*AVATAR_COLOUR, 1.0)
        yield _Stage(scene, obj, collection)
    finally:
        for owner, attr, value in saved:
            setattr(owner, attr, value)
        _remove_collection(collection)
        for world in [w for w in bpy.data.worlds if w.name.startswith(TEMP_COLLECTION) and w.users == 0]:
            bpy.data.worlds.remove(world)
        scene.frame_set(frame)


def _render_settings(
    scene: bpy.types.Scene, resolution: tuple[int, int], antialias: str = "8"
) -> list[tuple[object, str, object]]:
    """(owner, attribute, preview value) for everything a preview changes."""
    render, shading = scene.render, scene.display.shading
    return [
        (render, "engine", "BLENDER_WORKBENCH"),
        (render, "resolution_x", resolution[0]),
        (render, "resolution_y", resolution[1]),
        (render, "resolution_percentage", 100),
        (render, "film_transparent", False),
        (render, "use_file_extension", False),
        (render, "filepath", render.filepath),  # each render sets its own; saved so that it is put back
        (render.image_settings, "file_format", "PNG"),
        (render.image_settings, "color_mode", "RGB"),
        (scene.view_settings, "view_transform", "Standard"),
        (scene.display, "render_aa", antialias),
        (shading, "light", "STUDIO"),
        (shading, "color_type", "OBJECT"),
        (shading, "show_object_outline", True),
        (shading, "show_backface_culling", True),  # transparent ghosts: no inner faces showing through
    ]


def _distinct_poses(scene: bpy.types.Scene, obj: bpy.types.Object, frames) -> list[int]:
    """The whole frames nearest to ``frames``, dropping any where the avatar stands (almost) where an earlier ghost
    stands (a loop's seam, a pendulum's turning point): overlapping ghosts fight over the same pixels."""
    picks, centres = [], []
    spacing = GHOST_SPACING * _radius(obj)
    for frame in dict.fromkeys(int(f) for f in np.round(frames)):
        scene.frame_set(frame)
        centre = np.array(obj.matrix_world.translation)
        if not any(np.linalg.norm(centre - c) < spacing for c in centres):
            picks.append(frame)
            centres.append(centre)
    return picks


def _render_still(scene: bpy.types.Scene, path: Path) -> None:
    scene.render.filepath = str(path)
    result = bpy.ops.render.render(write_still=True, scene=scene.name)
    if "FINISHED" not in result or not path.exists():
        raise RuntimeError(f"{path}: the Workbench render failed ({result})")


def _evaluated_path(scene: bpy.types.Scene, obj: bpy.types.Object) -> np.ndarray:
    """The avatar's world location at every frame of the scene's range, ``(n, 3)`` (at least 2 rows), as Blender
    evaluates it (NLA, drivers, constraints and parents included): 0.05 ms a frame here, 15 ms for a 289-frame loop."""
    rows = []
    for frame in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(frame)
        rows.append(tuple(obj.matrix_world.translation))
    points = np.array(rows)
    return points if len(points) > 1 else np.repeat(points, 2, axis=0)


def _extent(points: np.ndarray, obj: bpy.types.Object) -> float:
    return max(float(np.ptp(points, axis=0).max()), _radius(obj) * 2, 1e-3)


def _radius(obj: bpy.types.Object) -> float:
    """Half the avatar's bounding-box diagonal at the current frame (the margin covers squash and stretch)."""
    return 0.5 * float(np.linalg.norm(obj.dimensions))


def view_direction(points: np.ndarray) -> np.ndarray:
    """From where to look at a path: face-on to its plane of motion (the normal of its best-fit plane, by SVD), from
    the front (−Y) or from above (+Z) as a viewer expects, leaning a little out of the plane for depth. A bouncing
    ball (x–z plane) is seen from the front, a figure-eight on the ground from above."""
    offsets = points - points.mean(axis=0)
    _, spread, axes = np.linalg.svd(offsets, full_matrices=False)
    if spread.shape[0] < 3 or spread[1] <= 1e-6 * max(spread[0], 1e-12):
        return np.array(VIEW_DIRECTION, dtype=float)  # no plane: a point or a straight line
    normal = axes[-1]
    if normal @ np.array([0.0, -1.0, 1.0]) < 0:
        normal = -normal
    lean = np.array([0.0, -1.0, 0.0]) if abs(normal[2]) > 0.7 else np.array([0.0, 0.0, 1.0])
    direction = normal + VIEW_TILT * lean + 0.15 * np.array([1.0, 0.0, 0.0])
    return direction / np.linalg.norm(direction)


def _camera(collection, points: np.ndarray, obj: bpy.types.Object, resolution, direction=None) -> bpy.types.Object:
    """An orthographic camera looking along ``-direction`` (default ``view_direction(points)``) that frames
    ``points`` plus the avatar."""
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    direction = Vector(view_direction(points) if direction is None else direction).normalized()
    rotation = (-direction).to_track_quat("-Z", "Y")
    right, up = rotation @ Vector((1, 0, 0)), rotation @ Vector((0, 1, 0))
    offsets = points - centre
    r = _radius(obj)
    width = float(np.ptp(offsets @ np.array(right))) + 2 * r
    height = float(np.ptp(offsets @ np.array(up))) + 2 * r
    aspect = resolution[0] / resolution[1]
    data = bpy.data.cameras.new(f"{TEMP_COLLECTION}.camera")
    data.type = "ORTHO"
    data.sensor_fit = "AUTO"  # ortho_scale spans the longer side of the image
    longer = max(width, height * aspect) if aspect >= 1 else max(width / aspect, height)
    data.ortho_scale = MARGIN * longer
    distance = 2.0 * (_extent(points, obj) + r) + 1.0
    data.clip_end = 4.0 * distance
    camera = bpy.data.objects.new(data.name, data)
    camera.matrix_world = Matrix.Translation(Vector(centre) + distance * direction) @ rotation.to_matrix().to_4x4()
    collection.objects.link(camera)
    return camera


def _sun(collection, camera: bpy.types.Object) -> bpy.types.Object:
    """A sun shining from over the camera's left shoulder (Workbench ignores it; other engines need it)."""
    data = bpy.data.lights.new(f"{TEMP_COLLECTION}.sun", "SUN")
    data.energy = 3.0
    sun = bpy.data.objects.new(data.name, data)
    sun.matrix_world = camera.matrix_world @ Matrix.Rotation(math.radians(-20), 4, "Y")
    collection.objects.link(sun)
    return sun


def _world() -> bpy.types.World:
    """A temporary world whose colour is the render's background (Workbench renders the world colour)."""
    world = bpy.data.worlds.new(f"{TEMP_COLLECTION}.world")
    world.color = BACKGROUND
    return world


def _remove_collection(collection: bpy.types.Collection) -> None:
    """Remove the preview's collection, its objects and the data only they used (the ghosts share the avatar's)."""
    objects = list(collection.all_objects)
    data = {o.data for o in objects if o.data is not None and o.data.name.startswith(TEMP_COLLECTION)}
    for obj in objects:
        bpy.data.objects.remove(obj)
    bpy.data.collections.remove(collection)
    kinds = (
        (bpy.types.Curve, bpy.data.curves),
        (bpy.types.Camera, bpy.data.cameras),
        (bpy.types.Light, bpy.data.lights),
    )
    for block in data:
        for kind, blocks in kinds:
            if isinstance(block, kind) and block.users == 0:
                blocks.remove(block)
    for material in list(bpy.data.materials):
        if guides.GUIDE_PROPERTY in material and material.users == 0:
            bpy.data.materials.remove(material)


def _resolution(resolution) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in resolution)
    except (TypeError, ValueError):
        raise ValueError(f"resolution must be (width, height) in pixels, got {resolution!r}") from None
    if not (16 <= width <= 4096 and 16 <= height <= 4096):
        raise ValueError(f"resolution must be between 16 and 4096 pixels a side, got {width} x {height}")
    return width, height
