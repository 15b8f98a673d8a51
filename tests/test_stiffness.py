"""VJM model against finite differences and the nonlinear equilibrium."""

import numpy as np
import pytest

import stiffpose as sp
from conftest import random_q


def test_compliance_definition(robot):
    q = random_q(robot, 20, seed=1)
    J = robot.jacobian(q)
    C = sp.compliance(robot, q)
    np.testing.assert_allclose(C, J @ np.diag(1 / robot.stiffness) @ np.swapaxes(J, -1, -2), rtol=1e-12)
    w = np.array([10.0, -20.0, -60.0, 1.0, 2.0, -3.0])
    np.testing.assert_allclose(sp.deflection(robot, q, w), C @ w, rtol=1e-10, atol=1e-18)


def test_complementary_stiffness_is_derivative_of_joint_torque(robot):
    q = random_q(robot, 10, seed=2)
    w = np.array([30.0, -50.0, -250.0, 2.0, -1.0, 3.0])
    KX = sp.complementary_stiffness(robot, q, w)
    h = 1e-6
    for i in range(6):
        dq = np.zeros(6)
        dq[i] = h
        tp = np.einsum("...ai,a->...i", robot.jacobian(q + dq), w)
        tm = np.einsum("...ai,a->...i", robot.jacobian(q - dq), w)
        np.testing.assert_allclose(KX[:, :, i], (tp - tm) / (2 * h), atol=1e-6)


def test_kx_model_is_second_order_accurate(robot):
    """The K_X model matches J·δθ of the nonlinear equilibrium to second order: at 3 kN its
    error is hundreds of times smaller than without K_X, and it shrinks one order faster."""
    q = random_q(robot, 200, seed=3)
    q = q[sp.singularity_margins(robot, q).ok()][:20]
    d = np.array([0.3, -0.2, -1.0]) / np.linalg.norm([0.3, -0.2, -1.0])
    J = robot.jacobian(q)
    med = {}
    for F in (1000.0, 3000.0):
        w = np.concatenate([F * d, np.zeros(3)])
        eq = sp.equilibrium(robot, q, w)
        ref = np.einsum("...ai,...i->...a", J, eq.dtheta)
        e_lin = np.linalg.norm(sp.deflection(robot, q, w) - ref, axis=1)
        e_kx = np.linalg.norm(sp.deflection(robot, q, w, complementary=True) - ref, axis=1)
        med[F] = (np.median(e_lin), np.median(e_kx))
    assert med[3000.0][0] / med[3000.0][1] > 50
    # error orders: without K_X ∝ F² (ratio 9 for 3×), with K_X ∝ F³ (ratio 27)
    assert 7 < med[3000.0][0] / med[1000.0][0] < 11
    assert 22 < med[3000.0][1] / med[1000.0][1] < 33


def test_equilibrium_satisfies_its_equation(robot):
    q = random_q(robot, 5, seed=4)
    w = np.array([100.0, 200.0, -3000.0, 10.0, 0.0, 5.0])
    eq = sp.equilibrium(robot, q, w)
    tau = np.einsum("...ai,a->...i", robot.jacobian(q + eq.dtheta), w)
    np.testing.assert_allclose(robot.stiffness * eq.dtheta, tau, rtol=1e-9, atol=1e-9)


def test_deflection_bad_input(robot):
    with pytest.raises(ValueError, match="wrench"):
        sp.deflection(robot, np.zeros(6), [0, 0, np.nan, 0, 0, 0])
    with pytest.raises(ValueError, match="k: expected strictly positive"):
        sp.deflection(robot, np.zeros(6), np.zeros(6), k=[1, 1, 1, 1, 1, -1])


def test_compliance_with_given_stiffness_against_the_urdf_jacobian(robot):
    import oracle
    k = np.array([2e7, 5e6, 4e6, 3e4, 5e4, 2e4])
    for q in random_q(robot, 5, seed=9):
        J = oracle.jacobian_fd(q)
        np.testing.assert_allclose(sp.compliance(robot, q, k=k), (J / k) @ J.T, rtol=1e-6, atol=1e-14)
        w = np.array([100.0, -50.0, 300.0, 2.0, -1.0, 3.0])
        np.testing.assert_allclose(sp.deflection(robot, q, w, k=k), (J / k) @ J.T @ w, rtol=1e-6, atol=1e-14)


def test_equilibrium_pose_change_is_the_deflection_at_small_loads(robot):
    q = random_q(robot, 3, seed=11)
    w = np.array([30.0, -20.0, -60.0, 0.5, 0.2, -0.3])
    eq = sp.equilibrium(robot, q, w)
    lin = sp.deflection(robot, q, w)
    np.testing.assert_allclose(eq.dt, lin, rtol=1e-3, atol=1e-12)     # same sign, same size (first order)
