"""The shipped presets no generator makes, each a function of no arguments (``core.library.SHIPPED`` lists them with
the rest): a hand-keyed rotation lesson (``gimbal_lock``), the tour of every per-key field of format version 2
(``key_tour``) and three showcases of the loop modes and path frames (``crawling_bug_offset``,
``loop_the_loop``, ``ping_pong_platform``). The showcases are built by a function of their numbers (given once,
in :data:`CRAWLING_BUG_OFFSET`, :data:`LOOP_THE_LOOP` and :data:`PING_PONG_PLATFORM`), which refuses numbers that
would break the preset's promise.

Numbers are rounded to the library's 6 decimals; anything derived from the keys (the roll that gives back the
loop-the-loop's holonomy) is computed *after* rounding, from the curve the loader will build, so the promise holds
for the file. Conventions (see ``core.animation``): the avatar's origin is its centre; z is up; Euler angles in
degrees, mode ``XYZ``.
"""

from __future__ import annotations

import math

import numpy as np

from .. import animation, motion, rotations
from ._common import FPS, make_key, make_path_frame, make_preset
from .ballistic import G
from .paths import BUG_BODY

# --------------------------------------------------------------------------------------------------------------------
# rotation lessons


def gimbal_lock() -> dict:
    """A flattened cube pitching over the top, keyed as an Euler read-out would report it (mode ``XYZ``): pitch
    0° → 90° (y = 90°: gimbal lock) → 135° written as (180°, 45°, 180°) → 180° written as (180°, 0°, 180°).
    Interpolated in Euler angles (the preset's choice) x and z swing through 180° after the lock: a flip."""
    eulers = [[0, 0, 0], [0, 45, 0], [0, 90, 0], [180, 45, 180], [180, 0, 180]]
    times = [0.0, 1.0, 2.0, 3.0, 4.0]
    locations = [[0.8 * t, 0.0, 1.5] for t in times]
    keys = [make_key(t, p, euler=e) for t, p, e in zip(times, locations, eulers, strict=True)]
    keys[0]["scale"] = [1.6, 1.0, 0.3]  # a flat board: its orientation is easy to read
    description = (
        "A flat board pitching smoothly over the top (0°, 45°, 90°, 135°, 180° about y), keyed the way an Euler "
        "read-out reports it in XYZ mode: 90° is gimbal lock, after it the same pitch reads (180°, 45°, 180°). "
        "Interpolated in Euler angles (this preset's choice) the board flips over about a second axis while passing "
        "the lock; switch rotation to 'slerp' and it pitches evenly."
    )
    return make_preset("gimbal_lock", description, keys, shape="cube", size=0.6, rotation="euler")


# --------------------------------------------------------------------------------------------------------------------
# the tour of version 2's per-key fields


#: key_tour's eased segments: one easing of each of Blender's families, each on a linear segment (native easing keys).
KEY_TOUR_EASINGS = (
    "sine_in_out",
    "quad_in",
    "cubic_out",
    "quart_in_out",
    "quint_in",
    "expo_out",
    "circ_in_out",
    {"kind": "back_out", "overshoot": 2.5},
    "bounce_out",
    {"kind": "elastic_out", "amplitude": 1.0, "period": 0.25},
)


def key_tour() -> dict:
    """A cube touring every per-key field of format version 2 once, one field per key or segment (the test bed for
    exact key mode): family ``kochanek_bartels`` so that a key can carry its own TCB.

    Curve part (1 s per segment): ``tangent: clamped`` at a local extreme in y (no overshoot), per-key
    ``tension`` / ``continuity`` / ``bias``, a ``velocity``, a ``scale_velocity`` on a scale key, ``tangent:
    corner``, broken ``in_velocity`` / ``out_velocity``; then a ``step`` (the whole pose holds, then jumps), a plain
    ``linear`` segment, and ten ``linear`` segments of 2 s, each with one easing family of :data:`KEY_TOUR_EASINGS`
    (``back`` and ``elastic`` with parameters, in the object form): as easings of linear segments they are Blender's
    own easing interpolation in exact key mode. No explicit velocity touches an eased segment (it would be refused).
    """
    y0, z = -2.0, 0.5
    rows = [  # time, location, key fields (rotation / scale / per-key controls)
        (0, [0.0, 0.0, z], {"euler": [0, 0, 0], "scale": [1, 1, 1]}),
        (1, [1.0, 1.0, z], {"tangent": "clamped"}),
        (2, [2.0, 0.6, z], {"tension": 0.5, "continuity": 0.3, "bias": -0.4}),
        (3, [3.0, 0.0, 0.9], {"velocity": [1.5, -0.5, 0.8]}),
        (4, [4.0, 0.8, 1.0], {"scale": [1.5, 1.5, 0.6], "scale_velocity": [0.8, 0.8, -0.4]}),
        (5, [5.0, 0.0, z], {"scale": [1, 1, 1], "tangent": "corner"}),
        (6, [6.0, -1.0, z], {"in_velocity": [0.0, -2.0, 0.0], "out_velocity": [-2.0, 0.0, 1.0]}),
        (7, [5.0, y0, 0.8], {"euler": [0, 0, 45], "interpolation": "step"}),
        (8, [4.5, y0, z], {"euler": [0, 0, 90], "interpolation": "linear"}),
    ]
    stations = [  # the eased segments' ends: round a rectangle, then up and down
        [3.0, y0, z],
        [1.5, y0, z],
        [0.0, y0, z],
        [-1.5, y0, z],
        [-1.5, -0.5, z],
        [-1.5, 1.0, z],
        [-1.5, 2.5, z],
        [0.0, 2.5, z],
        [1.5, 2.5, 2.0],  # back_out arrives here, overshooting up and on
        [1.5, 2.5, z],  # bounce_out: the drop bounces
        [3.0, 2.5, z],  # elastic_out: a springy arrival
    ]
    t = 9.0
    for i, location in enumerate(stations):
        fields: dict = {}
        if i < len(KEY_TOUR_EASINGS):
            fields = {"interpolation": "linear", "easing": KEY_TOUR_EASINGS[i]}
        if i == 8:
            fields["euler"] = [0, 0, 180]  # back_out overshoots the turn too (slerp runs past its key)
        rows.append((t, location, fields))
        t += 2.0
    keys = []
    for time, location, fields in rows:
        fields = dict(fields)
        euler, scale, easing = fields.pop("euler", None), fields.pop("scale", None), fields.pop("easing", None)
        keys.append(make_key(time, location, euler=euler, scale=scale, easing=easing, **fields))
    families = ", ".join(e if isinstance(e, str) else e["kind"] for e in KEY_TOUR_EASINGS)
    description = (
        "A cube touring every per-key field of format version 2, one per key or segment (the test bed for exact "
        "keys). 0-6 s, Kochanek-Bartels curve: a clamped key at 1 s (its y extreme, no overshoot), per-key tension "
        "0.5 / continuity 0.3 / bias -0.4 at 2 s (a kink), a chosen velocity at 3 s, a scale key with "
        "scale_velocity at 4 s (it swells flat), a corner at 5 s and broken in/out velocities at 6 s. 7-8 s a step "
        "(the whole pose holds, then jumps), 8-9 s a plain linear segment; then ten linear 2 s segments, one "
        f"Blender easing family each ({families}; back with overshoot 2.5 turns past its key, elastic with period "
        "0.25), which exact key mode writes as Blender's own easing interpolation."
    )
    return make_preset(
        "key_tour", description, keys, shape="cube", size=0.4, interpolating="kochanek_bartels", rotation="slerp"
    )


# --------------------------------------------------------------------------------------------------------------------
# crawling bug, loop offset

#: The offset bug's numbers: one stride of ``stride_time`` seconds turning ``turn`` degrees on a circle of ``radius``,
#: played ``repeat`` times (half a circle), ``keys_per_stride`` keys; the gait of the crawling bug (``bob`` metres,
#: ``sway`` degrees, a cube of ``size`` scaled by its body).
CRAWLING_BUG_OFFSET = {
    "radius": 1.2,
    "turn": 30.0,
    "stride_time": 1.0,
    "repeat": 6,
    "keys_per_stride": 8,
    "bob": 0.01,
    "sway": 6.0,
    "size": 0.2,
}


def crawling_bug_offset() -> dict:
    """The crawling bug chaining one turning stride into half a circle (loop offset): :func:`offset_crawl` of
    :data:`CRAWLING_BUG_OFFSET`."""
    return offset_crawl(**CRAWLING_BUG_OFFSET)


def offset_crawl(*, radius, turn, stride_time, repeat, keys_per_stride, bob, sway, size) -> dict:
    """The crawling bug's gait on one stride that turns ``turn`` degrees to the left on a circle of ``radius``, played
    ``repeat`` times with loop ``offset``: each cycle starts where the last ended, moved by the rigid transform from
    the first pose to the last (a turn of ``turn`` about z and the shift along the arc), so the strides chain into a
    longer crawl (6 × 30°: half a circle) that keeps facing along its path (rotation ``follow_path``).

    The stride runs from the middle of the first step's rise to the same phase one stride later (``keys_per_stride``
    keys, a multiple of 8, and the end key): the bob ``bob sin²(2π φ)`` and the sway ``sway sin(2π φ)`` (φ in
    strides) are periodic, so the first and last poses differ by the turn and the shift alone, and at mid-rise the
    bob is odd-symmetric about the end keys: the first two keys rise as much as the last two, so even the
    approximating B-spline (whose ends leave along the chord to the next key) starts and ends at one pitch and its
    chain stays on the ground too. The first and last keys carry the arc's exact velocity (the arc's speed and the
    bob's rise), the last one the first's turned by ``turn``: the interpolating chain is C1 across every joint.
    """
    if keys_per_stride % 8:
        raise ValueError(
            f"keys_per_stride must be a multiple of 8 (keys on each bob's top and foot), got {keys_per_stride}"
        )
    if not 0 < turn < 180:
        raise ValueError(f"turn must be in (0, 180) degrees, got {turn!r}")
    if abs(stride_time * FPS - round(stride_time * FPS)) > 1e-9:
        raise ValueError(f"stride_time must be a whole number of frames at {FPS} fps, got {stride_time!r}")
    theta, count = math.radians(turn), keys_per_stride
    fraction = np.arange(count + 1) / count  # along the stride
    phase = 1 / 8 + fraction  # the gait's phase in strides: mid-rise of the first step
    angle = theta * fraction
    speed = radius * theta / stride_time
    z = size * BUG_BODY[2] / 2 + bob * np.sin(2 * np.pi * phase) ** 2
    locations = np.column_stack([radius * np.sin(angle), -radius * np.cos(angle), z])
    rise = bob * 2 * np.pi * np.sin(4 * np.pi * phase[0]) / stride_time  # d/dt of the bob at mid-rise
    roll = sway * np.sin(2 * np.pi * phase)
    roll[-1] = roll[0]
    ends = {i: [speed * math.cos(angle[i]), speed * math.sin(angle[i]), rise] for i in (0, count)}
    keys = [
        make_key(t, p, euler=[r, 0.0, 0.0], scale=list(BUG_BODY) if i == 0 else None, velocity=ends.get(i))
        for i, (t, p, r) in enumerate(zip(fraction * stride_time, locations, roll, strict=True))
    ]
    description = (
        f"The crawling bug's gait (a {bob * 100:g} cm bob per step, a {sway:g}° sway per stride) on one stride "
        f"that turns {turn:g}° to the left, played {repeat} times with loop offset: each cycle starts where the last "
        f"ended, turned and moved by the transform from the first pose to the last, so the strides chain into one "
        f"crawl round {turn * repeat:g}° of a {radius:g} m circle. Rotation follow_path: it faces along its path all "
        "the way, across the joints too (the end keys carry the arc's velocity, so the chain is C1)."
    )
    return make_preset(
        "crawling_bug_offset",
        description,
        keys,
        shape="cube",
        size=size,
        loop="offset",
        repeat=repeat,
        rotation="follow_path",
        path_frame=make_path_frame(offset="squad"),
    )


# --------------------------------------------------------------------------------------------------------------------
# loop the loop

#: The loop-the-loop's numbers: a loop ``length`` metres long in its plane, its curvature easing in and out over
#: ``transition`` of it, the exit ``shift`` metres to the side, ``approach`` metres of straight either side, the
#: speed over the top ``top_speed_margin`` times the least that keeps the cart on, keys about ``key_spacing`` apart,
#: a cube of ``size`` scaled by the cart's ``body``.
LOOP_THE_LOOP = {
    "length": 9.5,
    "transition": 0.2,
    "shift": 0.6,
    "approach": 4.0,
    "top_speed_margin": 1.25,
    "key_spacing": 0.4,
    "size": 0.5,
    "body": (1.6, 0.8, 0.6),
}
#: Points of the fine grid the loop's shape is integrated on.
TRACK_GRID = 20001


def loop_the_loop() -> dict:
    """A cart riding a roller-coaster loop upside down over the top: :func:`ride_the_loop` of
    :data:`LOOP_THE_LOOP`."""
    return ride_the_loop(**LOOP_THE_LOOP)


def _loop_track(transition: float, grid: int) -> dict[str, np.ndarray]:
    """The vertical loop's shape on a fine grid of its fraction ``u`` in [0, 1] (of its length in its plane), for a
    loop of unit length: the heading angle in the x-z plane ``φ(u)`` climbs 0 → 2π with the curvature ``φ'`` easing in
    over the first ``transition`` of the loop (sin², as a clothoid entry does: no jump of curvature from the straight),
    constant in the middle and easing out symmetrically; ``x, z`` its integrals; ``y`` the sideways shift, 0 → 1 with
    ``dy/du`` sin² over the middle, where the curvature is constant."""
    u = np.linspace(0.0, 1.0, grid)
    du = u[1] - u[0]

    def integral(f: np.ndarray) -> np.ndarray:
        return np.concatenate([[0.0], np.cumsum((f[1:] + f[:-1]) / 2) * du])

    ease = np.ones(grid)
    ramp = u < transition
    ease[ramp] = np.sin(np.pi * u[ramp] / (2 * transition)) ** 2
    ease[u > 1 - transition] = ease[::-1][u > 1 - transition]
    curvature = 2 * np.pi * ease / integral(ease)[-1]
    heading = integral(curvature)
    middle = (u > transition) & (u < 1 - transition)
    side = np.where(middle, np.sin(np.pi * (u - transition) / (1 - 2 * transition)) ** 2, 0.0)
    return {
        "u": u,
        "heading": heading,
        "curvature": curvature,
        "x": integral(np.cos(heading)),
        "z": integral(np.sin(heading)),
        "y": integral(side) / integral(side)[-1],
    }


def ride_the_loop(*, length, transition, shift, approach, top_speed_margin, key_spacing, size, body) -> dict:
    """A cart riding a roller-coaster loop: ``approach`` metres of straight track along +x, a vertical loop
    ``length`` metres long (in its plane), and the straight out again, shifted ``shift`` metres sideways so the track
    does not run into itself (as real loops are built). Rotation ``follow_path`` with the ``minimal`` frame (local x
    forward, local z up): a rotation-minimising frame never flips where the track passes vertical, so the cart rides
    over the top upside down (the ``up`` frame would turn it right side up there, half a turn in an instant).

    The loop's curvature eases in and out over ``transition`` of its length (sin², as a clothoid entry does: no
    jump of curvature from the straight) and is constant in between, where the sideways shift happens (sin²). A loop
    that is not planar brings a rotation-minimising frame back rolled about the track by its holonomy (for this one
    about the shift times the top's curvature, 28°): the preset measures that roll on the loader's own curve
    (:mod:`core.motion`) and gives it back as key rotations (rolls about local x, offsets in the path's frame) spread
    over the loop's round part in proportion to its turning, so the cart leaves upright; the twist adds at most
    half a percent to the frame's turning rate there.

    The time law is the energy's: frictionless, ``v² = v₀² − 2 g Δz``, with ``v₀`` chosen so that the speed over
    the top is ``top_speed_margin`` times the least that keeps the cart on the track (``v² κ ≥ g``). The keys sit
    about ``key_spacing`` metres apart, timed by that law, on a ``natural`` (C2) spline: the curvature, and with it
    the frame's turning, is continuous.
    """
    if not 0 < transition < 0.5:
        raise ValueError(f"transition is a share of the loop and must be in (0, 0.5), got {transition!r}")
    if not shift >= body[1] * size:
        raise ValueError(f"shift must clear the cart's width ({body[1] * size:g} m), got {shift!r}")
    if not top_speed_margin >= 1:
        raise ValueError(f"top_speed_margin below 1 lets the cart fall off the top, got {top_speed_margin!r}")
    track = _loop_track(transition, TRACK_GRID)
    rest = size * body[2] / 2
    loop_points = np.column_stack([length * track["x"], shift * track["y"], rest + length * track["z"]])
    # the keys: about key_spacing apart round the loop (in its plane) and twice that along the straights
    n_loop, n_straight = max(8, round(length / key_spacing)), max(2, round(approach / (2 * key_spacing)))
    fraction = np.arange(n_loop + 1) / n_loop
    entry_x = np.linspace(-approach, 0.0, n_straight + 1)[:-1]
    exit_at = np.linspace(loop_points[-1, 0], loop_points[-1, 0] + approach, n_straight + 1)[1:]
    points = np.concatenate(
        [
            np.column_stack([entry_x, np.zeros(n_straight), np.full(n_straight, rest)]),
            np.column_stack([np.interp(fraction, track["u"], loop_points[:, k]) for k in range(3)]),
            np.column_stack([exit_at, np.full(n_straight, shift), np.full(n_straight, rest)]),
        ]
    )
    clock, v0, v_top = _energy_clock(track, loop_points, length=length, rest=rest, margin=top_speed_margin)
    in_loop = approach / v0 + np.interp(fraction, track["u"], clock)
    times = np.concatenate([(entry_x + approach) / v0, in_loop, in_loop[-1] + (exit_at - loop_points[-1, 0]) / v0])
    share = np.concatenate([np.zeros(n_straight), _round_share(track, fraction, transition), np.ones(n_straight)])
    holonomy = _holonomy(_cart(times, points, np.zeros(len(times)), "", size=size, body=body), end=times[-1:])
    description = (
        f"A cart riding a roller-coaster loop {loop_points[:, 2].max() - rest:.2f} m high: {approach:g} m of straight "
        "track, the loop (its curvature easing in and out like a clothoid's) and the straight out again, "
        f"{shift:g} m to the side so the track does not meet itself. Rotation follow_path with the minimal "
        "(rotation-minimising) frame: it rides over the top upside down, no flip. The loop is not planar, so that "
        f"frame alone would leave it rolled {abs(holonomy):.1f}° (its holonomy); the keys roll that back over the "
        f"loop's round part, so it leaves upright. Timed by energy: {v0:.2f} m/s on the flat, {v_top:.2f} m/s over "
        f"the top ({top_speed_margin:g} times the least that keeps it on the track)."
    )
    return _cart(times, points, holonomy * share, description, size=size, body=body)


def _energy_clock(track, loop_points, *, length, rest, margin) -> tuple[np.ndarray, float, float]:
    """The time law round the loop (energy conserved along its 3-D length on the fine grid): the time at each grid
    point from the loop's entry, the speed on the flat and the speed over the top (``margin`` times the least)."""
    height = loop_points[:, 2].max() - rest
    kappa_top = track["curvature"][len(track["u"]) // 2] / length
    v_top = math.sqrt(margin * G / kappa_top)
    v0 = math.sqrt(v_top**2 + 2 * G * height)
    speed = np.sqrt(v0**2 - 2 * G * (loop_points[:, 2] - rest))
    ds = np.linalg.norm(np.diff(loop_points, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(ds * (1 / speed[1:] + 1 / speed[:-1]) / 2)]), v0, v_top


def _round_share(track, fraction: np.ndarray, transition: float) -> np.ndarray:
    """How much of the round part's turning (constant curvature) the cart has done at each ``fraction`` of the loop:
    0 before it, 1 after it."""
    turning = np.interp(fraction, track["u"], track["heading"])
    a, b = np.interp([transition, 1 - transition], track["u"], track["heading"])
    return np.clip((turning - a) / (b - a), 0, 1)


def _holonomy(bare: dict, *, end: np.ndarray) -> float:
    """The roll (degrees) the minimal frame comes out of the loop with at ``end`` (one time), measured on the loader's
    curve of ``bare`` (the preset without its rolls): the cart's up against the world's up made level, about its
    forward axis."""
    q = motion.compile(animation.from_dict(bare)).sample(end)["interpolating"].rotation
    forward = rotations.rotate_vectors(q, np.array([1.0, 0.0, 0.0]))[0]
    up = rotations.rotate_vectors(q, np.array([0.0, 0.0, 1.0]))[0]
    level = np.array([0.0, 0.0, 1.0]) - forward[2] * forward
    level /= np.linalg.norm(level)
    return math.degrees(math.atan2(np.dot(forward, np.cross(up, level)), np.dot(up, level)))


def _cart(times, points, roll, description: str, *, size, body) -> dict:
    """The loop-the-loop preset of the cart's keys: ``roll`` degrees about its forward axis at each."""
    keys = [make_key(times[0], points[0], euler=[roll[0], 0.0, 0.0], scale=list(body))]
    keys += [make_key(t, p, euler=[r, 0.0, 0.0]) for t, p, r in zip(times[1:], points[1:], roll[1:], strict=True)]
    return make_preset(
        "loop_the_loop",
        description,
        keys,
        shape="cube",
        size=size,
        interpolating="natural",
        rotation="follow_path",
        path_frame=make_path_frame(frame="minimal"),
    )


# --------------------------------------------------------------------------------------------------------------------
# ping-pong platform

#: The platform's numbers: its two stops, the time it travels between them and waits at each, and the cycles.
PING_PONG_PLATFORM = {
    "start": (-1.5, 0.0, 0.1),
    "stop": (1.5, 0.0, 1.6),
    "travel": 2.5,
    "wait": 1.0,
    "repeat": 2,
}


def ping_pong_platform() -> dict:
    """A platform shuttling between two stops (loop ping_pong): :func:`shuttle` of :data:`PING_PONG_PLATFORM`."""
    return shuttle(**PING_PONG_PLATFORM)


def shuttle(*, start, stop, travel, wait, repeat) -> dict:
    """A platform shuttling between two stops with loop ``ping_pong`` (each cycle there and back, ``repeat``
    cycles): it waits ``wait`` seconds at each stop (half at each end of the keys' span: the span plays forward then
    backward, so the two halves meet at a turnaround) and travels in ``travel`` seconds. All four keys carry
    ``velocity`` 0, so it leaves and arrives at rest (the Hermite cubic from rest to rest) and the turnarounds, where
    the playback reverses, are C1: the velocity is 0 on both sides. Rotation slerp (``follow_path`` would have to
    turn the platform round in one frame at each end, and is refused with ping_pong): the platform does not turn."""
    half = wait / 2
    span = 2 * half + travel
    for name, value in (("wait / 2", half), ("wait + travel", span)):
        if abs(value * FPS - round(value * FPS)) > 1e-9:
            raise ValueError(f"{name} must be a whole number of frames at {FPS} fps (ping_pong turns on frames)")
    rest = [0.0, 0.0, 0.0]
    times = [0.0, half, half + travel, span]
    locations = [start, start, stop, stop]
    keys = [make_key(times[0], locations[0], scale=[1.0, 1.0, 0.1], velocity=rest)]
    keys += [make_key(t, p, velocity=rest) for t, p in zip(times[1:], locations[1:], strict=True)]
    distance = float(np.linalg.norm(np.subtract(stop, start)))
    description = (
        f"A platform shuttling {distance:.2f} m between two stops with loop ping_pong, {repeat} times there and "
        f"back: it waits {wait:g} s at each stop and travels in {travel:g} s, leaving and arriving at rest (every key "
        "has velocity 0), so it is C1 where the playback turns round. The approximating B-spline treats the four "
        "keys as control points: one smooth run from rest to rest, no waiting."
    )
    return make_preset("ping_pong_platform", description, keys, shape="cube", size=1.0, loop="ping_pong", repeat=repeat)
