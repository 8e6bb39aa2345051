"""Presets in the style of Blender's own preset menus: shipped + user presets, load, save, import, export.

Shipped presets are the repository's ``presets/`` folder (inside the extension when installed); user presets live in
the extension's own user folder (``bpy.utils.extension_path_user``), or, for a legacy add-on install, under the user
scripts folder. Every file goes through :mod:`canned_animations.core.animation` (``load`` validates, ``dump`` writes
atomically), so a preset saved here is exactly what the headless scripts read.
"""

from __future__ import annotations

import os
from pathlib import Path

import bpy
from bpy.props import BoolProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from ..core import animation as core_animation
from . import live
from .preset_conversion import animation_from_settings, apply_animation

PRESET_EXT = ".json"
LEGACY_SUBDIR = "presets/canned_animations"


def addon_package() -> str:
    """The add-on's own package: ``bl_ext.<repo>.canned_animations`` as an extension, ``canned_animations`` else."""
    return __package__.rpartition(".")[0]


def user_presets_dir() -> Path:
    """The folder of the user's presets (created if missing)."""
    package = addon_package()
    if package.startswith("bl_ext."):
        return Path(bpy.utils.extension_path_user(package, path="presets", create=True))
    return Path(bpy.utils.user_resource("SCRIPTS", path=LEGACY_SUBDIR, create=True))


def shipped_presets_dir() -> Path:
    return core_animation.shipped_presets_dir()


preset_files = core_animation.preset_files


def load_into_scene(operator: bpy.types.Operator, context, filepath: str) -> set[str]:
    """Shared by the menu entries and Import: validate the file, fill the panel, report what was loaded."""
    if not filepath:
        operator.report({"ERROR"}, "no preset file given")
        return {"CANCELLED"}
    try:
        animation = core_animation.load(bpy.path.abspath(filepath))
    except core_animation.PresetError as exc:
        # The validator's message names the file, the JSON path and the reason: shown as it is.
        operator.report({"ERROR"}, str(exc))
        return {"CANCELLED"}
    settings = context.scene.canim
    apply_animation(settings, animation)
    settings.last_preset = animation.name
    live.keys_changed(context.scene)  # the markers follow the new keys (with Live on, the bake too)
    operator.report(
        {"INFO"},
        f"loaded preset {animation.name}: {len(animation.keys)} keys, "
        f"{animation.interpolating} / {animation.approximating}, from {filepath}",
    )
    return {"FINISHED"}


class CANIM_MT_presets(bpy.types.Menu):
    bl_label = "Presets"
    bl_description = "Load a shipped or saved animation preset into the panel"

    def draw(self, _context):
        layout = self.layout
        shipped = shipped_presets_dir()
        user = user_presets_dir()
        # Blender's own preset menus are built with path_menu: one operator entry per file.
        if preset_files(shipped):
            self.path_menu(
                [str(shipped)],
                "canim.preset_load",
                filter_ext=lambda ext: ext.lower() == PRESET_EXT,
                filter_path=lambda name: not core_animation.is_json_schema(shipped / name),
            )
        else:
            layout.label(text="No shipped presets found")
        layout.separator()
        layout.label(text="User Presets")
        if preset_files(user):
            self.path_menu([str(user)], "canim.preset_load", filter_ext=lambda ext: ext.lower() == PRESET_EXT)
        else:
            layout.label(text="None yet: save one with +", icon="INFO")


class CANIM_OT_preset_load(bpy.types.Operator):
    """Load a preset's keys and settings into the panel"""

    bl_idname = "canim.preset_load"
    bl_label = "Load Preset"
    bl_options = {"REGISTER", "UNDO"}

    filepath: StringProperty(name="File", subtype="FILE_PATH", options={"SKIP_SAVE"})

    def execute(self, context):
        return load_into_scene(self, context, self.filepath)


class CANIM_OT_preset_save(bpy.types.Operator):
    """Save the panel's keys and settings as a user preset (NAME.json in your presets folder)"""

    bl_idname = "canim.preset_save"
    bl_label = "Save Preset"
    # Writes a file only: nothing in the .blend changes, so there is nothing to undo.
    bl_options = {"REGISTER"}

    name: StringProperty(name="Name", description="Preset name (default: the animation's name)", options={"SKIP_SAVE"})
    overwrite: BoolProperty(
        name="Overwrite", description="Replace a user preset of this name", default=False, options={"SKIP_SAVE"}
    )

    def _name(self, context) -> str:
        return self.name or context.scene.canim.name

    def invoke(self, context, event):
        name = self._name(context)
        if core_animation.NAME_PATTERN.fullmatch(name) and not self.overwrite:
            path = user_presets_dir() / f"{name}{PRESET_EXT}"
            if path.exists():
                self.overwrite = True  # only reaches execute if the user confirms
                return context.window_manager.invoke_confirm(
                    self,
                    event,
                    title="Overwrite Preset?",
                    message=f"The user preset {name} exists. Replace it?",
                    confirm_text="Overwrite",
                    icon="WARNING",
                )
        return self.execute(context)

    def execute(self, context):
        name = self._name(context)
        if not core_animation.NAME_PATTERN.fullmatch(name):
            self.report({"ERROR"}, f"preset name {name!r} must match [a-z0-9_]+ (it is the file name)")
            return {"CANCELLED"}
        try:
            animation = animation_from_settings(context.scene.canim, name=name)
        except core_animation.PresetError as exc:
            self.report({"ERROR"}, f"cannot save: {exc.path}: {exc.reason}")
            return {"CANCELLED"}
        path = user_presets_dir() / f"{name}{PRESET_EXT}"
        try:
            core_animation.dump(animation, path, overwrite=self.overwrite)
        except FileExistsError:
            self.report({"ERROR"}, f"the user preset {name} exists ({path}); confirm to overwrite (overwrite=True)")
            return {"CANCELLED"}
        except OSError as exc:
            self.report({"ERROR"}, f"cannot write {path}: {exc.strerror or exc}")
            return {"CANCELLED"}
        context.scene.canim.last_preset = name
        self.report({"INFO"}, f"saved preset {name} ({len(animation.keys)} keys) to {path}")
        return {"FINISHED"}


class CANIM_OT_preset_import(bpy.types.Operator, ImportHelper):
    """Load a preset file from anywhere into the panel"""

    bl_idname = "canim.preset_import"
    bl_label = "Import Preset"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = PRESET_EXT
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})

    def execute(self, context):
        return load_into_scene(self, context, self.filepath)


class CANIM_OT_preset_export(bpy.types.Operator, ExportHelper):
    """Write the panel's keys and settings to a preset file anywhere"""

    bl_idname = "canim.preset_export"
    bl_label = "Export Preset"
    bl_options = {"REGISTER"}

    filename_ext = PRESET_EXT
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})

    def invoke(self, context, _event):
        # Suggest NAME.json in the folder used last (ExportHelper would suggest the .blend's name).
        folder = os.path.dirname(self.filepath) if self.filepath else ""
        self.filepath = os.path.join(folder, context.scene.canim.name + PRESET_EXT)
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        if not self.filepath:
            self.report({"ERROR"}, "no file given")
            return {"CANCELLED"}
        try:
            animation = animation_from_settings(context.scene.canim)
        except core_animation.PresetError as exc:
            self.report({"ERROR"}, f"cannot export: {exc.path}: {exc.reason}")
            return {"CANCELLED"}
        path = bpy.path.abspath(self.filepath)
        try:
            # The file browser already warned about an existing file (check_existing), as Blender's exporters do.
            core_animation.dump(animation, path, overwrite=True)
        except OSError as exc:
            self.report({"ERROR"}, f"cannot write {path}: {exc.strerror or exc}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"exported preset {animation.name} ({len(animation.keys)} keys) to {path}")
        return {"FINISHED"}


CLASSES = (CANIM_MT_presets, CANIM_OT_preset_load, CANIM_OT_preset_save, CANIM_OT_preset_import, CANIM_OT_preset_export)
