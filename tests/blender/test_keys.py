"""Bulk key writing (canned_animations.blender.keys / compat) checked against Blender's own evaluation."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from canned_animations.blender import compat, keys  # noqa: E402

REPO = Path(__file__).resolve().parents[2]

# Blender stores keys as float32 and evaluates F-curves in float: this is what it reproduces of float64 input.
BLENDER_TOL = 1e-5
# Handle x positions are float32 frames; a third of a piece must survive that rounding.
FRAME_TOL = 1e-4
FPS = 24


@dataclass(frozen=True)
class Chain:
    """The duck type ``keys.curve_channel`` takes (``core.splines.CubicBezierChain`` in the add-on)."""

    times: np.ndarray
    control_points: np.ndarray

    def evaluate(self, t):
        t = np.asarray(t, dtype=np.float64)
        k = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.control_points) - 1)
        u = (t - self.times[k]) / (self.times[k + 1] - self.times[k])
        basis = np.stack([(1 - u) ** 3, 3 * u * (1 - u) ** 2, 3 * u**2 * (1 - u), u**3], axis=-1)
        return np.einsum("mi,mid->md", basis, self.control_points[k])


@dataclass(frozen=True)
class Samples:
    frame: np.ndarray
    location: np.ndarray
    rotation: np.ndarray
    scale: np.ndarray


def smooth_curves(rng, t, d, *, amplitude=1.0, offset=0.0):
    """``d`` random smooth functions of ``t`` (sums of a few sines), shape (len(t), d)."""
    freq = rng.uniform(0.2, 1.5, size=(3, d))
    phase = rng.uniform(0, 2 * np.pi, size=(3, d))
    amp = rng.uniform(0.2, 1.0, size=(3, d)) * amplitude
    return offset + np.einsum("kd,mkd->md", amp, np.sin(t[:, None, None] * freq + phase))


def random_samples(rng, frames):
    t = np.asarray(frames, dtype=np.float64) / FPS
    quat = smooth_curves(rng, t, 4, amplitude=0.6)
    quat[:, 0] += 1.5  # keeps w away from 0, so the normalised series is smooth and sign-continuous
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    return Samples(
        frame=np.asarray(frames),
        location=smooth_curves(rng, t, 3, amplitude=2.0),
        rotation=quat,
        scale=smooth_curves(rng, t, 3, amplitude=0.3, offset=1.0),
    )


def random_chain(rng, n_pieces, *, t0=0.0):
    """A C1 chain like a spline through random keys: non-uniform piece durations, realistic speeds (~1 m/s)."""
    times = t0 + np.concatenate([[0.0], np.cumsum(rng.uniform(0.2, 1.6, n_pieces))])
    points = rng.normal(size=(n_pieces + 1, 3))
    velocity = rng.normal(size=(n_pieces + 1, 3))
    dt = np.diff(times)[:, None]
    cps = np.stack(
        [points[:-1], points[:-1] + velocity[:-1] * dt / 3, points[1:] - velocity[1:] * dt / 3, points[1:]], axis=1
    )
    return Chain(times=times, control_points=cps)


def matrix_trs(location, quat, scale):
    """4x4 matrix of translation @ rotation (wxyz, normalised here as Blender does) @ scale."""
    w, x, y, z = quat / np.linalg.norm(quat)
    rot = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    m = np.eye(4)
    m[:3, :3] = rot * scale
    m[:3, 3] = location
    return m


def set_time(scene, frame):
    whole = int(np.floor(frame))
    scene.frame_set(whole, subframe=float(frame - whole))


def keyframe_total(action, obj):
    return sum(len(fc.keyframe_points) for fc in compat.action_fcurves(action, obj))


def fcurve_map(action, obj):
    return {(fc.data_path, fc.array_index): fc for fc in compat.action_fcurves(action, obj)}


def test_sampled_keys_reproduce_every_frame(scene, new_object):
    rng = np.random.default_rng(1)
    obj = new_object()
    samples = random_samples(rng, np.arange(1, 121))
    action = compat.new_action("sampled")
    written = keys.write_samples(action, obj, samples, fps=FPS)
    compat.assign_action(obj, action)
    assert written == 120 * 10
    assert keyframe_total(action, obj) == written
    for i, frame in enumerate(samples.frame):
        scene.frame_set(int(frame))
        np.testing.assert_allclose(obj.location, samples.location[i], atol=BLENDER_TOL, rtol=0)
        np.testing.assert_allclose(obj.rotation_quaternion, samples.rotation[i], atol=BLENDER_TOL, rtol=0)
        np.testing.assert_allclose(obj.scale, samples.scale[i], atol=BLENDER_TOL, rtol=0)
        expected = matrix_trs(samples.location[i], samples.rotation[i], samples.scale[i])
        np.testing.assert_allclose(np.array(obj.matrix_world), expected, atol=BLENDER_TOL, rtol=0)


def test_sampled_keys_at_fractional_frames(scene, new_object):
    rng = np.random.default_rng(2)
    obj = new_object()
    frames = 3.0 + np.cumsum(rng.uniform(0.25, 1.75, 80))  # float frames, non-uniform
    values = smooth_curves(rng, frames / FPS, 3, amplitude=2.0)
    action = compat.new_action("fractional")
    assert keys.write_sampled(action, obj, "location", frames, values) == 80 * 3
    compat.assign_action(obj, action)
    for frame, value in zip(frames, values, strict=True):
        set_time(scene, frame)
        np.testing.assert_allclose(obj.location, value, atol=BLENDER_TOL, rtol=0)
    for fc in compat.action_fcurves(action, obj):
        assert {k.interpolation for k in fc.keyframe_points} == {"LINEAR"}
        # Halfway between keys LINEAR means the mean of the two values.
        x = np.array([k.co[0] for k in fc.keyframe_points[:2]])
        mid = values[:2, fc.array_index].mean()
        assert abs(fc.evaluate(x.mean()) - mid) < BLENDER_TOL


def test_a_single_key_holds_its_value(scene, new_object):
    obj = new_object()
    action = compat.new_action("single")
    assert keys.write_sampled(action, obj, "scale", np.array([7]), np.array([[1.5, 2.0, 0.5]])) == 3
    compat.assign_action(obj, action)
    for frame in (1, 7, 30):
        scene.frame_set(frame)
        np.testing.assert_allclose(obj.scale, (1.5, 2.0, 0.5), atol=BLENDER_TOL, rtol=0)


@pytest.mark.parametrize("t0", [0.0, 2.5])
def test_exact_bezier_keys_reproduce_the_chain(scene, new_object, t0):
    rng = np.random.default_rng(3)
    obj = new_object()
    chain = random_chain(rng, 9, t0=t0)
    assert np.ptp(np.diff(chain.times)) > 0.5  # the piece durations really differ
    action = compat.new_action("exact")
    assert keys.write_native(action, obj, "location", keys.curve_channel(chain), FPS, group=keys.GROUP) == 10 * 3
    compat.assign_action(obj, action)
    curves = fcurve_map(action, obj)
    frames = np.linspace(chain.times[0] * FPS, chain.times[-1] * FPS, 1501)
    # Blender receives the frame as a float32; compare with the chain at that very time.
    frames = frames.astype(np.float32).astype(np.float64)
    expected = chain.evaluate(frames / FPS)
    got = np.array([[curves["location", j].evaluate(f) for j in range(3)] for f in frames])
    np.testing.assert_allclose(got, expected, atol=BLENDER_TOL, rtol=0)
    for f, value in zip(frames[::7], expected[::7], strict=True):
        set_time(scene, f)
        np.testing.assert_allclose(obj.location, value, atol=BLENDER_TOL, rtol=0)


def test_exact_keys_have_handles_at_thirds(scene, new_object):
    rng = np.random.default_rng(4)
    obj = new_object()
    chain = random_chain(rng, 6)
    action = compat.new_action("handles")
    keys.write_native(action, obj, "location", keys.curve_channel(chain), FPS)
    frames = chain.times * FPS
    for j, fc in enumerate(sorted(compat.action_fcurves(action, obj), key=lambda fc: fc.array_index)):
        points = fc.keyframe_points
        assert len(points) == len(frames)
        co = np.array([k.co for k in points])
        left = np.array([k.handle_left for k in points])
        right = np.array([k.handle_right for k in points])
        np.testing.assert_allclose(co[:, 0], frames, atol=FRAME_TOL, rtol=0)
        np.testing.assert_allclose(co[:-1, 1], chain.control_points[:, 0, j], atol=BLENDER_TOL, rtol=0)
        np.testing.assert_allclose(right[:-1, 1], chain.control_points[:, 1, j], atol=BLENDER_TOL, rtol=0)
        np.testing.assert_allclose(left[1:, 1], chain.control_points[:, 2, j], atol=BLENDER_TOL, rtol=0)
        np.testing.assert_allclose(right[:-1, 0], frames[:-1] + np.diff(frames) / 3, atol=FRAME_TOL, rtol=0)
        np.testing.assert_allclose(left[1:, 0], frames[1:] - np.diff(frames) / 3, atol=FRAME_TOL, rtol=0)
        assert {k.interpolation for k in points} == {"BEZIER"}
        # the chain is C1: every key is smooth, so ALIGNED (editing keeps it smooth); corners would be FREE
        assert {k.handle_left_type for k in points} | {k.handle_right_type for k in points} == {"ALIGNED"}


def test_fcurve_update_keeps_the_exact_keys(scene, new_object):
    """Someone (Blender's UI, another add-on) calling fcurve.update() must not move the exact keys: the keys stay, the
    ALIGNED handles Blender re-aligns move by float rounding (a few ulp) and the curve still is the chain."""
    rng = np.random.default_rng(5)
    obj = new_object()
    action = compat.new_action("update")
    chain = random_chain(rng, 5)
    keys.write_native(action, obj, "location", keys.curve_channel(chain), FPS)

    def snapshot():
        return np.array(
            [
                [(*k.co, *k.handle_left, *k.handle_right) for k in fc.keyframe_points]
                for fc in compat.action_fcurves(action)
            ]
        )

    before = snapshot()
    for fc in compat.action_fcurves(action):
        fc.update()
    after = snapshot()
    np.testing.assert_array_equal(after[:, :, :2], before[:, :, :2])
    np.testing.assert_allclose(after, before, rtol=0, atol=4 * np.spacing(np.float32(np.abs(before).max())))
    curves = fcurve_map(action, obj)
    frames = np.linspace(chain.times[0] * FPS, chain.times[-1] * FPS, 501).astype(np.float32).astype(np.float64)
    got = np.array([[curves["location", j].evaluate(f) for j in range(3)] for f in frames])
    np.testing.assert_allclose(got, chain.evaluate(frames / FPS), atol=BLENDER_TOL, rtol=0)


def test_exact_mode_write_samples(scene, new_object):
    rng = np.random.default_rng(6)
    obj = new_object()
    chain = random_chain(rng, 4)
    frames = np.arange(np.ceil(chain.times[0] * FPS), np.floor(chain.times[-1] * FPS) + 1)
    samples = random_samples(rng, frames)
    action = compat.new_action("exact_samples")
    written = keys.write_samples(action, obj, samples, key_mode="exact", location_chain=chain, fps=FPS)
    assert written == 5 * 3 + len(frames) * 7
    compat.assign_action(obj, action)
    curves = fcurve_map(action, obj)
    assert {fc.keyframe_points[0].interpolation for (path, _), fc in curves.items() if path == "location"} == {"BEZIER"}
    for i, frame in enumerate(frames[::3]):
        scene.frame_set(int(frame))
        np.testing.assert_allclose(obj.location, chain.evaluate([frame / FPS])[0], atol=BLENDER_TOL, rtol=0)
        np.testing.assert_allclose(obj.rotation_quaternion, samples.rotation[3 * i], atol=BLENDER_TOL, rtol=0)


def test_rewriting_replaces(scene, new_object):
    rng = np.random.default_rng(7)
    obj = new_object()
    action = compat.new_action("rewrite")
    frames = np.arange(1, 61)
    first = random_samples(rng, frames)
    second = random_samples(rng, frames)
    n1 = keys.write_samples(action, obj, first, fps=FPS)
    compat.assign_action(obj, action)
    paths = sorted(fcurve_map(action, obj))
    n2 = keys.write_samples(action, obj, second, fps=FPS)
    assert n1 == n2 == keyframe_total(action, obj)
    assert sorted(fcurve_map(action, obj)) == paths
    assert len(compat.action_fcurves(action)) == 10
    scene.frame_set(30)
    np.testing.assert_allclose(obj.location, second.location[29], atol=BLENDER_TOL, rtol=0)
    # Sampled -> exact -> sampled again also replaces: no leftover Bezier location keys.
    chain = random_chain(rng, 3)
    keys.write_samples(action, obj, second, key_mode="exact", location_chain=chain, fps=FPS)
    assert keyframe_total(action, obj) == 4 * 3 + 60 * 7
    assert keys.write_samples(action, obj, first, fps=FPS) == keyframe_total(action, obj) == n1
    if compat.IS_SLOTTED:
        assert len(action.slots) == 1


def test_action_layout_matches_this_blender(scene, new_object):
    obj = new_object("Avatar")
    action = compat.new_action("layout")
    samples = random_samples(np.random.default_rng(8), np.arange(1, 11))
    keys.write_samples(action, obj, samples, fps=FPS)
    compat.assign_action(obj, action)
    assert compat.IS_SLOTTED == (bpy.app.version >= (4, 4, 0))
    fcurves = compat.action_fcurves(action, obj)
    assert sorted((fc.data_path, fc.array_index) for fc in fcurves) == sorted(
        [("location", j) for j in range(3)]
        + [("rotation_quaternion", j) for j in range(4)]
        + [("scale", j) for j in range(3)]
    )
    assert {fc.group.name for fc in fcurves} == {keys.GROUP}
    if compat.IS_SLOTTED:
        assert action.is_action_layered
        assert [slot.name_display for slot in action.slots] == ["Avatar"]
        assert obj.animation_data.action_slot == action.slots[0]
        assert compat.find_slot(action, obj) == action.slots[0]
    else:
        assert len(action.fcurves) == 10
        assert compat.find_slot(action, obj) is None


def test_nla_strip_uses_the_objects_slot(scene, new_object):
    rng = np.random.default_rng(9)
    obj = new_object()
    samples = random_samples(rng, np.arange(1, 31))
    action = compat.new_action("nla")
    keys.write_samples(action, obj, samples, fps=FPS)
    obj.animation_data_create()
    track = obj.animation_data.nla_tracks.new()
    strip = track.strips.new("nla", 1, action)
    compat.assign_strip_action(strip, action, obj)
    if compat.IS_SLOTTED:
        assert strip.action_slot == compat.find_slot(action, obj)
    scene.frame_set(17)
    np.testing.assert_allclose(obj.location, samples.location[16], atol=BLENDER_TOL, rtol=0)
    track.mute = True
    obj.location = (9.0, 9.0, 9.0)
    scene.frame_set(18)
    np.testing.assert_allclose(obj.location, (9.0, 9.0, 9.0), atol=BLENDER_TOL, rtol=0)


def test_assign_action_plays_a_slot_made_for_another_id(scene, new_object):
    """Like an importer's action (4.5's FBX importer names its slot "OBobject|take"): the slot is not the object's, so
    Blender picks none by itself; ``assign_action(slot=...)`` plays it and ``get_action_slot`` reports it."""
    samples = random_samples(np.random.default_rng(13), np.arange(1, 11))
    obj, other = new_object("Avatar"), new_object("Other")
    action = compat.new_action("imported")
    keys.write_samples(action, other, samples, fps=FPS)
    (slot,) = compat.action_slots(action) or (None,)  # 4.2: no slots
    assert (slot is None) == (not compat.IS_SLOTTED)
    compat.assign_action(obj, action, slot=slot)
    assert compat.get_action_slot(obj.animation_data) == slot
    assert len(compat.action_slots(action)) == (1 if compat.IS_SLOTTED else 0), "no slot may be added"
    scene.frame_set(7)
    np.testing.assert_allclose(obj.location, samples.location[6], atol=BLENDER_TOL, rtol=0)


_EXIT_AFTER_GLTF = """
import sys
import bootstrap  # the scripts' setup: on the 4.2 bpy module, typing's caches are emptied at exit
import bpy
bpy.ops.wm.read_factory_settings(use_empty=True)
assert "FINISHED" in bpy.ops.export_scene.gltf(filepath=sys.argv[1])
print("exported")
"""


def test_the_bpy_module_exits_cleanly_after_a_gltf_export(tmp_path):
    """On 4.2 the process died with SIGSEGV at exit once the glTF exporter had run (see blender_scripts/bootstrap.py).
    The scripts import that bootstrap, and the tests' conftest too."""
    env = {**os.environ, "PYTHONPATH": str(REPO / "blender_scripts")}
    proc = subprocess.run(
        [sys.executable, "-c", _EXIT_AFTER_GLTF, str(tmp_path / "x.glb")],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    assert "exported" in proc.stdout, proc.stderr[-3000:]
    assert proc.returncode == 0, f"exit status {proc.returncode}"


def test_clear_action_removes_all_channels(scene, new_object):
    obj = new_object()
    action = compat.new_action("clear")
    keys.write_samples(action, obj, random_samples(np.random.default_rng(10), np.arange(1, 6)), fps=FPS)
    assert len(compat.action_fcurves(action)) == 10
    compat.clear_action(action)
    assert compat.action_fcurves(action) == []
    assert compat.action_fcurves(action, obj) == []


@pytest.mark.skipif(not compat.IS_SLOTTED, reason="legacy actions hold one set of F-curves")
def test_clearing_one_object_keeps_the_other(scene, new_object):
    rng = np.random.default_rng(11)
    a, b = new_object("A"), new_object("B")
    action = compat.new_action("shared")
    keys.write_samples(action, a, random_samples(rng, np.arange(1, 6)), fps=FPS)
    keys.write_samples(action, b, random_samples(rng, np.arange(1, 8)), fps=FPS)
    assert keyframe_total(action, a) == 50 and keyframe_total(action, b) == 70
    keys.write_samples(action, a, random_samples(rng, np.arange(1, 4)), fps=FPS)
    assert keyframe_total(action, a) == 30 and keyframe_total(action, b) == 70


def test_no_keyframe_insert(scene, new_object, monkeypatch):
    calls = []

    def forbidden(*args, **kwargs):
        calls.append(args)
        raise AssertionError("keyframe_insert used")

    monkeypatch.setattr(bpy.types.Object, "keyframe_insert", forbidden)
    obj = new_object()
    with pytest.raises(AssertionError):
        obj.keyframe_insert("location")  # the patch is live
    calls.clear()
    rng = np.random.default_rng(12)
    action = compat.new_action("bulk")
    keys.write_samples(action, obj, random_samples(rng, np.arange(1, 21)), fps=FPS)
    keys.write_samples(
        action,
        obj,
        random_samples(rng, np.arange(1, 21)),
        key_mode="exact",
        location_chain=random_chain(rng, 2),
        fps=FPS,
    )
    assert calls == []
    assert keyframe_total(action, obj) == 3 * 3 + 20 * 7


def test_no_per_key_insertion_in_the_source():
    """``keyframe_points.insert`` lives on a bpy_prop_collection and cannot be patched, so read the source."""
    import inspect

    for module in (keys, compat):
        source = inspect.getsource(module)
        code = "\n".join(line.split("#")[0] for line in source.splitlines())  # comments may name what is avoided
        assert "keyframe_insert(" not in code
        assert "keyframe_points.insert" not in code and ".insert(" not in code.replace("np.insert(", "")


@pytest.mark.parametrize(
    "frames, message",
    [
        (np.array([1.0, 3.0, 2.0]), "strictly increasing"),
        (np.array([1.0, 1.0, 2.0]), "strictly increasing"),
        (np.array([1.0, np.nan, 2.0]), "finite"),
        (np.array([]), "non-empty"),
    ],
)
def test_bad_frames_are_refused(scene, new_object, frames, message):
    obj = new_object()
    action = compat.new_action("bad")
    with pytest.raises(ValueError, match=message):
        keys.write_sampled(action, obj, "location", frames, np.zeros((len(frames), 3)))


def test_bad_input_leaves_the_action_as_it_was(scene, new_object):
    rng = np.random.default_rng(13)
    obj = new_object()
    action = compat.new_action("keep")
    good = random_samples(rng, np.arange(1, 11))
    keys.write_samples(action, obj, good, fps=FPS)
    before = keyframe_total(action, obj)
    short = Samples(good.frame, good.location[:-1], good.rotation, good.scale)
    with pytest.raises(ValueError, match="location"):
        keys.write_samples(action, obj, short, fps=FPS)
    with pytest.raises(ValueError, match="location_chain"):
        keys.write_samples(action, obj, good, key_mode="exact", fps=FPS)
    with pytest.raises(ValueError, match="key_mode"):
        keys.write_samples(action, obj, good, key_mode="smooth", fps=FPS)
    gappy = random_chain(rng, 3)
    cps = gappy.control_points.copy()
    cps[1, 0] += 0.1
    with pytest.raises(ValueError, match="gap"):
        keys.write_samples(action, obj, good, key_mode="exact", location_chain=Chain(gappy.times, cps), fps=FPS)
    assert keyframe_total(action, obj) == before
