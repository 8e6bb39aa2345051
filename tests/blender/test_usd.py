"""The USD export (issue 14, item 2) read back by an independent reader: Pixar's usd-core (PyPI), in a process of its
own, without Blender (the writer composes with the USD bindings Blender ships, a different build).

Every shipped preset (and two fractional rates) is baked as bake_preset.py bakes it and exported to one ``NAME.usdc``;
the reader opens each, selects each variant of the variant set ``animation`` and reads the avatar's local transform at
every time code from start to end. It equals the core's ``sample()`` (location, rotation, scale composed as
translate * rotate * scale) within 1e-5 (USD's own matrix of a float32 quaternion is good to ~4e-6; the values the
file holds, within 1e-6), and the stage says metres, Z up, time codes per second = fps and the bake's frame range.
Also: the scene is given back as it was, nothing but the file is written, a file cut short never gets the final name,
and bake_preset.py's ``--formats usd`` refuses what it cannot do (exit 2, nothing written).
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

bpy = pytest.importorskip("bpy", reason="needs the bpy module (real Blender)")
if importlib.util.find_spec("pxr") is None:  # not imported here: the reader runs it in its own process
    pytest.skip("needs Pixar's usd-core as the independent reader (pip install usd-core)", allow_module_level=True)

import bake_preset  # noqa: E402
from fixtures import baked_scene  # noqa: E402

from canned_animations.blender import bake, compat, usd_export  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.core import motion, rotations  # noqa: E402
from canned_animations.core.fileio import IncompleteFile  # noqa: E402
from canned_animations.formats.usd_check import check_usdc  # noqa: E402

pytestmark = pytest.mark.blender

REPO = Path(__file__).resolve().parents[2]
BAKE_PRESET = REPO / "blender_scripts" / "bake_preset.py"
#: Transform matrix entries as USD evaluates them (metres): its matrix of a float32 quaternion is good to ~4e-6.
TOL = 1e-5
#: The values the file holds (float32 quaternion and scale, double translation of float32 keys) vs the core.
VALUE_TOL = 1e-6
VARIANTS = core_animation.VARIANTS
SHIPPED = core_animation.preset_files(core_animation.shipped_presets_dir())
#: Fractional rates (bases 0.96 and 1.001): Blender writes fps / fps_base with the base in float32.
RATES = (12.5, 29.97)

#: Run by the reader process (usd-core): every file's stage metadata, and per variant the local transform of every
#: Xform prim under the default prim at every time code; also the variant chosen through a reference, as a pipeline
#: would pick it.
READER = textwrap.dedent(
    """
    import json, math, sys
    from pxr import Sdf, Usd, UsdGeom
    import pxr

    def matrices(stage, prim, codes):
        xf = UsdGeom.Xformable(prim)
        out = []
        for code in codes:
            m = xf.GetLocalTransformation(Usd.TimeCode(code))
            m = m[0] if isinstance(m, tuple) else m
            out.append([[m[r][c] for c in range(4)] for r in range(4)])
        return out

    def plain(value):
        if hasattr(value, "GetReal"):  # a quaternion: w, x, y, z
            return [value.GetReal(), *value.GetImaginary()]
        return list(value)

    def ops(prim, codes):
        ordered = UsdGeom.Xformable(prim).GetOrderedXformOps()
        ordered = ordered[0] if isinstance(ordered, tuple) else ordered
        return {op.GetOpName(): [plain(op.Get(Usd.TimeCode(code))) for code in codes] for op in ordered}

    result = {"version": list(Usd.GetVersion()), "module": pxr.__file__, "files": {}}
    for path in sys.argv[1:]:
        stage = Usd.Stage.Open(path)
        layer = stage.GetRootLayer()
        root = stage.GetDefaultPrim()
        start, end = stage.GetStartTimeCode(), stage.GetEndTimeCode()
        codes = list(range(int(math.floor(start)), int(math.ceil(end)) + 1))
        vset = root.GetVariantSets().GetVariantSet("animation")
        info = {
            "timeCodesPerSecond": stage.GetTimeCodesPerSecond(), "framesPerSecond": stage.GetFramesPerSecond(),
            "start": start, "end": end, "upAxis": UsdGeom.GetStageUpAxis(stage),
            "metersPerUnit": UsdGeom.GetStageMetersPerUnit(stage), "defaultPrim": str(root.GetPath()),
            "variantSets": list(root.GetVariantSets().GetNames()), "variants": vset.GetVariantNames(),
            "selected": vset.GetVariantSelection(), "prims": [str(p.GetPath()) for p in stage.Traverse()],
            "root_world": [list(r) for r in UsdGeom.Xformable(root).ComputeLocalToWorldTransform(0)],
            "transforms": {},
        }
        stage.SetEditTarget(stage.GetSessionLayer())
        for variant in vset.GetVariantNames():
            vset.SetVariantSelection(variant)
            info["transforms"][variant] = {
                p.GetName(): matrices(stage, p, codes) for p in root.GetChildren() if p.IsA(UsdGeom.Xformable)
            }
            info.setdefault("ops", {})[variant] = {
                p.GetName(): ops(p, codes) for p in root.GetChildren() if p.IsA(UsdGeom.Xformable)
            }
        # A pipeline's use: reference the asset, pick the take on the referencing prim. (At the asset's rate: a
        # reference from a stage of another rate is retimed by USD, so that seconds stay seconds.)
        scene = Usd.Stage.CreateInMemory()
        scene.SetTimeCodesPerSecond(stage.GetTimeCodesPerSecond())
        shot = scene.DefinePrim("/shot/asset")
        shot.GetReferences().AddReference(path)
        shot.GetVariantSets().GetVariantSet("animation").SetVariantSelection("approximating")
        info["referenced"] = {
            p.GetName(): matrices(scene, p, codes) for p in shot.GetChildren() if p.IsA(UsdGeom.Xformable)
        }
        result["files"][path] = info
    print(json.dumps(result))
    """
)


def read_back(paths: list[Path]) -> dict:
    """What usd-core reads from ``paths``, in a fresh interpreter (no bpy, nothing of Blender's USD)."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PXR_", "PYTHONPATH"))}
    proc = subprocess.run(
        [sys.executable, "-c", READER, *map(str, paths)], capture_output=True, text=True, timeout=300, env=env
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout)


def expected_matrices(samples) -> np.ndarray:
    """``(n, 4, 4)`` in USD's row-vector convention (translation in the last row): (T R S) transposed."""
    m = np.zeros((len(samples.frame), 4, 4))
    m[:, :3, :3] = rotations.to_matrix(samples.rotation) * samples.scale[:, None, :]
    m[:, :3, 3] = samples.location
    m[:, 3, 3] = 1.0
    return np.swapaxes(m, 1, 2)


def _rate_preset(fps: float) -> core_animation.Animation:
    return core_animation.from_dict(
        {
            "format": "canned-animation",
            "version": 1,
            "name": f"rate_{str(fps).replace('.', '_')}",
            "fps": fps,
            "avatar": {"shape": "sphere", "size": 0.5},
            "keys": [
                {"time": 0.0, "location": [0.0, 0.0, 0.0]},
                {"time": 1.1, "location": [2.0, 1.0, 0.5], "rotation": {"euler": [0.0, 0.0, 90.0]}},
                {"time": 2.6, "location": [4, -1, 1], "rotation": {"euler": [30, 0, 200]}, "scale": [1, 2, 1]},
            ],
        },
        source=f"{fps} fps",
    )


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """Bake each preset in a fresh file (as bake_preset.py does) and export its USD; read them all back at once."""
    out = tmp_path_factory.mktemp("usd")
    animations = [core_animation.load(p) for p in SHIPPED] + [_rate_preset(fps) for fps in RATES]
    files = {}
    for anim in animations:
        bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
        compiled = motion.compile(anim)
        baked = bake.bake_animation(compiled)
        path = usd_export.export_usd(
            out / f"{anim.name}.usdc", [baked.object], fps=anim.fps, frame_range=baked.frame_range
        )
        files[anim.name] = (anim, baked.samples, path)
    data = read_back([path for _, _, path in files.values()])
    return out, files, data


def test_the_reader_is_usd_core_not_blenders_usd(exported):
    """The reader is usd-core from PyPI, in its own process: never inside the bpy package. Where Blender ships its own
    USD bindings (5.x), the writer used those, so reader and writer are different builds; the 4.2 wheel has none and
    both are usd-core (still an independent reader: the file is opened fresh, without bpy)."""
    _, _, data = exported
    assert "bpy" not in Path(data["module"]).parts, data["module"]
    writer = Path(sys.modules["pxr"].__file__)
    if "bpy" in writer.parts:  # Blender's own bindings wrote the file
        assert Path(data["module"]) != writer


def test_every_preset_is_one_file_and_nothing_else_is_written(exported):
    out, files, _ = exported
    assert sorted(p.name for p in out.iterdir()) == sorted(f"{name}.usdc" for name in files)  # no textures/, no tmp
    for _, _, path in files.values():
        check_usdc(path)
        assert path.read_bytes().startswith(b"PXR-USDC")
        assert path.stat().st_mode & 0o777 == 0o666 & ~_umask()  # as a plain open() makes it, not USD's 0600


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def test_stage_metadata_metres_z_up_fps_and_the_frame_range(exported):
    _, files, data = exported
    for name, (anim, samples, path) in files.items():
        info = data["files"][str(path)]
        frames = samples["interpolating"].frame
        assert info["timeCodesPerSecond"] == anim.fps, name  # exact, also at 12.5 and 29.97
        assert info["framesPerSecond"] == anim.fps, name
        assert (info["start"], info["end"]) == (frames[0], frames[-1]), name
        assert info["upAxis"] == "Z" and info["metersPerUnit"] == 1.0, name
        assert info["defaultPrim"] == "/root" and info["variantSets"] == ["animation"], name
        assert sorted(info["variants"]) == sorted(VARIANTS) and info["selected"] == "interpolating", name
        assert np.allclose(info["root_world"], np.eye(4)), name
        assert [p for p in info["prims"] if "CANIM" in p] == [], name


def test_each_variant_equals_the_core_samples_at_every_frame(exported):
    _, files, data = exported
    errors = {}
    for name, (anim, samples, path) in files.items():
        info = data["files"][str(path)]
        for variant in VARIANTS:
            (got,) = (np.array(m) for prim, m in info["transforms"][variant].items() if prim == f"{name}_avatar")
            want = expected_matrices(motion.sample(anim)[variant])
            assert np.array_equal(samples[variant].frame, np.arange(info["start"], info["end"] + 1)), name
            assert got.shape == want.shape, (name, variant, got.shape, want.shape)
            errors[f"{name}.{variant}"] = float(np.abs(got - want).max())
    print("max |USD - core| per preset and variant:", json.dumps(errors, indent=1))
    assert max(errors.values()) <= TOL, {k: v for k, v in errors.items() if v > TOL}


def test_the_file_holds_the_samples_as_float32_translate_orient_scale(exported):
    """The xformOps themselves (what the file stores, before USD's matrix arithmetic): translate, orient (wxyz, sign
    free), scale, equal to the core's samples to float32 precision."""
    _, files, data = exported
    for name, (anim, _samples, path) in files.items():
        for variant in VARIANTS:
            ops = data["files"][str(path)]["ops"][variant][f"{name}_avatar"]
            if list(ops) != ["xformOp:translate", "xformOp:orient", "xformOp:scale"]:
                pytest.skip(f"this Blender writes {list(ops)}: its USD exporter has no xform_op_mode TOS")
            want = motion.sample(anim)[variant]
            quats = np.array(ops["xformOp:orient"])
            quats *= np.sign(np.sum(quats * want.rotation, axis=1))[:, None]
            errors = [
                np.abs(np.array(ops["xformOp:translate"]) - want.location).max(),
                np.abs(quats - want.rotation).max(),
                np.abs(np.array(ops["xformOp:scale"]) - want.scale).max(),
            ]
            assert max(errors) <= VALUE_TOL, (name, variant, errors)


def test_the_variants_differ_and_a_reference_picks_one(exported):
    """Both takes are really in the file (the presets' two animations differ), and a referencing prim's variant
    selection reaches the avatar."""
    _, files, data = exported
    for name, (_anim, samples, path) in files.items():
        info = data["files"][str(path)]
        mine = {v: np.array(info["transforms"][v][f"{name}_avatar"]) for v in VARIANTS}
        differs = not np.allclose(samples["interpolating"].location, samples["approximating"].location, atol=1e-4)
        assert differs == (not np.allclose(mine["interpolating"], mine["approximating"], atol=1e-4)), name
        assert np.allclose(info["referenced"][f"{name}_avatar"], mine["approximating"], atol=1e-12), name


# --------------------------------------------------------------------------------------------------------------------
# The scene, the file's atomicity, the refusals


def _state(obj) -> dict:
    adt = obj.animation_data
    view_layer = bpy.context.view_layer
    scene = bpy.context.scene
    slot = compat.get_action_slot(adt)
    return {
        "selected": sorted(o.name for o in view_layer.objects if o.select_get()),
        "active": view_layer.objects.active.name if view_layer.objects.active else None,
        "action": adt.action.name,
        "slot": slot.identifier if slot else None,
        "use_nla": adt.use_nla,
        "tracks": [(t.name, t.mute, [(s.name, s.action.name) for s in t.strips]) for t in adt.nla_tracks],
        "frames": (scene.frame_start, scene.frame_end, scene.frame_current),
        "matrix": [tuple(row) for row in obj.matrix_basis],
    }


@pytest.fixture
def fixture_scene():
    """The test_export fixture: a scene shaped like a bake, starting at frame 6, with guides selected."""
    samples = baked_scene.fake_samples("demo", first=6)
    obj = baked_scene.build_baked_scene(samples, name="demo")
    for action in (obj.animation_data.action, obj.animation_data.nla_tracks[0].strips[0].action):
        action[bake.VARIANT_PROPERTY] = action.name.rpartition(".")[2]
    guides = baked_scene.add_guides()
    for g in guides:
        g.select_set(True)
    bpy.context.view_layer.objects.active = guides[0]
    bpy.context.scene.frame_set(9)
    return obj, guides, samples


def test_the_scene_is_given_back_and_guides_stay_out(tmp_path, fixture_scene):
    obj, guides, samples = fixture_scene
    before = _state(obj)
    path = usd_export.export_usd(tmp_path / "demo.usdc", [obj, *guides], frame_range=(2, 60))
    assert _state(obj) == before
    info = read_back([path])["files"][str(path)]
    assert [p for p in info["prims"] if "guides" in p or "path_marker" in p] == []
    assert (info["start"], info["end"]) == (2, 60)
    codes = np.arange(2, 61)
    for variant in VARIANTS:  # outside the keys the action holds its ends (Blender's constant extrapolation)
        s = samples[variant]
        index = np.clip(codes - s.frame[0], 0, len(s.frame) - 1)
        want = expected_matrices(_take(s, index))
        got = np.array(info["transforms"][variant]["demo"])
        assert np.abs(got - want).max() <= TOL, variant


def _take(samples, index):
    return baked_scene.Samples(
        name=samples.name,
        variant=samples.variant,
        fps=samples.fps,
        frame=samples.frame[index],
        time=samples.time[index],
        location=samples.location[index],
        rotation=samples.rotation[index],
        scale=samples.scale[index],
    )


def test_an_object_without_both_animations_is_refused(tmp_path, fixture_scene):
    obj, _, _ = fixture_scene
    del obj.animation_data.nla_tracks[0].strips[0].action[bake.VARIANT_PROPERTY]
    with pytest.raises(ValueError, match="no baked approximating action"):
        usd_export.export_usd(tmp_path / "demo.usdc", [obj])
    assert list(tmp_path.iterdir()) == []


def test_an_existing_file_stays_without_overwrite_and_a_short_write_never_gets_the_name(
    tmp_path, fixture_scene, monkeypatch
):
    obj, _, _ = fixture_scene
    target = tmp_path / "demo.usdc"
    target.write_bytes(b"mine")
    with pytest.raises(FileExistsError):
        usd_export.export_usd(target, [obj])
    assert target.read_bytes() == b"mine"

    real = usd_export.compose

    def cut_short(Sdf, layers, out, **kwargs):  # as a full disk would leave it: USD "succeeded", the tail is gone
        real(Sdf, layers, out, **kwargs)
        out.write_bytes(out.read_bytes()[:-100])

    monkeypatch.setattr(usd_export, "compose", cut_short)
    with pytest.raises(IncompleteFile, match="incomplete"):
        usd_export.export_usd(target, [obj], overwrite=True)
    assert target.read_bytes() == b"mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demo.usdc"]  # no temporaries, no variant layers

    monkeypatch.setattr(usd_export, "compose", real)
    usd_export.export_usd(target, [obj], overwrite=True)
    check_usdc(target)


def test_check_usdc_refuses_every_cut_and_junk(exported):
    _, files, _ = exported
    data = files["bouncing_ball"][2].read_bytes()
    for cut in (0, 8, 60, 88, len(data) // 2, len(data) - 200, len(data) - 1):
        broken = files["bouncing_ball"][2].with_name("cut.usdc")
        broken.write_bytes(data[:cut])
        with pytest.raises(ValueError):
            check_usdc(broken)
        broken.unlink()
    junk = files["bouncing_ball"][2].with_name("junk.usdc")
    junk.write_bytes(b"#usda 1.0\n" + b"x" * 200)
    with pytest.raises(ValueError, match="PXR-USDC"):
        check_usdc(junk)
    junk.unlink()


def test_a_missing_exporter_or_pxr_is_bad_input_naming_what_to_install(monkeypatch, tmp_path):
    preset = SHIPPED[0]
    argv = [str(preset), "--out-dir", str(tmp_path / "out"), "--formats", "csv,usd"]
    assert bake_preset.build_parser().parse_args(argv).formats == ("csv", "usd")

    monkeypatch.setattr(usd_export, "pxr_source", lambda: None)
    with pytest.raises(bake_preset.BadInput, match=r"--formats: usd: .*pxr.*pip install usd-core"):
        bake_preset.build_parser().parse_args(argv)
    monkeypatch.setattr(usd_export, "has_exporter", lambda: False)
    with pytest.raises(bake_preset.BadInput, match=r"--formats: usd: .*built without USD"):
        bake_preset.build_parser().parse_args(argv)
    assert bake_preset.main(argv) == bake_preset.EXIT_BAD_INPUT
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
@pytest.mark.parametrize("free_kib", (8, 48, 80))  # below the first layer, between the two layers, below the file
def test_a_full_disk_leaves_no_usd_file_or_temporary_and_keeps_a_good_one(tmp_path, free_kib):
    """Blender's USD exporter reports success after a short write; the whole-file check of each layer and of the
    file stops it: exit 1, one line naming NAME.usdc and the full disk, nothing left, an earlier good file kept."""
    from fixtures import faults

    preset = REPO / "presets" / "bouncing_ball.json"
    try:
        with faults.tmpfs(tmp_path / "disk", 1024 * faults.KIB) as disk:
            out = disk / "out"
            proc = faults.bake([preset], out, "--formats", "usd")  # a good file first (about 40 KiB)
            assert proc.returncode == 0, proc.stderr[-3000:]
            good = (out / "bouncing_ball.usdc").read_bytes()
            faults.fill(disk, free_kib * faults.KIB)
            proc = faults.bake([preset], out, "--formats", "usd", "--force")
            assert proc.returncode == 1, proc.stderr[-3000:]
            line = faults.last_line(proc.stderr)
            assert line.startswith(f"bake_preset.py: failed: {out / 'bouncing_ball.usdc'}: "), line
            assert "no space left on device" in line, line
            assert sorted(p.name for p in out.iterdir()) == ["bouncing_ball.usdc"]  # no temporary, no layer
            assert (out / "bouncing_ball.usdc").read_bytes() == good
    except faults.DiskUnavailable as exc:
        pytest.skip(f"no small file system to fill: {exc}")


@pytest.mark.slow
def test_bake_preset_formats_usd_end_to_end(tmp_path):
    """The script writes NAME.usdc only, refuses to replace it without --force (exit 2, file untouched), replaces it
    with --force, and lists usd among the valid formats when given an unknown one."""
    preset = REPO / "presets" / "pendulum.json"
    out = tmp_path / "out"

    def run(*args):
        cmd = [sys.executable, str(BAKE_PRESET), str(preset), "--out-dir", str(out), *args]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=REPO)

    proc = run("--formats", "usd")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert sorted(p.name for p in out.iterdir()) == ["pendulum.usdc"]
    assert "pendulum usd " in proc.stdout
    before = (out / "pendulum.usdc").stat().st_mtime_ns
    again = run("--formats", "usd,csv")
    assert again.returncode == 2 and "pendulum.usdc: output: exists; pass --force" in again.stderr
    assert sorted(p.name for p in out.iterdir()) == ["pendulum.usdc"]
    assert (out / "pendulum.usdc").stat().st_mtime_ns == before
    assert run("--formats", "usd", "--force").returncode == 0
    check_usdc(out / "pendulum.usdc")
    unknown = run("--formats", "usdz")
    assert unknown.returncode == 2 and "choose from" in unknown.stderr and ",usd," in unknown.stderr
