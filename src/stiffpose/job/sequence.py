"""Choice and order together: per hole every verified posture within the deflection tolerance of its
optimum, then the hole order (travelling salesman on move times) and one posture per hole (the ladder
graph), alternated until the order repeats.  Lexicographic: no hole worse than its own optimum by more
than ``tolerance``; among those, the shortest cycle of joint moves."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stiffpose.analysis.objectives import predicted_objective
from stiffpose.analysis.singularity import within_margins
from stiffpose.errors import InfeasibleError
from stiffpose.frames import rot_z, transform
from stiffpose.job.ladder import shortest_path
from stiffpose.job.order import tsp_order
from stiffpose.job.timing import MotionLimits, move_times
from stiffpose.planning.posture import plan_posture
from stiffpose.planning.search import tool_frames

#: relative slack on "within the tolerance of the optimum" (round-off of two evaluations)
REL_EPS = 1e-9


@dataclass(frozen=True, eq=False)
class Candidates:
    """Verified postures of one hole: ``q (K, n)`` [rad], ``objective (K,)`` [m], ``branch (K,)``;
    ``optimum`` the per-hole :class:`~stiffpose.planning.result.PostureResult`."""

    q: np.ndarray
    objective: np.ndarray
    branch: np.ndarray
    optimum: object


def hole_candidates(scene, hole, optimum, tolerance: float = 0.0, gamma_step_deg: float = 30.0) -> Candidates:
    """Every collision-free, in-limit, in-margin posture of ``hole`` (each IK branch and winding, the tool
    turned about its axis in ``gamma_step_deg`` steps) whose objective is within ``tolerance`` (relative)
    of ``optimum.objective``; the optimum itself always among them (first)."""
    r = scene.robot
    d = np.asarray(optimum.axis, float)
    g = np.deg2rad(np.arange(0.0, 360.0, gamma_step_deg))
    R = tool_frames(d[None])[0][None] @ rot_z(g)
    T = transform(R, np.broadcast_to(hole.point, (len(g), 3)))
    sols = r.ik(T)
    q = sols.q[sols.valid]
    br = sols.branch[sols.valid]
    if len(q):
        keep = within_margins(r, q, scene.singularity)
        q, br = q[keep], br[keep]
    if len(q):
        obj, _ = predicted_objective(r, q, np.broadcast_to(d, q.shape[:-1] + (3,)),
                                     hole.wrench(np.broadcast_to(d, q.shape[:-1] + (3,))), optimum.objective_name)
        keep = obj <= optimum.objective * (1.0 + tolerance) * (1.0 + REL_EPS)
        q, br, obj = q[keep], br[keep], obj[keep]
    cs = scene.collision()
    ok = np.array([cs.feasible(x) for x in q], dtype=bool) if len(q) else np.zeros(0, bool)
    q, br, obj = q[ok], br[ok], obj[ok]
    q = np.vstack([optimum.q[None], q])
    obj = np.concatenate([[optimum.objective], obj])
    br = np.concatenate([[optimum.branch], br])
    _, first = np.unique(np.round(q, 9), axis=0, return_index=True)
    idx = np.sort(first)
    return Candidates(q[idx], obj[idx], br[idx], optimum)


@dataclass(frozen=True, eq=False)
class Sequence:
    """``order`` (hole indices, visiting order), ``choice`` (candidate index per hole, by hole index),
    ``q (N, n)`` chosen postures (by hole index), ``move_times (N + 1,)`` [s] home → first, …, last → home,
    ``cycle_time`` [s] (the joint moves), ``flips`` (branch changes between consecutive holes),
    ``rounds`` of the order/ladder alternation."""

    order: list
    choice: list
    q: np.ndarray
    move_times: np.ndarray
    cycle_time: float
    flips: int
    rounds: int


def _ladder(order, pair_times, home_times):
    start = home_times[order[0]][0]
    edges = [pair_times[(a, b)] for a, b in zip(order[:-1], order[1:])]
    path, total = shortest_path(start, edges, end=home_times[order[-1]][1])
    return path, total


def move_tables(cands: list[Candidates], home, limits: MotionLimits):
    """Move times between every pair of candidates of every two holes, and from / to home."""
    N = len(cands)
    home = np.asarray(home, float)
    pair = {(a, b): move_times(limits, cands[a].q, cands[b].q) for a in range(N) for b in range(N) if a != b}
    home_t = {a: (move_times(limits, home[None], cands[a].q)[0], move_times(limits, cands[a].q, home[None])[:, 0])
              for a in range(N)}
    return pair, home_t


def sequence(cands: list[Candidates], home, limits: MotionLimits, max_rounds: int = 8, blocked=(),
             tables=None) -> Sequence:
    """The order and the choice: TSP on the best pairwise move times, the ladder on that order, then the
    TSP on the chosen postures' move times, … until the order repeats (the best cycle found is kept).

    ``blocked``: candidates known to be unusable, ``(a, i)`` candidate i of hole a (no transition may
    enter or leave it); ``tables``: precomputed :func:`move_tables`."""
    N = len(cands)
    if N == 0:
        raise InfeasibleError("no holes to sequence")
    home = np.asarray(home, float)
    pair, home_t = tables if tables is not None else move_tables(cands, home, limits)
    pair = {k: v.copy() for k, v in pair.items()}
    home_t = {k: (v[0].copy(), v[1].copy()) for k, v in home_t.items()}
    for a, i in blocked:
        home_t[a][0][i] = home_t[a][1][i] = np.inf
        for b in range(N):
            if b != a:
                pair[(a, b)][i, :] = np.inf
                pair[(b, a)][:, i] = np.inf
    C = np.zeros((N + 1, N + 1))
    for a in range(N):
        C[0, a + 1], C[a + 1, 0] = home_t[a][0].min(), home_t[a][1].min()
        for b in range(N):
            if a != b:
                C[a + 1, b + 1] = pair[(a, b)].min()
    best, seen, rounds = None, set(), 0
    for rounds in range(1, max_rounds + 1):
        order = [i - 1 for i in tsp_order(C)]
        if tuple(order) in seen:
            break
        seen.add(tuple(order))
        path, total = _ladder(order, pair, home_t)
        if best is None or total < best[2] - 1e-12:
            best = (order, path, total)
        pick = {h: k for h, k in zip(order, path)}
        for a in range(N):                       # the chosen postures' move times for the next order
            C[0, a + 1], C[a + 1, 0] = home_t[a][0][pick[a]], home_t[a][1][pick[a]]
            for b in range(N):
                if a != b:
                    C[a + 1, b + 1] = pair[(a, b)][pick[a], pick[b]]
    order, path, total = best
    if not np.isfinite(total):
        raise InfeasibleError("every order and choice of postures needs a blocked transition")
    choice = [0] * N
    for h, k in zip(order, path):
        choice[h] = int(k)
    q = np.stack([cands[h].q[choice[h]] for h in range(N)])
    # the legs' times, read from the tables the ladder used (no second ruckig pass)
    mt = np.array([home_t[order[0]][0][choice[order[0]]]]
                  + [pair[(a, b)][choice[a], choice[b]] for a, b in zip(order[:-1], order[1:])]
                  + [home_t[order[-1]][1][choice[order[-1]]]])
    br = [int(cands[h].branch[choice[h]]) for h in order]
    flips = int(sum(a != b for a, b in zip(br[:-1], br[1:])))
    return Sequence(order, choice, q, mt, float(mt.sum()), flips, rounds)


def plan_sequence(scene, holes, home, limits: MotionLimits, tolerance: float = 0.0, objective: str = "norm",
                  gamma_step_deg: float = 30.0):
    """Per-hole optima (:func:`~stiffpose.planning.posture.plan_posture`), their candidates, and the
    :func:`sequence`; an infeasible hole makes the job infeasible, naming it."""
    optima = [plan_posture(scene, h, objective=objective, baselines=False) for h in holes]
    bad = [f"{h.name or i}: {o.reason}" for i, (h, o) in enumerate(zip(holes, optima)) if not o.status.answered]
    if bad:
        raise InfeasibleError("no feasible posture for " + "; ".join(bad))
    cands = [hole_candidates(scene, h, o, tolerance, gamma_step_deg) for h, o in zip(holes, optima)]
    return sequence(cands, home, limits), cands
