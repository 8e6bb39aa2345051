"""The generators keep their physics for every value in range, measured on the compiled Motion (numpy; scipy for
the pendulum's oracle): the bounce over a grid of its parameters (free fall in flight, never under the ground, apex
heights falling by e², volume kept), the jump's parabola, the spin's constant angular velocity, the hover, pulse,
orbit and wobble against their closed forms, punches and shakes returning to the start."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
from scipy.special import ellipk

from canned_animations.core import animation as anim
from canned_animations.core import library, motion, rotations
from canned_animations.core.library import impulse, swing

FINE = 240  # samples per second for measurements between frames (10x the presets' 24 fps)
BALLISTIC_RTOL = 0.01  # in flight |a - (0, 0, -g)| / g by second differences (measured 0.34 % over the grid)
GROUND_TOL = 1e-6  # m: the bottom (z - radius sz) is never further under the ground (keys rounded to 1e-6)
APEX_TOL = 2e-5  # m: apex heights (vertex of a parabola fitted to each flight) vs e² times the last (measured 5.2e-6)
FLIGHT_VOLUME_TOL = 0.01  # sx sy sz - 1 in flight (measured 0.66 %: the stretch keys' Hermite between them)
CONTACT_VOLUME_TOL = 0.055  # ... in a contact, whose linear segments lerp each factor (4.98 % mid-way at squash 0.4)
KEY_VOLUME_TOL = 1e-5  # ... at the keys themselves (each factor rounded to 1e-6)
MIN_FLIGHT_TRIPLES = 8  # second differences measured per parameter set, at least
STRIPPED_ERROR = 0.3  # without their velocities the same keys miss free fall by more than this share of g
GRID_SWEEP = 5  # values per parameter swept one at a time (the others at their defaults)
GRID_RANDOM = 60  # random points of the whole box

HERMITE_SINE_RTOL = 0.003  # 8 Hermite keys per period with exact slopes vs the sine, of its amplitude (0.09 %)
SPIN_RATE_RTOL = 1e-9  # slerp between quarter-turn keys about one axis: one angular velocity (measured 7e-14)
CIRCLE_RTOL = 2e-4  # the orbit's radius and speed: 16 Hermite pieces with the exact tangent (measured 6e-5)
WOBBLE_RTOL = 0.02  # squad through 6 keys per half swing vs the damped oscillator, of the amplitude (measured 1.4 %)
HEADING_TOL_DEG = 0.01  # follow_path faces along the velocity (by central differences at 960 Hz)
PENDULUM_PERIOD_RTOL = 5e-6  # the period vs 4 sqrt(L/g) K(sin(a/2)) (scipy), the rod rounded to 1e-6 m (1.1e-6)


def sampled(animation: anim.Animation, rate: float = FINE) -> motion.Samples:
    t = np.arange(animation.keys[0].time, animation.keys[-1].time, 1 / rate)
    return motion.compile(animation).sample(t)["interpolating"]


def second_differences(values: np.ndarray, dt: float) -> np.ndarray:
    return (values[2:] - 2 * values[1:-1] + values[:-2]) / dt**2


# --------------------------------------------------------------------------------------------------------------------
# bounce over a grid of its parameters

BOUNCE = library.get("bounce")


def grid() -> list[dict]:
    """The defaults; each parameter swept over its range, the others at their defaults; every corner of the five
    that shape the contacts (12 bounces); random points of the whole box. Open bounds are approached within 1e-3."""

    def ends(p):
        inset = 1e-3 * (p.maximum - p.minimum)
        return (p.minimum + inset * p.open_min, p.maximum - inset * p.open_max)

    def typed(p, value):
        return int(round(value)) if p.kind is int else float(value)

    points = [{}]
    points += [{p.name: typed(p, v)} for p in BOUNCE.params for v in np.linspace(*ends(p), GRID_SWEEP)]
    shaping = [BOUNCE.param(n) for n in ("height", "restitution", "size", "squash", "gravity")]
    for values in itertools.product(*(ends(p) for p in shaping)):
        points.append(dict(zip((p.name for p in shaping), values, strict=True)) | {"bounces": 12})
    rng = np.random.default_rng(13)  # any draw will do: the points are fixed by the seed
    for _ in range(GRID_RANDOM):
        points.append({p.name: typed(p, rng.uniform(*ends(p))) for p in BOUNCE.params})
    return points


GRID = grid()


def flights_shown(params: dict) -> int:
    """How many flights a player can see: the drop and every bounce whose flight lasts a frame (1/24 s) or more;
    flight k of a ball dropped from h lasts 2 sqrt(2 h e^(2k) / g)."""
    h, e, g = params["height"], params["restitution"], params["gravity"]
    return 1 + sum(1 for k in range(1, params["bounces"] + 1) if 2 * math.sqrt(2 * h * e ** (2 * k) / g) >= 1 / 24)


@dataclasses.dataclass
class Bounce:
    params: dict
    samples: motion.Samples
    contact: np.ndarray  # per sample: on the ground (centre at or below its resting height) or a bounce's lowest

    @property
    def radius(self) -> float:
        return self.params["size"] / 2

    def flight_triples(self) -> np.ndarray:
        """Second differences whose three samples are all in one flight (no contact sample among them)."""
        c = self.contact
        return ~(c[:-2] | c[1:-1] | c[2:])

    def flights(self) -> list[np.ndarray]:
        edges = np.flatnonzero(np.diff(self.contact.astype(int))) + 1
        return [run for run in np.split(np.arange(len(self.contact)), edges) if not self.contact[run[0]]]


def measure(params: dict) -> Bounce:
    params = BOUNCE.defaults() | params
    s = sampled(BOUNCE.animation(params))
    z = s.location[:, 2]
    lowest = np.zeros(len(z), dtype=bool)
    lowest[1:-1] = (z[1:-1] <= z[:-2]) & (z[1:-1] <= z[2:])  # in flight z is a parabola: no minimum inside
    return Bounce(params, s, (z - params["size"] / 2 <= 1e-7) | lowest)


@pytest.fixture(scope="module")
def bounces() -> list[Bounce]:
    return [measure(p) for p in GRID]


def test_in_flight_the_acceleration_is_gravity(bounces):
    for b in bounces:
        flying = b.flight_triples()
        assert flying.sum() >= MIN_FLIGHT_TRIPLES, b.params
        acceleration = second_differences(b.samples.location, 1 / FINE)[flying]
        error = np.linalg.norm(acceleration - [0.0, 0.0, -b.params["gravity"]], axis=1).max()
        assert error <= BALLISTIC_RTOL * b.params["gravity"], (b.params, error)


def test_the_velocities_make_the_parabolas():
    """The check can fail: the default ball's keys with their family's own tangents are no free fall."""
    b = measure({})
    animation = BOUNCE.animation()
    plain = dataclasses.replace(
        animation,
        keys=tuple(
            dataclasses.replace(k, in_velocity=None, out_velocity=None, velocity_broken=False) for k in animation.keys
        ),
    )
    s = sampled(plain)
    flying = b.flight_triples()
    error = np.linalg.norm(second_differences(s.location, 1 / FINE)[flying] - [0, 0, -b.params["gravity"]], axis=1)
    assert error.max() > STRIPPED_ERROR * b.params["gravity"]


def test_the_bottom_never_goes_under_the_ground(bounces):
    for b in bounces:
        bottom = b.samples.location[:, 2] - b.radius * b.samples.scale[:, 2]
        assert bottom.min() >= -GROUND_TOL, (b.params, bottom.min())
        keys = BOUNCE.animation(b.params).keys
        assert min(k.location[2] - b.radius * k.scale[2] for k in keys) >= -GROUND_TOL


def test_the_apex_heights_fall_by_e_squared(bounces):
    for b in bounces:
        t, z = b.samples.time, b.samples.location[:, 2]
        flights = [run for run in b.flights() if len(run) >= 3]
        assert len(flights) == flights_shown(b.params), b.params
        apexes = []
        for run in flights:  # the vertex of the parabola through the flight's samples
            a, slope, c = np.polyfit(t[run], z[run], 2)
            assert a == pytest.approx(-b.params["gravity"] / 2, rel=BALLISTIC_RTOL)
            apexes.append(c - slope * slope / (4 * a) - b.radius)
        apexes = np.array(apexes)
        assert abs(apexes[0] - b.params["height"]) <= APEX_TOL, b.params
        e2 = b.params["restitution"] ** 2
        assert np.abs(apexes[1:] - e2 * apexes[:-1]).max(initial=0.0) <= APEX_TOL, (b.params, apexes)


def test_the_volume_is_kept(bounces):
    for b in bounces:
        volume = np.prod(b.samples.scale, axis=1) - 1
        assert np.abs(volume[~b.contact]).max(initial=0.0) <= FLIGHT_VOLUME_TOL, b.params
        assert np.abs(volume[b.contact]).max(initial=0.0) <= CONTACT_VOLUME_TOL, b.params
        keys = BOUNCE.animation(b.params).keys
        assert max(abs(math.prod(k.scale) - 1) for k in keys) <= KEY_VOLUME_TOL


def test_a_rigid_ball_bounces_in_one_key_and_keeps_its_shape():
    animation = BOUNCE.animation({"squash": 0})
    assert {k.scale for k in animation.keys} == {(1.0, 1.0, 1.0)}
    contacts = [k for k in animation.keys if k.in_velocity is not None and k.in_velocity[2] < 0]
    assert len(contacts) == 5 and all(k.location[2] == 0.25 for k in contacts)
    e = BOUNCE.param("restitution").default
    for k in contacts[:-1]:  # the velocity turns at the key: e times the impact speed leaves
        assert k.out_velocity[2] == pytest.approx(-e * k.in_velocity[2], abs=1e-6)
    assert "rigid" in animation.description


def test_a_flight_shorter_than_a_frame_is_left_out():
    animation = BOUNCE.animation({"restitution": 0.1, "bounces": 6, "height": 0.5})
    assert flights_shown(BOUNCE.defaults() | {"restitution": 0.1, "bounces": 6, "height": 0.5}) == 2
    assert "bouncing 1 times (of the 6 asked" in animation.description


# --------------------------------------------------------------------------------------------------------------------
# the others against their closed forms


@pytest.mark.parametrize("params", [{}, {"squash": 0}, {"distance": 0, "height": 5, "gravity": 1.62}])
def test_the_jump_flies_one_exact_parabola(params):
    generator = library.get("jump")
    p = generator.defaults() | params
    animation = generator.animation(params)
    off = next(k for k in animation.keys if k.out_velocity is not None and k.out_velocity[2] > 0)
    land = next(k for k in animation.keys if k.in_velocity is not None and k.in_velocity[2] < 0)
    rise = math.sqrt(2 * p["gravity"] * p["height"])
    assert land.time - off.time == pytest.approx(2 * rise / p["gravity"], abs=1e-6)
    t = np.linspace(off.time, land.time, 201)
    s = motion.compile(animation).sample(t)["interpolating"]
    a = second_differences(s.location, t[1] - t[0])
    assert np.abs(a - [0.0, 0.0, -p["gravity"]]).max() <= BALLISTIC_RTOL * p["gravity"]
    top = s.location[:, 2].max() - p["size"] / 2
    assert top == pytest.approx(p["height"], abs=1e-5)
    whole = sampled(animation)
    assert (whole.location[:, 2] - p["size"] / 2 * whole.scale[:, 2]).min() >= -GROUND_TOL
    assert animation.keys[-1].location[0] == pytest.approx(p["distance"], abs=1e-6)


@pytest.mark.parametrize("params", [{}, {"tilt": 35.0, "clockwise": True, "period": 0.25}])
def test_the_spin_turns_at_one_constant_angular_velocity(params):
    generator = library.get("spin")
    animation = generator.animation(params)
    p = generator.defaults() | params
    s = sampled(animation)
    q = s.rotation
    steps = 2 * np.array(
        [rotations.log(rotations.multiply(rotations.conjugate(a), b))[1:] for a, b in zip(q[:-1], q[1:], strict=True)]
    )
    omega = steps * FINE  # body-frame angular velocity
    expected = 2 * math.pi / animation.duration * (-1 if p["clockwise"] else 1)
    assert np.abs(omega - [0.0, 0.0, expected]).max() <= SPIN_RATE_RTOL * abs(expected)
    world_axis = rotations.rotate_vectors(q, np.array([0.0, 0.0, 1.0]))
    tilt = math.radians(p["tilt"])
    assert np.abs(world_axis - [math.sin(tilt), 0.0, math.cos(tilt)]).max() <= 1e-6


@pytest.mark.parametrize("params", [{}, {"amplitude": 2.0, "period": 0.25}])
def test_the_hover_is_a_sine(params):
    generator = library.get("hover")
    p = generator.defaults() | params
    animation = generator.animation(params)
    s = sampled(animation)
    w = 2 * math.pi / animation.duration
    assert np.abs(s.location[:, 2] - p["height"] - p["amplitude"] * np.sin(w * s.time)).max() <= (
        HERMITE_SINE_RTOL * p["amplitude"]
    )


@pytest.mark.parametrize("keep_volume", [False, True])
def test_the_pulse_swells_as_its_law_and_keeps_the_volume_if_asked(keep_volume):
    generator = library.get("pulse")
    amount = generator.param("amount").maximum
    animation = generator.animation({"amount": amount, "keep_volume": keep_volume})
    s = sampled(animation)
    law = 1 + amount * (1 - np.cos(2 * math.pi * s.time / animation.duration)) / 2
    assert np.abs(s.scale[:, 2] - law).max() <= HERMITE_SINE_RTOL * amount
    volume = np.prod(s.scale, axis=1)
    if keep_volume:
        assert np.abs(volume - 1).max() <= HERMITE_SINE_RTOL
    else:
        assert np.abs(volume - law**3).max() <= 4 * HERMITE_SINE_RTOL * amount


@pytest.mark.parametrize("params", [{}, {"incline": 60.0, "clockwise": True, "radius": 20.0, "period": 0.5}])
def test_the_orbit_keeps_its_circle_and_speed_and_faces_along_it(params):
    generator = library.get("orbit")
    p = generator.defaults() | params
    animation = generator.animation(params)
    s = sampled(animation, rate=4 * FINE)
    centre = np.array([0.0, 0.0, p["height"]])
    assert np.abs(np.linalg.norm(s.location - centre, axis=1) / p["radius"] - 1).max() <= CIRCLE_RTOL
    speed = np.linalg.norm(np.diff(s.location, axis=0), axis=1) * 4 * FINE
    assert np.abs(speed / (2 * math.pi * p["radius"] / animation.duration) - 1).max() <= CIRCLE_RTOL
    forward = rotations.rotate_vectors(s.rotation[1:-1], np.array([1.0, 0.0, 0.0]))
    chord = s.location[2:] - s.location[:-2]  # central differences: along the tangent to second order
    heading = chord / np.linalg.norm(chord, axis=1)[:, None]
    assert np.degrees(np.arccos(np.clip(np.sum(forward * heading, axis=1), -1, 1))).max() <= HEADING_TOL_DEG


@pytest.mark.parametrize("params", [{}, {"damping": 0.9, "frequency": 8.0, "pivot": 1.0}, {"damping": 0.02}])
def test_the_wobble_is_the_damped_oscillator_and_comes_to_rest(params):
    generator = library.get("wobble")
    p = generator.defaults() | params
    animation = generator.animation(params)
    s = sampled(animation, rate=4 * FINE)
    exact, _ = swing.wobble_angle(s.time, angle=p["angle"], frequency=p["frequency"], damping=p["damping"])
    up = rotations.rotate_vectors(s.rotation, np.array([0.0, 0.0, 1.0]))
    angle = np.degrees(np.arctan2(up[:, 0], up[:, 2]))
    assert np.abs(angle - exact).max() <= WOBBLE_RTOL * p["angle"]
    pivot = np.array([0.0, 0.0, p["height"] - p["pivot"]])
    assert np.abs(np.linalg.norm(s.location - pivot, axis=1) - p["pivot"]).max() <= 1e-3 * max(p["pivot"], 1e-3)
    last = animation.keys[-1]
    assert last.rotation == (1.0, 0.0, 0.0, 0.0) and last.in_velocity == (0.0, 0.0, 0.0)
    assert abs(exact[-1]) <= 2 * swing.SETTLED * p["angle"]  # at rest where the oscillator has died down


def test_the_pendulum_takes_its_gravity():
    for gravity in (1.62, 24.79):
        animation = library.get("pendulum").animation({"gravity": gravity})
        length = float(animation.description.split(" m rod")[0].split()[-1])
        k = math.sin(math.radians(35.0) / 2)
        exact = 4 * math.sqrt(length / gravity) * ellipk(k * k)
        assert animation.duration == pytest.approx(exact, rel=PENDULUM_PERIOD_RTOL)


@pytest.mark.parametrize("name", ["punch_position", "punch_rotation", "punch_scale"])
def test_a_punch_swings_round_the_start_and_dies_out(name):
    generator = library.get(name)
    animation = generator.animation()
    first, last = animation.keys[0], animation.keys[-1]
    assert first.location == last.location and first.scale == last.scale and first.rotation == last.rotation
    times, values, slopes = impulse.punch_profile(1.0, 10.0, 1.0)
    peaks = np.abs(values[1:-1])
    assert np.allclose(np.diff(peaks), -peaks[0] / len(peaks)) and peaks[0] == 1  # linear decay (DOTween's)
    assert np.all(np.sign(values[1:-1]) == np.where(np.arange(len(peaks)) % 2, -1, 1))
    assert np.all(slopes[1:] == 0)  # at rest at every turning point and at the end


def test_a_punch_position_follows_its_profile_exactly():
    animation = library.get("punch_position").animation({"z": 1.0})
    times, values, _ = impulse.punch_profile(1.0, 10.0, 1.0)
    s = motion.compile(animation).sample(times)["interpolating"]
    assert np.abs(s.location[:, 2] - 1.0 - values).max() <= 1e-6
    fine = sampled(animation)
    assert fine.location[:, 2].max() <= 2.0 + 1e-6 and fine.location[:, 2].min() >= 0.0 - 1e-6  # no overshoot


@pytest.mark.parametrize("randomness", [0.0, 45.0, 180.0])
def test_a_shake_turns_away_by_at_most_its_randomness_and_fades(randomness):
    times, offsets = impulse.shake_offsets(
        strength=0.3, duration=1.0, vibrato=10.0, randomness=randomness, fade_out=True, seed=4, stream=0
    )
    assert len(times) == 11 and np.all(offsets[[0, -1]] == 0)
    size = np.linalg.norm(offsets[1:-1], axis=1)
    assert np.allclose(size, 0.3 * (1 - np.arange(9) / 9))
    d = offsets[1:-1] / size[:, None]
    turned = np.degrees(np.arccos(np.clip(-np.sum(d[1:] * d[:-1], axis=1), -1, 1)))  # from straight back
    assert turned.max() <= randomness + 1e-6
    if randomness == 180.0:
        assert turned.max() > 90.0
