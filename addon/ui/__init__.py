"""The sidebar UI (3D Viewport > Sidebar > Canned): the panel's properties, operators, panels and preset menus.

The top layer: it reads the panel's state (``scene.canim``), words messages for the panel and calls the scene layer
(``canned_animations.blender``) with explicit arguments. ``register()`` registers one tuple of classes and attaches
the panels' settings as ``bpy.types.Scene.canim`` (and ``canim_library``, ``canim_apply``).
"""

from __future__ import annotations

import bpy

from . import apply_ui, library, live, operators, panel, presets_ui, properties, timeline_ui

# Property groups first (the settings hold a collection of keys), the panels last (they draw the rest).
classes = properties.CLASSES + presets_ui.CLASSES + operators.CLASSES + panel.CLASSES
# Sub-panels of their own modules, with their own settings on Scene.
classes += library.CLASSES + apply_ui.CLASSES + timeline_ui.CLASSES
#: Scene.NAME -> its property group. Attached after the classes register and removed before they unregister, from
#: here: deleting a pointer inside its own group's unregister() crashes the 4.2 bpy module at exit.
SCENE_SETTINGS = {
    "canim": properties.CANIM_PG_settings,
    "canim_library": library.CANIM_PG_library,
    "canim_apply": apply_ui.CANIM_PG_apply,
    "canim_timeline": timeline_ui.CANIM_PG_timeline,
}

_register_classes, _unregister_classes = bpy.utils.register_classes_factory(classes)


def register():
    with library.properties_attached():
        _register_classes()
    for name, group in SCENE_SETTINGS.items():
        setattr(bpy.types.Scene, name, bpy.props.PointerProperty(type=group))
    live.register()
    timeline_ui.register()


def unregister():
    timeline_ui.unregister()
    live.unregister()
    for name in SCENE_SETTINGS:
        delattr(bpy.types.Scene, name)
    _unregister_classes()
