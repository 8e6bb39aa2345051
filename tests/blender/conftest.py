"""Fixtures for the tests that run real Blender through the bpy module (skipped where bpy is not installed)."""

from __future__ import annotations

import pytest


@pytest.fixture
def scene():
    """A fresh, empty scene: factory settings reloaded, so no test sees another's objects, actions or frame."""
    bpy = pytest.importorskip("bpy")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    return bpy.context.scene


@pytest.fixture
def new_object(scene):
    """Factory: ``new_object(name="Ob", data=None)`` links a new object (an empty by default) into ``scene``."""
    import bpy

    def make(name: str = "Ob", data=None):
        obj = bpy.data.objects.new(name, data)
        scene.collection.objects.link(obj)
        obj.rotation_mode = "QUATERNION"
        return obj

    return make


@pytest.fixture
def user_presets(tmp_path, monkeypatch):
    """The user presets folder, redirected so the developer's own Blender config is never touched."""
    from canned_animations.ui import presets_ui

    folder = tmp_path / "user_presets"
    folder.mkdir()
    monkeypatch.setattr(presets_ui, "user_presets_dir", lambda: folder)
    return folder


@pytest.fixture
def canim(user_presets):
    """A fresh empty scene with the add-on registered; yields ``scene.canim``."""
    bpy = pytest.importorskip("bpy")
    import canned_animations

    bpy.ops.wm.read_factory_settings(use_empty=True)
    canned_animations.register()
    try:
        yield bpy.context.scene.canim
    finally:
        canned_animations.unregister()
