"""The sidebar UI (3D Viewport > Sidebar > Canned): the panel's properties, operators, panels and preset menus.

The top layer: it reads the panel's state (``scene.canim``), words messages for the panel and calls the scene layer
(``canned_animations.blender``) with explicit arguments. ``register()`` registers one tuple of classes and attaches
the panel's settings as ``bpy.types.Scene.canim``.
"""

from __future__ import annotations

import bpy

from . import apply_ui, library, live, operators, panel, presets_ui, properties

# Property groups first (the settings hold a collection of keys), the panels last (they draw the rest).
classes = properties.CLASSES + presets_ui.CLASSES + operators.CLASSES + panel.CLASSES
# Sub-panels of their own modules (each registers its settings on Scene in its property group's register()).
classes += library.CLASSES + apply_ui.CLASSES

_register_classes, _unregister_classes = bpy.utils.register_classes_factory(classes)


def register():
    _register_classes()
    bpy.types.Scene.canim = bpy.props.PointerProperty(type=properties.CANIM_PG_settings)
    live.register()


def unregister():
    live.unregister()
    del bpy.types.Scene.canim
    _unregister_classes()
