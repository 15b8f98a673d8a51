"""The sampled candidates of the posture search: the tool frames of the candidate directions and,
for one hole or several at once, every (direction, γ, branch) posture with its feasibility and
objective (:func:`sample`, :func:`hole_objectives`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stiffpose.analysis.objectives import predicted_objective
from stiffpose.analysis.singularity import within_margins
from stiffpose.collision.core import blocked_directions
from stiffpose.frames import abg_to_matrix, rot_z, transform


def tool_frames(dirs: np.ndarray) -> np.ndarray:
    """R(α, β, 0) for each tool direction ``(D, 3)`` (α = 0 when vertical)."""
    beta = np.arcsin(np.clip(dirs[:, 2], -1.0, 1.0))
    horiz = np.hypot(dirs[:, 0], dirs[:, 1])
    alpha = np.where(horiz < 1e-12, 0.0, np.arctan2(dirs[:, 1], dirs[:, 0]))
    return abg_to_matrix(alpha, beta, 0.0)


def sample(scene, points, dirs, gam0, objective, holes) -> list[tuple]:
    """The sampled candidates of several holes in one pass: every direction ``dirs (H, D, 3)`` of
    hole h at ``points (H, 3)``, every γ of ``gam0 (G,)`` and every IK branch slot.

    Returns one ``(R0 (D, 3, 3), q (D, G, S, n), valid, branch, blocked (D,), feas, obj)`` per hole:
    the tool frames R(α, β, 0) of its directions, the in-limit IK solution of each slot, its OPW
    branch, the obstacle blocking each direction's tool axis (−1: none;
    :func:`~stiffpose.collision.core.blocked_directions`), feasible (valid, unblocked, within the
    singularity margins) and the objective [m] (inf where not feasible) under ``holes[h]``'s load.
    """
    robot, cs = scene.robot, scene.collision()
    H, D = dirs.shape[:2]
    G = len(gam0)
    R0 = tool_frames(dirs.reshape(-1, 3)).reshape(H, D, 3, 3)
    R = R0[:, :, None] @ rot_z(gam0)[None, None]                                            # (H, D, G, 3, 3)
    T = transform(R, np.broadcast_to(np.asarray(points, float)[:, None, None], R.shape[:-2] + (3,)))
    q, valid, br = robot.ik_candidates(T.reshape(-1, 4, 4))
    S = valid.shape[-1]
    q, valid = q.reshape(H, D, G, S, -1), valid.reshape(H, D, G, S)
    br = np.asarray(br).reshape(H, D, G, S)
    blocked = blocked_directions(cs, np.repeat(np.asarray(points, float), D, axis=0),
                                 dirs.reshape(-1, 3)).reshape(H, D)
    feas = valid & (blocked < 0)[:, :, None, None]
    if feas.any():
        feas[feas] = within_margins(robot, q[feas], scene.singularity)
    obj = np.full((H, D, G, S), np.inf)
    if feas.any():
        d_all = np.broadcast_to(dirs[:, :, None, None, :], (H, D, G, S, 3))[feas]
        owner = np.broadcast_to(np.arange(H)[:, None, None, None], feas.shape)[feas]
        obj[feas] = hole_objectives(robot, q[feas], d_all, owner, holes, objective)
    return [(R0[h], q[h], valid[h], br[h], blocked[h], feas[h], obj[h]) for h in range(H)]


@dataclass(frozen=True)
class DiscRows:
    """The lateral discs of several holes, one row per posture (``lateral (N,)``, ``thrust (N,)`` [N]):
    what :func:`~stiffpose.analysis.objectives.deflection_objective` reads of a disc hole."""

    lateral: np.ndarray
    thrust: np.ndarray
    load_set: str = "disc"


def hole_objectives(robot, q, d, owner, holes, objective: str) -> np.ndarray:
    """Objective [m] of postures ``q (N, n)`` with tool axes ``d (N, 3)``, posture k under the load
    of ``holes[owner[k]]`` (:func:`predicted_objective`: one call for all holes without a load set,
    one for all lateral discs, one per hole with another set).

    >>> import stiffpose as sp
    >>> r = sp.load_robot("fanuc_m10ia")
    >>> q = np.array([[0.1, 0.3, -0.2, 0.0, -1.1, 0.4], [0.2, 0.1, 0.1, 0.3, -0.9, 0.0]])
    >>> T = r.fk(q)
    >>> hs = [sp.Hole(T[k, :3, 3], T[k, :3, 2], thrust=250.0, lateral=0.1 * k) for k in range(2)]
    >>> (hole_objectives(r, q, T[:, :3, 2], np.arange(2), hs, "worst_case") * 1e6).round(3).tolist()
    [96.037, 57.441]
    """
    out = np.empty(len(q))
    w = np.empty((len(q), 6))
    groups: dict = {}                                # None | "disc" | ("own", h) → the holes batched
    for h in np.unique(owner):
        k = owner == h
        w[k] = holes[h].wrench(d[k])
        kind = holes[h].load_set
        groups.setdefault(kind if kind in (None, "disc") else ("own", int(h)), []).append(int(h))
    for key, hs in groups.items():
        k = np.isin(owner, hs)
        if key is None:
            load = None
        elif key == "disc":
            load = DiscRows(np.array([holes[h].lateral for h in owner[k]]), np.array([holes[h].thrust for h in owner[k]]))
        else:
            load = holes[hs[0]]
        out[k] = predicted_objective(robot, q[k], d[k], w[k], objective, load)[0]
    return out
