"""Singularity measures against the dissertation's closed forms (eqs. 5-13, 5-19)."""

import numpy as np
import pytest

import stiffpose as sp
from conftest import random_q


def test_wrist_is_abs_sin_q5(robot):
    q = random_q(robot, 100, seed=1)
    np.testing.assert_allclose(sp.singularity_margins(robot, q).wrist, np.abs(np.sin(q[:, 4])))


def test_shoulder_distance_is_dissertation_tau(robot):
    # τ(θ2, θ3) = 15 + 64 cos(θ2+θ3) + 60 sin θ2 + 20 sin(θ2+θ3), units of 10 mm, in the
    # dissertation's joint variables θ_i = θ_dh,i − offset_i (= sign_i · q_i), not the full DH θ
    q = random_q(robot, 500, seed=2)
    th = q * robot.chain.sign
    t2, t3 = th[:, 1], th[:, 2]
    tau = 15 + 64 * np.cos(t2 + t3) + 60 * np.sin(t2) + 20 * np.sin(t2 + t3)
    np.testing.assert_allclose(sp.singularity_margins(robot, q).shoulder, np.abs(tau) / 100, atol=1e-12)


def test_elbow_aligned_where_dissertation_theta_vanishes(robot):
    # ϑ(θ3) = 16 cos θ3 + 5 sin θ3 = 0  <=>  upper arm and J3→wrist segment aligned
    t3 = np.arctan2(-16.0, 5.0) + np.array([0.0, np.pi])
    assert np.allclose(16 * np.cos(t3) + 5 * np.sin(t3), 0.0)
    q = np.zeros((2, 6))
    q[:, 2] = t3 / robot.chain.sign[2]
    e = sp.singularity_margins(robot, q).elbow
    assert np.allclose(np.minimum(e, np.pi - e), 0.0, atol=1e-7)
    # and at q = 0 the angle is 90° + atan(200/640)
    assert sp.singularity_margins(robot, np.zeros(6)).elbow == pytest.approx(np.pi / 2 + np.arctan(0.2 / 0.64))


def test_manipulability_and_condition(robot):
    q = random_q(robot, 20, seed=3)
    m = sp.singularity_margins(robot, q)
    J = robot.jacobian(q)
    np.testing.assert_allclose(m.manipulability, np.abs(np.linalg.det(J)), rtol=1e-9)
    np.testing.assert_allclose(m.inv_condition, 1 / np.linalg.cond(J), rtol=1e-9)


def test_ok_uses_margins(robot):
    q = np.array([[0.3, 0.2, 0.1, 0.4, np.deg2rad(9.0), 0.0], [0.3, 0.2, 0.1, 0.4, np.deg2rad(11.0), 0.0]])
    m = sp.singularity_margins(robot, q)
    assert m.ok().tolist() == [False, True]
    assert m.violated()["wrist"].tolist() == [True, False]
    assert m.ok(sp.SingularityLimits(wrist_deg=5.0)).tolist() == [True, True]


def test_limits_validated():
    with pytest.raises(ValueError, match="limits.wrist_deg"):
        sp.SingularityLimits(wrist_deg=-1.0)
