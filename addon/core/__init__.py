"""The numpy-only math of Canned Animations: Bezier curves, splines, timing, rotations and the animation model.

Nothing in this package imports bpy, mathutils or bmesh; it runs anywhere numpy does.
"""

from . import (
    library,  # installs the loader's expansion of presets that name a generator (core.animation)
    timeline,  # installs the loader's reader of timeline presets (format 3, core.animation)
)
from .bezier import bezier, de_casteljau
from .rotations import slerp

__all__ = ["bezier", "de_casteljau", "library", "slerp", "timeline"]
