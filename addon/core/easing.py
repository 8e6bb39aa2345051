"""Easing curves of a key segment: the v1 five and Blender's (Robert Penner's) easing set, on the normalised segment.

An easing maps the segment's normalised time u in [0, 1] to its normalised progress (0 at the first key, 1 at the
second): the eased value is ``v0 + change * easing(u)``. Overshooting kinds (``back``, ``elastic``) leave [0, 1] in
between.

The formulas are Blender's own (``source/blender/blenlib/intern/easing.cc``: ``BLI_easing_sine_ease_in`` …
``BLI_easing_elastic_ease_in_out``, as ``fcurve_eval_keyframes_interpolate`` in ``blenkernel/intern/fcurve.cc``
calls them with begin = the first key's value, change = the value difference, duration = the frames between the
keys) with begin 0, change 1, duration 1. Each family is written once as its ease-in curve; Blender's ease-out is
its mirror ``1 - in(1 - u)`` and its ease-in-out the two halves ``in(2u) / 2`` and ``1/2 + out(2u - 1) / 2`` (the
same algebra as easing.cc; ``back`` in-out scales the overshoot by 1.525, as Penner does). ``tests/blender`` checks
every kind against Blender's F-curve evaluation.

Parameters (``PARAMETERS``: default, lo, hi, all inclusive):

- ``back``: ``overshoot`` — Penner's s; the default 1.70158 (Blender's default ``back``) overshoots by 10 %.
- ``elastic``: ``amplitude`` — relative to the segment's value change; 1 (Penner's a = c) is the plain wave, below 1
  Blender damps it to that fraction (ramping back to full within a quarter period of the resting end, Blender's
  ``elastic_blend``), above 1 it swings wider. ``period`` — the wave's period as a fraction of the segment's
  duration (Penner's 0.3); in ``elastic_in_out`` the formula runs on half-segment time, so its waves are
  ``period / 2`` of the segment long (Penner's own in-out default, Blender's for period 0, would be 0.45).

Elastic is Blender's also at the resting end: u = 0 (in) or u = 1 (out) returns the key exactly, next to which the
formula is off by up to amplitude · 2⁻¹⁰ (Penner's wave never quite reaches rest).

Blender (``blender_easing``; the keyframe at the start of the segment carries it):

============================  ======================================================================
``linear``                    LINEAR
``ease_in`` / ``ease_out``    QUAD, EASE_IN / EASE_OUT (u², 1 − (1 − u)²)
``ease_in_out``               CUBIC, EASE_IN_OUT (4u³, then 1 − 4(1 − u)³)
``smoothstep``                none (None: sample it)
``FAMILY_DIRECTION``          the family's type (``expo`` EXPO, ``circ`` CIRC, …), EASE_IN / EASE_OUT / EASE_IN_OUT
``back``                      ``back`` = overshoot
``elastic``                   ``amplitude`` = amplitude · |change|, ``period`` = period · frames
============================  ======================================================================

The easing is always set explicitly: Blender's AUTO means EASE_OUT for BACK, BOUNCE and ELASTIC but EASE_IN for the
others. One case has no Blender form: ``elastic`` with amplitude > 1 on a falling channel (change < 0), where
easing.cc's ``asinf(change / amplitude)`` phase makes the wave not the mirror of the rising one; ``blender_easing``
returns None for it.
"""

from __future__ import annotations

import math
from dataclasses import KW_ONLY, dataclass

import numpy as np

from ._checks import as_real_array

__all__ = ["DIRECTIONS", "FAMILIES", "KINDS", "LINEAR", "PARAMETERS", "V1_KINDS", "Easing", "blender_easing"]

V1_KINDS = ("linear", "ease_in", "ease_out", "ease_in_out", "smoothstep")
FAMILIES = ("sine", "quad", "cubic", "quart", "quint", "expo", "circ", "back", "bounce", "elastic")
DIRECTIONS = ("in", "out", "in_out")
KINDS = V1_KINDS + tuple(f"{family}_{direction}" for family in FAMILIES for direction in DIRECTIONS)

#: family -> parameter -> (default, lo, hi); the range is inclusive.
PARAMETERS: dict[str, dict[str, tuple[float, float, float]]] = {
    "back": {"overshoot": (1.70158, 0.0, 10.0)},
    # period >= 0.02: Blender reads a period of 0 as "its default", and 50 waves per segment is already a blur
    "elastic": {"amplitude": (1.0, 0.0, 10.0), "period": (0.3, 0.02, 1.0)},
}
PARAMETER_NAMES = ("overshoot", "amplitude", "period")

_V1_DIRECTIONS = {"linear": None, "ease_in": "in", "ease_out": "out", "ease_in_out": "in_out", "smoothstep": "in_out"}

# ---------------------------------------------------------------------------------------------------------------------
# the curves: v1 formulas as timing.py has them; each family's ease-in as easing.cc has it (begin 0, change 1,
# duration 1). The ease-in functions get v in [0, 1].


def _v1_ease_in_out(u):
    return np.where(u < 0.5, 4.0 * u**3, 1.0 - 4.0 * (1.0 - u) ** 3)


_V1 = {
    "linear": lambda u: u,
    "ease_in": lambda u: u * u,
    "ease_out": lambda u: u * (2.0 - u),
    "ease_in_out": _v1_ease_in_out,
    "smoothstep": lambda u: u * u * (3.0 - 2.0 * u),
}

_POW_MIN = 2.0**-10  # easing.cc lowers and rescales Penner's 2^(10(v-1)) so expo starts exactly at 0
_POW_SCALE = 1.0 / (1.0 - _POW_MIN)


def _bounce_out(v):
    # four parabolas, each touching 1 at its ends' bounce heights (BLI_easing_bounce_ease_out)
    k = 7.5625
    return np.select(
        [v < 1 / 2.75, v < 2 / 2.75, v < 2.5 / 2.75],
        [k * v * v, k * (v - 1.5 / 2.75) ** 2 + 0.75, k * (v - 2.25 / 2.75) ** 2 + 0.9375],
        k * (v - 2.625 / 2.75) ** 2 + 0.984375,
    )


def _back_in(v, *, overshoot):
    return v * v * ((overshoot + 1.0) * v - overshoot)


def _elastic_in(v, *, amplitude, period):
    tau = v - 1.0  # time from the segment's end, in durations (<= 0): the wave decays as 2^(10 tau) away from it
    if amplitude < 1.0:
        # easing.cc's elastic_blend: the wave is damped to `amplitude`, except within a quarter period of the end,
        # where the damping ramps back to none (so the curve still arrives at 1 without a jump)
        quarter = period / 4.0
        ramp = np.minimum(np.abs(tau) / quarter, 1.0)
        factor, shift = amplitude * ramp + (1.0 - ramp), quarter
        amplitude = 1.0
    else:  # a wider wave, phase-shifted so it still passes through 1 at the end
        factor, shift = 1.0, period / (2.0 * math.pi) * math.asin(1.0 / amplitude)
    return -factor * amplitude * np.exp2(10.0 * tau) * np.sin((tau - shift) * (2.0 * math.pi) / period)


_IN = {
    "sine": lambda v: 1.0 - np.cos(v * (math.pi / 2.0)),
    "quad": lambda v: v * v,
    "cubic": lambda v: v**3,
    "quart": lambda v: v**4,
    "quint": lambda v: v**5,
    "expo": lambda v: (np.exp2(10.0 * (v - 1.0)) - _POW_MIN) * _POW_SCALE,
    "circ": lambda v: 1.0 - np.sqrt(1.0 - v * v),
    "back": _back_in,
    "bounce": lambda v: 1.0 - _bounce_out(1.0 - v),
    "elastic": _elastic_in,
}


def _family_curve(family: str, direction: str, u: np.ndarray, params: dict) -> np.ndarray:
    ease_in = _IN[family]
    if direction == "in":
        return ease_in(u, **params)
    if direction == "out":
        return 1.0 - ease_in(1.0 - u, **params)
    if family == "back":  # Penner's in-out back scales s so the overshoot per half matches the one-sided kinds
        params = {"overshoot": params["overshoot"] * 1.525}
    # both halves over all samples (vectorised), each fed only its own half's range (circ's sqrt needs v <= 1)
    first = 0.5 * ease_in(np.minimum(2.0 * u, 1.0), **params)
    second = 1.0 - 0.5 * ease_in(np.minimum(2.0 - 2.0 * u, 1.0), **params)
    return np.where(u < 0.5, first, second)


# ---------------------------------------------------------------------------------------------------------------------
# the value type


def _check_parameter(kind: str, family: str | None, name: str, value) -> float:
    own = PARAMETERS.get(family, {})
    if name not in own:
        has = f"its parameters: {', '.join(own)}" if own else f"{kind} has none"
        raise ValueError(f"{name} is not a parameter of {kind} ({has})")
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    _, lo, hi = own[name]
    try:
        value = float(value)
    except OverflowError:  # an int beyond float64: out of any range
        value = math.inf if value > 0 else -math.inf
    if not lo <= value <= hi:  # also refuses NaN
        raise ValueError(f"{name} must be in [{lo:g}, {hi:g}], got {value:g}")
    return value


@dataclass(frozen=True)
class Easing:
    """An easing kind with its parameters; ``Easing("back_out", overshoot=2.5)``, called on u gives the curve.

    The family's parameters left out take their defaults (so equal easings compare equal); the others stay None.
    """

    kind: str
    _: KW_ONLY
    overshoot: float | None = None
    amplitude: float | None = None
    period: float | None = None

    def __post_init__(self):
        if not isinstance(self.kind, str) or self.kind not in KINDS:
            raise ValueError(f"unknown easing {self.kind!r} (valid: {', '.join(KINDS)})")
        family = self.family
        for name in PARAMETER_NAMES:
            value = getattr(self, name)
            if value is not None:
                value = _check_parameter(self.kind, family, name, value)
            elif name in PARAMETERS.get(family, {}):
                value = PARAMETERS[family][name][0]
            object.__setattr__(self, name, value)  # frozen: the normalised value is set once, here

    @property
    def family(self) -> str | None:
        """``"back"`` for ``back_in_out``; None for the v1 kinds."""
        return None if self.kind in V1_KINDS else self.kind.split("_", 1)[0]

    @property
    def direction(self) -> str | None:
        """``"in"``, ``"out"`` or ``"in_out"`` (the end(s) at rest); None for ``linear``."""
        if self.kind in V1_KINDS:
            return _V1_DIRECTIONS[self.kind]
        return self.kind.split("_", 1)[1]

    @property
    def params(self) -> dict[str, float]:
        """The family's parameters and their values (empty for families without any)."""
        return {name: getattr(self, name) for name in PARAMETERS.get(self.family, {})}

    @property
    def is_linear(self) -> bool:
        return self.kind == "linear"

    @property
    def overshoots(self) -> bool:
        """True when the curve may leave [0, 1] inside the segment (elastic; back with a positive overshoot)."""
        return self.family == "elastic" or (self.family == "back" and self.overshoot > 0.0)

    @property
    def blender_native(self) -> bool:
        """Blender's easing interpolation reproduces it on any channel (else a segment with it is sampled)."""
        if self.family == "elastic" and self.amplitude > 1.0:
            return False  # Blender's wide-wave regime is not symmetric in the sign of the change
        return blender_easing(self, frames=1.0, change=1.0) is not None

    @property
    def is_v1(self) -> bool:
        """One of the v1 five (any other kind, and the object form in JSON, needs format version 2)."""
        return self.kind in V1_KINDS

    def __call__(self, u) -> np.ndarray:
        """The curve at ``u`` (any shape, finite; clamped to [0, 1]: outside the segment its ends hold); exactly 0
        at u = 0 and 1 at u = 1."""
        u = as_real_array(u, "u")
        if not np.all(np.isfinite(u)):
            raise ValueError("u contains NaN or inf")
        u = np.clip(u, 0.0, 1.0)
        if self.kind in V1_KINDS:
            return np.asarray(_V1[self.kind](u), dtype=np.float64)
        y = np.asarray(_family_curve(self.family, self.direction, u, self.params), dtype=np.float64)
        return np.where(u == 0.0, 0.0, np.where(u == 1.0, 1.0, y))  # Blender returns the keys themselves there

    def to_json(self) -> str | dict:
        """The kind's name when every parameter has its default, else ``{"kind": ..., PARAMETER: value, ...}``."""
        params = self.params
        if all(value == PARAMETERS[self.family][name][0] for name, value in params.items()):
            return self.kind
        return {"kind": self.kind, **params}

    @classmethod
    def from_json(cls, value) -> Easing:
        """An easing from its JSON: a kind's name or an object with ``kind`` and parameters. Bad input raises
        ValueError with a message that reads after the field's path (``keys[3].easing: ...``)."""
        if isinstance(value, str):
            return cls(value)
        if not isinstance(value, dict):
            raise ValueError(f'expected an easing name or an object with "kind", got {value!r}')
        if "kind" not in value:
            raise ValueError('an easing object needs "kind"')
        unknown = sorted(set(value) - {"kind", *PARAMETER_NAMES}, key=str)
        if unknown:
            raise ValueError(f"unknown field {unknown[0]!r} (valid: kind, {', '.join(PARAMETER_NAMES)})")
        return cls(value["kind"], **{name: value[name] for name in PARAMETER_NAMES if name in value})


#: The default easing (constant speed along the segment's curve).
LINEAR = Easing("linear")

# ---------------------------------------------------------------------------------------------------------------------
# Blender

_BLENDER_TYPES = {
    "sine": "SINE",
    "quad": "QUAD",
    "cubic": "CUBIC",
    "quart": "QUART",
    "quint": "QUINT",
    "expo": "EXPO",
    "circ": "CIRC",
    "back": "BACK",
    "bounce": "BOUNCE",
    "elastic": "ELASTIC",
}
_BLENDER_EASINGS = {"in": "EASE_IN", "out": "EASE_OUT", "in_out": "EASE_IN_OUT"}
_V1_AS_FAMILY = {"ease_in": "quad_in", "ease_out": "quad_out", "ease_in_out": "cubic_in_out"}


def blender_easing(easing: Easing | str, *, frames: float, change: float) -> dict | None:
    """The Keyframe properties (``interpolation``, ``easing``, ``back`` / ``amplitude`` / ``period`` where the type
    has them) for the key that starts a segment of ``frames`` frames whose value changes by ``change``, so that
    Blender evaluates it as ``v0 + change * easing(u)``; None where Blender has no such easing (sample it)."""
    easing = easing if isinstance(easing, Easing) else Easing(easing)
    frames, change = float(frames), float(change)
    if not (math.isfinite(frames) and frames > 0.0):
        raise ValueError(f"frames must be a positive finite number, got {frames}")
    if not math.isfinite(change):
        raise ValueError(f"change must be a finite number, got {change}")
    if easing.is_linear:
        return {"interpolation": "LINEAR"}
    if easing.kind == "smoothstep":
        return None
    if easing.kind in _V1_AS_FAMILY:
        easing = Easing(_V1_AS_FAMILY[easing.kind])
    if easing.family == "elastic" and easing.amplitude > 1.0 and change < 0.0:
        return None  # easing.cc's wider wave is not the mirror of the rising one for a falling channel
    props = {"interpolation": _BLENDER_TYPES[easing.family], "easing": _BLENDER_EASINGS[easing.direction]}
    if easing.family == "back":
        props["back"] = easing.overshoot
    if easing.family == "elastic":
        props["amplitude"] = easing.amplitude * abs(change)
        props["period"] = easing.period * frames
    return props
