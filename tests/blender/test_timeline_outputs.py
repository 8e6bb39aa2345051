"""Every output takes a timeline preset (the shipped presets/hover_spin.json, format 3) as it takes a keyed one: the
guides (paths through the composed poses, a marker per composed key), the plot sheet, the contact sheet and GIF, the
CSV read back, the .usdc (when this Blender writes USD) and Apply to Selected (blender.apply, absolute and relative,
staggered), each checked against the timeline's composed samples."""

from __future__ import annotations

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from canned_animations.blender import apply, bake, guides, preview, usd_export  # noqa: E402
from canned_animations.core import animation, motion, rotations  # noqa: E402
from canned_animations.core import timeline as core_timeline  # noqa: E402
from canned_animations.formats import integrity, samples_csv  # noqa: E402

PRESET = animation.shipped_presets_dir() / "hover_spin.json"
TOL = 1e-5


@pytest.fixture
def baked(scene):
    compiled = motion.compile(animation.load(PRESET))
    assert isinstance(compiled, core_timeline.TimelineMotion)
    return compiled, bake.bake_animation(compiled, scene=scene)


def test_guides_draw_the_composed_path_and_a_marker_per_composed_key(scene, baked):
    compiled, result = baked
    drawn = guides.show_guides(scene, compiled, result.object)
    collection = guides.guides_collection(scene)
    markers = [o for o in collection.all_objects if guides.MARKER_PROPERTY in o]
    assert len(markers) == len(compiled.animation.keys) == len(compiled.key_times)
    for marker in markers:
        key = compiled.animation.keys[marker[guides.MARKER_PROPERTY]]
        np.testing.assert_allclose(marker.location, key.location, atol=TOL)
    assert drawn is not None
    # the key list's poses are the composed motion at those times
    at_keys = compiled.sample(compiled.key_times)["interpolating"]
    np.testing.assert_allclose(at_keys.location, [k.location for k in compiled.animation.keys], atol=1e-9)
    assert guides.remove_guides(scene) > 0


def test_the_plot_sheet(tmp_path, baked):
    pytest.importorskip("matplotlib")
    from canned_animations.viz import plots

    compiled, _ = baked
    path = plots.plot_sheet(compiled, tmp_path / "hover_spin.plots.png")
    integrity.check_png(path)


def test_the_contact_sheet_and_gif(scene, tmp_path, baked):
    pytest.importorskip("PIL")
    _, result = baked
    sheet = preview.render_contact_sheet(
        scene, result.object, tmp_path / "s.preview.png", frames=4, resolution=(160, 90)
    )
    integrity.check_png(sheet)
    gif = preview.render_gif(scene, result.object, tmp_path / "s.gif", step=8, resolution=(80, 45))
    integrity.check_gif(gif)


def test_the_csv_reads_back_as_the_composed_samples(tmp_path, baked):
    compiled, result = baked
    for variant, samples in result.samples.items():
        path = samples_csv.write_csv(samples, tmp_path / f"hover_spin.{variant}.csv", overwrite=False)
        back = samples_csv.read_csv(path, variant=variant)
        want = compiled.sample_frames()[variant]
        np.testing.assert_allclose(back.location, want.location, atol=1e-9)
        np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", back.rotation, want.rotation)), 1.0, atol=1e-9)
        np.testing.assert_allclose(back.scale, want.scale, atol=1e-9)


def test_the_usd_file(scene, tmp_path, baked):
    if usd_export.missing():
        pytest.skip(usd_export.missing())
    _, result = baked
    path = usd_export.export_usd(
        tmp_path / "hover_spin.usdc", [result.object], fps=result.animation.fps, frame_range=result.frame_range
    )
    assert path.stat().st_size > 0  # its values against the core: tests/blender/test_usd.py runs every shipped preset


@pytest.mark.parametrize("relative", [False, True])
def test_apply_to_selected_with_a_timeline(scene, new_object, relative):
    compiled = motion.compile(animation.load(PRESET))
    scene.render.fps = int(compiled.animation.fps)
    objects = [new_object(f"Box.{i}") for i in range(3)]
    for i, obj in enumerate(objects):
        obj.location = (i, 2.0, 0.0)
    result = apply.apply_motion(compiled, objects, relative=relative, stagger=0.25, variant="both")
    first = compiled.sample_frames()["interpolating"]
    q0_inverse = rotations.conjugate(first.rotation[0])
    worst = {"location": 0.0, "rotation": 0.0}
    for index, obj in enumerate(objects):
        offset = result.offsets[obj.name] * scene.render.fps
        for row in range(0, len(first.frame), 7):
            scene.frame_set(int(round(first.frame[row] + offset)))
            want_location, want_rotation = first.location[row], first.rotation[row]
            if relative:  # the object's basis (location (index, 2, 0), no rotation) times the motion from its start
                moved = rotations.rotate_vectors(q0_inverse, first.location[row] - first.location[0])
                want_location = np.array([index, 2.0, 0.0]) + moved
                want_rotation = rotations.multiply(q0_inverse, first.rotation[row])
            got = np.array(obj.matrix_world.to_quaternion())
            worst["location"] = max(
                worst["location"], float(np.abs(np.array(obj.matrix_world.translation) - want_location).max())
            )
            angle = np.degrees(rotations.angle_between(got[None], np.asarray(want_rotation)[None]))[0]
            worst["rotation"] = max(worst["rotation"], float(angle))
    assert worst["location"] <= 1e-5 and worst["rotation"] <= 0.01, worst
    assert set(result.actions) == {o.name for o in objects}
    assert sorted(result.offsets.values()) == [0.0, 0.25, 0.5]
