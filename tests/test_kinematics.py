"""FK, Jacobian and IK against independent truths."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import stiffpose as sp
from stiffpose.frames import pose_error, rotation_vector, transform
from conftest import random_q
import oracle


def urdf_fk(q, tip="tool0"):
    """Plain per-joint URDF forward kinematics, written independently of the package (tests/oracle.py)."""
    return oracle.link_poses(q)[tip]


def test_fk_matches_urdf(robot):
    q = random_q(robot, 200, seed=1)
    T = robot.fk(q)
    for i in range(len(q)):
        np.testing.assert_allclose(T[i], urdf_fk(q[i]), atol=1e-12)


def test_fk_zero_pose_is_dissertation_B3_plus_flange(robot):
    # eq. B.3: DH frame 6 at q = 0 is [[0,0,1,790],[0,1,0,0],[-1,0,0,1250]] mm; tool0 = that · Tz(100 mm) · Rz(π)
    B3 = np.array([[0, 0, 1, 0.790], [0, 1, 0, 0], [-1, 0, 0, 1.250], [0, 0, 0, 1.0]])
    flange = transform(np.diag([-1.0, -1.0, 1.0]), [0, 0, 0.100])
    np.testing.assert_allclose(robot.fk(np.zeros(6)), B3 @ flange, atol=1e-12)


def test_fk_batch_shapes(robot):
    q = random_q(robot, 24, seed=2).reshape(2, 3, 4, 6)
    T = robot.fk(q)
    assert T.shape == (2, 3, 4, 4, 4)
    np.testing.assert_allclose(T[1, 2, 3], robot.fk(q[1, 2, 3]), atol=1e-15)


@pytest.mark.parametrize("tool", [np.eye(4), transform(sp.frames.rpy_to_matrix([0.3, -0.2, 0.5]), [0.05, -0.02, 0.22])])
def test_jacobian_central_differences(robot, tool):
    r = robot.with_tool(tool)
    q = random_q(r, 50, seed=3)
    J = r.jacobian(q)
    h = 1e-6
    for k in range(6):
        dq = np.zeros(6)
        dq[k] = h
        Tp, Tm = r.fk(q + dq), r.fk(q - dq)
        v = (Tp[:, :3, 3] - Tm[:, :3, 3]) / (2 * h)
        w = rotation_vector(Tp[:, :3, :3] @ np.swapaxes(Tm[:, :3, :3], -1, -2)) / (2 * h)
        np.testing.assert_allclose(J[:, :3, k], v, atol=1e-8)
        np.testing.assert_allclose(J[:, 3:, k], w, atol=1e-8)


def test_fk_jacobian_together(robot):
    q = random_q(robot, 10, seed=4)
    T, J = robot.fk_jacobian(q)
    np.testing.assert_allclose(T, robot.fk(q), atol=0)
    np.testing.assert_allclose(J, robot.jacobian(q), atol=0)


# ---------------------------------------------------------------- IK
def _near_singular_q(robot, n, rng):
    q = rng.uniform(robot.lower, robot.upper, (n, 6))
    k = n // 4
    q[:k, 4] = rng.choice([-1, 1], k) * 10.0 ** rng.uniform(-12, -3, k)     # wrist: q5 → 0
    q[k:2 * k, 4] = np.pi - 10.0 ** rng.uniform(-12, -3, k)                 # wrist: q5 → π
    # elbow stretched / folded: DH θ3 with the forearm aligned to the upper arm
    psi = np.arctan2(0.2, 0.64)
    q[2 * k:3 * k, 2] = rng.choice([np.pi / 2 - psi, -np.pi / 2 - psi], k) + 10.0 ** rng.uniform(-10, -3, k) * rng.choice([-1, 1], k)
    return q


def test_ik_round_trip_10000_poses_including_near_singular(robot):
    rng = np.random.default_rng(5)
    q = np.concatenate([random_q(robot, 8000, seed=6), _near_singular_q(robot, 4000, rng)])
    q = q[robot.within_limits(q)]
    assert len(q) >= 10000
    T = robot.fk(q)
    sols = robot.ik(T)
    assert sols.q.shape[:2] == sols.valid.shape
    v = sols.valid
    Tv = np.broadcast_to(T[:, None], sols.q.shape[:2] + (4, 4))[v]
    e = pose_error(Tv, robot.fk(sols.q[v]))
    assert np.abs(e[:, :3]).max() <= 1e-9
    assert np.abs(e[:, 3:]).max() <= 1e-9
    assert robot.within_limits(sols.q[v]).all()
    # away from singularities the configuration that made the pose is among the solutions
    # (at q5 = 0 only q4 + q6 is defined, so there the FK check above is the truth)
    d = np.where(v, np.abs(sols.q - q[:, None]).max(-1), np.inf).min(axis=1)
    m = sp.singularity_margins(robot, q)
    regular = (m.wrist > 1e-2) & (m.elbow > 1e-2) & (m.elbow < np.pi - 1e-2)
    assert regular.sum() > 8000
    assert np.all(d[regular] < 1e-6)


def test_ik_batch_equals_one_by_one(robot):
    q = random_q(robot, 30, seed=7)
    T = robot.fk(q)
    batch = robot.ik(T)
    for i in range(len(q)):
        one = robot.ik(T[i])
        got = batch.q[i][batch.valid[i]]
        assert got.shape == one.q.shape
        np.testing.assert_allclose(got, one.q, atol=1e-13)
        np.testing.assert_array_equal(batch.branch[i][batch.valid[i]], one.branch)


def test_ik_wrist_singularity_returns_valid_solutions(robot):
    T = robot.fk([0.2, 0.3, -0.1, 0.7, 0.0, -0.4])
    sols = robot.ik(T)
    assert len(sols) > 0 and np.all(np.isfinite(sols.q))
    np.testing.assert_allclose(robot.fk(sols.q), np.broadcast_to(T, (len(sols), 4, 4)), atol=1e-9)


def test_ik_unreachable_is_empty_not_an_error(robot):
    sols = robot.ik(transform(p=[3.0, 0.0, 0.5]))
    assert len(sols) == 0 and sols.q.shape == (0, 6)
    batch = robot.ik(np.stack([transform(p=[3.0, 0, 0.5]), robot.fk(np.zeros(6))]))
    assert batch.count.tolist()[0] == 0 and batch.count[1] > 0


def test_ik_windings_are_all_there(robot):
    # J6 has ±2π of range: every solution's q6 ± 2π inside the limits is listed too
    T = robot.fk([0.1, 0.4, 0.2, 0.3, 0.8, 1.0])
    sols = robot.ik(T)
    for s in sols.q:
        for j in range(6):
            for k in (-1, 1):
                w = s.copy()
                w[j] += 2 * np.pi * k
                if robot.lower[j] <= w[j] <= robot.upper[j]:
                    assert np.abs(sols.q - w).max(axis=1).min() < 1e-9


def test_ik_complete_against_numeric_multistart(robot):
    """An independent solver (damped least squares from 200 seeds) finds nothing OPW missed."""
    from stiffpose import kinematics as kin
    for seed in range(3):
        q0 = random_q(robot, 1, seed=40 + seed)[0]
        T = robot.fk(q0)
        opw = robot.ik(T)
        num = kin.numeric_ik(robot.chain, robot.lower, robot.upper, T, seeds=200)
        assert not num.complete
        for s in num.q:
            assert np.abs(opw.q - s).max(axis=1).min() < 1e-6


def test_ik_branch_labels_are_geometric(robot):
    """Shoulder front/back = wrist centre in front of / behind J1 (along link 1's x);
    elbow up = J3 on the upper side of the J2 → wrist-centre line, seen in the arm plane
    with the horizontal axis pointing where the arm reaches (front or back)."""
    from stiffpose import kinematics as kin
    q = random_q(robot, 300, seed=8)
    sols = robot.ik(robot.fk(q))
    qs, br = sols.q[sols.valid], sols.branch[sols.valid]
    z, p = kin.chain_axes(robot.chain, qs)
    wc, j2, j3 = p[:, 4], p[:, 1], p[:, 2]
    u1 = np.stack([np.cos(qs[:, 0]), np.sin(qs[:, 0])], 1)           # J1 arm direction
    front = np.sum(wc[:, :2] * u1, axis=1) > 0
    keep = np.abs(np.sum(wc[:, :2] * u1, axis=1)) > 0.2
    assert np.all(front[keep] == (br[keep] < 4))
    # elbow: J3 above the line J2 → wrist centre, measured in the arm plane
    h = lambda v: np.sum(v[:, :2] * u1, axis=1)
    a, b = wc - j2, j3 - j2
    facing = np.where(front, 1.0, -1.0)
    side = (h(a) * b[:, 2] - a[:, 2] * h(b)) * facing
    keep = np.abs(side) > 1e-3
    up = side > 0
    assert np.all(up[keep] == (((br[keep] >> 1) & 1) == 0))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6))
def test_ik_contains_generating_configuration(robot, u):
    q = robot.lower + (np.asarray(u) + 1) / 2 * (robot.upper - robot.lower)
    T = robot.fk(q)
    sols = robot.ik(T)
    assert len(sols) > 0
    np.testing.assert_allclose(robot.fk(sols.q), np.broadcast_to(T, (len(sols), 4, 4)), atol=1e-9)
    m = sp.singularity_margins(robot, q)
    if m.wrist > 1e-3 and 1e-3 < m.elbow < np.pi - 1e-3:
        assert np.abs(sols.q - q).max(axis=1).min() < 1e-7


# ---------------------------------------------------------------- bad input
@pytest.mark.parametrize("bad, msg", [
    (np.zeros(5), "q: expected an array of shape"),
    (np.array([0, 0, np.nan, 0, 0, 0]), "q: expected finite"),
    ("abc", "q: expected numbers"),
])
def test_fk_bad_input(robot, bad, msg):
    with pytest.raises(ValueError, match=msg):
        robot.fk(bad)
    with pytest.raises(ValueError, match=msg):
        robot.jacobian(bad)


@pytest.mark.parametrize("bad, msg", [
    (np.eye(3), "T: expected an array of shape"),
    (np.full((4, 4), np.nan), "T: expected finite"),
    (np.diag([1.0, 1.0, -1.0, 1.0]), "T: rotation part has determinant"),
    (np.diag([2.0, 1.0, 1.0, 1.0]), "T: rotation part is not orthonormal"),
])
def test_ik_bad_input(robot, bad, msg):
    with pytest.raises(ValueError, match=msg):
        robot.ik(bad)


# ---------------------------------------------------------------- the one-pose compiled path
@pytest.mark.parametrize("name", ["fanuc_m10ia", "abb_irb2400", "urdf"])
def test_one_pose_path_equals_the_batched_walk(name, root):
    """fk / jacobian / fk_jacobian of one joint vector equal the same pose inside a batch bit for bit
    (one kernel serves both), with a tool and a base, for arrays, lists of floats and of numpy scalars; the URDF's FK
    by the oracle too."""
    from stiffpose.frames import xyz_rpy_to_transform
    r = sp.load_robot(root / "scenarios/robots/fanuc_m10ia/m10ia.urdf" if name == "urdf" else name)
    r = r.with_tool(xyz_rpy_to_transform([0.01, -0.02, 0.2], [0.1, 0.2, 0.3])).with_base(
        xyz_rpy_to_transform([0.5, 0.1, 0.2], [0.0, 0.1, 1.0]))
    Q = random_q(r, 300, seed=4)
    for q in Q:
        T1, J1 = r.fk(q), r.jacobian(q)
        assert np.array_equal(T1, r.fk(q[None])[0]) and np.array_equal(J1, r.jacobian(q[None])[0])
        T2, J2 = r.fk_jacobian(q)
        assert np.array_equal(T2, T1) and np.array_equal(J2, J1)
    q = Q[0]
    assert np.array_equal(r.fk(list(q)), r.fk(q)) and np.array_equal(r.fk([float(v) for v in q]), r.fk(q))
    assert np.array_equal(r.fk(np.asfortranarray(Q)[0]), r.fk(q))            # a strided view
    if name == "urdf":
        assert np.allclose(sp.load_robot(root / "scenarios/robots/fanuc_m10ia/m10ia.urdf").fk(q),
                           oracle.tcp_pose(q), atol=1e-12)
    for bad, msg in (([0, 0, float("nan"), 0, 0, 0], "finite numbers, found nan at index \\(2,\\)"),
                     (np.zeros(6, dtype=np.float32) + np.inf, "finite")):
        with pytest.raises(ValueError, match=msg):
            r.fk(bad)


def test_vectorised_sin_cos_is_libm_to_one_ulp():
    """The kernel's polynomial sines and cosines against math.sin / math.cos: random angles, multiples
    of π/4 (quadrant edges) and their neighbours; and the libm fallback beyond its range."""
    import math
    from stiffpose.kinematics import fast
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.uniform(-30, 30, 10 ** 6), np.arange(-200, 201) * np.pi / 4,
                        np.arange(-200, 201) * np.pi / 4 + 1e-13, rng.uniform(-1e5, 1e5, 1000)])
    s, c = np.empty_like(x), np.empty_like(x)
    fast._sincos(x, s, c)
    ref_s = np.array([math.sin(v) for v in x])
    ref_c = np.array([math.cos(v) for v in x])
    assert np.abs(s - ref_s).max() <= 2.3e-16 and np.abs(c - ref_c).max() <= 2.3e-16
    # FK beyond TRIG_RANGE takes libm and still equals the wound-back pose
    r = sp.load_robot("fanuc_m10ia")
    q = np.array([0.3, -0.2, 0.1, 0.4, 0.5, 0.6])
    far = q.copy()
    far[5] += 2 * np.pi * 2 ** 20                                      # |θ6| ≈ 6.6e6 rad
    assert np.abs(r.fk(far) - r.fk(q)).max() < 1e-8
