"""USD export: the baked avatars with both animations in one binary ``NAME.usdc``, as the variant set ``animation``.

Blender's own exporter (``bpy.ops.wm.usd_export``) writes what the scene plays: the active action, sampled at every
frame of the scene's range as time samples of ``xformOp:translate`` / ``xformOp:orient`` (a quaternion, as the bake
keys it) / ``xformOp:scale``, in metres and Z up, exactly as Blender holds them (no axis conversion). It is run once
per variant, with that variant's action made active, into two temporary layers; USD's own ``Sdf`` library then
composes the file:

- the avatars' shared data (meshes, the xformOp order, any attribute that is the same in both) is written once;
- each attribute that differs (in practice the animated transforms) moves into the variant set ``animation`` on the
  default prim (``/root``), variants ``interpolating`` and ``approximating``; ``interpolating`` is selected;
- ``timeCodesPerSecond`` = ``framesPerSecond`` = the animation's fps (Blender writes ``fps / fps_base`` with the
  base in float32: 12.50000028 for 12.5), ``startTimeCode`` / ``endTimeCode`` = the bake's first and last frame, so
  a time code is a frame and ``time = code / fps``; ``metersPerUnit`` and ``upAxis`` as Blender writes them (1, Z).

Why one file with a variant set rather than two files: the two animations are two takes of one asset, and a variant
set is how USD says so. A pipeline references ``NAME.usdc`` once and picks the take by a variant selection (on the
referencing prim: ``variants = {string animation = "approximating"}``), the mesh is stored once, and usdview,
Houdini or Omniverse show the choice as a menu. The composition needs USD's Python bindings (``pxr``): the bpy wheel
and Blender ship them (the same USD build as the exporter), else ``pip install usd-core``; :func:`missing` says which
is absent before anything is baked.

Like the other exporters, the file goes through :func:`canned_animations.core.fileio.atomic_output` (checked whole by
:func:`canned_animations.formats.usd_check.check_usdc` before its rename), and the scene is given back as it was
(selection, active object, active action and slot, NLA use, frame range and current frame). Guides
(``CANIM_guides*``) are never exported.
"""

from __future__ import annotations

import contextlib
import glob
import importlib
import importlib.util
import math
import os
import stat
import sys
from collections.abc import Iterable, Iterator
from pathlib import Path

import bpy

from ..core import animation as core_animation
from ..core.fileio import IncompleteFile, atomic_output
from ..formats import usd_check
from . import compat
from .bake import VARIANT_PROPERTY
from .export import exportable, known_options, object_actions, selected

#: The variant set that holds the animations, its variants (in this order) and the one selected.
VARIANT_SET = "animation"
VARIANTS = core_animation.VARIANTS
DEFAULT_VARIANT = "interpolating"
#: What to install when neither Blender nor the environment has USD's Python bindings.
PXR_PACKAGE = "usd-core"

USD_OPTIONS = dict(
    selected_objects_only=True,
    export_animation=True,  # every frame of the scene's range
    xform_op_mode="TOS",  # translate, orient (quaternion, as keyed), scale; 4.2 has no choice and writes TRS
    convert_orientation=False,  # Z up, as Blender holds it
    convert_scene_units="METERS",
    meters_per_unit=1.0,
    root_prim_path="/root",
    export_meshes=True,
    # Nothing but the avatars: no dome light made from the world (that also writes a texture beside the file), no
    # material textures in a "textures" folder (written outside the atomic output), no custom properties.
    export_materials=False,
    convert_world_material=False,
    export_lights=False,
    export_cameras=False,
    export_custom_properties=False,
    export_hair=False,
    use_instancing=False,
    evaluation_mode="RENDER",
)


def has_exporter() -> bool:
    """Whether this Blender was built with USD (some Linux distributions' builds are not)."""
    try:
        bpy.ops.wm.usd_export.get_rna_type()
    except (KeyError, AttributeError):
        return False
    return bool(getattr(bpy.app.build_options, "usd", True))


def _bundled_site_packages() -> Path | None:
    """The folder of the Python packages Blender ships (its USD bindings among them) when it holds ``pxr``. The
    blender binary has it on ``sys.path``; the bpy module keeps it in its own ``python/`` folder, off the path."""
    local = bpy.utils.resource_path("LOCAL")
    if not local:
        return None
    base = Path(local) / "python"
    for folder in (*sorted(base.glob("lib/python3*/site-packages")), base / "lib" / "site-packages"):
        if (folder / "pxr" / "__init__.py").is_file():
            return folder
    return None


def pxr_source() -> str | None:
    """Where :func:`sdf` takes USD's bindings from: ``"imported"``, ``"blender"`` (the ones Blender ships),
    ``"installed"`` (e.g. usd-core), or None when there are none."""
    if "pxr" in sys.modules:
        return "imported"
    if _bundled_site_packages() is not None:
        return "blender"
    return "installed" if importlib.util.find_spec("pxr") is not None else None


def missing() -> str | None:
    """What this Blender and Python lack to write USD, in words for a message (None: nothing)."""
    if not has_exporter():
        return (
            f"this Blender ({bpy.app.version_string}) was built without USD: it has no USD exporter "
            "(bpy.ops.wm.usd_export); use a Blender from blender.org or the bpy module from PyPI"
        )
    if pxr_source() is None:
        return f"needs USD's Python bindings (the pxr module), which this Blender lacks: pip install {PXR_PACKAGE}"
    return None


def sdf():
    """USD's ``pxr.Sdf``: the ``pxr`` already imported, else Blender's own (the USD build its exporter uses), else an
    installed one (usd-core). Raises ``RuntimeError`` naming the package to install when there is none."""
    try:
        folder = _bundled_site_packages() if "pxr" not in sys.modules else None
        if folder is not None and str(folder) not in sys.path:
            sys.path.insert(0, str(folder))  # only while importing: pxr's own modules import through pxr.__path__
            try:
                importlib.import_module("pxr")
            finally:
                sys.path.remove(str(folder))
        from pxr import Sdf
    except ImportError as exc:
        raise RuntimeError(f"USD export needs USD's Python bindings (pxr): pip install {PXR_PACKAGE}") from exc
    return Sdf


# --------------------------------------------------------------------------------------------------------------------
# Scene state


def variant_actions(objects: list[bpy.types.Object]) -> dict[str, list[tuple[bpy.types.Object, object, object]]]:
    """``{variant: [(object, action, slot), ...]}``: the baked action of each variant (its ``canim_variant``) that
    each object plays or holds. ``ValueError`` names an object that lacks one."""
    found: dict[str, list] = {variant: [] for variant in VARIANTS}
    for obj in objects:
        mine = {action.get(VARIANT_PROPERTY): (action, slot) for action, slot in reversed(object_actions(obj))}
        lacking = [variant for variant in VARIANTS if variant not in mine]
        if lacking:
            raise ValueError(f"{obj.name}: no baked {' or '.join(lacking)} action to export (bake an animation first)")
        for variant in VARIANTS:
            found[variant].append((obj, *mine[variant]))
    return found


@contextlib.contextmanager
def _scene_kept(objects: list[bpy.types.Object]) -> Iterator[None]:
    """Selection and active object (export.selected), each object's active action, slot and NLA use, the frame range
    and the current frame: recorded, and put back afterwards."""
    scene = bpy.context.scene
    tweaking = [o.name for o in objects if o.animation_data is not None and o.animation_data.use_tweak_mode]
    if tweaking:
        raise ValueError(f"in NLA tweak mode, cannot switch actions to export: {', '.join(tweaking)}")
    frames = (scene.frame_start, scene.frame_end, scene.frame_current, scene.frame_subframe)
    actions = [
        (adt, adt.action, compat.get_action_slot(adt), adt.use_nla)
        for adt in (o.animation_data for o in objects)
        if adt is not None
    ]
    try:
        with selected(objects):
            yield
    finally:
        for adt, action, slot, use_nla in actions:
            if adt.action != action:
                adt.action = action
            if action is not None:
                compat.set_action_slot(adt, slot)
            adt.use_nla = use_nla
        scene.frame_start, scene.frame_end = frames[0], frames[1]
        scene.frame_set(frames[2], subframe=frames[3])


# --------------------------------------------------------------------------------------------------------------------
# Export


def export_usd(
    path: str | os.PathLike,
    objects: Iterable[bpy.types.Object],
    *,
    overwrite: bool = False,
    fps: float | None = None,
    frame_range: tuple[int, int] | None = None,
) -> Path:
    """Export ``objects`` (meshes, each holding both baked actions; guides skipped) to one ``.usdc`` whose variant set
    ``animation`` holds each variant's motion (see the module's docstring).

    ``fps``: the time codes per second; default the scene's ``render.fps / render.fps_base``. ``frame_range``: the
    first and last frame sampled (time codes); default the scene's range (a bake sets it to its frames)."""
    objects = exportable(objects)
    per_variant = variant_actions(objects)
    Sdf = sdf()
    scene = bpy.context.scene
    if fps is None:
        fps = scene.render.fps / scene.render.fps_base
    first, last = frame_range if frame_range is not None else (scene.frame_start, scene.frame_end)
    if not (fps > 0 and last >= first):
        raise ValueError(f"cannot export {fps} fps over frames {first} to {last}")
    options = known_options(bpy.ops.wm.usd_export, USD_OPTIONS)
    target = Path(path)
    with atomic_output(target, overwrite=overwrite, verify=usd_check.check_usdc) as tmp:
        mode = stat.S_IMODE(tmp.stat().st_mode)  # USD writes a new file (0600) and renames it onto tmp
        # Beside the temporary, named like it (a killed run's are removed with it): one layer per variant.
        layers = {variant: tmp.with_name(f"{tmp.stem}.{variant}.usdc") for variant in VARIANTS}
        try:
            with _scene_kept(objects):
                scene.frame_start, scene.frame_end = int(first), int(last)
                for variant, layer in layers.items():
                    for obj, action, slot in per_variant[variant]:
                        adt = obj.animation_data
                        adt.use_nla = False  # the action alone: no NLA strip (muted or not) adds to it
                        compat.assign_action(obj, action, slot=slot)
                    result = bpy.ops.wm.usd_export(filepath=str(layer), **options)
                    if "FINISHED" not in result:
                        raise RuntimeError(f"{target}: the USD exporter failed on the {variant} animation ({result})")
                    try:  # it reports success after a short write (a full disk): the file is the only witness
                        usd_check.check_usdc(layer)
                    except ValueError as exc:  # an OSError: atomic_output names the target and a full disk
                        raise IncompleteFile(f"the USD exporter wrote an incomplete {variant} layer ({exc})") from None
            compose(Sdf, layers, tmp, fps=float(fps), first=int(first), last=int(last))
        finally:
            for stem in (tmp.stem, *(layer.stem for layer in layers.values())):
                for leftover in tmp.parent.glob(f"{glob.escape(stem)}.??????"):  # USD's own temporaries
                    leftover.unlink(missing_ok=True)
            for layer in layers.values():
                layer.unlink(missing_ok=True)
        os.chmod(tmp, mode)
    return target


def compose(Sdf, layers: dict[str, Path], out: Path, *, fps: float, first: int, last: int) -> None:
    """Write ``out``: the layer of :data:`DEFAULT_VARIANT` with every property that differs between ``layers``
    (``{variant: .usdc}``, the same prims) moved into the variant set on its default prim; time metadata set."""
    opened = {variant: Sdf.Layer.OpenAsAnonymous(str(path)) for variant, path in layers.items()}
    base = opened[DEFAULT_VARIANT]
    if not base.defaultPrim:
        raise RuntimeError(f"{layers[DEFAULT_VARIANT].name}: the exported layer has no default prim")
    root_path = Sdf.Path.absoluteRootPath.AppendChild(base.defaultPrim)
    specs = {variant: _specs(layer, root_path) for variant, layer in opened.items()}
    if len({frozenset(paths) for paths in specs.values()}) != 1:
        raise RuntimeError("the variants' exported layers hold different prims or properties; cannot compose them")
    props = {variant: [p for p in paths if p.IsPropertyPath()] for variant, paths in specs.items()}
    moving = [p for p in props[DEFAULT_VARIANT] if len({_value(opened[v], p) for v in VARIANTS}) > 1]

    layer = Sdf.Layer.CreateAnonymous(".usdc")
    layer.TransferContent(base)
    root = layer.GetPrimAtPath(root_path)
    variant_set = Sdf.VariantSetSpec(root, VARIANT_SET)
    for variant in VARIANTS:
        Sdf.VariantSpec(variant_set, variant)
        inside = root_path.AppendVariantSelection(VARIANT_SET, variant)
        for prop in moving:
            where = prop.ReplacePrefix(root_path, inside)
            Sdf.CreatePrimInLayer(layer, where.GetPrimPath())  # "over" specs down to the property's prim
            if not Sdf.CopySpec(opened[variant], prop, layer, where):
                raise RuntimeError(f"cannot copy {prop} of the {variant} animation into its variant")
    for prop in moving:  # a local opinion is stronger than a variant's: the moved ones must go
        owner = layer.GetPrimAtPath(prop.GetPrimPath())
        owner.RemoveProperty(owner.properties[prop.name])
    root.variantSetNameList.Prepend(VARIANT_SET)
    root.variantSelections[VARIANT_SET] = DEFAULT_VARIANT
    _orients_in_double(Sdf, layer)
    layer.timeCodesPerSecond = fps
    layer.framesPerSecond = fps
    layer.startTimeCode, layer.endTimeCode = float(first), float(last)
    layer.documentation = (
        f"{base.documentation or 'Blender'}; Canned Animations: variant set '{VARIANT_SET}' "
        f"({', '.join(VARIANTS)}), time code = frame at {fps:g} fps"
    )
    if not layer.Export(str(out)):
        raise RuntimeError(f"{out.name}: USD did not write the file")


#: Below this |x, y, z| (a turn of 2e-3 rad) a float32 w is 1 or one step from it; it is recomputed from x, y, z.
SMALL_TURN = 1e-3


def _orients_in_double(Sdf, layer) -> None:
    """Blender writes ``xformOp:orient`` as float32 quaternions: a small turn then stores w as exactly 1, and readers
    that build a rotation from it (``Gf.Rotation``) see none (a 2e-4 rad pitch read as 0). The same values as
    double quaternions keep the turn their x, y, z carry."""
    Gf = __import__(Sdf.__name__.rsplit(".", 1)[0] + ".Gf", fromlist=["Gf"])
    found = []
    layer.Traverse(Sdf.Path.absoluteRootPath, lambda path: found.append(path))
    for path in found:
        if not (path.IsPropertyPath() and path.name.endswith("xformOp:orient")):
            continue
        spec = layer.GetAttributeAtPath(path)
        if spec is None or spec.typeName != Sdf.ValueTypeNames.Quatf:
            continue
        samples = {t: layer.QueryTimeSample(path, t) for t in layer.ListTimeSamplesForPath(path)}
        default = spec.default if spec.HasDefaultValue() else None
        prim, variability = layer.GetPrimAtPath(path.GetPrimPath()), spec.variability
        prim.RemoveProperty(spec)  # a spec's type cannot change: a new one in its place
        spec = Sdf.AttributeSpec(prim, path.name, Sdf.ValueTypeNames.Quatd, variability)
        for t, q in samples.items():
            layer.SetTimeSample(path, t, _unit_double(Gf, q))
        if default is not None:
            spec.default = _unit_double(Gf, default)


def _unit_double(Gf, q):
    """A float32 quaternion as a unit double one whose real part is recomputed from the imaginary: readers take the
    angle as 2·acos(w), and a w rounded to 1 (or off by float32's step) would lose a small turn entirely."""
    v = Gf.Vec3d(q.GetImaginary())
    if v.GetLength() > SMALL_TURN:  # float32 keeps w well: the stored quaternion, normalised in double
        return Gf.Quatd(q).GetNormalized()
    return Gf.Quatd(math.copysign(math.sqrt(1.0 - v.GetLength() ** 2), q.GetReal()), v)


def _specs(layer, root_path) -> list:
    """The path of every spec under ``root_path`` (prims, properties and what they hold), in the layer's order."""
    found = []
    layer.Traverse(root_path, found.append)
    return found


def _value(layer, prop) -> tuple:
    """A hashable summary of a property's opinion: its type, default and every time sample."""
    spec = layer.GetPropertyAtPath(prop)
    default = spec.default if getattr(spec, "HasDefaultValue", lambda: False)() else None
    samples = tuple((t, _hashable(layer.QueryTimeSample(prop, t))) for t in layer.ListTimeSamplesForPath(prop))
    type_name = str(getattr(spec, "typeName", ""))
    return type_name, _hashable(default), samples


def _hashable(value):
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    try:
        hash(value)
        return value
    except TypeError:
        return repr(value)
