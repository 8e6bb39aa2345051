"""The shipped timelines (preset format 3): canned animations layered as Blender's NLA layers them, each a function
of no arguments (``core.library.SHIPPED`` lists them with the rest). Their clips are the library's generators, so a
timeline file needs no other file; ``core.timeline`` composes them, ``bake_preset.py --nla`` writes them as strips.

- ``hover_spin``: a hover (bob and sway) with a spin layered over it (``combine``: the spin's turn multiplied onto
  the sway), faded in over half a second;
- ``jump_punch``: a jump that lands into a punch of its scale (``combine``: the punch's swell multiplied onto the
  jump's own landing squash), starting at the squash's bottom;
- ``crawling_bug_stumble``: the crawling bug stumbling twice on its path: two position shakes combined over the crawl
  (each adds its offsets to wherever the bug is).
"""

from __future__ import annotations

from .. import animation
from ._common import FPS


def _timeline(name: str, description: str, clips: list[dict], *, shape: str = "cube", size: float = 0.5) -> dict:
    return {
        "format": animation.FORMAT,
        "version": 3,
        "name": name,
        "description": description,
        "avatar": {"shape": shape, "size": size},
        "fps": FPS,
        "timeline": clips,
    }


def hover_spin() -> dict:
    """Two bobs of a hover (4 s) with one slow turn of a spin layered over them, faded in over 0.5 s."""
    return _timeline(
        "hover_spin",
        "A cube hovering (a 0.1 m bob and a 4° sway, two bobs in 4 s) with a spin layered over it: Combine "
        "multiplies the spin's turn (one turn in 4 s, its axis tilted 15°) onto the hover's sway, faded in over "
        "the first half second.",
        [
            {"generator": "hover", "label": "hover", "repeat": 2},
            {
                "generator": "spin",
                "params": {"period": 4, "tilt": 15},
                "at": "hover",
                "blend": "combine",
                "blend_in": 0.5,
            },
        ],
    )


#: The jump's recovery (from the bottom of its landing squash to standing): the punch starts at that bottom.
JUMP_RECOVERY = 0.3


def jump_punch() -> dict:
    """The library's jump, then a punch of its scale from the bottom of its landing squash (combine)."""
    return _timeline(
        "jump_punch",
        "A cube jumping forward 1.5 m and landing into a punch of its scale: from the bottom of its landing squash a "
        "0.3 swell swings round its size and dies out in 0.8 s, multiplied (Combine) onto the jump's own squash.",
        [
            {"generator": "jump", "params": {"recovery": JUMP_RECOVERY}, "label": "jump"},
            {
                "generator": "punch_scale",
                "params": {"x": 0.3, "y": 0.3, "z": 0.3, "duration": 0.8, "vibrato": 8},
                "at": f">-{JUMP_RECOVERY}",
                "blend": "combine",
            },
        ],
    )


def crawling_bug_stumble() -> dict:
    """The crawling bug's lap with two stumbles: position shakes combined over its path at 3 s and 8 s."""
    shake = {"strength": 0.04, "duration": 0.6, "vibrato": 12, "size": 0.2, "height": 0.05}
    return _timeline(
        "crawling_bug_stumble",
        "The crawling bug stumbling: its 12 s lap round the three-lobed loop, with a 4 cm shake of its position "
        "combined over the path at 3 s and another (another seed) at 8 s, each fading out in 0.6 s.",
        [
            {"generator": "crawl", "label": "crawl"},
            {"generator": "shake_position", "params": {**shake, "seed": 3}, "at": "crawl+3", "blend": "combine"},
            {"generator": "shake_position", "params": {**shake, "seed": 8}, "at": "crawl+8", "blend": "combine"},
        ],
        size=0.2,
    )


#: The shipped timelines by file name (``SHIPPED`` holds them after the other presets; docs/library.md shows them).
TIMELINES = {"hover_spin": hover_spin, "jump_punch": jump_punch, "crawling_bug_stumble": crawling_bug_stumble}
