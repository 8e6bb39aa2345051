"""Build the extension zip with Blender's own extension tool and install it as a user does.

The install runs in a subprocess with ``BLENDER_USER_RESOURCES`` pointing at a temporary folder, so the developer's
own Blender config is never touched, and so the extension's module (``bl_ext.user_default.canned_animations``) does
not meet the editable ``canned_animations`` this test process may have registered.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest

pytest.importorskip("bpy")

ROOT = Path(__file__).resolve().parents[2]
BUILD = ROOT / "tools" / "build_extension.sh"

CHILD = textwrap.dedent(
    """
    import json, os, sys
    from pathlib import Path
    import bpy

    zip_path, out_path = sys.argv[-2], sys.argv[-1]
    module = "bl_ext.user_default.canned_animations"
    result = {}
    prefs = bpy.context.preferences

    def registered():
        return {
            "addon": module in {a.module for a in prefs.addons},
            "panel": hasattr(bpy.types, "VIEW3D_PT_canim_main"),
            "bake_operator": hasattr(bpy.types, "CANIM_OT_bake"),
            "scene_canim": hasattr(bpy.types.Scene, "canim"),
        }

    result["install"] = sorted(bpy.ops.extensions.package_install_files(
        filepath=zip_path, repo="user_default", enable_on_install=True))
    result["after_install"] = registered()
    presets_ui = sys.modules[module + ".ui.presets_ui"]
    result["module_file"] = sys.modules[module].__file__
    shipped = presets_ui.shipped_presets_dir()
    result["shipped_dir"] = str(shipped)
    result["shipped"] = [p.name for p in presets_ui.preset_files(shipped)]
    result["user_dir"] = str(presets_ui.user_presets_dir())

    # As a user would: pick a shipped preset, make an avatar, bake, save a user preset.
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    first = presets_ui.preset_files(shipped)[0]
    result["load"] = sorted(bpy.ops.canim.preset_load(filepath=str(first)))
    result["avatar"] = sorted(bpy.ops.canim.avatar_create())
    result["bake"] = sorted(bpy.ops.canim.bake())
    result["report"] = scene.canim.last_report
    result["actions"] = sorted(a.name for a in bpy.data.actions)
    result["toggle"] = sorted(bpy.ops.canim.set_playing())
    result["playing"] = scene.canim.avatar.animation_data.action.name
    result["save"] = sorted(bpy.ops.canim.preset_save(name="my_own"))
    result["saved"] = sorted(os.listdir(presets_ui.user_presets_dir()))

    index = [r.module for r in prefs.extensions.repos].index("user_default")
    result["uninstall"] = sorted(bpy.ops.extensions.package_uninstall(repo_index=index, pkg_id="canned_animations"))
    result["after_uninstall"] = registered()
    result["installed_dir_left"] = os.path.exists(os.path.dirname(result["module_file"]))
    Path(out_path).write_text(json.dumps(result, indent=2))
    """
)


@pytest.fixture(scope="module")
def built_zip(tmp_path_factory):
    out = tmp_path_factory.mktemp("dist")
    proc = subprocess.run(
        ["bash", str(BUILD), str(out)],
        cwd=ROOT,
        env={**os.environ, "PY": sys.executable},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, f"build failed:\n{proc.stdout}\n{proc.stderr}"
    zips = list(out.glob("canned_animations-*.zip"))
    assert len(zips) == 1, proc.stdout
    return zips[0]


def test_zip_holds_the_package_and_the_shipped_presets(built_zip):
    names = set(zipfile.ZipFile(built_zip).namelist())
    assert {"blender_manifest.toml", "__init__.py", "core/animation.py", "ui/panel.py", "formats/integrity.py"} <= names
    shipped = {p.name for p in (ROOT / "presets").glob("*.json")} - {"schema.json"}
    assert {f"presets/{name}" for name in shipped} <= names
    assert not any("__pycache__" in n or n.endswith(".pyc") for n in names)
    import bpy

    tool = Path(bpy.utils.system_resource("SCRIPTS")) / "addons_core" / "bl_pkg" / "cli" / "blender_ext.py"
    proc = subprocess.run([sys.executable, str(tool), "validate", str(built_zip)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


@pytest.mark.slow
def test_install_use_and_uninstall_as_a_user(built_zip, tmp_path):
    user = tmp_path / "blender_user"
    user.mkdir()
    script = tmp_path / "child.py"
    script.write_text(CHILD, encoding="utf-8")
    out = tmp_path / "result.json"
    env = {k: v for k, v in os.environ.items() if not k.startswith("BLENDER_")}
    env["BLENDER_USER_RESOURCES"] = str(user)
    proc = subprocess.run(
        [sys.executable, str(script), str(built_zip), str(out)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0 and out.exists(), f"{proc.stdout}\n{proc.stderr}"
    result = json.loads(out.read_text())
    ok = ["FINISHED"]
    assert result["install"] == ok
    assert result["after_install"] == {"addon": True, "panel": True, "bake_operator": True, "scene_canim": True}
    # Installed where a user's extensions go, with the shipped presets inside it.
    extension_dir = user / "extensions" / "user_default" / "canned_animations"
    assert Path(result["module_file"]).parent == extension_dir
    assert Path(result["shipped_dir"]) == extension_dir / "presets"
    assert result["shipped"] == sorted({p.name for p in (ROOT / "presets").glob("*.json")} - {"schema.json"})
    # User presets in the extension's own user folder (kept across upgrades), not inside the package.
    assert Path(result["user_dir"]) == user / "extensions" / ".user" / "user_default" / "canned_animations" / "presets"
    for step in ("load", "avatar", "bake", "toggle", "save"):
        assert result[step] == ok, step
    name = result["actions"][0].rpartition(".")[0]
    assert result["actions"] == [f"{name}.approximating", f"{name}.interpolating"]
    assert result["report"].startswith(f"baked {name}.interpolating and {name}.approximating on ")
    assert result["playing"] == f"{name}.approximating"
    assert result["saved"] == ["my_own.json"]
    assert result["uninstall"] == ok
    assert result["after_uninstall"] == {"addon": False, "panel": False, "bake_operator": False, "scene_canim": False}
    assert result["installed_dir_left"] is False
