"""Paths and tumbles: ``figure_eight``, ``crawl`` and ``tumble``, the shipped presets of :mod:`core.examples` with
their numbers as parameters (at the defaults each gives its shipped file but for the name)."""

from __future__ import annotations

from .. import examples
from ._common import FPS, loop_seconds, size_param
from .base import Generator, Param


def _figure_eight(*, width, height, rise, duration, max_bank, size) -> dict:
    duration = loop_seconds(duration, FPS)
    return examples.figure_eight(width=width, height=height, rise=rise, duration=duration, max_bank=max_bank, size=size)


FIGURE_EIGHT = Generator(
    "figure_eight",
    "A flat cube flying a closed figure-eight, facing along it and banking into the turns (C2, seam included).",
    (
        Param("width", float, 2.0, 0.2, 20.0, "m", "half the figure's length along x"),
        Param("height", float, 2.0, 1.2, 20.0, "m", "the flight's mean height"),
        Param("rise", float, 0.5, 0.0, 1.0, "m", "how far it rises and sinks (the crossing passes twice this apart)"),
        Param("duration", float, 8.0, 1.0, 120.0, "s", "the time of one figure (rounded to 1/8 s: whole frames)"),
        Param("max_bank", float, examples.FIGURE_EIGHT_MAX_BANK, 0.0, 60.0, "deg", "the most it banks in a turn"),
        size_param(0.4, "cube"),
    ),
    _figure_eight,
)


def _crawl(*, radius, lobes, wobble, strides, duration, bob, sway, size) -> dict:
    duration = loop_seconds(duration, FPS)
    return examples.crawling_bug(
        radius=radius, lobes=lobes, wobble=wobble, strides=strides, duration=duration, bob=bob, sway=sway, size=size
    )


CRAWL = Generator(
    "crawl",
    "A bug crawling round a winding loop on the ground, facing along its path, bobbing and swaying with its gait.",
    (
        Param("radius", float, 1.2, 0.2, 10.0, "m", "the loop's mean radius"),
        Param("lobes", int, 3, 0, 6, "1", "the loop's bulges (0: a circle)"),
        Param("wobble", float, 0.25, 0.0, 0.45, "1", "how far the bulges reach, of the radius"),
        Param("strides", int, 12, 2, 24, "1", "strides per lap (two steps each)"),
        Param("duration", float, 12.0, 2.0, 120.0, "s", "the time of one lap (rounded to 1/8 s: whole frames)"),
        Param("bob", float, 0.01, 0.0, 0.05, "m", "how far the body rises with each step"),
        Param("sway", float, 6.0, 0.0, 30.0, "deg", "how far it rolls to either side with each stride"),
        size_param(0.2, "cube", maximum=2.0),
    ),
    _crawl,
)


def _tumble(*, size, distance, duration, height) -> dict:
    return examples.tumbling_cube(size=size, distance=distance, duration=duration, height=height)


TUMBLE = Generator(
    "tumble",
    "A cube tossed across the floor in three hops, tumbling through Euler keys more than 180° apart (slerp turns "
    "the short way).",
    (
        size_param(0.5, "cube", maximum=2.0),
        Param("distance", float, 4.0, 0.5, 20.0, "m", "how far it goes along x"),
        Param("duration", float, 4.0, 0.5, 20.0, "s", "how long it takes"),
        Param("height", float, 1.15, 0.2, 5.0, "m", "the first hop's top above the resting centre"),
    ),
    _tumble,
)
