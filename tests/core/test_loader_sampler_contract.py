"""The contract between the loader and the sampler, as a property: every preset ``loads`` accepts samples into finite
frames with unit, sign-continuous quaternions and non-zero scale, on consecutive frames that cover every key, and its
samples CSV reads back equal.

The strategy builds only valid presets, spanning the whole accepted space: every curve family and option (at and
inside its bounds), loops (>= 3 keys, the last one the seam, on whole frames) and open paths, every rotation mode and
Euler order, quaternion keys with components from 1e-300 to 1e300, Euler keys up to ``MAX_EULER_DEGREES``, held
rotations and scales, scale factors of either sign from ``MIN_SCALE`` to ``MAX_SCALE``, locations up to
``MAX_COORDINATE``, easing per key and global, constant speed, frame rates from ``MIN_FPS`` to ``MAX_FPS`` (23.976 and
29.97 included), keys at the minimum spacing and up to Blender's last frame; with format version 2 also monotone,
per-key segment kinds, tangents, velocities (up to ``MAX_VELOCITY``), scale velocities, TCB, and Blender's easings
with their parameters at and inside their bounds. Each drawn preset is kept small so that an example is fast; the caps
(``MAX_KEYS`` keys over ``MAX_FRAMES`` frames, ``bezier`` of ``MAX_BEZIER_ORDER``) are explicit examples.
``test_the_strategy_reaches_the_edges`` checks that the drawn presets do reach these edges.
"""

from __future__ import annotations

import json
import math
import tempfile
from collections import Counter
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, example, given, settings
from hypothesis import strategies as st

from canned_animations.core import animation as anim
from canned_animations.core import limits, rotations, splines, timing

try:  # format version 2 (per-key control, Blender's easings) is being added
    from canned_animations.core import easing as easings
except ImportError:
    easings = None
try:  # sampling moved from core.animation to core.motion, the samples CSV from core to formats
    from canned_animations.core import motion as sampler
    from canned_animations.formats import samples_csv
except ImportError:
    from canned_animations.core import samples_csv

    sampler = anim

#: | |q| - 1 | of every sampled quaternion.
UNIT_TOL = 1e-9
#: A key time may lie this many frames outside the sampled frames (``frames_of`` rounds ``time * fps`` with it).
FRAME_SLACK = 1e-9
#: The fps that ``read_csv`` infers from the frame and time columns vs the sampled fps, relative.
CSV_FPS_RTOL = 1e-9
#: Keys in a drawn preset (the caps are explicit examples).
DRAWN_MAX_KEYS = 12
#: Frames a drawn preset spans at most (about; the caps are explicit examples).
DRAWN_MAX_FRAMES = 3000
#: Examples drawn per run: the whole file runs in well under a minute.
EXAMPLES = 400

# --------------------------------------------------------------------------------------------------------------------
# Numbers across the accepted ranges, their ends included


def _log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda e: min(max(10.0**e, lo), hi))


def _signed(magnitudes: st.SearchStrategy[float]) -> st.SearchStrategy[float]:
    return st.tuples(st.sampled_from([1.0, -1.0]), magnitudes).map(lambda p: p[0] * p[1])


FPS = st.one_of(
    st.sampled_from([limits.MIN_FPS, limits.MAX_FPS]),
    st.sampled_from([23.976, 29.97, 59.94]),
    st.sampled_from([24, 25, 30, 60, 12.5, 1, 0.5, 999.9]),
    st.floats(limits.MIN_FPS, limits.MAX_FPS),
    st.integers(1, int(limits.MAX_FPS)),
)
COORDINATE = st.one_of(
    st.sampled_from([0.0, -0.0, limits.MAX_COORDINATE, -limits.MAX_COORDINATE, 5e-324]),
    st.floats(-limits.MAX_COORDINATE, limits.MAX_COORDINATE),
    _signed(_log_uniform(1e-300, limits.MAX_COORDINATE)),
    st.floats(-10.0, 10.0),
)
QUATERNION_COMPONENT = st.one_of(
    st.just(0.0),
    _signed(st.sampled_from([1e-300, 1e300, 1.0])),
    _signed(_log_uniform(1e-300, 1e300)),
    st.floats(-1.0, 1.0),
)
EULER_ANGLE = st.one_of(
    st.sampled_from([0.0, 90.0, -90.0, 180.0, 360.0, limits.MAX_EULER_DEGREES, -limits.MAX_EULER_DEGREES]),
    st.floats(-limits.MAX_EULER_DEGREES, limits.MAX_EULER_DEGREES),
    st.floats(-720.0, 720.0),
)
SCALE_FACTOR = _signed(
    st.one_of(st.sampled_from([limits.MIN_SCALE, limits.MAX_SCALE, 1.0]), _log_uniform(limits.MIN_SCALE, 1e6))
)
OPTION_BOUND = st.sampled_from([-limits.MAX_OPTION, limits.MAX_OPTION])
OPTION = st.one_of(st.just(0.0), st.floats(-limits.MAX_OPTION, limits.MAX_OPTION))
EASING = st.sampled_from(timing.EASINGS)
#: The format versions the loader reads (version 2 adds per-key control and Blender's easings).
VERSIONS = tuple(getattr(anim, "VERSIONS", (anim.VERSION,)))
MAX_VELOCITY = getattr(limits, "MAX_VELOCITY", 1e7)
VELOCITY = st.one_of(
    st.just(0.0),
    _signed(st.just(MAX_VELOCITY)),
    st.floats(-MAX_VELOCITY, MAX_VELOCITY),
    st.floats(-10.0, 10.0),
)
NAME = st.from_regex(r"[a-z0-9_]{1,12}", fullmatch=True).filter(lambda n: n not in limits.WINDOWS_RESERVED)


def _vector(component: st.SearchStrategy[float]) -> st.SearchStrategy[list[float]]:
    return st.lists(component, min_size=3, max_size=3)


@st.composite
def quaternions(draw) -> list[float]:
    """Components anywhere from 1e-300 to 1e300 (not all zero), or a unit quaternion scaled by 10^±300."""
    if draw(st.booleans()):
        q = draw(st.lists(QUATERNION_COMPONENT, min_size=4, max_size=4))
        if not any(q):
            q[draw(st.integers(0, 3))] = draw(_signed(_log_uniform(1e-300, 1e300)))
        return q
    unit = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4)))
    if np.linalg.norm(unit) < 1e-3:  # no direction to speak of (subnormal components have a zero norm)
        unit = np.array([1.0, 0.0, 0.0, 0.0])
    factor = 10.0 ** draw(st.integers(-300, 299))
    return [float(c) for c in unit / np.linalg.norm(unit) * factor]


@st.composite
def v2_easings(draw) -> str | dict:
    """A version-2 easing: any of Blender's kinds, by name or as an object with parameters at and inside bounds."""
    family = draw(st.sampled_from(easings.V1_KINDS + easings.FAMILIES))
    kind = family if family in easings.V1_KINDS else f"{family}_{draw(st.sampled_from(easings.DIRECTIONS))}"
    if draw(st.booleans()):
        return kind
    spec: dict = {"kind": kind}
    for name, (default, lo, hi) in easings.PARAMETERS.get(family, {}).items():
        if draw(st.booleans()):
            spec[name] = draw(st.one_of(st.sampled_from([lo, hi, default]), st.floats(lo, hi)))
    return spec


def _is_linear(easing: str | dict) -> bool:
    return (easing["kind"] if isinstance(easing, dict) else easing) == "linear"


@st.composite
def rotation_specs(draw, orders) -> dict | None:
    """A key's rotation: held (None), a quaternion, or Euler angles with or without their own order."""
    kind = draw(st.sampled_from(["held", "quaternion", "euler", "euler_order"]))
    if kind == "held":
        return None
    if kind == "quaternion":
        return {"quaternion": draw(quaternions())}
    spec = {"euler": draw(_vector(EULER_ANGLE))}
    if kind == "euler_order":
        spec["order"] = draw(orders)
    return spec


# --------------------------------------------------------------------------------------------------------------------
# Key times: strictly increasing, at least the loader's spacing apart (down to exactly it), on Blender's timeline


def _spacing(fps: float) -> float:
    return max(limits.MIN_KEY_SPACING, limits.MIN_KEY_SPACING_FRAMES / fps)


def _after(previous: float, gap: float, spacing: float) -> float:
    """``previous + gap``, nudged up to the first float ``spacing`` after ``previous`` (as the loader checks it)."""
    time = previous + max(gap, spacing)
    while time - previous < spacing:
        time = math.nextafter(time, math.inf)
    return time


@st.composite
def key_times(draw, count: int, fps: float, loop: bool, max_frames: int = DRAWN_MAX_FRAMES) -> list[float]:
    spacing = _spacing(fps)
    budget = max_frames / (count - 1)
    extra = st.one_of(st.just(0.0), st.floats(0.0, 4.0), st.floats(0.0, budget))  # frames beyond the minimum
    gaps = [spacing + draw(extra) / fps for _ in range(count - 1)]
    span_frames = math.ceil(sum(gaps) * fps) + 4  # rounding and a loop's whole last frame
    latest_start = limits.MAX_FRAME - span_frames
    where = draw(st.sampled_from(["zero", "anywhere", "end", "last_on_max_frame"]))
    if where == "zero":
        start_frame = 0.0
    elif where == "anywhere":
        start_frame = draw(st.floats(0.0, latest_start))
    else:
        start_frame = float(latest_start)
    if loop:
        start_frame = float(math.floor(start_frame))  # a loop starts and ends on whole frames
    times = [start_frame / fps]
    for gap in gaps[:-1]:
        times.append(_after(times[-1], gap, spacing))
    if loop:
        frame = math.ceil((times[-1] + spacing) * fps)
        while frame / fps - times[-1] < spacing:
            frame += 1
        times.append(frame / fps)
    elif where == "last_on_max_frame":
        last = limits.MAX_FRAME / fps
        while last * fps > limits.MAX_FRAME:
            last = math.nextafter(last, -math.inf)
        times.append(last if last - times[-1] >= spacing else _after(times[-1], gaps[-1], spacing))
    else:
        times.append(_after(times[-1], gaps[-1], spacing))
    return times


# --------------------------------------------------------------------------------------------------------------------
# Whole presets


def _seam_rotation(draw, first: dict | None) -> dict:
    """The loop's last key repeats the first key's orientation: as typed, negated, scaled, or whole turns away."""
    if first is None:
        identities = [{"quaternion": [1.0, 0.0, 0.0, 0.0]}, {"quaternion": [-2.0, 0, 0, 0]}, {"euler": [0, 0, 0]}]
        return draw(st.sampled_from(identities))
    if "quaternion" in first:
        factor = draw(st.sampled_from([1.0, -1.0, 0.5, -2.0]))
        return {"quaternion": [factor * c for c in first["quaternion"]]}
    turns = [draw(st.integers(-2, 2)) for _ in range(3)]
    angles = [a + 360.0 * k for a, k in zip(first["euler"], turns, strict=True)]
    if max(abs(a) for a in angles) > limits.MAX_EULER_DEGREES:
        angles = list(first["euler"])
    return {**first, "euler": angles}


def _draw_controls(draw, keys: list[dict], *, interpolating: str, easing, constant_speed: bool, closed: bool) -> None:
    """Version 2's per-key fields, as the loader's rules allow them: a segment kind on any key but the last (no step
    at constant speed), a tangent or velocities (not both; no per-key tangent with natural or monotone, no velocity
    with natural or at constant speed, nor next to a non-linear easing), a scale velocity (likewise by the easings),
    per-key TCB with kochanek_bartels."""
    linear = [_is_linear(k.get("easing", easing)) for k in keys[:-1]]
    for i, key in enumerate(keys):
        at_rest = all(linear[j] for j in (i - 1, i) if 0 <= j < len(linear))
        if i < len(keys) - 1:
            kinds = [k for k in anim.SEGMENT_KINDS if not (constant_speed and k == "step")]
            kind = draw(st.none() | st.sampled_from(kinds))
            if kind is not None:
                key["interpolation"] = kind
        velocity_ok = interpolating != "natural" and not constant_speed and at_rest
        # a linear or step segment keeps its chord: no velocity on that side of a key; an open path's ends have no
        # outer side at all
        curve_sides = [
            side
            for side, segment in (("in_velocity", i - 1), ("out_velocity", i))
            if (closed and not 0 <= segment < len(keys) - 1)
            or (0 <= segment < len(keys) - 1 and keys[segment].get("interpolation", "curve") == "curve")
        ]
        open_end = not closed and i in (0, len(keys) - 1)
        shape = draw(st.sampled_from(["none", "tangent", "velocity", "broken"]))
        if shape == "tangent":
            tangents = ["auto"] if interpolating in ("natural", "monotone") else list(anim.TANGENTS)
            key["tangent"] = draw(st.sampled_from(tangents))
        elif shape == "velocity" and velocity_ok and len(curve_sides) == (1 if open_end else 2):
            key["velocity"] = draw(_vector(VELOCITY))
        elif shape == "broken" and velocity_ok and curve_sides:
            sides = draw(st.sampled_from([(side,) for side in curve_sides] + [tuple(curve_sides)]))
            key.update({side: draw(_vector(VELOCITY)) for side in sides})
        if at_rest and draw(st.booleans()):
            key["scale_velocity"] = draw(_vector(VELOCITY))
        if interpolating == "kochanek_bartels":
            option = OPTION_BOUND if draw(st.booleans()) else OPTION
            key.update({name: draw(option) for name in anim.TCB if draw(st.booleans())})


@st.composite
def presets(draw, max_keys: int = DRAWN_MAX_KEYS, max_frames: int = DRAWN_MAX_FRAMES) -> dict:
    """A preset the loader must accept, drawn across the whole accepted space."""
    version = draw(st.sampled_from(VERSIONS))
    v2 = version >= 2
    loop = draw(st.booleans())
    count = draw(st.integers(3 if loop else 2, max_keys))
    fps = draw(FPS)
    families = getattr(anim, "INTERPOLATING_FAMILIES", tuple(splines.INTERPOLATING)) if v2 else splines.INTERPOLATING
    interpolating = draw(st.sampled_from(sorted(families)))
    approximating = draw(st.sampled_from(sorted(splines.APPROXIMATING)))
    allowed = sorted(
        splines.FAMILY_OPTIONS.get(interpolating, set()) | splines.FAMILY_OPTIONS.get(approximating, set())
    )
    option = OPTION_BOUND if draw(st.booleans()) else OPTION
    options = {name: draw(option) for name in allowed if draw(st.booleans())}
    constant_speed = draw(st.booleans())
    easing_values = st.one_of(st.just("linear"), v2_easings()) if v2 else EASING
    easing = "linear" if constant_speed else draw(easing_values)
    euler_order = draw(st.sampled_from(rotations.EULER_ORDERS))
    orders = st.sampled_from(rotations.EULER_ORDERS)

    keys: list[dict] = []
    scale_signs = draw(st.lists(st.sampled_from([-1.0, 1.0]), min_size=3, max_size=3))
    for i, time in enumerate(draw(key_times(count, fps, loop, max_frames))):
        previous = keys[-1] if keys else None
        # Besides new values: a key repeating its predecessor (a segment of zero length, a pause in the turn) or
        # mirroring it (a path through the origin, the quaternion's other sign, a scale flipping through zero).
        repeat = st.sampled_from(["new", "new", "same", "negated"]) if previous else st.just("new")
        how = draw(repeat)
        location = (
            draw(_vector(COORDINATE))
            if how == "new"
            else [c * (-1 if how == "negated" else 1) for c in previous["location"]]
        )
        key: dict = {"time": time, "location": location}
        how = draw(repeat)
        if how == "new" or "rotation" not in previous:
            rotation = draw(rotation_specs(orders))
        elif how == "negated" and "quaternion" in previous["rotation"]:
            rotation = {"quaternion": [-c for c in previous["rotation"]["quaternion"]]}
        else:
            rotation = dict(previous["rotation"])
        if rotation is not None:
            key["rotation"] = rotation
        how = draw(repeat)
        if how == "new" or "scale" not in previous:
            if draw(st.booleans()):
                # one sign per component for the whole preset: the loader refuses a scale that flips through 0
                key["scale"] = [abs(c) * sign for c, sign in zip(draw(_vector(SCALE_FACTOR)), scale_signs, strict=True)]
        else:
            key["scale"] = list(previous["scale"])
        last = i == count - 1
        segment_easing = draw(st.none() | (st.just("linear") if constant_speed and not last else easing_values))
        if segment_easing is not None:
            key["easing"] = segment_easing  # the last key's easing starts no segment: any is allowed
        keys.append(key)
    if "scale" not in keys[0] and min(scale_signs) < 0:  # before any given scale the avatar is at +1: mirror it too
        keys[0]["scale"] = list(scale_signs)
    if loop:
        first, seam = keys[0], keys[-1]
        seam["location"] = list(first["location"])
        seam["rotation"] = _seam_rotation(draw, first.get("rotation"))
        seam["scale"] = list(first.get("scale", [1.0, 1.0, 1.0]))
    if v2:
        _draw_controls(
            draw, keys, interpolating=interpolating, easing=easing, constant_speed=constant_speed, closed=loop is True
        )

    data = {
        "format": anim.FORMAT,
        "version": version,
        "name": draw(NAME),
        "fps": fps,
        "loop": loop,
        "position": {
            "interpolating": interpolating,
            "approximating": approximating,
            "options": options,
            "constant_speed": constant_speed,
        },
        "rotation": {"interpolation": draw(st.sampled_from(rotations.ROTATION_MODES)), "euler_order": euler_order},
        "timing": {"easing": easing},
        "keys": keys,
    }
    if draw(st.booleans()):
        size = draw(st.sampled_from([limits.MIN_AVATAR_SIZE, limits.MAX_AVATAR_SIZE, 1.0]))
        data["avatar"] = {"shape": draw(st.sampled_from(anim.AVATAR_SHAPES)), "size": size}
    if any(key.get("tangent") in getattr(anim, "V3_TANGENTS", ()) for key in keys):
        data["version"] = max(version, 3)  # Blender's own tangents (auto_clamped, vector) are format 3
    return data


# --------------------------------------------------------------------------------------------------------------------
# The caps, as explicit examples


def _cap_preset(
    count: int,
    *,
    fps: float = 24,
    frames: int | None = None,
    loop: bool = False,
    interpolating: str = "catmull_rom",
    approximating: str = "bspline",
    rotation: str = "slerp",
    constant_speed: bool = False,
    options: dict | None = None,
) -> dict:
    """``count`` keys spread over ``frames`` frames (default: 8 frames apart) on a wild path: extreme coordinates,
    quaternions of huge and tiny components, scales from MIN_SCALE to MAX_SCALE of changing sign."""
    span = (count - 1) * 8 if frames is None else frames - 1
    rng = np.random.default_rng(count)
    key_frames = np.linspace(0.0, span, count)
    signs = rng.choice([-1, 1], 3)  # one sign per scale component (a flip through 0 is refused)
    keys = []
    for i, frame in enumerate(key_frames):
        key = {
            "time": float(frame) / fps,
            "location": [float(c) for c in rng.choice([-1, 1], 3) * rng.uniform(0.0, limits.MAX_COORDINATE, 3)],
            "rotation": {"quaternion": [float(c) for c in rng.normal(size=4) * 10.0 ** rng.integers(-300, 300)]},
            "scale": [float(c) for c in signs * 10.0 ** rng.uniform(-6, 6, 3)],
        }
        if i % 3 == 1:
            key["rotation"] = {"euler": [float(a) for a in rng.uniform(-1, 1, 3) * limits.MAX_EULER_DEGREES]}
        if not constant_speed and i % 5 == 2:
            key["easing"] = timing.EASINGS[i % len(timing.EASINGS)]
        keys.append(key)
    if loop:
        keys[-1].update(location=keys[0]["location"], rotation=keys[0]["rotation"], scale=keys[0]["scale"])
    return {
        "format": anim.FORMAT,
        "version": anim.VERSION,
        "name": "cap",
        "fps": fps,
        "loop": loop,
        "position": {
            "interpolating": interpolating,
            "approximating": approximating,
            "options": options or {},
            "constant_speed": constant_speed,
        },
        "rotation": {"interpolation": rotation, "euler_order": "ZXY"},
        "keys": keys,
    }


CAP_EXAMPLES = {
    "max_keys_over_max_frames": _cap_preset(
        limits.MAX_KEYS,
        frames=limits.MAX_FRAMES,
        loop=True,
        interpolating="kochanek_bartels",
        rotation="squad",
        options={"tension": 1.0, "continuity": -1.0, "bias": 1.0},
    ),
    "max_bezier_order": _cap_preset(limits.MAX_BEZIER_ORDER + 1, approximating="bezier", interpolating="natural"),
    "max_bezier_order_constant_speed_loop": _cap_preset(
        limits.MAX_BEZIER_ORDER + 1, approximating="bezier", loop=True, constant_speed=True, rotation="euler"
    ),
}


# --------------------------------------------------------------------------------------------------------------------
# The contract


def check_samples(animation: anim.Animation, samples: dict[str, sampler.Samples]) -> None:
    """What every writer relies on: per variant, consecutive integer frames covering every key, ``time = frame /
    fps``, finite values, unit and sign-continuous quaternions, no zero scale factor."""
    assert set(samples) == set(anim.VARIANTS)
    key_frames = animation.times * animation.fps
    for variant, s in samples.items():
        where = f"{s.name}"
        n = len(s.frame)
        assert s.variant == variant and s.fps == animation.fps
        assert np.issubdtype(s.frame.dtype, np.integer), where
        assert s.time.shape == (n,) and s.location.shape == (n, 3), where
        assert s.rotation.shape == (n, 4) and s.scale.shape == (n, 3), where
        assert np.all(np.diff(s.frame) == 1), f"{where}: frames are not consecutive"
        assert s.frame[0] <= key_frames[0] + FRAME_SLACK, f"{where}: frame {s.frame[0]} misses the first key"
        assert s.frame[-1] >= key_frames[-1] - FRAME_SLACK, f"{where}: frame {s.frame[-1]} misses the last key"
        assert s.frame[0] > key_frames[0] - 1 - FRAME_SLACK and s.frame[-1] < key_frames[-1] + 1 + FRAME_SLACK
        assert np.array_equal(s.time, s.frame / animation.fps), where
        for field in ("location", "rotation", "scale"):
            values = getattr(s, field)
            bad = ~np.isfinite(values).all(axis=1)
            assert not bad.any(), f"{where}: {field} not finite at frames {s.frame[bad][:5]}"
        norm_error = np.abs(np.linalg.norm(s.rotation, axis=1) - 1.0)
        assert norm_error.max() <= UNIT_TOL, f"{where}: |q| off 1 by {norm_error.max():.3g}"
        flips = np.flatnonzero(np.einsum("ij,ij->i", s.rotation[:-1], s.rotation[1:]) < 0)
        assert flips.size == 0, f"{where}: quaternion sign flips after frames {s.frame[flips][:5]}"
        zero = (s.scale == 0).any(axis=1)
        assert not zero.any(), f"{where}: a zero scale factor at frames {s.frame[zero][:5]}"


def check_csv_round_trip(samples: sampler.Samples, folder: Path) -> None:
    path = folder / f"{samples.name}.csv"
    path.write_text(samples_csv.to_csv_text(samples), encoding="utf-8")
    back = samples_csv.read_csv(path, name=samples.name, variant=samples.variant)
    assert back.name == samples.name and back.variant == samples.variant
    assert back.fps == pytest.approx(samples.fps, rel=CSV_FPS_RTOL)
    for field in ("frame", "time", "location", "rotation", "scale"):
        assert np.array_equal(getattr(back, field), getattr(samples, field)), f"{samples.name}: CSV {field} differs"


def _load(preset: dict) -> anim.Animation:
    text = json.dumps(preset)
    try:
        return anim.loads(text, source="<drawn>")
    except anim.PresetError as exc:  # the strategy builds only valid presets: a refusal is a bug in one of us
        raise AssertionError(f"a valid preset was refused: {exc}\n{text}") from None


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(preset=presets())
@example(preset=CAP_EXAMPLES["max_keys_over_max_frames"])
@example(preset=CAP_EXAMPLES["max_bezier_order"])
@example(preset=CAP_EXAMPLES["max_bezier_order_constant_speed_loop"])
def test_every_accepted_preset_samples_whole(preset):
    animation = _load(preset)
    samples = sampler.sample(animation)
    check_samples(animation, samples)
    with tempfile.TemporaryDirectory() as folder:
        for s in samples.values():
            check_csv_round_trip(s, Path(folder))


#: Minimal presets that load but break the contract (found by this property; kept here, failing, until fixed).
def test_a_scale_that_flips_sign_between_keys_is_refused():
    """Found by this property test: a factor changing sign between keys crosses 0, and a frame can fall exactly on
    the crossing (frame 1 sampled scale (0, 1, 1) here); Blender's exporters then decompose a singular matrix into a
    wrong rotation. The loader refuses it, naming the key."""
    flip = {
        "format": "canned-animation",
        "version": 1,
        "name": "flip",
        "keys": [
            {"time": 0.0, "location": [0, 0, 0], "scale": [-1, 1, 1]},
            {"time": 2 / 24, "location": [0, 0, 0], "scale": [1, 1, 1]},
        ],
    }
    with pytest.raises(anim.PresetError) as info:
        anim.from_dict(flip, source="flip.json")
    assert info.value.path == "keys[1].scale[0]" and "pass through 0" in info.value.reason


@pytest.mark.parametrize("name", sorted(CAP_EXAMPLES))
def test_the_caps_are_accepted(name):
    preset = CAP_EXAMPLES[name]
    animation = _load(preset)
    frames, _ = sampler.frames_of(animation)
    assert len(animation.keys) in (limits.MAX_KEYS, limits.MAX_BEZIER_ORDER + 1)
    if name == "max_keys_over_max_frames":
        assert len(frames) == limits.MAX_FRAMES


def _quaternion_components(preset: dict) -> list[float]:
    return [abs(c) for k in preset["keys"] for c in k.get("rotation", {}).get("quaternion", ()) if c]


def _min_gap_frames(preset: dict) -> float:
    return float(np.diff([k["time"] for k in preset["keys"]]).min() / _spacing(preset["fps"]))


#: What the drawn presets must reach (each at least once in ``COVERAGE_EXAMPLES`` draws).
EDGES = {
    **{f"interpolating {f}": (lambda p, f=f: p["position"]["interpolating"] == f) for f in splines.INTERPOLATING},
    **{f"approximating {f}": (lambda p, f=f: p["position"]["approximating"] == f) for f in splines.APPROXIMATING},
    **{f"rotation {m}": (lambda p, m=m: p["rotation"]["interpolation"] == m) for m in rotations.ROTATION_MODES},
    **{f"easing {e}": (lambda p, e=e: p["timing"]["easing"] == e) for e in timing.EASINGS},
    "loop": lambda p: p["loop"],
    "loop of 3 keys": lambda p: p["loop"] and len(p["keys"]) == 3,
    "loop at constant speed": lambda p: p["loop"] and p["position"]["constant_speed"],
    "key easing at constant speed": lambda p: p["position"]["constant_speed"] and "easing" in p["keys"][-1],
    "tension ±1": lambda p: abs(p["position"]["options"].get("tension", 0)) == limits.MAX_OPTION,
    "continuity ±1": lambda p: abs(p["position"]["options"].get("continuity", 0)) == limits.MAX_OPTION,
    "bias": lambda p: "bias" in p["position"]["options"],
    "MIN_FPS": lambda p: p["fps"] == limits.MIN_FPS,
    "MAX_FPS": lambda p: p["fps"] == limits.MAX_FPS,
    "23.976 fps": lambda p: p["fps"] == 23.976,
    "29.97 fps": lambda p: p["fps"] == 29.97,
    "keys at the minimum spacing": lambda p: _min_gap_frames(p) < 1 + 1e-9,
    "a key near MAX_FRAME": lambda p: p["keys"][-1]["time"] * p["fps"] > limits.MAX_FRAME - 10,
    "a loop near MAX_FRAME": lambda p: p["loop"] and p["keys"][-1]["time"] * p["fps"] > limits.MAX_FRAME - 10,
    "MAX_COORDINATE": lambda p: any(abs(c) == limits.MAX_COORDINATE for k in p["keys"] for c in k["location"]),
    "a zero-length segment": lambda p: any(a["location"] == b["location"] for a, b in pairwise(p["keys"])),
    "quaternion component 1e300": lambda p: max(_quaternion_components(p), default=0) >= 1e299,
    "quaternion component 1e-300": lambda p: 0 < min(_quaternion_components(p), default=0) <= 1e-299,
    "MAX_EULER_DEGREES": lambda p: any(
        abs(a) == limits.MAX_EULER_DEGREES for k in p["keys"] for a in k.get("rotation", {}).get("euler", ())
    ),
    "a key's own Euler order": lambda p: any("order" in k.get("rotation", {}) for k in p["keys"]),
    "a held rotation": lambda p: any("rotation" not in k for k in p["keys"][1:]),
    "MIN_SCALE": lambda p: any(abs(c) == limits.MIN_SCALE for k in p["keys"] for c in k.get("scale", ())),
    "MAX_SCALE": lambda p: any(abs(c) == limits.MAX_SCALE for k in p["keys"] for c in k.get("scale", ())),
    "a mirrored (negative) scale": lambda p: any(c < 0 for k in p["keys"] for c in k.get("scale", ())),
}
if 2 in VERSIONS:
    EDGES |= {
        "version 1": lambda p: p["version"] == 1,
        "version 2": lambda p: p["version"] == 2,
        "monotone": lambda p: p["position"]["interpolating"] == "monotone",
        "a step": lambda p: any(k.get("interpolation") == "step" for k in p["keys"]),
        "a linear segment": lambda p: any(k.get("interpolation") == "linear" for k in p["keys"]),
        "a corner": lambda p: any(k.get("tangent") == "corner" for k in p["keys"]),
        "a clamped tangent": lambda p: any(k.get("tangent") == "clamped" for k in p["keys"]),
        "a velocity at MAX_VELOCITY": lambda p: any(
            abs(c) == MAX_VELOCITY for k in p["keys"] for c in k.get("velocity", ())
        ),
        "a broken velocity": lambda p: any("in_velocity" in k or "out_velocity" in k for k in p["keys"]),
        "a scale velocity": lambda p: any("scale_velocity" in k for k in p["keys"]),
        "per-key TCB": lambda p: any("tension" in k or "bias" in k for k in p["keys"]),
        "an easing object": lambda p: any(isinstance(k.get("easing"), dict) for k in p["keys"]),
        "elastic": lambda p: any("elastic" in str(k.get("easing")) for k in p["keys"]),
        "back": lambda p: any("back" in str(k.get("easing")) for k in p["keys"]),
        "bounce": lambda p: any("bounce" in str(k.get("easing")) for k in p["keys"]),
    }
COVERAGE_EXAMPLES = 1000


def test_the_strategy_reaches_the_edges():
    """The edges the contract is about are in the drawn space (drawn only, not sampled: this is fast)."""
    seen: Counter[str] = Counter()

    @settings(
        max_examples=COVERAGE_EXAMPLES,
        deadline=None,
        derandomize=True,
        database=None,
        phases=[Phase.generate],
        suppress_health_check=list(HealthCheck),
    )
    @given(presets())
    def tally(preset):
        seen.update(name for name, reached in EDGES.items() if reached(preset))

    tally()
    missing = [name for name in EDGES if not seen[name]]
    assert not missing, f"not drawn in {COVERAGE_EXAMPLES} presets: {missing}"
