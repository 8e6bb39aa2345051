"""Viewport guides: drawn from the core's samples and curves, replaced (never stacked), removed without orphan data,
invisible in renders and absent from .fbx / .glb exports."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

bpy = pytest.importorskip("bpy", reason="needs the bpy module (real Blender)")

from fixtures import readers  # noqa: E402

from canned_animations.blender import bake, export, guides  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.core import library, motion  # noqa: E402
from canned_animations.viz import COLOURS  # noqa: E402

pytestmark = pytest.mark.blender

#: Curve points are float32 in Blender: metres.
POINT_TOL = 1e-5
#: Two renders of the same scene differ by no more than this (0–1 channel values); a visible guide differs by more.
SAME_RENDER_TOL = 1e-6
#: The share of pixels that a drawn path must change in the control render (so the exclusion test can fail).
MIN_CHANGED_PIXELS = 0.002
PRESET = "figure_eight"


def _animation(name: str = PRESET):
    return core_animation.from_dict(library.shipped_preset(name), source=name)


def _data_counts() -> dict[str, int]:
    return {
        kind: len(getattr(bpy.data, kind))
        for kind in ("objects", "curves", "meshes", "materials", "collections", "cameras", "lights")
    }


@pytest.fixture
def baked(scene):
    animation = _animation()
    result = bake.bake_animation(animation, scene=scene)
    return SimpleNamespace(scene=scene, animation=animation, obj=result.object, counts=_data_counts())


def _points(obj) -> np.ndarray:
    spline = obj.data.splines[0]
    co = np.empty(len(spline.points) * 4)
    spline.points.foreach_get("co", co)
    return co.reshape(-1, 4)[:, :3]


def test_guides_are_drawn_from_the_samples_and_curves(baked):
    g = guides.show_guides(baked.scene, baked.animation, baked.obj, handles=True)
    samples = motion.sample(baked.animation, fps=baked.animation.fps * guides.OVERSAMPLE)
    curves = motion.compile(baked.animation).curves
    assert g.collection.name == guides.COLLECTION_NAME
    assert g.collection.name in baked.scene.collection.children
    for variant in core_animation.VARIANTS:
        np.testing.assert_allclose(_points(g.paths[variant]), samples[variant].location, atol=POINT_TOL)
        cp = curves[variant].control_points
        assert len(_points(g.polygons[variant])) == 3 * cp.shape[0] + 1
        assert len(g.handles[variant].data.splines) == 2 * cp.shape[0]
        assert g.paths[variant].active_material.name.endswith(variant)
    assert tuple(g.paths["interpolating"].color) != tuple(g.paths["approximating"].color)
    keys = baked.animation.keys
    # Numbered from 1 like the panel's key list, and the time shown in the viewport (the name, drawn by Blender).
    assert g.markers[0].name == "key 1 @ 0.000 s"
    assert [m.name for m in g.markers] == [f"key {i + 1} @ {k.time:.3f} s" for i, k in enumerate(keys)]
    # A loop's last key is its seam, at the first key's place: one label there, the first key's.
    assert baked.animation.closed and len(keys) <= guides.MAX_LABELS
    assert [m.show_name for m in g.markers] == [True] * (len(keys) - 1) + [False]
    assert not any(o.show_name for o in g.objects if o not in g.markers)
    for marker, key in zip(g.markers, keys, strict=True):
        np.testing.assert_allclose(marker.location, key.location, atol=POINT_TOL)
    assert all(export.is_guide(o) for o in g.objects)


def _radius(obj) -> float:
    """The largest distance of a mesh object's vertices from its origin, in world units (a marker's own radius: its
    ``delta_scale``; its scale is its key's, which the marker shows)."""
    co = np.empty(len(obj.data.vertices) * 3)
    obj.data.vertices.foreach_get("co", co)
    return float(np.linalg.norm(co.reshape(-1, 3), axis=1).max() * max(obj.delta_scale))


def _dense(scene, name="crawling_bug", **changes):
    data = library.shipped_preset(name)
    data.update(changes)
    animation = core_animation.from_dict(data, source=name)
    return animation, guides.show_guides(scene, animation, handles=True)


@pytest.mark.parametrize("name", ["crawling_bug", "bouncing_ball"])
def test_markers_are_capped_by_the_key_spacing_and_the_avatar(scene, name):
    """The crawling bug (97 keys 6 cm apart at the least, a 20 cm avatar) and the bouncing ball (contacts 3 cm apart):
    each marker stays smaller than the steps to its neighbours, so the path and the polygon show between the markers,
    and the lines are thinner than the smallest marker."""
    animation, g = _dense(scene, name)
    points = np.array([k.location for k in animation.keys])
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    extent = np.ptp(points, axis=0).max()
    radii = np.array([_radius(m) for m in g.markers])
    np.testing.assert_allclose(radii, g.marker_radii, rtol=1e-3)
    tol = 1 + 1e-3
    assert (radii[:-1] <= guides.MARKER_SPACING_FRACTION * steps * tol).all()
    assert (radii[1:] <= guides.MARKER_SPACING_FRACTION * steps * tol).all()
    assert radii.max() <= guides.MARKER_AVATAR_FRACTION * animation.avatar_size * tol
    assert radii.min() < 0.5 * guides.MARKER_FRACTION * extent, "the uncapped size (8 cm across) hid the path"
    path = g.paths["interpolating"].data.bevel_depth
    assert path <= guides.LINE_MARKER_FRACTION * np.median(radii) * (1 + 1e-6)
    assert g.polygons["interpolating"].data.bevel_depth < path
    assert len({m.data.name for m in g.markers}) == 1, "one shared mesh"


def test_sparse_markers_keep_their_size_and_a_small_avatar_caps_them(scene):
    sparse, g = _dense(scene, "figure_eight")
    extent = np.ptp([k.location for k in sparse.keys], axis=0).max()
    np.testing.assert_allclose([_radius(m) for m in g.markers], guides.MARKER_FRACTION * extent, rtol=1e-3)
    _small, g = _dense(scene, "figure_eight", avatar={"shape": "sphere", "size": 0.02})
    np.testing.assert_allclose([_radius(m) for m in g.markers], guides.MARKER_AVATAR_FRACTION * 0.02, rtol=1e-3)


def test_dense_presets_label_a_readable_subset(scene):
    animation, g = _dense(scene)
    labelled = [i for i, m in enumerate(g.markers) if m.show_name]
    assert len(g.markers) == len(animation.keys) == 97
    assert 8 <= len(labelled) <= guides.MAX_LABELS
    assert labelled[0] == 0
    step = labelled[1] - labelled[0]
    assert labelled == list(range(0, 97, step)), "every k-th key (the last is the seam, on key 1's label)"
    # Every marker keeps its name (the outliner shows it), only the label is off.
    assert [m.name for m in g.markers] == [guides.marker_name(i, k) for i, k in enumerate(animation.keys)]
    # A click picks the avatar or a key marker (the keys' handles), never a line.
    assert all(o.hide_select for o in g.objects if o not in g.markers)
    assert not any(m.hide_select for m in g.markers) and not g.collection.hide_select
    # Not a loop: the first and the last key are labelled, and each contact (3 keys within 3 cm) once.
    ball, g = _dense(scene, "bouncing_ball")
    labelled = [i for i, m in enumerate(g.markers) if m.show_name]
    assert len(ball.keys) == 29 and labelled[0] == 0 and labelled[-1] == 28
    points = np.array([k.location for k in ball.keys])
    spacing = guides.LABEL_SPACING_FRACTION * np.ptp(points, axis=0).max()
    apart = np.linalg.norm(points[labelled][:, None] - points[labelled][None], axis=2)
    assert (apart[~np.eye(len(labelled), dtype=bool)] > spacing).all()
    assert 8 <= len(labelled) <= guides.MAX_LABELS


@pytest.mark.parametrize("n", [2, 15, 16, 17, 29, 30, 97, 1000])
def test_labelled_keys_every_kth_plus_the_first_and_last(n):
    points = np.column_stack([np.arange(n), np.zeros(n), np.zeros(n)]).astype(float)
    shown = guides.labelled_keys(points, spacing=0.0)  # the count rule alone (test_a_cluster...: the spacing)
    assert shown[0] == 0 and shown[-1] == n - 1
    if n <= guides.MAX_LABELS:
        assert shown == list(range(n))
    assert guides.MAX_LABELS // 2 <= len(shown) <= guides.MAX_LABELS or len(shown) == n
    inner = np.diff(shown[:-1])
    assert inner.size == 0 or (inner == inner[0]).all(), "evenly spread"
    with pytest.raises(ValueError, match="limit"):
        guides.labelled_keys(points, limit=1)


def test_a_cluster_of_keys_gets_one_label():
    # Three clusters of three keys 1 cm apart, 1 m between the clusters; the last key repeats the first (a seam).
    points = [[c + d, 0.0, 0.0] for c in (0.0, 1.0, 2.0) for d in (0.0, 0.01, 0.02)] + [[0.0, 0.0, 0.0]]
    assert guides.labelled_keys(points) == [0, 3, 6]  # the seam (last) sits on the first key's label
    assert guides.labelled_keys(points[:-1]) == [0, 3, 8]  # the last key takes precedence in its cluster


def test_handles_are_thinner_than_the_paths_with_dots_at_their_free_ends(scene):
    animation, g = _dense(scene, "figure_eight")
    curves = motion.compile(animation).curves
    for variant in core_animation.VARIANTS:
        assert g.handles[variant].data.bevel_depth < g.paths[variant].data.bevel_depth
        segments = guides.handle_segments(curves[variant])
        dots = g.handle_dots[variant]
        assert dots.data.materials[0].name.endswith("handles")
        co = np.empty(len(dots.data.vertices) * 3)
        dots.data.vertices.foreach_get("co", co)
        co = co.reshape(len(segments), -1, 3)  # one small icosphere per handle, in handle order
        np.testing.assert_allclose(co.mean(axis=1), [seg[-1] for seg in segments], atol=POINT_TOL)
        dot = np.linalg.norm(co - co.mean(axis=1, keepdims=True), axis=2).max()
        assert g.handles[variant].data.bevel_depth < dot <= g.paths[variant].data.bevel_depth * (1 + 1e-3)
        assert dot < np.median(g.marker_radii)
    assert all(export.is_guide(o) for o in g.handle_dots.values())


def test_showing_again_replaces_and_remove_leaves_no_orphans(baked):
    first = guides.show_guides(baked.scene, baked.animation, baked.obj)
    once = _data_counts()
    assert once["objects"] == baked.counts["objects"] + len(first.objects)
    baked.scene.frame_set(10)  # a re-bake in between changes nothing about the rule
    bake.bake_animation(baked.animation, scene=baked.scene)
    second = guides.show_guides(baked.scene, baked.animation, baked.obj)
    assert _data_counts() == once, "a second show_guides must replace, not stack"
    assert len([c for c in bpy.data.collections if c.name.startswith(guides.COLLECTION_NAME)]) == 1
    assert guides.remove_guides(baked.scene) == len(second.objects)
    assert _data_counts() == baked.counts
    assert guides.guides_collection(baked.scene) is None
    assert guides.remove_guides(baked.scene) == 0  # removing nothing is fine


def test_remove_keeps_a_material_someone_else_uses(baked, new_object):
    g = guides.show_guides(baked.scene, baked.animation)
    material = g.paths["interpolating"].active_material
    mesh = bpy.data.meshes.new("user_mesh")
    mesh.materials.append(material)
    new_object("user", mesh)
    guides.remove_guides(baked.scene)
    assert material.name in bpy.data.materials


def test_guides_follow_the_avatars_parent(baked, new_object):
    parent = new_object("rig")
    parent.location = (3.0, -2.0, 1.0)
    baked.scene.view_layers[0].update()
    baked.obj.parent = parent
    g = guides.show_guides(baked.scene, baked.animation, baked.obj)
    np.testing.assert_allclose(np.array(g.paths["interpolating"].matrix_world), np.array(parent.matrix_world))
    key = baked.animation.keys[1]
    # The markers take the avatar's parent: their own transform is the key's, placed by the depsgraph.
    assert g.markers[1].parent == parent
    np.testing.assert_allclose(g.markers[1].location, key.location, atol=POINT_TOL)
    baked.scene.view_layers[0].update()
    np.testing.assert_allclose(g.markers[1].matrix_world.translation, np.add(key.location, parent.location), atol=1e-6)


def _render(scene, path: Path) -> np.ndarray:
    from PIL import Image

    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    return np.asarray(Image.open(path).convert("RGB"), dtype=float) / 255.0


@pytest.mark.parametrize("name", [PRESET, "key_tour"])
def test_guides_are_excluded_from_render(scene, tmp_path, name):
    """The guides (for the key tour also its corner crosses, step frames and jumps; the path frame's axes for both)
    never show in a render."""
    pytest.importorskip("PIL")
    animation = _animation(name)
    obj = bake.bake_animation(animation, scene=scene).object
    points = np.array([k.location for k in animation.keys])
    low, high = points.min(axis=0), points.max(axis=0)
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 160, 90, 100
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    scene.collection.objects.link(cam)
    scene.camera = cam
    cam.data.type, cam.data.ortho_scale = "ORTHO", 1.2 * float(np.max(high - low)) + 1.0
    cam.location = (*((low + high) / 2)[:2], 20.0)  # looking down -z at the keys
    obj.hide_render = True
    without = _render(scene, tmp_path / "without.png")
    g = guides.show_guides(scene, animation, handles=True, frames=True)
    if name == "key_tour":
        assert g.corners is not None and g.steps is not None and set(g.jumps) == set(core_animation.VARIANTS)
        assert {g.corners, g.steps, *g.jumps.values()} <= set(g.collection.all_objects)
    assert set(g.frames) == set(guides.FRAME_AXIS_NAMES) and set(g.frames.values()) <= set(g.collection.all_objects)
    assert g.collection.hide_render
    with_guides = _render(scene, tmp_path / "with.png")
    assert np.abs(with_guides - without).max() <= SAME_RENDER_TOL
    g.collection.hide_render = False  # the control: the same guides, rendered, do show
    shown = _render(scene, tmp_path / "shown.png")
    assert np.mean(np.abs(shown - without).max(axis=2) > 0.1) > MIN_CHANGED_PIXELS


@pytest.fixture(params=[PRESET, "key_tour"])
def exported(request, scene, tmp_path):
    """Both exports of a baked preset with its guides (the key tour's: with corner, step and jump marks; both with the
    path frame's axes) selected."""
    animation = _animation(request.param)
    avatar = bake.bake_animation(animation, scene=scene).object
    g = guides.show_guides(scene, animation, avatar, handles=True, frames=True)
    assert len(g.frames) == 3
    if request.param == "key_tour":
        assert g.corners is not None and g.steps is not None and g.jumps
    for obj in g.objects:
        obj.hide_select = False
        obj.select_set(True)  # tempt the exporters
    objects = [avatar, *g.objects]
    paths = {
        "fbx": export.export_fbx(tmp_path / f"{request.param}.fbx", objects),
        "glb": export.export_glb(tmp_path / f"{request.param}.glb", objects),
    }
    return SimpleNamespace(paths=paths, guides=g, avatar=avatar.name, out=tmp_path)


def _has_guide_name(names) -> list[str]:
    return [n for n in names if n.startswith(guides.COLLECTION_NAME) or n.startswith("key ")]


def test_glb_holds_the_avatar_and_no_guide(exported):
    doc, _ = readers.load_glb(exported.paths["glb"])
    names = [n.get("name", "") for n in doc["nodes"]]
    assert exported.avatar in names
    assert _has_guide_name(names) == [], names
    assert len(doc["meshes"]) == 1


def test_fbx_holds_the_avatar_and_no_guide(exported):
    if readers.assimp() is None:
        pytest.skip(f"assimp not found ({readers.INSTALL_HINT})")
    doc, _ = readers.load_gltf(readers.assimp_to_gltf(exported.paths["fbx"], exported.out / "assimp" / "g.gltf"))
    names = [n.get("name", "") for n in doc["nodes"]]
    assert exported.avatar in names
    assert _has_guide_name(names) == [], names
    assert [n["name"] for n in doc["nodes"] if "mesh" in n] == [exported.avatar]


def test_the_panel_toggle_draws_and_removes(baked, monkeypatch):
    from canned_animations.ui import properties

    monkeypatch.setattr(properties, "animation_from_settings", lambda settings: baked.animation)
    settings = SimpleNamespace(
        id_data=baked.scene, show_guides=True, show_handles=False, show_frames=False, guides_error="old", keys=[]
    )
    properties.on_show_guides_changed(settings, bpy.context)
    assert guides.guides_collection(baked.scene) is not None
    assert settings.guides_error == "", "drawn guides clear the error"
    settings.show_guides = False
    properties.on_show_guides_changed(settings, bpy.context)
    assert guides.guides_collection(baked.scene) is None
    assert _data_counts() == baked.counts


@pytest.mark.parametrize(
    ("path", "reason", "shown"),
    [
        ("keys", "at least 2 keys are needed, got 1", "keys: at least 2 keys are needed, got 1"),
        ("keys[2].time", "times must strictly increase", "key 3.time: times must strictly increase"),
    ],
)
def test_the_panel_toggle_with_bad_keys_draws_nothing_and_says_why(baked, monkeypatch, path, reason, shown):
    from canned_animations.ui import properties

    def refuse(settings):
        raise core_animation.PresetError("panel", path, reason)

    monkeypatch.setattr(properties, "animation_from_settings", refuse)
    guides.show_guides(baked.scene, baked.animation)
    settings = SimpleNamespace(
        id_data=baked.scene, show_guides=True, show_handles=False, show_frames=False, guides_error=""
    )
    properties.on_show_guides_changed(settings, bpy.context)
    assert guides.guides_collection(baked.scene) is None
    assert settings.guides_error == shown  # in the panel's words: keys counted from 1, as in its list
    settings.show_guides = False  # switching off: no guides, nothing to explain
    properties.on_show_guides_changed(settings, bpy.context)
    assert settings.guides_error == ""


def test_oversample_must_be_a_positive_integer(baked):
    with pytest.raises(ValueError, match="oversample"):
        guides.show_guides(baked.scene, baked.animation, oversample=0)


# --------------------------------------------------------------------------------------------------------------------
# Corners, steps and every key's handles (preset format version 2)


def _splines(obj) -> list[np.ndarray]:
    """Each spline's points of a curve object, ``[(m, 3), ...]``."""
    found = []
    for spline in obj.data.splines:
        co = np.empty(len(spline.points) * 4)
        spline.points.foreach_get("co", co)
        found.append(co.reshape(-1, 4)[:, :3])
    return found


def _v2(**changes):
    data = library.shipped_preset("key_tour")
    data.update(changes)
    return core_animation.from_dict(data, source="key_tour")


def test_corners_and_steps_are_marked(scene):
    animation = _v2()
    compiled = motion.compile(animation)
    counts = _data_counts()
    g = guides.show_guides(scene, compiled, handles=True)
    kinds = g.key_kinds
    assert kinds == guides.key_kinds(compiled)
    steps = [i for i, kind in enumerate(kinds) if kind == "step"]
    corners = [i for i, kind in enumerate(kinds) if kind == "corner"]
    assert steps == [i for i, s in enumerate(compiled.segments) if s == "step"] == [7]
    # The corner tangent (key 6), the broken velocities (key 7), per-key continuity (key 3) and the turns between
    # linear segments are kinks; the key a step lands on (key 9) is reached by a jump, not a kink.
    assert {2, 5, 6} <= set(corners) and 8 not in corners and 1 not in corners
    native = compiled.native_channels("interpolating")["location"]
    if native is not None:  # the core's corners where no step is beside the key
        beside_step = {i for i in steps} | {i + 1 for i in steps}
        assert all(native.corners[i] == (kinds[i] == "corner") for i in range(len(kinds)) if i not in beside_step)
    points = np.array([k.location for k in animation.keys])
    # One cross (three bars) through each corner key, a frame (12 edges) round each step key, in the marks' colour.
    bars = _splines(g.corners)
    assert len(bars) == 3 * len(corners)
    np.testing.assert_allclose(
        [bar.mean(axis=0) for bar in bars], np.repeat(points[corners], 3, axis=0), atol=POINT_TOL
    )
    arms = [np.linalg.norm(bar[1] - bar[0]) / 2 for bar in bars]
    np.testing.assert_allclose(
        arms, guides.CORNER_ARM_FRACTION * np.repeat(np.array(g.marker_radii)[corners], 3), rtol=1e-5
    )
    edges = _splines(g.steps)
    assert len(edges) == 12 * len(steps)
    np.testing.assert_allclose(np.mean([e.mean(axis=0) for e in edges], axis=0), points[7], atol=POINT_TOL)
    for mark in (g.corners, g.steps, *g.jumps.values()):
        assert mark.active_material.name.endswith(guides.MARK_COLOUR)
        assert mark.name.startswith(guides.GUIDES_PREFIX) and export.is_guide(mark)
        assert mark.name in g.collection.objects
    assert g.corners.name == "CANIM_guides.corners.key_tour" and g.steps.name == "CANIM_guides.steps.key_tour"
    # Each variant's path breaks at the jump, drawn apart: from the held pose to where the curve goes on.
    for variant in core_animation.VARIANTS:
        assert g.jumps[variant].name == f"CANIM_guides.jumps.key_tour.{variant}"
        curve = compiled.curves[variant]
        (jump,) = _splines(g.jumps[variant])
        want = curve.position(animation.times[[7, 8]])
        np.testing.assert_allclose(jump, want, atol=POINT_TOL)
        runs = _splines(g.paths[variant])
        assert len(runs) == 2
        np.testing.assert_allclose(runs[0][-1], want[0], atol=POINT_TOL)  # held ...
        np.testing.assert_allclose(runs[1][0], want[1], atol=POINT_TOL)  # ... then on from where it lands
        if variant == "interpolating":  # through the keys: from the step key to the next key
            np.testing.assert_allclose(jump, points[[7, 8]], atol=POINT_TOL)
    guides.remove_guides(scene)
    assert _data_counts() == counts


def test_every_key_shows_its_handles_and_a_step_none(scene):
    animation = _v2()
    compiled = motion.compile(animation)
    g = guides.show_guides(scene, compiled, handles=True)
    chain = compiled.curves["interpolating"]
    cp = chain.control_points
    handles = _splines(g.handles["interpolating"])
    curve_pieces = [i for i, s in enumerate(compiled.segments) if s != "step"]
    assert len(handles) == 2 * len(curve_pieces) == 2 * (len(animation.keys) - 2)
    want = guides.handle_segments(chain, pieces=curve_pieces)
    np.testing.assert_allclose(np.array(handles), np.array(want), atol=POINT_TOL)
    # Every key's out handle starts at it (but the step key's and the last key's), every in handle ends there (but the
    # first key's and the one a step lands on).
    starts = {tuple(np.round(h[0], 5)) for h in handles}
    points = [tuple(np.round(k.location, 5)) for k in animation.keys]
    assert all(points[i] in starts for i in range(len(points)) if i not in (7,))
    step_piece = cp[7]
    assert not any(np.allclose(h, step_piece[:2], atol=POINT_TOL) for h in handles), "a step has no curve handle"
    # The approximating curve keeps all its pieces' handles; handles and their dots draw in front of the markers.
    assert len(_splines(g.handles["approximating"])) == 2 * len(compiled.curves["approximating"].control_points)
    assert all(obj.show_in_front for obj in (*g.handles.values(), *g.handle_dots.values()))
    assert not any(marker.show_in_front for marker in g.markers)


def test_a_smooth_preset_has_no_marks(baked):
    g = guides.show_guides(baked.scene, baked.animation, handles=True)
    assert g.corners is None and g.steps is None and g.jumps == {}
    assert set(g.key_kinds) == {"smooth"}
    assert all(len(obj.data.splines) == 1 for obj in g.paths.values())


def test_a_loops_seam_is_a_corner_of_a_linear_path(scene):
    data = library.shipped_preset(PRESET)
    data["position"]["interpolating"] = "linear"
    data["position"]["options"] = {}
    animation = core_animation.from_dict(data, source=PRESET)
    kinds = guides.key_kinds(animation)
    assert animation.closed and kinds[0] == kinds[-1] == "corner"
    assert set(kinds) == {"corner"}  # a linear path turns at every key


# --------------------------------------------------------------------------------------------------------------------
# The path frame (issue 12): the avatar's axes every few frames along the path through the keys


def test_the_path_frame_is_drawn_from_the_samples_on_request(baked):
    plain = guides.show_guides(baked.scene, baked.animation, baked.obj)
    assert plain.frames == {} and plain.frame_numbers == ()
    g = guides.show_guides(baked.scene, baked.animation, baked.obj, frames=True)
    assert set(g.frames.values()) <= set(g.objects)
    numbers, axes = guides.frame_axes(baked.animation)
    assert g.frame_numbers == tuple(numbers)
    samples = motion.sample(baked.animation)["interpolating"]
    assert numbers[0] == samples.frame[0] and numbers[-1] == samples.frame[-1]
    assert len(numbers) <= guides.MAX_FRAME_AXES + 1
    every = max(guides.FRAME_AXES_EVERY, -(-len(samples) // guides.MAX_FRAME_AXES))
    assert (np.diff(numbers)[:-1] == every).all()
    length = min(
        guides.FRAME_AXIS_AVATAR_FRACTION * baked.animation.avatar_size,
        guides.FRAME_AXIS_EXTENT_FRACTION * np.ptp([k.location for k in baked.animation.keys], axis=0).max(),
    )
    for axis in guides.FRAME_AXIS_NAMES:
        obj = g.frames[axis]
        assert obj.name == f"CANIM_guides.frame_{axis}.{baked.animation.name}" and export.is_guide(obj)
        assert obj.name in g.collection.objects and obj.show_in_front
        np.testing.assert_allclose(np.array(_splines(obj)), axes[axis], atol=POINT_TOL)
        np.testing.assert_allclose(np.linalg.norm(axes[axis][:, 1] - axes[axis][:, 0], axis=1), length)
        np.testing.assert_allclose(obj.color[:3], guides.FRAME_COLOURS[f"frame_{axis}"], atol=1e-6)
        assert obj.data.bevel_depth < g.paths["interpolating"].data.bevel_depth
    # Three distinct colours, none of them one the other guides (or the plots) use for something else.
    frame_colours = set(guides.FRAME_COLOURS.values())
    assert len(frame_colours) == 3 and not frame_colours & set(COLOURS.values())
    # A right-handed frame: side = forward x up, all three unit and square to each other.
    f, u, s = (axes[a][:, 1] - axes[a][:, 0] for a in guides.FRAME_AXIS_NAMES)
    np.testing.assert_allclose(np.cross(f, u) / length, s, atol=1e-9)
    np.testing.assert_allclose(np.sum(f * u, axis=1), 0.0, atol=1e-9)
    guides.remove_guides(baked.scene)
    assert _data_counts() == baked.counts, "the axes leave no orphans"


def test_frame_axes_checks_its_step():
    animation = _animation()
    numbers, _ = guides.frame_axes(animation, every=1)
    np.testing.assert_array_equal(numbers, motion.sample(animation)["interpolating"].frame)
    for bad in (0, -2, 1.5, True):
        with pytest.raises(ValueError, match="every"):
            guides.frame_axes(animation, every=bad)


def test_steps_draw_no_path_frame_unless_asked(scene):
    """The key tour has step keys: their frames round the markers, and no path-frame axes without ``frames`` (the
    step frames' list once took the toggle's name and drew the axes)."""
    g = guides.show_guides(scene, _animation("key_tour"))
    assert g.steps is not None and g.frames == {} and g.frame_numbers == ()
