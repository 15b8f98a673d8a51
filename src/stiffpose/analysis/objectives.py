"""Deflection objectives (docs/method.md §8): the measures a posture is ranked by, the tool
wrench in world, and the rotations γ about the tool axis worth searching."""

from __future__ import annotations

import numpy as np

from stiffpose.errors import InputError

OBJECTIVES = ("norm", "lateral", "worst_case")


def on_axis_tool(robot) -> bool:
    """True when the TCP lies on the last joint's axis, its z-axis is parallel to it, and
    the joint can turn a full 2π: then γ about the tool axis is a pure J6 rotation."""
    T = robot.chain.F[-1] @ robot.chain.T_tip          # TCP in the frame J6 rotates about z
    on_axis = np.hypot(T[0, 3], T[1, 3]) < 1e-12
    parallel = abs(abs(T[2, 2]) - 1.0) < 1e-12
    return bool(on_axis and parallel and robot.upper[-1] - robot.lower[-1] >= 2 * np.pi - 1e-9)


def tool_wrench(R, wrench_tool) -> np.ndarray:
    """A wrench given in tool axes, expressed in world: ``R (..., 3, 3)``, ``(6,)`` → ``(..., 6)``."""
    w = np.asarray(wrench_tool, float)
    return np.concatenate([R @ w[:3], R @ w[3:]], axis=-1)


def deflection_objective(dt, d, wrench_world, C=None, objective: str = "norm") -> np.ndarray:
    """Scalar deflection measure [m] (docs/method.md §8).

    ``norm`` ‖δp‖; ``lateral`` the part of δp perpendicular to the tool axis
    ``d``; ``worst_case`` ‖F‖ · σ_max of the translational compliance ``C``.
    """
    dp = dt[..., :3]
    if objective == "norm":
        return np.linalg.norm(dp, axis=-1)
    if objective == "lateral":
        return np.linalg.norm(dp - np.sum(dp * d, axis=-1, keepdims=True) * d, axis=-1)
    if objective == "worst_case":
        if C is None:
            raise InputError("worst_case objective needs the compliance")
        s = np.linalg.eigvalsh(0.5 * (C[..., :3, :3] + np.swapaxes(C[..., :3, :3], -1, -2)))[..., -1]
        return np.linalg.norm(wrench_world[..., :3], axis=-1) * s
    raise InputError(f"objective: expected one of {', '.join(OBJECTIVES)}, got {objective!r}")


def predicted_objective(robot, q, d, w, objective: str = "norm"):
    """Objective [m] and deflection twist of postures under their loads, batched.

    ``q (..., n)``, tool axes ``d (..., 3)``, wrenches ``w (..., 6)`` in world →
    ``(objective (...), dt (..., 6))`` with ``dt = J K⁻¹ Jᵀ w``.
    """
    J = robot.jacobian(q)
    C = (J / robot.require_stiffness()) @ np.swapaxes(J, -1, -2)
    dt = np.einsum("...ab,...b->...a", C, w)
    return deflection_objective(dt, d, w, C, objective), dt


def gamma_samples(robot, wrench, n_gamma):
    """Rotations γ [rad] about the tool axis to search: ``n_gamma`` evenly spaced if given; one (0)
    when γ is a pure J6 turn under an axial load; else every 10°.

    >>> import stiffpose as sp
    >>> gamma_samples(sp.load_robot("fanuc_m10ia"), None, None).tolist()
    [0.0]
    """
    if n_gamma is not None:
        if int(n_gamma) < 1:
            raise InputError(f"n_gamma: expected ≥ 1, got {n_gamma}")
        return np.linspace(-np.pi, np.pi, int(n_gamma), endpoint=False)
    lateral = wrench is not None and (np.any(np.asarray(wrench)[[0, 1, 3, 4]] != 0))
    return np.zeros(1) if on_axis_tool(robot) and not lateral else np.deg2rad(np.arange(-180, 180, 10.0))
