"""The two records of the generator library: a typed, documented :class:`Param` and a :class:`Generator` (its
parameters and the function that builds the preset dict from them).

Bad values are refused with the house message, the JSON path first: ``params.restitution: must be in (0, 1), got
1.5`` (a :class:`ParamError`, a ValueError that keeps path and reason apart; :meth:`Generator.preset` turns it into
a ``core.animation.PresetError`` naming the file). The library builds on ``core.animation``, never the other way
round: the loader expands a preset that names a generator through the hook the library installs there.
"""

from __future__ import annotations

import contextvars
import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from .. import animation

KINDS = (float, int, bool)
NAME = re.compile(r"[a-z][a-z0-9_]*")
KIND_NAMES = {float: "a number", int: "a whole number", bool: "true or false"}


class ParamError(ValueError):
    """A refused parameter value: ``str(e)`` is ``"PATH: reason"``."""

    def __init__(self, path: str, reason: str):
        self.path = path
        self.reason = reason
        super().__init__(f"{path}: {reason}")


def _shown(value: Any) -> str:
    """A value as a message shows it: numbers in %g, anything else by its JSON kind."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)  # whole: 2147483647, not 2.14748e+09
    if isinstance(value, float):
        return f"{value:g}"
    kinds = {str: "a string", dict: "an object", list: "a list", type(None): "null"}
    return kinds.get(type(value), type(value).__name__)


@dataclass(frozen=True)
class Param:
    """One parameter of a generator: its type (``float``, ``int`` or ``bool``), default and range (``minimum`` /
    ``maximum``, exclusive where ``open_min`` / ``open_max``), the unit its values are in (``"m"``, ``"s"``,
    ``"m/s"``, ``"m/s²"``, ``"deg"``, ``"Hz"``, ``"1"`` for a plain number, ``""`` for a switch) and what it does."""

    name: str
    kind: type
    default: Any
    minimum: Any
    maximum: Any
    unit: str
    description: str
    open_min: bool = False
    open_max: bool = False

    def __post_init__(self):
        if not NAME.fullmatch(self.name):
            raise ValueError(f"name: {self.name!r} must match [a-z][a-z0-9_]*")
        if self.kind not in KINDS:
            raise ValueError(f"{self.name}: kind must be float, int or bool, got {self.kind!r}")
        if not self.description.strip():
            raise ValueError(f"{self.name}: a parameter needs a description")
        if self.kind is not bool and not self.minimum < self.maximum:
            raise ValueError(f"{self.name}: minimum {self.minimum!r} must be below maximum {self.maximum!r}")
        self.check(self.default, self.name)  # a default out of its own range is a bug of the generator

    def range_text(self) -> str:
        """``(0, 1)``, ``[0.05, 20]``, ``[1, 12]``; ``true or false`` for a switch."""
        if self.kind is bool:
            return "true or false"
        low, high = "(" if self.open_min else "[", ")" if self.open_max else "]"
        return f"{low}{_shown(self.minimum)}, {_shown(self.maximum)}{high}"

    def check(self, value: Any, path: str) -> Any:
        """``value`` as this parameter's kind; raises :class:`ParamError` (``path: reason``) for the wrong type, a
        value that is not finite or one out of range."""
        typed = self._typed(value, path)
        if self.kind is bool:
            return typed
        below = typed <= self.minimum if self.open_min else typed < self.minimum
        above = typed >= self.maximum if self.open_max else typed > self.maximum
        if below or above:
            unit = f" {self.unit}" if self.unit not in ("", "1") else ""
            raise ParamError(path, f"must be in {self.range_text()}{unit}, got {_shown(typed)}")
        return typed

    def _typed(self, value: Any, path: str) -> Any:
        if self.kind is bool:
            if not isinstance(value, bool):
                raise ParamError(path, f"must be true or false, got {_shown(value)}")
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParamError(path, f"must be {KIND_NAMES[self.kind]}, got {_shown(value)}")
        if not math.isfinite(value):
            raise ParamError(path, "must be finite (no NaN or infinity)")
        if self.kind is int:
            if isinstance(value, float) and not value.is_integer():
                raise ParamError(path, f"must be a whole number, got {value:g}")
            return int(value)
        return float(value)


#: True while a preset is built for a caller that parses it at once and keeps no dict (:meth:`Generator.preset`
#: with ``versioned=False``): ``make_preset`` then stamps the latest version instead of working out the lowest one
#: the keys need, which is a whole parse of its own (the loader reads any field under the latest version).
PARSED_AT_ONCE = contextvars.ContextVar("canim_parsed_at_once", default=False)


@dataclass(frozen=True)
class Generator:
    """A parametric preset: ``build(**params)`` returns the preset dict (format version 1 or 2, keys and all) for
    every value of every parameter in its range. Its ``name`` is the default preset name."""

    name: str
    description: str
    params: tuple[Param, ...]
    build: Callable[..., dict]

    def __post_init__(self):
        if not NAME.fullmatch(self.name):
            raise ValueError(f"name: {self.name!r} must match [a-z][a-z0-9_]*")
        names = [p.name for p in self.params]
        if len(set(names)) != len(names):
            raise ValueError(f"{self.name}: a parameter name is given twice ({', '.join(names)})")

    def param(self, name: str) -> Param:
        """The parameter ``name``; ValueError listing the valid ones."""
        for param in self.params:
            if param.name == name:
                return param
        raise ParamError(f"params.{name}", f"unknown parameter of {self.name} (valid: {self.param_names()})")

    def param_names(self) -> str:
        return ", ".join(p.name for p in self.params)

    def defaults(self) -> dict:
        return {p.name: p.default for p in self.params}

    def checked(self, params: dict | None = None) -> dict:
        """The defaults updated with ``params``, every given value checked (ParamError at ``params.NAME``)."""
        merged = self.defaults()
        for name, value in (params or {}).items():
            merged[name] = self.param(str(name)).check(value, f"params.{name}")
        return merged

    def preset(
        self, params: dict | None = None, *, name: str | None = None, source: str = "<params>", versioned: bool = True
    ) -> dict:
        """The preset dict for ``params`` (missing ones at their defaults), named ``name`` (default: the
        generator's). Refused values raise ``core.animation.PresetError`` naming ``source`` and ``params.NAME``.
        ``versioned=False``: for a caller that parses the dict at once and keeps no dict (the loader), its
        ``version`` the latest instead of the lowest it needs (one parse instead of two)."""
        try:
            merged = self.checked(params)
        except ParamError as exc:
            raise animation.PresetError(source, exc.path, exc.reason) from None
        token = None if versioned else PARSED_AT_ONCE.set(True)
        try:
            data = self.build(**merged)
        except ValueError as exc:  # a combination the generator cannot build (each value was in range)
            raise animation.PresetError(source, "params", f"{self.name}: {exc}") from None
        finally:
            if token is not None:
                PARSED_AT_ONCE.reset(token)
        data["name"] = self.name if name is None else name
        return data

    def animation(self, params: dict | None = None, *, name: str | None = None, source: str | None = None):
        """The validated ``core.animation.Animation`` of :meth:`preset`."""
        source = source or f"<generator {self.name}>"
        return animation.from_dict(self.preset(params, name=name, source=source, versioned=False), source=source)
