"""The ladder graph (as ROS-Industrial Descartes): one candidate posture per hole, in a fixed hole
order, along the shortest path — edge costs are the joint-move times between consecutive holes'
candidates (plus the flip cost of a configuration change, :mod:`~stiffpose.job.sequence`), the path
starts (and, for a cycle, ends) at the home posture; with a limit on configuration changes the path is
the cheapest of those that keep it (the rungs' nodes carry the changes made so far)."""

from __future__ import annotations

import numpy as np

from stiffpose.errors import InputError


def shortest_path(start, edges, end=None, flips=None, max_flips: int | None = None) -> tuple[list[int], float]:
    """The cheapest choice of one node per rung.

    ``start (K_0,)`` the cost of reaching each candidate of the first hole; ``edges[i] (K_i, K_{i+1})``
    the cost between consecutive holes' candidates; ``end (K_last,)`` the cost back home (optional).
    ``flips``: ``(start, edges, end)`` of the same shapes, 1 where that leg changes configuration, and
    ``max_flips`` the most changes the path may make (None: no limit, ``flips`` unused).
    Returns ``(choice per hole, total cost)``; ties go to the lowest index; ``([], inf)`` when no path
    keeps the limit.

    >>> shortest_path([1.0, 0.0], [np.array([[0.0, 5.0], [9.0, 9.0]])], end=[0.0, 0.0])
    ([0, 0], 1.0)
    >>> f = ([0, 1], [np.array([[0, 1], [1, 0]])], [0, 1])      # node 1 of each rung is the other branch
    >>> shortest_path([1.0, 0.0], [np.array([[5.0, 5.0], [5.0, 0.0]])], [0.0, 0.0], f, max_flips=1)
    ([0, 0], 6.0)
    """
    if max_flips is not None:
        return _limited(start, edges, end, flips, int(max_flips))
    cost = np.asarray(start, float)
    back = []
    for E in edges:
        E = np.asarray(E, float)
        if E.shape[0] != cost.shape[0]:
            raise InputError(f"ladder: an edge matrix of shape {E.shape} after a rung of {cost.shape[0]} nodes")
        tot = cost[:, None] + E
        arg = np.argmin(tot, axis=0)
        back.append(arg)
        cost = tot[arg, np.arange(tot.shape[1])]
    if end is not None:
        cost = cost + np.asarray(end, float)
    if not np.isfinite(cost).any():
        return [], float("inf")
    k = int(np.argmin(cost))
    total = float(cost[k])
    path = [k]
    for arg in reversed(back):
        k = int(arg[k])
        path.append(k)
    return path[::-1], total


def _limited(start, edges, end, flips, L: int):
    """:func:`shortest_path` with at most ``L`` configuration changes: node costs ``(K, L + 1)`` by the
    changes made so far."""
    if flips is None or L < 0:
        raise InputError("ladder: a flip limit needs the legs' flips and max_flips ≥ 0")
    f0, fe, f1 = flips
    s = np.asarray(start, float)
    cost = np.full((len(s), L + 1), np.inf)
    f0 = np.asarray(f0, int)
    ok = f0 <= L
    cost[np.flatnonzero(ok), f0[ok]] = s[ok]
    back = []
    for E, F in zip(edges, fe):
        E, F = np.asarray(E, float), np.asarray(F, int)
        if E.shape[0] != cost.shape[0] or F.shape != E.shape:
            raise InputError(f"ladder: an edge matrix of shape {E.shape} after a rung of {cost.shape[0]} nodes")
        # tot[i, j, l]: reach node j with l changes from node i (which had l − F[i, j])
        shifted = np.full((E.shape[0], E.shape[1], L + 1), np.inf)
        for d in (0, 1):
            m = F == d
            if d == 0:
                shifted[m] = cost[np.nonzero(m)[0]]
            else:
                shifted[m, 1:] = cost[np.nonzero(m)[0], :-1]
        tot = shifted + E[:, :, None]
        arg = np.argmin(tot, axis=0)                                       # (K_j, L + 1)
        back.append(arg)
        cost = np.take_along_axis(tot, arg[None], axis=0)[0]
    cost_end = cost
    if end is not None:                           # the way home may change configuration too
        e, fe1 = np.asarray(end, float), np.asarray(f1, int)
        cost_end = np.full_like(cost, np.inf)
        for d in (0, 1):
            m = fe1 == d
            cost_end[m, d:] = cost[m, :L + 1 - d] + e[m, None]
    if not np.isfinite(cost_end).any():
        return [], float("inf")
    k, l_ = np.unravel_index(int(np.argmin(cost_end)), cost_end.shape)
    total = float(cost_end[k, l_])
    if end is not None:
        l_ -= int(np.asarray(f1, int)[k])                      # the changes made before the way home
    path = [int(k)]
    for arg, F in zip(reversed(back), reversed(list(fe))):
        i = int(arg[k, l_])
        l_ -= int(np.asarray(F, int)[i, k])
        k = i
        path.append(k)
    return path[::-1], total


def order_ladder(order, tables, max_flips=None):
    """:func:`shortest_path` over the holes of ``order`` with the costs of ``tables`` (a
    :class:`~stiffpose.job.tables.MoveTables`): home → each hole's candidates → home, at most
    ``max_flips`` configuration changes when given."""
    start, end = tables.home(order[0])[0], tables.home(order[-1])[1]
    edges = [tables.pair(a, b) for a, b in zip(order[:-1], order[1:])]
    flips = None
    if max_flips is not None:
        flips = (tables.home_flips(order[0])[0], [tables.flips(a, b) for a, b in zip(order[:-1], order[1:])],
                 tables.home_flips(order[-1])[1])
    return shortest_path(start, edges, end=end, flips=flips, max_flips=max_flips)


def legs(tables, order, choice) -> tuple[np.ndarray, int]:
    """The joint-move times ``(N + 1,)`` [s] home → first, …, last → home of ``order`` with ``choice``
    (candidate per hole, by hole index) under ``tables`` (a :class:`~stiffpose.job.tables.MoveTables`),
    and its configuration changes (home included)."""
    k = [choice[h] for h in order]
    mt = np.array([tables.home_times(order[0])[0][k[0]]]
                  + [tables.times(a, b)[i, j] for a, b, i, j in zip(order[:-1], order[1:], k[:-1], k[1:])]
                  + [tables.home_times(order[-1])[1][k[-1]]])
    fl = (int(tables.home_flips(order[0])[0][k[0]]) + int(tables.home_flips(order[-1])[1][k[-1]])
          + sum(int(tables.flips(a, b)[i, j]) for a, b, i, j in zip(order[:-1], order[1:], k[:-1], k[1:])))
    return mt, fl
