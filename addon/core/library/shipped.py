"""The shipped presets (``presets/NAME.json``), one table: each file is a generator of the library at its defaults
(its keys, the file's name), one of the fixed presets of :mod:`.fixed` or a timeline of :mod:`.timelines`.
``blender_scripts/make_presets.py`` writes (or ``--check``\\s) every file as ``preset_text(shipped_preset(NAME))``."""

from __future__ import annotations

import json
from collections.abc import Callable

from . import ballistic, fixed, paths, swing, timelines
from .base import Generator

#: Every shipped preset by file name (the order make_presets writes them in): the generator that makes it at its
#: defaults, or the function (of no arguments) of a fixed preset.
SHIPPED: dict[str, Generator | Callable[[], dict]] = {
    "bouncing_ball": ballistic.BOUNCE,
    "crawling_bug": paths.CRAWL,
    "tumbling_cube": paths.TUMBLE,
    "gimbal_lock": fixed.gimbal_lock,
    "pendulum": swing.PENDULUM,
    "figure_eight": paths.FIGURE_EIGHT,
    "key_tour": fixed.key_tour,
    "crawling_bug_offset": fixed.crawling_bug_offset,
    "loop_the_loop": fixed.loop_the_loop,
    "ping_pong_platform": fixed.ping_pong_platform,
    **timelines.TIMELINES,
}


def shipped_preset(name: str) -> dict:
    """The preset dict of ``presets/NAME.json``; ValueError listing the shipped names."""
    try:
        source = SHIPPED[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown shipped preset {name!r} (valid: {', '.join(SHIPPED)})") from None
    return source.preset(name=name) if isinstance(source, Generator) else source()


def preset_text(preset: dict) -> str:
    """The text of a shipped preset file: ``json.dumps(preset, indent=2)`` and a final newline."""
    return json.dumps(preset, indent=2) + "\n"
