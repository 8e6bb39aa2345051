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
from ..core import rotations
from ..core.fileio import atomic_output
from ..core.splines import control_polygon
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
DEFAULT_DPI = 90
PLANES = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}
COMPONENT_STYLES = ("-", "--", ":")  # x, y, z


# --------------------------------------------------------------------------------------------------------------------
# Data for the plots (all from the core)


@dataclasses.dataclass(frozen=True)
class PlotData:
    """What a sheet shows of one animation: fine samples, the two location curves and the key distances."""

    animation: core_animation.Animation
    samples: dict  # variant -> Samples at fps * oversample
    curves: dict  # variant -> CubicBezierChain | BezierCurve
    distances: dict  # variant -> (n,) metres

    @property
    def keys(self) -> np.ndarray:
        return np.array([k.location for k in self.animation.keys])

    @property
    def dense(self) -> bool:
        """Too many keys to mark each one (smaller dots, no key-time lines, only the C0 junctions marked)."""
        return len(self.animation.keys) > DENSE_KEYS


def plot_data(animation: core_animation.Animation, *, oversample: int = OVERSAMPLE) -> PlotData:
    """Sample ``animation`` ``oversample`` times per frame and gather its curves and key distances."""
    if isinstance(oversample, bool) or not isinstance(oversample, int) or oversample < 1:
        raise ValueError(f"oversample must be a positive integer, got {oversample!r}")
    return PlotData(
        animation=animation,
        samples=core_animation.sample(animation, fps=animation.fps * oversample),
        curves=core_animation.position_curves(animation),
        distances=core_animation.key_distances(animation),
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
    """The rotation mode to contrast ``mode`` with: naive Euler for slerp, slerp for the others."""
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
    with atomic_output(target, overwrite=overwrite) as tmp:
        fig.savefig(tmp, format="png", dpi=fig.dpi, facecolor="white")
    return target


def plot_sheet(
    animation: core_animation.Animation,
    path: str | os.PathLike,
    *,
    dpi: int = DEFAULT_DPI,
    overwrite: bool = False,
    oversample: int = OVERSAMPLE,
) -> Path:
    """Write the sheet ``NAME.plots.png`` of ``animation`` to ``path`` (``SHEET_SIZE * dpi`` pixels).

    Rows: the path from above (x–y) and from the side (x–z) with keys and control polygons of both variants;
    position against time; speed against time with the key times and C0 / C1 junctions; angular speed of the
    chosen rotation interpolation (against a contrasting one) and each key's distance from both curves.
    """
    if isinstance(dpi, bool) or not isinstance(dpi, int) or not 20 <= dpi <= 600:
        raise ValueError(f"dpi must be an integer between 20 and 600, got {dpi!r}")
    data = plot_data(animation, oversample=oversample)
    fig = new_figure(SHEET_SIZE, dpi=dpi)
    grid = fig.add_gridspec(4, 2, height_ratios=(1.5, 1.0, 1.0, 1.0))
    draw_path(fig.add_subplot(grid[0, 0]), data, "xy")
    draw_path(fig.add_subplot(grid[0, 1]), data, "xz", legend=False)
    draw_position(fig.add_subplot(grid[1, :]), data)
    draw_speed(fig.add_subplot(grid[2, :]), data)
    draw_angular_speed(fig.add_subplot(grid[3, 0]), data)
    draw_key_distances(fig.add_subplot(grid[3, 1]), data)
    fig.suptitle(_title(animation), fontsize=13)
    return save_figure(fig, path, overwrite=overwrite)


def _title(animation: core_animation.Animation) -> str:
    loop = ", loop" if animation.loop else ""
    return (
        f"{animation.name}: {len(animation.keys)} keys over {animation.duration:.2f} s at {animation.fps:g} fps{loop}"
        f" — {animation.interpolating} (through the keys) / {animation.approximating} (near them),"
        f" rotation {animation.rotation_mode}"
    )


# --------------------------------------------------------------------------------------------------------------------
# Axes helpers (shared with blender_scripts/make_figures.py)


def draw_path(ax, data: PlotData, plane: str = "xy", *, variants=VARIANTS, control=True, legend=True) -> None:
    """Both paths projected on ``plane`` ("xy", "xz", "yz"), their control polygons and the keys."""
    if plane not in PLANES:
        raise ValueError(f"plane must be one of {', '.join(PLANES)}, got {plane!r}")
    i, j = PLANES[plane]
    for variant in variants:
        family = data.animation.family(variant)
        loc = data.samples[variant].location
        ax.plot(loc[:, i], loc[:, j], color=hex_colour(variant), lw=2.0, label=f"{variant} ({family})", zorder=3)
        if control:
            cp = control_polygon(data.curves[variant])
            ax.plot(cp[:, i], cp[:, j], color=hex_colour(variant), lw=0.8, ls="--", alpha=0.55, zorder=2)
            ax.plot(cp[:, i], cp[:, j], "s", color=hex_colour(variant), ms=3.0, alpha=0.55, zorder=2)
    keys = data.keys
    ax.plot(keys[:, i], keys[:, j], "o", color=hex_colour("keys"), ms=2 if data.dense else 5, label="keys", zorder=4)
    if len(keys) <= MAX_KEY_LABELS:
        for index, key in enumerate(keys[: -1 if data.animation.loop else None]):
            ax.annotate(str(index), (key[i], key[j]), xytext=(4, 4), textcoords="offset points", fontsize=8)
    ax.set_xlabel(f"{'xyz'[i]} (m)")
    ax.set_ylabel(f"{'xyz'[j]} (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title({"xy": "from above (x–y)", "xz": "from the side (x–z)", "yz": "from the front (y–z)"}[plane])
    ax.grid(alpha=0.3)
    if legend:
        ax.plot([], [], "s--", color=hex_colour("control"), ms=3, lw=0.8, label="control polygons")
        ax.legend(fontsize=8, loc="best")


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
    if other and other != mode:
        fps = data.samples["interpolating"].fps
        alt = core_animation.sample(with_rotation_mode(data.animation, other), fps=fps)["interpolating"]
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
