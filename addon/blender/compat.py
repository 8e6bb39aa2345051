"""The one place that knows slotted (Blender 4.4+) from legacy (4.2-4.3) actions.

Blender 4.4 made actions layered: F-curves live in a channelbag per *slot* (one slot per animated data-block) inside a
keyframe strip of a layer; 5.0 removed the legacy ``action.fcurves`` proxy. Everything else in the add-on goes
through these functions, so it never touches ``action.fcurves``, ``action.layers`` or slots directly.

The channelbag is reached through ``layer.strips[0].channelbag(slot, ensure=True)`` rather than
``bpy_extras.anim_utils.action_ensure_channelbag_for_slot`` (5.0 only; 4.5 has it private) or
``action.fcurve_ensure_for_datablock`` (needs the action assigned to the object, which the muted NLA variant is not).
"""

from __future__ import annotations

from collections.abc import Iterator

import bpy

#: True on Blender 4.4+, where F-curves live in per-slot channelbags.
IS_SLOTTED: bool = bpy.app.version >= (4, 4, 0)

#: The layer name Blender's own key insertion uses; an action made here looks like one keyed by hand.
LAYER_NAME = "Layer"


def get_action_slot(owner):
    """The slot ``owner`` (an ``AnimData`` or an ``NlaStrip``) plays of its action, or None (always on legacy)."""
    return owner.action_slot if IS_SLOTTED else None


def set_action_slot(owner, slot) -> None:
    """Make ``owner`` (an ``AnimData`` or an ``NlaStrip``) play ``slot`` of its action; no-op for None or legacy."""
    if IS_SLOTTED and slot is not None and owner.action_slot != slot:
        owner.action_slot = slot


def new_action(name: str) -> bpy.types.Action:
    """A new, empty action (Blender may suffix the name with .001 if it is taken)."""
    return bpy.data.actions.new(name)


def find_slot(action: bpy.types.Action, obj: bpy.types.ID):
    """The slot of ``action`` that animates ``obj``, or None (always None on legacy actions).

    Preference: the slot ``obj`` already uses for this action, then one of ``obj``'s ID type named after it (what
    Blender itself creates when keying), then the identifier ``obj`` last used.
    """
    if not IS_SLOTTED:
        return None
    adt = obj.animation_data
    if adt is not None and adt.action == action and adt.action_slot is not None:
        return adt.action_slot
    for slot in action.slots:
        if slot.target_id_type == obj.id_type and slot.name_display == obj.name:
            return slot
    if adt is not None and adt.last_slot_identifier:
        for slot in action.slots:
            if slot.identifier == adt.last_slot_identifier:
                return slot
    return None


def ensure_slot(action: bpy.types.Action, obj: bpy.types.ID):
    """The slot of ``action`` for ``obj``, created if missing (None on legacy actions)."""
    if not IS_SLOTTED:
        return None
    slot = find_slot(action, obj)
    if slot is None:
        slot = action.slots.new(id_type=obj.id_type, name=obj.name)
    return slot


def _channelbag(action: bpy.types.Action, slot, *, ensure: bool):
    """The channelbag of ``slot`` in the action's first keyframe strip; with ``ensure``, creates layer/strip/bag."""
    if slot is None:
        return None
    if len(action.layers) == 0:
        if not ensure:
            return None
        action.layers.new(LAYER_NAME)
    layer = action.layers[0]
    if len(layer.strips) == 0:
        if not ensure:
            return None
        layer.strips.new(type="KEYFRAME")
    return layer.strips[0].channelbag(slot, ensure=ensure)


def _channelbags(action: bpy.types.Action) -> Iterator:
    for layer in action.layers:
        for strip in layer.strips:
            # Only keyframe strips hold channelbags (the only strip type in 4.4-5.0, but be explicit).
            if strip.type == "KEYFRAME":
                yield from strip.channelbags


def action_slots(action: bpy.types.Action) -> list:
    """The slots of ``action`` (none on legacy actions)."""
    return list(action.slots) if IS_SLOTTED else []


def assign_action(obj: bpy.types.ID, action: bpy.types.Action | None, *, slot=None) -> None:
    """Make ``action`` the active action of ``obj`` (None unassigns); on 4.4+ also selects a slot: ``slot`` if given
    (e.g. one an importer made and named), else ``obj``'s own (:func:`ensure_slot`). ``slot`` is ignored on legacy."""
    adt = obj.animation_data or obj.animation_data_create()
    adt.action = action
    if action is not None:
        # Blender auto-picks a slot only when its identifier matches the last one used; choose explicitly.
        set_action_slot(adt, slot if slot is not None else ensure_slot(action, obj))


def assign_strip_action(strip: bpy.types.NlaStrip, action: bpy.types.Action, obj: bpy.types.ID) -> None:
    """Point an NLA strip at ``action`` and, on 4.4+, at ``obj``'s slot of it (a strip has its own slot choice)."""
    if strip.action != action:
        strip.action = action
    set_action_slot(strip, ensure_slot(action, obj))


def _group(container, name: str):
    # 4.4/4.5's channelbag ``fcurves.new`` has no group argument, so groups are made and linked explicitly.
    group = container.groups.get(name)
    return group if group is not None else container.groups.new(name)


def ensure_fcurve(
    action: bpy.types.Action, obj: bpy.types.ID, data_path: str, index: int = 0, *, group: str | None = None
) -> bpy.types.FCurve:
    """The F-curve ``data_path[index]`` of ``action`` for ``obj``, created (in ``group`` if given) when missing."""
    if IS_SLOTTED:
        container = _channelbag(action, ensure_slot(action, obj), ensure=True)
    else:
        container = action
    fcurve = container.fcurves.find(data_path, index=index)
    if fcurve is None:
        fcurve = container.fcurves.new(data_path, index=index)
        if group:
            fcurve.group = _group(container, group)
    return fcurve


def action_fcurves(action: bpy.types.Action, obj: bpy.types.ID | None = None) -> list[bpy.types.FCurve]:
    """The F-curves of ``action``: those animating ``obj`` (its slot) or, with ``obj=None``, all of them."""
    if not IS_SLOTTED:
        return list(action.fcurves)
    if obj is not None:
        bag = _channelbag(action, find_slot(action, obj), ensure=False)
        return [] if bag is None else list(bag.fcurves)
    return [fcurve for bag in _channelbags(action) for fcurve in bag.fcurves]


def clear_action(action: bpy.types.Action, obj: bpy.types.ID | None = None) -> None:
    """Remove every F-curve and group (only ``obj``'s slot when given, on 4.4+) so a re-bake replaces.

    Slots, layers and strips stay, so objects and NLA strips that use the action keep their assignment.
    Legacy actions have a single F-curve list: ``obj`` is ignored there.
    """
    if IS_SLOTTED:
        if obj is not None:
            bag = _channelbag(action, find_slot(action, obj), ensure=False)
            bags = [] if bag is None else [bag]
        else:
            bags = list(_channelbags(action))
    else:
        bags = [action]
    for bag in bags:
        bag.fcurves.clear()
        for group in list(bag.groups):
            bag.groups.remove(group)
