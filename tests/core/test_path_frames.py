"""Orientation along the path (follow_path) and loop modes (cycle, ping_pong, offset; repeat)."""

from __future__ import annotations

import numpy as np
import pytest

from canned_animations.core import animation as anim
from canned_animations.core import motion, path_frames, rotations

SOURCE = "presets/path.json"
#: The forward axis follows the direction of travel to this (the issue's figure), degrees.
HEADING_TOL_DEG = 0.01
#: The roll equals the banking formula to this, degrees.
BANK_TOL_DEG = 0.1
#: A rotation-minimising frame turns no faster than the curve itself, v·κ, plus this share.
TURN_RATE_SLACK = 0.01
OVERSAMPLE = 10


def preset(keys, **top):
    return {"format": "canned-animation", "version": 2, "name": "path", "fps": 24, "keys": keys, **top}


def circle_keys(n, *, radius=2.0, period=8.0, vertical=False, lift=0.0):
    keys = []
    for i in range(n + 1):
        a = 2 * np.pi * i / n
        x, y = radius * np.sin(a), radius * (1 - np.cos(a))
        location = [x, 0.0, y] if vertical else [x, y, lift * np.sin(a)]
        keys.append({"time": period * i / n, "location": [float(c) for c in location]})
    keys[-1]["location"] = keys[0]["location"]
    return keys


def fine_times(animation):
    frames = np.arange(0, round(animation.clip_end * animation.fps) * OVERSAMPLE + 1) / OVERSAMPLE
    return frames / animation.fps


def heading_error_deg(compiled, samples, variant="interpolating"):
    frame = compiled.animation.path_frame
    curve = compiled.curves[variant]
    velocity = curve.velocity(np.clip(samples.time, curve.start, curve.end))
    forward = rotations.rotate_vectors(samples.rotation, np.array(path_frames.AXES[frame.forward_axis]))
    cos = np.sum(forward * velocity, axis=1) / np.linalg.norm(velocity, axis=1)
    return float(np.degrees(np.arccos(np.clip(cos, -1, 1))).max())


@pytest.mark.parametrize("axis", ["Y", "-X", "Z"])
@pytest.mark.parametrize("frame", ["up", "minimal"])
def test_the_forward_axis_follows_the_direction_of_travel(axis, frame):
    keys = circle_keys(9, lift=0.5)
    animation = anim.from_dict(
        preset(
            keys,
            loop=True,
            position={"interpolating": "natural"},
            rotation={"interpolation": "follow_path", "forward_axis": axis, "frame": frame},
        )
    )
    compiled = motion.compile(animation)
    for samples in (compiled.sample_frames()["interpolating"], compiled.sample(fine_times(animation))["interpolating"]):
        assert heading_error_deg(compiled, samples) < HEADING_TOL_DEG
    approximating = compiled.sample_frames()["approximating"]
    assert heading_error_deg(compiled, approximating, "approximating") < HEADING_TOL_DEG  # its own path


def test_the_bank_is_the_formula_and_capped():
    keys = circle_keys(12)
    for bank, cap in ((1.0, 60.0), (0.5, 60.0), (1.0, 5.0)):
        animation = anim.from_dict(
            preset(
                keys,
                loop=True,
                position={"interpolating": "natural"},
                rotation={"interpolation": "follow_path", "bank": bank, "max_bank": cap},
            )
        )
        compiled = motion.compile(animation)
        samples = compiled.sample(fine_times(animation))["interpolating"]
        curve = compiled.curves["interpolating"]
        v, a = curve.velocity(samples.time), curve.acceleration(samples.time)
        cross = v[:, 0] * a[:, 1] - v[:, 1] * a[:, 0]
        expected = np.clip(bank * np.degrees(np.arctan(cross / np.linalg.norm(v[:, :2], axis=1) / 9.81)), -cap, cap)
        up = rotations.rotate_vectors(samples.rotation, np.array([0.0, 0, 1]))
        right = rotations.rotate_vectors(samples.rotation, np.array([1.0, 0, 0]))
        roll = np.degrees(np.arctan2(right[:, 2], up[:, 2]))  # into a left turn: the right side rises
        assert np.abs(roll - expected).max() < BANK_TOL_DEG


def test_a_minimal_frame_never_flips_on_a_vertical_loop_and_closes_its_seam():
    keys = circle_keys(12, radius=1.0, period=6.0, vertical=True)
    for frame in ("minimal", "up"):
        animation = anim.from_dict(
            preset(
                keys,
                loop=True,
                position={"interpolating": "natural"},
                rotation={
                    "interpolation": "follow_path",
                    "frame": frame,
                    "up": [0, 1, 0] if frame == "up" else [0, 0, 1],
                },
            )
        )
        compiled = motion.compile(animation)
        times = fine_times(animation)
        samples = compiled.sample(times)["interpolating"]
        curve = compiled.curves["interpolating"]
        v, a = curve.velocity(times), curve.acceleration(times)
        turn = np.linalg.norm(np.cross(v, a), axis=1) / np.sum(v * v, axis=1)
        omega = np.linalg.norm(rotations.angular_velocity(samples.rotation, np.diff(times)), axis=1)
        assert (omega <= (1 + TURN_RATE_SLACK) * np.maximum(turn[1:], turn[:-1])).all(), frame
        assert rotations.angle_between(samples.rotation[0], samples.rotation[-1]) < 1e-9  # the seam


def test_the_holonomy_of_a_closed_minimal_frame_is_spread_so_the_seam_is_continuous():
    keys = circle_keys(10, lift=1.5)  # a twisted loop: the frame carried round does not come back to itself
    animation = anim.from_dict(
        preset(
            keys,
            loop=True,
            position={"interpolating": "natural"},
            rotation={"interpolation": "follow_path", "frame": "minimal"},
        )
    )
    compiled = motion.compile(animation)
    samples = compiled.sample(fine_times(animation))["interpolating"]
    steps = rotations.angle_between(samples.rotation[:-1], samples.rotation[1:])
    seam = rotations.angle_between(samples.rotation[-1], samples.rotation[0])
    assert seam < 1e-9 and steps.max() < 3 * np.median(steps)


def test_at_rest_the_heading_holds_without_nan():
    keys = [
        {"time": 0, "location": [0, 0, 0], "velocity": [0, 0, 0]},
        {"time": 1, "location": [1, 1, 0], "velocity": [0, 0, 0]},
        {"time": 2, "location": [2, 0, 0], "velocity": [0, 0, 0]},
    ]
    animation = anim.from_dict(preset(keys, rotation={"interpolation": "follow_path", "bank": 1.0}))
    samples = motion.sample(animation)
    for s in samples.values():
        assert np.isfinite(s.rotation).all() and np.isfinite(s.location).all()
    s = samples["interpolating"]
    rest = int(round(1.0 * animation.fps))  # at the resting key the heading it arrived with holds
    assert rotations.angle_between(s.rotation[rest - 1], s.rotation[rest]) < np.radians(2)
    assert rotations.angle_between(s.rotation[0], s.rotation[1]) < np.radians(2)  # it starts from rest facing its way


def test_key_rotations_are_offsets_in_the_path_frame():
    keys = circle_keys(8)
    for i, key in enumerate(keys):
        key["rotation"] = {"euler": [0, 6.0 * (-1) ** i, 0]}  # a sway: roll about the forward (y) axis
    keys[-1]["rotation"] = keys[0]["rotation"]
    plain = anim.from_dict(preset(circle_keys(8), loop=True, rotation={"interpolation": "follow_path"}))
    swaying = anim.from_dict(preset(keys, loop=True, rotation={"interpolation": "follow_path"}))
    a, b = motion.sample(plain)["interpolating"], motion.sample(swaying)["interpolating"]
    relative = rotations.multiply(rotations.conjugate(a.rotation), b.rotation)
    angles = np.degrees(rotations.to_euler(relative))
    key_frames = np.round(swaying.times * swaying.fps).astype(int)
    np.testing.assert_allclose(np.abs(angles[key_frames, 1]), 6.0, atol=1e-6)
    np.testing.assert_allclose(angles[:, [0, 2]], 0.0, atol=1e-6)


def test_ping_pong_doubles_the_clip_and_turns_round_smoothly_at_rest():
    keys = [
        {"time": 0, "location": [0, 0, 0], "velocity": [0, 0, 0]},
        {"time": 1, "location": [2, 0, 0], "velocity": [0, 0, 0]},
    ]
    animation = anim.from_dict(preset(keys, loop="ping_pong", repeat=2))
    s = motion.sample(animation)["interpolating"]
    assert len(s) == 4 * 24 + 1 and animation.clip_end == 4.0
    x = s.location[:, 0]
    np.testing.assert_allclose(x[[0, 24, 48, 72, 96]], [0, 2, 0, 2, 0], atol=1e-12)
    np.testing.assert_allclose(x[24 - 5 : 24], x[24 + 5 : 24 : -1], atol=1e-12)  # mirrored about the turnaround
    speed = np.abs(np.diff(x)) * 24
    assert speed[23] == pytest.approx(speed[24], abs=1e-9) and speed[23] < 0.1 * speed.max()  # C1: at rest there


def test_offset_chains_the_cycles_by_the_rigid_transform_from_first_to_last_pose():
    keys = [
        {"time": 0, "location": [0, 0, 0], "rotation": {"euler": [0, 0, 0]}},
        {"time": 0.5, "location": [0.5, 0.1, 0], "rotation": {"euler": [0, 0, 15]}},
        {"time": 1, "location": [1, 0.3, 0], "rotation": {"euler": [0, 0, 30]}},
    ]
    animation = anim.from_dict(preset(keys, loop="offset", repeat=4))
    s = motion.sample(animation)["interpolating"]
    assert len(s) == 4 * 24 + 1
    yaw = np.degrees(rotations.to_euler(s.rotation)[:, 2])
    np.testing.assert_allclose(yaw[[0, 24, 48, 72]], [0, 30, 60, 90], atol=1e-9)
    turn = rotations.from_euler(np.radians([0, 0, 30]))
    one = s.location[24] - s.location[0]
    np.testing.assert_allclose(s.location[48] - s.location[24], rotations.rotate_vectors(turn, one), atol=1e-12)
    assert np.abs(np.diff(s.location, axis=0)).max() < 0.1  # continuous across the joints


def test_a_cycle_repeats_and_dumps_as_true():
    animation = anim.from_dict(preset(circle_keys(6), loop="cycle", repeat=3))
    s = motion.sample(animation)["interpolating"]
    period = 8 * 24
    np.testing.assert_allclose(s.location[:period], s.location[period : 2 * period], atol=1e-12)
    data = anim.to_dict(animation)
    assert data["loop"] is True and data["repeat"] == 3 and data["version"] == 2
    assert anim.to_dict(anim.from_dict(preset(circle_keys(6), loop=True)))["version"] == 1


REFUSALS = [
    ({"rotation": {"interpolation": "follow_path", "forward_axis": "W"}}, "rotation.forward_axis", "valid: X, -X"),
    ({"rotation": {"interpolation": "follow_path", "up": [0, 0, 0]}}, "rotation.up", "zero up vector"),
    ({"rotation": {"interpolation": "follow_path", "bank": 1.5}}, "rotation.bank", "out of range"),
    ({"rotation": {"interpolation": "follow_path", "max_bank": 120}}, "rotation.max_bank", "out of range"),
    ({"rotation": {"interpolation": "follow_path", "frame": "frenet"}}, "rotation.frame", "valid: up, minimal"),
    (
        {"rotation": {"interpolation": "slerp", "bank": 1.0}},
        "rotation.bank",
        "needs rotation.interpolation follow_path",
    ),
    ({"rotation": {"interpolation": "squad", "up": [0, 0, 1]}}, "rotation.up", "needs rotation.interpolation"),
    ({"loop": "ping_pong", "rotation": {"interpolation": "follow_path"}}, "loop", "turn the avatar round"),
    ({"loop": "offset", "repeat": 0}, "repeat", "at least 1"),
    ({"loop": "offset", "repeat": 2.5}, "repeat", "whole number"),
    ({"repeat": 3}, "repeat", "repeats a loop"),
    ({"loop": "bounce"}, "loop", "one of none, cycle, ping_pong, offset"),
    ({"loop": "offset", "repeat": 200000}, "repeat", "at most 100,000 frames"),
]


@pytest.mark.parametrize(("top", "path", "reason"), REFUSALS, ids=[r[1] + ":" + r[2] for r in REFUSALS])
def test_path_and_loop_options_are_refused_at_their_field(top, path, reason):
    keys = [{"time": 0, "location": [0, 0, 0]}, {"time": 1, "location": [1, 1, 0]}, {"time": 2, "location": [2, 0, 0]}]
    with pytest.raises(anim.PresetError) as info:
        anim.from_dict(preset(keys, **top), source=SOURCE)
    assert (info.value.path, reason in info.value.reason) == (path, True), str(info.value)


def test_a_straight_segment_along_up_is_refused_and_version_1_cannot_use_them():
    keys = [
        {"time": 0, "location": [0, 0, 0]},
        {"time": 1, "location": [0, 0, 2], "interpolation": "linear"},
        {"time": 2, "location": [0, 1, 3]},
    ]
    keys[0]["interpolation"] = "linear"
    with pytest.raises(anim.PresetError, match=r"keys\[1\].location: the straight segment from keys\[0\] runs along"):
        anim.from_dict(preset(keys, rotation={"interpolation": "follow_path"}), source=SOURCE)
    keys = [{"time": 0, "location": [0, 0, 0]}, {"time": 1, "location": [1, 0, 0]}]
    for top, path in (
        ({"loop": "offset"}, "loop"),
        ({"rotation": {"interpolation": "follow_path"}}, "rotation.interpolation"),
    ):
        with pytest.raises(anim.PresetError) as info:
            anim.from_dict({**preset(keys, **top), "version": 1}, source=SOURCE)
        assert info.value.path == path and "version 2" in info.value.reason
