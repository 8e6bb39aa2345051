"""The library of parametric generators: each turns a few typed, documented parameters into a preset (keys and all).

    from canned_animations.core import library
    library.GENERATORS["bounce"].preset({"height": 3, "restitution": 0.6})   # the preset dict (format v2)
    library.get("bounce").animation({"height": 3})                          # a validated core.animation.Animation

A preset file may name a generator instead of giving keys; the loader (``core.animation.from_dict``) expands it with
:func:`expand`::

    {"format": "canned-animation", "version": 2, "name": "tall_bounce",
     "generator": "bounce", "params": {"height": 3, "restitution": 0.6}}

Every generator is deterministic (the random ones take a ``seed``: the same seed gives the same keys bit for bit),
gives per-key velocities where physics knows them and, where it loops, a seam that repeats the first key with the
same velocity. Families (one module each): :mod:`.ballistic` (bounce, jump), :mod:`.impulse` (punch_*, shake_*),
:mod:`.cycles` (spin, hover, pulse, orbit), :mod:`.swing` (wobble, pendulum), :mod:`.paths` (figure_eight, crawl,
tumble). ``docs/library.md`` is the gallery; its parameter tables are made from this registry.

The shipped presets (``presets/*.json``) come from here too: :data:`SHIPPED` names, for each file, the generator
that makes it at its defaults or the fixed preset of :mod:`.fixed` (:func:`shipped_preset`, :func:`preset_text`).
"""

from __future__ import annotations

import functools
from typing import Any

from .. import animation
from . import ballistic, cycles, impulse, paths, swing
from .base import Generator, Param, ParamError
from .shipped import SHIPPED, preset_text, shipped_preset

__all__ = [
    "GENERATORS",
    "SHIPPED",
    "Generator",
    "Param",
    "ParamError",
    "expand",
    "get",
    "preset_text",
    "shipped_preset",
]

#: Every generator by name; the order is the gallery's.
GENERATORS: dict[str, Generator] = {
    g.name: g
    for g in (
        ballistic.BOUNCE,
        ballistic.JUMP,
        *impulse.PUNCHES,
        *impulse.SHAKES,
        cycles.SPIN,
        cycles.HOVER,
        cycles.PULSE,
        swing.WOBBLE,
        swing.PENDULUM,
        cycles.ORBIT,
        paths.FIGURE_EIGHT,
        paths.CRAWL,
        paths.TUMBLE,
    )
}

#: The fields a preset that names a generator may have (it gives no keys: the generator makes them).
GENERATOR_FIELDS = ("format", "version", "name", "description", "generator", "params")


def get(name: str) -> Generator:
    """The generator ``name``; ValueError listing the valid names."""
    try:
        return GENERATORS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown generator {name!r} (valid: {', '.join(GENERATORS)})") from None


def expand(data: dict, *, source: str, versioned: bool = True) -> dict:
    """The full preset dict of a preset that names a generator: its ``params`` checked and merged with the
    defaults, its ``name`` (else the generator's) and ``description`` (else the generator's) kept. Raises
    ``core.animation.PresetError`` (``SOURCE: params.NAME: reason``) for anything else. ``versioned=False``: the
    loader's (:meth:`Generator.preset`)."""
    v = animation.Validator(source)
    top = v.mapping(data, "")
    for field in top:
        if field not in GENERATOR_FIELDS:
            v.fail(
                field,
                f"a preset that names a generator takes only {', '.join(GENERATOR_FIELDS)} (the generator makes "
                "the rest)",
            )
    for field in ("format", "version", "generator"):  # every field is known now: only the required ones to check
        if field not in top:
            v.fail(field, "required field is missing")
    if top["format"] != animation.FORMAT:
        v.fail("format", f"must be {animation.FORMAT!r}, got {top['format']!r}")
    version = top["version"]
    if isinstance(version, bool) or version != 2:
        v.fail("version", f"a preset that names a generator needs format version 2, got {version!r}")
    name = v.string(top["generator"], "generator")
    if name not in GENERATORS:
        v.fail("generator", f"unknown generator {name!r} (valid: {', '.join(GENERATORS)})")
    params = v.mapping(top.get("params", {}), "params")
    for key, value in params.items():
        if isinstance(value, animation.HugeInt):
            v.fail(f"params.{key}", f"an integer of {len(value.lstrip('-'))} digits is far too large")
    preset_name = v.string(top["name"], "name") if "name" in top else None
    result: dict[str, Any] = GENERATORS[name].preset(params, name=preset_name, source=source, versioned=versioned)
    if "description" in top:
        result["description"] = v.string(top["description"], "description")
    return result


animation.set_generator_expander(functools.partial(expand, versioned=False))  # from_dict parses it at once
