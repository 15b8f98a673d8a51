"""The placement search's walk between neighbouring basins (docs/placement.md): where the best
placements lie in a narrow valley of small basins of nearly the same objective (a max over holes that
balance, each hole's best posture one of the sampled turns about its drill axis, feasible in a small
region), a local search stops in the first basin it reaches.  A walk keeps a few incumbents (the best
of distinct families of local results) and spends a count of rounds on them: each round samples the
box around one incumbent (scrambled Sobol), searches from the best samples (fine compass searches,
turned polls), and, where that paid, steps on along the move it made (a pattern move, as in
Hooke–Jeeves: the valley's direction) while that pays.  The round goes to the best incumbent that has
not failed :data:`IDLE` rounds in a row (the best of all when every one has).

Coordinates are the caller's: ``evaluate(U, cutoff) -> [(u, objective, reason)]`` on vectors (6,) in
``[lo, hi]`` with the steps' scale ``span`` and a ``period`` per slot (> 0: it wraps around).  Every
limit is a count; the same calls give the same answer."""

from __future__ import annotations

import warnings

import numpy as np

from stiffpose.planning.compass import compass, distinct_starts

#: the samples of a round, their box (± RADIUS of each span around the incumbent), the slack above the
#: incumbent they are decided against, and the searches from the best of them (first step a quarter
#: of the box's half-size)
SAMPLES, RADIUS, SLACK, STARTS = 64, 1 / 8, 0.02, 2
#: after a round that found nothing the box shrinks by SHRINK, back to RADIUS after LEVELS of them (a
#: variable neighbourhood: 1/8, 1/16, 1/32 of each span, 1/8 again …) or after a round that paid
SHRINK, LEVELS = 0.5, 3
#: pattern moves after a round that paid, at most
PATTERN = 4
#: an incumbent whose last IDLE rounds found nothing waits while another has rounds to try
IDLE = 3
#: a compass search's rounds, at most (each round polls every slot up and down)
MAX_ROUNDS = 60


def sobol_box(n: int, lo, hi, seed) -> np.ndarray:
    """``n`` scrambled-Sobol points ``(n, 6)`` in the box ``[lo, hi]`` (6,) each (a slot with
    ``lo == hi`` fixed), scrambling ``seed`` (an int, as scipy takes it, or a sequence of ints: a
    ``numpy.random.default_rng`` of it)."""
    from scipy.stats import qmc
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    active = np.flatnonzero(hi > lo)
    with warnings.catch_warnings():                      # "balance properties … power of 2": fine here
        warnings.simplefilter("ignore", UserWarning)
        rng = seed if isinstance(seed, (int, np.integer)) else np.random.default_rng(seed)
        pts = qmc.Sobol(d=max(len(active), 1), scramble=True, seed=rng).random(n)
    out = np.tile(lo, (n, 1))
    out[:, active] = lo[active] + pts[:, :len(active)] * (hi - lo)[active]
    return out


def wrap(u, lo, hi, period) -> np.ndarray:
    """``u (..., 6)`` with each periodic slot taken around its turn from ``lo`` and every slot clipped
    into ``[lo, hi]``."""
    per = np.asarray(period, float)
    turned = lo + np.mod(np.asarray(u, float) - lo, np.where(per > 0, per, 1.0))
    return np.clip(np.where(per > 0, turned, u), lo, hi)


def walk(evaluate, starts, lo, hi, span, period, tol, rounds: int, seed) -> tuple[np.ndarray, float]:
    """``rounds`` rounds of the walk (module docstring) from the incumbents ``starts`` [(u (6,),
    objective)], in ``[lo, hi]``; the compass searches stop below ``tol`` (6,); round ``k`` scrambles
    its samples with ``(*seed, k)``.  Returns the best ``(u, objective)`` found (the best start if
    nothing beats it).  Every evaluation goes through ``evaluate``."""
    lo, hi, span = (np.asarray(a, float) for a in (lo, hi, span))
    fams = [[np.asarray(u, float), float(o), 0] for u, o in starts if np.isfinite(o)]
    for k in range(rounds if fams else 0):        # fam: [u, objective, rounds in a row that found nothing]
        ready = [f for f in fams if f[2] < IDLE] or fams
        fam = min(ready, key=lambda f: f[1])             # the first of equals: the list is in rank order
        u, o, rad = fam[0], fam[1], RADIUS * SHRINK ** (fam[2] % LEVELS)
        step = rad / 4 * span
        cand = wrap(sobol_box(SAMPLES, u - rad * span, u + rad * span, [*seed, k]), lo, hi, period)
        res = evaluate(list(cand), o * (1 + SLACK))
        for p0, o0 in distinct_starts([(r[0], r[1]) for r in res], STARTS, span, rad / 4, period):
            r = compass(evaluate, p0, o0, step, lo, hi, tol, MAX_ROUNDS, True, period)
            if r.objective < o:
                u, o = r.pose, r.objective
        prev = fam[0]
        for _ in range(PATTERN if o < fam[1] else 0):   # on along the move that paid
            t = wrap(u + (u - prev), lo, hi, period)
            t_obj = evaluate([t], o * (1 + SLACK))[0][1]
            if not t_obj < o * (1 + SLACK):
                break
            r = compass(evaluate, t, t_obj, step, lo, hi, tol, MAX_ROUNDS, True, period)
            if not r.objective < o:
                break
            prev, u, o = u, r.pose, r.objective
        fam[2] = 0 if o < fam[1] else fam[2] + 1
        fam[0], fam[1] = u, o
    if not fams:
        return None, np.inf
    best = min(fams, key=lambda f: f[1])
    return best[0], best[1]
