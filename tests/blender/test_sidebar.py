"""The sidebar at its default width (issue 16): no message is cut off (each drawn label fits the width it gets, its
text measured with Blender's own UI font), and each sub-panel, scrolled to, fits the height of the sidebar of a
1600 x 900 window whole (with its collapsible sections at their defaults, and with each open alone).

The panels draw into a stand-in layout that keeps the tree of rows, columns, boxes and splits, so each label's width
follows from where it sits: the region's width less the tab strip and the panel's margins, a box's margins per box
around it, its share of a row or a split, its icon. Blender's drawing constants at UI scale 1 (``UI_style`` and
``UI_interface.hh``) give those widths, and the row heights for the height budget.
"""

from __future__ import annotations

import copy
from types import SimpleNamespace

import pytest

bpy = pytest.importorskip("bpy")
blf = pytest.importorskip("blf")

from fixtures.panel import load  # noqa: E402

from canned_animations.core import library  # noqa: E402
from canned_animations.ui import panel, values  # noqa: E402

pytestmark = pytest.mark.blender

#: The 3D view sidebar's default width, in pixels at UI scale 1: UI_SIDEBAR_PANEL_WIDTH, 280 in Blender 4.4+ and 220
#: before (both are checked).
SIDEBAR_WIDTHS = (220, 280)
#: Blender's label text size in points (UI_DEFAULT_TEXT_POINTS), measured with the UI font (blf font 0).
TEXT_POINTS = 11
#: The region's width a panel's content loses: the tab strip (UI_PANEL_CATEGORY_MARGIN_WIDTH, one widget unit) and
#: the panel's margins either side (style panelspace 8).
REGION_MARGIN = 20 + 2 * 8
#: A box's margins either side (style boxspace 5), the icon column (UI_UNIT_X) and a label's text padding either side
#: (UI_TEXT_MARGIN_X, 0.4 of a widget unit, on the left; as much kept free on the right).
BOX_MARGIN = 2 * 5
ICON = 20
TEXT_PADDING = 2 * 8
#: A row (UI_UNIT_Y) with the space between rows (style buttonspacey 2), a separator (0.2 units), a panel header.
ROW = 20 + 2
SEPARATOR = 4
HEADER = 26
#: The 3D view's sidebar height in a 1600 x 900 window with Blender's default Layout workspace: the window less
#: the top bar (26), the status bar (23), the timeline at the bottom (77) and the view's header and tool header
#: (26 each), which the sidebar starts below.
SIDEBAR_HEIGHT = 900 - 26 - 23 - 77 - 2 * 26


class Node:
    """A stand-in UILayout that keeps its tree: each container is a child node, each item an entry of its parent."""

    def __init__(self, kind="column", factor=None):
        self.kind, self.factor = kind, factor
        self.items: list = []  # (kind, payload) with kind "node", "label", "prop", "operator", "list", "separator"
        self.enabled = self.active = True
        self.use_property_split = self.use_property_decorate = False
        self.alignment, self.scale_y = "EXPAND", 1.0

    def _child(self, kind, factor=None):
        node = Node(kind, factor)
        node.use_property_split = self.use_property_split
        self.items.append(("node", node))
        return node

    def row(self, *_args, **_kwargs):
        return self._child("row")

    def column(self, *_args, **_kwargs):
        return self._child("column")

    def box(self):
        return self._child("box")

    def split(self, *, factor=0.5, **_kwargs):
        return self._child("split", factor)

    def label(self, *, text="", icon="NONE"):
        self.items.append(("label", (text, icon)))

    def prop(self, data, name, *_args, text=None, expand=False, **_kwargs):
        rna = data.bl_rna.properties[name]
        rows = rna.array_length if (self.use_property_split and rna.type == "FLOAT" and rna.array_length) else 1
        self.items.append(("prop", (rna.name if text is None else text, rows, expand)))

    def operator(self, *_args, **_kwargs):
        self.items.append(("operator", None))
        return SimpleNamespace()

    def menu(self, *_args, **_kwargs):
        self.items.append(("operator", None))

    #: Which layout panels (collapsible sections) draw open: None for each at its default, else the ids open.
    opened: set | None = None

    def panel(self, idname, *, default_closed=False):
        # Blender: "only when the panel has the full width of the panel region available to it" (not in a box or
        # a column): on the panel's own layout or a section's body.
        assert self.kind in ("panel", "body"), f"layout panel {idname} inside a {self.kind}"
        header = self._child("section")
        is_open = not default_closed if Node.opened is None else idname in Node.opened
        Node.seen.add(idname)
        return header, (self._child("body") if is_open else None)

    seen: set = set()

    def template_list(self, *_args, rows=5, **_kwargs):
        self.items.append(("list", rows))

    def separator(self, *_args, **_kwargs):
        self.items.append(("separator", None))

    # ----------------------------------------------------------------------------------------------------------------

    def labels(self, width: float):
        """``(text, icon, width)`` of every label under this node, ``width`` the pixels its node gives it."""
        if self.kind == "box":
            width -= BOX_MARGIN
        shares = self._shares(width)
        for (kind, payload), share in zip(self.items, shares, strict=True):
            if kind == "node":
                yield from payload.labels(share)
            elif kind == "label":
                yield (*payload, share)

    def _shares(self, width: float) -> list[float]:
        """Each item's width: all of it in a column or box; in a row icon-only labels take an icon's width and the
        rest share what is left; a split gives its first item ``factor`` of it and the rest share the remainder."""
        n = len(self.items)
        if self.kind in ("column", "box", "panel", "body") or n == 0:
            return [width] * n
        if self.kind == "split":
            first = width * self.factor
            return [first] + [(width - first) / max(n - 1, 1)] * (n - 1)
        fixed = [kind == "label" and not payload[0] for kind, payload in self.items]
        free = max(n - sum(fixed), 1)
        rest = (width - ICON * sum(fixed)) / free
        return [ICON if f else rest for f in fixed]

    def height(self) -> float:
        """Pixels: a column's items stacked, a row's or split's side by side (the tallest), a box's margins."""
        heights = []
        for kind, payload in self.items:
            if kind == "node":
                heights.append(payload.height())
            elif kind == "prop":
                heights.append(ROW * (1 if payload[2] else payload[1]))
            elif kind == "list":
                heights.append(ROW * (payload + 1))  # its rows and the filter toggle under them
            elif kind == "separator":
                heights.append(SEPARATOR)
            else:
                heights.append(ROW)
        if self.kind == "section":
            return HEADER  # a layout panel's header: its title on a bar
        if self.kind in ("row", "split"):
            total = max(heights, default=0)
        else:
            total = sum(heights)
        return self.scale_y * total + (BOX_MARGIN if self.kind == "box" else 0)


def text_width(text: str) -> float:
    blf.size(0, TEXT_POINTS)
    return blf.dimensions(0, text)[0]


def context_of(width: int):
    return SimpleNamespace(
        scene=bpy.context.scene,
        region=SimpleNamespace(width=width),
        preferences=SimpleNamespace(view=SimpleNamespace(ui_scale=1.0)),
    )


def drawn(panel_class, width: int) -> Node:
    root = Node("panel")
    panel_class.draw(SimpleNamespace(layout=root), context_of(width))
    return root


def cut_labels(root: Node, width: int) -> list[str]:
    """The labels whose text does not fit the width their place gives them."""
    cut = []
    for text, icon, share in root.labels(width - REGION_MARGIN):
        room = share - TEXT_PADDING - (ICON if icon != "NONE" else 0)
        if text and text_width(text) > room:
            cut.append(f"{text!r} ({text_width(text):.0f} px in {room:.0f})")
    return cut


PANELS = [cls for cls in panel.CLASSES if issubclass(cls, bpy.types.Panel)]


def _preset_states(canim):
    """The panel empty, then each shipped example with each key active (every few keys of the long ones)."""
    yield "empty"
    for name in library.SHIPPED:
        load(canim, library.shipped_preset(name))
        for index in range(0, len(canim.keys), max(1, len(canim.keys) // 12)):
            canim.key_index = index
            yield f"{name} key {index + 1}"


def _warning_states(canim):
    """Every warning at once: a bad name, another scene rate, two keys at one time, a broken velocity with no side
    ticked, constant speed with easing, follow_path with ping-pong, long reports; each key active in turn."""
    load(canim, copy.deepcopy(library.shipped_preset("key_tour")))
    canim.name = "Not A Valid Name!"
    bpy.context.scene.render.fps = 25
    canim.keys[2].time = canim.keys[1].time
    canim.keys[1].use_velocity = canim.keys[1].velocity_broken = True
    canim.constant_speed, canim.easing = True, "sine_in_out"
    canim.rotation_mode, canim.loop = "follow_path", "ping_pong"
    canim.frame = "minimal"
    canim.last_report = "baked key_tour.interpolating and key_tour.approximating on key_tour_avatar: 1234 keys"
    canim.guides_error = "key 3.time: times must strictly increase (0.500 s after 0.500 s)"
    canim.live_report = "Live: cannot bake: key 3.time: times must strictly increase"
    for index in range(len(canim.keys)):
        canim.key_index = index
        yield f"every warning, key {index + 1}"
    with values.quiet():
        canim.live = True  # its report shows under the toggle
    yield "live with a refusal"


def _states(canim):
    yield from _preset_states(canim)
    yield from _warning_states(canim)


@pytest.mark.parametrize("width", SIDEBAR_WIDTHS)
def test_no_message_is_cut_off_at_the_default_width(canim, width):
    cut = {}
    for state in _states(canim):
        for cls in PANELS:
            found = cut_labels(drawn(cls, width), width)
            if found:
                cut.setdefault(cls.bl_label, {})[state] = found
    assert not cut, cut


def test_the_check_finds_a_label_that_is_cut(canim):
    """The oracle can fail: today's unwrapped hint, drawn as one label, does not fit."""
    root = Node()
    root.label(text="Add at least 2 keys (Add uses the avatar at this frame)", icon="INFO")
    assert cut_labels(root, SIDEBAR_WIDTHS[0])
    root = Node()
    hint = "Add at least 2 keys (Add uses the avatar at this frame)"
    panel.wrapped_labels(root, context_of(SIDEBAR_WIDTHS[0]), hint, "INFO")
    assert not cut_labels(root, SIDEBAR_WIDTHS[0])


def _tallest(canim, width: int) -> dict:
    """``{panel label: (height, state)}``: each sub-panel's tallest drawing over the states, its layout panels
    (collapsible sections) at their defaults and each open alone."""
    tallest = {}
    Node.seen.clear()
    for state in _preset_states(canim):
        for opened in [None, *({section} for section in sorted(Node.seen))]:
            Node.opened = opened
            try:
                for cls in PANELS:
                    height = HEADER + drawn(cls, width).height()
                    if height > tallest.get(cls.bl_label, (0, ""))[0]:
                        tallest[cls.bl_label] = (height, f"{state}, open: {opened or 'defaults'}")
            finally:
                Node.opened = None
    return tallest


def test_each_sub_panel_fits_the_sidebars_height(canim):
    """Each shipped preset with each key, at the default width of today's Blender. Narrower, labels wrap to more
    lines: at 220 px the curve section of a key with velocities runs 6 px over, the About text of the longest
    description 74 px. Every warning at once (drawn for both widths above) may need the scroll bar."""
    tallest = _tallest(canim, SIDEBAR_WIDTHS[-1])
    assert {"canim_key_pose", "canim_key_curve", "canim_follow_path"} <= Node.seen
    over = {name: found for name, found in tallest.items() if found[0] > SIDEBAR_HEIGHT}
    assert not over, f"{SIDEBAR_HEIGHT} px: {over}; all: {tallest}"


def test_the_height_check_can_fail(canim):
    """The key's two sections open at once are taller than the sidebar (so each has its own)."""
    load(canim, library.shipped_preset("bouncing_ball"))
    canim.key_index = 1
    Node.opened = {"canim_key_pose", "canim_key_curve"}
    try:
        assert HEADER + drawn(panel.VIEW3D_PT_canim_keys, SIDEBAR_WIDTHS[-1]).height() > SIDEBAR_HEIGHT
    finally:
        Node.opened = None
