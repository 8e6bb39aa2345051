"""The plot sheet of a canned animation (``NAME.plots.png``) and the drawing helpers the concept figures share.

matplotlib (Agg, no pyplot, no bpy) is imported inside the functions, so importing this module is free. Nothing is
computed here: every line is the core's samples (:func:`canned_animations.core.animation.sample`, taken finer than the
frame rate), the core's curves (control points, junctions) and the core's diagnostics
(:func:`~canned_animations.core.rotations.angular_velocity`, :func:`~canned_animations.core.animation.key_distances`).
Speeds are the samples' finite differences at the interval midpoints, like the angular speed.

Colours are :data:`canned_animations.viz.COLOURS` (the viewport guides use the same).
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np

from ..core import animation as core_animation
from ..core import motion as core_motion
from ..core import rotations
from ..core.fileio import atomic_output
from ..formats import integrity
from . import hex_colour

VARIANTS = core_animation.VARIANTS
#: Samples per frame for the plotted lines (smooth at any speed; C0 kinks show as steps in the speed).
OVERSAMPLE = 8
#: A junction is C1 when its velocity jumps by less than this share of the curve's fastest key-to-key speed.
C1_TOLERANCE = 1e-6
#: Keys are labelled with their index on the path plots up to this many keys (beyond, the labels only clutter).
MAX_KEY_LABELS = 16
#: Below this angular speed (°/s) everywhere the avatar does not turn and the plot says so.
STILL_DEG_PER_S = 1e-3
#: More keys than this and the plots mark them lightly (see ``PlotData.dense``).
DENSE_KEYS = 40
SHEET_SIZE = (12.0, 14.0)  # inches; the PNG is SHEET_SIZE * dpi pixels
TITLE_LINE = 118  # characters of the sheet's title on one line (13 pt across SHEET_SIZE[0]); longer: two lines
DEFAULT_DPI = 90
PLANES = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}
VIEW_NAMES = {"xy": "from above (x–y)", "xz": "from the side (x–z)", "yz": "from the front (y–z)"}
#: An axis along which the path spans less than this share of its largest extent is flat: a view showing it would be
#: (almost) a line, so the sheet shows the path's own plane instead (see :func:`sheet_views`).
FLAT_SHARE = 0.02
#: Keys whose labels would land closer than this share of the view's extent are labelled together ("0 = 8, 4").
LABEL_MERGE_SHARE = 0.02
#: Keys closer than this (metres) are the same point ("0 = 8": a loop's seam); farther apart only their views meet.
SAME_POINT = 1e-6
#: Where a key's label may sit, in points from the key, in order of preference (up-right first).
LABEL_OFFSETS = ((4, 4), (0, 8), (-4, 4), (4, -4), (0, -8), (-4, -4), (8, 0), (-8, 0))
COMPONENT_STYLES = ("-", "--", ":")  # x, y, z
#: With rotation follow_path the path views draw the avatar's axes (the path's frame, with any key offsets) at about
#: this many places along the path, each axis this share of the view's extent long.
FRAME_MARKS = 20
FRAME_AXIS_SHARE = 0.06
#: The three axes drawn, in draw_frame's colours (forward red, side green, up blue: x, y, z for forward_axis X).
FRAME_AXES = (("forward", "#d62728"), ("side", "#2ca02c"), ("up", "#1f77b4"))


# --------------------------------------------------------------------------------------------------------------------
# Data for the plots (all from the core)


@dataclasses.dataclass(frozen=True)
class PlotData:
    """What a sheet shows of one animation: fine samples, the two location curves, their control polygons and the
    key distances."""

    animation: core_animation.Animation
    samples: dict  # variant -> Samples at fps * oversample
    curves: dict  # variant -> CubicBezierChain | BezierCurve
    polygons: dict  # variant -> (k, 3) control points
    distances: dict  # variant -> (n,) metres

    @property
    def keys(self) -> np.ndarray:
        return np.array([k.location for k in self.animation.keys])

    @property
    def dense(self) -> bool:
        """Too many keys to mark each one (smaller dots, no key-time lines, only the C0 junctions marked)."""
        return len(self.animation.keys) > DENSE_KEYS


def plot_data(motion: core_motion.Motion | core_animation.Animation, *, oversample: int = OVERSAMPLE) -> PlotData:
    """Sample ``motion`` (an animation is compiled here) ``oversample`` times per frame and gather its curves,
    control polygons and key distances."""
    if isinstance(oversample, bool) or not isinstance(oversample, int) or oversample < 1:
        raise ValueError(f"oversample must be a positive integer, got {oversample!r}")
    motion = core_motion.of(motion)
    return PlotData(
        animation=motion.animation,
        samples=motion.sample_frames(fps=motion.animation.fps * oversample),
        curves=motion.curves,
        polygons=motion.control_polygons(),
        distances=motion.key_distances(),
    )


def midpoint_velocity(samples) -> tuple[np.ndarray, np.ndarray]:
    """``(t_mid, Δlocation / Δt)`` of a sampled series: the velocity ``(m-1, 3)`` at each interval's midpoint."""
    dt = np.diff(samples.time)
    return samples.time[:-1] + dt / 2, np.diff(samples.location, axis=0) / dt[:, None]


def midpoint_speed(samples) -> tuple[np.ndarray, np.ndarray]:
    """``(t_mid, |Δlocation| / Δt)`` of a sampled series: the speed at each interval's midpoint."""
    t, v = midpoint_velocity(samples)
    return t, np.linalg.norm(v, axis=1)


def angular_speed(samples) -> tuple[np.ndarray, np.ndarray]:
    """``(t_mid, |ω|)`` in degrees per second, from :func:`rotations.angular_velocity` of the samples."""
    dt = np.diff(samples.time)
    omega = rotations.angular_velocity(samples.rotation, dt)
    return samples.time[:-1] + dt / 2, np.degrees(np.linalg.norm(omega, axis=1))


def turning_rate(samples) -> tuple[np.ndarray, np.ndarray]:
    """``(t, v κ)`` in degrees per second: how fast the direction of travel turns, from the samples alone (the angle
    between the directions of consecutive intervals over the time between their midpoints; NaN where it rests). A
    rotation-minimising frame turns at exactly this rate."""
    t_mid, velocity = midpoint_velocity(samples)
    speed = np.linalg.norm(velocity, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        direction = velocity / speed[:, None]
        angle = 2 * np.arctan2(
            np.linalg.norm(direction[1:] - direction[:-1], axis=1),
            np.linalg.norm(direction[1:] + direction[:-1], axis=1),
        )
    angle[(speed[1:] == 0) | (speed[:-1] == 0)] = np.nan
    return (t_mid[1:] + t_mid[:-1]) / 2, np.degrees(angle / np.diff(t_mid))


def frame_marks(data: PlotData, variant: str = "interpolating", *, marks: int = FRAME_MARKS):
    """``(points (k, 3), axes {"forward" | "side" | "up": (k, 3) unit vectors})``: the avatar's own axes at about
    ``marks`` samples spread evenly in time over the clip. forward is the ``follow_path`` forward axis (local +Y
    without follow_path), up the avatar's up (local +Z; +Y when forward is ±Z), side = up × forward (its left)."""
    samples = data.samples[variant]
    index = np.unique(np.linspace(0, len(samples) - 1, max(2, marks)).round().astype(int))
    frame = data.animation.path_frame
    forward_axis, up_axis = frame.local_axes if frame is not None else (np.array([0.0, 1.0, 0.0]), np.eye(3)[2])
    rotation = samples.rotation[index]
    forward = rotations.rotate_vectors(rotation, forward_axis)
    up = rotations.rotate_vectors(rotation, up_axis)
    return samples.location[index], {"forward": forward, "side": np.cross(up, forward), "up": up}


def junctions(curve) -> tuple[list, list]:
    """``(c1, c0)`` junctions of ``curve`` (the core's ``continuity()``), split by :data:`C1_TOLERANCE`."""
    found = curve.continuity()
    cp = np.asarray(curve.control_points)
    scale = float(np.ptp(cp.reshape(-1, cp.shape[-1]), axis=0).max()) / max(curve.end - curve.start, 1e-12)
    limit = C1_TOLERANCE * max(scale, 1e-12)
    return [j for j in found if j.velocity_jump <= limit], [j for j in found if j.velocity_jump > limit]


def with_rotation_mode(animation: core_animation.Animation, mode: str) -> core_animation.Animation:
    """``animation`` with another rotation interpolation (for side-by-side comparisons)."""
    if mode not in rotations.ROTATION_MODES:
        raise ValueError(f"unknown rotation mode {mode!r} (valid: {', '.join(rotations.ROTATION_MODES)})")
    return dataclasses.replace(animation, rotation_mode=mode)


def comparison_mode(mode: str) -> str:
    """The rotation mode to contrast ``mode`` with: naive Euler for slerp, slerp for the others (follow_path is
    compared with its path's turning rate instead: :func:`draw_angular_speed`)."""
    return "euler" if mode == "slerp" else "slerp"


# --------------------------------------------------------------------------------------------------------------------
# Figures


def new_figure(size: tuple[float, float], *, dpi: int = DEFAULT_DPI):
    """A matplotlib ``Figure`` on an Agg canvas (no pyplot: no global state, no display needed)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, path: str | os.PathLike, *, overwrite: bool = False) -> Path:
    """Write ``fig`` as PNG at its own size and dpi, atomically."""
    target = Path(path)
    with atomic_output(target, overwrite=overwrite, verify=integrity.check_png) as tmp:
        fig.savefig(tmp, format="png", dpi=fig.dpi, facecolor="white")
    return target


def plot_sheet(
    motion: core_motion.Motion | core_animation.Animation,
    path: str | os.PathLike,
    *,
    dpi: int = DEFAULT_DPI,
    overwrite: bool = False,
    oversample: int = OVERSAMPLE,
) -> Path:
    """Write the sheet ``NAME.plots.png`` of ``motion`` (an animation is compiled here) to ``path``
    (``SHEET_SIZE * dpi`` pixels): :func:`sheet_figure`."""
    fig = sheet_figure(motion, dpi=dpi, oversample=oversample)
    return save_figure(fig, path, overwrite=overwrite)


def sheet_figure(
    motion: core_motion.Motion | core_animation.Animation, *, dpi: int = DEFAULT_DPI, oversample: int = OVERSAMPLE
):
    """The plot sheet as a matplotlib ``Figure`` (``SHEET_SIZE`` at ``dpi``).

    Rows: the path from above (x–y) and from the side (x–z) with keys and control polygons of both variants (for a
    flat path, its own plane once per variant instead: :func:`sheet_views`), and with rotation ``follow_path`` the
    avatar's axes along the path (:func:`frame_marks`); position against time; speed against time with the key
    times and C0 / C1 junctions; angular speed of the chosen rotation interpolation (against a contrasting one, or
    for follow_path the path's own turning rate) and each key's distance from both curves.
    """
    if isinstance(dpi, bool) or not isinstance(dpi, int) or not 20 <= dpi <= 600:
        raise ValueError(f"dpi must be an integer between 20 and 600, got {dpi!r}")
    data = plot_data(motion, oversample=oversample)
    fig = new_figure(SHEET_SIZE, dpi=dpi)
    grid = fig.add_gridspec(4, 2, height_ratios=(1.5, 1.0, 1.0, 1.0))
    frames = data.animation.path_frame is not None
    for column, view in enumerate(sheet_views(data)):
        ax = fig.add_subplot(grid[0, column])
        draw_path(ax, data, view.plane, variants=view.variants, frames=frames, **view.options)
    draw_position(fig.add_subplot(grid[1, :]), data)
    draw_speed(fig.add_subplot(grid[2, :]), data)
    draw_angular_speed(fig.add_subplot(grid[3, 0]), data)
    draw_key_distances(fig.add_subplot(grid[3, 1]), data)
    fig.suptitle(_title(data.animation), fontsize=13)
    return fig


def family_label(animation: core_animation.Animation, variant: str) -> str:
    """What draws ``variant``'s path: its curve family, the composed clips of a timeline, or the artist's own
    F-curves (format 3) where they give the interpolating location."""
    if animation.timeline is not None:
        return "the composed clips"
    curves = animation.curves
    if variant == "interpolating" and curves is not None and curves.given("location"):
        return "the artist's curves"
    return animation.family(variant)


def _title(animation: core_animation.Animation) -> str:
    loop = {"none": "", "cycle": ", loop"}.get(animation.loop_mode, f", loop {animation.loop_mode}")
    if animation.repeat != 1:
        loop += f" × {animation.repeat}"
    rotation = animation.rotation_mode
    frame = animation.path_frame
    if frame is not None:
        rotation += f" ({frame.frame} frame" + (f", bank {frame.bank:g})" if frame.bank else ")")
    head = (
        f"{animation.name}: {len(animation.keys)} keys over {animation.duration:.2f} s at {animation.fps:g} fps{loop}"
    )
    through = family_label(animation, "interpolating")
    tail = f"{through} (through the keys) / {animation.approximating} (near them), rotation {rotation}"
    joint = "\n" if len(head) + 3 + len(tail) > TITLE_LINE else " — "  # a long title on two lines, not cut at the edges
    return head + joint + tail


@dataclasses.dataclass(frozen=True)
class PathView:
    """One path panel of the sheet: a plane, the variants drawn in colour and the rest of :func:`draw_path`'s
    keywords (title, reference, legend)."""

    plane: str
    variants: tuple
    options: dict


def path_extents(data: PlotData) -> np.ndarray:
    """``(3,)`` metres the path spans along x, y, z (both variants' samples and the keys)."""
    points = np.concatenate([data.keys] + [s.location for s in data.samples.values()])
    return np.ptp(points, axis=0)


def flat_axes(data: PlotData) -> list[int]:
    """The axes (0, 1, 2) along which the path spans less than :data:`FLAT_SHARE` of its largest extent."""
    extents = path_extents(data)
    return [axis for axis in range(3) if extents[axis] <= FLAT_SHARE * max(float(extents.max()), 1e-12)]


def sheet_views(data: PlotData) -> list[PathView]:
    """The sheet's two path panels.

    A path with extent along all three axes: from above (x–y) and from the side (x–z), both variants in each. A flat
    path (:func:`flat_axes`; the bouncing ball has y = 0 throughout) would leave a view showing the flat axis a bare
    line, so both panels show the path's own plane (its two widest axes), one variant in colour each with the other
    thin grey behind: the curves and their control polygons apart, and the flat axis named in the titles.
    """
    flat = flat_axes(data)
    if not flat:
        return [
            PathView("xy", VARIANTS, {"legend": True}),
            PathView("xz", VARIANTS, {"legend": False}),
        ]
    extents = path_extents(data)
    widest = sorted(sorted(range(3), key=lambda axis: -extents[axis])[:2])
    plane = "".join("xyz"[axis] for axis in widest)
    note = _flat_note(data, flat)
    views = []
    for k, variant in enumerate(VARIANTS):
        other = tuple(v for v in VARIANTS if v != variant)
        title = f"{VIEW_NAMES[plane]}: {variant} ({family_label(data.animation, variant)})"
        title += f"\n{note}" if k == 0 else "\n(thin grey: the other curve, for comparison)"
        views.append(PathView(plane, (variant,), {"reference": other, "title": title, "legend": True}))
    return views


def _flat_note(data: PlotData, flat: list[int]) -> str:
    """ "(y = 0 m throughout: from above or from the front, the path is a line)" and the like (first panel's title)."""
    extents = path_extents(data)
    exact = all(extents[axis] < SAME_POINT for axis in flat)
    if exact:
        what = " and ".join(f"{'xyz'[axis]} = {float(data.keys[0, axis]) + 0.0:.3g} m" for axis in flat) + " throughout"
    else:
        what = " and ".join(f"{'xyz'[axis]} varies by only {extents[axis]:.2g} m" for axis in flat)
    line = "a line" if exact else "almost a line"
    if len(flat) > 1:
        return f"({what}: the path is {'a straight line' if exact else 'almost a straight line'})"
    hidden = [VIEW_NAMES[other].split(" (")[0] for other in ("xy", "xz") if flat[0] in PLANES[other]]
    return f"({what}: {' or '.join(hidden)}, the path is {line})"


def key_labels(data: PlotData, plane: str = "xy", *, variants=VARIANTS) -> list[tuple[float, float, str, tuple]]:
    """``(x, y, text, offset)`` of the key labels of a path view on ``plane``; none beyond :data:`MAX_KEY_LABELS`.

    Keys that meet in the view share one label: "=" joins keys at the same point (a loop's seam: "0 = 8"), "," keys
    only one behind the other ("0 = 8, 4": the figure-eight's crossing from above, 1 m apart in z). Each label sits on
    the side of its key (:data:`LABEL_OFFSETS`) farthest from the drawn curves.
    """
    keys = data.keys
    if len(keys) > MAX_KEY_LABELS:
        return []
    i, j = PLANES[plane]
    flat = keys[:, [i, j]]
    curves = np.concatenate([data.samples[v].location[:, [i, j]] for v in variants] + [flat])
    extent = max(float(np.ptp(curves, axis=0).max()), 1e-9)
    groups: list[list[int]] = []
    for index, point in enumerate(flat):
        for group in groups:
            if np.linalg.norm(flat[group[0]] - point) <= LABEL_MERGE_SHARE * extent:
                group.append(index)
                break
        else:
            groups.append([index])
    labels = []
    for group in groups:
        same: list[list[int]] = []
        for index in group:
            for points in same:
                if np.linalg.norm(keys[points[0]] - keys[index]) <= SAME_POINT:
                    points.append(index)
                    break
            else:
                same.append([index])
        text = ", ".join(" = ".join(str(index) for index in points) for points in same)
        x, y = (float(c) for c in flat[group[0]])
        labels.append((x, y, text, _label_offset(np.array([x, y]), curves, extent)))
    return labels


def _label_offset(point: np.ndarray, curves: np.ndarray, extent: float) -> tuple:
    """The first of :data:`LABEL_OFFSETS` (read as data directions) whose spot is clearest of the curves."""
    reach = 0.05 * extent
    best, clearance = LABEL_OFFSETS[0], -1.0
    for offset in LABEL_OFFSETS:
        direction = np.array(offset, dtype=float) / np.hypot(*offset)
        spot = point + reach * direction
        gap = float(np.min(np.linalg.norm(curves - spot, axis=1)))
        if gap > clearance + 0.01 * extent:  # a clearly better spot; near-ties keep the earlier (preferred) one
            best, clearance = offset, gap
    return best


# --------------------------------------------------------------------------------------------------------------------
# Axes helpers (shared with blender_scripts/make_figures.py)


def draw_path(
    ax,
    data: PlotData,
    plane: str = "xy",
    *,
    variants=VARIANTS,
    reference=(),
    control=True,
    legend=True,
    title=None,
    frames=False,
) -> None:
    """The paths of ``variants`` projected on ``plane`` ("xy", "xz", "yz"), their control polygons and the keys
    (labelled by :func:`key_labels`); the ``reference`` variants thin grey behind them. ``frames``: the avatar's
    forward, side and up axes along the first of ``variants`` (:func:`draw_frame_marks`)."""
    if plane not in PLANES:
        raise ValueError(f"plane must be one of {', '.join(PLANES)}, got {plane!r}")
    i, j = PLANES[plane]
    for variant in variants:
        family = family_label(data.animation, variant)
        loc = data.samples[variant].location
        ax.plot(loc[:, i], loc[:, j], color=hex_colour(variant), lw=2.0, label=f"{variant} ({family})", zorder=3)
        if control:
            cp = data.polygons[variant]
            ax.plot(cp[:, i], cp[:, j], color=hex_colour(variant), lw=0.8, ls="--", alpha=0.55, zorder=2)
            ax.plot(cp[:, i], cp[:, j], "s", color=hex_colour(variant), ms=3.0, alpha=0.55, zorder=2)
    for variant in reference:  # after the coloured curves in the legend, behind them in the picture
        loc = data.samples[variant].location
        ax.plot(loc[:, i], loc[:, j], color="0.6", lw=1.0, label=f"{variant} (for comparison)", zorder=1)
    keys = data.keys
    ax.plot(keys[:, i], keys[:, j], "o", color=hex_colour("keys"), ms=2 if data.dense else 5, label="keys", zorder=4)
    if frames and variants:
        draw_frame_marks(ax, data, plane, variant=variants[0])
    for x, y, text, (dx, dy) in key_labels(data, plane, variants=tuple(variants) + tuple(reference)):
        if dx == 0:  # straight above or below: a long label ("0 = 8, 4") goes higher to clear curves beside the key
            dy = float(np.copysign(max(abs(dy), 2.0 * len(text)), dy))
        ha = "left" if dx > 0 else "right" if dx < 0 else "center"
        va = "bottom" if dy > 0 else "top" if dy < 0 else "center"
        box = dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.75) if "," in text else None
        ax.annotate(
            text, (x, y), xytext=(dx, dy), textcoords="offset points", fontsize=8, ha=ha, va=va, bbox=box, zorder=5
        )
    ax.set_xlabel(f"{'xyz'[i]} (m)")
    ax.set_ylabel(f"{'xyz'[j]} (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(VIEW_NAMES[plane] if title is None else title)
    ax.grid(alpha=0.3)
    if legend:
        ax.plot([], [], "s--", color=hex_colour("control"), ms=3, lw=0.8, label="control polygons")
        ax.legend(fontsize=8, loc="best")


def draw_frame_marks(ax, data: PlotData, plane: str = "xy", *, variant: str = "interpolating") -> list:
    """The avatar's axes (:func:`frame_marks`) projected on ``plane`` as short lines from the path, one colour per
    axis (:data:`FRAME_AXES`), each :data:`FRAME_AXIS_SHARE` of the view's extent long (an axis across the view
    looks shorter). Returns the three ``LineCollection``\\s, ``gid`` ``"frame-forward"`` and so on."""
    from matplotlib.collections import LineCollection

    i, j = PLANES[plane]
    points, axes = frame_marks(data, variant)
    extent = max(float(np.ptp(data.samples[variant].location[:, [i, j]], axis=0).max()), 1e-9)
    length = FRAME_AXIS_SHARE * extent
    drawn = []
    for name, colour in FRAME_AXES:
        ends = points + length * axes[name]
        segments = np.stack([points[:, [i, j]], ends[:, [i, j]]], axis=1)
        lines = LineCollection(segments, colors=colour, linewidths=1.3, zorder=3.5, label=f"avatar's {name} axis")
        lines.set_gid(f"frame-{name}")
        ax.add_collection(lines)
        drawn.append(lines)
    return drawn


def mark_key_times(ax, data: PlotData) -> None:
    """Thin vertical lines at the key times (none when the keys are dense)."""
    for t in () if data.dense else data.animation.times:
        ax.axvline(t, color=hex_colour("control"), lw=0.6, alpha=0.5, zorder=0)


def draw_position(ax, data: PlotData, *, variants=VARIANTS) -> None:
    """x, y, z against time for both variants (line style per component, colour per variant), keys marked."""
    mark_key_times(ax, data)
    for variant in variants:
        s = data.samples[variant]
        for c, style in enumerate(COMPONENT_STYLES):
            ax.plot(s.time, s.location[:, c], style, color=hex_colour(variant), lw=1.4)
    for c, style in enumerate(COMPONENT_STYLES):
        ax.plot(data.animation.times, data.keys[:, c], "o", color=hex_colour("keys"), ms=1.5 if data.dense else 3)
        ax.plot([], [], style, color="black", label="xyz"[c])
    for variant in variants:
        ax.plot([], [], color=hex_colour(variant), lw=3, label=variant)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("position (m)")
    ax.set_title("position against time (dots: the keys)")
    ax.legend(fontsize=8, ncol=5, loc="best")
    ax.grid(alpha=0.3)


def draw_speed(ax, data: PlotData, *, variants=VARIANTS, junction_marks=True) -> None:
    """Speed against time per variant; junction marks: ○ C1 (velocity continuous), ✕ C0 (velocity jumps)."""
    mark_key_times(ax, data)
    top = 0.0
    for variant in variants:
        t, v = midpoint_speed(data.samples[variant])
        top = max(top, float(v.max()))
        ax.plot(t, v, color=hex_colour(variant), lw=1.6, label=variant)
        if not junction_marks or data.animation.constant_speed:
            continue
        c1, c0 = junctions(data.curves[variant])
        marks = [(c0, "X", hex_colour("c0"))] + ([] if data.dense else [(c1, "o", hex_colour(variant))])
        for found, marker, colour in marks:
            if found:
                times = np.array([j.time for j in found])
                ax.plot(
                    times, np.interp(times, t, v), marker, color=colour, ms=6, mfc="none" if marker == "o" else colour
                )
    ax.plot([], [], "o", color="black", mfc="none", label="C1 junction")
    ax.plot([], [], "X", color=hex_colour("c0"), label="C0 junction (velocity jumps)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("speed (m/s)")
    ax.set_title("speed against time (grey lines: key times)")
    ax.set_ylim(0, max(top * 1.25, 1e-3))  # room for the legend above the lines
    ax.legend(fontsize=8, ncol=4, loc="best")
    ax.grid(alpha=0.3)


def draw_angular_speed(ax, data: PlotData, *, compare: str | None = "auto") -> None:
    """|ω| against time for the animation's rotation mode; ``compare`` ("auto", a mode or None) adds another mode
    dashed. slerp is constant within each key segment; Euler interpolation is not."""
    mark_key_times(ax, data)
    mode = data.animation.rotation_mode
    t, w = angular_speed(data.samples["interpolating"])
    ax.plot(t, w, color="black", lw=1.8, label=f"{mode} (this preset)")
    other = comparison_mode(mode) if compare == "auto" else compare
    if mode == "follow_path" and compare == "auto":  # the keys are offsets in the path's frame: compare the path
        tt, turn = turning_rate(data.samples["interpolating"])
        ax.plot(tt, turn, "--", color=hex_colour("handles"), lw=1.4, label="the path's turning rate v·κ")
        other = None
    if other and other != mode:
        fps = data.samples["interpolating"].fps
        alt = core_motion.sample(with_rotation_mode(data.animation, other), fps=fps)["interpolating"]
        ta, wa = angular_speed(alt)
        ax.plot(ta, wa, "--", color=hex_colour("handles"), lw=1.4, label=f"{other} (for comparison)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("angular speed (°/s)")
    ax.set_title("angular speed |ω| against time")
    if w.max() < STILL_DEG_PER_S:
        ax.text(0.5, 0.5, "no rotation", transform=ax.transAxes, ha="center", va="center", color="0.4")
    ax.set_ylim(0, max(float(w.max()) * 1.1, 1.0))
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)


def draw_key_distances(ax, data: PlotData) -> None:
    """Bars: each key's distance from each variant's curve at the key's time (0: the curve passes through)."""
    n = len(data.animation.keys)
    index = np.arange(n)
    width = 0.4
    for k, variant in enumerate(VARIANTS):
        d = data.distances[variant]
        label = f"{variant} (largest {d.max():.3g} m)"
        ax.bar(index + (k - 0.5) * width, d, width, color=hex_colour(variant), label=label)
    ax.set_xlabel("key")
    ax.set_ylabel("distance from the curve (m)")
    ax.set_title("each key's distance from the curve at its time")
    ax.set_xticks(index[:: max(1, -(-n // MAX_KEY_LABELS))])
    ax.set_ylim(0, max(max(float(d.max()) for d in data.distances.values()) * 1.3, 1e-3))  # room for the legend
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3, axis="y")


def draw_frame(ax3d, q, *, origin=(0.0, 0.0, 0.0), length: float = 1.0, labels=("x", "y", "z"), alpha=1.0, lw=2.0):
    """The body axes of the rotation ``q`` (wxyz) as three arrows on a 3-D axes (red, green, blue for x, y, z)."""
    m = rotations.to_matrix(np.asarray(q, dtype=float))
    for axis, colour, label in zip(range(3), ("#d62728", "#2ca02c", "#1f77b4"), labels, strict=True):
        direction = m[:, axis] * length
        ax3d.quiver(*origin, *direction, color=colour, alpha=alpha, lw=lw, arrow_length_ratio=0.12)
        if label:
            ax3d.text(*(np.add(origin, direction * 1.12)), label, color=colour, fontsize=9, alpha=alpha)
