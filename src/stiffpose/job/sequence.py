"""Choice and order together: per hole every verified posture within its deflection bound, then the hole
order (travelling salesman on move times) and one posture per hole (the ladder graph), alternated until
the order repeats — or, for up to :data:`~stiffpose.job.exact.EXACT_MAX` holes, both at once exactly
(:mod:`~stiffpose.job.exact`).  Lexicographic: no hole beyond its bound; among the postures within it,
the least cycle of joint moves plus ``flip_cost`` seconds per configuration change (a change of IK
branch between consecutive postures, home at both ends included), with at most ``max_flips`` of them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stiffpose.errors import InfeasibleError
from stiffpose.job.exact import EXACT_MAX, exact_sequence
from stiffpose.job.ladder import legs, order_ladder
from stiffpose.job.order import SOLUTIONS, solve_order
from stiffpose.job.tables import move_tables
from stiffpose.job.timing import MotionLimits
from stiffpose.planning.candidates import sample, screen
from stiffpose.planning.search import free_postures

#: relative slack on "within the tolerance of the optimum": the refined optimum sits on its hole to
#: the verifier's 1e-9 m, the candidates are exact IK solutions, so postures equivalent to the optimum
#: (the tool turned about its axis) differ from it by ~1e-8 relative — 1e-9 dropped them at random
REL_EPS = 1e-6


@dataclass(frozen=True, eq=False)
class Candidates:
    """Verified postures of one hole: ``q (K, n)`` [rad], ``objective (K,)`` [m], ``branch (K,)``;
    ``optimum`` the per-hole :class:`~stiffpose.planning.result.PostureResult`."""

    q: np.ndarray
    objective: np.ndarray
    branch: np.ndarray
    optimum: object


#: the γ step [deg] of the job's candidates (``Process.gamma_step_deg``'s default): coarser than the
#: planner's 2.5° (:data:`~stiffpose.planning.search.GAMMA_STEP`) — every γ of every winding is a node of
#: the order and choice — and the step the pinned job answers were planned with
JOB_GAMMA_STEP = 30.0


#: holes whose candidates are sampled, screened and checked in one pass (bounds the batch's memory)
CHUNK = 32


def hole_candidates(scene, hole, optimum, tolerance: float = 0.0, gamma_step_deg: float = JOB_GAMMA_STEP,
                    bound: float | None = None) -> Candidates:
    """Every collision-free, in-limit, in-margin posture of ``hole`` (each IK branch and winding, the tool
    turned about its axis in ``gamma_step_deg`` steps) whose objective is within ``tolerance`` (relative)
    of ``optimum.objective`` — or at most ``bound`` [m] when given; the optimum itself always among them
    (first).  One hole of :func:`job_candidates`."""
    return job_candidates(scene, [hole], [optimum], tolerance, gamma_step_deg, None if bound is None else [bound])[0]


def job_candidates(scene, holes, optima, tolerance: float = 0.0, gamma_step_deg: float = JOB_GAMMA_STEP,
                   bounds=None, verdicts=None) -> list[Candidates]:
    """:func:`hole_candidates` of every hole (``optima`` their PostureResults, ``bounds`` their deflection
    bounds [m] or None), :data:`CHUNK` holes at a time through the posture search's stages
    (:mod:`stiffpose.planning.candidates`) along each optimum's axis:
    :func:`~stiffpose.planning.candidates.sample` (every winding) and
    :func:`~stiffpose.planning.candidates.screen`, the bound, then the collision stage
    (:func:`~stiffpose.planning.search.free_postures`) — not for an optimum's own posture and its twins,
    which the planner verified (they are the optimum, kept first); ``verdicts`` the collision stage's
    answers kept for later batches of the same scene (:func:`~stiffpose.planning.search.free_postures`)."""
    g = np.deg2rad(np.arange(0.0, 360.0, gamma_step_deg))
    out = []
    for a in range(0, len(holes), CHUNK):
        hs, os_ = holes[a:a + CHUNK], optima[a:a + CHUNK]
        bs = [None] * len(hs) if bounds is None else bounds[a:a + CHUNK]
        sets = sample(scene, np.stack([h.point for h in hs]), np.stack([np.asarray(o.axis, float) for o in os_])[:, None],
                      g, windings=True)
        for name in dict.fromkeys(o.objective_name for o in os_):        # one screen per objective
            k = [i for i, o in enumerate(os_) if o.objective_name == name]
            for i, c in zip(k, screen(scene, [sets[i] for i in k], [hs[i] for i in k], name)):
                sets[i] = c
        rows = []
        for c, o, bound in zip(sets, os_, bs):
            q, br, obj = c.q[c.feasible], c.branch[c.feasible], c.objective[c.feasible]
            if len(q):
                limit = o.objective * (1.0 + tolerance) if bound is None else max(bound, o.objective)
                keep = obj <= limit * (1.0 + REL_EPS)
                q, br, obj = q[keep], br[keep], obj[keep]
            rows.append((q, br, obj, np.all(np.round(q, 9) == np.round(np.asarray(o.q, float), 9), axis=-1)))
        ok = free_postures(scene.collision(), np.concatenate([r[0] for r in rows]).reshape(-1, scene.robot.n),
                           skip=np.concatenate([r[3] for r in rows]), verdicts=verdicts)
        cuts = np.cumsum([len(r[0]) for r in rows])[:-1]
        for (q, br, obj, _), o, f in zip(rows, os_, np.split(ok, cuts)):
            q = np.vstack([o.q[None], q[f]])
            obj = np.concatenate([[o.objective], obj[f]])
            br = np.concatenate([[o.branch], br[f]])
            _, first = np.unique(np.round(q, 9), axis=0, return_index=True)
            idx = np.sort(first)
            out.append(Candidates(q[idx], obj[idx], br[idx], o))
    return out


@dataclass(frozen=True, eq=False)
class Sequence:
    """``order`` (hole indices, visiting order), ``choice`` (candidate index per hole, by hole index),
    ``q (N, n)`` chosen postures (by hole index), ``move_times (N + 1,)`` [s] home → first, …, last → home,
    ``cycle_time_s`` [s] (the joint moves), ``flips`` (configuration changes: branch changes between
    consecutive postures, home at both ends included), ``rounds`` of the order/ladder alternation (0:
    solved exactly), ``objective`` [s] the cycle of joint moves plus the flip cost of every change; ``notes``
    what the job's notes must say (a fallback hole order)."""

    order: list
    choice: list
    q: np.ndarray
    move_times: np.ndarray
    cycle_time_s: float
    flips: int
    rounds: int
    objective: float = 0.0
    notes: tuple = ()

    @property
    def cycle_time(self) -> float:
        """The old name of :attr:`cycle_time_s` [s] (read-only; kept for old callers)."""
        return self.cycle_time_s


def sequence(cands: list[Candidates], home, limits: MotionLimits, max_rounds: int = 8, tables=None,
             max_flips: int | None = None, exact: bool | None = None) -> Sequence:
    """The order and the choice minimising the joint moves' cycle plus the tables' flip cost per
    configuration change, with at most ``max_flips`` changes: exactly (:func:`exact_sequence`) for up to
    :data:`EXACT_MAX` holes (``exact``: force either way), else the TSP on the hole-level costs
    (:meth:`~stiffpose.job.tables.MoveTables.hole_costs`), the ladder on that order, then the TSP on the chosen postures'
    costs, … until the order repeats or the cycle stops getting cheaper (the best found is kept).
    ``tables``: a :func:`move_tables` (with its blocked candidates and flip cost) to reuse."""
    N = len(cands)
    if N == 0:
        raise InfeasibleError("no holes to sequence")
    tables = tables if tables is not None else move_tables(cands, home, limits)
    exact = N <= EXACT_MAX if exact is None else exact
    best, seen, rounds, notes = None, set(), 0, []
    if exact:
        order, path, total = exact_sequence(tables, max_flips)
        best = (order, path, total)
    else:
        C = tables.hole_costs()
        for rounds in range(1, max_rounds + 1):
            # the first order gets the full search budget, the later ones (small changes) a third
            o = solve_order(C, SOLUTIONS if rounds == 1 else SOLUTIONS // 3)
            if o.note and o.note not in notes:
                notes.append(o.note)
            order = [i - 1 for i in o.nodes]
            if tuple(order) in seen:
                break
            seen.add(tuple(order))
            path, total = order_ladder(order, tables, max_flips)
            if best is not None and not total < best[2] * (1 - 1e-9):
                break                                              # no better cycle: order and ladder agree
            best = (order, path, total)
            if not np.isfinite(total):
                break
            pick = dict(zip(order, path))
            C = tables.hole_costs([pick[a] for a in range(N)])    # the chosen postures' costs, next order
    order, path, total = best
    if not np.isfinite(total):
        limit = "" if max_flips is None else f" or changes configuration more than max_flips = {max_flips} times"
        raise InfeasibleError(f"every order and choice of postures needs a blocked transition{limit}")
    choice = [0] * N
    for h, k in zip(order, path):
        choice[h] = int(k)
    q = np.stack([cands[h].q[choice[h]] for h in range(N)])
    mt, flips = legs(tables, order, choice)
    return Sequence(order, choice, q, mt, float(mt.sum()), flips, rounds, float(mt.sum() + tables.flip_cost * flips),
                    tuple(notes))
