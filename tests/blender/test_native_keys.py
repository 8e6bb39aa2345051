"""Native keys (canned_animations.blender.keys.write_native): a NativeChannel of BEZIER / LINEAR / CONSTANT / eased
pieces as one key per piece boundary, checked against Blender's own F-curve evaluation at every frame and at ten
sub-samples per frame, after ``fcurve.update()`` and after a save and reload of the .blend."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from fixtures.native import native_channel  # noqa: E402

from canned_animations.blender import bake, compat, keys  # noqa: E402
from canned_animations.core import easing as core_easing  # noqa: E402
from canned_animations.core import motion as core_motion  # noqa: E402
from canned_animations.core import splines  # noqa: E402

pytestmark = pytest.mark.blender

FPS = 24
# Blender keeps keys as float32 and evaluates in float: relative to the channel's magnitude.
REL_TOL = 1e-5
# Blender's key search takes a time this close to a key (in frames) as that key: a step's jump is not sampled there.
KEY_SNAP = 1e-3

Easing = core_easing.Easing
# Every piece kind, each next to every other; eased pieces of several Blender types with their parameters.
KINDS = ("curve", "linear", "curve", "step", "curve", "eased", "curve", "eased", "step", "eased", "linear", "eased")
EASINGS = {
    5: Easing("back_out", overshoot=2.5),
    7: Easing("elastic_in", amplitude=0.6, period=0.25),  # < 1: Blender's damped wave (elastic_blend)
    9: Easing("sine_in_out"),
    11: Easing("ease_in"),  # v1 kind: Blender's QUAD ease-in
}


def make_channel(rng, kinds=KINDS, easings=None, *, t0=0.0, scale=1.0, corners=None):
    """A NativeChannel through random keys: a Catmull-Rom chain whose linear and eased pieces are put on the chord
    (P1, P2 at its thirds) and whose step pieces hold their start (all four points P0), as the core builds them."""
    easings = EASINGS if easings is None else easings
    n = len(kinds)
    times = t0 + np.concatenate([[0.0], np.cumsum(rng.uniform(0.3, 1.5, n))])
    points = scale * rng.normal(size=(n + 1, 3))
    return native_channel(times, points, kinds, easings, corners)


def with_points(channel, control_points, times=None):
    """``channel`` with other control points (and times)."""
    times = channel.chain.times if times is None else times
    return dataclasses.replace(channel, chain=splines.CubicBezierChain(times, control_points))


def key_values(channel):
    cps = channel.chain.control_points
    return np.concatenate([cps[:, 0], cps[-1:, 3]])


def expected_values(channel, frames):
    """What the channel means at ``frames``: the chain's cubic (curve, linear), P0 held over [t_i, t_{i+1}) (step),
    v_i + change * easing(u) (eased)."""
    chain, t = channel.chain, np.clip(frames / FPS, channel.chain.times[0], channel.chain.times[-1])
    out = np.array(chain.evaluate(t))
    values = key_values(channel)
    piece = np.clip(np.searchsorted(chain.times, t, side="right") - 1, 0, len(channel.kinds) - 1)
    # u from the keys' float32 frames, as Blender has them: at a key u is 0, where elastic returns the key itself
    # rather than its formula's value next to it (which is off by amplitude * 2^-10)
    key_frames = (chain.times * FPS).astype(np.float32).astype(np.float64)
    for i, kind in enumerate(channel.kinds):
        if kind == "eased":
            inside = piece == i
            u = np.clip((frames[inside] - key_frames[i]) / (key_frames[i + 1] - key_frames[i]), 0.0, 1.0)
            out[inside] = values[i] + (values[i + 1] - values[i]) * channel.easings[i](u)[:, None]
    return out


def sample_frames(channel, *, per_frame=10):
    """Every frame and ``per_frame`` sub-samples per frame over the channel (and a frame beyond each end), plus the
    keys themselves; as float32, the precision Blender receives them in. Times a hair before a step's end are left
    out (Blender's key search snaps them to the next key: the jump itself)."""
    first, last = np.floor(channel.chain.times[0] * FPS) - 1, np.ceil(channel.chain.times[-1] * FPS) + 1
    frames = np.concatenate([np.arange(first * per_frame, last * per_frame + 1) / per_frame, channel.chain.times * FPS])
    frames = np.unique(frames.astype(np.float32)).astype(np.float64)
    ends = channel.chain.times[1:][np.array(channel.kinds) == "step"] * FPS
    near = np.any((frames[:, None] < ends) & (frames[:, None] > ends - KEY_SNAP), axis=1)
    return frames[~near]


def curves_of(action, obj, data_path="location"):
    found = {fc.array_index: fc for fc in compat.action_fcurves(action, obj) if fc.data_path == data_path}
    return [found[j] for j in sorted(found)]


def blender_values(fcurves, frames):
    return np.array([[fc.evaluate(f) for fc in fcurves] for f in frames])


def assert_evaluates(fcurves, channel, frames=None):
    frames = sample_frames(channel) if frames is None else frames
    expected = expected_values(channel, frames)
    got = blender_values(fcurves, frames)
    tol = REL_TOL * max(1.0, np.abs(expected).max())
    error = np.abs(got - expected).max()
    assert error <= tol, f"max error {error:g} > {tol:g}"
    return error


def key_arrays(fcurve, name, width=1, dtype=np.float32):
    out = np.empty(len(fcurve.keyframe_points) * width, dtype=dtype)
    fcurve.keyframe_points.foreach_get(name, out)
    return out.reshape(-1, width) if width > 1 else out


def snapshot(fcurves):
    return [
        np.concatenate([key_arrays(fc, name, 2).ravel() for name in ("co", "handle_left", "handle_right")])
        for fc in fcurves
    ]


def handle_types(fcurve):
    return [(k.handle_left_type, k.handle_right_type) for k in fcurve.keyframe_points]


def save_and_reload(tmp_path, action_name, obj_name):
    path = str(tmp_path / "native.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    return bpy.data.actions[action_name], bpy.data.objects[obj_name]


@pytest.mark.parametrize("seed, t0, scale", [(1, 0.0, 1.0), (2, 1.7, 1.0), (3, 0.4, 40.0)])
def test_every_kind_evaluates_exactly_also_after_update_and_reload(scene, new_object, tmp_path, seed, t0, scale):
    rng = np.random.default_rng(seed)
    channel = make_channel(rng, t0=t0, scale=scale)
    obj = new_object("Native")
    action = compat.new_action("native")
    action.use_fake_user = True
    assert keys.write_native(action, obj, "location", channel, FPS, group=keys.GROUP) == (len(KINDS) + 1) * 3
    fcurves = curves_of(action, obj)
    assert len(fcurves) == 3
    assert_evaluates(fcurves, channel)
    # Blender's scene evaluation agrees with fcurve.evaluate (a few frames, the object's location itself).
    compat.assign_action(obj, action)
    for f in sample_frames(channel)[::37]:
        scene.frame_set(int(np.floor(f)), subframe=float(f - np.floor(f)))
        np.testing.assert_allclose(obj.location, expected_values(channel, np.array([f]))[0], atol=REL_TOL * scale)

    types = [handle_types(fc) for fc in fcurves]
    before = snapshot(fcurves)
    for fc in fcurves:
        fc.update()
    assert [handle_types(fc) for fc in fcurves] == types
    for fc, was, now in zip(fcurves, before, snapshot(fcurves), strict=True):
        # FREE handles stay bit for bit; ALIGNED ones Blender re-aligns, which moves them by float rounding at most.
        np.testing.assert_allclose(now, was, rtol=0, atol=4 * np.spacing(np.float32(np.abs(was).max())))
        free = np.array([t == ("FREE", "FREE") for t in handle_types(fc)])
        n = len(free)
        for block in range(1, 3):  # handle_left, handle_right
            np.testing.assert_array_equal(
                now.reshape(3, n, 2)[block][free], was.reshape(3, n, 2)[block][free], err_msg="a FREE handle moved"
            )
    assert_evaluates(fcurves, channel)

    after_update = snapshot(fcurves)
    action, obj = save_and_reload(tmp_path, action.name, obj.name)
    fcurves = curves_of(action, obj)
    assert [handle_types(fc) for fc in fcurves] == types
    for now, was in zip(snapshot(fcurves), after_update, strict=True):
        np.testing.assert_array_equal(now, was)
    assert_evaluates(fcurves, channel)


def test_written_properties_follow_the_pieces(scene, new_object):
    rng = np.random.default_rng(4)
    channel = make_channel(rng)
    obj = new_object()
    action = compat.new_action("props")
    keys.write_native(action, obj, "location", channel, FPS)
    frames = channel.chain.times * FPS
    values = key_values(channel)
    cps = channel.chain.control_points
    n = len(KINDS)
    for j, fc in enumerate(curves_of(action, obj)):
        points = fc.keyframe_points
        assert len(points) == n + 1
        co, left, right = (key_arrays(fc, name, 2) for name in ("co", "handle_left", "handle_right"))
        np.testing.assert_allclose(co, np.stack([frames, values[:, j]], axis=1), rtol=1e-6, atol=1e-6)
        # handles at 1/3 and 2/3 of every piece; a curve's on its P1 / P2, every other kind's on its chord
        np.testing.assert_allclose(right[:-1, 0], frames[:-1] + np.diff(frames) / 3, rtol=1e-6)
        np.testing.assert_allclose(left[1:, 0], frames[1:] - np.diff(frames) / 3, rtol=1e-6)
        chord = np.diff(values[:, j]) / 3
        curve = np.array(KINDS) == "curve"
        np.testing.assert_allclose(right[:-1, 1], np.where(curve, cps[:, 1, j], values[:-1, j] + chord), atol=1e-6)
        np.testing.assert_allclose(left[1:, 1], np.where(curve, cps[:, 2, j], values[1:, j] - chord), atol=1e-6)

        for i, kind in enumerate(KINDS):
            key = points[i]
            if kind != "eased":
                assert key.interpolation == {"curve": "BEZIER", "linear": "LINEAR", "step": "CONSTANT"}[kind]
                assert key.easing == "AUTO"
                # Blender's defaults for a new key, so switching it to BACK / ELASTIC in the editor behaves as usual
                np.testing.assert_allclose([key.back, key.amplitude, key.period], [1.70158, 0.8, 4.1], rtol=1e-6)
                continue
            want = core_easing.blender_easing(
                channel.easings[i], frames=frames[i + 1] - frames[i], change=values[i + 1, j] - values[i, j]
            )
            assert key.interpolation == want["interpolation"]
            assert key.easing == want["easing"]
            for name in ("back", "amplitude", "period"):
                if name in want:
                    assert getattr(key, name) == pytest.approx(want[name], rel=1e-6), (i, name)
        assert points[n].interpolation == points[n - 1].interpolation  # the last key repeats the last piece's

        # ALIGNED exactly where a key joins two curve pieces (these are smooth: Catmull-Rom), else FREE
        types = handle_types(fc)
        for k in range(n + 1):
            sides = [KINDS[k - 1] if k > 0 else KINDS[0], KINDS[k] if k < n else KINDS[-1]]
            want = "ALIGNED" if sides == ["curve", "curve"] else "FREE"
            assert types[k] == (want, want), (k, sides)


def test_corners_are_free_and_stay_exact(scene, new_object, tmp_path):
    """Broken velocities at the inner keys (each piece's own random tangents): FREE on both sides, and a key marked a
    corner is FREE even where its handles happen to be collinear."""
    rng = np.random.default_rng(5)
    n = 6
    smooth = make_channel(rng, ("curve",) * n, {})
    cps = smooth.chain.control_points.copy()
    cps[2:4, 1] += rng.normal(size=(2, 3))  # keys 2 and 3 leave in another direction than they arrive
    corners = np.zeros(n + 1, dtype=bool)
    corners[[2, 3, 5]] = True  # key 5 is smooth but marked: FREE all the same
    channel = dataclasses.replace(with_points(smooth, cps), corners=tuple(corners))
    obj = new_object()
    action = compat.new_action("corners")
    action.use_fake_user = True
    keys.write_native(action, obj, "location", channel, FPS)
    for fc in curves_of(action, obj):
        assert [t[0] for t in handle_types(fc)] == ["FREE" if c else "ALIGNED" for c in corners]
        assert {t[0] == t[1] for t in handle_types(fc)} == {True}
        fc.update()
    assert_evaluates(curves_of(action, obj), channel)
    action, obj = save_and_reload(tmp_path, action.name, obj.name)
    assert_evaluates(curves_of(action, obj), channel)


def test_unmarked_kinks_are_free(scene, new_object):
    """A key whose handles are not collinear is FREE even when not marked a corner: ALIGNED would rotate one of them
    on Blender's next handle recalculation and bend the curve."""
    rng = np.random.default_rng(6)
    smooth = make_channel(rng, ("curve",) * 4, {})
    cps = smooth.chain.control_points.copy()
    cps[1, 1, 0] += 0.3  # key 1 kinks in x only
    channel = with_points(smooth, cps)
    obj = new_object()
    action = compat.new_action("kink")
    keys.write_native(action, obj, "location", channel, FPS)
    x, y, _ = curves_of(action, obj)
    assert handle_types(x)[1] == ("FREE", "FREE") and handle_types(y)[1] == ("ALIGNED", "ALIGNED")
    for fc in curves_of(action, obj):
        fc.update()
    assert_evaluates(curves_of(action, obj), channel)


def test_auto_handles_on_a_linear_key_would_bend_its_bezier_neighbour(scene, new_object):
    """Why every handle is written and FREE (or ALIGNED between curves): a BEZIER piece reads the left handle of the
    key it ends at whatever that key's own interpolation, and Blender recalculates AUTO_CLAMPED handles (what
    ``keyframe_points.add`` leaves) on ``update()``."""
    rng = np.random.default_rng(7)
    channel = make_channel(rng, ("curve", "linear", "curve"), {})
    obj = new_object()
    action = compat.new_action("auto")
    keys.write_native(action, obj, "location", channel, FPS)
    fcurves = curves_of(action, obj)
    for fc in fcurves:
        fc.keyframe_points[1].handle_left_type = "AUTO_CLAMPED"
        fc.keyframe_points[1].handle_right_type = "AUTO_CLAMPED"
        fc.update()
    frames = np.linspace(channel.chain.times[0], channel.chain.times[1], 50) * FPS
    with pytest.raises(AssertionError, match="max error"):
        assert_evaluates(fcurves, channel, frames)


def test_easing_without_a_blender_form_is_refused_untouched(scene, new_object):
    rng = np.random.default_rng(8)
    # elastic wider than the change (amplitude > 1) on a falling component has no Blender form
    channel = make_channel(rng, ("curve", "eased"), {1: Easing("elastic_out", amplitude=2.0)})
    assert np.any(np.diff(key_values(channel)[1:], axis=0) < 0)
    obj = new_object()
    action = compat.new_action("refused")
    keys.write_native(action, obj, "location", make_channel(rng, ("curve",), {}), FPS)
    before = snapshot(curves_of(action, obj))
    with pytest.raises(keys.NotNative, match="elastic_out"):
        keys.write_native(action, obj, "location", channel, FPS)
    assert "elastic_out" in keys.native_problem(channel, FPS)
    for now, was in zip(snapshot(curves_of(action, obj)), before, strict=True):
        np.testing.assert_array_equal(now, was)
    assert keys.native_problem(make_channel(rng), FPS) is None


def test_elastic_wider_than_the_change_on_rising_components(scene, new_object):
    """amplitude > 1 where every component rises: Blender's phase-shifted wider wave."""
    rng = np.random.default_rng(9)
    channel = make_channel(rng, ("linear", "eased", "curve"), {1: Easing("elastic_in", amplitude=1.8, period=0.4)})
    cps = channel.chain.control_points.copy()
    cps[1, 3] = cps[1, 0] + np.array([0.7, 1.1, 2.0])  # rising in x, y, z
    cps[1, 1:3] = [(2 * cps[1, 0] + cps[1, 3]) / 3, (cps[1, 0] + 2 * cps[1, 3]) / 3]
    cps[2, 0] = cps[1, 3]
    channel = with_points(channel, cps)
    obj = new_object()
    action = compat.new_action("elastic")
    keys.write_native(action, obj, "location", channel, FPS)
    assert_evaluates(curves_of(action, obj), channel)


@pytest.mark.parametrize(
    "change, message",
    [
        ("gap", "gap"),
        ("bent", "chord"),
        ("kinds", "kinds needs"),
        ("corners", "corners needs"),
        ("unknown", "unknown piece kind"),
        ("no_easing", "no easing"),
    ],
)
def test_malformed_channels_are_refused(scene, new_object, change, message):
    rng = np.random.default_rng(10)
    channel = make_channel(rng, ("curve", "linear", "step", "curve"), {})
    chain, kinds, easings, corners = channel.chain, list(channel.kinds), list(channel.easings), list(channel.corners)
    cps = chain.control_points.copy()
    if change == "gap":
        cps[1, 0] += 0.1  # after a curve piece: one F-curve cannot jump (after the step it may)
    elif change == "bent":
        cps[1, 1] += 0.1
    elif change == "kinds":
        kinds.pop()
    elif change == "corners":
        corners.pop()
    elif change == "unknown":
        kinds[0] = "smooth"
    else:
        kinds[0] = "eased"
    bad = core_motion.NativeChannel(splines.CubicBezierChain(chain.times, cps), tuple(kinds), tuple(easings), corners)
    with pytest.raises(ValueError, match=message):
        keys.write_native(compat.new_action("bad"), new_object(), "location", bad, FPS)


def test_write_samples_writes_location_and_scale_natively(scene, new_object):
    rng = np.random.default_rng(11)
    location = make_channel(rng)
    scale = make_channel(rng, ("eased", "step", "linear"), {0: Easing("cubic_out")}, scale=0.2)
    scale = with_points(scale, scale.chain.control_points + 1.0)
    frames = np.arange(0, int(location.chain.times[-1] * FPS) + 1)
    quat = rng.normal(size=(len(frames), 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)

    class Samples:
        frame = frames
        rotation = quat
        location = rng.normal(size=(len(frames), 3))
        scale = rng.normal(size=(len(frames), 3))

    obj = new_object()
    action = compat.new_action("both")
    written = keys.write_samples(
        action, obj, Samples, key_mode="exact", native={"location": location, "scale": scale}, fps=FPS
    )
    assert written == (len(KINDS) + 1) * 3 + len(frames) * 4 + 4 * 3
    assert_evaluates(curves_of(action, obj, "location"), location)
    assert_evaluates(curves_of(action, obj, "scale"), scale)
    # None means sampled
    assert keys.write_samples(action, obj, Samples, key_mode="exact", native={"scale": None}, fps=FPS) == 10 * len(
        frames
    )
    with pytest.raises(ValueError, match="rotation_quaternion"):
        keys.write_samples(action, obj, Samples, key_mode="exact", native={"rotation_quaternion": location}, fps=FPS)


def test_bake_reports_the_channels_it_sampled(scene, monkeypatch):
    """``motion.native_channels`` decides per variant and channel; None (or an easing Blender lacks) is sampled and
    named in the summary as ``variant.channel``."""
    from canned_animations.core import animation as core_animation

    animation = core_animation.load(core_animation.shipped_presets_dir() / "figure_eight.json")
    motion = core_motion.compile(animation)
    rng = np.random.default_rng(12)
    span = animation.times[[0, -1]]
    wide = make_channel(rng, ("eased",), {0: Easing("elastic_out", amplitude=3.0)})
    falling = with_points(wide, wide.chain.control_points, span)  # a component falls: no Blender form
    assert keys.native_problem(falling, FPS) is not None
    linear = make_channel(rng, ("linear",), {})
    linear = with_points(linear, linear.chain.control_points + 1.0, span)
    native = {"interpolating": {"location": None, "scale": linear}, "approximating": {"location": falling}}
    monkeypatch.setattr(motion, "native_channels", native.__getitem__, raising=False)
    result = bake.bake_animation(motion, scene=scene, key_mode="exact")
    assert result.sampled_fallback == ("interpolating.location", "approximating.location")
    assert "(sampled, no exact keys: interpolating.location, approximating.location)" in result.summary()
    scale_curves = curves_of(result.actions["interpolating"], result.object, "scale")
    assert [len(fc.keyframe_points) for fc in scale_curves] == [2, 2, 2]
    assert {fc.keyframe_points[0].interpolation for fc in scale_curves} == {"LINEAR"}
    frames = result.samples["interpolating"].frame
    assert [len(fc.keyframe_points) for fc in curves_of(result.actions["approximating"], result.object, "scale")] == [
        len(frames)
    ] * 3
    sampled = bake.bake_animation(motion, scene=scene, key_mode="sampled")
    assert sampled.sampled_fallback == () and "no exact keys" not in sampled.summary()


EVERY_KIND = [  # (time, location, scale, per-key fields)
    (0.0, [0, 0, 0], [1, 1, 1], {"interpolation": "linear", "easing": {"kind": "back_out", "overshoot": 2.0}}),
    (0.7, [1, 2, 0.5], [1.2, 1, 1], {"interpolation": "step"}),
    (1.3, [2, 1, 1], [1, 1.3, 1], {"tangent": "corner"}),
    (2.0, [3, -1, 0], [0.8, 1, 1], {"velocity": [1, 0, 2]}),
    (2.6, [2, 0, 2], [1, 1, 1], {"interpolation": "linear", "easing": "elastic_in"}),
    (3.1, [4, 1, 3], [1, 1, 1.5], {}),
    (3.5, [5, 0, 2], [1, 1, 1], {}),
]


def test_exact_bake_of_every_kind_plays_the_core_samples(scene):
    """A version-2 animation with eased, step, corner, velocity and curve segments: the interpolating variant's
    location and scale are native keys and Blender plays the core's motion at every tenth of a frame."""
    from canned_animations.core import animation as core_animation

    data = json.loads((core_animation.shipped_presets_dir() / "bouncing_ball.json").read_text())
    data["version"] = 2
    data["keys"] = [{"time": t, "location": p, "scale": s, **extra} for t, p, s, extra in EVERY_KIND]
    motion = core_motion.compile(core_animation.from_dict(data))
    native = motion.native_channels("interpolating")
    assert native["location"].kinds == ("eased", "step", "curve", "curve", "eased", "curve")
    result = bake.bake_animation(motion, scene=scene, key_mode="exact")
    assert result.sampled_fallback == ("approximating.location", "approximating.scale")  # re-timed: no pieces
    obj, fps = result.object, motion.animation.fps
    first, last = result.frame_range
    for variant, per_frame in (("interpolating", 10), ("approximating", 1)):
        bake.set_playing(obj, variant)
        frames = np.arange(first * per_frame, last * per_frame + 1) / per_frame
        expected = motion.sample(frames / fps)[variant]
        got = []
        for f in frames:
            scene.frame_set(int(np.floor(f)), subframe=float(f - np.floor(f)))
            got.append((*obj.location, *obj.scale))
        want = np.concatenate([expected.location, expected.scale], axis=1)
        np.testing.assert_allclose(np.array(got), want, rtol=0, atol=REL_TOL * np.abs(want).max(), err_msg=variant)


def test_bulk_write_of_many_keys(scene, new_object):
    """10^5 keys per F-curve (3 F-curves) of mixed kinds, written in bulk, evaluate as the chain (speed is the
    benchmarks' job, not a timed test's)."""
    rng = np.random.default_rng(13)
    n = 100_000
    kinds = tuple(rng.choice(["curve", "linear", "step"], size=n, p=[0.8, 0.1, 0.1]))
    channel = make_channel(rng, kinds, {})
    obj = new_object()
    action = compat.new_action("many")
    assert keys.write_native(action, obj, "location", channel, FPS) == 3 * (n + 1)
    fcurves = curves_of(action, obj)
    window = sample_frames(
        core_motion.NativeChannel(
            splines.CubicBezierChain(channel.chain.times[:41], channel.chain.control_points[:40]),
            kinds[:40],
            (None,) * 40,
            (False,) * 41,
        ),
        per_frame=3,
    )
    assert_evaluates(fcurves, channel, window[(window >= channel.chain.times[0] * FPS)])


#: key_tour's values reach a few metres: Blender's float32 keys and evaluation keep them to this (absolute).
TOUR_TOL = 1e-5
#: Sub-samples per frame where the native channels must still be the core's curve.
TOUR_OVERSAMPLE = 10
#: Inside an elastic segment Blender computes the sine's argument in float32, an error that grows with the waves per
#: segment (1.5e-5 here on a 3 m change with period 0.25): float32's own rounding, the limit the README states.
ELASTIC_FLOAT32_TOL = 3e-5


def test_key_tour_bakes_natively_and_plays_the_core_at_every_frame_and_between(scene):
    """The preset that uses every per-key field once: in exact key mode Blender's evaluation of the baked F-curves is
    the core's samples at every frame (all channels), and between frames (10x the rate) for the native ones."""
    from canned_animations.core import animation as core_animation

    animation = core_animation.load(core_animation.shipped_presets_dir() / "key_tour.json")
    motion = core_motion.compile(animation)
    result = bake.bake_animation(motion, scene=scene, key_mode="exact")
    native = motion.native_channels("interpolating")
    assert native["location"] is not None and native["scale"] is not None
    kinds = set(native["location"].kinds)
    assert {"curve", "linear", "step", "eased"} <= kinds
    action = result.actions["interpolating"]
    obj = result.object
    samples = result.samples["interpolating"]
    for data_path, values in (("location", samples.location), ("scale", samples.scale)):
        got = blender_values(curves_of(action, obj, data_path), samples.frame.astype(float))
        np.testing.assert_allclose(got, values, atol=TOUR_TOL, rtol=0, err_msg=data_path)
    quats = blender_values(curves_of(action, obj, "rotation_quaternion"), samples.frame.astype(float))
    np.testing.assert_allclose(np.abs(np.sum(quats * samples.rotation, axis=1)), 1.0, atol=TOUR_TOL)
    # between frames: the native channels are the curve itself, not its chords
    fine = np.arange(samples.frame[0] * TOUR_OVERSAMPLE, samples.frame[-1] * TOUR_OVERSAMPLE + 1) / TOUR_OVERSAMPLE
    times = fine / animation.fps
    step_ends = animation.times[1:][np.array([k.segment == "step" for k in animation.keys[:-1]])]
    near_jump = np.min(np.abs(times[:, None] - step_ends[None, :]), axis=1) * animation.fps < KEY_SNAP
    times, fine = times[~near_jump], fine[~near_jump]
    between = core_motion.compile(animation).sample(times)["interpolating"]
    segment = np.clip(np.searchsorted(animation.times, times, side="right") - 1, 0, len(animation.keys) - 2)
    elastic = np.array([(k.easing is not None and k.easing.family == "elastic") for k in animation.keys[:-1]])[segment]
    tolerance = np.where(elastic, ELASTIC_FLOAT32_TOL, TOUR_TOL)[:, None]
    for data_path, values in (("location", between.location), ("scale", between.scale)):
        error = np.abs(blender_values(curves_of(action, obj, data_path), fine) - values)
        assert (error <= tolerance).all(), (
            f"{data_path} between frames: {error.max():.2e} at {fine[error.argmax() // 3]}"
        )


DENSE_KIND = [  # a curve segment re-timed by an easing (Blender cannot re-time a Bezier) between native ones
    (0.0, [0, 0, 0], {"interpolation": "step"}),
    (0.5, [1, 2, 0.5], {"easing": "ease_in"}),
    (1.25, [2, 1, 1], {}),
    (2.0, [3, -1, 0], {"interpolation": "linear"}),
    (2.5, [2, 0, 2], {}),
]


def test_exact_keys_are_dense_only_in_the_segment_blender_cannot_express(scene):
    """The eased curve segment becomes LINEAR keys at its whole frames; the step stays one CONSTANT key, the other
    segments one key each, and Blender plays the core's motion at every frame (and at every tenth of a frame
    outside the dense segment)."""
    from canned_animations.core import animation as core_animation

    data = json.loads((core_animation.shipped_presets_dir() / "bouncing_ball.json").read_text())
    data["keys"] = [{"time": t, "location": p, **extra} for t, p, extra in DENSE_KIND]
    motion = core_motion.compile(core_animation.from_dict(data))
    fps = motion.animation.fps
    native = motion.native_channels("interpolating")["location"]
    dense_frames = np.arange(13, 30)  # strictly inside 0.5 s .. 1.25 s at 24 fps
    assert native.kinds == ("step", *["linear"] * (len(dense_frames) + 1), "curve", "linear")
    result = bake.bake_animation(motion, scene=scene, key_mode="exact")
    assert "interpolating.location" not in result.sampled_fallback
    obj = result.object
    (x_curve, *_) = curves_of(result.actions["interpolating"], obj, "location")
    points = x_curve.keyframe_points
    assert len(points) == len(DENSE_KIND) + len(dense_frames)
    assert points[0].interpolation == "CONSTANT"
    assert [p.interpolation for p in points[-3:-1]] == ["BEZIER", "LINEAR"]
    first, last = result.frame_range
    tenths = np.arange(first * 10, last * 10 + 1) / 10
    inside_dense = (tenths > 12) & (tenths < 30) & (tenths != np.round(tenths))
    frames = tenths[~inside_dense]
    expected = motion.sample(frames / fps)["interpolating"].location
    got = []
    for f in frames:
        scene.frame_set(int(np.floor(f)), subframe=float(f - np.floor(f)))
        got.append(tuple(obj.location))
    np.testing.assert_allclose(np.array(got), expected, rtol=0, atol=REL_TOL * np.abs(expected).max())
