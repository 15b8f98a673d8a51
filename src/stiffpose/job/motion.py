"""Collision along a joint move: the straight joint-space segment (the path of a phase-synchronised
joint move) checked at samples dense enough that no point of any moving body moves more than half the
cell's clearance between two of them.

Bound (:meth:`~stiffpose.collision.scene.CollisionScene.sweep_radii`): a segment of Δq moves no body
point more than ``Σ_j |Δq_j| ρ_j``.  Every sample keeps the clearance c to every obstacle, so between
samples no body comes closer than c/2 to an obstacle — the path is collision-free, its clearance at
least half the cell's.  Self-collision is checked at the same samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: the fewest samples of a move (its two ends and the middle)
MIN_SAMPLES = 3


@dataclass(frozen=True, eq=False)
class MoveCheck:
    """``ok``; ``samples`` checked; ``max_step`` [m] the bound on any body point's travel between two
    samples; ``blocked`` the first colliding posture (or None) and ``pair`` its closest pair."""

    ok: bool
    samples: int
    max_step: float
    blocked: np.ndarray | None = None
    pair: tuple = ()


def samples_needed(scene, q0, q1, rho=None) -> int:
    """Samples of the segment so that no body point moves more than half the clearance between two."""
    rho = scene.collision().sweep_radii() if rho is None else rho
    travel = float(np.abs(np.asarray(q1, float) - np.asarray(q0, float)) @ rho)
    half = max(scene.clearance, 1e-3) / 2                     # a 0 clearance still gets 0.5 mm steps
    return max(MIN_SAMPLES, int(np.ceil(travel / half)) + 1)


def check_joint_move(scene, q0, q1, rho=None) -> MoveCheck:
    """Check the joint-space segment ``q0 → q1`` [rad] for collisions (exact meshes at every sample)."""
    cs = scene.collision()
    rho = cs.sweep_radii() if rho is None else rho
    q0, q1 = np.asarray(q0, float), np.asarray(q1, float)
    m = samples_needed(scene, q0, q1, rho)
    s = np.linspace(0.0, 1.0, m)
    Q = q0 + s[:, None] * (q1 - q0)
    lo, ls = cs.lower_bounds(Q)
    step = float(np.abs(q1 - q0) @ rho) / (m - 1)
    for i in range(m):
        if not cs.feasible(Q[i], (lo[i], ls[i])):
            rep = cs.report(Q[i])
            return MoveCheck(False, i + 1, step, Q[i], tuple(rep.closest))
    return MoveCheck(True, m, step)
