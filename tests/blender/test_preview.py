"""Workbench previews: the onion-skin contact sheet and the looping GIF have the asked size, show something, move, and
leave the scene exactly as it was."""

from __future__ import annotations

import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy", reason="needs the bpy module (real Blender)")
Image = pytest.importorskip("PIL.Image", reason="needs pillow (the 'plots' extra)")

from canned_animations.blender import bake, guides, preview  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.core import library  # noqa: E402

pytestmark = pytest.mark.blender

#: A blank image has no variance; the avatar and path on the background give far more (0–1 grey values).
MIN_PIXEL_STD = 0.02
#: Share of pixels that must differ between the GIF's first and middle frames (the avatar moved).
MIN_MOVED_PIXELS = 0.002
SHEET = (200, 120)
GIF = (120, 72)


#: The path read from the F-curves vs Blender's per-frame evaluation (float32 keys and matrices), metres.


def _bake(scene, name, **kwargs):
    animation = core_animation.from_dict(library.shipped_preset(name), source=name)
    return bake.bake_animation(animation, scene=scene, **kwargs)


@pytest.fixture
def baked(scene):
    animation = core_animation.from_dict(library.shipped_preset("tumbling_cube"), source="tumbling_cube")
    result = bake.bake_animation(animation, scene=scene)
    guides.show_guides(scene, animation)
    scene.frame_set(5)
    return result


def _state(scene) -> dict:
    data = {k: len(getattr(bpy.data, k)) for k in ("objects", "curves", "meshes", "materials", "cameras", "lights")}
    data["worlds"] = len(bpy.data.worlds)
    render = scene.render
    return {
        **data,
        "engine": render.engine,
        "size": (render.resolution_x, render.resolution_y, render.resolution_percentage),
        "filepath": render.filepath,
        "camera": scene.camera,
        "world": scene.world,
        "frame": scene.frame_current,
        "view": scene.view_settings.view_transform,
        "color_type": scene.display.shading.color_type,
    }


def _grey(image) -> np.ndarray:
    return np.asarray(image.convert("L"), dtype=float) / 255.0


def test_contact_sheet_has_the_size_shows_the_motion_and_restores_the_scene(baked, tmp_path):
    scene, obj = baked.object.users_scene[0], baked.object
    before = _state(scene)
    colour, hidden = tuple(obj.color), obj.hide_render
    path = preview.render_contact_sheet(scene, obj, tmp_path / "t.preview.png", frames=6, resolution=SHEET)
    with Image.open(path) as im:
        assert im.size == SHEET
        assert _grey(im).std() > MIN_PIXEL_STD
    assert _state(scene) == before
    assert (tuple(obj.color), obj.hide_render) == (colour, hidden)
    assert not [o for o in bpy.data.objects if o.name.startswith(preview.TEMP_COLLECTION)]
    assert [o for o in scene.objects if o.get("canim_animation")] == [obj], "a ghost was left or marked as avatar"


def test_one_frame_sheet_differs_from_eight(baked, tmp_path):
    scene, obj = baked.object.users_scene[0], baked.object
    one = preview.render_contact_sheet(scene, obj, tmp_path / "one.png", frames=1, resolution=SHEET)
    eight = preview.render_contact_sheet(scene, obj, tmp_path / "eight.png", frames=8, resolution=SHEET)
    with Image.open(one) as a, Image.open(eight) as b:
        assert np.mean(np.abs(_grey(a) - _grey(b)) > 0.1) > MIN_MOVED_PIXELS


def test_gif_loops_at_the_animation_speed_and_moves(baked, tmp_path):
    scene, obj = baked.object.users_scene[0], baked.object
    before = _state(scene)
    step = 4
    path = preview.render_gif(scene, obj, tmp_path / "t.gif", step=step, resolution=GIF)
    frames = scene.frame_end - scene.frame_start + 1
    with Image.open(path) as im:
        assert im.size == GIF
        assert im.n_frames == math.ceil(frames / step)
        assert im.info["loop"] == 0
        # GIF delays are whole centiseconds
        assert abs(im.info["duration"] - 1000 * step / scene.render.fps) <= 10
        first = _grey(im)
        assert first.std() > MIN_PIXEL_STD
        im.seek(im.n_frames // 2)
        middle = _grey(im)
    assert np.mean(np.abs(first - middle) > 0.1) > MIN_MOVED_PIXELS
    assert _state(scene) == before


def test_existing_files_are_kept_and_bad_options_refused(baked, tmp_path):
    scene, obj = baked.object.users_scene[0], baked.object
    target = tmp_path / "t.preview.png"
    target.write_bytes(b"mine")
    with pytest.raises(FileExistsError):
        preview.render_contact_sheet(scene, obj, target, resolution=SHEET)
    assert target.read_bytes() == b"mine"
    for kwargs in ({"frames": 0}, {"resolution": (8, 8)}, {"resolution": "big"}):
        with pytest.raises(ValueError):
            preview.render_contact_sheet(scene, obj, tmp_path / "x.png", **kwargs)
    with pytest.raises(ValueError, match="step"):
        preview.render_gif(scene, obj, tmp_path / "x.gif", step=0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.preview.png"]


def test_bake_preset_flags_write_plots_and_previews_with_the_usual_rules(tmp_path):
    """``bake_preset.py --plots --preview`` writes the three files; an existing one is refused before any work."""
    pytest.importorskip("matplotlib")
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[2] / "blender_scripts" / "bake_preset.py"
    preset = tmp_path / "pendulum.json"
    preset.write_text(library.preset_text(library.shipped_preset("pendulum")), encoding="utf-8")
    out = tmp_path / "out"

    def run(*extra):
        cmd = [sys.executable, str(script), str(preset), "--out-dir", str(out), "--formats", "csv", *extra]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=300)

    done = run("--plots", "--preview")
    assert done.returncode == 0, done.stderr[-3000:]
    made = {p.name for p in out.iterdir()}
    assert {"pendulum.plots.png", "pendulum.preview.png", "pendulum.gif"} <= made
    for path in out.iterdir():
        path.unlink()
    (out / "pendulum.gif").write_bytes(b"mine")
    refused = run("--preview")
    assert refused.returncode == 2, refused.stderr[-3000:]
    assert "pendulum.gif" in refused.stderr
    assert (out / "pendulum.gif").read_bytes() == b"mine"
    assert [p.name for p in out.iterdir()] == ["pendulum.gif"], "nothing may be written when a target exists"

    # Resolution, avatars on the sheet and the GIF's frame step are options of the script too.
    sized = run("--preview", "--force", "--preview-size", "400x240", "--gif-size", "160x96", "--gif-step", "6")
    assert sized.returncode == 0, sized.stderr[-3000:]
    from PIL import Image

    with Image.open(out / "pendulum.preview.png") as sheet, Image.open(out / "pendulum.gif") as gif:
        assert sheet.size == (400, 240) and gif.size == (160, 96)
        assert gif.n_frames <= math.ceil(60 / 6)  # the 2.5 s loop is 60 frames + the seam, every 6th
    bad = run("--preview", "--gif-size", "10x10")
    assert bad.returncode == 2 and "--gif-size" in bad.stderr and "WIDTHxHEIGHT" in bad.stderr


def test_gif_of_a_loop_leaves_out_the_seam_frame(scene, tmp_path):
    """A loop's last frame repeats its first pose: the GIF, which starts over there, shows the pose only once."""
    result = _bake(scene, "figure_eight")
    assert result.animation.closed
    obj = result.object
    assert preview.repeats_first_pose(scene, obj)
    span = scene.frame_end - scene.frame_start  # the period in frames; frame_end is the seam
    step = 16
    assert span % step == 0, "the test wants the seam on the GIF's step grid"
    path = preview.render_gif(scene, obj, tmp_path / "loop.gif", step=step, resolution=GIF)
    with Image.open(path) as im:
        assert im.n_frames == span // step  # frames start, start + step, ... up to the seam, which is left out
        first = _grey(im)
        im.seek(im.n_frames - 1)
        last = _grey(im)
    assert np.mean(np.abs(first - last) > 0.1) > MIN_MOVED_PIXELS, "the last GIF frame repeats the first"
    forced = preview.render_gif(scene, obj, tmp_path / "all.gif", step=step * 4, resolution=GIF, loop=False)
    with Image.open(forced) as im:
        assert im.n_frames == span // (step * 4) + 1  # loop=False keeps the last frame


def test_a_non_loop_keeps_its_last_frame(scene):
    result = _bake(scene, "tumbling_cube")
    assert not result.animation.closed
    assert not preview.repeats_first_pose(scene, result.object)
    assert list(preview.gif_frames(0, 10, 4)) == [0, 4, 8]
