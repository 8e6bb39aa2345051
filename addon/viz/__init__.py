"""Pictures of canned animations: the plot sheet and the concept figures (``plots``, matplotlib, no bpy).

Importing this package is cheap and needs neither matplotlib nor bpy: it only holds the palette that the plots, the
viewport guides (``blender.guides``) and the preview renders (``blender.preview``) share, so a colour means the same
thing everywhere.
"""

from __future__ import annotations

#: RGB in [0, 1]. interpolating / approximating: the two paths; keys: the key markers; control: control polygons;
#: handles: tangent handles; c0: junctions where the velocity jumps.
COLOURS: dict[str, tuple[float, float, float]] = {
    "interpolating": (0.90, 0.38, 0.05),
    "approximating": (0.12, 0.42, 0.85),
    "keys": (0.10, 0.10, 0.10),
    "control": (0.55, 0.55, 0.55),
    "handles": (0.20, 0.62, 0.25),
    "c0": (0.85, 0.05, 0.25),
}


def hex_colour(name: str) -> str:
    """``COLOURS[name]`` as ``#rrggbb`` (matplotlib, HTML)."""
    return "#" + "".join(f"{round(c * 255):02x}" for c in COLOURS[name])
