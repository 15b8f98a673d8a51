"""The worktable placement search (docs/method.md §9): Sobol samples over the variables that vary,
compass searches from the best distinct samples (coarse, along the axes), the best of them carried on
to a fine tolerance (polling turned bases), ``hops`` rounds of samples around the best so far with
fine searches from the best of them (where the problem asks), where more than x, y and yaw vary the
same again in coordinates about J1 with a walk between basins (:func:`j1_searches`), a floor map;
every batch through a ``concurrent.futures.Executor``.

Deterministic: every limit counts samples, halvings or rounds, never seconds; processes start only
when the caller asks (``workers=N`` or an executor), so the answer is the same bytes on a quiet and on
a loaded machine, in process or through a pool."""

from __future__ import annotations

from concurrent.futures import Executor
from concurrent.futures.process import BrokenProcessPool
from contextlib import ExitStack

import numpy as np

from stiffpose.errors import InputError, WorkerError
from stiffpose.planning import basins
from stiffpose.planning.basins import sobol_box
from stiffpose.planning.compass import compass, distinct_starts
from stiffpose.planning.j1 import applies, j1_centre, reduced_box, to_pose, to_reduced
from stiffpose.planning.placement import (
    PlacementProblem,
    PlacementResult,
    evaluate_placement,
    placement_objective,
)
from stiffpose.pools import process_pool
from stiffpose.progress import Progress, check_progress, counter, reporter
from stiffpose.status import Status

#: the compass searches start with steps of this fraction of each variable's range
STEP0 = 1 / 8
#: every local search goes on until each step is below this fraction of its variable's range (0.27 mm
#: of a 1.1 m range, 0.09° of a full turn): the best placement usually sits at an edge where a hole's
#: best posture stops being feasible, and the search ends within twice its last step of that edge
FINE = 1 / 4096
#: coarse searches ending within this fraction of the best one are carried on to FINE too
BAND = 0.002
#: the fine searches poll turned bases (planning.compass.basis), the coarse ones the axes
TURN = (False, True)
#: a range within this of 2π [rad] is a full turn: the heading wraps around (a file's ±3.1416)
TURN_TOL = 1e-3
#: a hop (``problem.hops`` rounds): HOP_SAMPLES Sobol points within ± HOP_RADIUS of each range around the
#: best so far, decided against HOP_SLACK above it; fine searches (first step HOP_RADIUS / 4 of each
#: range) from the HOP_STARTS best of them lying more than HOP_RADIUS / 4 of a range apart — where
#: several placements of nearly the same objective lie close together (a minimax of holes that balance)
HOP_SAMPLES, HOP_RADIUS, HOP_SLACK, HOP_STARTS = 64, 1 / 8, 0.02, 3
#: the search about J1 (j1_searches), where x, y and a full turn of yaw vary and more than these three
#: do: J1_SAMPLES Sobol points per variable beyond three, coarse compass searches from the J1_STARTS best
#: distinct per variable beyond two, the J1_FAMILIES best distinct results walked for J1_ROUNDS rounds
J1_SAMPLES, J1_STARTS, J1_FAMILIES, J1_ROUNDS = 128, 3, 3, 16
#: the walk's compass searches stop at J1_WALK × FINE of each span; its answer is searched on to FINE
J1_WALK = 8
#: a cap on any one compass search's rounds (each round polls every variable up and down)
MAX_ROUNDS = 60
#: the message for a pool whose workers died (in a script, most often the missing main guard)
BROKEN = ("the {n} worker processes of the placement search stopped before they answered; in a script, "
          "put the code that calls place_worktable under `if __name__ == \"__main__\":` (each worker "
          "imports the script), or leave workers unset to search in this process")


def work(item):
    """Executor work item: ``(problem, pose[, cutoff])`` → ``(full pose (6,), objective, reason)``
    (picklable; :func:`~stiffpose.planning.placement.placement_objective` with its cutoff)."""
    problem, pose, *cut = item
    obj, why = placement_objective(problem, pose, *cut)
    return problem.full(pose), obj, why


def evaluate_many(problem, poses, executor, advance=None, seen=None, cutoff: float = np.inf):
    """``work`` for every pose, in order, through ``executor`` (None: in this process), each only as far
    as deciding whether it beats ``cutoff`` [m].  ``seen``: a dict of the answers so far by the full
    pose's bytes — a pose the search visits again (a compass step clipped at a bound, a map point
    already sampled) is answered from it, not evaluated again, unless it was cut off below this
    ``cutoff`` (then it is evaluated again with this one).  ``advance(k)``: called with the count of
    poses answered (a :func:`stiffpose.progress.counter`), or None."""
    seen = {} if seen is None else seen
    full = [problem.full(p) for p in poses]
    keys = [f.tobytes() for f in full]

    def known(k):                                                   # seen[k]: (answer, cutoff it was cut at)
        return k in seen and (seen[k][1] is None or seen[k][1] >= cutoff)
    new = {k: f for k, f in zip(keys, full) if not known(k)}         # in order, each pose once
    todo = list(new)
    items = [(problem, new[k]) if not np.isfinite(cutoff) else (problem, new[k], cutoff) for k in todo]
    results = map(work, items) if executor is None else executor.map(work, items)
    for k, r in zip(todo, results):
        seen[k] = (r, cutoff if r[2] == "at least the cutoff" else None)
        if advance:
            advance(1)
    if advance and len(keys) > len(todo):
        advance(len(keys) - len(todo))
    return [seen[k][0] for k in keys]


def naive_pose(problem: PlacementProblem) -> np.ndarray:
    """The table centred in front of the robot: y = 0, yaw = 0, the nearest x that
    keeps 0.1 m from the base's footprint, inside the search box when possible; the table's
    own height (size[2], clipped into the z range) and no tilt (clipped into the tilt ranges): (6,)."""
    if problem.naive is not None:
        return problem.full(problem.naive)
    base_r = 0.2
    x = base_r + 0.1 + problem.size[0] / 2
    lo, hi = problem.bounds()
    v = np.array([x, 0.0, 0.0, float(problem.size[2]), 0.0, 0.0])
    return problem.full(np.clip(v, lo, hi))


def place_worktable(problem: PlacementProblem, *, executor: Executor | None = None, progress: Progress = None,
                    workers: int | None = None, seed: int = 0) -> PlacementResult:
    """Choose the worktable pose (and height and fixture tilt, where the problem lets them vary)
    minimising the max (or mean) predicted hole deflection.

    Parameters
    ----------
    problem : PlacementProblem, or the problem file's :class:`~stiffpose.problems.placement.PlacementJob`
    executor : concurrent.futures.Executor, optional
        Where candidates are evaluated. A Dask ``Client.get_executor()`` or a
        Ray executor works unchanged.
    workers : processes of a local pool; default (None) and 1: none, every placement is evaluated in
        this process — the library never starts a process the caller did not ask for. The answer is
        the same either way. A pool whose workers die (a script without the main guard: each worker
        imports it) raises :class:`WorkerError` saying what to add.
    progress : the one progress type (:mod:`stiffpose.progress`): stage ``"placing the worktable"``, one
        count per placement answered; its total is an estimate, raised when passed and set to the
        count at the end.
    seed : scrambling seed of the Sobol sequence (the search is deterministic for a seed).

    Every option after ``problem`` is keyword-only.

    Examples
    --------
    >>> import stiffpose as sp
    >>> p = sp.load_problem(sp.data_root() / "problems/worktable_placement.toml").spec
    >>> p.objective, len(p.holes) >= 8
    ('max', True)
    """
    problem = getattr(problem, "spec", problem)          # a loaded problem file (problems.placement)
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise InputError(f"workers: expected a positive integer, got {workers!r}")
    check_progress(progress)
    own = executor is None and workers is not None and workers > 1
    ex = process_pool(workers) if own else executor
    lo, hi = problem.bounds()
    span = hi - lo
    dims = int((span > 0).sum())
    n_total = (problem.samples + (problem.refine_starts * (problem.refine_steps + 2) + 8) * 2 * dims
               + problem.hops * (HOP_SAMPLES + HOP_STARTS * 12 * 2 * dims)
               + (dims > 3) * (J1_SAMPLES * (dims - 3) + J1_STARTS * (dims - 2) * 100 + J1_ROUNDS * 300)
               + problem.map_steps ** 2 + 1)                 # an estimate: the bar's length
    shown = ExitStack()                                   # the progress bar, closed in the finally below
    tick = counter(shown.enter_context(reporter(progress)), "placing the worktable", n_total)
    hist: list = []
    seen: dict = {}                                       # full pose bytes → answer: no pose twice

    def evaluate(poses, cutoff=np.inf):
        res = evaluate_many(problem, poses, ex, tick, seen, cutoff)
        hist.extend((pp, oo) for pp, oo, _ in res)
        return res
    try:
        naive = naive_pose(problem)
        evals = evaluate(np.vstack([naive[None], sobol_poses(problem, seed)]))
        local_searches(problem, evaluate, hist)
        j1_searches(problem, evaluate, hist, seed)
        hops(problem, evaluate, hist, seed)
        fmap = floor_map(problem, evaluate, hist)
        tick.finish()
    except BrokenProcessPool:
        if own:
            ex.shutdown(wait=False, cancel_futures=True)
            own = False
        raise WorkerError(BROKEN.format(n=workers or "pool")) from None
    except BaseException:                      # interrupted (Ctrl-C) or failed: do not wait for queued work
        if own:
            ex.shutdown(wait=False, cancel_futures=True)
            own = False
        raise
    finally:
        if own:
            ex.shutdown()
        shown.close()
    return _answer(problem, hist, naive, evals[0], fmap)


def sobol_poses(problem: PlacementProblem, seed: int = 0, n: int | None = None, box=None) -> np.ndarray:
    """``n`` (default ``problem.samples``) scrambled-Sobol poses ``(n, 6)`` over the variables that
    vary (the others at their fixed value), for the scrambling ``seed``; in ``box`` = ``(lo, hi)``
    (6,) each, default the problem's bounds (:func:`~stiffpose.planning.basins.sobol_box`)."""
    lo, hi = problem.bounds() if box is None else box
    return sobol_box(problem.samples if n is None else n, lo, hi, seed)


def _steps(problem: PlacementProblem):
    """``(lo, hi, step0, coarse, fine, period)`` (6,) each: the bounds, the compass searches' first,
    coarse and fine steps and the heading's period (2π for a full turn, else 0)."""
    lo, hi = problem.bounds()
    span = hi - lo
    period = np.where(np.abs(span - 2 * np.pi) < TURN_TOL, 2 * np.pi, 0.0)   # a heading over a full turn
    step0 = np.where(span > 0, span * STEP0, 0.0)
    return lo, hi, step0, step0 / 2 ** problem.refine_steps, np.where(span > 0, span * FINE, 0.0), period


def local_searches(problem: PlacementProblem, evaluate, hist: list) -> None:
    """Compass searches from the best distinct starts of ``hist`` to ``refine_steps`` halvings; those
    within :data:`BAND` of the best carried on to :data:`FINE` (an edge is found to its last step only:
    the coarse ranking is rough).  Every answer is appended to ``hist`` by ``evaluate``."""
    lo, hi, step0, coarse, fine, period = _steps(problem)
    local = [compass(evaluate, p0, o0, step0, lo, hi, coarse, MAX_ROUNDS, TURN[0], period)
             for p0, o0 in distinct_starts(hist, problem.refine_starts, hi - lo, STEP0, period)]
    top = min((r.objective for r in local), default=np.inf)
    for r in local:
        if problem.refine_steps > 0 and r.objective <= top * (1 + BAND):
            compass(evaluate, r.pose, r.objective, r.step, lo, hi, fine, MAX_ROUNDS, TURN[1], period)


def j1_searches(problem: PlacementProblem, evaluate, hist: list, seed: int = 0) -> None:
    """Where :func:`~stiffpose.planning.j1.applies` and more than x, y and yaw vary: a multi-start in the
    reduced coordinates about J1 (:mod:`stiffpose.planning.j1`: the turn about the axis that leaves the
    objective alike is not searched) and a walk between its basins (:mod:`stiffpose.planning.basins`).
    :data:`J1_SAMPLES` × (dims − 3) Sobol points of the reduced box (scrambling ``(seed, 1)``); coarse
    compass searches (as in :func:`local_searches`) from the :data:`J1_STARTS` × (dims − 2) best distinct
    of them and of the reduced images of ``hist``, those within :data:`BAND` of the best carried on to
    :data:`FINE`; the :data:`J1_FAMILIES` best distinct results walked for :data:`J1_ROUNDS` rounds
    (scrambling ``(seed, 2, round)``).  Every answer goes to ``hist`` as a full pose."""
    lo, hi = problem.bounds()
    dims = int((hi - lo > 0).sum())
    centre = j1_centre(problem.scenario.robot) if applies(problem) and dims > 3 and problem.refine_steps else None
    if centre is None:
        return
    rlo, rhi = reduced_box(problem, centre)
    span = rhi - rlo
    period = np.where(np.arange(6) == 2, 2 * np.pi, 0.0)                 # the relative heading wraps
    step0, coarse = span * STEP0, span * STEP0 / 2 ** problem.refine_steps

    def ev(U, cutoff=np.inf):                                             # reduced vectors → answers
        full = [to_pose(problem, centre, u) for u in U]
        res = iter(evaluate([f for f in full if f is not None], cutoff))
        return [(np.asarray(u, float), *((np.inf, "outside the box") if f is None else next(res)[1:]))
                for u, f in zip(U, full)]
    mine = [(u, o) for u, o, _ in ev(list(sobol_box(J1_SAMPLES * (dims - 3), rlo, rhi, (seed, 1))))]
    pool = [(to_reduced(centre, p), o) for p, o in hist if np.isfinite(o)] + mine
    local = [compass(ev, p0, o0, step0, rlo, rhi, coarse, MAX_ROUNDS, TURN[0], period)
             for p0, o0 in distinct_starts(pool, J1_STARTS * (dims - 2), span, STEP0, period)]
    top = min((r.objective for r in local), default=np.inf)
    done = [compass(ev, r.pose, r.objective, r.step, rlo, rhi, span * FINE, MAX_ROUNDS, TURN[1], period)
            if problem.refine_steps > 0 and r.objective <= top * (1 + BAND) else r for r in local]
    fams = distinct_starts([(r.pose, r.objective) for r in done], J1_FAMILIES, span, basins.RADIUS, period)
    u, o = basins.walk(ev, fams, rlo, rhi, span, period, span * FINE * J1_WALK, J1_ROUNDS, (seed, 2))
    if np.isfinite(o):
        compass(ev, u, o, span * FINE * J1_WALK, rlo, rhi, span * FINE, MAX_ROUNDS, TURN[1], period)


def hops(problem: PlacementProblem, evaluate, hist: list, seed: int = 0) -> None:
    """``problem.hops`` rounds, the k-th: :data:`HOP_SAMPLES` Sobol poses (scrambling ``seed + 1 + k``)
    within ± :data:`HOP_RADIUS` of each range around the best of ``hist`` (a heading wrapped around
    the turn, the others clipped into their bounds), each decided against :data:`HOP_SLACK` above
    the best; fine compass searches (turned polls) from the :data:`HOP_STARTS` best distinct of them.
    Every round runs (a count, not a test of improvement); every answer goes to ``hist``."""
    lo, hi, _, _, fine, period = _steps(problem)
    span = hi - lo
    for k in range(problem.hops):
        best_pose, best_obj = _best(hist)
        if not np.isfinite(best_obj):
            return
        box = (best_pose - HOP_RADIUS * span, best_pose + HOP_RADIUS * span)
        cand = sobol_poses(problem, seed + 1 + k, HOP_SAMPLES, box)
        turned = lo + np.mod(cand - lo, np.where(period > 0, period, 1.0))     # a heading around the turn
        cand = np.clip(np.where(period > 0, turned, cand), lo, hi)
        res = evaluate(list(cand), best_obj * (1 + HOP_SLACK))
        for p0, o0 in distinct_starts([(r[0], r[1]) for r in res], HOP_STARTS, span, HOP_RADIUS / 4, period):
            compass(evaluate, p0, o0, HOP_RADIUS / 4 * span, lo, hi, fine, MAX_ROUNDS, TURN[1], period)


def _best(hist: list):
    """The best ``(pose, objective)`` of ``hist`` (the first of equals)."""
    return hist[int(np.argmin([h[1] for h in hist]))]


def floor_map(problem: PlacementProblem, evaluate, hist: list) -> dict:
    """The objective on a ``map_steps`` × ``map_steps`` grid of (x, y) at the best heading (and height
    and tilt) so far: ``{"x", "y" (map_steps,) [m], "yaw" [rad], "objective" (map_steps, map_steps) [m]
    (nan: infeasible)}`` (all None without a map); a cell better than the best is searched from too."""
    best_pose, best_obj = _best(hist)
    if not (problem.map_steps > 1 and np.isfinite(best_obj)):
        return {"x": None, "y": None, "yaw": None, "objective": None}
    lo, hi, step0, _, fine, period = _steps(problem)
    xs = np.linspace(problem.x[0], problem.x[1], problem.map_steps)
    ys = np.linspace(problem.y[0], problem.y[1], problem.map_steps)
    grid = [np.r_[x, y, best_pose[2:]] for x in xs for y in ys]
    vals = np.array([r[1] for r in evaluate(grid)]).reshape(len(xs), len(ys))
    i = int(np.argmin(np.where(np.isfinite(vals), vals, np.inf)))
    if np.isfinite(vals.flat[i]) and vals.flat[i] < best_obj and problem.refine_steps > 0:
        compass(evaluate, np.array(grid[i], float), float(vals.flat[i]), step0, lo, hi, fine, MAX_ROUNDS, TURN[1], period)
    return {"x": xs, "y": ys, "yaw": best_pose[2], "objective": np.where(np.isfinite(vals), vals, np.nan)}


def _answer(problem: PlacementProblem, hist: list, naive, naive_eval, fmap) -> PlacementResult:
    """The :class:`PlacementResult` of a finished search: the best of ``hist`` re-evaluated with its
    holes' baselines, the naive placement's objective (or why it fails), the history."""
    best_pose, best_obj = _best(hist)
    naive_obj = naive_eval[1]
    H = np.array([[*p, o] for p, o in hist], float)
    naive_d = {"pose": {"x_m": naive[0], "y_m": naive[1], "yaw_deg": float(np.rad2deg(naive[2])), "z_m": naive[3],
                        "tilt_x_deg": float(np.rad2deg(naive[4])), "tilt_y_deg": float(np.rad2deg(naive[5]))},
               "objective_m": None if not np.isfinite(naive_obj) else float(naive_obj)}
    if not np.isfinite(naive_obj):                # say why the naive setup cannot drill the pattern
        naive_d["reason"] = evaluate_placement(problem, naive)[2] or naive_eval[2] or "infeasible"
    if not np.isfinite(best_obj):
        why = naive_d.get("reason") or "every sampled placement is infeasible"
        return PlacementResult(Status.INFEASIBLE, f"no placement in the search box keeps every hole feasible "
                               f"(e.g. naive placement: {why})", None, None, (), fmap, naive_d, len(hist), H)
    best_pose = problem.full(best_pose)
    obj, holes, _ = evaluate_placement(problem, best_pose, baselines=True)
    return PlacementResult(Status.OPTIMAL, "", best_pose[:3].copy(), float(obj), tuple(holes), fmap,
                           naive_d, len(hist), H, best_pose)
