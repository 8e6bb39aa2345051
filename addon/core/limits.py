"""The limits a preset must keep, each enforced at its field by the loader (``FILE: JSON.PATH: reason``).

They come from what Blender stores (float32 values, integer frames in [0, MAXFRAME], an integer fps over a float
base) and from what a bake must finish in seconds and bounded memory. The README's "Limits" table lists them; a test
checks that it shows these numbers.
"""

from __future__ import annotations

import numpy as np

#: A preset file larger than this is refused before it is parsed (10,000 keys with every field take about 2 MiB).
MAX_FILE_BYTES = 8 * 1024 * 1024
#: JSON nesting deeper than this is refused before parsing (a preset needs 5 levels; Python's parser recurses).
MAX_NESTING = 32
#: Timelines (format 3) inside timelines: a clip that is itself a timeline, at most this many levels deep.
MAX_TIMELINE_NESTING = 4
#: Integers with more digits than this are refused at their field (an int that big is no float32 either).
MAX_INT_DIGITS = 40

#: Keys per preset.
MAX_KEYS = 10_000
#: Frames per animation, at its own fps (100,000 frames is 69 min 26 s at 24 fps).
MAX_FRAMES = 100_000
#: Blender's last frame (MAXFRAME); the first frame is 0.
MAX_FRAME = 1_048_574
#: Frames per second. Blender holds an integer fps (1 to 32767) over a float base (1e-5 to 1e6).
MIN_FPS, MAX_FPS = 0.1, 1000.0
#: Consecutive keys at least this far apart, in seconds and in frames (float32 frames below 2^20 are exact to
#: 1/16 frame, so exact Bezier keys 1/8 frame apart never merge).
MIN_KEY_SPACING = 1e-3
MIN_KEY_SPACING_FRAMES = 0.125

#: |x|, |y|, |z| of a location, metres. Curves overshoot their keys, and Blender stores float32: 1e6 m leaves room
#: for any overshoot and keeps float32's rounding at 6 cm there (1e-5 m fidelity holds up to about 100 m).
MAX_COORDINATE = 1e6
#: |scale factor|: non-zero, within these magnitudes (a negative factor mirrors).
MIN_SCALE, MAX_SCALE = 1e-6, 1e6
#: Euler angles, |degrees| (about 278 turns; float32 keeps 0.008° there).
MAX_EULER_DEGREES = 1e5
#: The avatar's size (the sphere's diameter, the cube's edge), metres.
MIN_AVATAR_SIZE, MAX_AVATAR_SIZE = 1e-4, 1e4
#: Curve options (tension, continuity, bias): the range in which they mean what they say.
MAX_OPTION = 1.0
#: The approximating ``bezier`` family is one Bezier of order (keys - 1); evaluated stably up to this order.
MAX_BEZIER_ORDER = 1000
#: |component| of a key's velocity (m/s) or scale velocity (1/s).
MAX_VELOCITY = 1e7
#: Characters of a description.
MAX_DESCRIPTION = 10_000

#: Names Windows cannot give a file, whatever the extension (Unity users open these files there).
WINDOWS_RESERVED = frozenset(
    ["con", "prn", "aux", "nul"] + [f"com{i}" for i in range(1, 10)] + [f"lpt{i}" for i in range(1, 10)]
)


def first_past(values, limit: float, *, slack: float = 0.0) -> tuple[int, ...] | None:
    """The index of the first entry of ``values`` whose magnitude passes ``limit`` (NaN always does; ``slack``: a
    relative rounding allowance), or None when every entry keeps it: the one check of a limit over many values."""
    past = ~(np.abs(np.asarray(values, dtype=float)) <= limit * (1.0 + slack))
    return tuple(int(i) for i in np.argwhere(past)[0]) if past.any() else None
