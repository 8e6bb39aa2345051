"""Viewport guides: drawn from the core's samples and curves, replaced (never stacked), removed without orphan data,
invisible in renders and absent from .fbx / .glb exports."""

from __future__ import annotations

import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

bpy = pytest.importorskip("bpy", reason="needs the bpy module (real Blender)")

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fixtures"))
import readers  # noqa: E402

from canned_animations.blender import bake, export, guides  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.core import examples  # noqa: E402

pytestmark = pytest.mark.blender

#: Curve points are float32 in Blender: metres.
POINT_TOL = 1e-5
#: Two renders of the same scene differ by no more than this (0–1 channel values); a visible guide differs by more.
SAME_RENDER_TOL = 1e-6
#: The share of pixels that a drawn path must change in the control render (so the exclusion test can fail).
MIN_CHANGED_PIXELS = 0.002
PRESET = "figure_eight"


def _animation(name: str = PRESET):
    return core_animation.from_dict(examples.EXAMPLES[name](), source=name)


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
    samples = core_animation.sample(baked.animation, fps=baked.animation.fps * guides.OVERSAMPLE)
    curves = core_animation.position_curves(baked.animation)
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
    assert all(m.show_name for m in g.markers)
    assert not any(o.show_name for o in g.objects if o not in g.markers)
    for marker, key in zip(g.markers, keys, strict=True):
        np.testing.assert_allclose(marker.location, key.location, atol=POINT_TOL)
    assert all(export.is_guide(o) for o in g.objects)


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
    np.testing.assert_allclose(g.markers[1].matrix_world.translation, np.add(key.location, parent.location), atol=1e-6)


def _render(scene, path: Path) -> np.ndarray:
    from PIL import Image

    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    return np.asarray(Image.open(path).convert("RGB"), dtype=float) / 255.0


def test_guides_are_excluded_from_render(baked, tmp_path):
    pytest.importorskip("PIL")
    scene = baked.scene
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 160, 90, 100
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    scene.collection.objects.link(cam)
    scene.camera = cam
    cam.data.type, cam.data.ortho_scale = "ORTHO", 7.0
    cam.location = (0.0, 0.0, 20.0)  # looking down -z at the figure eight
    baked.obj.hide_render = True
    without = _render(scene, tmp_path / "without.png")
    g = guides.show_guides(scene, baked.animation)
    assert g.collection.hide_render
    with_guides = _render(scene, tmp_path / "with.png")
    assert np.abs(with_guides - without).max() <= SAME_RENDER_TOL
    g.collection.hide_render = False  # the control: the same guides, rendered, do show
    shown = _render(scene, tmp_path / "shown.png")
    assert np.mean(np.abs(shown - without).max(axis=2) > 0.1) > MIN_CHANGED_PIXELS


@pytest.fixture
def exported(baked, tmp_path):
    g = guides.show_guides(baked.scene, baked.animation, baked.obj, handles=True)
    for obj in g.objects:
        obj.hide_select = False
        obj.select_set(True)  # tempt the exporters
    objects = [baked.obj, *g.objects]
    paths = {
        "fbx": export.export_fbx(tmp_path / f"{PRESET}.fbx", objects),
        "glb": export.export_glb(tmp_path / f"{PRESET}.glb", objects),
    }
    return SimpleNamespace(paths=paths, guides=g, avatar=baked.obj.name, out=tmp_path)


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
    from canned_animations.blender import properties

    monkeypatch.setattr(properties, "animation_from_settings", lambda settings: baked.animation)
    settings = SimpleNamespace(id_data=baked.scene, show_guides=True, show_handles=False, guides_error="old")
    guides.on_show_guides_changed(settings, bpy.context)
    assert guides.guides_collection(baked.scene) is not None
    assert settings.guides_error == "", "drawn guides clear the error"
    settings.show_guides = False
    guides.on_show_guides_changed(settings, bpy.context)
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
    from canned_animations.blender import properties

    def refuse(settings):
        raise core_animation.PresetError("panel", path, reason)

    monkeypatch.setattr(properties, "animation_from_settings", refuse)
    guides.show_guides(baked.scene, baked.animation)
    settings = SimpleNamespace(id_data=baked.scene, show_guides=True, show_handles=False, guides_error="")
    guides.on_show_guides_changed(settings, bpy.context)
    assert guides.guides_collection(baked.scene) is None
    assert settings.guides_error == shown  # in the panel's words: keys counted from 1, as in its list
    settings.show_guides = False  # switching off: no guides, nothing to explain
    guides.on_show_guides_changed(settings, bpy.context)
    assert settings.guides_error == ""


def test_oversample_must_be_a_positive_integer(baked):
    with pytest.raises(ValueError, match="oversample"):
        guides.show_guides(baked.scene, baked.animation, oversample=0)
