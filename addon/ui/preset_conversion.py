"""The panel and the preset format, both ways, and which of the panel's fields apply where. ``settings`` is
``scene.canim`` (``properties.CANIM_PG_settings``) throughout, a ``key`` one of its keys (this module does not
import the property groups, which call it).

:func:`settings_to_dict` writes the panel as a preset with the core's one writer (``core.animation.preset_dict``);
:func:`apply_animation` puts a loaded preset into the panel; a preset loaded and saved again gives the same JSON.

Which fields apply is the loader's to say (``core.animation.problems``), never restated here: a field is asked
about as if it were given, and the loader's refusal, in its own words, disables it (*refused*: drawn disabled and
not written, as a family option the family does not read is not) when the rule is one of :data:`KEPT_UNWRITTEN`;
any other refusal is an error said under the field while it is edited (:func:`key_problems`, :func:`curve_problems`).
What the panel adds are notes on fields the loader accepts and the curve does not use (*no effect*: drawn inactive,
written as given, e.g. the seam key's tangent in a loop).
"""

from __future__ import annotations

import copy
import functools
import json
import os
import re
from typing import NamedTuple

import numpy as np

from ..core import animation as core_animation
from ..core import channels as core_channels
from ..core import easing as easings
from ..core import motion as core_motion
from ..core import path_frames, splines
from ..core.animation import PresetError
from .items import EASING_PARAMETERS, OPTION_NAMES, TCB_NAMES
from .values import animation_fps, euler_degrees, float_value, float_values, quiet


def key_words(message: str) -> str:
    """A validator message in the panel's words: its JSON paths count keys from 0, the key list from 1."""
    return re.sub(r"keys\[(\d+)\]", lambda m: f"key {int(m.group(1)) + 1}", message)


def panel_error(exc: PresetError) -> str:
    """What the panel says about keys the validator refuses, for the bake and the guides alike:
    ``"key 3.time: times must strictly increase ..."`` (keys counted from 1, as the list shows them)."""
    return key_words(f"{exc.path}: {exc.reason}")


class Reason(NamedTuple):
    """Why a field does not apply where it is: ``refused`` (the loader refuses it there: drawn disabled, not written;
    the text is the loader's own) or not (it has no effect there: drawn inactive, written as given)."""

    text: str
    refused: bool


#: Rules whose refused field the panel keeps (for when the family, the segment or the loop changes back) and leaves
#: out of the preset, drawn disabled with the loader's reason. A refusal by any other rule is an error the panel
#: reports under the field while it is edited (the bake refuses it too).
KEPT_UNWRITTEN = frozenset(
    {
        "last_key_segment",
        "tcb_needs_kochanek_bartels",
        "natural_tangents",
        "monotone_tangents",
        "velocity_replaces_tangent",
        "open_end",
        "repeat_needs_loop",
        "path_frame_needs_follow_path",
    }
)
#: Rules whose refusal of a field the key does not give is said as *no effect* (inactive): set there, the bake
#: would refuse it. Other rules' refusals are said only once the field is given (:func:`key_problems`).
SAID_UNGIVEN = frozenset({"straight_segment_chord"})
#: The fields :func:`key_field_reasons` speaks of (``velocity`` is the toggle and both-sides vector; ``tcb`` all three).
KEY_FIELDS = ("interpolation", "easing", "tangent", "velocity", "in_velocity", "out_velocity", "scale_velocity", "tcb")
#: What each field is asked about the loader with: the value set on the key (the others of its kind taken away).
_PROBES = {
    "interpolation": {"interpolation": "linear"},
    "tangent": {"tangent": "clamped"},
    "velocity": {"velocity": [0.0, 0.0, 0.0]},
    "in_velocity": {"in_velocity": [0.0, 0.0, 0.0]},
    "out_velocity": {"out_velocity": [0.0, 0.0, 0.0]},
    "tcb": {"tension": 0.0},
}
_PROBE_REPLACES = {
    "velocity": core_animation.VELOCITY_FIELDS,
    "in_velocity": ("velocity",),
    "out_velocity": ("velocity",),
}


def panel_field(json_field: str) -> str:
    """The panel's name of a key's JSON field (its three TCB fields are one group, ``tcb``)."""
    return "tcb" if json_field in TCB_NAMES else json_field


@functools.lru_cache(maxsize=64)
def _rule_refusals(text: str) -> tuple[PresetError, ...]:
    """The loader's refusals by a rule between fields of the preset JSON ``text`` (cached: the panel asks on each
    redraw, and the text changes only with an edit)."""
    return tuple(e for e in core_animation.problems(json.loads(text), source="panel") if e.rule)


def rule_refusals(data: dict) -> dict[str, list[PresetError]]:
    """``{JSON path: [PresetError, ...]}`` of :func:`_rule_refusals` for a preset dict (a field may break two rules)."""
    found: dict[str, list[PresetError]] = {}
    for error in _rule_refusals(json.dumps(data, sort_keys=True)):
        found.setdefault(error.path, []).append(error)
    return found


def kept_refusal(errors) -> PresetError | None:
    """The first of ``errors`` by a :data:`KEPT_UNWRITTEN` rule (the field is then left out), else None."""
    return next((e for e in errors or () if e.rule in KEPT_UNWRITTEN), None)


def given_preset(settings) -> dict:
    """Every field the panel holds, none left out: what the loader's rules are asked about."""
    return settings_to_dict(settings, version=core_animation.VERSION, every_given=True)


def _left_out(settings) -> dict[int, set[str]]:
    """Per key index, the JSON fields the preset leaves out: those refused by a :data:`KEPT_UNWRITTEN` rule (a TCB
    refusal leaves all three out)."""
    left: dict[int, set[str]] = {}
    if not any(_gives_controls(key) for key in settings.keys):  # no per-key field a kept rule could refuse: no read
        return left
    for path, errors in rule_refusals(given_preset(settings)).items():
        match, error = re.fullmatch(r"keys\[(\d+)\]\.(\w+)", path), kept_refusal(errors)
        if match and error is not None:
            left.setdefault(int(match[1]), set()).update(_refused_together(match[2], error.rule))
    return left


def _gives_controls(key) -> bool:
    """The key gives a per-key field of version 2 that shapes its curve (a segment kind, tangent, velocity, TCB)."""
    tcb = any(getattr(key, f"{name}_given") for name in TCB_NAMES)
    return key.interpolation_given or key.tangent_given or key.use_velocity or tcb


def _refused_together(json_field: str, rule: str) -> tuple[str, ...]:
    """The fields a refusal at ``json_field`` leaves out: TCB's three together; a family that takes no velocity,
    both sides."""
    if json_field in TCB_NAMES:
        return TCB_NAMES
    if rule == "natural_tangents" and json_field in core_animation.VELOCITY_FIELDS:
        return core_animation.VELOCITY_FIELDS
    return (json_field,)


def _probe(base: dict, index: int, field: str) -> PresetError | None:
    """The loader's refusal of ``field`` if key ``index`` gave it (one by a :data:`KEPT_UNWRITTEN` rule first), else
    None."""
    data = copy.deepcopy(base)
    key = data["keys"][index]
    for name in _PROBE_REPLACES.get(field, ()):
        key.pop(name, None)
    key.update(_PROBES[field])
    json_field = next(iter(_PROBES[field]))
    errors = rule_refusals(data).get(f"keys[{index}].{json_field}") or []
    return kept_refusal(errors) or next((e for e in errors if e.rule in SAID_UNGIVEN), None)


def key_field_reasons(settings, index: int, *, keys=None) -> dict[str, Reason]:
    """For key ``index``: the :data:`KEY_FIELDS` that do not apply there, each with its :class:`Reason`. The refused
    ones are the loader's: each field is asked about as if the key gave it (the loader's own text); the others say
    where the curve does not use a field (so nothing is ignored silently). ``keys``: ``list(settings.keys)``."""
    keys = list(settings.keys) if keys is None else keys
    base = given_preset(settings)
    reasons: dict[str, Reason] = {}
    for field in _PROBES:
        error = _probe(base, index, field)
        if error is not None:  # by a kept rule: disabled, left out; by another: inactive (given, the bake refuses it)
            reasons[field] = Reason(key_words(error.reason), error.rule in KEPT_UNWRITTEN)
    for field, text in _no_effect_notes(settings, keys, index).items():
        reasons.setdefault(field, Reason(text, False))
    return reasons


def _no_effect_notes(settings, keys: list, index: int) -> dict[str, str]:
    """The fields the loader accepts at key ``index`` and the curve does not use, with why (not a loader rule)."""
    n, key = len(keys), keys[index]
    loop, last = settings.loop == "cycle", index == n - 1  # only a cycle closes the path
    notes: dict[str, str] = {}
    if last:
        notes["easing"] = "the last key starts no segment"
    elif key.interpolation == "step":
        notes["easing"] = "a step holds the pose until the next key: no easing"
    shaping = ("tangent", "velocity", "in_velocity", "out_velocity", "scale_velocity", "tcb")
    if loop and last:
        for name in shaping:
            notes.setdefault(
                name, "in a loop the last key is the seam: key 1's tangent, velocities and TCB apply there"
            )
        return notes
    before = keys[index - 1].interpolation if index > 0 else (keys[n - 2].interpolation if loop and n > 1 else None)
    after = key.interpolation if not last else None
    if "curve" not in (before, after) and (before or after):
        for name in shaping:
            notes.setdefault(name, "the segments at this key are straight (linear / step): they take their chords")
    if key.use_velocity:
        notes.setdefault("tcb", "the velocity replaces the TCB tangent here")
    elif key.tangent != "auto":
        notes.setdefault("tcb", f"the {key.tangent} tangent replaces TCB here")
    return notes


def easing_json(holder, kind: str) -> str | dict:
    """An easing's preset JSON from ``holder``'s ``easing_*`` parameter fields: its name while every parameter of its
    family has the default (as :meth:`core.easing.Easing.to_json` writes it), else ``{"kind": ..., parameters}``."""
    family = easings.Easing(kind).family
    params = {name: float_value(getattr(holder, f"easing_{name}")) for name in easings.PARAMETERS.get(family, {})}
    if all(value == EASING_PARAMETERS[name][0] for name, value in params.items()):
        return kind
    return {"kind": kind, **params}


def easing_parameters(kind: str) -> tuple[str, ...]:
    """The parameter names of an easing kind (back: overshoot; elastic: amplitude, period; else none)."""
    if kind not in easings.KINDS:
        return ()
    return tuple(easings.PARAMETERS.get(easings.Easing(kind).family, ()))


def _set_easing(holder, easing: easings.Easing | None, *, default: str) -> None:
    holder.easing = default if easing is None else easing.kind
    params = {} if easing is None else easing.params
    for name, (value, _lo, _hi) in EASING_PARAMETERS.items():
        setattr(holder, f"easing_{name}", params.get(name, value))


def key_controls_to_dict(settings, index: int, *, keys=None, left_out: frozenset | set = frozenset()) -> dict:
    """The version-2 fields of key ``index`` as the preset writes them, but the JSON fields ``left_out`` (those the
    loader refuses by a :data:`KEPT_UNWRITTEN` rule, as the options a family does not read are left out)."""
    keys = list(settings.keys) if keys is None else keys
    key = keys[index]
    entry: dict = {}
    if key.interpolation_given and "interpolation" not in left_out:
        entry["interpolation"] = key.interpolation
    if key.use_velocity:
        if not key.velocity_broken and "velocity" not in left_out:
            entry["velocity"] = float_values(key.velocity)
        elif key.velocity_broken:
            for side in ("in", "out"):
                if getattr(key, f"use_{side}_velocity") and f"{side}_velocity" not in left_out:
                    entry[f"{side}_velocity"] = float_values(getattr(key, f"{side}_velocity"))
    has_velocity = any(name in entry for name in core_animation.VELOCITY_FIELDS)
    # An explicit "auto" is every family's own tangent (the loader takes it with natural and monotone too).
    if key.tangent_given and ("tangent" not in left_out or (key.tangent == "auto" and not has_velocity)):
        entry["tangent"] = key.tangent
    if key.use_scale_velocity:
        entry["scale_velocity"] = float_values(key.scale_velocity)
    entry.update(
        {n: float_value(getattr(key, n)) for n in TCB_NAMES if getattr(key, f"{n}_given") and n not in left_out}
    )
    return entry


def unused_key_fields(settings) -> list[tuple[str, list[int]]]:
    """``[(reason, [key numbers from 1]), ...]``: keys whose given tangent, velocity or TCB the loader refuses by a
    :data:`KEPT_UNWRITTEN` rule (so the bake and a saved preset leave them out; the panel keeps them for when the
    family changes back)."""
    found: dict[str, list[int]] = {}
    for path, errors in rule_refusals(given_preset(settings)).items():
        match, error = re.fullmatch(r"keys\[(\d+)\]\.(\w+)", path), kept_refusal(errors)
        shaping = match is not None and panel_field(match[2]) in ("tangent", "velocity", "in_velocity", "tcb")
        if shaping and error is not None and error.rule != "open_end":
            numbers = found.setdefault(key_words(error.reason), [])
            numbers.append(int(match[1]) + 1)
    return [(reason, sorted(set(numbers))) for reason, numbers in found.items()]


def key_problems(settings, index: int) -> list[str]:
    """What the loader will refuse about key ``index`` of the preset the panel writes, in the words the bake reports
    (:func:`panel_error`), so the key's box says it while the key is edited."""
    prefix = f"keys[{index}]."
    refusals = rule_refusals(settings_to_dict(settings, version=core_animation.VERSION))
    return [panel_error(e) for path, errors in refusals.items() if path.startswith(prefix) for e in errors]


#: The animation-wide fields :func:`curve_field_reasons` speaks of: the repeat and Follow Path's options.
CURVE_FIELDS = ("repeat", *core_animation.PATH_FRAME_FIELDS)
NO_BANK = "no bank: nothing to cap"
NO_OFFSETS = "no key turns the avatar in the path's frame: no offsets to interpolate"
#: Under Up when the frame is Minimal: the up vector is not ignored there, it sets the start.
MINIMAL_UP_NOTE = (
    "Minimal frame: the up vector sets only the start (the first frame's up is the nearest to it); from there "
    "the frame turns as little as the path allows"
)
#: What each loop mode asks of the keys, said under the Loop field.
LOOP_NOTES = {
    "cycle": "The last key must repeat the first",
    "ping_pong": "The first and the last key on whole frames; each there-and-back is one repeat",
    "offset": "The first and the last key on whole frames; each cycle goes on from where the last one ended",
}
#: How the animation-wide fields are asked about: (JSON path, the data with the field given).
_CURVE_PROBES = {
    "repeat": ("repeat", lambda data: data.update(repeat=2)),
    "path_frame": ("rotation.bank", lambda data: data["rotation"].update(bank=0.0)),
}


def _turns(key) -> bool:
    """The key gives an orientation other than the identity (an offset in the path's frame under Follow Path)."""
    if key.rotation_input == "HOLD":
        return False
    return abs(abs(float(key.quaternion[0])) - 1.0) > 1e-7 or any(abs(float(c)) > 1e-7 for c in key.quaternion[1:])


def _curve_refusal(base: dict, probe: str) -> str | None:
    path, give = _CURVE_PROBES[probe]
    data = copy.deepcopy(base)
    give(data)
    error = kept_refusal(rule_refusals(data).get(path))
    return None if error is None else error.reason


def curve_field_reasons(settings) -> dict[str, Reason]:
    """The :data:`CURVE_FIELDS` that do not apply, each with its :class:`Reason` (as :func:`key_field_reasons` does
    for a key's): refused, in the loader's words, the repeat without a loop and the path-frame options without
    Follow Path; of no effect (drawn inactive, written as given) the bank's cap without a bank and the offsets'
    interpolation when no key turns the avatar."""
    base = given_preset(settings)
    reasons: dict[str, Reason] = {}
    repeat = _curve_refusal(base, "repeat")
    if repeat is not None:
        reasons["repeat"] = Reason(repeat, True)
    path_frame = _curve_refusal(base, "path_frame")
    if path_frame is not None:
        return reasons | {name: Reason(path_frame, True) for name in core_animation.PATH_FRAME_FIELDS}
    if float_value(settings.bank) == 0.0:
        reasons["max_bank"] = Reason(NO_BANK, False)
    if not any(_turns(key) for key in settings.keys):
        reasons["offset_interpolation"] = Reason(NO_OFFSETS, False)
    return reasons


def curve_problems(settings) -> list[str]:
    """What the loader will refuse of the Curves panel's fields together (Follow Path with Ping-pong), in the words
    the bake reports (:func:`panel_error`), so the panel says it while they are chosen."""
    refusals = rule_refusals(settings_to_dict(settings, version=core_animation.VERSION))
    return [panel_error(e) for path, errors in refusals.items() if not path.startswith("keys[") for e in errors]


def path_frame_to_dict(settings) -> dict:
    """Follow Path's options as the preset's ``rotation`` writes them (every one, as ``core.animation.to_dict``
    does); nothing under another rotation mode (the loader refuses them there)."""
    if settings.rotation_mode != "follow_path":
        return {}
    return core_animation.path_frame_dict(
        settings.forward_axis,
        up=float_values(settings.up),
        frame=settings.frame,
        bank=float_value(settings.bank),
        max_bank=float_value(settings.max_bank),
        offset_interpolation=settings.offset_interpolation,
    )


def settings_to_dict(
    settings, *, name: str | None = None, version: int | None = None, every_given: bool = False
) -> dict:
    """The preset JSON object described by the panel (not validated: :func:`animation_from_settings` does that);
    ``version``: as :func:`core.animation.preset_dict` (default: chosen by the fields used). The fields the loader
    refuses by a :data:`KEPT_UNWRITTEN` rule are left out, unless ``every_given`` (what those rules are asked about)."""
    interpolating, approximating = settings.interpolating, settings.approximating
    applicable = set(splines.FAMILY_OPTIONS.get(interpolating, ())) | set(splines.FAMILY_OPTIONS.get(approximating, ()))
    options = {
        option: float_value(getattr(settings, option))
        for option in OPTION_NAMES
        if option in applicable and getattr(settings, f"{option}_given")
    }
    items = list(settings.keys)
    left_out = {} if every_given else _left_out(settings)
    keys = [
        core_animation.key_dict(
            float_value(key.time),
            float_values(key.location),
            euler=float_values(key.euler) if key.rotation_input == "EULER" else None,
            order=key.euler_order,
            quaternion=float_values(key.quaternion) if key.rotation_input == "QUATERNION" else None,
            scale=float_values(key.scale) if key.use_scale else None,
            easing=easing_json(key, key.easing) if key.easing != "DEFAULT" else None,
            **key_controls_to_dict(settings, index, keys=items, left_out=left_out.get(index, frozenset())),
        )
        for index, key in enumerate(items)
    ]
    data = core_animation.preset_dict(
        settings.name if name is None else name,
        keys,
        description=settings.description,
        shape=settings.avatar_shape,
        size=float_value(settings.avatar_size),
        fps=animation_fps(settings),
        loop={"none": False, "cycle": True}.get(settings.loop, settings.loop),
        repeat=settings.repeat if settings.loop != "none" else 1,
        interpolating=interpolating,
        approximating=approximating,
        options=options,
        constant_speed=settings.constant_speed,
        rotation=settings.rotation_mode,
        euler_order=settings.euler_order,
        path_frame=path_frame_to_dict(settings) or None,
        easing=easing_json(settings, settings.easing),
        curves=held_curves(settings),
        version=version,
    )
    return data if every_given else _with_handles(settings, data)


# --------------------------------------------------------------------------------------------------------------------
# Weighted handles: a key's free-length handles of the location (``use_handles``: each side's time before / after the
# key and its end relative to the key's location). With any, the preset carries the location as F-curves
# (``curves.location``, format 3): the keys' own curve as Blender's F-curves (core.tangents.blender_curves: every
# key's tangent, velocity and TCB folded into its handles) with FREE handles where a key gives them. Segment kinds
# and easings cannot go with them (:func:`handles_problem`); nor can the artist's curves of the location.

#: The per-key fields the location's F-curves take over from the keys (folded into their handles).
_FOLDED = ("tangent", *core_animation.VELOCITY_FIELDS, *TCB_NAMES)


def _with_handles(settings, data: dict) -> dict:
    """``data`` with the location as F-curves when a key gives weighted handles (unchanged when none does, when the
    artist's curves give the location, or when the keys themselves are refused: the loader then says why)."""
    items = list(settings.keys)
    held = data.get("curves")
    if not any(key.use_handles for key in items) or (held is not None and "location" in held):
        return data
    try:
        animation = core_animation.from_dict(copy.deepcopy(data), source="panel")
        motion = core_motion.compile(animation)
    except (PresetError, ValueError):
        return data
    own = motion.blender_handle_curves()
    location = [copy.deepcopy(channel.spec) for channel in own.location]
    last = len(items) - 1
    for i in range(len(items)):
        key = items[0 if animation.closed and i == last else i]  # a loop's seam has the first key's handles
        if not key.use_handles:
            continue
        t, p = float(motion.key_times[i]), motion.key_locations[i]
        left, right = float_value(key.handle_left_time), float_value(key.handle_right_time)
        for j, channel in enumerate(location):
            entry = channel["keys"][i]
            entry["handle_left_type"] = entry["handle_right_type"] = "free"
            entry["handle_left"] = [t - left, float(p[j]) + float_value(key.handle_left[j])]
            entry["handle_right"] = [t + right, float(p[j]) + float_value(key.handle_right[j])]
    out = copy.deepcopy(data)
    for entry in out["keys"]:
        for name in _FOLDED:
            entry.pop(name, None)
    out["curves"] = {**(held or {"rotation_mode": settings.euler_order}), "location": location}
    out["version"] = core_animation.VERSION
    return out


def handle_points(settings) -> dict:
    """``{(key index, "left" | "right"): location}``: where the keys' weighted handles end (their markers in the
    viewport, :func:`blender.guides.show_guides`' ``weighted``)."""
    return {
        (i, side): [
            a + b for a, b in zip(float_values(key.location), float_values(getattr(key, f"handle_{side}")), strict=True)
        ]
        for i, key in enumerate(settings.keys)
        if key.use_handles
        for side in ("left", "right")
    }


def handles_problem(settings) -> PresetError | None:
    """Why the keys' weighted handles cannot be baked (None: they can, or no key gives any), at the field to change."""
    numbers = [i + 1 for i, key in enumerate(settings.keys) if key.use_handles]
    if not numbers:
        return None
    which = f"key {numbers[0]}" if len(numbers) == 1 else "keys " + ", ".join(map(str, numbers))
    held = held_curves(settings)
    if held is not None and "location" in held:
        return PresetError(
            "panel", f"keys[{numbers[0] - 1}].handles", "the artist's curves give the location: Drop Curves first"
        )
    reason = f"the weighted handles of {which} make the location Blender's F-curves, which take no"
    for i, key in enumerate(settings.keys):
        if key.interpolation_given and key.interpolation != "curve":
            return PresetError("panel", f"keys[{i}].interpolation", f"{reason} linear or step segments")
        if key.easing != "DEFAULT":
            return PresetError("panel", f"keys[{i}].easing", f"{reason} per-key easing")
    if settings.easing != "linear":
        return PresetError("panel", "timing.easing", f"{reason} easing")
    if settings.constant_speed:
        return PresetError("panel", "position.constant_speed", f"{reason} constant-speed re-timing")
    return None


def current_handles(settings, index: int) -> None:
    """Key ``index``'s weighted handles set to the handles its curve has now (the curve through the keys: its
    Bezier pieces or its F-curves), so that ticking Weighted Handles changes nothing until they are edited."""
    key = settings.keys[index]
    key.use_handles = False
    try:
        motion = core_motion.compile(animation_from_settings(settings))
    except (PresetError, ValueError):
        motion = None
    finally:
        key.use_handles = True
    times = [float_value(k.time) for k in settings.keys]
    gaps = np.diff(times) if len(times) > 1 else np.ones(1)
    before = float(gaps[index - 1] if index > 0 else gaps[0]) / 3.0
    after = float(gaps[index] if index < len(gaps) else gaps[-1]) / 3.0
    left, right = np.zeros(3), np.zeros(3)
    curve = None if motion is None else motion.curves["interpolating"]
    if isinstance(curve, core_channels.ChannelPath):
        for j, channel in enumerate(getattr(curve.artist, curve.prop)):
            model = channel.fcurve
            k = int(np.argmin(np.abs(model.x - times[index])))
            y = model.y[k]
            (lx, ly), (rx, ry) = model.handle_left[k], model.handle_right[k]
            if j == 0:
                before, after = max(model.x[k] - lx, 1e-4), max(rx - model.x[k], 1e-4)
            left[j] = (ly - y) * before / max(model.x[k] - lx, 1e-12)
            right[j] = (ry - y) * after / max(rx - model.x[k], 1e-12)
    elif curve is not None:
        velocity_in = curve.velocity([times[index] - 1e-9 if index > 0 else times[index]])[0]
        velocity_out = curve.velocity([times[index] + 1e-9 if index < len(gaps) else times[index]])[0]
        left, right = -velocity_in * before, velocity_out * after
    key.handle_left_time, key.handle_right_time = before, after
    key.handle_left, key.handle_right = left.tolist(), right.tolist()


# --------------------------------------------------------------------------------------------------------------------
# The artist's own curves (format 3): held in the panel as JSON (``settings.artist_curves``) with the key poses they
# were taken with (``settings.artist_keys``). The curves are the interpolating motion; the keys' poses were read from
# them (Keys from Action) or came with them (a preset file). An edit of a key's time or pose (in the list, by its
# marker, adding, removing or moving a key) leaves the curves and the keys disagreeing: the panel then refuses to bake
# with the curves (:func:`curves_mismatch`, said in the panel) until the edit is undone or the curves are dropped
# (``canim.curves_drop``: the keys' own curves interpolate again). Per-key shaping fields (segment, tangent,
# velocities, TCB, easing) next to the curves are the loader's to refuse (``curves_own_interpolation``).


def held_curves(settings) -> dict | None:
    """The artist's curves the panel holds (the preset's ``curves`` object), or None."""
    return json.loads(settings.artist_curves) if settings.artist_curves else None


def key_poses(settings) -> list[list]:
    """Each key's time and pose as the panel holds it: what the artist's curves were taken with."""
    return [
        [
            float_value(key.time),
            float_values(key.location),
            key.rotation_input == "HOLD",
            float_values(key.quaternion),
            key.use_scale,
            float_values(key.scale) if key.use_scale else None,
        ]
        for key in settings.keys
    ]


_POSE_PARTS = ("time", "location", "orientation", "orientation", "scale", "scale")


def curves_mismatch(settings) -> str | None:
    """Why the held curves no longer go with the keys (a key's time or pose edited, a key added or removed since
    they were taken), in the panel's words; None when they do (or there are none)."""
    if not settings.artist_curves:
        return None
    taken, now = json.loads(settings.artist_keys or "[]"), key_poses(settings)
    fix = "undo the edit, or Drop Curves to interpolate the keys with the panel's curves"
    if len(taken) != len(now):
        return f"the artist's curves were taken with {len(taken)} keys, the list has {len(now)}: {fix}"
    for number, (was, key) in enumerate(zip(taken, now, strict=True), start=1):
        for part, a, b in zip(_POSE_PARTS, was, key, strict=True):
            if a != b:
                return f"key {number}'s {part} was edited after the artist's curves were taken: {fix}"
    return None


def curves_summary(settings) -> str:
    """What the held curves animate: ``"9 channels: location, rotation (XYZ), scale"``."""
    curves = held_curves(settings) or {}
    props = [p for p in ("location", "rotation", "scale") if p in curves]
    count = sum(len(curves[p]) for p in props)
    shown = [f"rotation ({curves['rotation_mode']})" if p == "rotation" else p for p in props]
    return f"{count} channel{'s' if count != 1 else ''}: {', '.join(shown)}"


def hold_curves(settings, curves: dict | None, source: str = "") -> None:
    """Hold ``curves`` (a preset's ``curves`` object, or None to drop them) with the keys' poses as they are now."""
    settings.artist_curves = "" if curves is None else json.dumps(curves, sort_keys=True)
    settings.artist_source = "" if curves is None else source
    settings.artist_keys = "" if curves is None else json.dumps(key_poses(settings))


def curves_source(animation: core_animation.Animation) -> str:
    """Where an animation's curves came from, shortly: ``"Hopper (action HopperAction)"`` or a preset's file name."""
    source = str(animation.source)
    return os.path.basename(source) if source.endswith(".json") else source


def animation_from_settings(settings, *, name: str | None = None) -> core_animation.Animation:
    """Validate the panel through the preset loader; raises :class:`~core.animation.PresetError` naming the field."""
    mismatch = curves_mismatch(settings)
    if mismatch is not None:
        raise PresetError("panel", "curves", mismatch)
    problem = handles_problem(settings)
    if problem is not None:
        raise problem
    data = settings_to_dict(settings, name=name, version=core_animation.VERSION)  # validated at once: no file
    return core_animation.from_dict(data, source="panel")


def apply_header(settings, animation: core_animation.Animation) -> None:
    """Put ``animation``'s name, description, avatar and fps into the panel (inside the caller's ``quiet()``)."""
    settings.name = animation.name
    settings.description = animation.description
    settings.avatar_shape = animation.avatar_shape
    settings.avatar_size = animation.avatar_size
    settings.fps = animation.fps


def apply_animation(settings, animation: core_animation.Animation) -> None:
    """Put ``animation`` (keys and settings) into the panel, keeping per key how its rotation and scale were given."""
    with quiet():
        apply_header(settings, animation)
        settings.loop = animation.loop_mode
        settings.repeat = animation.repeat
        settings.interpolating = animation.interpolating
        settings.approximating = animation.approximating
        for option in OPTION_NAMES:
            setattr(settings, option, animation.options.get(option, 0.0))
            setattr(settings, f"{option}_given", option in animation.options)
        settings.constant_speed = animation.constant_speed
        settings.rotation_mode = animation.rotation_mode
        settings.euler_order = animation.euler_order
        frame = animation.path_frame or path_frames.PathFrame()  # the defaults, for a switch to Follow Path
        for name in core_animation.PATH_FRAME_FIELDS:
            setattr(settings, name, getattr(frame, name))
        _set_easing(settings, animation.easing, default="linear")
        settings.keys.clear()
        for key in animation.keys:
            item = settings.keys.add()
            item.time = key.time
            item.location = key.location
            item.quaternion = key.rotation
            item.euler_order = key.euler_order or animation.euler_order
            # A held orientation holds the previous key's Euler angles too (the loader keeps them): still a hold.
            if not key.rotation_given:
                item.rotation_input = "HOLD"
            else:
                item.rotation_input = "EULER" if key.euler is not None else "QUATERNION"
            if key.euler is not None:
                item.euler = key.euler
            else:
                item.euler = euler_degrees(key.rotation, item.euler_order)
            item.use_scale = key.scale_given
            item.scale = key.scale
            _set_easing(item, key.easing, default="DEFAULT")
            _apply_controls(item, key)
        settings.key_index = 0
        curves = None if animation.curves is None else core_channels.curves_dict(animation.curves)
        hold_curves(settings, curves, curves_source(animation))


def _apply_controls(item, key: core_animation.Key) -> None:
    """A key's version-2 fields into its panel item (inside ``quiet()``: each ``_given`` flag set explicitly)."""
    item.interpolation = key.interpolation or "curve"
    item.interpolation_given = key.interpolation is not None
    item.tangent = key.tangent or "auto"
    item.tangent_given = key.tangent is not None
    item.use_velocity = key.in_velocity is not None or key.out_velocity is not None
    item.velocity_broken = key.velocity_broken
    if not key.velocity_broken and key.in_velocity is not None:
        item.velocity = key.in_velocity
    for side in ("in", "out"):
        value = getattr(key, f"{side}_velocity")
        setattr(item, f"use_{side}_velocity", key.velocity_broken and value is not None)
        setattr(item, f"{side}_velocity", value if value is not None else (0.0, 0.0, 0.0))
    item.use_scale_velocity = key.scale_velocity is not None
    item.scale_velocity = key.scale_velocity if key.scale_velocity is not None else (0.0, 0.0, 0.0)
    for name, value in zip(TCB_NAMES, key.tcb, strict=True):
        setattr(item, name, 0.0 if value is None else value)
        setattr(item, f"{name}_given", value is not None)
