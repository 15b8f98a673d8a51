"""The exact order and choice for a few holes: Held–Karp over (holes visited, last candidate posture),
the generalised travelling salesman of one posture per hole — every hole order × every choice, without
enumerating them.  Costs are the :class:`~stiffpose.job.tables.MoveTables`' (move times plus the
flip cost of each configuration change, home → … → home); with ``max_flips`` the states also count
the changes made so far.  ``2^N`` subsets: used up to :data:`EXACT_MAX` holes."""

from __future__ import annotations

import numpy as np

#: the most holes solved exactly (2^8 subsets × every candidate; beyond, order and ladder alternate)
EXACT_MAX = 8


def exact_sequence(tables, max_flips: int | None = None) -> tuple[list[int], list[int], float]:
    """``(order, choice by visiting position, total cost)`` minimising the tables' penalised cycle
    home → holes → home over every order and choice (ties: the first found in subset order); total
    ``inf`` (and empty lists) when every cycle is blocked or changes configuration more than
    ``max_flips`` times.

    >>> from types import SimpleNamespace
    >>> from stiffpose.job.sequence import Candidates
    >>> from stiffpose.job.tables import MoveTables
    >>> from stiffpose.job.timing import MotionLimits
    >>> c = [Candidates(np.array([[x]]), np.zeros(1), np.zeros(1, int), None) for x in (2.0, 1.0)]
    >>> t = MoveTables(c, [0.0], MotionLimits([1.0], [1e3], [1e9]))
    >>> o, k, total = exact_sequence(t)
    >>> o in ([0, 1], [1, 0]), round(total, 3)
    (True, 4.003)
    """
    N = len(tables.cands)
    sizes = [len(c.q) for c in tables.cands]
    off = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
    M = int(off[-1])
    hole = np.repeat(np.arange(N), sizes)
    start = np.concatenate([tables.home(a)[0] for a in range(N)])
    back = np.concatenate([tables.home(a)[1] for a in range(N)])
    E = np.full((M, M), np.inf)
    limited = max_flips is not None and max_flips < N + 1           # N + 1 legs: a larger limit never binds
    L = int(max_flips) + 1 if limited else 1
    F = np.zeros((M, M), np.int8) if limited else None
    f0 = np.concatenate([tables.home_flips(a)[0] for a in range(N)]).astype(int) if limited else None
    f1 = np.concatenate([tables.home_flips(a)[1] for a in range(N)]).astype(int) if limited else None
    for a in range(N):
        for b in range(N):
            if a != b:
                E[off[a]:off[a + 1], off[b]:off[b + 1]] = tables.pair(a, b)
                if limited:
                    F[off[a]:off[a + 1], off[b]:off[b + 1]] = tables.flips(a, b)
    full = (1 << N) - 1
    D = np.full((full + 1, M, L), np.inf)
    P = np.full((full + 1, M, L, 2), -1, dtype=np.int32)           # the previous (candidate, changes)
    for a in range(N):
        s = slice(off[a], off[a + 1])
        if limited:
            for m in range(off[a], off[a + 1]):
                if f0[m] < L:
                    D[1 << a, m, f0[m]] = start[m]
        else:
            D[1 << a, s, 0] = start[s]
    members = [np.flatnonzero((S >> hole) & 1) for S in range(full + 1)]
    for S in range(1, full + 1):
        R = members[S]
        cur = D[S][R]                                                   # (|R|, L)
        if not np.isfinite(cur).any():
            continue
        for b in range(N):
            if (S >> b) & 1:
                continue
            C = np.arange(off[b], off[b + 1])
            Ec = E[np.ix_(R, C)]                                        # (|R|, K_b)
            if limited:
                Fc = F[np.ix_(R, C)]
                tot = np.full((len(R), len(C), L), np.inf)
                for d in (0, 1):
                    r, c = np.nonzero(Fc == d)
                    tot[r, c, d:] = cur[r, :L - d] + Ec[r, c, None]
            else:
                tot = cur[:, None, :] + Ec[:, :, None]
            arg = np.argmin(tot, axis=0)                               # (K_b, L)
            best = np.take_along_axis(tot, arg[None], axis=0)[0]
            T = S | (1 << b)
            better = best < D[T][C]
            if better.any():
                ci, li = np.nonzero(better)
                D[T, C[ci], li] = best[ci, li]
                prev_l = li - (Fc[arg[ci, li], ci] if limited else 0)
                P[T, C[ci], li, 0] = R[arg[ci, li]]
                P[T, C[ci], li, 1] = prev_l
    fin = np.full((M, L), np.inf)
    if limited:
        for d in (0, 1):
            m = f1 == d
            fin[m, d:] = D[full][m, :L - d] + back[m, None]
    else:
        fin = D[full] + back[:, None]
    if not np.isfinite(fin).any():
        return [], [], float("inf")
    m, l_ = np.unravel_index(int(np.argmin(fin)), fin.shape)
    total = float(fin[m, l_])
    if limited:
        l_ -= int(f1[m])
    path, S = [int(m)], full
    while S != (1 << hole[m]):
        pm, pl = P[S, m, l_]
        S &= ~(1 << int(hole[m]))
        m, l_ = int(pm), int(pl)
        path.append(m)
    path = path[::-1]
    return [int(hole[k]) for k in path], [int(k - off[hole[k]]) for k in path], total
