"""core.placement: offsets, the frame grid, the relative placement and the rotation keys in each object's own mode.

Oracles: scipy's Rotation (an implementation independent of core.rotations) composing 4x4 rigid transforms and
converting Euler angles (lower-case axes: extrinsic, Blender's convention) and rotation vectors; the definitions of
the offsets.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from canned_animations.core import placement, rotations

#: float64 round trips through scipy and core: radians, metres.
TOL = 1e-10
ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")


def wxyz(r: Rotation) -> np.ndarray:
    return np.roll(r.as_quat(), 1, axis=-1)


def rotation_of(q) -> Rotation:
    return Rotation.from_quat(np.roll(np.asarray(q), -1, axis=-1))


def scipy_euler(angles, order: str) -> Rotation:
    """Blender's mode ABC (about fixed axes, A first) is scipy's extrinsic 'abc' with the angles in that order."""
    angles = np.asarray(angles)
    return Rotation.from_euler(order.lower(), angles[..., ["XYZ".index(c) for c in order]])


def smooth_path(rng, m: int, n: int, *, speed: float = 0.2) -> np.ndarray:
    """``(m, n, 4)`` sign-continuous unit quaternions of random smooth motions (small random rotation steps)."""
    steps = Rotation.from_rotvec(rng.normal(scale=speed, size=(m * n, 3)))
    start = Rotation.random(m, random_state=rng)
    out = np.empty((m, n, 4))
    current = start
    for i in range(n):  # test data only
        current = steps[i * m : (i + 1) * m] * current
        out[:, i] = wxyz(current)
    return placement.continuous_quaternions(out, out[:, 0])


# --------------------------------------------------------------------------------------------------------------------
# offsets and the grid


def test_offsets_by_name():
    names = ["c", "a", "b10", "b2"]
    np.testing.assert_allclose(placement.time_offsets(names, stagger=0.5), [1.5, 0.0, 0.5, 1.0])


def test_offsets_by_distance_ties_in_name_order():
    names = ["d", "c", "b", "a"]
    offsets = placement.time_offsets(names, stagger=1.0, order="distance", distances=[0.0, 2.0, 1.0, 2.0])
    np.testing.assert_allclose(offsets, [0.0, 3.0, 1.0, 2.0])


def test_random_offsets_are_seeded_and_follow_the_names():
    names = [f"o{i}" for i in range(50)]
    a = placement.time_offsets(names, random_offset=0.3, seed=4)
    b = placement.time_offsets(names[::-1], random_offset=0.3, seed=4)[::-1]
    c = placement.time_offsets(names, random_offset=0.3, seed=5)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert a.min() >= 0 and a.max() < 0.3 and np.ptp(a) > 0.2
    by_distance = placement.time_offsets(names, random_offset=0.3, seed=4, order="distance", distances=np.arange(50))
    np.testing.assert_array_equal(by_distance, a)  # the random part is drawn in name order, whatever the order


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"stagger": -0.1}, "stagger must be"),
        ({"random_offset": float("inf")}, "random_offset must be"),
        ({"seed": 1.5}, "seed must be"),
        ({"seed": True}, "seed must be"),
        ({"order": "random"}, "order must be one of"),
        ({"order": "distance"}, "needs the distances"),
        ({"order": "distance", "distances": [1.0]}, "distances: expected 2"),
    ],
)
def test_offset_refusals(options, message):
    with pytest.raises(ValueError, match=message):
        placement.time_offsets(["a", "b"], **options)
    with pytest.raises(ValueError, match="each object once"):
        placement.time_offsets(["a", "a"])


def test_frame_grid():
    frames = np.arange(0, 25)
    grid, times = placement.frame_grid(frames, [0.0, 2 / 24, 0.1], 24.0, start=10)
    assert grid.shape == (3, 26)  # one more frame: 0.1 s is 2.4 frames
    np.testing.assert_array_equal(grid[:, 0], [10, 12, 12])
    np.testing.assert_allclose(times, (grid - 10) / 24.0 - np.array([[0.0], [2 / 24], [0.1]]), atol=1e-15)
    assert (times[:, 0] <= 0).all() and (times[:, -1] >= 1.0).all()  # each covers its start and its end
    whole, _ = placement.frame_grid(frames, [0.0, 1.0], 24.0)
    assert whole.shape == (2, 25)


def test_shared_times():
    times = np.array([[0.0, 0.1, 0.2], [0.1 + 1e-12, 0.2, 0.3]])
    instants, index = placement.shared_times(times)
    assert len(instants) == 4
    np.testing.assert_allclose(instants[index].reshape(times.shape), times, atol=placement.TIME_QUANTUM)


# --------------------------------------------------------------------------------------------------------------------
# relative placement


def test_relative_poses_are_the_rigid_composition():
    """B · M0⁻¹ · M(t) as 4x4 matrices (scipy), the scale S * s / s0."""
    rng = np.random.default_rng(3)
    m, n = 5, 7
    location, rotation = rng.normal(size=(m, n, 3)), smooth_path(rng, m, n)
    scale = rng.uniform(0.5, 2.0, size=(m, n, 3))
    first = (rng.normal(size=3), wxyz(Rotation.random(random_state=rng)), np.array([2.0, -1.0, 0.5]))
    base = (rng.normal(size=(m, 3)), wxyz(Rotation.random(m, random_state=rng)), rng.uniform(0.5, 3, size=(m, 3)))
    moved, turned, scaled = placement.relative_poses(location, rotation, scale, first=first, base=base)

    def rigid(loc, q):
        out = np.zeros((*np.shape(loc)[:-1], 4, 4))
        out[..., :3, :3] = rotation_of(np.reshape(q, (-1, 4))).as_matrix().reshape(*np.shape(loc)[:-1], 3, 3)
        out[..., :3, 3] = loc
        out[..., 3, 3] = 1.0
        return out

    want = rigid(base[0], base[1])[:, None] @ np.linalg.inv(rigid(first[0], first[1])) @ rigid(location, rotation)
    np.testing.assert_allclose(moved, want[..., :3, 3], atol=TOL)
    got_matrix = rotation_of(turned.reshape(-1, 4)).as_matrix().reshape(m, n, 3, 3)
    np.testing.assert_allclose(got_matrix, want[..., :3, :3], atol=TOL)
    np.testing.assert_allclose(scaled, base[2][:, None] * scale / first[2], atol=TOL)


def test_relative_at_the_first_pose_is_the_base():
    first = (np.array([1.0, 2, 3]), wxyz(Rotation.from_euler("z", 40, degrees=True)), np.array([2.0, 2, 2]))
    base = (np.array([[5.0, 0, 0]]), wxyz(Rotation.from_euler("x", 70, degrees=True))[None], np.array([[1.0, 3, 1]]))
    pose = (first[0][None, None], first[1][None, None], first[2][None, None])
    moved, turned, scaled = placement.relative_poses(*pose, first=first, base=base)
    np.testing.assert_allclose(moved[0, 0], base[0][0], atol=TOL)
    assert abs(abs(np.dot(turned[0, 0], base[1][0])) - 1) < TOL
    np.testing.assert_allclose(scaled[0, 0], base[2][0], atol=TOL)


# --------------------------------------------------------------------------------------------------------------------
# rotations in the object's own mode


@pytest.mark.parametrize("order", ORDERS)
def test_continuous_euler_is_the_rotation_and_continuous(order):
    rng = np.random.default_rng(11)
    q = smooth_path(rng, 20, 200, speed=0.15)
    reference = rng.uniform(-20, 20, size=(20, 3))  # many turns: the keys start next to them
    euler = placement.continuous_euler(q, order, reference)
    got = scipy_euler(euler.reshape(-1, 3), order)
    assert (got.inv() * rotation_of(q.reshape(-1, 4))).magnitude().max() < 1e-9
    assert np.abs(euler[:, 0] - reference).max() <= np.pi + 1e-9
    steps = np.abs(np.diff(euler, axis=1))
    assert steps.max() <= np.pi + 1e-9
    # Each frame on the nearer branch: the other representation of the same rotation (at its nearest turns) is never
    # closer to the previous frame.
    other = placement.other_euler_branch(euler[:, 1:], order)
    other_steps = np.abs((other - euler[:, :-1] + np.pi) % (2 * np.pi) - np.pi)
    assert (steps.sum(axis=-1) <= other_steps.sum(axis=-1) + 1e-9).all()


def test_other_euler_branch_is_the_same_rotation():
    rng = np.random.default_rng(2)
    for order in ORDERS:
        e = rng.uniform(-3, 3, size=(40, 3))
        other = placement.other_euler_branch(e, order)
        assert (scipy_euler(e, order).inv() * scipy_euler(other, order)).magnitude().max() < 1e-12


def test_euler_holds_turns_past_pi():
    """A steady spin about Z by 3 turns: the angle runs on (a principal-range conversion would wrap it)."""
    angle = np.linspace(0, 6 * np.pi, 200)
    q = wxyz(Rotation.from_euler("z", angle[:, None]))[None]
    q = placement.continuous_quaternions(q, q[:, 0])
    euler = placement.continuous_euler(q, "XYZ", np.zeros((1, 3)))
    np.testing.assert_allclose(euler[0, :, 2], angle, atol=1e-9)


def test_axis_angle_is_the_rotation_axis_on_one_side():
    rng = np.random.default_rng(5)
    q = smooth_path(rng, 10, 150)
    reference = np.concatenate([rng.uniform(-15, 15, size=(10, 1)), rng.normal(size=(10, 3))], axis=1)
    aa = placement.continuous_axis_angle(q, reference)
    got = Rotation.from_rotvec((aa[..., 1:] * aa[..., :1]).reshape(-1, 3))
    assert (got.inv() * rotation_of(q.reshape(-1, 4))).magnitude().max() < 1e-9
    np.testing.assert_allclose(np.linalg.norm(aa[..., 1:], axis=-1), 1.0, atol=1e-12)
    assert np.einsum("mnk,mnk->mn", aa[:, 1:, 1:], aa[:, :-1, 1:]).min() > 0
    assert np.abs(np.diff(aa[..., 0], axis=1)).max() < 1.0
    assert np.abs(aa[:, 0, 0] - reference[:, 0]).max() <= np.pi + 1e-9


def test_axis_angle_through_the_identity_keeps_its_axis():
    angle = np.linspace(-0.5, 0.5, 11)  # passes 0 exactly: no axis there
    q = wxyz(Rotation.from_rotvec(angle[:, None] * np.array([0.0, 0.0, 1.0])))[None]
    aa = placement.continuous_axis_angle(placement.continuous_quaternions(q, q[:, 0]), np.array([[0, 0, 0, -1.0]]))
    np.testing.assert_allclose(aa[0, :, 1:], np.tile([0, 0, -1.0], (11, 1)), atol=1e-12)
    np.testing.assert_allclose(aa[0, :, 0], -angle, atol=1e-12)


def test_quaternions_follow_the_reference_sign():
    q = np.array([[[1.0, 0, 0, 0], [-0.99, -0.1, 0, 0], [0.98, 0.2, 0, 0]]])
    q = rotations.normalize(q)
    out = placement.continuous_quaternions(q, np.array([[-1.0, 0, 0, 0]]))
    assert out[0, 0, 0] < 0 and np.einsum("nk,nk->n", out[0, 1:], out[0, :-1]).min() > 0


def test_axis_angle_quaternions():
    """Blender's axis-angle: the axis normalised, a zero axis the identity whatever the angle."""
    aa = np.array([[np.pi / 2, 0, 0, 2.0], [1.0, 0, 0, 0]])
    np.testing.assert_allclose(
        placement.axis_angle_quaternions(aa), [[np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)], [1.0, 0, 0, 0]]
    )


def test_quaternions_of_each_rotation_mode():
    """Blender's values in each mode as unit wxyz (scipy's Rotation for the Euler orders, its angles in the order's
    sequence; zero quaternion and zero axis the identity, as Blender)."""
    angles = np.radians([[30.0, -50.0, 120.0], [0.0, 90.0, 0.0]])
    for order in ("XYZ", "ZXY", "YZX"):
        want = Rotation.from_euler(order.lower(), angles[:, ["XYZ".index(c) for c in order]]).as_quat()[:, [3, 0, 1, 2]]
        got = placement.quaternions_of(angles, order)
        assert np.abs(np.abs(np.sum(got * want, axis=1)) - 1).max() < 1e-12
    quats = placement.quaternions_of([[2.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]], "QUATERNION")
    np.testing.assert_allclose(quats, [[1, 0, 0, 0], [1, 0, 0, 0]], atol=1e-15)
    turns = placement.quaternions_of([[math.pi, 0.0, 0.0, 2.0], [1.0, 0.0, 0.0, 0.0]], "AXIS_ANGLE")
    np.testing.assert_allclose(turns, [[0, 0, 0, 1], [1, 0, 0, 0]], atol=1e-15)
