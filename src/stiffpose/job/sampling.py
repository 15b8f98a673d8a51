"""Via-points from a sampling planner: OMPL's RRT-Connect in joint space, for a joint move that the
retract-height strategy cannot free (:mod:`stiffpose.job.plan`).

The planner's own motion checks are only a first filter: the path it returns is shortened by OMPL's
simplifier and then every segment is checked by :func:`~stiffpose.job.motion.check_path` (samples
dense enough that no body point moves more than half the clearance between two, each proven clear), so
a returned path is collision-free under the same bound as every other motion of the job.

OMPL's random seed is process-wide and can only be set before its first sample: the first call in a
process seeds it with :data:`SEED`, so a fresh process plans the same job the same way.
"""

from __future__ import annotations

import numpy as np

from stiffpose.job.motion import check_path

#: OMPL's process-wide random seed (set once, before the first sample)
SEED = 20261213
#: planning time per blocked move [s]
TIME_S = 2.0


def _quiet_and_seeded(ou):
    """Quiet OMPL and seed its process-wide generator with :data:`SEED` unless it already is (OMPL's
    own state: it can be seeded only before its first sample)."""
    ou.setLogLevel(ou.LOG_ERROR)
    if ou.RNG.getSeed() != SEED:
        ou.RNG.setSeed(SEED)


def rrt_connect(scene, q0, q1, time_s: float = TIME_S, check_direct: bool = True) -> list[np.ndarray] | None:
    """Via postures ``[(n,), …]`` [rad] of a collision-free joint path ``q0 → via … → q1`` inside the
    joint limits, or None when RRT-Connect finds none in ``time_s`` or its path fails the check;
    ``check_direct=False`` when the caller already knows the straight move is blocked.

    >>> import stiffpose as sp
    >>> cell = sp.load_scenario(sp.robot.data_root() / "scenarios/cells/m10ia_drilling_cell.toml")
    >>> rrt_connect(cell, np.zeros(6), np.zeros(6))                 # nothing to plan
    []
    """
    q1 = np.asarray(q1, float)
    found = rrt_connect_any(scene, q0, q1[None], time_s, check_direct)
    return None if found is None else found[0]


def rrt_connect_any(scene, q0, goals, time_s: float = TIME_S,
                    check_direct: bool = True) -> tuple[list[np.ndarray], int] | None:
    """A collision-free joint path from ``q0`` to any of ``goals (G, n)`` [rad]: ``(via postures, index of
    the goal reached)``, or None (nothing found in ``time_s``, or the path fails the check); a free
    straight move to a goal is taken first unless ``check_direct`` is False."""
    from ompl import base as ob, geometric as og, util as ou
    q0, goals = np.asarray(q0, float), np.atleast_2d(np.asarray(goals, float))
    for g, q1 in enumerate(goals if check_direct else ()):
        if check_path(scene, np.stack([q0, q1])).ok:
            return [], g
    _quiet_and_seeded(ou)
    r = scene.robot
    n = r.n
    cs = scene.collision()
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for j in range(n):
        bounds.setLow(j, float(r.lower[j]))
        bounds.setHigh(j, float(r.upper[j]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: cs.feasible(np.array([s[j] for j in range(n)])))
    si.setStateValidityCheckingResolution(0.002)
    si.setup()
    start = space.allocState()
    for j in range(n):
        start[j] = float(q0[j])
    goal = ob.GoalStates(si)
    states = []
    for q1 in goals:
        st = space.allocState()
        for j in range(n):
            st[j] = float(q1[j])
        goal.addState(st)
        states.append(st)
    pdef = ob.ProblemDefinition(si)
    pdef.addStartState(start)
    pdef.setGoal(goal)
    planner = og.RRTConnect(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    found = None
    try:
        if planner.solve(float(time_s)) and pdef.hasExactSolution():
            path = pdef.getSolutionPath()
            og.PathSimplifier(si).simplifyMax(path)
            pts = np.array([[path.getState(i)[j] for j in range(n)] for i in range(path.getStateCount())])
            g = int(np.argmin(np.abs(goals - pts[-1]).max(axis=1)))
            pts[0], pts[-1] = q0, goals[g]
            if check_path(scene, pts).ok:
                found = (list(pts[1:-1]), g)
            del path
    finally:                                   # release every OMPL object here (nanobind reference checks)
        del planner, pdef, start, goal, states, si, space, bounds
    return found
