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
