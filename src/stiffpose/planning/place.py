"""The worktable placement search (docs/method.md §9): Sobol samples over the variables that vary,
a compass search from the best, a floor map; every batch through a ``concurrent.futures.Executor``."""

from __future__ import annotations

import os
import time
import warnings
from concurrent.futures import Executor

import numpy as np

from stiffpose.errors import InputError
from stiffpose.planning.placement import PlacementProblem, PlacementResult, evaluate_placement, placement_objective
from stiffpose.pools import process_pool
from stiffpose.status import Status


#: without an executor or a worker count, the search runs in this process and starts a process pool
#: only when the work still ahead is estimated above this many seconds of one core — a pool's workers
#: need ~2 s to start (imports, the cell's meshes), more than a small search takes
POOL_AFTER_S = 4.0


def work(item):
    """Executor work item: ``(problem, pose)`` → ``(full pose (6,), objective, reason)`` (picklable)."""
    problem, pose = item
    obj, why = placement_objective(problem, pose)
    return problem.full(pose), obj, why


def evaluate_many(problem, poses, executor, progress=None, seen=None):
    """``work`` for every pose, in order, through ``executor`` (None: in this process). ``seen``: a dict
    of the answers so far by the full pose's bytes — a pose the search visits again (a compass step
    clipped at a bound, a map point already sampled) is answered from it, not evaluated again."""
    seen = {} if seen is None else seen
    full = [problem.full(p) for p in poses]
    keys = [f.tobytes() for f in full]
    new = {k: f for k, f in zip(keys, full) if k not in seen}        # in order, each pose once
    todo = list(new)
    items = [(problem, new[k]) for k in todo]
    results = map(work, items) if executor is None else executor.map(work, items)
    for k, r in zip(todo, results):
        seen[k] = r
        if progress:
            progress(1)
    if progress and len(keys) > len(todo):
        progress(len(keys) - len(todo))
    return [seen[k] for k in keys]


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


def place_worktable(problem: PlacementProblem, executor: Executor | None = None, progress: bool = False,
                    workers: int | None = None, seed: int = 0) -> PlacementResult:
    """Choose the worktable pose (and height and fixture tilt, where the problem lets them vary)
    minimising the max (or mean) predicted hole deflection.

    Parameters
    ----------
    problem : PlacementProblem, or the problem file's :class:`~stiffpose.problems.placement.PlacementJob`
    executor : concurrent.futures.Executor, optional
        Where candidates are evaluated. A Dask ``Client.get_executor()`` or a
        Ray executor works unchanged.
    workers : processes of a local pool (1: none, all in this process). Default: this process
        first, and a pool on every core once the first batch shows the rest of the search would
        take more than :data:`POOL_AFTER_S` seconds of one core. The answer is the same either way.
    progress : show a progress bar.
    seed : scrambling seed of the Sobol sequence (the search is deterministic for a seed).

    Examples
    --------
    >>> import stiffpose as sp
    >>> p = sp.load_problem(sp.data_root() / "problems/worktable_placement.toml").spec
    >>> p.objective, len(p.holes) >= 8
    ('max', True)
    """
    from scipy.stats import qmc
    problem = getattr(problem, "spec", problem)          # a loaded problem file (problems.placement)
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise InputError(f"workers: expected a positive integer, got {workers!r}")
    auto = executor is None and workers is None and (os.cpu_count() or 1) > 1
    own = executor is None and workers is not None and workers > 1
    ex = process_pool(workers) if own else executor
    lo, hi = problem.bounds()
    span = hi - lo
    dims = int((span > 0).sum())
    n_total = (problem.samples + problem.refine_starts * problem.refine_steps * 2 * dims
               + problem.map_steps ** 2 + 1)
    bar, tick = None, None
    if progress:
        from rich.progress import Progress
        bar = Progress(transient=True)
        bar.start()
        task = bar.add_task("placing the worktable", total=n_total)
        tick = lambda k: bar.advance(task, k)  # noqa: E731
    try:
        active = np.flatnonzero(span > 0)                 # Sobol over the variables that vary only
        with warnings.catch_warnings():                  # "balance properties … power of 2": fine here
            warnings.simplefilter("ignore", UserWarning)
            pts = qmc.Sobol(d=max(len(active), 1), scramble=True, seed=seed).random(problem.samples)
        cand = np.tile(lo, (problem.samples, 1))
        cand[:, active] = lo[active] + pts[:, :len(active)] * span[active]
        naive = naive_pose(problem)
        t0 = time.perf_counter()
        seen: dict = {}                                   # full pose bytes → answer: no pose twice
        evals = evaluate_many(problem, np.vstack([naive[None], cand]), ex, tick, seen)
        if auto and (time.perf_counter() - t0) / len(evals) * (n_total - len(evals)) > POOL_AFTER_S:
            ex, own = process_pool(os.cpu_count() or 1), True
        hist = [(p, o) for p, o, _ in evals]
        naive_obj = evals[0][1]
        # compass search from the best distinct starts
        order = sorted(range(len(hist)), key=lambda i: hist[i][1])
        starts = [hist[i] for i in order[:problem.refine_starts] if np.isfinite(hist[i][1])]
        step0 = np.where(span > 0, span / 8, 0.0)
        for p0, o0 in starts:
            p, o, step = p0.copy(), o0, step0.copy()
            for _ in range(problem.refine_steps):
                trial = []
                for k in range(6):
                    for sgn in (1, -1):
                        if step[k] > 0:
                            t = p.copy()
                            t[k] = np.clip(t[k] + sgn * step[k], lo[k], hi[k])
                            trial.append(t)
                if not trial:
                    break
                res = evaluate_many(problem, trial, ex, tick, seen)
                hist += [(pp, oo) for pp, oo, _ in res]
                j = int(np.argmin([r[1] for r in res]))
                if res[j][1] < o:
                    p, o = res[j][0], res[j][1]
                else:
                    step = step / 2
        best_i = int(np.argmin([h[1] for h in hist]))
        best_pose, best_obj = hist[best_i]
        # floor map at the best yaw
        fmap = {"x": None, "y": None, "yaw": None, "objective": None}
        if problem.map_steps > 1 and np.isfinite(best_obj):
            xs = np.linspace(problem.x[0], problem.x[1], problem.map_steps)
            ys = np.linspace(problem.y[0], problem.y[1], problem.map_steps)
            grid = [np.r_[x, y, best_pose[2:]] for x in xs for y in ys]
            res = evaluate_many(problem, grid, ex, tick, seen)
            vals = np.array([r[1] for r in res]).reshape(len(xs), len(ys))
            hist += [(pp, oo) for pp, oo, _ in res]
            fmap = {"x": xs, "y": ys, "yaw": best_pose[2], "objective": np.where(np.isfinite(vals), vals, np.nan)}
            i = int(np.argmin(np.where(np.isfinite(vals), vals, np.inf)))
            if np.isfinite(vals.flat[i]) and vals.flat[i] < best_obj:
                best_obj = float(vals.flat[i])
                best_pose = np.array(grid[i], float)
    except BaseException:                      # interrupted (Ctrl-C) or failed: do not wait for queued work
        if own:
            ex.shutdown(wait=False, cancel_futures=True)
            own = False
        raise
    finally:
        if own:
            ex.shutdown()
        if bar is not None:
            bar.stop()
    H = np.array([[*p, o] for p, o in hist], float)
    naive_d = {"pose": {"x_m": naive[0], "y_m": naive[1], "yaw_deg": float(np.rad2deg(naive[2])), "z_m": naive[3],
                        "tilt_x_deg": float(np.rad2deg(naive[4])), "tilt_y_deg": float(np.rad2deg(naive[5]))},
               "objective_m": None if not np.isfinite(naive_obj) else float(naive_obj)}
    if not np.isfinite(best_obj):
        why = evaluate_placement(problem, naive)[2] or "every sampled placement is infeasible"
        return PlacementResult(Status.INFEASIBLE, f"no placement in the search box keeps every hole feasible "
                               f"(e.g. naive placement: {why})", None, None, (), fmap, naive_d, len(hist), H)
    best_pose = problem.full(best_pose)
    obj, holes, _ = evaluate_placement(problem, best_pose, baselines=True)
    return PlacementResult(Status.OPTIMAL, "", best_pose[:3].copy(), float(obj), tuple(holes), fmap,
                           naive_d, len(hist), H, best_pose)
