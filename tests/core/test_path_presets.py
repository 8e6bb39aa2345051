"""The presets of motion along the path (issue 12): each promise of docs/presets.md measured on the core's samples,
at every frame and at 10× the frame rate (``motion.compile(a).sample(times)``), for both variants where it is
promised for both. numpy only.

The direction of travel is measured from the samples themselves (central differences of the sampled location, one
sided at the clip's ends), so it holds across offset cycles and needs nothing from the core but its samples; the
bank formula and the curve's turning rate use the variant's own curve (``motion.curves``), analytically.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from canned_animations.core import animation as anim
from canned_animations.core import library, motion, path_frames, rotations
from canned_animations.core.library import ballistic, fixed

RATES = (1, 10)  # every frame, and 10× the frame rate
FOLLOWING = ("crawling_bug", "crawling_bug_offset", "figure_eight", "loop_the_loop")

HEADING_TOL_DEG = 0.01  # the forward axis along the direction of travel (measured: 4e-6°, the differences' rounding)
BANK_TOL_DEG = 0.1  # the roll into the turn against bank · atan(v² κ / g), capped (measured: 5e-14°)
NO_FLIP_RATIO = 1.01  # the minimal frame turns at most this times the curve's own rate v κ (measured: 1.0063) ...
OMEGA_NOISE = 1e-6  # ... plus this, rad/s: central differences of unit quaternions 2e-6 s apart (measured: 6e-11)
FLIP_RATIO = 10  # the up frame on the same track turns more than this times v κ somewhere (measured: 18.7)
FD_STEP = 1e-7  # seconds: central differences for the direction of travel (error ~ step · Δacceleration / speed)
OMEGA_STEP = 1e-6  # seconds: central differences of the rotation
SIDE_STEP = 1e-6  # seconds: one-sided differences either side of a seam, joint or turnaround
JUST = 1e-9  # seconds either side of a seam or joint
SEAM_ROTATION_TOL_DEG = 1e-6  # the rotation 1e-9 s before the seam is the one 1e-9 s after (measured: 2.2e-7°)
JOINT_GAP = 1e-6  # metres: an offset cycle starts where the last ended (measured: 1.9e-9)
JOINT_ROTATION_TOL_DEG = 1e-6  # ... facing the same way (measured: 8e-8°)
JOINT_VELOCITY_JUMP = 1e-4  # m/s across a joint: C1 (measured: 5.5e-7 interpolating, 2.8e-6 approximating)
LEVEL_TOL = 1e-5  # metres: every offset cycle's height range is the first cycle's (the chain does not tilt)
END_TOL = 1e-4  # metres: the chained crawl ends where the arithmetic says (measured: 3.1e-6) ...
END_TURN_TOL_DEG = 1e-3  # ... turned by 180°: the key velocities' 6 decimals turn each cycle 3e-5° short (1.8e-4°)
UPRIGHT_TOL_DEG = 0.01  # the cart leaves the loop upright (measured: 1.8e-4°)
APPROX_UPRIGHT_TOL_DEG = 1.0  # ... the approximating B-spline's own holonomy differs (measured: 0.50°)
UPSIDE_DOWN = -0.999  # the cart's up · z at the top of the loop (measured: -0.99998)
ENERGY_RTOL = 0.005  # the cart's speed against v² = v₀² − 2 g Δz (measured: 0.096 %)
BANK_CONTINUITY_DEG = 1e-6  # the bank either side of each key of the C2 flight (measured: 1.8e-8°)
C1_BANK_JUMP_DEG = 1.0  # ... which a C1 family (Kochanek-Bartels, tension 0.3) breaks at its keys (measured: 9.4°)
TURNAROUND_VELOCITY = 1e-9  # m/s: the platform waits at rest where ping_pong turns round (measured: 0)
APPROX_TURNAROUND_VELOCITY = 1e-5  # ... the B-spline passes through rest there (measured: 7.3e-7, a difference)
MIRROR_TOL = 1e-12  # metres: played backward, x(2T - t) = x(t)


def load(name: str) -> anim.Animation:
    return anim.load(anim.shipped_presets_dir() / f"{name}.json")


def clip_times(animation: anim.Animation, rate: int) -> np.ndarray:
    """Every ``1 / (rate · fps)`` seconds over the whole clip (all cycles), its ends included."""
    fps = animation.fps * rate
    first = math.ceil(animation.keys[0].time * fps - 1e-9)
    last = math.floor(animation.clip_end * fps + 1e-9)
    return np.arange(first, last + 1) / fps


def travel_directions(compiled, t: np.ndarray, variant: str) -> np.ndarray:
    """Unit direction of travel at ``t`` from the samples' locations: central differences, one sided (second order)
    at the clip's ends."""
    a = compiled.animation
    lo, hi = a.keys[0].time, a.clip_end
    h = FD_STEP

    def x(times):
        return compiled.sample(times)[variant].location

    inner = np.clip(t, lo + 2 * h, hi - 2 * h)
    d = x(inner + h) - x(inner - h)
    start, end = t - lo < 2 * h, hi - t < 2 * h
    if start.any():
        s = t[start]
        d[start] = -3 * x(s) + 4 * x(s + h) - x(s + 2 * h)
    if end.any():
        s = t[end]
        d[end] = 3 * x(s) - 4 * x(s - h) + x(s - 2 * h)
    return d / np.linalg.norm(d, axis=1)[:, None]


def body_axis(rotation: np.ndarray, axis) -> np.ndarray:
    return rotations.rotate_vectors(rotation, np.asarray(axis, dtype=float))


def heading_errors_deg(compiled, t: np.ndarray, variant: str) -> np.ndarray:
    """Angle between the avatar's forward axis and the direction of travel, degrees."""
    axis = path_frames.AXES[compiled.animation.path_frame.forward_axis]
    forward = body_axis(compiled.sample(t)[variant].rotation, axis)
    cos = np.sum(forward * travel_directions(compiled, t, variant), axis=1)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


# --------------------------------------------------------------------------------------------------------------------
# every preset that follows its path


@pytest.mark.parametrize("rate", RATES)
@pytest.mark.parametrize("variant", anim.VARIANTS)
@pytest.mark.parametrize("name", FOLLOWING)
def test_the_forward_axis_is_the_direction_of_travel(name, variant, rate):
    animation = load(name)
    assert animation.rotation_mode == "follow_path"
    compiled = motion.compile(animation)
    errors = heading_errors_deg(compiled, clip_times(animation, rate), variant)
    assert errors.max() <= HEADING_TOL_DEG, (name, variant, rate, errors.max())


def test_every_follow_path_preset_is_measured_here():
    following = {n for n in library.SHIPPED if load(n).rotation_mode == "follow_path"}
    assert following == set(FOLLOWING)


@pytest.mark.parametrize("name", ["crawling_bug", "figure_eight"])
def test_cycle_loops_are_continuous_across_the_seam(name):
    animation = load(name)
    assert animation.loop_mode == "cycle"
    compiled = motion.compile(animation)
    end = animation.keys[-1].time
    for variant in anim.VARIANTS:
        q = compiled.sample(np.array([end - JUST, animation.keys[0].time + JUST]))[variant].rotation
        assert np.degrees(rotations.angle_between(q[0], q[1])) <= SEAM_ROTATION_TOL_DEG, variant


# --------------------------------------------------------------------------------------------------------------------
# crawling bug (a cycle) and its offset variant


def test_bug_keys_hold_only_the_sway_a_roll_about_its_forward_axis():
    animation = load("crawling_bug")
    frame = animation.path_frame
    assert frame.forward_axis == "X" and frame.frame == "up" and frame.offset_interpolation == "squad"
    eulers = np.array([k.euler for k in animation.keys])
    assert np.all(eulers[:, 1:] == 0)  # no yaw or pitch in the keys: the path gives the heading
    sway = library.get("crawl").param("sway").default
    assert np.abs(eulers[:, 0]).max() == pytest.approx(sway, abs=1e-6)


def test_the_offset_bug_chains_its_strides_continuously():
    animation = load("crawling_bug_offset")
    assert animation.loop_mode == "offset" and animation.repeat >= 3 and animation.cycles == animation.repeat
    compiled = motion.compile(animation)
    span = animation.keys[-1].time - animation.keys[0].time
    joints = animation.keys[0].time + span * np.arange(1, animation.cycles)
    for variant in anim.VARIANTS:
        before, after = compiled.sample(joints - JUST)[variant], compiled.sample(joints + JUST)[variant]
        assert np.linalg.norm(before.location - after.location, axis=1).max() <= JOINT_GAP, variant
        turned = np.degrees(rotations.angle_between(before.rotation, after.rotation))
        assert turned.max() <= JOINT_ROTATION_TOL_DEG, variant  # the heading continues across the joint

        def x(t, v=variant):
            return compiled.sample(t)[v].location

        arriving = (x(joints) - x(joints - SIDE_STEP)) / SIDE_STEP
        leaving = (x(joints + SIDE_STEP) - x(joints)) / SIDE_STEP
        assert np.linalg.norm(arriving - leaving, axis=1).max() <= JOINT_VELOCITY_JUMP, variant
        # every cycle stays on the ground: the transform between cycles is a turn about z (no tilt creeps in)
        t = clip_times(animation, 10)
        z = compiled.sample(t)[variant].location[:, 2]
        first = t <= animation.keys[-1].time
        assert z.min() >= z[first].min() - LEVEL_TOL and z.max() <= z[first].max() + LEVEL_TOL, variant


def test_the_offset_bug_crawls_half_a_circle():
    """6 strides of 30° on a 1.2 m circle centred on the origin: from (0, -1.2) facing +x to (0, 1.2) facing -x."""
    radius, turn, repeat = (fixed.CRAWLING_BUG_OFFSET[k] for k in ("radius", "turn", "repeat"))
    animation = load("crawling_bug_offset")
    samples = motion.compile(animation).sample_frames()["interpolating"]
    total = math.radians(turn * repeat)
    start = np.array(animation.keys[0].location)
    want = np.array([radius * math.sin(total), -radius * math.cos(total), start[2]])
    assert np.abs(samples.location[-1] - want).max() <= END_TOL
    forward = body_axis(samples.rotation[[0, -1]], [1.0, 0.0, 0.0])
    yaw = np.degrees(np.arctan2(forward[:, 1], forward[:, 0]))
    assert abs(yaw[0]) <= END_TOL and abs((yaw[1] - yaw[0]) % 360 - turn * repeat) <= END_TURN_TOL_DEG


def test_the_offset_bug_needs_whole_frame_strides_and_gait_keys():
    for change, message in (
        ({"keys_per_stride": 12}, "multiple of 8"),
        ({"stride_time": 1.01}, "whole number of frames"),
        ({"turn": 0.0}, "turn"),
    ):
        with pytest.raises(ValueError, match=message):
            fixed.offset_crawl(**{**fixed.CRAWLING_BUG_OFFSET, **change})


# --------------------------------------------------------------------------------------------------------------------
# figure-eight: banking


def bank_measured(compiled, t: np.ndarray, variant: str) -> np.ndarray:
    """The roll of the avatar's up (local z) from the up frame's (world z made perpendicular to the forward axis),
    radians, positive towards the left of travel (into a left turn)."""
    rotation = compiled.sample(t)[variant].rotation
    forward = body_axis(rotation, [1.0, 0.0, 0.0])
    up = body_axis(rotation, [0.0, 0.0, 1.0])
    level = np.array([0.0, 0.0, 1.0]) - forward[:, 2:] * forward
    level /= np.linalg.norm(level, axis=1)[:, None]
    left = np.cross(level, forward)
    return np.arctan2(np.sum(up * left, axis=1), np.sum(up * level, axis=1))


def bank_formula(compiled, t: np.ndarray, variant: str, *, capped: bool = True) -> np.ndarray:
    """``bank · atan(v_h² κ_h / g)``, κ_h the signed curvature of the path seen from above, capped at max_bank."""
    frame = compiled.animation.path_frame
    curve = compiled.curves[variant]
    v, a = curve.velocity(t), curve.acceleration(t)
    lateral = (v[:, 0] * a[:, 1] - v[:, 1] * a[:, 0]) / np.hypot(v[:, 0], v[:, 1])  # v_h² κ_h
    angle = frame.bank * np.arctan(lateral / path_frames.GRAVITY)
    cap = math.radians(frame.max_bank)
    return np.clip(angle, -cap, cap) if capped else angle


@pytest.mark.parametrize("rate", RATES)
@pytest.mark.parametrize("variant", anim.VARIANTS)
def test_figure_eight_banks_as_the_formula_says(variant, rate):
    animation = load("figure_eight")
    max_bank = library.get("figure_eight").param("max_bank").default
    assert animation.path_frame.bank == 1.0 and animation.path_frame.max_bank == max_bank
    compiled = motion.compile(animation)
    t = clip_times(animation, rate)
    measured = bank_measured(compiled, t, variant)
    assert np.degrees(np.abs(measured - bank_formula(compiled, t, variant))).max() <= BANK_TOL_DEG
    if variant == "interpolating":  # it banks both ways, and the cap is reached at the tips of the lobes
        assert np.degrees(measured.max()) > 10 and np.degrees(measured.min()) < -10
        wanted = np.degrees(np.abs(bank_formula(compiled, t, variant, capped=False))).max()
        assert wanted > animation.path_frame.max_bank


def test_figure_eight_bank_is_continuous_because_its_curvature_is():
    animation = load("figure_eight")
    assert animation.interpolating == "natural" and animation.closed
    inner = animation.times[1:-1]
    compiled = motion.compile(animation)
    for variant in anim.VARIANTS:
        jump = bank_measured(compiled, inner + JUST, variant) - bank_measured(compiled, inner - JUST, variant)
        assert np.degrees(np.abs(jump)).max() <= BANK_CONTINUITY_DEG, variant
    data = library.shipped_preset("figure_eight")
    data["position"] = {**data["position"], "interpolating": "kochanek_bartels", "options": {"tension": 0.3}}
    c1 = motion.compile(anim.from_dict(data))  # the previous release's family: C1, its curvature jumps at keys
    jump = bank_measured(c1, inner + JUST, "interpolating") - bank_measured(c1, inner - JUST, "interpolating")
    assert np.degrees(np.abs(jump)).max() > C1_BANK_JUMP_DEG


# --------------------------------------------------------------------------------------------------------------------
# loop the loop: the minimal frame


def turning_and_angular_speed(compiled, t: np.ndarray, variant: str) -> tuple[np.ndarray, np.ndarray]:
    """``(|ω|, v κ)`` at ``t``: the rotation's angular speed (central differences of the samples) and the curve's own
    turning rate ``|v × a| / |v|²`` (analytic), rad/s."""
    a = compiled.animation
    t = np.clip(t, a.keys[0].time + OMEGA_STEP, a.clip_end - OMEGA_STEP)
    q0 = compiled.sample(t - OMEGA_STEP)[variant].rotation
    q1 = compiled.sample(t + OMEGA_STEP)[variant].rotation
    omega = rotations.angle_between(q0, q1) / (2 * OMEGA_STEP)
    curve = compiled.curves[variant]
    v, acc = curve.velocity(t), curve.acceleration(t)
    return omega, np.linalg.norm(np.cross(v, acc), axis=1) / np.sum(v * v, axis=1)


@pytest.mark.parametrize("rate", RATES)
@pytest.mark.parametrize("variant", anim.VARIANTS)
def test_loop_the_loop_never_flips(variant, rate):
    animation = load("loop_the_loop")
    assert animation.path_frame.frame == "minimal" and animation.loop_mode == "none"
    compiled = motion.compile(animation)
    t = clip_times(animation, rate)
    omega, turning = turning_and_angular_speed(compiled, t, variant)
    excess = omega - NO_FLIP_RATIO * turning
    assert excess.max() <= OMEGA_NOISE, (t[np.argmax(excess)], excess.max())
    samples = compiled.sample(t)[variant]
    up = body_axis(samples.rotation, [0.0, 0.0, 1.0])
    assert up[np.argmax(samples.location[:, 2]), 2] <= UPSIDE_DOWN  # over the top upside down, riding the track


def test_the_up_frame_would_flip_at_the_top():
    data = library.shipped_preset("loop_the_loop")
    data["rotation"]["frame"] = "up"
    compiled = motion.compile(anim.from_dict(data))
    t = clip_times(compiled.animation, 10)
    omega, turning = turning_and_angular_speed(compiled, t, "interpolating")
    assert (omega / np.maximum(turning, 1e-9)).max() > FLIP_RATIO


def test_the_cart_leaves_the_loop_upright():
    animation = load("loop_the_loop")
    compiled = motion.compile(animation)
    for variant, tol in (("interpolating", UPRIGHT_TOL_DEG), ("approximating", APPROX_UPRIGHT_TOL_DEG)):
        rotation = compiled.sample(animation.times[[0, -1]])[variant].rotation
        assert np.degrees(np.abs(bank_roll(rotation))).max() <= tol, variant
    rolls = np.array([k.euler[0] for k in animation.keys])
    assert abs(rolls[-1]) > 10  # the holonomy the keys give back (28°)
    bare = dataclasses.replace(  # without it, the minimal frame alone leaves rolled by the holonomy
        animation, keys=tuple(dataclasses.replace(k, rotation=(1.0, 0.0, 0.0, 0.0)) for k in animation.keys)
    )
    rotation = motion.compile(bare).sample(animation.times[-1:])["interpolating"].rotation
    assert abs(np.degrees(bank_roll(rotation))[0] + rolls[-1]) <= UPRIGHT_TOL_DEG


def bank_roll(rotation: np.ndarray) -> np.ndarray:
    """The roll of the avatar's up (local z) about its forward axis from the world's up made level, radians."""
    forward = body_axis(rotation, [1.0, 0.0, 0.0])
    up = body_axis(rotation, [0.0, 0.0, 1.0])
    level = np.array([0.0, 0.0, 1.0]) - forward[:, 2:] * forward
    level /= np.linalg.norm(level, axis=1)[:, None]
    return np.arctan2(np.sum(np.cross(level, up) * forward, axis=1), np.sum(up * level, axis=1))


def test_the_track_does_not_meet_itself_and_the_time_law_is_energy():
    animation = load("loop_the_loop")
    compiled = motion.compile(animation)
    t = clip_times(animation, 10)
    x = compiled.sample(t)["interpolating"].location
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(x, axis=0), axis=1))])
    distance = np.linalg.norm(x[:, None] - x[None], axis=2)
    apart = np.abs(arc[:, None] - arc[None]) > 2.0  # points of the track far apart along it
    width = animation.avatar_size * animation.keys[0].scale[1]
    assert distance[apart].min() >= width  # the exit passes the entry beside it, not through it
    speed = np.linalg.norm(compiled.curves["interpolating"].velocity(t), axis=1)
    law = np.sqrt(speed[0] ** 2 - 2 * ballistic.G * (x[:, 2] - x[0, 2]))
    assert np.abs(speed / law - 1).max() <= ENERGY_RTOL


# --------------------------------------------------------------------------------------------------------------------
# ping-pong platform


def test_ping_pong_platform_rests_where_it_turns_round():
    animation = load("ping_pong_platform")
    assert animation.loop_mode == "ping_pong" and animation.repeat == 2 and animation.rotation_mode == "slerp"
    assert all(k.in_velocity == k.out_velocity == (0.0, 0.0, 0.0) for k in animation.keys)
    compiled = motion.compile(animation)
    span = animation.keys[-1].time - animation.keys[0].time
    turns = animation.keys[0].time + span * np.arange(1, animation.cycles)
    ends = np.array([animation.keys[0].time, animation.clip_end])
    for variant, tol in (("interpolating", TURNAROUND_VELOCITY), ("approximating", APPROX_TURNAROUND_VELOCITY)):

        def x(t, v=variant):
            return compiled.sample(t)[v].location

        arriving = (x(turns) - x(turns - SIDE_STEP)) / SIDE_STEP
        leaving = (x(turns + SIDE_STEP) - x(turns)) / SIDE_STEP
        assert np.abs(arriving).max() <= tol and np.abs(leaving).max() <= tol, variant  # C1: 0 on both sides
        assert np.abs(x(ends + [SIDE_STEP, -SIDE_STEP]) - x(ends)).max() / SIDE_STEP <= tol, variant  # ends at rest
        t = clip_times(animation, 10)
        back = t[t <= 2 * span]
        assert np.abs(x(2 * span - back) - x(back)).max() <= MIRROR_TOL, variant  # the way back mirrors the way out
        rotation = compiled.sample(t)[variant].rotation
        assert np.degrees(rotations.angle_between(rotation, rotation[:1])).max() <= MIRROR_TOL  # it does not turn


def test_ping_pong_platform_waits_at_its_stops():
    animation = load("ping_pong_platform")
    compiled = motion.compile(animation)
    keys = animation.keys
    wait = 2 * (keys[1].time - keys[0].time)
    t = clip_times(animation, 10)
    x = compiled.sample(t)["interpolating"].location
    for stop in (keys[0].location, keys[-1].location):
        at = np.all(np.abs(x - np.array(stop)) <= MIRROR_TOL, axis=1)
        assert at.sum() / (animation.fps * 10) >= wait * (animation.cycles // 2)  # about a wait per visit, exactly


def test_follow_path_is_refused_with_ping_pong():
    data = library.shipped_preset("ping_pong_platform")
    data["rotation"] = {"interpolation": "follow_path", "euler_order": "XYZ"}
    with pytest.raises(anim.PresetError, match="ping_pong"):
        anim.from_dict(data)


@pytest.mark.parametrize(
    ("build", "numbers", "change", "message"),
    [
        (fixed.ride_the_loop, fixed.LOOP_THE_LOOP, {"shift": 0.2}, "clear the cart"),
        (fixed.ride_the_loop, fixed.LOOP_THE_LOOP, {"top_speed_margin": 0.9}, "fall off"),
        (fixed.ride_the_loop, fixed.LOOP_THE_LOOP, {"transition": 0.5}, "transition"),
        (fixed.shuttle, fixed.PING_PONG_PLATFORM, {"wait": 0.03}, "whole number of frames"),
    ],
)
def test_the_showcases_refuse_numbers_that_break_their_promise(build, numbers, change, message):
    with pytest.raises(ValueError, match=message):
        build(**{**numbers, **change})
