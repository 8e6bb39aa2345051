"""The plot sheet: drawn without bpy, of the promised size, not blank, and its helpers show what the core computed."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

pytest.importorskip("matplotlib", reason="needs matplotlib (the 'plots' extra)")
Image = pytest.importorskip("PIL.Image", reason="needs pillow (the 'plots' extra)")

from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.core import library, motion, splines  # noqa: E402
from canned_animations.viz import plots  # noqa: E402

#: A blank (one-colour) sheet has no variance; axes, lines and text give far more (0–1 grey values).
MIN_PIXEL_STD = 0.05
#: Share of the sheet's pixels that are not background: lines and text must cover at least this much.
MIN_INK = 0.02
#: slerp turns at a constant rate within a segment: relative spread of |ω| inside one (finite differences, 1e-9 s²).
SLERP_FLAT = 1e-6
#: The naive Euler interpolation of the gimbal-lock preset varies its rate by more than this inside a segment.
EULER_VARIES = 0.5
DPI = 40


def _animation(name: str):
    return core_animation.from_dict(library.shipped_preset(name), source=name)


def _grey(path) -> np.ndarray:
    with Image.open(path) as im:
        return np.asarray(im.convert("L"), dtype=float) / 255.0


def test_sheet_is_drawn_without_bpy(tmp_path):
    """In a fresh interpreter where ``import bpy`` fails, the sheet is written at SHEET_SIZE * dpi pixels."""
    target = tmp_path / "gimbal_lock.plots.png"
    code = textwrap.dedent(
        f"""
        import sys
        sys.modules["bpy"] = None  # any import of bpy now raises ImportError
        sys.modules["mathutils"] = None
        from canned_animations.core import animation, library
        from canned_animations.viz import plots
        anim = animation.from_dict(library.shipped_preset("gimbal_lock"))
        plots.plot_sheet(anim, {str(target)!r}, dpi={DPI})
        """
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    with Image.open(target) as im:
        assert im.size == (round(plots.SHEET_SIZE[0] * DPI), round(plots.SHEET_SIZE[1] * DPI))
    grey = _grey(target)
    assert grey.std() > MIN_PIXEL_STD
    assert np.mean(grey < 0.9) > MIN_INK


@pytest.mark.parametrize("name", sorted(library.SHIPPED))
def test_every_shipped_example_has_a_sheet(name, tmp_path):
    path = plots.plot_sheet(_animation(name), tmp_path / f"{name}.plots.png", dpi=DPI)
    assert _grey(path).std() > MIN_PIXEL_STD


def test_an_existing_sheet_is_kept_unless_overwrite(tmp_path):
    target = tmp_path / "x.plots.png"
    target.write_bytes(b"mine")
    with pytest.raises(FileExistsError):
        plots.plot_sheet(_animation("pendulum"), target, dpi=DPI)
    assert target.read_bytes() == b"mine"
    plots.plot_sheet(_animation("pendulum"), target, dpi=DPI, overwrite=True)
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["x.plots.png"]


def test_bad_options_are_refused(tmp_path):
    with pytest.raises(ValueError, match="dpi"):
        plots.plot_sheet(_animation("pendulum"), tmp_path / "x.png", dpi=5)
    with pytest.raises(ValueError, match="oversample"):
        plots.plot_data(_animation("pendulum"), oversample=0)
    assert list(tmp_path.iterdir()) == []


def _segment_spread(t, w, times) -> list[float]:
    """Relative spread (max - min) / mean of w strictly inside each key segment."""
    spreads = []
    for a, b in zip(times[:-1], times[1:], strict=True):
        inside = (t > a + 1e-9) & (t < b - 1e-9)
        seg = w[inside]
        if seg.size > 2 and seg.mean() > 1e-9:
            spreads.append(float((seg.max() - seg.min()) / seg.mean()))
    return spreads


def test_angular_speed_is_flat_per_segment_for_slerp_not_for_euler():
    anim = _animation("gimbal_lock")
    assert anim.rotation_mode == "euler"
    euler = plots.angular_speed(plots.plot_data(anim).samples["interpolating"])
    slerp = plots.angular_speed(plots.plot_data(plots.with_rotation_mode(anim, "slerp")).samples["interpolating"])
    assert max(_segment_spread(*slerp, anim.times)) < SLERP_FLAT
    assert max(_segment_spread(*euler, anim.times)) > EULER_VARIES


def test_junctions_tell_c0_from_c1():
    keys = [{"time": float(i), "location": [float(i), float(i % 2), 0.0]} for i in range(4)]
    base = {"format": "canned-animation", "version": 1, "name": "zigzag", "keys": keys}
    c1 = core_animation.from_dict(base)  # catmull_rom: C1 everywhere
    c0 = core_animation.from_dict({**base, "position": {"interpolating": "linear"}})
    assert plots.junctions(motion.compile(c1).curves["interpolating"])[1] == []
    kinks = plots.junctions(motion.compile(c0).curves["interpolating"])[1]
    assert [j.time for j in kinks] == [1.0, 2.0]


def test_control_polygon_shares_piece_ends():
    data = plots.plot_data(_animation("figure_eight"))  # the sheet draws the polygons the motion gives (as the guides)
    np.testing.assert_array_equal(data.polygons["interpolating"], splines.control_polygon(data.curves["interpolating"]))
    curve = motion.compile(_animation("figure_eight")).curves["interpolating"]
    polygon = splines.control_polygon(curve)
    cp = curve.control_points
    assert polygon.shape == (3 * cp.shape[0] + 1, 3)
    np.testing.assert_array_equal(polygon[::3], np.concatenate([cp[:, 0], cp[-1:, 3]]))
    np.testing.assert_array_equal(polygon[1::3], cp[:, 1])
    np.testing.assert_array_equal(polygon[2::3], cp[:, 2])


def test_control_polygon_of_one_bezier_is_its_control_points():
    keys = [{"time": float(i), "location": [float(i), float(i % 2), 0.0]} for i in range(5)]
    data = {"format": "canned-animation", "version": 1, "name": "one_bezier", "keys": keys}
    data["position"] = {"approximating": "bezier"}
    curve = motion.compile(core_animation.from_dict(data)).curves["approximating"]
    assert isinstance(curve, splines.BezierCurve)
    np.testing.assert_array_equal(splines.control_polygon(curve), curve.control_points)


def test_a_flat_path_is_shown_in_its_own_plane_once_per_variant():
    """The bouncing ball has y = 0 throughout: no panel looks at it from above (a bare line); both show x–z."""
    data = plots.plot_data(_animation("bouncing_ball"))
    assert plots.flat_axes(data) == [1]
    views = plots.sheet_views(data)
    assert [v.plane for v in views] == ["xz", "xz"]
    assert [v.variants for v in views] == [("interpolating",), ("approximating",)]
    assert [v.options["reference"] for v in views] == [("approximating",), ("interpolating",)]
    assert "y = 0 m throughout" in views[0].options["title"]


def test_a_path_with_depth_keeps_the_views_from_above_and_the_side():
    data = plots.plot_data(_animation("figure_eight"))
    assert plots.flat_axes(data) == []
    assert [(v.plane, v.variants) for v in plots.sheet_views(data)] == [("xy", plots.VARIANTS), ("xz", plots.VARIANTS)]


def test_keys_that_meet_in_a_view_share_one_label():
    """The figure-eight's seam (key 8 = key 0) and key 4 are all at the crossing from above, 1 m apart in z."""
    data = plots.plot_data(_animation("figure_eight"))
    above = {text: (x, y) for x, y, text, _ in plots.key_labels(data, "xy")}
    assert sorted(above) == ["0 = 8, 4", "1", "2", "3", "5", "6", "7"]
    np.testing.assert_allclose(above["0 = 8, 4"], (0.0, 0.0), atol=1e-9)
    side = [text for _, _, text, _ in plots.key_labels(data, "xz")]
    assert "0 = 8" in side and "4" in side
    crossing = next(offset for _, _, text, offset in plots.key_labels(data, "xy") if text == "0 = 8, 4")
    assert crossing[0] == 0  # straight above or below the crossing, between the arms of the eight


def test_the_sheet_of_a_flat_path_keeps_its_size(tmp_path):
    path = plots.plot_sheet(_animation("bouncing_ball"), tmp_path / "b.plots.png", dpi=DPI)
    with Image.open(path) as im:
        assert im.size == (round(plots.SHEET_SIZE[0] * DPI), round(plots.SHEET_SIZE[1] * DPI))


# --------------------------------------------------------------------------------------------------------------------
# follow_path: the avatar's axes along the path, and the path's turning rate

FOLLOW_PATH = sorted(n for n in library.SHIPPED if _animation(n).rotation_mode == "follow_path")
FRAME_GIDS = {f"frame-{name}" for name, _ in plots.FRAME_AXES}
FORWARD_TOL_DEG = 0.01  # a drawn forward axis is along the path's velocity (follow_path: by construction)
TURNING_RTOL = 0.01  # the turning rate from the samples' differences against |v × a| / |v|² of the curve


def _frame_collections(ax) -> dict:
    return {c.get_gid(): c for c in ax.collections if c.get_gid() in FRAME_GIDS}


def test_there_are_follow_path_presets_to_draw():
    assert {"crawling_bug", "figure_eight", "loop_the_loop"} <= set(FOLLOW_PATH)


@pytest.mark.parametrize("name", FOLLOW_PATH)
def test_the_path_views_draw_the_avatars_axes_for_follow_path(name):
    animation = _animation(name)
    fig = plots.sheet_figure(animation, dpi=DPI)
    data = plots.plot_data(animation)
    views = plots.sheet_views(data)
    for ax, view in zip(fig.axes[:2], views, strict=True):
        drawn = _frame_collections(ax)
        assert set(drawn) == FRAME_GIDS, name
        points, axes = plots.frame_marks(data, view.variants[0])
        assert len(points) >= plots.FRAME_MARKS // 2
        i, j = plots.PLANES[view.plane]
        for axis_name, _ in plots.FRAME_AXES:
            segments = np.array(drawn[f"frame-{axis_name}"].get_segments())
            assert segments.shape == (len(points), 2, 2)
            np.testing.assert_allclose(segments[:, 0], points[:, [i, j]])  # each starts on the path
            extent = np.ptp(data.samples[view.variants[0]].location[:, [i, j]], axis=0).max()
            want = (plots.FRAME_AXIS_SHARE * extent * axes[axis_name])[:, [i, j]]  # the axis, projected on the view
            np.testing.assert_allclose(segments[:, 1] - segments[:, 0], want, atol=1e-12)
    labels = [t.get_text() for t in fig.axes[4].get_legend().get_texts()]  # the angular speed panel
    assert "the path's turning rate v·κ" in labels


def test_no_axes_are_drawn_without_follow_path():
    fig = plots.sheet_figure(_animation("pendulum"), dpi=DPI)
    assert all(not _frame_collections(ax) for ax in fig.axes)


def test_the_drawn_forward_axis_is_along_the_path():
    data = plots.plot_data(_animation("figure_eight"))
    points, axes = plots.frame_marks(data, "interpolating")
    samples = data.samples["interpolating"]
    index = [int(np.argmin(np.linalg.norm(samples.location - p, axis=1))) for p in points]
    velocity = data.curves["interpolating"].velocity(samples.time[index])
    direction = velocity / np.linalg.norm(velocity, axis=1)[:, None]
    angle = np.degrees(np.arccos(np.clip(np.sum(axes["forward"] * direction, axis=1), -1, 1)))
    assert angle.max() <= FORWARD_TOL_DEG
    np.testing.assert_allclose(np.cross(axes["up"], axes["forward"]), axes["side"], atol=1e-12)
    np.testing.assert_allclose(np.sum(axes["up"] * axes["forward"], axis=1), 0, atol=1e-12)


def test_turning_rate_is_the_curves_own():
    data = plots.plot_data(_animation("loop_the_loop"))
    t, rate = plots.turning_rate(data.samples["interpolating"])
    moving = t < data.animation.times[-1]
    curve = data.curves["interpolating"]
    v, a = curve.velocity(t[moving]), curve.acceleration(t[moving])
    exact = np.degrees(np.linalg.norm(np.cross(v, a), axis=1) / np.sum(v * v, axis=1))
    assert np.abs(rate[moving] - exact).max() <= TURNING_RTOL * exact.max()


def test_a_preset_with_the_artists_curves_says_so():
    """The interpolating path of a preset whose curves give the location is the artist's, not the keys' family."""
    data = {
        "format": "canned-animation",
        "version": 3,
        "name": "artist",
        "keys": [{"time": 0.0, "location": [0, 0, 0]}, {"time": 1.0, "location": [1, 0, 0]}],
        "curves": {
            "rotation_mode": "XYZ",
            "location": [{"keys": [{"time": 0.0, "value": 0.0}, {"time": 1.0, "value": 1.0}]}]
            + [{"keys": [{"time": 0.0, "value": 0.0}]}] * 2,
        },
    }
    artist = core_animation.from_dict(data)
    assert plots.family_label(artist, "interpolating") == "the artist's curves"
    assert plots.family_label(artist, "approximating") == "bspline"


def test_a_timeline_says_its_paths_are_the_composed_clips():
    hover_spin = core_animation.load(core_animation.shipped_presets_dir() / "hover_spin.json")
    assert {plots.family_label(hover_spin, v) for v in core_animation.VARIANTS} == {"the composed clips"}
