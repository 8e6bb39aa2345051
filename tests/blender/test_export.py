"""Exports read back by independent readers: the .blend reopened in Blender, the .fbx through assimp and Blender's FBX
importer, the .glb through Khronos gltf-validator and the test readers (tests/fixtures/readers.py, on the add-on's GLB
container). The glTF repairs on hand-made files are tested without Blender (tests/core/test_gltf_fixups.py).

The scene is the fixture shaped like a bake (tests/fixtures/baked_scene.py) so that these tests judge the exporters
alone; the CSV is the core's writer, read back here with numpy.
"""

from __future__ import annotations

import json
import math
import struct
from pathlib import Path

import numpy as np
import pytest

bpy = pytest.importorskip("bpy", reason="needs the bpy module (real Blender)")

from fixtures import baked_scene, readers  # noqa: E402

from canned_animations.blender import compat, export, guides  # noqa: E402
from canned_animations.formats.gltf import fixups  # noqa: E402
from canned_animations.formats.gltf.container import GlbError  # noqa: E402

pytestmark = pytest.mark.blender

#: Blender's own evaluation of the saved actions vs the CSV (keys are float32 in Blender).
BLEND_TOL = 1e-5
#: FBX and glTF values (float32 files, Euler round trip in FBX) vs the CSV.
FILE_TOL = 1e-4
#: Key times vs the CSV's times, seconds.
TIME_TOL = 1e-5
#: F-curves read with one foreach_get and numpy vs Blender's own FCurve.evaluate (float32 keys).
FCURVE_TOL = 1e-6
NAME = "demo"
NODE = NAME  # the fixture's avatar object; a real bake names it NAME_avatar
#: The fixture starts at frame 6, not 0, so that time offsets in the files show.
FIRST_FRAME = 6
VARIANTS = baked_scene.VARIANTS


def _scene_state(obj) -> dict:
    """Everything the exporters touch and must give back."""
    adt = obj.animation_data
    view_layer = bpy.context.view_layer
    slot = compat.get_action_slot(adt)  # None on 4.2 LTS, whose actions have no slots
    return {
        "selected": sorted(o.name for o in view_layer.objects if o.select_get()),
        "active": view_layer.objects.active.name if view_layer.objects.active else None,
        "action": adt.action.name if adt.action else None,
        "slot": slot.identifier if slot else None,
        "use_nla": adt.use_nla,
        "tracks": [
            (t.name, t.mute, t.is_solo, [(s.name, s.mute, s.action.name, s.frame_start, s.frame_end) for s in t.strips])
            for t in adt.nla_tracks
        ],
        "frame": bpy.context.scene.frame_current,
        "matrix": [tuple(row) for row in obj.matrix_basis],
        "filepath": bpy.data.filepath,
        "objects": sorted(o.name for o in bpy.data.objects),
        "actions": sorted(a.name for a in bpy.data.actions),
    }


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """Build the scene (with guides selected, to tempt the exporters), export all three formats and the CSVs."""
    from canned_animations.formats.samples_csv import write_csv

    out = tmp_path_factory.mktemp("export")
    samples = baked_scene.fake_samples(NAME, first=FIRST_FRAME)
    obj = baked_scene.build_baked_scene(samples, name=NAME, shape="cube")
    guides = baked_scene.add_guides()
    for g in guides:
        g.select_set(True)
    bpy.context.scene.frame_set(7)
    before = _scene_state(obj)
    paths = {
        "fbx": export.export_fbx(out / f"{NAME}.fbx", [obj, *guides]),
        "glb": export.export_glb(out / f"{NAME}.glb", [obj, *guides]),
        "blend": export.save_blend(out / f"{NAME}.blend"),
    }
    after = _scene_state(obj)
    for variant in VARIANTS:
        paths[variant] = write_csv(samples[variant], out / f"{NAME}.{variant}.csv")
    csv = {v: readers.read_samples_csv(paths[v]) for v in VARIANTS}
    return {"out": out, "paths": paths, "before": before, "after": after, "csv": csv}


def test_scene_is_unchanged_by_the_exports(exported):
    before, after = exported["before"], exported["after"]
    assert before == after
    assert before["action"] == f"{NAME}.interpolating"
    assert [t[0] for t in before["tracks"]] == ["canim.approximating"]


def test_no_temporary_files_are_left(exported):
    names = sorted(p.name for p in exported["out"].iterdir())
    assert names == sorted([f"{NAME}.blend", f"{NAME}.fbx", f"{NAME}.glb"] + [f"{NAME}.{v}.csv" for v in VARIANTS])


# --------------------------------------------------------------------------------------------------------------------
# .blend


def test_blend_reopened_actions_evaluate_to_the_csv(exported):
    bpy.ops.wm.open_mainfile(filepath=str(exported["paths"]["blend"]))
    obj = bpy.data.objects[NAME]
    assert obj.rotation_mode == "QUATERNION"
    assert obj.asset_data is not None
    scene = bpy.context.scene
    for variant in VARIANTS:
        action = bpy.data.actions[f"{NAME}.{variant}"]
        assert action.use_fake_user
        assert action.asset_data is not None, f"{action.name} is not an asset"
        preview = action.preview
        assert preview is not None and tuple(preview.image_size) == (export.PREVIEW_SIZE, export.PREVIEW_SIZE)
        pixels = np.array(preview.image_pixels_float[:]).reshape(export.PREVIEW_SIZE, export.PREVIEW_SIZE, 4)
        assert (pixels[..., :3].max(axis=2) > 0.5).sum() > 50, "the preview shows no drawn path"
        (slot,) = compat.action_slots(action) or (None,)  # 4.4+: the avatar's one slot; 4.2: no slots
        compat.assign_action(obj, action, slot=slot)
        csv = exported["csv"][variant]
        got = {"location": [], "rotation": [], "scale": []}
        for frame in csv["frame"].astype(int):
            scene.frame_set(int(frame))
            got["location"].append(tuple(obj.location))
            got["rotation"].append(tuple(obj.rotation_quaternion))
            got["scale"].append(tuple(obj.scale))
        for key, values in got.items():
            err = np.abs(np.array(values) - csv[key]).max()
            assert err < BLEND_TOL, f"{action.name} {key}: {err:.3g}"
    # the approximating action still sits on the muted track, as baked
    track = obj.animation_data.nla_tracks["canim.approximating"]
    assert track.mute and track.strips[0].action.name == f"{NAME}.approximating"


def test_blend_previews_differ_per_action(exported):
    a = export.preview_pixels(exported["csv"]["interpolating"]["location"])
    b = export.preview_pixels(exported["csv"]["approximating"]["location"])
    assert a.shape == (export.PREVIEW_SIZE, export.PREVIEW_SIZE, 4)
    assert np.abs(a - b).max() > 0.5


# --------------------------------------------------------------------------------------------------------------------
# .fbx


@pytest.fixture(scope="module")
def fbx_via_assimp(exported):
    if readers.assimp() is None:
        pytest.skip(f"assimp not found ({readers.INSTALL_HINT})")
    src = exported["paths"]["fbx"]
    return readers.load_gltf(readers.assimp_to_gltf(src, exported["out"].parent / "assimp" / "demo_fbx.gltf"))


def test_fbx_read_by_assimp_matches_the_csv(exported, fbx_via_assimp):
    doc, binary = fbx_via_assimp
    readers.check_y_up_channels(
        readers.animations(doc, binary),
        exported["csv"],
        "fbx/assimp",
        name=NAME,
        node=NODE,
        zero_start=True,
        tol=FILE_TOL,
    )


def test_fbx_has_only_the_avatar_upright_at_unit_scale(fbx_via_assimp):
    doc, _ = fbx_via_assimp
    meshes = [n["name"] for n in doc["nodes"] if "mesh" in n]
    assert meshes == [NAME], f"exported meshes: {meshes} (guides must never be exported)"
    for node in doc["nodes"]:
        # no root or pivot node carries the -90° X that an unbaked axis conversion leaves
        assert "matrix" not in node or np.allclose(node["matrix"], np.eye(4).ravel()), node
        if node["name"] != NAME:
            assert np.allclose(node.get("rotation", [0, 0, 0, 1]), [0, 0, 0, 1]), node
            assert np.allclose(node.get("scale", [1, 1, 1]), [1, 1, 1]), node
    # the mesh itself is the 1 m cube, in metres (a unit-scale slip would make it 0.01 or 100)
    mesh = doc["meshes"][0]["primitives"][0]
    extent = np.array(doc["accessors"][mesh["attributes"]["POSITION"]]["max"]) - np.array(
        doc["accessors"][mesh["attributes"]["POSITION"]]["min"]
    )
    assert np.allclose(extent, 1.0, atol=1e-5), extent


def test_fbx_reimported_into_blender_matches_the_csv(exported):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    # bake_space_transform on import too, so the values come back in Blender's Z-up space
    result = bpy.ops.import_scene.fbx(
        filepath=str(exported["paths"]["fbx"]), bake_space_transform=True, anim_offset=0.0
    )
    assert "FINISHED" in result
    assert [o.name for o in bpy.data.objects] == [NAME]
    obj = bpy.data.objects[NAME]
    # Blender's importer names each take's action "object|take"
    assert sorted(a.name for a in bpy.data.actions) == sorted(f"{NAME}|{NAME}.{v}" for v in VARIANTS)
    for variant in VARIANTS:
        action = bpy.data.actions[f"{NAME}|{NAME}.{variant}"]
        # 4.4+: the importer makes one slot per take; 4.5 names it "OBobject|take", which Blender does not pick itself
        (slot,) = compat.action_slots(action) or (None,)
        compat.assign_action(obj, action, slot=slot)
        csv = exported["csv"][variant]
        first = int(csv["frame"][0])
        loc, rot, scale = [], [], []
        for frame in csv["frame"].astype(int):
            bpy.context.scene.frame_set(frame - first)  # takes start at 0
            t, q, s = obj.matrix_basis.decompose()
            loc.append(tuple(t))
            rot.append(tuple(q))
            scale.append(tuple(s))
        assert np.abs(np.array(loc) - csv["location"]).max() < FILE_TOL
        assert readers.quat_error(np.array(rot), csv["rotation"]) < FILE_TOL
        assert np.abs(np.array(scale) - csv["scale"]).max() < FILE_TOL


# --------------------------------------------------------------------------------------------------------------------
# .glb


@pytest.fixture(scope="module")
def validator():
    if readers.gltf_validator_dir() is None:
        pytest.skip(f"gltf-validator (npm) or node not found ({readers.INSTALL_HINT})")


def test_glb_passes_the_khronos_validator(exported, validator):
    report = readers.validate_gltf(exported["paths"]["glb"])
    issues = report["issues"]
    assert issues["numErrors"] == 0, json.dumps(issues["messages"][:10], indent=1)
    assert report["info"]["animationCount"] == 2


def test_the_validator_catches_a_broken_glb(exported, validator, tmp_path):
    """So that the zero-errors test can fail: an accessor pointing past its buffer view must be reported."""
    doc, binary = readers.load_glb(exported["paths"]["glb"])
    doc["accessors"][0]["byteOffset"] = 1 << 20
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(binary), 0x004E4942) + binary
    broken = tmp_path / "broken.glb"
    broken.write_bytes(struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)
    assert readers.validate_gltf(broken)["issues"]["numErrors"] > 0


def test_glb_animations_match_the_csv(exported):
    doc, binary = readers.load_glb(exported["paths"]["glb"])
    assert [n.get("name") for n in doc["nodes"]] == [NAME], "only the avatar (guides must never be exported)"
    readers.check_y_up_channels(
        readers.animations(doc, binary),
        exported["csv"],
        "glb",
        name=NAME,
        node=NODE,
        zero_start=False,
        tol=FILE_TOL,
        time_tol=TIME_TOL,
    )


def test_glb_rotations_are_sign_continuous(exported):
    """The exporter canonicalises each sample (the fixture turns past 180°, so it flips); the file must not."""
    doc, binary = readers.load_glb(exported["paths"]["glb"])
    dots = readers.rotation_dots(readers.animations(doc, binary))
    assert sorted(name for name, _ in dots) == sorted(f"{NAME}.{v}" for v in VARIANTS)
    for key, d in dots.items():
        assert len(d) > 1 and d.min() >= 0.0, f"{key}: q -> -q between samples {np.flatnonzero(d < 0).tolist()}"


def test_glb_plays_the_interpolating_clip_first(exported):
    doc, _ = readers.load_glb(exported["paths"]["glb"])
    assert [a["name"] for a in doc["animations"]] == [f"{NAME}.{v}" for v in VARIANTS]


# --------------------------------------------------------------------------------------------------------------------
# Refusals


@pytest.fixture
def scene():
    samples = baked_scene.fake_samples(NAME, frames=5)
    return baked_scene.build_baked_scene(samples, name=NAME, shape="sphere")


@pytest.mark.parametrize("fmt", ["fbx", "glb", "blend"])
def test_an_existing_file_is_kept_unless_overwrite(scene, tmp_path, fmt):
    target = tmp_path / f"x.{fmt}"
    target.write_bytes(b"precious")

    def run(**kw):
        if fmt == "blend":
            return export.save_blend(target, **kw)
        return getattr(export, f"export_{fmt}")(target, [scene], **kw)

    with pytest.raises(FileExistsError):
        run()
    assert target.read_bytes() == b"precious"
    run(overwrite=True)
    assert target.read_bytes() != b"precious" and target.stat().st_size > 1000
    assert sorted(p.name for p in tmp_path.iterdir()) == [target.name]


def test_a_refused_glb_fixup_writes_nothing(scene, tmp_path, monkeypatch):
    def refuse(path):
        assert Path(path).read_bytes()[:4] == b"glTF"  # runs on the exporter's temporary file, before the rename
        raise GlbError(f"{path}: rotation output accessors[5]: sparse accessor; refusing")

    monkeypatch.setattr(fixups, "fix_glb", refuse)
    with pytest.raises(GlbError, match="refusing"):
        export.export_glb(tmp_path / "x.glb", [scene])
    assert list(tmp_path.iterdir()) == []


def test_guides_alone_are_refused_and_nothing_is_written(scene, tmp_path):
    guides = baked_scene.add_guides()
    for fn in (export.export_fbx, export.export_glb):
        with pytest.raises(ValueError, match="nothing to export"):
            fn(tmp_path / "g.out", guides)
    assert list(tmp_path.iterdir()) == []


def test_a_guide_is_left_out_by_its_mark_its_name_or_its_collection(scene):
    """guides.is_guide, the one rule of export and apply: a mesh in a collection named as the guides' (ours or not),
    one named so, a renamed key marker (its property) are guides; the avatar is not."""
    in_collection, named = baked_scene.add_guides()
    marker = bpy.data.objects.new("Moved", bpy.data.meshes.new("Moved"))
    marker[guides.MARKER_PROPERTY] = 0
    bpy.context.scene.collection.objects.link(marker)
    assert [guides.is_guide(o) for o in (in_collection, named, marker, scene)] == [True, True, True, False]
    assert export.exportable([in_collection, named, marker, scene]) == [scene]


def test_an_unanimated_mesh_gives_no_fbx(scene, tmp_path):
    mesh = bpy.data.meshes.new("still")
    still = bpy.data.objects.new("still", mesh)
    bpy.context.scene.collection.objects.link(still)
    with pytest.raises(ValueError, match="no action"):
        export.export_fbx(tmp_path / "still.fbx", [still])
    assert list(tmp_path.iterdir()) == []


def test_solo_and_tweak_state_survive_an_fbx_export(scene, tmp_path):
    adt = scene.animation_data
    extra = adt.nla_tracks.new()
    extra.name = "user.track"
    extra.strips.new("user.strip", 0, bpy.data.actions[f"{NAME}.approximating"])
    extra.is_solo = True
    bpy.context.scene.frame_set(3)
    before = _scene_state(scene)
    export.export_fbx(tmp_path / "solo.fbx", [scene])
    assert _scene_state(scene) == before
    assert adt.nla_tracks["user.track"].is_solo


# --------------------------------------------------------------------------------------------------------------------
# Reading F-curves for the asset previews


def _evaluated(fcurve, frames) -> np.ndarray:
    return np.array([fcurve.evaluate(f) for f in frames])


def test_action_locations_of_a_sampled_bake_are_blenders_evaluation(scene):
    for variant in VARIANTS:
        action = bpy.data.actions[f"{NAME}.{variant}"]
        start, end = action.frame_range
        frames = np.arange(math.floor(start), math.ceil(end) + 1, dtype=float)
        locations = export.action_locations(action)
        assert locations.shape == (len(frames), 3)
        fcurves = {fc.array_index: fc for fc in compat.action_fcurves(action) if fc.data_path == "location"}
        assert sorted(fcurves) == [0, 1, 2]
        between = np.linspace(start - 2.0, end + 2.0, 41)  # between the keys and beyond both ends too
        for index, fc in fcurves.items():
            np.testing.assert_allclose(locations[:, index], _evaluated(fc, frames), atol=FCURVE_TOL)
            np.testing.assert_allclose(export.fcurve_values(fc, between), _evaluated(fc, between), atol=FCURVE_TOL)


def test_fcurve_values_follow_blender_for_every_kind_of_curve(scene):
    target = bpy.data.objects.new("keyed", None)
    bpy.context.scene.collection.objects.link(target)
    for frame, x in ((1, 0.0), (4, 2.0), (9, -1.0), (12, 0.5)):
        target.location.x = x
        target.keyframe_insert("location", index=0, frame=frame)
    (fc,) = [f for f in compat.action_fcurves(target.animation_data.action, target) if f.data_path == "location"]
    frames = np.linspace(-1.0, 14.0, 61)
    points = fc.keyframe_points
    for kinds in (
        ["BEZIER"] * 4,
        ["LINEAR"] * 4,
        ["LINEAR", "CONSTANT", "LINEAR", "BEZIER"],
        ["LINEAR"] * 3 + ["BEZIER"],
    ):
        for point, kind in zip(points, kinds, strict=True):
            point.interpolation = kind
        np.testing.assert_allclose(export.fcurve_values(fc, frames), _evaluated(fc, frames), atol=FCURVE_TOL)
    fc.extrapolation = "LINEAR"
    np.testing.assert_allclose(export.fcurve_values(fc, frames), _evaluated(fc, frames), atol=FCURVE_TOL)
    fc.extrapolation = "CONSTANT"
    fc.modifiers.new("NOISE")
    np.testing.assert_allclose(export.fcurve_values(fc, frames), _evaluated(fc, frames), atol=FCURVE_TOL)
    missing = export.action_locations(target.animation_data.action, frames, default=(5.0, 6.0, 7.0))
    np.testing.assert_array_equal(missing[:, 1:], np.tile([6.0, 7.0], (len(frames), 1)))
