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
#: samples checked at a time (a blocked path stops at the first chunk with a blocked sample)
CHUNK = 256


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
    return _needed(scene, float(np.abs(np.asarray(q1, float) - np.asarray(q0, float)) @ rho))


def _needed(scene, travel: float) -> int:
    """:func:`samples_needed` of a segment whose bound on any body point's travel is ``travel`` [m]."""
    half = max(scene.clearance, 1e-3) / 2                     # a 0 clearance still gets 0.5 mm steps
    return max(MIN_SAMPLES, int(np.ceil(travel / half)) + 1)


def densify(scene, Q, rho=None) -> tuple[np.ndarray, float]:
    """The polyline ``Q (m, n)`` [rad] with samples inserted so that no body point moves more than half
    the clearance between two; returns ``(samples (M, n), the largest such travel bound [m])``.  Segment
    ``a → b`` of ``k`` steps gets ``a + f (b − a)`` for ``f`` in ``linspace(0, 1, k + 1)[1:]``."""
    cs = scene.collision()
    rho = cs.sweep_radii() if rho is None else rho
    Q = np.atleast_2d(np.asarray(Q, float))
    if len(Q) < 2:
        return Q.copy(), 0.0
    dQ = Q[1:] - Q[:-1]
    travel = np.abs(dQ) @ rho                                  # (m − 1,) each segment's bound [m]
    half = max(scene.clearance, 1e-3) / 2                     # a 0 clearance still gets 0.5 mm steps
    k = np.maximum(MIN_SAMPLES, np.ceil(travel / half).astype(int) + 1) - 1
    f = {int(c): np.linspace(0.0, 1.0, c + 1)[1:] for c in np.unique(k)}      # the segments share few k
    F = np.concatenate([f[int(c)] for c in k])[:, None]
    seg = np.repeat(np.arange(len(k)), k)
    return np.concatenate([Q[:1], Q[:-1][seg] + F * dQ[seg]]), float((travel / k).max())


def check_path(scene, Q, rho=None) -> MoveCheck:
    """Check the joint-space polyline ``Q (m, n)`` [rad] (a joint move's segment, or a linear move's
    interpolated joint path) for collisions along its whole length.

    Every sample is proven clear: by its sphere bound, or by a pair distance (hull, else exact mesh)
    measured at an earlier sample minus the largest travel since of the joints that move the pair's
    bodies apart (conservative advancement: a pair at distance d stays above ``d − Σ_j |Δq_j| ρ_j`` over
    the joints that move the body for an obstacle, or one of the two bodies and not the other between
    two moving bodies — :func:`~stiffpose.collision.sweep.body_joints`), or by the exact meshes at that
    sample.  Which samples are measured changes no verdict: a skipped sample is one proven clear."""
    cs = scene.collision()
    rho = cs.sweep_radii() if rho is None else rho
    S, step = densify(scene, Q, rho)
    for c0 in range(0, len(S), CHUNK):                 # a chunk at a time: a blocked path stops early
        first, who = _first_blocked(cs, S[c0:c0 + CHUNK], rho)
        if who:
            return MoveCheck(False, c0 + first + 1, step, S[c0 + first], who)
    return MoveCheck(True, len(S), step)


def _first_blocked(cs, S, rho):
    """``(index, pair)`` of the first sample of ``S (m, n)`` not proven clear (``(m, ())`` when all are)."""
    poses = cs.body_poses(S)                        # the bounds' poses, and the pairs' when they must be measured
    lo, ls = cs.lower_bounds(S, poses=poses)
    step = np.abs(np.diff(S, axis=0)) * rho         # (m − 1, n): each joint's share of the travel bound
    travels = {}                                    # joints moving a pair apart → the travel from sample 0
    objs = {}                                       # sample → its bodies' FCL objects by kind, built once
    first, who = len(S), ()
    for static, B, thr, pairs in ((True, lo, cs.clearance, cs.obstacle_pairs), (False, ls, 0.0, cs.self_pairs)):
        fail = ~((B >= thr) & (B > 0))                                   # samples the spheres do not clear
        for k in np.flatnonzero(fail.any(axis=0)):
            todo = np.flatnonzero(fail[:, k])
            a, b = pairs[k]
            moves = cs.body_joints[a] if static else cs.body_joints[a] ^ cs.body_joints[b]
            key = moves.tobytes()
            if key not in travels:
                travels[key] = np.concatenate([[0.0], np.cumsum(step[:, moves].sum(axis=1))])
            travel = travels[key]
            i = int(todo[0])
            while i < first:
                d = cs.pair_bound(poses[i], int(k), static, thr, objs.setdefault(i, {}))
                if not (d >= thr and d > 0):
                    first, who = i, (cs.bodies[a].name, (cs.static if static else cs.bodies)[b].name)
                    break
                nxt = todo[todo >= np.searchsorted(travel, travel[i] + (d - thr), side="left")]
                nxt = nxt[nxt > i]
                if not len(nxt):
                    break
                i = int(nxt[0])
    return first, who


def check_joint_move(scene, q0, q1, rho=None) -> MoveCheck:
    """Check the joint-space segment ``q0 → q1`` [rad] for collisions (exact meshes at every sample)."""
    return check_path(scene, np.stack([np.asarray(q0, float), np.asarray(q1, float)]), rho)
