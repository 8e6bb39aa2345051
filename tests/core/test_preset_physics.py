"""The physics presets measured as a player sees them: the bouncing ball on its baked CSV (the interpolating
animation, once per frame, written and read back by ``formats.samples_csv``) and between frames; the pendulum against
the exact large-amplitude solution (scipy's Jacobi elliptic functions as the independent oracle)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.special import ellipj, ellipk

from canned_animations.core import animation as anim
from canned_animations.core import library, motion, rotations
from canned_animations.core.library import ballistic, swing
from canned_animations.formats import samples_csv

PRESETS = Path(__file__).resolve().parents[2] / "presets"
G = ballistic.G

BALLISTIC_RTOL = 0.01  # in flight the acceleration is (0, 0, -g) to this fraction of g at every frame (measured 5e-5)
IN_FLIGHT_SHARE = 0.75  # ... and most frames are in flight (59 of the 73 second differences)
GROUND_TOL = 1e-4  # m: the ball's bottom is never further under the ground (measured: never under it at all)
FINE = 10  # times the frame rate, for measurements between frames
CONTACT_SAMPLES = 1001  # samples across each contact (shorter than a frame)
FREE_FALL_TOL = 1e-9  # m: the first frame is the free fall from rest
APEX_RATIO_TOL = 1e-5  # successive apex heights (fitted to the frames of each flight) in the ratio e² (measured 4e-7)
KEY_TOL = 1e-6  # values in the files are rounded to 6 decimals
TURN_TOL = 1e-3  # m/s: the contact's chords are the flights' velocities (rounded keys 14 ms apart: ~1e-4)
FLIGHT_VOLUME_TOL = 0.005  # sx·sy·sz between keys in flight (measured 0.2 %)
CONTACT_VOLUME_TOL = 0.04  # ... and across a contact, whose linear segments lerp the scale (measured 3.5 %)
STRIPPED_ERROR = 0.5  # without its velocities the same keys' flights miss free fall by more than this fraction of g

ELLIPTIC_TOL = 1e-12  # the numpy-only Jacobi functions vs scipy's
ODE_RTOL = 1e-6  # theta' and theta'' = -(g/L) sin(theta) by central differences (step 1e-4 s: ~1e-8 relative)
ENERGY_TOL = 1e-12  # theta'^2 / 2 - (g/L) cos(theta) is constant
CIRCLE_TOL = 1e-3  # m: the sphere keeps to its circle at every frame and between frames (measured 0.43 mm)
EXACT_TOL = 1e-3  # m: ... and to the exact pendulum's position at that time (measured 0.45 mm)
ROD_TOL_DEG = 0.25  # the sphere turns with the rod: its down axis vs the pivot-to-sphere direction (measured 0.087°)
SPARSE_KEYS = 8  # with this many keys per period the path leaves its circle by more than CIRCLE_TOL (1.7 mm)
SLERP_ROD_DEG = 1.0  # slerp between the same keys lags the rod by more than this (1.1°): squad it is
PIVOT = np.array([0.0, 0.0, 2.0])


def load(name: str) -> anim.Animation:
    return anim.load(PRESETS / f"{name}.json")


def bounce_default(option: str):
    """The bounce generator's default for ``option`` (the shipped bouncing ball is made with the defaults)."""
    return library.get("bounce").param(option).default


# --------------------------------------------------------------------------------------------------------------------
# bouncing ball


@pytest.fixture(scope="module")
def ball_csv(tmp_path_factory) -> motion.Samples:
    """The interpolating ball baked to CSV and read back (the file a game engine would import)."""
    samples = motion.compile(load("bouncing_ball")).sample_frames()["interpolating"]
    path = tmp_path_factory.mktemp("csv") / "bouncing_ball.interpolating.csv"
    samples_csv.write_csv(samples, path)
    back = samples_csv.read_csv(path, variant="interpolating", fps=samples.fps)
    assert np.array_equal(back.location, samples.location) and np.array_equal(back.time, samples.time)
    return back


def ball_phases(animation) -> tuple[list[tuple[float, float]], np.ndarray]:
    """The flights as ``(start, end)`` times (the drop, then lift-off to touch-down) and the contacts' key indices
    ``(touch-down, squash, lift-off)`` rows, read from the keys' fields (a contact is two linear segments)."""
    keys, times = animation.keys, animation.times
    touch = [i for i, k in enumerate(keys) if k.interpolation == "linear" and k.in_velocity is not None]
    contacts = np.array([(i, i + 1, i + 2) for i in touch])
    starts = [times[0], *times[contacts[:-1, 2]]]
    return list(zip(starts, times[contacts[:, 0]], strict=True)), contacts


def in_flight(time: np.ndarray, flights) -> np.ndarray:
    """Per second difference (frames i-1, i, i+1): all three frames in one flight."""
    inside = np.zeros(len(time) - 2, dtype=bool)
    for start, end in flights:
        inside |= (time[:-2] >= start) & (time[2:] <= end)
    return inside


def second_differences(samples) -> np.ndarray:
    dt = 1 / samples.fps
    p = samples.location
    return (p[2:] - 2 * p[1:-1] + p[:-2]) / dt**2


def bottom(samples, radius: float) -> np.ndarray:
    """The sphere's lowest point with its vertical scale."""
    return samples.location[:, 2] - radius * samples.scale[:, 2]


def test_ball_flights_are_free_fall_at_every_frame(ball_csv):
    animation = load("bouncing_ball")
    flights, _ = ball_phases(animation)
    acceleration = second_differences(ball_csv)
    flying = in_flight(ball_csv.time, flights)
    assert flying.sum() >= IN_FLIGHT_SHARE * len(flying)
    error = np.linalg.norm(acceleration[flying] - [0.0, 0.0, -G], axis=1)
    assert error.max() <= BALLISTIC_RTOL * G, error.max()
    # the velocities are what makes it so: the same keys with their family's own tangents are no parabolas
    plain = dataclasses.replace(
        animation,
        keys=tuple(
            dataclasses.replace(k, in_velocity=None, out_velocity=None, velocity_broken=False) for k in animation.keys
        ),
    )
    stripped = second_differences(motion.compile(plain).sample_frames()["interpolating"])
    assert np.linalg.norm(stripped[flying] - [0.0, 0.0, -G], axis=1).max() > STRIPPED_ERROR * G


def test_ball_is_dropped_from_rest(ball_csv):
    animation = load("bouncing_ball")
    drift = bounce_default("speed")
    curve = motion.compile(animation).curves["interpolating"]
    assert np.abs(curve.velocity(animation.times[:1])[0] - [drift, 0.0, 0.0]).max() <= FREE_FALL_TOL  # at rest
    t1 = ball_csv.time[1]
    z0 = animation.keys[0].location[2]
    assert abs(ball_csv.location[1, 2] - (z0 - G * t1**2 / 2)) <= FREE_FALL_TOL
    assert ball_csv.location[1, 0] == pytest.approx(drift * t1, abs=FREE_FALL_TOL)


def test_ball_apex_heights_decay_by_e_squared(ball_csv):
    animation = load("bouncing_ball")
    radius = animation.avatar_size / 2
    flights, _ = ball_phases(animation)
    apexes = []
    for start, end in flights:  # each flight's frames are one parabola: its vertex is the apex
        inside = (ball_csv.time >= start) & (ball_csv.time <= end)
        a, b, c = np.polyfit(ball_csv.time[inside], ball_csv.location[inside, 2], 2)
        assert a == pytest.approx(-G / 2, rel=BALLISTIC_RTOL)
        apexes.append(c - b * b / (4 * a) - radius)
    apexes = np.array(apexes)
    e = bounce_default("restitution")
    assert apexes[0] == pytest.approx(bounce_default("height"), abs=KEY_TOL)
    assert np.abs(apexes[1:] / apexes[:-1] - e**2).max() <= APEX_RATIO_TOL


def test_ball_bottom_never_goes_under_the_ground(ball_csv):
    animation = load("bouncing_ball")
    radius = animation.avatar_size / 2
    compiled = motion.compile(animation)
    assert bottom(ball_csv, radius).min() >= -GROUND_TOL
    for variant, samples in compiled.sample_frames(FINE * animation.fps).items():
        assert bottom(samples, radius).min() >= -GROUND_TOL, variant
    _, contacts = ball_phases(animation)
    for touch, _, lift in contacts:  # a contact is shorter than a frame: sample it densely
        t = np.linspace(animation.times[touch], animation.times[lift], CONTACT_SAMPLES)
        for variant, samples in compiled.sample(t).items():
            assert bottom(samples, radius).min() >= -GROUND_TOL, variant


def test_ball_velocity_turns_at_the_squash():
    """Touch-down arrives at the impact speed and the linear compression keeps it; at the squash key the velocity
    turns to e times it, which the rebound keeps up to lift-off, where the next parabola starts with it."""
    animation = load("bouncing_ball")
    e, drift = bounce_default("restitution"), bounce_default("speed")
    chain = motion.compile(animation).curves["interpolating"]
    cp, h = chain.control_points, np.diff(chain.times)
    arrive = np.concatenate([[[np.nan] * 3], 3 * (cp[:, 3] - cp[:, 2]) / h[:, None]])  # per key
    leave = np.concatenate([3 * (cp[:, 1] - cp[:, 0]) / h[:, None], [[np.nan] * 3]])
    _, contacts = ball_phases(animation)
    for touch, squash, lift in contacts:
        impact = animation.keys[touch].in_velocity
        assert np.abs(arrive[touch] - impact).max() <= KEY_TOL
        assert np.abs(leave[touch] - impact).max() <= TURN_TOL  # C1 at touch-down
        assert np.abs(arrive[squash] - impact).max() <= TURN_TOL
        rebound = np.array([drift, 0.0, -e * impact[2]])
        assert np.abs(leave[squash] - rebound).max() <= TURN_TOL  # the broken key: the velocity turns here
        assert np.abs(arrive[lift] - rebound).max() <= TURN_TOL
        if lift < len(animation.keys) - 1:
            assert np.abs(leave[lift] - rebound).max() <= TURN_TOL  # C1 at lift-off


def test_ball_keeps_its_volume():
    animation = load("bouncing_ball")
    scale = np.array([k.scale for k in animation.keys])
    assert np.abs(np.prod(scale, axis=1) - 1).max() <= 4 * KEY_TOL  # every key
    compiled = motion.compile(animation)
    t = np.linspace(animation.times[0], animation.times[-1], 100_001)
    volume = np.prod(compiled.sample(t)["interpolating"].scale, axis=1)
    flights, _ = ball_phases(animation)
    flying = np.zeros(len(t), dtype=bool)
    for start, end in flights:
        flying |= (t >= start) & (t <= end)
    assert np.abs(volume[flying] - 1).max() <= FLIGHT_VOLUME_TOL
    assert np.abs(volume[~flying] - 1).max() <= CONTACT_VOLUME_TOL


# --------------------------------------------------------------------------------------------------------------------
# pendulum


@pytest.mark.parametrize("m", [0.0, 0.09, 0.5, 0.9, 0.999])
def test_jacobi_functions_match_scipy(m):
    u = np.linspace(-12.0, 12.0, 2001)
    ours = swing.jacobi_sn_cn_dn(u, m)
    theirs = ellipj(u, m)[:3]
    for name, a, b in zip(("sn", "cn", "dn"), ours, theirs, strict=True):
        assert np.abs(a - b).max() <= ELLIPTIC_TOL, name
    with pytest.raises(ValueError, match="m must be"):
        swing.jacobi_sn_cn_dn(u, 1.0)


def test_pendulum_motion_is_the_exact_solution():
    length, amplitude = 1.4816, 35.0
    theta0 = math.radians(amplitude)
    period = swing.pendulum_period(length, amplitude)
    k = math.sin(theta0 / 2)
    assert period == pytest.approx(4 * math.sqrt(length / G) * ellipk(k * k), rel=1e-14)
    theta, rate = swing.pendulum_motion(np.array([0.0, period / 4, period / 2, period]), length, amplitude)
    assert np.allclose(theta, [theta0, 0.0, -theta0, theta0], atol=1e-12)
    assert np.allclose(rate[[0, 2, 3]], 0.0, atol=1e-12) and rate[1] < 0  # released from rest, swinging down
    t = np.linspace(0.0, period, 1001)
    theta, rate = swing.pendulum_motion(t, length, amplitude)
    energy = rate**2 / 2 - G / length * np.cos(theta)
    assert np.ptp(energy) <= ENERGY_TOL * abs(energy).max()
    step = 1e-4
    behind, _ = swing.pendulum_motion(t - step, length, amplitude)
    ahead, _ = swing.pendulum_motion(t + step, length, amplitude)
    assert np.allclose((ahead - behind) / (2 * step), rate, rtol=0, atol=ODE_RTOL * np.abs(rate).max())
    accel = (ahead - 2 * theta + behind) / step**2
    assert np.allclose(accel, -G / length * np.sin(theta), rtol=0, atol=ODE_RTOL * G / length)


def exact_pendulum(t, length, amplitude_deg):
    """The sphere's position and velocity from scipy (independent of core.library.swing)."""
    k = math.sin(math.radians(amplitude_deg) / 2)
    omega = math.sqrt(G / length)
    sn, cn, _, _ = ellipj(ellipk(k * k) - omega * np.asarray(t), k * k)
    theta, rate = 2 * np.arcsin(k * sn), -2 * k * omega * cn
    position = PIVOT + length * np.stack([np.sin(theta), 0 * theta, -np.cos(theta)], axis=1)
    velocity = length * rate[:, None] * np.stack([np.cos(theta), 0 * theta, np.sin(theta)], axis=1)
    return position, velocity, theta


def rod_length(animation) -> float:
    z = np.array([k.location[2] for k in animation.keys])
    return float(PIVOT[2] - z.min())


def test_pendulum_keys_carry_the_exact_motion():
    animation = load("pendulum")
    assert len(animation.keys) == swing.KEYS_PER_PERIOD + 1  # the keys per period and the seam
    length = rod_length(animation)
    position, velocity, theta = exact_pendulum(animation.times, length, 35.0)
    assert np.abs(np.array([k.location for k in animation.keys]) - position).max() <= 2 * KEY_TOL
    assert np.abs(np.array([k.in_velocity for k in animation.keys]) - velocity).max() <= 2 * KEY_TOL
    assert not any(k.velocity_broken for k in animation.keys)
    pitch = np.array([k.euler[1] for k in animation.keys])
    assert np.abs(pitch + np.degrees(theta)).max() <= KEY_TOL  # turned with the rod


def circle_errors(animation, fps: float) -> tuple[float, float, float]:
    """At ``fps``: the largest distance of the sphere from its circle, from the exact pendulum at that time, and the
    largest angle (degrees) between its down axis and the rod (pivot to sphere)."""
    samples = motion.compile(animation).sample_frames(fps)["interpolating"]
    length = rod_length(animation)
    arm = samples.location - PIVOT
    off = np.abs(np.linalg.norm(arm, axis=1) - length).max()
    exact, _, _ = exact_pendulum(samples.time, length, 35.0)
    apart = np.linalg.norm(samples.location - exact, axis=1).max()
    down = rotations.rotate_vectors(samples.rotation, np.array([0.0, 0.0, -1.0]))
    cos = np.sum(down * arm, axis=1) / np.linalg.norm(arm, axis=1)
    return float(off), float(apart), float(np.degrees(np.arccos(np.clip(cos, -1, 1))).max())


@pytest.mark.parametrize("rate", [1, FINE])
def test_pendulum_keeps_to_its_circle_and_its_rod(rate):
    animation = load("pendulum")
    off, apart, rod = circle_errors(animation, rate * animation.fps)
    assert off <= CIRCLE_TOL and apart <= EXACT_TOL and rod <= ROD_TOL_DEG, (off, apart, rod)


def pendulum_with(*, keys_per_period: int) -> dict:
    """The pendulum generator's preset at its defaults with another key count."""
    return swing.pendulum_preset(**library.get("pendulum").defaults(), keys_per_period=keys_per_period)


def test_pendulum_needs_its_key_count_and_squad():
    animation = load("pendulum")
    sparse = anim.from_dict(pendulum_with(keys_per_period=SPARSE_KEYS))
    assert circle_errors(sparse, FINE * sparse.fps)[0] > CIRCLE_TOL
    slerp = dataclasses.replace(animation, rotation_mode="slerp")
    assert circle_errors(slerp, animation.fps)[2] > SLERP_ROD_DEG
    with pytest.raises(ValueError, match="multiple of 4"):
        pendulum_with(keys_per_period=10)
