"""Draw the pictures of docs/concepts.md into docs/figures/*.png (matplotlib; no Blender needed).

    python blender_scripts/make_figures.py [--out-dir docs/figures] [--dpi 110]

Every number comes from the core (curves, samples, rotations); the drawing goes through the helpers of
``canned_animations.viz.plots``, so the figures look like the plot sheets. Existing figures are replaced (they are
generated files); each is written atomically.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the blender binary puts no script folder on sys.path
import bootstrap  # noqa: I001  (first: `import canned_animations` finds addon/, also under the blender binary)

import numpy as np

from canned_animations.core import animation as core_animation
from canned_animations.core import easing, library, rotations
from canned_animations.viz import hex_colour, plots

REPO = Path(__file__).resolve().parents[1]

DEFAULT_DPI = 110
FIGURES: dict[str, Callable] = {}


def figure(name: str):
    """Register a figure function ``f(dpi) -> Figure`` under ``name`` (the PNG's stem)."""

    def register(function):
        FIGURES[name] = function
        return function

    return register


def _preset(name: str) -> core_animation.Animation:
    return core_animation.from_dict(library.shipped_preset(name), source=name)


def _preset_dict(name: str, keys: list[dict], **top) -> core_animation.Animation:
    return core_animation.from_dict({"format": "canned-animation", "version": 1, "name": name, "keys": keys, **top})


# --------------------------------------------------------------------------------------------------------------------
# 1. through the keys or near them


@figure("through_or_near")
def through_or_near(dpi: int):
    data = plots.plot_data(_preset("figure_eight"))
    fig = plots.new_figure((11.0, 4.6), dpi=dpi)
    left, right = fig.subplots(1, 2, width_ratios=(1.6, 1.0))
    plots.draw_path(left, data, "xy")
    left.set_title("figure_eight from above: orange passes through every key, blue only near them")
    plots.draw_key_distances(right, data)
    return fig


# --------------------------------------------------------------------------------------------------------------------
# 2. C0 and C1 junctions


@figure("c0_c1_junctions")
def c0_c1_junctions(dpi: int):
    keys = [{"time": float(t), "location": [float(x), float(y), 0.0]} for t, x, y in [(0, 0, 0), (1, 1, 1), (2, 2, 0)]]
    smooth = plots.plot_data(_preset_dict("smooth", keys, position={"interpolating": "catmull_rom"}))
    kinked = plots.plot_data(_preset_dict("kinked", keys, position={"interpolating": "linear"}))
    fig = plots.new_figure((11.0, 7.0), dpi=dpi)
    axes = fig.subplots(2, 2, height_ratios=(1.3, 1.0))
    for column, (data, label) in enumerate(((smooth, "C1 (catmull_rom)"), (kinked, "C0 (linear)"))):
        plots.draw_path(axes[0, column], data, "xy", variants=("interpolating",))
        cp = data.curves["interpolating"].control_points
        around = np.array([cp[0, 2], cp[0, 3], cp[1, 1]])  # the last handle in, the key, the first handle out
        axes[0, column].plot(*around[:, :2].T, color=hex_colour("c0" if column else "handles"), lw=3, alpha=0.6)
        words = "in a line" if column == 0 else "at an angle"
        axes[0, column].set_title(f"{label}: the control points around key 1 are {words}", fontsize=10)
        _velocity_components(axes[1, column], data, label)
    return fig


def _velocity_components(ax, data, label: str) -> None:
    """vx and vy against time with the junctions marked (the velocity, not just the speed, is what jumps)."""
    t, v = plots.midpoint_velocity(data.samples["interpolating"])
    ax.plot(t, v[:, 0], color=hex_colour("interpolating"), lw=1.8, label="vx")
    ax.plot(t, v[:, 1], "--", color=hex_colour("interpolating"), lw=1.8, label="vy")
    c1, c0 = plots.junctions(data.curves["interpolating"])
    for j in c1:
        ax.axvline(j.time, color=hex_colour("handles"), lw=2, alpha=0.5, label="C1 junction: velocity continuous")
    for j in c0:
        ax.axvline(
            j.time, color=hex_colour("c0"), lw=2, alpha=0.5, label=f"C0 junction: jumps by {j.velocity_jump:.1f} m/s"
        )
    ax.set_xlabel("time (s)")
    ax.set_ylabel("velocity (m/s)")
    ax.set_title(f"{label}: velocity components against time", fontsize=10)
    ax.legend(fontsize=8, loc="lower left")
    ax.grid(alpha=0.3)


# --------------------------------------------------------------------------------------------------------------------
# 3. per-key tangents (format version 2)

#: (time s, x m, z m): uneven times, a peak at key 2 and a flat stretch from key 3 to key 4.
TANGENT_KEYS = ((0.0, 0.0, 0.0), (0.5, 0.8, 0.9), (1.2, 1.8, 1.0), (1.6, 2.4, 0.3), (2.4, 3.6, 0.3), (3.0, 4.4, 0.0))
#: (title, what the keys say, per-key fields by key index)
TANGENT_CASES = (
    ("auto (Catmull-Rom)", "no per-key field", {}),
    ("clamped", 'tangent: "clamped" on every key', {i: {"tangent": "clamped"} for i in range(len(TANGENT_KEYS))}),
    ("corner", 'tangent: "corner" on key 2', {2: {"tangent": "corner"}}),
    # key 3 lands going down and leaves going up (a bounce); its x velocity is its chords' 1.5 m/s
    (
        "broken velocities",
        "key 3: in_velocity [1.5, 0, −3], out_velocity [1.5, 0, 1.5]",
        {3: {"in_velocity": [1.5, 0.0, -3.0], "out_velocity": [1.5, 0.0, 1.5]}},
    ),
)


def _tangent_animation(per_key: dict[int, dict]) -> core_animation.Animation:
    keys = [{"time": t, "location": [x, 0.0, z], **per_key.get(i, {})} for i, (t, x, z) in enumerate(TANGENT_KEYS)]
    return core_animation.from_dict({"format": "canned-animation", "version": 2, "name": "tangents", "keys": keys})


def tangent_overshoot(curve) -> float:
    """How far the curve rises above the highest key (m, 0 when it does not), from the curve at 10,001 times."""
    t = np.linspace(curve.start, curve.end, 10_001)
    top = max(z for _, _, z in TANGENT_KEYS)
    return max(float(curve.position(t)[:, 2].max()) - top, 0.0)


def _draw_handles(ax, curve, plane: str = "xz") -> None:
    """Each key's Hermite handles: a line from the key to the control point on either side of it."""
    i, j = plots.PLANES[plane]
    for piece in np.asarray(curve.control_points):
        for key, handle in ((piece[0], piece[1]), (piece[3], piece[2])):
            ax.plot([key[i], handle[i]], [key[j], handle[j]], color=hex_colour("handles"), lw=1.5, zorder=3.5)
            ax.plot(handle[i], handle[j], "s", color=hex_colour("handles"), ms=3.5, zorder=3.5)


def _mark_junctions(ax, curve, plane: str = "xz") -> str:
    """○ at the C1 junctions, a red ✕ at the C0 ones; returns the C0 ones in words for the title."""
    i, j = plots.PLANES[plane]
    c1, c0 = plots.junctions(curve)
    times = [t for t, _, _ in TANGENT_KEYS]
    for found, marker, colour in ((c1, "o", hex_colour("keys")), (c0, "X", hex_colour("c0"))):
        if found:
            p = curve.position(np.array([junction.time for junction in found]))
            face = "none" if marker == "o" else colour
            ax.plot(p[:, i], p[:, j], marker, color=colour, mfc=face, ms=11, mew=1.3, alpha=0.8, zorder=4.5)
    if not c0:
        return "C1 at every key"
    return "; ".join(f"C0 at key {times.index(j.time)}: velocity jumps {j.velocity_jump:.1f} m/s" for j in c0)


@figure("tangents")
def tangents(dpi: int):
    top = max(z for _, _, z in TANGENT_KEYS)
    auto = plots.plot_data(_tangent_animation({}))
    fig = plots.new_figure((13.0, 6.6), dpi=dpi)
    axes = fig.subplots(2, 2).ravel()
    for ax, (name, how, per_key) in zip(axes, TANGENT_CASES, strict=True):
        data = plots.plot_data(_tangent_animation(per_key)) if per_key else auto
        curve = data.curves["interpolating"]
        if per_key:
            loc = auto.samples["interpolating"].location
            ax.plot(loc[:, 0], loc[:, 2], color="0.6", lw=1.0, zorder=1)
        ax.axhline(top, color=hex_colour("control"), lw=0.9, ls=":", zorder=0)
        plots.draw_path(ax, data, "xz", variants=("interpolating",), control=False, legend=False)
        _draw_handles(ax, curve)
        words = _mark_junctions(ax, curve)
        overshoot = tangent_overshoot(curve)
        ax.set_title(f"{name} — {how}\novershoot {overshoot:.3f} m above the top key; {words}", fontsize=10)
        ax.set_aspect("equal", adjustable="box")  # the limits below, the box fitted to them
        ax.set_xlim(-0.25, 4.65)
        ax.set_ylim(-0.25, 1.3)
    legend = [
        ((), dict(color=hex_colour("interpolating"), lw=2), "path (interpolating)"),
        ((), dict(color="0.6", lw=1), "auto, for comparison"),
        (("s-",), dict(color=hex_colour("handles"), ms=3.5, lw=1.5), "handles (Hermite control points)"),
        (("o",), dict(color=hex_colour("keys"), mfc="none", ms=9), "C1 junction: velocity continuous"),
        (("X",), dict(color=hex_colour("c0"), ms=9), "C0 junction: velocity jumps"),
        ((":",), dict(color=hex_colour("control"), lw=0.9), "height of the top key"),
    ]
    handles = [axes[0].plot([], [], *style, **kw, label=label)[0] for style, kw, label in legend]
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=9)
    times = ", ".join(f"{t:g}" for t, _, _ in TANGENT_KEYS)
    fig.suptitle(f"the same six keys (from the side, x–z; at uneven times {times} s), four tangent choices")
    return fig


# --------------------------------------------------------------------------------------------------------------------
# 4. easing curves

#: More curves in the panels of the families with parameters (the solid one has the defaults): (parameters, style).
EASING_VARIANTS = {
    "back": (({"overshoot": 3.0}, "--"),),
    "elastic": (({"period": 0.6}, "--"), ({"amplitude": 0.5}, ":")),
}


def _blender_words(ease: easing.Easing) -> str:
    if not ease.blender_native:
        return "not in Blender: sampled"
    props = easing.blender_easing(ease, frames=1.0, change=1.0)
    return " ".join(props[name] for name in ("interpolation", "easing") if name in props)


@figure("easings")
def easings(dpi: int):
    """Every kind of core.easing.KINDS: the v1 five in the first row, then two families (in, out, in_out) a row."""
    rows = [list(easing.V1_KINDS)]
    families = list(easing.FAMILIES)
    for a, b in zip(families[::2], families[1::2], strict=True):
        rows.append([f"{family}_{direction}" for family in (a, b) for direction in easing.DIRECTIONS])
    columns = max(len(row) for row in rows)
    fig = plots.new_figure((13.0, 13.0), dpi=dpi)
    axes = fig.subplots(len(rows), columns, sharex=True, sharey=True)
    u = np.linspace(0.0, 1.0, 801)
    colour = hex_colour("interpolating")
    for r, row in enumerate(rows):
        for c in range(columns):
            ax = axes[r, c]
            if c >= len(row):
                ax.set_axis_off()
                continue
            ease = easing.Easing(row[c])
            ax.axhspan(0.0, 1.0, color="0.93", zorder=0)
            defaults = ", ".join(f"{name} {value:g}" for name, value in ease.params.items())
            line = colour if ease.blender_native else hex_colour("c0")
            ax.plot(u, ease(u), color=line, lw=1.8, zorder=3, label=f"{defaults} (default)")
            for params, style in EASING_VARIANTS.get(ease.family, ()):
                words = ", ".join(f"{name} {value:g}" for name, value in params.items())
                ax.plot(u, easing.Easing(ease.kind, **params)(u), style, color="black", lw=1.0, zorder=2, label=words)
            if ease.direction == "in" and ease.family in EASING_VARIANTS:  # the top left is free in the ease-in panel
                ax.legend(fontsize=6.5, loc="upper left", handlelength=1.8, borderpad=0.3, labelspacing=0.2)
            title = ease.kind
            y = ease(u)
            if ease.overshoots:
                title += f"  [{y.min():.2f}, {y.max():.2f}]".replace("-", "−")
            ax.set_title(
                f"{title}\n{_blender_words(ease)}",
                fontsize=8.5,
                color="black" if ease.blender_native else hex_colour("c0"),
            )
            ax.set_xlim(0.0, 1.0)
            ax.set_ylim(-0.45, 1.45)
            ax.set_xticks([0.0, 0.5, 1.0])
            ax.set_yticks([0.0, 0.5, 1.0])
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
    key = axes[0, columns - 1]
    text = (
        "u ↦ easing(u): the segment's\nnormalised time → its progress\n\n"
        "grey band: [0, 1]; back and\nelastic leave it ([min, max]\nin their titles)\n\n"
        "second title line: Blender's\ninterpolation and easing\n\n"
        "black: other parameters\n(legends in the _in panels)"
    )
    key.text(0.02, 0.5, text, transform=key.transAxes, fontsize=8, va="center", ha="left")
    fig.supxlabel("u: time within the segment (0 at its first key, 1 at its second)", fontsize=10)
    fig.supylabel("easing(u): progress from the first key's value (0) to the second's (1)", fontsize=10)
    fig.suptitle("the easing kinds (core.easing.KINDS): progress against the segment's normalised time", fontsize=12)
    return fig


# --------------------------------------------------------------------------------------------------------------------
# 5. Euler angles: the ZXZ sequence, gimbal lock, the long way round


def _axes3d(ax, title: str, *, reach: float = 1.1) -> None:
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_zlim(-reach, reach)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=22, azim=-58)
    ax.set_title(title, fontsize=10)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_zticks([])


@figure("euler_zxz")
def euler_zxz(dpi: int):
    alpha, beta, gamma = np.radians([50.0, 40.0, 70.0])
    steps = [
        ("start: the fixed axes", (0.0, 0.0, 0.0), ("x", "y", "z")),
        ("1. turn α = 50° about z", (alpha, 0.0, 0.0), ("N", "", "z")),
        ("2. turn β = 40° about the new x (N)", (alpha, beta, 0.0), ("N", "", "Z")),
        ("3. turn γ = 70° about the new z (Z)", (alpha, beta, gamma), ("X", "Y", "Z")),
    ]
    fig = plots.new_figure((13.0, 3.9), dpi=dpi)
    previous = rotations.from_zxz(0.0, 0.0, 0.0)
    for i, (title, angles, labels) in enumerate(steps):
        ax = fig.add_subplot(1, 4, i + 1, projection="3d")
        q = rotations.from_zxz(*angles)
        plots.draw_frame(ax, previous, alpha=0.25, labels=("", "", ""), lw=1.0)
        plots.draw_frame(ax, q, labels=labels)
        _axes3d(ax, title)
        previous = q
    fig.suptitle("proper Euler angles z–x′–z″: each turn is about an axis of the already turned body", fontsize=12)
    return fig


@figure("gimbal_lock")
def gimbal_lock(dpi: int):
    fig = plots.new_figure((12.0, 4.4), dpi=dpi)
    grid = fig.add_gridspec(2, 2, height_ratios=(1.0, 0.16))
    ax = fig.add_subplot(grid[0, 0], projection="3d")
    pairs = ((60.0, 0.0), (20.0, 40.0), (-10.0, 70.0))
    frames = [rotations.from_zxz(math.radians(a), 0.0, math.radians(g)) for a, g in pairs]
    for q in frames:
        plots.draw_frame(ax, q, labels=("X", "Y", "Z"), lw=1.5)
    spread = max(math.degrees(float(rotations.angle_between(frames[0], q))) for q in frames)
    _axes3d(ax, "ZXZ at β = 0: the first and last turns are about the same axis;\nonly α + γ matters: one axis is lost")
    # the numbers under the box, in an axes of their own (constrained layout keeps them clear of the 3-D box)
    caption = fig.add_subplot(grid[1, 0])
    caption.set_axis_off()
    angles = ", ".join(f"({a:g}°, {g:g}°)".replace("-", "−") for a, g in pairs)
    (total,) = {a + g for a, g in pairs}
    text = f"β = 0° and (α, γ) = {angles}: α + γ = {total:g}° each time"
    text += f"\n→ one and the same frame (they differ by {spread:.0e}°)"
    caption.text(0.5, 0.5, text, ha="center", va="center", transform=caption.transAxes)
    data = plots.plot_data(_preset("gimbal_lock"))
    right = fig.add_subplot(grid[:, 1])
    plots.draw_angular_speed(right, data, compare="slerp")
    right.set_title(
        "gimbal_lock preset (XYZ, pitch through 90°):\nEuler keys spin up near the lock; slerp turns evenly"
    )
    return fig


@figure("long_way_round")
def long_way_round(dpi: int):
    times = np.array([0.0, 1.0])
    eulers = np.radians([[0.0, 0.0, 1.0], [0.0, 0.0, 359.0]])
    t = np.linspace(0.0, 1.0, 201)
    naive = rotations.euler_keys_lerp(times, eulers, t)
    q0, q1 = rotations.from_euler(eulers[0]), rotations.from_euler(eulers[1])
    short = rotations.slerp(q0, q1, t)
    heading_naive = np.degrees(naive[:, 2])
    heading_slerp = np.degrees(rotations.to_euler(short)[:, 2])
    fig = plots.new_figure((11.0, 4.4), dpi=dpi)
    left, right = fig.subplots(1, 2, width_ratios=(1.4, 1.0))
    left.plot(t, heading_naive, color="black", lw=2, label="Euler angles lerped: 1° → 359° (358° of turning)")
    left.plot(t, heading_slerp, color=hex_colour("handles"), lw=2, label="slerp: 1° → −1° (2° of turning)")
    left.set_xlabel("time (s)")
    left.set_ylabel("z angle (°)")
    left.set_title("the same two keys, two ways between them")
    left.legend(fontsize=8, loc="center right")
    left.grid(alpha=0.3)
    ring = np.linspace(0, 2 * np.pi, 200)
    right.plot(np.cos(ring), np.sin(ring), color="0.8")
    x = np.array([1.0, 0.0, 0.0])
    for k in range(0, 201, 20):
        for series, colour, r in ((rotations.from_euler(naive), "black", 1.0), (short, hex_colour("handles"), 0.6)):
            d = rotations.rotate_vectors(series[k], x)
            right.annotate("", xy=(r * d[0], r * d[1]), xytext=(0, 0), arrowprops=dict(arrowstyle="->", color=colour))
    right.set_aspect("equal")
    right.set_xlim(-1.2, 1.2)
    right.set_ylim(-1.2, 1.2)
    right.set_title("the body's x axis every 0.1 s, from above\n(black: Euler, all the way round; green: slerp)")
    right.set_xticks([])
    right.set_yticks([])
    return fig


# --------------------------------------------------------------------------------------------------------------------
# 6. quaternions


@figure("quaternion_sphere")
def quaternion_sphere(dpi: int):
    fig = plots.new_figure((12.0, 5.0), dpi=dpi)
    grid = fig.add_gridspec(1, 2, width_ratios=(1.0, 1.3))
    left = fig.add_subplot(grid[0, 0])
    theta = np.radians(np.linspace(0.0, 720.0, 361))
    q = rotations.from_axis_angle(np.array([0.0, 0.0, 1.0]), theta)
    left.plot(q[:, 0], q[:, 3], color="0.6")
    for deg in (0, 90, 180, 270, 360, 450, 540, 630):
        p = rotations.from_axis_angle(np.array([0.0, 0.0, 1.0]), math.radians(deg))
        colour = "black" if deg < 360 else hex_colour("c0")
        left.plot(p[0], p[3], "o", color=colour)
        left.annotate(f"{deg}°", (p[0], p[3]), xytext=(6, 4), textcoords="offset points", color=colour, fontsize=9)
    a, b = rotations.from_axis_angle(np.array([0.0, 0.0, 1.0]), np.radians([90.0, 450.0]))
    left.plot([a[0], b[0]], [a[3], b[3]], "--", color=hex_colour("c0"), lw=1)
    left.set_aspect("equal")
    left.set_xlabel("w = cos(θ/2)")
    left.set_ylabel("z = sin(θ/2)")
    left.set_title("turns about z: one full turn is half the circle;\nθ and θ + 360° are q and −q, the same rotation")
    left.grid(alpha=0.3)

    right = fig.add_subplot(grid[0, 1], projection="3d")
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 40), np.linspace(0, np.pi, 20))
    right.plot_wireframe(np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v), color="0.85", lw=0.5)
    q0 = rotations.from_axis_angle(np.array([1.0, 0.0, 0.0]), math.radians(20.0))
    q1 = rotations.multiply(rotations.from_axis_angle(np.array([0.0, 0.0, 1.0]), math.radians(150.0)), q0)
    t = np.linspace(0.0, 1.0, 100)
    assert rotations.dot(q0, q1) > 0  # so slerp's short arc ends at q1 itself (it flips q1 when q0·q1 < 0)
    short = rotations.slerp(q0, q1, t)
    # the power form q0 (q0⁻¹ q)^t never flips: towards −q1 it takes the long way round the sphere
    long = rotations.multiply(q0, rotations.power(rotations.multiply(rotations.inverse(q0), -q1), t))
    # the arcs' true lengths: angles on the 4-D sphere (half the turns they make); the 3-D projection distorts them
    arc_short = math.degrees(math.acos(float(rotations.dot(q0, q1))))
    arc_long = math.degrees(math.acos(float(rotations.dot(q0, -q1))))
    w, x, z = 0, 1, 3  # the y component of these rotations is small: draw the (w, x, z) sphere
    arcs = (
        (short, "-", hex_colour("handles"), 2.5, "slerp q0 → q1: the short arc", arc_short),
        (long, "--", "black", 1.5, "q0 → −q1: the long arc", arc_long),
    )
    for arc, style, colour, lw, label, angle in arcs:
        words = f"{label}: {angle:.0f}°\n(a {2 * angle:.0f}° turn of the body)"
        right.plot(arc[:, w], arc[:, x], arc[:, z], style, color=colour, lw=lw, label=words)
        mid = arc[len(arc) // 2]
        box = dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.85)
        right.text(*mid[[w, x, z]], f"{angle:.0f}°", color=colour, fontsize=10, fontweight="bold", bbox=box, zorder=10)
    for p, name in ((q0, "q0"), (q1, "q1"), (-q1, "−q1")):
        right.scatter(p[w], p[x], p[z], color="black", s=20)
        right.text(p[w], p[x], p[z], f" {name}", fontsize=9)
    right.set_xlabel("w")
    right.set_ylabel("x")
    right.set_zlabel("z")
    right.set_box_aspect((1, 1, 1))
    right.set_xticks([-1, 0, 1])
    right.set_yticks([-1, 0, 1])
    right.set_zticks([-1, 0, 1])
    right.view_init(elev=20, azim=35)
    right.set_title(
        "unit quaternions lie on a sphere (here 3 of its 4 dimensions);\nslerp follows the shorter great arc"
    )
    # beside the sphere, not over the axis labels under it
    right.legend(
        fontsize=8,
        loc="center left",
        bbox_to_anchor=(1.02, 0.5),
        title="arc lengths on the 4-D sphere",
        title_fontsize=9,
    )
    return fig


# --------------------------------------------------------------------------------------------------------------------
# 7. linear and angular velocity


@figure("linear_and_angular_velocity")
def linear_and_angular_velocity(dpi: int):
    anim = _preset("tumbling_cube")
    data = plots.plot_data(anim)
    s = data.samples["interpolating"]
    half = anim.avatar_size / 2
    corner = s.location + rotations.rotate_vectors(s.rotation, np.array([half, half, half]))
    fig = plots.new_figure((11.0, 7.4), dpi=dpi)
    top, bottom = fig.subplots(2, 1, height_ratios=(1.0, 1.0))
    top.plot(s.location[:, 0], s.location[:, 2], color=hex_colour("interpolating"), lw=2, label="centre")
    top.plot(corner[:, 0], corner[:, 2], color="black", lw=1, label="one corner")
    for k in np.linspace(0, len(s) - 1, 9).astype(int):
        top.plot([s.location[k, 0], corner[k, 0]], [s.location[k, 2], corner[k, 2]], color="0.6", lw=0.8)
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel("x (m)")
    top.set_ylabel("z (m)")
    top.set_title("tumbling_cube from the side: the centre glides, a corner swings around it")
    top.legend(fontsize=8)
    top.grid(alpha=0.3)
    t, v = plots.midpoint_speed(s)
    corner_speed = np.linalg.norm(np.diff(corner, axis=0), axis=1) / np.diff(s.time)
    tw, w = plots.angular_speed(s)
    bottom.plot(t, v, color=hex_colour("interpolating"), lw=2, label="|v| of the centre (m/s)")
    bottom.plot(t, corner_speed, color="black", lw=1, label="|v + ω × r| of the corner (m/s)")
    bottom.set_xlabel("time (s)")
    bottom.set_ylabel("speed (m/s)")
    bottom.grid(alpha=0.3)
    twin = bottom.twinx()
    twin.plot(tw, w, "--", color=hex_colour("approximating"), lw=1.8, label="|ω| (°/s, right axis)")
    twin.set_ylabel("angular speed (°/s)")
    twin.set_ylim(bottom=0)
    lines = bottom.get_lines() + twin.get_lines()
    bottom.legend(lines, [line.get_label() for line in lines], fontsize=8, loc="upper left")
    bottom.set_title("two velocities describe the motion: v of a reference point and ω about it")
    return fig


# --------------------------------------------------------------------------------------------------------------------


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=REPO / "docs" / "figures")
    parser.add_argument("--dpi", type=int, default=DEFAULT_DPI)
    parser.add_argument("names", nargs="*", help=f"only these figures (of: {', '.join(FIGURES)})")
    args = parser.parse_args(bootstrap.script_argv(argv))
    unknown = sorted(set(args.names) - set(FIGURES))
    if unknown:
        parser.error(f"unknown figure {', '.join(unknown)} (known: {', '.join(FIGURES)})")
    for name in args.names or FIGURES:
        t = time.perf_counter()
        path = plots.save_figure(FIGURES[name](args.dpi), args.out_dir / f"{name}.png", overwrite=True)
        print(f"{path.relative_to(REPO) if path.is_relative_to(REPO) else path} {time.perf_counter() - t:.2f} s")
    if not args.names:
        readme_pictures(args.out_dir)
    return 0


def readme_pictures(out_dir: Path, preset: str = "bouncing_ball") -> None:
    """The README's first pictures: the preset's plot sheet and onion-skin preview, made by the headless script
    exactly as `make demo` makes them (needs the bpy module)."""
    import shutil
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        preset_path = REPO / "presets" / f"{preset}.json"
        command = bootstrap.script_command(REPO / "blender_scripts" / "bake_preset.py", preset_path, "--out-dir", tmp)
        command += ["--formats", "csv", "--plots", "--preview"]
        subprocess.run(command, check=True)
        for suffix in (".plots.png", ".preview.png"):
            shutil.copyfile(Path(tmp) / f"{preset}{suffix}", out_dir / f"{preset}{suffix}")
            print(f"{out_dir / (preset + suffix)}")


if __name__ == "__main__":
    bootstrap.exit_with(main())
