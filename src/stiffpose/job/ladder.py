"""The ladder graph (as ROS-Industrial Descartes): one candidate posture per hole, in a fixed hole
order, along the shortest path — edge costs are the joint-move times between consecutive holes'
candidates, the path starts (and, for a cycle, ends) at the home posture."""

from __future__ import annotations

import numpy as np

from stiffpose.errors import InputError


def shortest_path(start, edges, end=None) -> tuple[list[int], float]:
    """The cheapest choice of one node per rung.

    ``start (K_0,)`` the cost of reaching each candidate of the first hole; ``edges[i] (K_i, K_{i+1})``
    the cost between consecutive holes' candidates; ``end (K_last,)`` the cost back home (optional).
    Returns ``(choice per hole, total cost)``; ties go to the lowest index.

    >>> shortest_path([1.0, 0.0], [np.array([[0.0, 5.0], [9.0, 9.0]])], end=[0.0, 0.0])
    ([0, 0], 1.0)
    """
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
