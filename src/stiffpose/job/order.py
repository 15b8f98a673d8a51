"""The hole order: a travelling-salesman cycle from home through every hole and back, solved with
OR-Tools' routing solver (guided local search, a fixed time budget), on a matrix of move times."""

from __future__ import annotations

import numpy as np

from stiffpose.errors import SolverError

#: OR-Tools works in integers: move times are rounded to this many seconds
TIME_QUANTUM = 1e-6


def budget(n: int) -> float:
    """Guided-local-search time [s] for ``n`` nodes: 0.1 s up to 12, then 2 ms more per node (0.25 s for
    100 holes, 2 s for 1000) — a stated budget, so the run time is predictable."""
    return 0.1 if n <= 12 else 0.05 + 0.002 * n


def tsp_order(cost, time_limit_s: float = 10.0) -> list[int]:
    """Visiting order of nodes ``1 … N`` of ``cost ((N + 1), (N + 1))`` [s] (node 0 is home), as a cycle
    home → … → home minimising the total; exact for small N (OR-Tools' search is exhaustive there in
    practice), a guided local search for :func:`budget` seconds otherwise (at most ``time_limit_s``).

    >>> c = np.array([[0, 1, 9, 1], [1, 0, 1, 9], [9, 1, 0, 1], [1, 9, 1, 0]], float)
    >>> tsp_order(c) in ([1, 2, 3], [3, 2, 1])
    True
    """
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2
    C = np.asarray(cost, float)
    n = C.shape[0]
    if n <= 2:
        return list(range(1, n))
    M = np.rint(np.where(np.isfinite(C), C, 1e6) / TIME_QUANTUM).astype(np.int64)
    mgr = pywrapcp.RoutingIndexManager(n, 1, 0)
    routing = pywrapcp.RoutingModel(mgr)
    cb = routing.RegisterTransitMatrix(M.tolist())                 # costs stay in C++: no Python callback
    routing.SetArcCostEvaluatorOfAllVehicles(cb)
    p = pywrapcp.DefaultRoutingSearchParameters()
    p.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    p.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    p.time_limit.FromMilliseconds(max(1, int(1000 * min(time_limit_s, budget(n)))))
    sol = routing.SolveWithParameters(p)
    if sol is None:
        raise SolverError("OR-Tools found no hole order")
    out, i = [], routing.Start(0)
    while not routing.IsEnd(i):
        node = mgr.IndexToNode(i)
        if node:
            out.append(node)
        i = sol.Value(routing.NextVar(i))
    return out
