"""The shipped presets: valid, canonical, each the output of its generator, and each keeping its promise in numbers
(measured on ``core.animation.sample`` and the loader's curves; numpy only)."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from canned_animations.core import animation as anim
from canned_animations.core import easing as easings
from canned_animations.core import library, motion, rotations
from canned_animations.core.library import ballistic, paths, swing

ROOT = Path(__file__).resolve().parents[2]
PRESETS = ROOT / "presets"
SCHEMA = json.loads((PRESETS / "schema.json").read_text(encoding="utf-8"))
NAMES = sorted(library.SHIPPED)
BOUNCE, CRAWL = library.get("bounce"), library.get("crawl")
G = ballistic.G

THROUGH_KEYS_TOL = 1e-9  # an interpolating curve hits its keys (pure math)
ROUNDING = 0.5e-6  # the files round every number to 6 decimals
KEY_TOL = 1e-6  # a promise about key values, up to that rounding
VOLUME_TOL = 4e-6  # sx*sy*sz of rounded factors (each off by ROUNDING, the smallest factor about 0.65)
VISIBLY_OFF = 1e-3  # an approximating curve misses some key by more than this (metres)
BALL_VISIBLY_OFF = 0.05  # ... and the ball's B-spline misses its apexes / contacts by more than this
HEADING_TOL_DEG = 2.0  # the bug with yaw keys (the previous release's construction) faces its direction of travel
FOLLOW_HEADING_TOL_DEG = 0.01  # ... and with rotation follow_path, by construction
KEY_HEADING_TOL_DEG = 1e-5  # ... exactly at the keys, up to the rounding of the yaw in degrees
FD_STEP = 1e-5  # seconds, finite differences at a seam
C1_TOL = 1e-3  # |velocity jump| across a seam, m/s (finite differences of a C1 curve differ by ~acceleration * step)
SEAM_JUMP_RTOL = 1e-9  # the core's own seam junction: |velocity jump| / top speed (pure math, exact tangents)
SEAM_APPROACH = 1e-12  # seconds before the seam: the end of the last piece, not the wrapped start
KINK_FACTOR = 100  # a deliberate kink (TCB continuity 0.5) jumps by more than this many C1_TOL
STRAIGHT_TOL_DEG = 1e-6  # sums of per-frame steps along one great circle (slerp, or a single-axis Euler change)
DETOUR_MIN_DEG = 20  # the gimbal preset's Euler path turns at least this much more than the shortest (about 42)
SMALL_ANGLE_RTOL = 1e-9  # the exact period at 1e-4 degrees vs 2 pi sqrt(L/g): the next term is theta^2/16 ~ 2e-13
SERIES_RTOL = 1e-4  # ... at 35 degrees vs its series to theta^4: the dropped theta^6 term is ~1e-5 relative
PERIOD_TOL_S = 1e-5  # the rod length in the file is rounded to 1e-6 m (dT/dL = T / 2L ~ 0.8 s/m): ~1e-6 s
WHOLE_FRAMES_TOL = 1e-9  # duration * fps is a whole number up to rounding
FLIP_RATIO = 2.5  # the gimbal preset's largest per-frame Euler step is at least this many times slerp's
TURNING_SPEED_RATIO = 0.01  # at a pendulum's turning point, speed / top speed (and turn rate / top turn rate)
SLERP_TURN_RATIO = 0.1  # ... which slerp between the same keys misses (it turns at a quarter of the top rate there)
FINE_FPS = 1000  # sampling rate for measurements between frames


def load(name: str) -> anim.Animation:
    return anim.load(PRESETS / f"{name}.json")


def key_array(animation: anim.Animation, attribute: str) -> np.ndarray:
    return np.array([getattr(k, attribute) for k in animation.keys], dtype=float)


# --------------------------------------------------------------------------------------------------------------------
# every preset


def test_the_shipped_files_are_exactly_the_generators():
    shipped = {p.stem for p in PRESETS.glob("*.json")} - {"schema"}
    assert shipped == set(library.SHIPPED)


@pytest.mark.parametrize("name", NAMES)
def test_shipped_file_is_its_generators_output(name):
    text = (PRESETS / f"{name}.json").read_text(encoding="utf-8")
    assert text == json.dumps(library.shipped_preset(name), indent=2) + "\n"
    assert text == library.preset_text(library.shipped_preset(name))


@pytest.mark.parametrize("name", NAMES)
def test_shipped_file_is_valid_and_canonical(name):
    data = json.loads((PRESETS / f"{name}.json").read_text(encoding="utf-8"))
    jsonschema.Draft202012Validator(SCHEMA).validate(data)
    animation = load(name)
    assert animation.name == name
    assert len(animation.description) > 80, "a clear description"
    assert anim.to_dict(animation) == data  # nothing the loader would change: every field written out


@pytest.mark.parametrize("name", NAMES)
def test_both_animations_through_and_near_the_keys(name):
    animation = load(name)
    distances = motion.compile(animation).key_distances()
    assert distances["interpolating"].max() <= THROUGH_KEYS_TOL
    assert distances["approximating"].max() > VISIBLY_OFF
    samples = motion.sample(animation)
    assert set(samples) == set(anim.VARIANTS)
    assert not np.allclose(samples["interpolating"].location, samples["approximating"].location, atol=VISIBLY_OFF)


def test_make_presets_check_passes_and_notices_a_stale_file(tmp_path):
    script = ROOT / "blender_scripts" / "make_presets.py"
    ok = subprocess.run([sys.executable, str(script), "--check"], capture_output=True, text=True, check=False)
    assert ok.returncode == 0, ok.stderr
    for name in NAMES:
        (tmp_path / f"{name}.json").write_text(library.preset_text(library.shipped_preset(name)), encoding="utf-8")
    (tmp_path / "pendulum.json").write_text("{}\n", encoding="utf-8")
    stale = subprocess.run(
        [sys.executable, str(script), "--check", "--dir", str(tmp_path)], capture_output=True, text=True, check=False
    )
    assert stale.returncode == 1 and "pendulum.json" in stale.stderr
    assert (tmp_path / "pendulum.json").read_text(encoding="utf-8") == "{}\n"  # --check writes nothing
    fixed = subprocess.run([sys.executable, str(script), "--dir", str(tmp_path)], capture_output=True, text=True)
    assert fixed.returncode == 0
    assert (tmp_path / "pendulum.json").read_text(encoding="utf-8") == (PRESETS / "pendulum.json").read_text("utf-8")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f"{n}.json" for n in NAMES)  # no temporary left


# --------------------------------------------------------------------------------------------------------------------
# bouncing ball


def ball_schedule(*, height, restitution, bounces, radius, squash):
    """The physics, independently: apex, touch-down, squash and lift-off times, apex heights (bottom above the
    ground) and impact speeds. A contact sinks the centre ``radius squash e^k`` at the impact speed ``v_k`` and lifts
    it back at ``e v_k``: both phases take the same time for every bounce."""
    g, e = G, restitution
    v0 = math.sqrt(2 * g * height)
    compress, rebound = radius * squash / v0, radius * squash / (e * v0)
    apex_t, apex_h, touch_t, impact = [], [], [], []
    t = 0.0
    for k in range(bounces + 1):
        h = height * e ** (2 * k)
        if k:
            t += math.sqrt(2 * h / g)  # rise from the previous lift-off to this apex
        apex_t.append(t)
        apex_h.append(h)
        impact.append(math.sqrt(2 * g * h))
        t += math.sqrt(2 * h / g)  # fall
        touch_t.append(t)
        t += compress + rebound
    touch_t = np.array(touch_t)
    return np.array(apex_t), np.array(apex_h), touch_t, touch_t + compress, touch_t + compress + rebound, impact


def ball_roles(animation, radius):
    """Indices of the touch-down, squash, lift-off and apex keys, found from the key values alone."""
    z = key_array(animation, "location")[:, 2]
    scale = key_array(animation, "scale")
    round_ = np.all(np.abs(scale - 1) <= KEY_TOL, axis=1)
    contacts = np.flatnonzero(round_ & (np.abs(z - radius) <= KEY_TOL))
    squashes = np.flatnonzero(scale[:, 2] < 1)
    inner = np.arange(1, len(z) - 1)
    apexes = np.concatenate([[0], inner[(z[inner] > z[inner - 1]) & (z[inner] > z[inner + 1])]])
    return contacts[0::2], squashes, contacts[1::2], apexes


BALL_VARIANTS = [
    {},
    {"height": 1.0, "restitution": 0.5, "bounces": 2, "size": 0.2, "speed": 0.0},
    {"height": 3.0, "restitution": 0.8, "bounces": 6, "size": 0.6, "squash": 0.2},
]


@pytest.mark.parametrize("options", BALL_VARIANTS, ids=["shipped", "low", "lively"])
def test_ball_times_and_heights_come_from_the_physics(options):
    p = BOUNCE.defaults() | options
    data = BOUNCE.preset(options, name="bouncing_ball")
    assert data["version"] == 2  # per-key velocities, linear contacts, scale velocities
    if not options:
        assert data == json.loads((PRESETS / "bouncing_ball.json").read_text(encoding="utf-8"))
    animation = anim.from_dict(data)
    radius, e = p["size"] / 2, p["restitution"]
    assert animation.avatar_shape == "sphere" and animation.avatar_size == pytest.approx(2 * radius)
    touch, squash, lift, apex = ball_roles(animation, radius)
    assert len(touch) == len(lift) == len(squash) == len(apex) == p["bounces"] + 1
    assert lift[-1] == len(animation.keys) - 1  # after the last contact the ball rests on the ground
    times = animation.times
    apex_t, apex_h, touch_t, squash_t, lift_t, impact = ball_schedule(
        height=p["height"], restitution=e, bounces=p["bounces"], radius=radius, squash=p["squash"]
    )
    loc = key_array(animation, "location")
    # contacts on the ground; the apex heights decay by e^2 and the times are the fall's and the contact's
    assert np.all(np.abs(loc[touch, 2] - radius) <= KEY_TOL) and np.all(np.abs(loc[lift, 2] - radius) <= KEY_TOL)
    heights = loc[apex, 2] - radius
    assert np.all(np.abs(heights - apex_h) <= KEY_TOL)
    assert np.all(np.abs(heights[1:] - e**2 * heights[:-1]) <= KEY_TOL)
    for got, want in ((apex, apex_t), (touch, touch_t), (squash, squash_t), (lift, lift_t)):
        assert np.all(np.abs(times[got] - want) <= 2 * KEY_TOL)
    assert times[touch[0]] == pytest.approx(math.sqrt(2 * p["height"] / G), abs=KEY_TOL)  # the first fall
    airtime = times[touch[1:]] - times[lift[:-1]]
    assert np.all(np.abs(airtime - 2 * np.sqrt(2 * apex_h[1:] / G)) <= 2 * KEY_TOL)
    # the keys' velocities: ballistic in flight, the impact arriving at touch-down, e times it leaving at lift-off
    keys = animation.keys
    drift = p["speed"]
    for i, key in enumerate(keys):
        if i in touch:
            assert key.velocity_broken and key.out_velocity is None and key.interpolation == "linear"
            assert key.in_velocity == pytest.approx((drift, 0.0, -impact[list(touch).index(i)]), abs=KEY_TOL)
        elif i in squash:
            assert key.in_velocity is key.out_velocity is None and key.interpolation == "linear"
        elif i in lift:
            k = list(lift).index(i)
            want = None if i == len(keys) - 1 else (drift, 0.0, e * impact[k])
            assert key.in_velocity is None and (key.out_velocity == pytest.approx(want, abs=KEY_TOL))
        else:  # in flight j (it ends at touch-down j): the velocity of the parabola through apex key j
            j = int(np.searchsorted(touch_t, key.time))
            vz = -G * (key.time - times[apex[j]])
            assert not key.velocity_broken and key.in_velocity == pytest.approx((drift, 0.0, vz), abs=KEY_TOL)
    # squash between touch-down and lift-off, bottom on the ground; every scale key keeps the volume
    scale = key_array(animation, "scale")
    assert np.all((touch < squash) & (squash < lift))
    assert np.all(np.abs(loc[squash, 2] - radius * scale[squash, 2]) <= 2 * KEY_TOL)
    assert np.allclose(scale[squash, 2], 1 - p["squash"] * e ** np.arange(len(squash)), atol=KEY_TOL)
    assert np.all(np.abs(np.prod(scale, axis=1) - 1) <= VOLUME_TOL)
    assert scale[:, 2].max() > 1 and scale[:, 2].min() < 1  # stretch in flight and squash on contact
    assert np.all(loc[:, 2] - radius * scale[:, 2] >= 0)  # no key under the ground (squash heights rounded up)
    # the interpolating curve passes through each contact and apex, the approximating one visibly does not
    curves = motion.compile(animation).curves
    events = np.concatenate([touch, lift, apex])
    hit = np.linalg.norm(curves["interpolating"].position(times[events]) - loc[events], axis=1)
    miss = np.linalg.norm(curves["approximating"].position(times[events]) - loc[events], axis=1)
    assert hit.max() <= THROUGH_KEYS_TOL
    assert miss.max() > BALL_VISIBLY_OFF


def test_ball_drifts_steadily_through_the_contacts():
    animation = load("bouncing_ball")
    drift = BOUNCE.defaults()["speed"]
    loc = key_array(animation, "location")
    assert np.allclose(loc[:, 0], drift * animation.times, atol=KEY_TOL)  # the drift that makes the path visible
    samples = motion.sample(animation)["interpolating"]
    moving = samples.time <= animation.times[-1]  # the last frame holds the final key
    x = samples.location[moving, 0]
    assert np.allclose(x, drift * samples.time[moving], atol=2 * KEY_TOL)  # a frictionless floor
    assert np.all(samples.location[:, 1] == 0)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"restitution": 1.0}, "restitution"),
        ({"bounces": 0}, "bounces"),
        ({"height": -1.0}, "height"),
        ({"squash": 1.0}, "squash"),
        ({"squash": -0.1}, "squash"),  # 0 is a rigid ball (tests/core/test_library_physics.py)
        ({"stretch": -0.5}, "stretch"),
        ({"gravity": 0.0}, "gravity"),
    ],
)
def test_ball_refuses_bad_options(options, message):
    with pytest.raises(anim.PresetError, match=f"params.{message}: must be in"):
        BOUNCE.preset(options)


# --------------------------------------------------------------------------------------------------------------------
# crawling bug


def crawl(**options) -> anim.Animation:
    """The crawl generator's bug at its defaults with ``options`` of :func:`paths.crawl_preset` (eight keys per
    stride, heading follow_path, unless given)."""
    given = {"keys_per_stride": paths.KEYS_PER_STRIDE, "heading": "follow_path", **options}
    return anim.from_dict(paths.crawl_preset(**CRAWL.defaults(), **given))


def heading_errors_deg(animation, variant: str, *, fps=None) -> np.ndarray:
    """Per frame: the angle between the body's forward axis (local x, projected on the ground) and the direction of
    the variant's velocity (the loader's curve, analytic)."""
    samples = motion.sample(animation, fps=fps)[variant]
    forward = rotations.rotate_vectors(samples.rotation, np.array([1.0, 0.0, 0.0]))
    velocity = motion.compile(animation).curves[variant].velocity(samples.time)
    diff = np.arctan2(forward[:, 1], forward[:, 0]) - np.arctan2(velocity[:, 1], velocity[:, 0])
    return np.abs(np.degrees(np.angle(np.exp(1j * diff))))


@pytest.mark.parametrize("variant", anim.VARIANTS)
def test_bug_heading_follows_its_velocity_at_every_frame(variant):
    """The shipped bug follows its path (rotation follow_path): its ground heading is the velocity's to
    FOLLOW_HEADING_TOL_DEG (tests/core/test_path_presets.py measures the full 3-D direction and the rest)."""
    animation = load("crawling_bug")
    assert animation.closed and animation.rotation_mode == "follow_path"
    assert heading_errors_deg(animation, variant).max() <= FOLLOW_HEADING_TOL_DEG
    assert heading_errors_deg(animation, variant, fps=10 * animation.fps).max() <= FOLLOW_HEADING_TOL_DEG


@pytest.mark.parametrize("variant", anim.VARIANTS)
def test_bug_with_yaw_keys_follows_its_velocity_within_a_couple_of_degrees(variant):
    """The previous release's construction (yaw keys from the curve's velocity, slerp between them), kept as
    ``crawl_preset(heading="keys")`` to measure against: within HEADING_TOL_DEG (0.65° measured), not exactly."""
    animation = crawl(heading="keys")
    assert animation.closed and animation.rotation_mode == "slerp"
    errors = [heading_errors_deg(animation, variant, fps=f * animation.fps).max() for f in (1, 10)]
    assert max(errors) <= HEADING_TOL_DEG
    assert max(errors) > 10 * FOLLOW_HEADING_TOL_DEG  # what follow_path removes


def test_bug_with_yaw_keys_is_exact_at_the_keys_and_needs_its_key_count():
    animation = crawl(heading="keys")
    curve = motion.compile(animation).curves["interpolating"]
    v = curve.velocity(animation.times)
    forward = rotations.rotate_vectors(key_array(animation, "rotation"), np.array([1.0, 0.0, 0.0]))
    diff = np.arctan2(forward[:, 1], forward[:, 0]) - np.arctan2(v[:, 1], v[:, 0])
    assert np.abs(np.degrees(np.angle(np.exp(1j * diff)))).max() <= KEY_HEADING_TOL_DEG
    sparse = crawl(keys_per_stride=4, heading="keys")  # slerp cuts the corners
    assert heading_errors_deg(sparse, "interpolating").max() > HEADING_TOL_DEG
    follows = crawl(keys_per_stride=4)  # the path's frame needs no key count
    assert heading_errors_deg(follows, "interpolating").max() <= FOLLOW_HEADING_TOL_DEG


def test_bug_refuses_an_unknown_heading():
    with pytest.raises(ValueError, match="heading"):
        crawl(heading="yaw")


def seam_velocity_jump(curve, start: float, end: float) -> tuple[float, float]:
    """Finite differences on both sides of a closed curve's seam: (|v_before - v_after|, |v_after|)."""
    before = (curve.position(end) - curve.position(end - FD_STEP))[0] / FD_STEP
    after = (curve.position(start + FD_STEP) - curve.position(start))[0] / FD_STEP
    return float(np.linalg.norm(before - after)), float(np.linalg.norm(after))


@pytest.mark.parametrize("name", ["crawling_bug", "figure_eight", "pendulum"])
def test_loops_repeat_their_first_key_and_are_c1_at_the_seam(name):
    animation = load(name)
    assert animation.closed
    first, last = animation.keys[0], animation.keys[-1]
    assert first.location == last.location and first.scale == last.scale
    assert rotations.angle_between(np.array(first.rotation), np.array(last.rotation)) <= KEY_TOL
    for variant, curve in motion.compile(animation).curves.items():
        jump, speed = seam_velocity_jump(curve, animation.times[0], animation.times[-1])
        assert jump <= C1_TOL, (variant, jump, speed)
        seam = curve.continuity()[-1]  # the core's exact junction: end tangent of the last piece vs start of the first
        assert seam.time == animation.times[-1]
        # relative to the top speed: the pendulum's seam is a turning point, where the speed itself is 0
        top_speed = float(np.linalg.norm(curve.velocity(np.linspace(*animation.times[[0, -1]], 1001)), axis=1).max())
        assert seam.velocity_jump <= SEAM_JUMP_RTOL * top_speed, (variant, seam, top_speed)
        before_seam = curve.position(animation.times[-1] - SEAM_APPROACH)
        assert np.linalg.norm(before_seam - curve.position(animation.times[0])) <= KEY_TOL  # closed
    samples = motion.sample(animation)["interpolating"]
    if float(animation.duration * animation.fps).is_integer():
        assert np.allclose(samples.location[-1], samples.location[0], atol=KEY_TOL)


def test_seam_check_notices_a_kink():
    data = library.shipped_preset("figure_eight")
    data["position"]["interpolating"] = "kochanek_bartels"
    data["position"]["options"] = {"continuity": 0.5}  # TCB continuity != 0 breaks C1 at every key, the seam too
    animation = anim.from_dict(data)
    curve = motion.compile(animation).curves["interpolating"]
    jump, _ = seam_velocity_jump(curve, 0.0, animation.times[-1])
    assert jump > KINK_FACTOR * C1_TOL
    assert curve.continuity()[-1].velocity_jump > KINK_FACTOR * C1_TOL  # the core's junction sees it too


def test_bug_gait_bobs_and_sways():
    animation = load("crawling_bug")
    bob, sway = CRAWL.defaults()["bob"], CRAWL.defaults()["sway"]
    z = key_array(animation, "location")[:, 2]
    assert np.ptp(z) == pytest.approx(bob, abs=2 * ROUNDING)
    roll = np.degrees(rotations.to_euler(key_array(animation, "rotation"), order="XYZ")[:, 0])
    assert np.abs(roll).max() == pytest.approx(sway, abs=KEY_TOL)
    assert animation.avatar_shape == "cube" and max(animation.keys[0].scale) > 2 * min(animation.keys[0].scale)


# --------------------------------------------------------------------------------------------------------------------
# rotations: tumbling cube and gimbal lock


def per_frame_steps_deg(animation, mode: str) -> tuple[np.ndarray, np.ndarray]:
    """Angle turned in each frame interval (degrees) under ``mode``, and the frame each interval ends at."""
    samples = motion.sample(dataclasses.replace(animation, rotation_mode=mode))["interpolating"]
    steps = np.degrees(rotations.angle_between(samples.rotation[:-1], samples.rotation[1:]))
    return steps, samples.frame[1:]


def turn_per_segment(animation, mode: str) -> np.ndarray:
    steps, end_frame = per_frame_steps_deg(animation, mode)
    key_frames = animation.times * animation.fps
    assert np.allclose(key_frames, np.round(key_frames)), "key times on frames, so segments split at frames"
    segment = np.searchsorted(np.round(key_frames), end_frame, side="left") - 1
    return np.array([steps[segment == i].sum() for i in range(len(animation.keys) - 1)])


def test_tumbling_cube_takes_the_short_way_under_slerp():
    animation = load("tumbling_cube")
    assert animation.rotation_mode == "slerp"
    eulers = np.array([k.euler for k in animation.keys])
    euler_change = np.abs(np.diff(eulers, axis=0)).sum(axis=1)
    assert np.count_nonzero(euler_change > 180) >= 3  # the keys are more than 180° apart in Euler terms
    q = key_array(animation, "rotation")
    shortest = np.degrees(rotations.angle_between(q[:-1], q[1:]))
    slerped = turn_per_segment(animation, "slerp")
    assert np.all(slerped <= 180 + STRAIGHT_TOL_DEG)
    assert np.allclose(slerped, shortest, atol=STRAIGHT_TOL_DEG)  # one great-circle arc per segment
    long_way = turn_per_segment(animation, "euler")  # single-axis Euler changes: the typed angle, the long way
    assert np.allclose(long_way, euler_change, atol=STRAIGHT_TOL_DEG)
    assert np.all(long_way[euler_change > 180] > 180)


def test_gimbal_preset_shows_the_flip_slerp_avoids():
    animation = load("gimbal_lock")
    assert animation.rotation_mode == "euler" and animation.euler_order == "XYZ"
    eulers = np.radians(np.array([k.euler for k in animation.keys]))
    assert rotations.gimbal_proximity(eulers, "XYZ").min() <= KEY_TOL  # a key at y = 90°
    euler_steps, _ = per_frame_steps_deg(animation, "euler")
    slerp_steps, _ = per_frame_steps_deg(animation, "slerp")
    assert euler_steps.max() >= FLIP_RATIO * slerp_steps.max(), (euler_steps.max(), slerp_steps.max())
    q = key_array(animation, "rotation")
    shortest = np.degrees(rotations.angle_between(q[:-1], q[1:])).sum()
    assert slerp_steps.sum() == pytest.approx(shortest, abs=STRAIGHT_TOL_DEG)
    assert euler_steps.sum() > shortest + DETOUR_MIN_DEG  # the detour


# --------------------------------------------------------------------------------------------------------------------
# pendulum and figure-eight


def test_pendulum_period_is_the_exact_one():
    length = 1.5
    small = swing.pendulum_period(length, 1e-4)
    assert small == pytest.approx(2 * math.pi * math.sqrt(length / G), rel=SMALL_ANGLE_RTOL)
    theta = math.radians(35)
    series = 2 * math.pi * math.sqrt(length / G) * (1 + theta**2 / 16 + 11 * theta**4 / 3072)
    assert swing.pendulum_period(length, 35) == pytest.approx(series, rel=SERIES_RTOL)
    pendulum = load("pendulum")
    locations = key_array(pendulum, "location")
    bottom = locations[np.argmin(locations[:, 2])]
    assert abs(bottom[0]) <= KEY_TOL  # a key at the bottom, straight below the pivot
    rod = 2.0 - bottom[2]  # the pivot is 2 m up
    assert pendulum.duration == pytest.approx(swing.pendulum_period(rod, 35), abs=PERIOD_TOL_S)
    frames = pendulum.duration * pendulum.fps
    assert frames == pytest.approx(
        round(frames), abs=WHOLE_FRAMES_TOL
    )  # a whole number of frames: the loop repeats seamlessly
    with pytest.raises(ValueError, match="amplitude"):
        swing.pendulum_period(length, 180)


def turning_ratios(animation) -> tuple[float, float]:
    """Speed and turn rate next to the turning points (the keys at the extremes), relative to their maxima."""
    samples = motion.sample(animation, fps=FINE_FPS)["interpolating"]
    dt = 1 / FINE_FPS
    speed = np.linalg.norm(np.diff(samples.location, axis=0), axis=1) / dt
    turn = np.linalg.norm(rotations.angular_velocity(samples.rotation, dt), axis=1)
    middle = (samples.time[1:] + samples.time[:-1]) / 2
    x = key_array(animation, "location")[:, 0]
    turning = animation.times[np.abs(x) >= np.abs(x).max() - KEY_TOL]
    near = np.array([np.argmin(np.abs(middle - t)) for t in turning])
    return float(speed[near].max() / speed.max()), float(turn[near].max() / turn.max())


def test_pendulum_slows_to_rest_at_its_turning_points():
    animation = load("pendulum")
    assert animation.closed and animation.rotation_mode == "squad"
    assert all(k.easing is None for k in animation.keys)  # the keys' velocities give the time law, not an easing
    speed, turn = turning_ratios(animation)
    assert speed <= TURNING_SPEED_RATIO and turn <= TURNING_SPEED_RATIO, (speed, turn)
    slerp = dataclasses.replace(animation, rotation_mode="slerp")
    assert turning_ratios(slerp)[1] > SLERP_TURN_RATIO  # slerp turns at a constant rate into the turning point


def test_figure_eight_is_a_closed_c2_flight_that_does_not_hit_itself():
    animation = load("figure_eight")
    assert animation.closed and animation.interpolating == "natural" and not animation.options  # periodic: C2
    assert animation.rotation_mode == "follow_path" and animation.path_frame.bank == 1.0
    loc = key_array(animation, "location")
    crossing = np.flatnonzero(np.linalg.norm(loc[:-1, :2], axis=1) <= KEY_TOL)
    assert len(crossing) == 2 and abs(loc[crossing[0], 2] - loc[crossing[1], 2]) >= 0.5
    path = motion.sample(animation)["interpolating"].location
    assert np.ptp(path[:, 0]) > 1.5 * np.ptp(path[:, 1])  # two lobes side by side along x
    assert np.any(path[:, 1] > 0.1) and np.any(path[:, 1] < -0.1)


# --------------------------------------------------------------------------------------------------------------------
# key tour: every per-key field of format version 2, once

FIELD_TOL = 1e-9  # a per-key velocity / tangent is the curve's own (pure math on the file's numbers)
OVERSHOOT = 1e-3  # the clamped key's curve without its clamping overshoots the key by more than this (metres)


def tour_keys() -> list[dict]:
    return json.loads((PRESETS / "key_tour.json").read_text(encoding="utf-8"))["keys"]


def tour_index(predicate) -> int:
    """The one key of the tour for which ``predicate(key dict)`` holds."""
    found = [i for i, key in enumerate(tour_keys()) if predicate(key)]
    assert len(found) == 1, found
    return found[0]


def one_sided(chain, i: int) -> tuple[np.ndarray, np.ndarray]:
    """The velocity of a chain through the keys arriving at key ``i`` and leaving it (its Bezier handles: piece j runs
    from key j to key j + 1)."""
    cp, h = chain.control_points, np.diff(chain.times)
    return 3 * (cp[i - 1, 3] - cp[i - 1, 2]) / h[i - 1], 3 * (cp[i, 1] - cp[i, 0]) / h[i]


def test_key_tour_uses_every_per_key_field_once():
    data = json.loads((PRESETS / "key_tour.json").read_text(encoding="utf-8"))
    animation = load("key_tour")
    assert data["version"] == 2 and animation.interpolating == "kochanek_bartels" and not animation.closed
    assert animation.avatar_shape == "cube" and animation.fps == 24
    keys = data["keys"]
    values = [(name, key[name]) for key in keys for name in ("interpolation", "tangent") if name in key]
    for name in ("velocity", "in_velocity", "out_velocity", "scale_velocity", *anim.TCB):
        assert sum(name in key for key in keys) == 1, name
    assert values.count(("interpolation", "step")) == 1 and values.count(("tangent", "clamped")) == 1
    assert values.count(("tangent", "corner")) == 1
    assert values.count(("interpolation", "linear")) == 1 + len(easings.FAMILIES)  # one plain, one per family
    eased = [(key["easing"], key.get("interpolation")) for key in keys if "easing" in key]
    families = [easings.Easing.from_json(e).family for e, _ in eased]
    assert sorted(families) == sorted(easings.FAMILIES)  # each family once
    assert all(kind == "linear" for _, kind in eased)  # on linear segments: Blender's own easing in exact keys
    assert any(isinstance(e, dict) for e, _ in eased)  # the object form with parameters
    native = motion.compile(animation).native_channels("interpolating")
    for channel in ("location", "scale"):
        kinds = native[channel].kinds
        assert kinds.count("eased") == len(easings.FAMILIES) and {"curve", "linear", "step"} <= set(kinds), channel


def test_key_tour_fields_shape_the_curve():
    animation = load("key_tour")
    compiled = motion.compile(animation)
    curve, scale_curve = compiled.curves["interpolating"], compiled.scale_curves["interpolating"]
    times, loc = animation.times, key_array(animation, "location")
    chord = np.diff(loc, axis=0) / np.diff(times)[:, None]
    # velocity (both sides), broken in / out, corner (the chords), scale_velocity (both sides of the scale curve)
    i = tour_index(lambda k: "velocity" in k)
    for side in one_sided(curve, i):
        assert np.abs(side - animation.keys[i].in_velocity).max() <= FIELD_TOL
    i = tour_index(lambda k: "in_velocity" in k)
    before, after = one_sided(curve, i)
    assert np.abs(before - animation.keys[i].in_velocity).max() <= FIELD_TOL
    assert np.abs(after - animation.keys[i].out_velocity).max() <= FIELD_TOL
    i = tour_index(lambda k: k.get("tangent") == "corner")
    before, after = one_sided(curve, i)
    assert np.abs(before - chord[i - 1]).max() <= FIELD_TOL and np.abs(after - chord[i]).max() <= FIELD_TOL
    i = tour_index(lambda k: "scale_velocity" in k)
    for side in one_sided(scale_curve, i):
        assert np.abs(side - animation.keys[i].scale_velocity).max() <= FIELD_TOL
    # clamped at the y extreme: no overshoot past the key (the same keys without clamping overshoot)
    i = tour_index(lambda k: k.get("tangent") == "clamped")
    t = np.linspace(times[i - 1], times[i + 1], 2001)
    assert curve.position(t)[:, 1].max() <= loc[i, 1] + FIELD_TOL
    plain = dataclasses.replace(
        animation,
        keys=tuple(dataclasses.replace(k, tangent=None) if j == i else k for j, k in enumerate(animation.keys)),
    )
    assert motion.compile(plain).curves["interpolating"].position(t)[:, 1].max() > loc[i, 1] + OVERSHOOT
    # per-key TCB: 3ds Max's Kochanek-Bartels tangents at that key alone
    i = tour_index(lambda k: "tension" in k)
    tension, continuity, bias = animation.keys[i].tcb
    a, b = loc[i] - loc[i - 1], loc[i + 1] - loc[i]  # both neighbouring segments last 1 s
    leave = (1 - tension) * ((1 + bias) * (1 + continuity) * a + (1 - bias) * (1 - continuity) * b) / 2
    arrive = (1 - tension) * ((1 + bias) * (1 - continuity) * a + (1 - bias) * (1 + continuity) * b) / 2
    before, after = one_sided(curve, i)
    assert np.abs(before - arrive).max() <= FIELD_TOL and np.abs(after - leave).max() <= FIELD_TOL
    assert np.linalg.norm(after - before) > KINK_FACTOR * C1_TOL  # continuity 0.3: a kink


def test_key_tour_steps_lines_and_easings_are_exact_on_the_samples():
    animation = load("key_tour")
    compiled = motion.compile(animation)
    times, keys = animation.times, animation.keys
    fine = np.linspace(times[0], times[-1], 29 * 240 + 1)
    samples = compiled.sample(fine)["interpolating"]
    segment = np.clip(np.searchsorted(times, fine, side="right") - 1, 0, len(times) - 2)
    for i, key in enumerate(keys[:-1]):
        inside = (segment == i) & (fine < times[i + 1])
        u = (fine[inside] - times[i]) / (times[i + 1] - times[i])
        p0, p1 = np.array(key.location), np.array(keys[i + 1].location)
        if key.interpolation == "step":  # the whole pose holds
            assert np.all(samples.location[inside] == p0) and np.all(samples.scale[inside] == np.array(key.scale))
            assert rotations.angle_between(samples.rotation[inside], np.array(key.rotation)).max() <= KEY_TOL
        elif key.interpolation == "linear":  # straight, re-timed by the segment's easing (Blender's formulas)
            progress = (key.easing or animation.easing)(u)
            want = p0 + (p1 - p0) * progress[:, None]
            assert np.abs(samples.location[inside] - want).max() <= FIELD_TOL, key.easing
    # back_out runs past its end key: along the path and in the turn (slerp overshoots too)
    i = tour_index(lambda k: isinstance(k.get("easing"), dict) and k["easing"]["kind"] == "back_out")
    inside = (segment == i) & (fine < times[i + 1])
    assert samples.location[inside, 2].max() > keys[i + 1].location[2] + OVERSHOOT
    turned = rotations.angle_between(samples.rotation[inside], np.array(keys[i].rotation))
    assert (
        np.degrees(turned.max())
        > np.degrees(rotations.angle_between(np.array(keys[i].rotation), np.array(keys[i + 1].rotation))) + 1
    )
