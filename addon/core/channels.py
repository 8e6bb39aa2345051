"""The artist's own curves (preset format 3, ``"curves"``): Blender's F-curves of location, rotation and scale, each
channel with its keys at its own times, read from a preset, written back, and evaluated as the object's pose.

A preset's ``curves`` object gives, for any of ``location``, ``rotation`` and ``scale``, one channel per component
(``rotation`` in ``rotation_mode``: an Euler order's 3 angles in degrees, a ``QUATERNION``'s 4 wxyz components, or
``AXIS_ANGLE``'s angle in degrees and axis x, y, z). A channel is an F-curve in seconds::

    {"keys": [{"time": 0.5, "value": 1.0, "interpolation": "bezier", "easing": "auto",
               "handle_left": [0.4, 1.0], "handle_right": [0.6, 1.0],
               "handle_left_type": "free", "handle_right_type": "aligned"}, ...],
     "extrapolation": "constant", "auto_smoothing": "none",
     "cycles": {"before": "repeat", "after": "repeat_offset", "before_count": 0, "after_count": 0}}

Each channel is a :class:`core.fcurves.FCurve`, evaluated as Blender evaluates it; the pose is built from the
channels as Blender builds an object's rotation from its mode (Euler angles in their order; a quaternion normalised;
an axis-angle's axis normalised, a zero axis the identity). A property the curves do not give is interpolated
from the preset's keys as in format 2; the keys also give the approximating motion and the clip's span.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import fcurves, limits, placement, rotations, splines

__all__ = ["PROPERTIES", "ROTATION_MODES", "ArtistCurves", "Channel", "channel_dict", "curves_dict", "read"]

PROPERTIES = ("location", "rotation", "scale")
EULER_ORDERS = rotations.EULER_ORDERS
ROTATION_MODES = (*EULER_ORDERS, "QUATERNION", "AXIS_ANGLE")
CHANNEL_FIELDS = ("keys", "extrapolation", "auto_smoothing", "cycles")
KEY_FIELDS = (
    "time",
    "value",
    "interpolation",
    "easing",
    "handle_left",
    "handle_right",
    "handle_left_type",
    "handle_right_type",
    "back",
    "amplitude",
    "period",
)
CYCLE_FIELDS = ("before", "after", "before_count", "after_count")
#: Per-key parameters and the interpolations that read them (written only there).
PARAMETER_USERS = {"back": ("back",), "amplitude": ("elastic",), "period": ("elastic",)}
#: Largest magnitude of a channel value: metres, degrees, quaternion / axis components, scale factors.
MAX_VALUE = {"location": limits.MAX_COORDINATE, "rotation": limits.MAX_EULER_DEGREES, "scale": limits.MAX_SCALE}
MAX_CYCLE_COUNT = 10_000
#: A key's easing parameters where it gives none: Blender's new-keyframe back and amplitude; a period of 0, which
#: Blender's elastic reads as 0.3 of the segment (its 4.1 default is in frames, which a preset in seconds has not).
KEY_DEFAULTS = {"back": 1.70158, "amplitude": 0.8, "period": 0.0}


def width(prop: str, rotation_mode: str) -> int:
    """How many channels ``prop`` has in ``rotation_mode``: 3, or 4 for a quaternion or an axis-angle rotation."""
    return 4 if prop == "rotation" and rotation_mode in ("QUATERNION", "AXIS_ANGLE") else 3


def degree_components(prop: str, rotation_mode: str) -> tuple[int, ...]:
    """The components of ``prop`` given in degrees (radians in Blender): Euler angles, an axis-angle's angle."""
    if prop != "rotation":
        return ()
    return (0, 1, 2) if rotation_mode in EULER_ORDERS else (0,) if rotation_mode == "AXIS_ANGLE" else ()


@dataclass(frozen=True)
class Channel:
    """One F-curve of a preset: its checked keys as ``columns`` (each of :data:`KEY_FIELDS` to a list with one entry
    per key: a handle is a ``(time, value)`` tuple or None, a parameter None where the key does not give it), its
    ``options`` (extrapolation, auto_smoothing, cycles) and ``fcurve``, the model built from them (times in seconds,
    values in the file's units); ``keys`` are the same as dicts, ``spec`` the canonical JSON object (what
    :func:`channel_dict` writes), both made when first asked for."""

    columns: dict
    options: dict
    fcurve: fcurves.FCurve

    @classmethod
    def from_keys(cls, keys: list[dict], options: dict, fcurve: fcurves.FCurve) -> Channel:
        return cls(key_columns(keys), options, fcurve)

    @property
    def times(self) -> np.ndarray:
        return self.fcurve.x

    @functools.cached_property
    def keys(self) -> tuple[dict, ...]:
        return tuple(_key_rows(self.columns))

    @functools.cached_property
    def spec(self) -> dict:
        return channel_dict(list(self.keys), **self.options)


def _key_rows(columns: dict) -> list[dict]:
    """Key columns as one dict per key (a parameter only where given)."""
    names = [name for name in KEY_FIELDS if name not in PARAMETER_USERS]
    rows = zip(*(columns[name] for name in names), strict=True)
    out = [dict(zip(names, row, strict=True)) for row in rows]
    for name in PARAMETER_USERS:
        for key, value in zip(out, columns[name], strict=True):
            if value is not None:
                key[name] = value
    return out


def _json_key(key: dict) -> dict:
    """A key row as a preset's JSON key (what :func:`_key` reads): no absent handles, handles as lists."""
    return {
        name: list(value) if isinstance(value, tuple) else value for name, value in key.items() if value is not None
    }


def key_columns(keys: list[dict]) -> dict:
    """Keys (dicts with :data:`KEY_FIELDS`, handles and parameters optional) as a :class:`Channel`'s columns."""
    return {name: [key.get(name) for key in keys] for name in KEY_FIELDS}


@dataclass(frozen=True)
class ArtistCurves:
    """The ``curves`` of a preset: ``rotation_mode`` and, per property, its channels (None: from the keys)."""

    rotation_mode: str
    location: tuple[Channel, ...] | None = None
    rotation: tuple[Channel, ...] | None = None
    scale: tuple[Channel, ...] | None = None

    def given(self, prop: str) -> bool:
        return getattr(self, prop) is not None

    def key_times(self) -> np.ndarray:
        """Every channel's key times, sorted and unique."""
        found = [c.times for prop in PROPERTIES if self.given(prop) for c in getattr(self, prop)]
        return np.unique(np.concatenate(found)) if found else np.zeros(0)

    def values(self, prop: str, t, *, derivative: int = 0) -> np.ndarray:
        """``(m, d)``: the channels of ``prop`` at ``t`` (seconds), in Blender's units (radians for angles)."""
        t = np.asarray(t, dtype=float).reshape(-1)
        columns = [c.fcurve.evaluate(t, derivative=derivative) for c in getattr(self, prop)]
        out = np.stack(columns, axis=1)
        degrees = list(degree_components(prop, self.rotation_mode))
        if degrees:
            out[:, degrees] = np.radians(out[:, degrees])
        return out

    def rotation_at(self, t) -> np.ndarray:
        """``(m, 4)`` unit wxyz: the rotation the channels give, as Blender builds it from the object's mode."""
        return quaternions_of(self.values("rotation", t), self.rotation_mode)


def quaternions_of(values: np.ndarray, rotation_mode: str) -> np.ndarray:
    """``(m, 4)`` unit wxyz of rotation channel values ``(m, 3|4)`` (radians) as Blender turns an object in
    ``rotation_mode``: Euler angles in the order's own convention; a quaternion normalised (a zero one becomes
    (0, 1, 0, 0), as ``normalize_qt`` leaves it); an axis-angle with its axis normalised (a zero axis: identity)."""
    if rotation_mode in EULER_ORDERS:
        return rotations.from_euler(values, order=rotation_mode)
    if rotation_mode == "AXIS_ANGLE":
        return placement.axis_angle_quaternions(values)
    return rotations.normalize_as_blender(values)


# --------------------------------------------------------------------------------------------------------------------
# Reading (``v`` is core.animation's Validator: its typed readers raise PresetError naming the file and the field)


def read(v: Any, raw: Any, path: str = "curves", *, fps: float) -> ArtistCurves:
    """The checked :class:`ArtistCurves` of a preset's ``curves`` object (``fps``: the preset's rate, for Blender's
    key snap, which is in frames). An :class:`ArtistCurves` already built by :func:`from_columns` (Keys from Action
    hands the loader its curves so) is taken as it is: it was checked when built."""
    if isinstance(raw, ArtistCurves):
        return raw
    top = v.mapping(raw, path)
    v.allowed(top, path, required={"rotation_mode"}, optional=set(PROPERTIES))
    mode = v.choice(top["rotation_mode"], f"{path}.rotation_mode", ROTATION_MODES)
    if not any(prop in top for prop in PROPERTIES):
        v.fail(path, "gives no channels: give location, rotation or scale (or leave curves out)")
    props = {}
    for prop in PROPERTIES:
        if prop in top:
            props[prop] = _property(v, top[prop], f"{path}.{prop}", prop, mode, fps)
    return ArtistCurves(rotation_mode=mode, **props)


def _property(v: Any, raw: Any, path: str, prop: str, mode: str, fps: float) -> tuple[Channel, ...]:
    count = width(prop, mode)
    if not isinstance(raw, list) or len(raw) != count:
        shown = f"{len(raw)} entries" if isinstance(raw, list) else "not a list"
        v.fail(path, f"needs {count} channels for {prop} in rotation mode {mode}, got {shown}")
    limit = _value_limit(prop, mode)
    return tuple(_channel(v, item, f"{path}[{i}]", limit, fps) for i, item in enumerate(raw))


def _channel(v: Any, raw: Any, path: str, limit: float, fps: float) -> Channel:
    spec = v.mapping(raw, path)
    v.allowed(spec, path, required={"keys"}, optional=set(CHANNEL_FIELDS))
    keys = spec["keys"]
    if not isinstance(keys, list):
        v.fail(f"{path}.keys", "must be a list of at least one key object")
    _check_key_count(v, len(keys), f"{path}.keys")
    extrapolation = v.choice(spec.get("extrapolation", "constant"), f"{path}.extrapolation", fcurves.EXTRAPOLATIONS)
    smoothing = v.choice(spec.get("auto_smoothing", "none"), f"{path}.auto_smoothing", fcurves.AUTO_SMOOTHING)
    cycles = _cycles(v, spec["cycles"], f"{path}.cycles") if "cycles" in spec else None
    columns = _plain_keys(keys, limit)  # the common case checked in bulk; anything else key by key, for the message
    if columns is None:
        columns = _keys_one_by_one(v, keys, path, limit)
    options = {"extrapolation": extrapolation, "auto_smoothing": smoothing, "cycles": cycles}
    return _checked_channel(v, columns, options, path, fps)


def _value_limit(prop: str, rotation_mode: str) -> float:
    """The largest magnitude of a channel value of ``prop``: quaternion and axis-angle components as scale factors."""
    return MAX_VALUE[prop] if prop != "rotation" or rotation_mode in EULER_ORDERS else MAX_VALUE["scale"]


def _keys_one_by_one(v: Any, keys: list, path: str, limit: float) -> dict:
    """The columns of JSON ``keys`` read key by key (:func:`_key`): the first bad field named ``PATH.keys[i].FIELD``."""
    return key_columns([_key(v, key, f"{path}.keys[{i}]", limit) for i, key in enumerate(keys)])


def _check_key_count(v: Any, count: int, path: str) -> None:
    if count == 0:
        v.fail(path, "must be a list of at least one key object")
    if count > limits.MAX_KEYS:
        v.fail(path, f"{count} keys is more than the cap of {limits.MAX_KEYS:,}")


def _checked_channel(v: Any, columns: dict, options: dict, path: str, fps: float) -> Channel:
    """The channel of checked key columns: its keys in time order, its model (whose own refusals name ``path``)."""
    _check_order(v, columns["time"], path)
    return Channel(columns, options, _fcurve(v, columns, path, fps=fps, **options))


def from_columns(v: Any, rotation_mode: str, props: dict, *, fps: float, path: str = "curves") -> ArtistCurves:
    """The :class:`ArtistCurves` of channels given as key columns (what Keys from Action reads from Blender's
    arrays, checked here as :func:`read` checks a preset's keys, without the dicts): ``props`` maps a property to
    its channels, each ``(columns, options)``; columns as :class:`Channel` holds them, options all given."""
    if rotation_mode not in ROTATION_MODES:
        v.fail(f"{path}.rotation_mode", f"unknown {rotation_mode!r} (valid: {', '.join(ROTATION_MODES)})")
    out = {}
    for prop, given in props.items():
        if len(given) != width(prop, rotation_mode):
            v.fail(f"{path}.{prop}", f"needs {width(prop, rotation_mode)} channels, got {len(given)}")
        limit = _value_limit(prop, rotation_mode)
        channels = []
        for i, (columns, options) in enumerate(given):
            where = f"{path}.{prop}[{i}]"
            _check_key_count(v, len(columns["time"]), f"{where}.keys")
            if options["cycles"] is not None:
                _cycles(v, {name: getattr(options["cycles"], name) for name in CYCLE_FIELDS}, f"{where}.cycles")
            checked = _plain_columns(columns, limit)
            if checked is None:  # the first bad field named, as in a preset's keys
                checked = _keys_one_by_one(v, [_json_key(key) for key in _key_rows(columns)], where, limit)
            channels.append(_checked_channel(v, checked, options, where, fps))
        out[prop] = tuple(channels)
    return ArtistCurves(rotation_mode=rotation_mode, **out)


_ENUM_FIELDS = {
    "interpolation": ("bezier", frozenset(fcurves.INTERPOLATIONS)),
    "easing": ("auto", frozenset(fcurves.EASINGS)),
    "handle_left_type": ("auto_clamped", frozenset(fcurves.HANDLE_TYPES)),
    "handle_right_type": ("auto_clamped", frozenset(fcurves.HANDLE_TYPES)),
}
_KEY_SET = frozenset(KEY_FIELDS)
_PLAIN_NUMBER_TYPES = frozenset((float, int))


def _plain_keys(keys: list, limit: float) -> dict | None:
    """The keys' columns as :func:`_key` reads them when every key is plainly valid (checked column by column, in
    bulk), else None: then :func:`_key` reads them one by one and names the first bad field."""
    if not all(type(k) is dict and k.keys() <= _KEY_SET and "time" in k and "value" in k for k in keys):
        return None
    columns = {name: [k[name] for k in keys] for name in ("time", "value")}
    columns.update({name: [k.get(name, default) for k in keys] for name, (default, _) in _ENUM_FIELDS.items()})
    for side in ("handle_left", "handle_right"):
        handles = [k.get(side) for k in keys]
        if not all(h is None or (type(h) is list and len(h) == 2) for h in handles):
            return None
        columns[side] = handles
    columns.update({name: [k.get(name) for k in keys] for name in PARAMETER_USERS})
    if any(None in columns[name] and any(k.get(name, 0) is None for k in keys) for name in PARAMETER_USERS):
        return None  # a parameter given as null: key by key, which refuses it at its field
    return _plain_columns(columns, limit)


def _plain_columns(columns: dict, limit: float) -> dict | None:
    """``columns`` (see :class:`Channel`; handles as pairs) with numbers as floats and handles as tuples when every
    entry is plainly valid: finite numbers within their bounds, known names, the handles a free or aligned type
    needs; else None."""
    out = dict(columns)
    for name, bound in (("time", limits.MAX_FRAME), ("value", limit)):
        out[name] = _plain_numbers(columns[name], bound)
        if out[name] is None:
            return None
    if not all(set(map(type, columns[name])) <= {str} for name in _ENUM_FIELDS):  # a list is no name (unhashable)
        return None
    if not all(set(columns[name]) <= valid for name, (_, valid) in _ENUM_FIELDS.items()):
        return None
    for side in ("handle_left", "handle_right"):
        handles = out[side] = _plain_handles(columns[side], limit)
        if handles is None:
            return None
        kinds = columns[f"{side}_type"]
        if None in handles and any(h is None and k in ("free", "aligned") for h, k in zip(handles, kinds, strict=True)):
            return None
    for name in PARAMETER_USERS:
        given = [x for x in columns[name] if x is not None]
        if given and _plain_numbers(given, limits.MAX_FRAME) is None:
            return None
        out[name] = [None if x is None else float(x) for x in columns[name]]
    return out


def _plain_handles(handles: list, limit: float) -> list | None:
    """``handles`` as ``(time, value)`` float tuples (None stays None) when every given one is a pair of plain
    numbers within ``limit``, else None; a list of float tuples (Keys from Action's) is returned as it is."""
    given = [h for h in handles if h is not None] if None in handles else handles
    if not set(map(type, given)) <= {list, tuple} or not set(map(len, given)) <= {2}:
        return None
    numbers = set(map(type, itertools.chain.from_iterable(given)))
    if not numbers <= _PLAIN_NUMBER_TYPES:
        return None
    if given and not bool(np.all(np.abs(np.array(given, dtype=float)) <= limit)):
        return None
    if given is handles and numbers == {float} and set(map(type, handles)) == {tuple}:
        return handles
    return [None if h is None else (float(h[0]), float(h[1])) for h in handles]


def _plain_numbers(values: list, bound: float) -> list[float] | None:
    """``values`` as floats when every one is a finite int or float of magnitude at most ``bound``, else None."""
    if not set(map(type, values)) <= _PLAIN_NUMBER_TYPES:  # not bool, not strings numpy would convert
        return None
    array = np.array(values, dtype=float)
    return array.tolist() if bool(np.all(np.abs(array) <= bound)) else None


def _key(v: Any, raw: Any, path: str, limit: float) -> dict:
    key = v.mapping(raw, path)
    v.allowed(key, path, required={"time", "value"}, optional=set(KEY_FIELDS))
    out = {
        "time": v.number(key["time"], f"{path}.time", limit=limits.MAX_FRAME),
        "value": v.number(key["value"], f"{path}.value", limit=limit),
        "interpolation": v.choice(key.get("interpolation", "bezier"), f"{path}.interpolation", fcurves.INTERPOLATIONS),
        "easing": v.choice(key.get("easing", "auto"), f"{path}.easing", fcurves.EASINGS),
    }
    for side in ("left", "right"):
        kind = v.choice(
            key.get(f"handle_{side}_type", "auto_clamped"), f"{path}.handle_{side}_type", fcurves.HANDLE_TYPES
        )
        out[f"handle_{side}_type"] = kind
        handle = key.get(f"handle_{side}")
        if handle is None and kind in ("free", "aligned"):
            v.fail(f"{path}.handle_{side}", f"a {kind} handle needs its [time, value]")
        out[f"handle_{side}"] = None if handle is None else v.vector(handle, f"{path}.handle_{side}", 2, limit=limit)
    for name in PARAMETER_USERS:
        if name in key:
            out[name] = v.number(key[name], f"{path}.{name}", limit=limits.MAX_FRAME)
    return out


def _check_order(v: Any, times: list[float], path: str) -> None:
    times = np.asarray(times, dtype=float)
    bad = np.flatnonzero(np.diff(times) <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        v.fail(f"{path}.keys[{i}].time", f"{times[i]:g} s is not after the previous key's {times[i - 1]:g} s")


def _cycles(v: Any, raw: Any, path: str) -> fcurves.Cycles:
    spec = v.mapping(raw, path)
    v.allowed(spec, path, optional=set(CYCLE_FIELDS))
    modes = {
        side: v.choice(spec.get(side, "repeat"), f"{path}.{side}", fcurves.CYCLE_MODES) for side in ("before", "after")
    }
    counts = {}
    for name in ("before_count", "after_count"):
        count = v.within(spec.get(name, 0), f"{path}.{name}", 0, MAX_CYCLE_COUNT)
        if not float(count).is_integer():
            v.fail(f"{path}.{name}", f"must be a whole number of cycles (0: endless), got {count:g}")
        counts[name] = int(count)
    return fcurves.Cycles(**modes, **counts)


def _fcurve(
    v: Any, columns: dict, path: str, *, extrapolation: str, auto_smoothing: str, cycles, fps: float
) -> fcurves.FCurve:
    """The model of the channel; its own checks (a handle on the wrong side of its key ...) as a PresetError."""
    handles = {
        side: None if None in columns[side] else np.array(columns[side], dtype=float)
        for side in ("handle_left", "handle_right")
    }
    x, y = np.array(columns["time"], dtype=float), np.array(columns["value"], dtype=float)
    try:
        return fcurves.FCurve(
            x,
            y,
            interpolation=columns["interpolation"],
            easing=columns["easing"],
            handle_left=_partial_handles(columns["handle_left"], handles["handle_left"], x, y, "handle_left"),
            handle_right=_partial_handles(columns["handle_right"], handles["handle_right"], x, y, "handle_right"),
            handle_left_type=_evaluated_types(columns["handle_left_type"], columns["handle_left"], x, side=-1),
            handle_right_type=_evaluated_types(columns["handle_right_type"], columns["handle_right"], x, side=1),
            back=_parameter(columns["back"], "back"),
            amplitude=_parameter(columns["amplitude"], "amplitude"),
            period=_parameter(columns["period"], "period"),
            extrapolation=extrapolation,
            cycles=cycles,
            auto_smoothing=auto_smoothing,
            key_snap=fcurves.KEY_SNAP / fps,
            handle_gap=fcurves.HANDLE_GAP / fps,
        )
    except ValueError as error:
        v.fail(path, str(error))


def _evaluated_types(types: list[str], handles: list, x: np.ndarray, *, side: int) -> list[str]:
    """The handle types the model computes with: a given handle on its side of its key is taken as it is, whatever
    its type (Blender evaluates its stored handles and recomputes the computed types only when the curve is edited),
    so a curve read from Blender keeps Blender's own float32 handles; a missing one is computed for its type, as is
    a computed type's handle on the wrong side (never read by Blender: a key added in bulk and not yet recalculated,
    next to a LINEAR or CONSTANT segment). A free or aligned handle on the wrong side stays, and is refused."""
    if None not in handles:  # every handle given (Keys from Action): in bulk
        kinds = np.array(types, dtype=object)
        usable = (np.array(handles, dtype=float)[:, 0] - x) * side >= 0
        return np.where(usable | np.isin(kinds, ("free", "aligned")), "free", kinds).tolist()
    out = []
    for kind, handle, key_x in zip(types, handles, x, strict=True):
        usable = handle is not None and (handle[0] - key_x) * side >= 0
        out.append("free" if usable or (handle is not None and kind in ("free", "aligned")) else kind)
    return out


def _partial_handles(given: list, full, x: np.ndarray, y: np.ndarray, side: str):
    """Handles for the model: all given, or None (every one computed); where only some are given (the computed
    types may leave theirs out) a missing one is placed a third of the way to the neighbour, flat (the model
    computes it: only computed types may leave it out)."""
    if full is not None:
        return full
    if all(h is None for h in given):
        return None
    gaps = np.diff(x) if len(x) > 1 else np.ones(1)
    reach = np.concatenate([gaps[:1], gaps]) if side == "handle_left" else np.concatenate([gaps, gaps[-1:]])
    offset = -reach / 3.0 if side == "handle_left" else reach / 3.0
    return np.array([h if h is not None else (xi + d, yi) for h, xi, yi, d in zip(given, x, y, offset, strict=True)])


def _parameter(values: list, name: str):
    """A per-key parameter, Blender's Keyframe default where the key does not give it."""
    default = KEY_DEFAULTS[name]
    return np.array([default if x is None else x for x in values], dtype=float)


# --------------------------------------------------------------------------------------------------------------------
# Writing


def channel_dict(
    keys: list[dict], *, extrapolation: str = "constant", auto_smoothing: str = "none", cycles=None
) -> dict:
    """A channel's canonical JSON object from its keys (dicts with :data:`KEY_FIELDS`; handles may be None)."""
    out: dict[str, Any] = {"keys": [_key_dict(key) for key in keys], "extrapolation": extrapolation}
    out["auto_smoothing"] = auto_smoothing
    if cycles is not None:
        out["cycles"] = {name: getattr(cycles, name) for name in CYCLE_FIELDS}
    return out


def _key_dict(key: dict) -> dict:
    out = {name: key[name] for name in ("time", "value", "interpolation", "easing")}
    for side in ("left", "right"):
        if key.get(f"handle_{side}") is not None:
            out[f"handle_{side}"] = [float(x) for x in key[f"handle_{side}"]]
        out[f"handle_{side}_type"] = key[f"handle_{side}_type"]
    for name, users in PARAMETER_USERS.items():
        if key.get(name) is not None and key["interpolation"] in users:
            out[name] = key[name]
    return out


def curves_dict(curves: ArtistCurves) -> dict:
    """The ``curves`` object of a preset (what :func:`read` reads back identically)."""
    out: dict[str, Any] = {"rotation_mode": curves.rotation_mode}
    for prop in PROPERTIES:
        if curves.given(prop):
            out[prop] = [channel.spec for channel in getattr(curves, prop)]
    return out


class ChannelPath(splines.Derivatives):
    """A property's channels as one curve over ``[start, end]`` with the interface of the core's curves
    (``position`` / ``velocity`` / ``acceleration`` / ``evaluate``, ``times``, ``control_points``), so that
    constant speed, follow path, key distances and the guides take the artist's location as they take a spline.

    ``times`` are the channels' key times inside the span (with its ends): the pieces. ``control_points`` are each
    piece's cubic Hermite form from the values and one-sided velocities at its ends — the channels' own cubic where
    a segment is one in time (handles at thirds, linear), a drawing of it elsewhere (weighted handles, easings)."""

    family = "fcurves"
    passes_through_keys = True
    closed = False

    def __init__(self, curves: ArtistCurves, prop: str, *, start: float, end: float):
        self.artist, self.prop = curves, prop
        self.start, self.end = float(start), float(end)
        inside = [t for c in getattr(curves, prop) for t in c.times if self.start < t < self.end]
        self.times = np.unique(np.array([self.start, *inside, self.end]))

    def evaluate(self, t, *, derivative: int = 0) -> np.ndarray:
        return self.artist.values(self.prop, t, derivative=derivative)

    @property
    def control_points(self) -> np.ndarray:
        """``(K, 4, d)``: each piece's Hermite control points (see the class)."""
        a, b = self.times[:-1], self.times[1:]
        h = (b - a)[:, None]
        inset = 1e-9 * h[:, 0]
        p0, p3 = self.position(a), self.position(b)
        v0, v1 = self.velocity(a + inset), self.velocity(b - inset)
        return np.stack([p0, p0 + h * v0 / 3.0, p3 - h * v1 / 3.0, p3], axis=1)

    def continuity(self) -> list:
        """One ``splines.Junction`` per inner piece time: the one-sided limits of position and velocity there."""
        inner = self.times[1:-1]
        if not len(inner):
            return []
        eps = 1e-9 * max(self.end - self.start, 1e-9)
        before, after = inner - eps, inner + eps
        p_left, p_right = self.position(before), self.position(after)
        v_left, v_right = self.velocity(before), self.velocity(after)
        return [splines.junction(float(t), p_left[k], p_right[k], v_left[k], v_right[k]) for k, t in enumerate(inner)]
