"""Tests of canned_animations.core.rotations: closed forms from the course text, scipy / Blender as oracles,
invariants, edge cases and hypothesis properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation, RotationSpline, Slerp

from canned_animations.core import rotations as R

EXACT = 1e-12  # pure-math identities
ROUND = 1e-9  # round trips through atan2 / conditioning-sensitive paths
BLENDER_TOL = 1e-6  # mathutils stores float32
FD_STEP = 1e-5  # seconds, finite-difference step for angular velocity
C1_TOL = 1e-7  # rad/s: O(FD_STEP^2) truncation (measured ~4e-9) of the one-sided estimates + ~1e-10 rounding
KINK_MIN = 1e-2  # rad/s: a genuine C0 kink (slerp keys) must exceed this, proving the C1 check can fail
# rad/s: velocity_jump's floor on a C2 curve at the RotationSpline test's keys (measured 1.2e-9 for scipy's
# RotationSpline, 1.6e-9 .. 1.8e-9 for squad): a curve under it is as smooth as the C2 oracle as far as FD can tell
FD_JUMP_FLOOR = 1e-8
# squad's largest angle from RotationSpline is at most this fraction of piecewise slerp's (measured 0.11 vs 0.70 rad):
# with the same keys, squad follows the smooth C2 path instead of cutting the corners at the keys
SQUAD_VS_SLERP_DEVIATION = 0.5

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
RNG_SEED = 20240501


def rng():
    return np.random.default_rng(RNG_SEED)


def to_scipy(q):
    return Rotation.from_quat(np.roll(np.asarray(q), -1, axis=-1))  # wxyz -> xyzw


def from_scipy(rot):
    return np.roll(rot.as_quat(), 1, axis=-1)


def rot_dist(a, b):
    """Component distance of two quaternion arrays up to the sign of each row."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.minimum(np.abs(a - b).max(axis=-1), np.abs(a + b).max(axis=-1))))


def angle_diff(a, b):
    """Largest angular difference, wrapped (so π and -π are equal)."""
    return float(np.max(np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b)))))))


def random_unit(n, gen=None):
    gen = gen or rng()
    q = gen.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def random_angles(n, order, gen, margin=1e-2):
    """Principal-branch Euler angles [x, y, z] with the middle angle at least `margin` from ±90°."""
    a = gen.uniform(-np.pi + margin, np.pi - margin, size=(n, 3))
    mid = "XYZ".index(order[1])
    a[:, mid] = gen.uniform(-np.pi / 2 + margin, np.pi / 2 - margin, size=n)
    return a


def scipy_euler(angles, order):
    """Blender mode `order` with [x, y, z] angles as scipy's extrinsic lower-case sequence."""
    cols = ["XYZ".index(c) for c in order]
    return Rotation.from_euler(order.lower(), np.asarray(angles)[..., cols])


unit_quats = arrays(np.float64, 4, elements=st.floats(-1.0, 1.0, allow_nan=False)).filter(
    lambda q: np.linalg.norm(q) > 0.1
)
fractions = st.floats(0.0, 1.0, allow_nan=False)


# ----------------------------------------------------------------------------------------------------------------------
# algebra

UNITS = {"1": [1, 0, 0, 0], "i": [0, 1, 0, 0], "j": [0, 0, 1, 0], "k": [0, 0, 0, 1]}
# The seed's multiplication table: row × column.
TABLE = {
    ("1", "1"): "1", ("1", "i"): "i", ("1", "j"): "j", ("1", "k"): "k",
    ("i", "1"): "i", ("i", "i"): "-1", ("i", "j"): "k", ("i", "k"): "-j",
    ("j", "1"): "j", ("j", "i"): "-k", ("j", "j"): "-1", ("j", "k"): "i",
    ("k", "1"): "k", ("k", "i"): "j", ("k", "j"): "-i", ("k", "k"): "-1",
}  # fmt: skip


@pytest.mark.parametrize(("row", "col"), list(TABLE))
def test_multiplication_table_of_the_seed(row, col):
    expected = TABLE[(row, col)]
    sign = -1.0 if expected.startswith("-") else 1.0
    np.testing.assert_array_equal(R.multiply(UNITS[row], UNITS[col]), sign * np.array(UNITS[expected.lstrip("-")]))


def test_multiply_matches_scipy_composition_and_broadcasts():
    a, b = random_unit(200), random_unit(200, np.random.default_rng(1))
    assert rot_dist(R.multiply(a, b), from_scipy(to_scipy(a) * to_scipy(b))) < EXACT
    assert R.multiply(a[:1], b).shape == (200, 4)


@settings(derandomize=True, deadline=None)
@given(unit_quats, unit_quats, unit_quats)
def test_multiply_is_associative_and_norm_multiplicative(a, b, c):
    lhs = R.multiply(R.multiply(a, b), c)
    assert np.abs(lhs - R.multiply(a, R.multiply(b, c))).max() < EXACT
    assert abs(R.norm(R.multiply(a, b)) - R.norm(a) * R.norm(b)) < EXACT


def test_conjugate_inverse_norm_for_non_unit_quaternions():
    q = np.random.default_rng(2).normal(size=(50, 4)) * 3.0
    np.testing.assert_array_equal(R.conjugate(q), q * [1, -1, -1, -1])
    n2 = np.sum(q * q, axis=1)
    assert np.abs(R.inverse(q) - R.conjugate(q) / n2[:, None]).max() < EXACT
    assert np.abs(R.multiply(q, R.inverse(q)) - IDENTITY).max() < EXACT
    assert np.abs(R.multiply(R.inverse(q), q) - IDENTITY).max() < EXACT
    assert np.abs(R.norm(q) - np.sqrt(n2)).max() < EXACT
    assert np.abs(R.norm(R.normalize(q)) - 1.0).max() < EXACT
    assert np.abs(R.dot(q, q) - n2).max() < EXACT * n2.max()


@pytest.mark.parametrize("fn", [R.inverse, R.normalize, R.log, R.to_matrix, lambda q: R.power(q, 0.5)])
def test_zero_quaternion_raises(fn):
    with pytest.raises(ValueError, match="zero quaternion"):
        fn(np.zeros(4))


def test_bad_shapes_and_nan_raise():
    with pytest.raises(ValueError, match="shape"):
        R.multiply([1.0, 0, 0], IDENTITY)
    with pytest.raises(ValueError, match="NaN"):
        R.normalize([np.nan, 0, 0, 1])


def test_exp_log_closed_forms_and_round_trip():
    gen = np.random.default_rng(3)
    q = gen.normal(size=(100, 4)) * 2.0
    assert np.abs(R.exp(R.log(q)) - q).max() < EXACT * 10
    axis = gen.normal(size=(100, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    alpha = gen.uniform(0.0, np.pi * 0.99, 100)
    unit = np.concatenate((np.cos(alpha)[:, None], np.sin(alpha)[:, None] * axis), axis=1)
    # The seed's exponential form: q = e^{n α} = cos α + n sin α, so ln q = (0, n α).
    assert np.abs(R.log(unit) - np.concatenate((np.zeros((100, 1)), alpha[:, None] * axis), axis=1)).max() < EXACT
    assert np.abs(R.exp([0.0, 0.0, 0.0, 0.0]) - IDENTITY).max() == 0.0
    assert np.abs(R.log([2.0, 0, 0, 0]) - [np.log(2.0), 0, 0, 0]).max() < EXACT
    # negative real: the documented axis choice, and it still exponentiates back
    assert np.abs(R.exp(R.log([-2.0, 0, 0, 0])) - [-2.0, 0, 0, 0]).max() < EXACT


def test_power_changes_angle_not_axis_and_scales_norm():
    gen = np.random.default_rng(4)
    axis = gen.normal(size=(60, 3))
    angle = gen.uniform(-3.0, 3.0, 60)
    t = gen.uniform(-2.0, 2.0, 60)
    q = R.from_axis_angle(axis, angle)
    assert np.abs(R.power(q, t) - R.from_axis_angle(axis, t * angle)).max() < EXACT
    scaled = 1.7 * q
    assert np.abs(R.norm(R.power(scaled, t)) - 1.7**t).max() < EXACT * 10
    half = R.power(scaled, 0.5)
    assert np.abs(R.multiply(half, half) - scaled).max() < EXACT * 10


def test_axis_angle_matches_seed_and_scipy():
    gen = np.random.default_rng(5)
    axis = gen.normal(size=(100, 3))
    angle = gen.uniform(0.0, np.pi, 100)
    q = R.from_axis_angle(axis, angle)
    n = axis / np.linalg.norm(axis, axis=1, keepdims=True)
    expected = np.concatenate((np.cos(angle / 2)[:, None], np.sin(angle / 2)[:, None] * n), axis=1)
    assert np.abs(q - expected).max() < EXACT
    assert rot_dist(q, from_scipy(Rotation.from_rotvec(n * angle[:, None]))) < EXACT
    back_axis, back_angle = R.to_axis_angle(-q)  # sign of q must not matter
    assert np.abs(back_angle - angle).max() < ROUND
    assert np.abs(back_axis - n).max() < ROUND
    ident_axis, ident_angle = R.to_axis_angle(IDENTITY)
    assert ident_angle == 0.0 and np.linalg.norm(ident_axis) == 1.0
    with pytest.raises(ValueError, match="axis"):
        R.from_axis_angle([0.0, 0.0, 0.0], 1.0)


def test_matrix_matches_seed_scipy_and_is_a_rotation():
    q = random_unit(500)
    m = R.to_matrix(q)
    assert np.abs(m - to_scipy(q).as_matrix()).max() < EXACT
    assert np.abs(m @ np.swapaxes(m, -1, -2) - np.eye(3)).max() < EXACT
    assert np.abs(np.linalg.det(m) - 1.0).max() < EXACT
    # non-unit input describes the same rotation
    assert np.abs(R.to_matrix(3.0 * q) - m).max() < EXACT


def test_from_matrix_is_robust_near_half_turns():
    gen = np.random.default_rng(6)
    q = random_unit(300, gen)
    # rotations by ~π (w ≈ 0), where the trace-only formula divides by ~0
    axis = gen.normal(size=(300, 3))
    near_pi = R.from_axis_angle(axis, np.pi - gen.uniform(0.0, 1e-8, 300))
    for qs in (q, near_pi, np.eye(4)):
        back = R.from_matrix(R.to_matrix(qs))
        assert rot_dist(back, qs) < EXACT
        assert np.all(back[..., 0] >= 0.0)
        assert rot_dist(back, from_scipy(Rotation.from_matrix(R.to_matrix(qs)))) < EXACT
    with pytest.raises(ValueError, match="determinant"):
        R.from_matrix(-np.eye(3))


def test_rotate_vectors_agrees_with_matrix_scipy_and_sandwich():
    gen = np.random.default_rng(7)
    q = gen.normal(size=(200, 4))  # non-unit on purpose
    v = gen.normal(size=(200, 3))
    out = R.rotate_vectors(q, v)
    assert np.abs(out - np.einsum("nij,nj->ni", R.to_matrix(q), v)).max() < EXACT
    assert np.abs(out - to_scipy(q).apply(v)).max() < EXACT
    pure = np.concatenate((np.zeros((200, 1)), v), axis=1)
    sandwich = R.multiply(R.multiply(q, pure), R.inverse(q))
    assert np.abs(sandwich[:, 1:] - out).max() < EXACT
    assert np.abs(np.linalg.norm(out, axis=1) - np.linalg.norm(v, axis=1)).max() < EXACT


def test_angle_between():
    gen = np.random.default_rng(8)
    q0, q1 = random_unit(300, gen), random_unit(300, gen)
    ang = R.angle_between(q0, q1)
    assert np.all((ang >= 0.0) & (ang <= np.pi))
    assert np.abs(ang - (to_scipy(q0).inv() * to_scipy(q1)).magnitude()).max() < ROUND
    assert np.abs(R.angle_between(q0, -q1) - ang).max() < EXACT
    assert np.abs(R.angle_between(q0, -q0)).max() < EXACT
    # tiny angles stay accurate (arccos of the dot product would give ~1e-8 noise here)
    tiny = R.multiply(q0, R.from_axis_angle(gen.normal(size=(300, 3)), 1e-9))
    assert np.abs(R.angle_between(q0, tiny) - 1e-9).max() < 1e-20 + 1e-6 * 1e-9


# ----------------------------------------------------------------------------------------------------------------------
# Euler angles


@pytest.mark.parametrize("order", R.EULER_ORDERS)
def test_euler_matches_scipy_extrinsic(order):
    angles = random_angles(300, order, np.random.default_rng(9))
    expected = scipy_euler(angles, order)
    assert rot_dist(R.from_euler(angles, order), from_scipy(expected)) < EXACT
    assert np.abs(R.euler_to_matrix(angles, order) - expected.as_matrix()).max() < EXACT
    assert np.abs(R.to_matrix(R.from_euler(angles, order)) - R.euler_to_matrix(angles, order)).max() < EXACT


def test_mode_xyz_is_rz_ry_rx():
    x, y, z = 0.3, -0.7, 1.1
    m = R.euler_to_matrix([x, y, z], "XYZ")
    rx, ry, rz = (R.euler_to_matrix(np.eye(3)[i] * a, "XYZ") for i, a in enumerate((x, y, z)))
    assert np.abs(m - rz @ ry @ rx).max() < EXACT
    assert np.abs(rz - [[np.cos(z), -np.sin(z), 0], [np.sin(z), np.cos(z), 0], [0, 0, 1]]).max() < EXACT


@pytest.mark.parametrize("order", R.EULER_ORDERS)
def test_euler_round_trips_away_from_gimbal_lock(order):
    gen = np.random.default_rng(10)
    angles = random_angles(500, order, gen)
    assert angle_diff(R.to_euler(R.from_euler(angles, order), order), angles) < ROUND
    assert angle_diff(R.matrix_to_euler(R.euler_to_matrix(angles, order), order), angles) < ROUND
    q = random_unit(500, gen)
    e = R.to_euler(q, order)
    mid = "XYZ".index(order[1])
    assert np.all(np.abs(e[:, mid]) <= np.pi / 2) and np.all(np.abs(e) <= np.pi)
    assert rot_dist(R.from_euler(e, order), q) < EXACT
    # scipy's as_euler picks the same principal branch
    cols = ["XYZ".index(c) for c in order]
    assert angle_diff(e[:, cols], to_scipy(q).as_euler(order.lower())) < ROUND


@pytest.mark.parametrize("order", R.EULER_ORDERS)
def test_gimbal_lock_sets_last_angle_to_zero(order):
    angles = np.array([0.3, 0.7, -0.4])
    i, j, k = ("XYZ".index(c) for c in order)
    for mid in (np.pi / 2, -np.pi / 2):
        angles[j] = mid
        q = R.from_euler(angles, order)
        e = R.to_euler(q, order)
        assert e[k] == 0.0
        assert abs(e[j] - mid) < ROUND
        assert rot_dist(R.from_euler(e, order), q) < EXACT


def test_unknown_euler_mode_lists_valid_modes():
    for bad in ("xyz", "XYX", "ABC", 3):
        with pytest.raises(ValueError, match="XYZ, XZY, YXZ, YZX, ZXY, ZYX"):
            R.from_euler([0.0, 0.0, 0.0], bad)
    with pytest.raises(ValueError, match="valid modes"):
        R.to_euler(IDENTITY, "QXZ")


@pytest.fixture(scope="module")
def mathutils():
    pytest.importorskip("bpy")
    import mathutils

    return mathutils


@pytest.mark.blender
@pytest.mark.parametrize("order", R.EULER_ORDERS)
def test_euler_matches_blender_mathutils(mathutils, order):
    gen = np.random.default_rng(11)
    for angles in random_angles(100, order, gen, margin=0.0):
        euler = mathutils.Euler(angles.tolist(), order)
        assert rot_dist(R.from_euler(angles, order), np.array(euler.to_quaternion())) < BLENDER_TOL
        assert np.abs(R.euler_to_matrix(angles, order) - np.array(euler.to_matrix())).max() < BLENDER_TOL
    mid = "XYZ".index(order[1])
    same_branch = 0
    for q in random_unit(100, gen):
        mine = R.to_euler(q, order)
        theirs = np.array(mathutils.Quaternion(q.tolist()).to_euler(order))
        assert rot_dist(R.from_euler(theirs, order), q) < BLENDER_TOL
        if abs(theirs[mid]) <= np.pi / 2 - BLENDER_TOL:
            # Blender returned the principal branch: the angles must agree
            assert angle_diff(mine, theirs) < BLENDER_TOL * 10
            same_branch += 1
        else:
            # Blender picked the other branch because its sum of |angles| is smaller
            assert np.abs(theirs).sum() <= np.abs(mine).sum() + BLENDER_TOL
    assert same_branch > 50  # the comparison above is not vacuous


@pytest.mark.blender
@pytest.mark.parametrize("order", R.EULER_ORDERS)
def test_gimbal_lock_agrees_with_blender(mathutils, order):
    angles = np.array([0.3, 0.7, -0.4])
    angles["XYZ".index(order[1])] = np.pi / 2
    theirs = np.array(mathutils.Euler(angles.tolist(), order).to_matrix().to_euler(order))
    assert angle_diff(R.to_euler(R.from_euler(angles, order), order), theirs) < BLENDER_TOL


def test_zxz_matches_scipy_intrinsic_and_round_trips():
    gen = np.random.default_rng(12)
    alpha, gamma = gen.uniform(-np.pi + 1e-2, np.pi - 1e-2, (2, 300))
    beta = gen.uniform(1e-2, np.pi - 1e-2, 300)
    q = R.from_zxz(alpha, beta, gamma)
    assert rot_dist(q, from_scipy(Rotation.from_euler("ZXZ", np.c_[alpha, beta, gamma]))) < EXACT
    # α about z, then β about the moving N (x') axis, then γ about the moving Z (z'') axis
    n_axis = R.rotate_vectors(R.from_axis_angle([0, 0, 1], alpha), np.array([1.0, 0, 0]))
    first_two = R.multiply(R.from_axis_angle(n_axis, beta), R.from_axis_angle([0, 0, 1], alpha))
    z_axis = R.rotate_vectors(first_two, np.array([0.0, 0, 1]))
    assert rot_dist(R.multiply(R.from_axis_angle(z_axis, gamma), first_two), q) < EXACT
    a, b, c = R.to_zxz(q)
    assert angle_diff(np.c_[a, b, c], np.c_[alpha, beta, gamma]) < ROUND
    qr = random_unit(300, gen)
    a, b, c = R.to_zxz(qr)
    assert np.all((b >= 0) & (b <= np.pi))
    assert rot_dist(R.from_zxz(a, b, c), qr) < EXACT
    for beta_lock in (0.0, np.pi):
        q_lock = R.from_zxz(0.3, beta_lock, 0.5)
        a, b, c = R.to_zxz(q_lock)
        assert c == 0.0 and rot_dist(R.from_zxz(a, b, c), q_lock) < EXACT


def test_gimbal_proximity():
    deg = np.radians
    e = np.zeros((6, 3))
    e[:, 1] = deg([90.0, -90.0, 0.0, 80.0, 135.0, 270.0])
    np.testing.assert_allclose(R.gimbal_proximity(e, "XYZ"), [0.0, 0.0, 90.0, 10.0, 45.0, 0.0], atol=ROUND)
    # mode ZXY applies x second: the y column no longer matters
    np.testing.assert_allclose(R.gimbal_proximity(e, "ZXY"), np.full(6, 90.0), atol=ROUND)
    locked = R.to_euler(R.from_euler([0.2, deg(89.0), 0.1], "XYZ"), "XYZ")
    assert abs(R.gimbal_proximity(locked, "XYZ") - 1.0) < ROUND
    with pytest.raises(ValueError, match="valid modes"):
        R.gimbal_proximity(e, "XY")


# ----------------------------------------------------------------------------------------------------------------------
# slerp


def power_form(q0, q1, t):
    """The seed's SLERP(q0, q1; t) = q0 (q0^-1 q1)^t on the short arc."""
    q0, q1 = R.normalize(q0), R.normalize(q1)
    if R.dot(q0, q1) < 0:
        q1 = -q1
    rel = R.multiply(R.inverse(q0), q1)
    return R.multiply(q0, R.power(rel[None, :], np.asarray(t)))


def test_slerp_seed_example_80_degrees_about_x():
    q1 = R.from_axis_angle([1.0, 0, 0], np.radians(80.0))
    q = R.slerp(IDENTITY, q1, [0.25])
    axis, angle = R.to_axis_angle(q)
    assert abs(np.degrees(angle[0]) - 20.0) < ROUND
    assert np.abs(axis[0] - [1, 0, 0]).max() < EXACT


def test_slerp_endpoints_unit_norm_and_scipy():
    gen = np.random.default_rng(13)
    t = np.linspace(0.0, 1.0, 101)
    for q0, q1 in zip(random_unit(20, gen), random_unit(20, gen), strict=True):
        q = R.slerp(q0, q1, t)
        assert q.shape == (101, 4)
        assert np.abs(np.linalg.norm(q, axis=1) - 1.0).max() < EXACT
        assert rot_dist(q[[0, -1]], np.stack((q0, q1))) < EXACT
        ref = Slerp([0.0, 1.0], to_scipy(np.stack((q0, q1))))(t)
        assert rot_dist(q, from_scipy(ref)) < ROUND
        assert rot_dist(q, power_form(q0, q1, t)) < EXACT


def test_slerp_constant_angular_speed_and_total_angle_at_most_pi():
    gen = np.random.default_rng(14)
    t = np.linspace(0.0, 1.0, 201)
    for q0, q1 in zip(random_unit(20, gen), random_unit(20, gen), strict=True):
        q = R.slerp(q0, q1, t)
        steps = R.angle_between(q[:-1], q[1:])
        total = R.angle_between(q0, q1)
        assert total <= np.pi
        assert np.abs(steps - total / 200).max() < ROUND
        assert abs(steps.sum() - total) < ROUND  # the path is the short way, no detour


def test_slerp_edges():
    gen = np.random.default_rng(15)
    q0 = random_unit(1, gen)[0]
    t = np.linspace(0.0, 1.0, 11)
    # identical and antipodal (the same rotation): constant
    assert np.abs(R.slerp(q0, q0, t) - q0).max() < EXACT
    assert np.abs(R.slerp(q0, -q0, t) - q0).max() < EXACT
    # nearly antipodal in 4-D = a tiny rotation: goes the short way (angle stays tiny)
    near = -R.multiply(q0, R.from_axis_angle([0, 0, 1.0], 1e-6))
    assert R.angle_between(R.slerp(q0, near, t), q0).max() < 1e-6 + EXACT
    # 1e-9 apart and just either side of the nlerp threshold: the closed form q0 · e^{n t θ/2}
    axis = np.array([0.3, -0.2, 0.9])
    for theta in (1e-9, 2 * R.SLERP_NLERP_ANGLE * 0.999, 2 * R.SLERP_NLERP_ANGLE * 1.001, 1e-3):
        q1 = R.multiply(q0, R.from_axis_angle(axis, theta))
        expected = R.multiply(q0, R.from_axis_angle(np.broadcast_to(axis, (11, 3)), t * theta))
        assert np.abs(R.slerp(q0, q1, t) - expected).max() < EXACT
    # non-unit input is normalised
    q1 = random_unit(1, gen)[0]
    assert np.abs(R.slerp(5 * q0, 0.1 * q1, t) - R.slerp(q0, q1, t)).max() < EXACT
    assert R.slerp(q0, q1, 0.5).shape == (1, 4)


def test_slerp_rejects_bad_input():
    with pytest.raises(ValueError, match="zero quaternion"):
        R.slerp(np.zeros(4), IDENTITY, [0.5])
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        R.slerp(IDENTITY, IDENTITY, [0.5, 1.5])
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        R.slerp(IDENTITY, IDENTITY, [np.nan])
    with pytest.raises(ValueError, match="shape"):
        R.slerp(np.eye(4), IDENTITY, [0.5])


@settings(derandomize=True, deadline=None, max_examples=300)
@given(unit_quats, unit_quats, fractions)
def test_property_slerp_equals_power_form_and_is_unit(q0, q1, t):
    q = R.slerp(q0, q1, [t])
    assert abs(np.linalg.norm(q) - 1.0) < EXACT
    assert np.abs(q - power_form(q0, q1, [t])).max() < EXACT


# ----------------------------------------------------------------------------------------------------------------------
# key series

TIMES = np.array([0.0, 0.3, 1.5, 1.9, 3.2])  # non-uniform on purpose


def random_keys(n, gen, max_step=2.0):
    """Keys with bounded steps (rotations ≤ max_step rad between neighbours), signs scrambled."""
    steps = R.from_axis_angle(gen.normal(size=(n - 1, 3)), gen.uniform(0.3, max_step, n - 1))
    keys = [random_unit(1, gen)[0]]
    for s in steps:
        keys.append(R.multiply(s, keys[-1]))
    return np.array(keys) * gen.choice([-1.0, 1.0], size=(n, 1))


def closed_keys(n, gen):
    keys = random_keys(n, gen)
    keys[-1] = -keys[0]  # the seam, given with the other sign
    return keys


def velocity_jump(fn, t_key):
    """|ω_left - ω_right| at t_key from second-order one-sided extrapolations of finite-difference ω."""
    t = t_key + FD_STEP * np.arange(-2.0, 3.0)
    w = R.angular_velocity(fn(t), FD_STEP)  # at t_key - 1.5h, -0.5h, +0.5h, +1.5h
    left = 1.5 * w[1] - 0.5 * w[0]
    right = 1.5 * w[2] - 0.5 * w[3]
    return float(np.linalg.norm(left - right))


def test_make_sign_continuous():
    gen = np.random.default_rng(16)
    keys = random_keys(30, gen)
    fixed = R.make_sign_continuous(keys)
    assert np.all(np.sum(fixed[1:] * fixed[:-1], axis=1) >= 0.0)
    assert np.all(np.isin(np.round(np.sum(fixed * keys, axis=1), 12), [-1.0, 1.0]))
    np.testing.assert_array_equal(R.make_sign_continuous(fixed), fixed)
    assert np.any(np.sum(keys[1:] * keys[:-1], axis=1) < 0.0)  # the input did need fixing


def test_slerp_keys_passes_through_keys_and_is_slerp_per_segment():
    gen = np.random.default_rng(17)
    keys = random_keys(TIMES.size, gen)
    at_keys = R.slerp_keys(TIMES, keys, TIMES)
    assert rot_dist(at_keys, keys) < EXACT
    u = np.linspace(0.0, 1.0, 9)
    seg = R.slerp_keys(TIMES, keys, TIMES[2] + u * (TIMES[3] - TIMES[2]))
    assert rot_dist(seg, R.slerp(keys[2], keys[3], u)) < EXACT
    steps = R.angle_between(seg[:-1], seg[1:])
    assert np.ptp(steps) < ROUND  # constant angular speed inside a segment
    # C0 only: angular velocity jumps at the inner keys (this is what makes the C1 check below meaningful)
    for tk in TIMES[1:-1]:
        assert velocity_jump(lambda t: R.slerp_keys(TIMES, keys, t), tk) > KINK_MIN


def test_squad_passes_through_keys_and_is_c1_in_time():
    gen = np.random.default_rng(18)
    for _ in range(5):
        keys = random_keys(TIMES.size, gen)
        assert rot_dist(R.squad_keys(TIMES, keys, TIMES), keys) < EXACT
        for tk in TIMES[1:-1]:
            assert velocity_jump(lambda t, k=keys: R.squad_keys(TIMES, k, t), tk) < C1_TOL


def test_squad_closed_is_c1_across_the_seam_and_periodic():
    gen = np.random.default_rng(19)
    keys = closed_keys(TIMES.size, gen)
    period = TIMES[-1] - TIMES[0]
    fn = lambda t: R.squad_keys(TIMES, keys, t, closed=True)  # noqa: E731
    for tk in (TIMES[0], TIMES[-1], *TIMES[1:-1]):
        assert velocity_jump(fn, tk) < C1_TOL
    t = np.linspace(0.0, period, 50)
    assert rot_dist(fn(t), fn(t + 2 * period)) < ROUND
    assert rot_dist(fn(TIMES), np.vstack((keys[:-1], keys[:1]))) < EXACT
    # the open curve with the same keys has a kink at the seam (so the closed wrap-around really matters)
    open_fn = lambda t: R.squad_keys(TIMES, keys, np.mod(t, period))  # noqa: E731
    assert velocity_jump(open_fn, period) > KINK_MIN


def test_squad_with_two_keys_is_slerp_and_constant_rate_is_exact():
    gen = np.random.default_rng(20)
    q0, q1 = random_unit(2, gen)
    t = np.linspace(0.0, 2.0, 33)
    assert rot_dist(R.squad_keys([0.0, 2.0], [q0, q1], t), R.slerp(q0, q1, t / 2.0)) < EXACT
    # constant angular velocity about a fixed axis, keys at non-uniform times: reproduced exactly
    axis, rate = np.array([0.2, 0.9, -0.4]), 0.8
    spin = lambda tt: R.multiply(R.from_axis_angle(np.broadcast_to(axis, (len(tt), 3)), rate * tt), q0)  # noqa: E731
    tt = np.linspace(TIMES[0], TIMES[-1], 77)
    assert rot_dist(R.squad_keys(TIMES, spin(TIMES), tt), spin(tt)) < EXACT


def test_squad_smoothness_compares_with_scipy_rotation_spline():
    gen = np.random.default_rng(21)
    keys = random_keys(TIMES.size, gen, max_step=1.0)
    spline = RotationSpline(TIMES, to_scipy(keys))
    spline_fn = lambda t: from_scipy(spline(t))  # noqa: E731
    for tk in TIMES[1:-1]:
        # at the inner keys squad's angular-velocity jump is at the same finite-difference floor as the C2 oracle's
        assert velocity_jump(spline_fn, tk) < FD_JUMP_FLOOR
        assert velocity_jump(lambda t: R.squad_keys(TIMES, keys, t), tk) < FD_JUMP_FLOOR
    # between the keys (same keys, different tangents) squad stays far nearer the C2 spline than slerp's polyline does
    tt = np.linspace(TIMES[0], TIMES[-1], 200)
    squad_off = R.angle_between(R.squad_keys(TIMES, keys, tt), spline_fn(tt)).max()
    slerp_off = R.angle_between(R.slerp_keys(TIMES, keys, tt), spline_fn(tt)).max()
    assert squad_off < SQUAD_VS_SLERP_DEVIATION * slerp_off, (squad_off, slerp_off)


def test_euler_keys_lerp_long_way_and_shortest():
    times = [0.0, 1.0]
    eulers = np.radians([[1.0, 0.0, 0.0], [359.0, 0.0, 0.0]])
    naive = R.euler_keys_lerp(times, eulers, [0.5])
    short = R.euler_keys_lerp(times, eulers, [0.5], shortest=True)
    assert abs(np.degrees(naive[0, 0]) - 180.0) < ROUND
    assert abs(np.degrees(short[0, 0])) < ROUND
    # the seed's α(t) = (1 - t) α0 + t α1, per angle
    gen = np.random.default_rng(22)
    keys = gen.uniform(-3.0, 3.0, (TIMES.size, 3))
    t = gen.uniform(TIMES[0], TIMES[-1], 100)
    expected = np.column_stack([np.interp(t, TIMES, keys[:, c]) for c in range(3)])
    assert np.abs(R.euler_keys_lerp(TIMES, keys, t) - expected).max() < EXACT
    steps = np.diff(R.euler_keys_lerp(TIMES, keys, TIMES, shortest=True), axis=0)
    assert (
        np.all(np.abs(steps) <= np.pi) and angle_diff(np.cumsum(steps, 0), np.cumsum(np.diff(keys, axis=0), 0)) < EXACT
    )


def test_interpolate_keys_dispatches_and_is_unit_and_sign_continuous():
    gen = np.random.default_rng(23)
    keys = random_keys(TIMES.size, gen)
    t = np.linspace(TIMES[0], TIMES[-1], 301)
    assert rot_dist(R.interpolate_keys(TIMES, keys, t, mode="slerp"), R.slerp_keys(TIMES, keys, t)) < EXACT
    assert rot_dist(R.interpolate_keys(TIMES, keys, t, mode="squad"), R.squad_keys(TIMES, keys, t)) < EXACT
    eul = R.to_euler(keys, "ZXY")
    expected = R.from_euler(R.euler_keys_lerp(TIMES, eul, t), "ZXY")
    assert rot_dist(R.interpolate_keys(TIMES, keys, t, mode="euler", order="ZXY"), expected) < EXACT
    for mode in R.ROTATION_MODES:
        for closed, ks in ((False, keys), (True, closed_keys(TIMES.size, gen))):
            tt = np.linspace(TIMES[0], 2.5 * TIMES[-1], 400) if closed else t
            q = R.interpolate_keys(TIMES, ks, tt, mode=mode, closed=closed)
            assert np.abs(np.linalg.norm(q, axis=1) - 1.0).max() < EXACT
            assert np.all(np.sum(q[1:] * q[:-1], axis=1) >= 0.0)


def test_interpolate_keys_euler_modes_use_given_euler_keys():
    times = np.array([0.0, 1.0])
    eulers = np.radians([[0.0, 0.0, 1.0], [0.0, 0.0, 359.0]])
    t = np.array([0.5])
    long_way = R.interpolate_keys(times, None, t, mode="euler", euler_keys=eulers)
    short_way = R.interpolate_keys(times, None, t, mode="euler_shortest", euler_keys=eulers)
    assert abs(np.degrees(R.angle_between(long_way, IDENTITY)[0]) - 180.0) < ROUND
    assert abs(R.angle_between(short_way, IDENTITY)[0]) < ROUND
    # multi-turn keys survive: 0 -> 720° about z passes 360° (the identity) at t = 0.5
    turns = np.radians([[0.0, 0.0, 0.0], [0.0, 0.0, 720.0]])
    mid = R.interpolate_keys(times, None, [0.25, 0.5], mode="euler", euler_keys=turns)
    assert (
        abs(np.degrees(R.angle_between(mid[0], IDENTITY)) - 180.0) < ROUND and R.angle_between(mid[1], IDENTITY) < ROUND
    )


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"times": [0.0], "quats": [IDENTITY]}, "at least 2 keys"),
        ({"times": [0.0, 1.0, 1.0], "quats": [IDENTITY] * 3}, "strictly increasing"),
        ({"times": [0.0, np.nan], "quats": [IDENTITY] * 2}, "times: contains NaN"),
        ({"times": [0.0, 1.0], "quats": [IDENTITY, [np.inf, 0, 0, 0]]}, "quats: contains NaN"),
        ({"times": [0.0, 1.0], "quats": [IDENTITY] * 3}, r"quats: expected shape \(2, 4\)"),
        ({"times": [0.0, 1.0], "quats": [IDENTITY, np.zeros(4)]}, "zero quaternion at key 1"),
        ({"times": [0.0, 1.0], "quats": [IDENTITY] * 2, "t": [2.0]}, "t: sample times"),
        ({"times": [0.0, 1.0], "quats": [IDENTITY] * 2, "t": [np.nan]}, "t: contains NaN"),
        ({"times": [0.0, 1.0], "quats": [IDENTITY, [0, 1.0, 0, 0]], "closed": True}, "seam"),
        ({"times": [0.0, 1.0], "quats": [IDENTITY] * 2, "mode": "cubic"}, "slerp, squad, euler, euler_shortest"),
        ({"times": [0.0, 1.0], "quats": None}, "quats: required"),
        ({"times": [0.0, 1.0], "quats": None, "mode": "euler"}, "quats: required"),
    ],
)
def test_key_series_validation(kwargs, match):
    args = {"t": [0.5], "mode": "squad", **kwargs}
    with pytest.raises(ValueError, match=match):
        R.interpolate_keys(args.pop("times"), args.pop("quats"), args.pop("t"), **args)


def test_euler_keys_validation():
    with pytest.raises(ValueError, match=r"eulers: expected shape \(2, 3\)"):
        R.euler_keys_lerp([0.0, 1.0], np.zeros((3, 3)), [0.5])
    with pytest.raises(ValueError, match="euler_keys"):
        R.interpolate_keys([0.0, 1.0], None, [0.5], mode="euler", euler_keys=np.zeros((2, 2)))


def test_a_rotation_curve_is_scipys_slerp_built_once():
    """``RotationCurve(times, quats, mode="slerp").evaluate(t)`` is scipy's ``Slerp(times, rotations)(t)``, and
    evaluating it again (other times, then the first ones) gives the same rotations bit for bit."""
    gen = np.random.default_rng(25)
    keys = random_keys(TIMES.size, gen)
    curve = R.RotationCurve(TIMES, keys, mode="slerp")
    t = gen.uniform(TIMES[0], TIMES[-1], 200)
    first = curve.evaluate(t)
    assert rot_dist(first, from_scipy(Slerp(TIMES, to_scipy(keys))(t))) < EXACT
    curve.evaluate(np.linspace(TIMES[0], TIMES[-1], 7))
    np.testing.assert_array_equal(curve.evaluate(t), first)
    assert np.all(np.sum(curve.quats[1:] * curve.quats[:-1], axis=1) >= 0.0)  # the keys it holds: sign-continuous


@pytest.mark.parametrize("mode", R.ROTATION_MODES)
def test_a_rotation_curve_keeps_its_keys_whatever_happens_to_the_arrays_given(mode):
    gen = np.random.default_rng(26)
    times, keys = TIMES.copy(), random_keys(TIMES.size, gen)
    eulers = R.to_euler(keys, "YXZ") if mode.startswith("euler") else None
    curve = R.RotationCurve(times, keys, mode=mode, euler_keys=eulers, order="YXZ")
    t = np.linspace(TIMES[0], TIMES[-1], 50)
    before = curve.evaluate(t)
    times[1:] *= 2.0
    keys[:] = IDENTITY
    if eulers is not None:
        eulers[:] = 0.0
    np.testing.assert_array_equal(curve.evaluate(t), before)
    with pytest.raises(ValueError, match="read-only"):
        curve.times[0] = 1.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"times": [0.0, 1.0, 1.0], "quats": [IDENTITY] * 3}, "times: key times must be strictly increasing"),
        ({"times": [0.0, 1.0], "quats": [IDENTITY, np.zeros(4)]}, "quats: zero quaternion at key 1"),
        ({"times": [0.0, 1.0], "quats": [IDENTITY, [0, 1.0, 0, 0]], "closed": True}, "quats: closed=True"),
        ({"times": [0.0, 1.0], "quats": None, "mode": "euler", "euler_keys": np.zeros((3, 3))}, "euler_keys: "),
        ({"times": [0.0, 1.0], "quats": [IDENTITY] * 2, "order": "xyz"}, "order: unknown Euler mode"),
    ],
)
def test_a_rotation_curve_refuses_bad_keys_when_it_is_built(kwargs, match):
    args = {"mode": "squad", **kwargs}
    with pytest.raises(ValueError, match=match):
        R.RotationCurve(args.pop("times"), args.pop("quats"), **args)


def test_a_rotation_curve_checks_the_times_it_is_evaluated_at():
    curve = R.RotationCurve([0.0, 1.0], [IDENTITY, [0.0, 1.0, 0.0, 0.0]], mode="slerp")
    with pytest.raises(ValueError, match=r"t: sample times must lie in \[0.0, 1.0\]"):
        curve.evaluate([1.5])
    with pytest.raises(ValueError, match="t: contains NaN"):
        curve.evaluate([np.nan])


def test_slerp_rows_is_slerp_per_row_the_short_way_and_keeps_turning_past_the_ends():
    gen = np.random.default_rng(27)
    q0, q1 = random_unit(40, gen), random_unit(40, gen)
    u = gen.uniform(0.0, 1.0, 40)
    rows = R.slerp_rows(q0, q1, u)
    expected = np.array([R.slerp(a, b, [x])[0] for a, b, x in zip(q0, q1, u, strict=True)])
    assert rot_dist(rows, expected) < ROUND and np.abs(np.linalg.norm(rows, axis=1) - 1.0).max() < EXACT
    assert rot_dist(R.slerp_rows(q0, -q1, u), rows) < ROUND  # q and -q: the same short arc
    assert rot_dist(R.slerp_rows(3.0 * q0, 0.5 * q1, u), rows) < ROUND  # rows need not be unit
    # past the end it keeps turning at the same rate: u = 2 is q1 turned on by the step from q0 to q1
    step = R.multiply(R.make_sign_continuous(np.stack((q0[0], q1[0])))[1], R.conjugate(q0[0]))
    beyond = R.slerp_rows(q0[:1], q1[:1], np.array([2.0]))[0]
    assert rot_dist(beyond, R.multiply(step, R.multiply(step, q0[0]))) < ROUND


@pytest.mark.parametrize(
    ("q0", "q1", "u", "match"),
    [
        (np.ones((2, 4)), np.ones((3, 4)), np.ones(2), r"q0, q1, u: expected shapes"),
        (np.ones((2, 4)), np.ones((2, 4)), np.ones(3), r"q0, q1, u: expected shapes"),
        (np.zeros((1, 4)), np.ones((1, 4)), np.ones(1), "q0: zero quaternion"),
        (np.ones((1, 4)), [[np.nan, 0, 0, 0]], np.ones(1), "q1: contains NaN"),
    ],
)
def test_slerp_rows_refuses_bad_rows(q0, q1, u, match):
    with pytest.raises(ValueError, match=match):
        R.slerp_rows(q0, q1, u)


# ----------------------------------------------------------------------------------------------------------------------
# angular velocity


def test_angular_velocity_closed_forms_in_world_frame():
    gen = np.random.default_rng(24)
    qc = random_unit(1, gen)[0]
    axis = np.array([0.6, -0.0, 0.8])
    rate, dt = 1.3, 0.01
    t = np.arange(50) * dt
    spin = R.from_axis_angle(np.broadcast_to(axis, (50, 3)), rate * t)
    # world-frame spin applied after a fixed orientation: ω = rate · axis
    w = R.angular_velocity(R.multiply(spin, qc), dt)
    assert np.abs(w - rate * axis).max() < ROUND
    # body-frame spin: the world axis is the body axis carried by qc; signs of samples must not matter
    qs = R.multiply(qc, spin) * np.where(np.arange(50) % 2, -1.0, 1.0)[:, None]
    w = R.angular_velocity(qs, np.full(49, dt))
    assert np.abs(w - rate * R.rotate_vectors(qc, axis)).max() < ROUND
    with pytest.raises(ValueError, match="dt"):
        R.angular_velocity(qs, 0.0)
    with pytest.raises(ValueError, match="dt"):
        R.angular_velocity(qs, np.ones(3))
