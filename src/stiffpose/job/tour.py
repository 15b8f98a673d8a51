"""A tour's local search, in integers and numpy: nearest neighbour, then 2-opt and Or-opt moves until
none improves (or a stated number of moves), each
move joining a node to one of its :data:`NEIGHBOURS` nearest — the polish after OR-Tools' search and the answer when
OR-Tools gives none (:mod:`stiffpose.job.order`).  Costs may be asymmetric: a 2-opt move pays for the
segment it reverses.  Deterministic: moves in order of their gain, ties by place."""

from __future__ import annotations

import numpy as np


def nearest_neighbour(M) -> np.ndarray:
    """A cycle ``(n,)`` of nodes from 0, always to the cheapest unvisited node next (ties: lowest index).

    >>> nearest_neighbour(np.array([[0, 5, 1], [5, 0, 2], [1, 2, 0]])).tolist()
    [0, 2, 1]
    """
    M = np.asarray(M)
    n = len(M)
    tour, free = [0], np.ones(n, bool)
    free[0] = False
    for _ in range(n - 1):
        row = np.where(free, M[tour[-1]], np.iinfo(np.int64).max)
        k = int(np.argmin(row))
        tour.append(k)
        free[k] = False
    return np.array(tour)


def length(M, tour) -> int:
    """Cost of the closed cycle ``tour`` (back to its first node)."""
    t = np.asarray(tour)
    return int(np.asarray(M)[t, np.roll(t, -1)].sum())


#: candidate moves join a node to one of its this many nearest nodes (every node when n ≤ K + 1)
NEIGHBOURS = 12


def neighbours(M, k: int = NEIGHBOURS) -> np.ndarray:
    """``(n, min(k, n − 1))`` for each node its nearest other nodes by ``M[u, v] + M[v, u]`` (ties: index)."""
    M = np.asarray(M, np.int64)
    n = len(M)
    W = M + M.T
    np.fill_diagonal(W, np.iinfo(np.int64).max)
    k = min(k, n - 1)
    return np.argsort(W, axis=1, kind="stable")[:, :k]


def _two_opt_moves(M, t, nb):
    """The improving 2-opt moves on cycle ``t`` that make an edge to a near node, best first, as
    ``[(delta, x, y)]``: edges (x, x+1) and (y, y+1) replaced by (x, y) and (x+1, y+1), t[x+1 … y]
    reversed."""
    n = len(t)
    pos = np.empty(n, int)
    pos[t] = np.arange(n)
    a, b = t, np.roll(t, -1)
    F, R = M[a, b], M[b, a]
    S = np.concatenate([[0], np.cumsum(R - F)])                    # S[k] = Σ_{m<k} (R_m − F_m)
    i = np.repeat(np.arange(n), nb.shape[1])
    j = pos[nb[t].ravel()]
    x, y = np.minimum(i, j), np.maximum(i, j)
    x, y = np.concatenate([x, x - 1]), np.concatenate([y, y - 1])  # the near edge first or second
    ok = (x >= 0) & (y >= x + 2)
    x, y = x[ok], y[ok]
    D = M[a[x], a[y]] + M[b[x], b[y]] - F[x] - F[y] + S[y] - S[x + 1]
    good = np.flatnonzero(D < 0)
    good = good[np.lexsort((y[good], x[good], D[good]))]           # best first, ties by place
    return [(int(D[k]), int(x[k]), int(y[k])) for k in good]


def _best_or_opt(M, t, nb, max_len=3):
    """``(delta, i, L, j, reverse)`` of the best Or-opt move among those next to a near node: the
    segment t[i … i+L−1] (never node 0's place) taken out and put between t[j] and t[j+1] (or its
    reverse); every segment of 1 … ``max_len`` nodes, each put after or before a near node of either
    end, a move touching the segment left out; ``delta`` 0 when none improves.  Compiled
    (:func:`stiffpose.job.kernels.or_opt`: the first least delta in the numpy search's order)."""
    from stiffpose.job.kernels import or_opt
    t = np.ascontiguousarray(t, np.int64)
    pos = np.empty(len(t), np.int64)
    pos[t] = np.arange(len(t))
    d, i, L, j, rev = or_opt(np.ascontiguousarray(M, np.int64), t, pos, np.ascontiguousarray(nb, np.int64),
                             int(max_len))
    return int(d), int(i), int(L), int(j), bool(rev)


def improve(M, tour, max_moves: int) -> tuple[np.ndarray, int]:
    """2-opt and Or-opt on the cycle ``tour`` over the integer matrix ``M`` until no move improves or
    ``max_moves`` were made: ``(tour, moves made)``.  Each pass makes the improving 2-opt moves that
    do not overlap, best first; when there is none, the best Or-opt move.  Node 0 stays first.

    >>> M = np.array([[0, 1, 9, 1], [1, 0, 1, 9], [9, 1, 0, 1], [1, 9, 1, 0]])
    >>> t, _ = improve(M, np.array([0, 2, 1, 3]), 10)
    >>> length(M, t)
    4
    """
    M = np.asarray(M, np.int64)
    t = np.asarray(tour).copy()
    n = len(t)
    nb = neighbours(M) if n > 3 else None
    moves = 0
    while n > 3 and moves < max_moves:
        taken = []                          # disjoint 2-opt moves of this pass (their deltas add up)
        for _, x, y in _two_opt_moves(M, t, nb):
            if moves + len(taken) >= max_moves:
                break
            if all(y < x0 or x > y0 for x0, y0 in taken):
                taken.append((x, y))
        for x, y in taken:
            t[x + 1:y + 1] = t[x + 1:y + 1][::-1].copy()
        moves += len(taken)
        if taken:
            continue
        d3, s, L, j3, rev = _best_or_opt(M, t, nb)
        if d3 >= 0:
            break
        seg = t[s:s + L][::-1] if rev else t[s:s + L]
        rest = np.concatenate([t[:s], t[s + L:]])
        k = int(np.flatnonzero(rest == t[j3])[0])                  # put it after node t[j3]
        t = np.concatenate([rest[:k + 1], seg, rest[k + 1:]])
        moves += 1
    return t, moves
