"""Worktable placement: where to put the table so a hole pattern is drilled stiffest (docs/method.md §9).

The table is a box standing on the floor whose pose (x, y, yaw) and top height z are chosen (z fixed
at size[2] unless a range or a list of heights is given); the part sits on a fixture that may tilt
about the table's x and y axes (tilt_x, tilt_y, pivot at the top-surface centre); an optional part box
moves with it as an obstacle. Holes are given in the part frame (the table-top frame when untilted:
origin at the top-surface centre, z up) and keep their axis and load set relative to the part.  A placement is feasible when every hole has a
feasible posture (:func:`stiffpose.plan_posture`, with the table added to the
cell's obstacles), the table overlaps neither the robot's base nor a fixed
obstacle, and the clearance to every moving body is kept (the posture
planner's constraint).  Its objective is the max (or mean) over holes of the
per-hole optimum.

Search (:mod:`stiffpose.planning.place`): deterministic global sampling (scipy.stats.qmc Sobol) over
the box of the variables (x, y, yaw, z, tilt_x, tilt_y; fixed ones have an empty range), then compass
(pattern) searches from the best distinct candidates (:mod:`stiffpose.planning.compass`) — the
objective is piecewise smooth with jumps where a hole's best posture stops being feasible, and the best
placement usually sits at such an edge, so no gradient is used, the steps are halved down to
1/4096 of each range and the fine searches poll a turned orthonormal basis every round (an edge that
runs obliquely to the axes is walked along, not stalled at); a heading over a full turn wraps around;
``hops`` rounds of samples around the best so far are searched from where the problem asks.  A trial only has to be decided against the search's incumbent:
:func:`placement_objective` stops once the holes' lower bounds show it is no better (``cutoff``).
Every batch of candidates is evaluated through a ``concurrent.futures.Executor``: none by default (this
process), a local process pool with ``workers=N``; a Dask ``Client.get_executor()`` or a Ray executor
works unchanged (the work items are plain picklable tuples).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from stiffpose.status import Status

from stiffpose.errors import InputError
from stiffpose.frames import rot_x, rot_y, rot_z, transform
from stiffpose.scenario import Geometry, Scenario
from stiffpose.analysis.objectives import on_axis_tool
from stiffpose.planning.hole import Hole
from stiffpose.planning.posture import plan_posture, pose_checks
from stiffpose.planning.candidates import gamma_order, hole_objectives
from stiffpose.planning.search import GAMMA_STEP, Search


#: the placement variables, in the order of a full pose vector
VARIABLES = ("x", "y", "yaw", "z", "tilt_x", "tilt_y")


@dataclass(frozen=True, eq=False)
class PlacementProblem:
    """A worktable placement question.

    scenario : the cell (robot, tool, fixed obstacles); size : (3,) table box [m] (size[2]: its height
    when z is not searched); holes : tuple of Hole in the part frame; x, y, yaw : (2,) search ranges
    [m, m, rad] of the table centre and heading; objective : "max" | "mean"; samples : global Sobol
    samples; refine_starts, refine_steps : compass search; map_steps : floor-map resolution per axis;
    source : the file.  z : (2,) range of the table-top height [m] (default: size[2] fixed); heights :
    the available table heights [m] (z then snaps to the nearest); tilt_x, tilt_y : (2,) ranges [rad]
    of the fixture's tilt about the table's x then y axis (default 0); part : (3,) size [m] of the part
    box standing on the fixture (an obstacle that moves with it), or None; naive : (6,) the setup to
    compare with (default :func:`naive_pose`'s rule); hops : rounds of samples around the best so far
    with fine searches from them (:func:`~stiffpose.planning.place.hops`; default 0: none).
    """

    scenario: Scenario
    size: np.ndarray
    holes: tuple
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    objective: str = "max"
    samples: int = 64
    refine_starts: int = 3
    refine_steps: int = 4
    map_steps: int = 9
    posture_objective: str = "norm"
    source: str = ""
    name: str = ""
    z: np.ndarray | None = None
    heights: tuple | None = None
    tilt_x: np.ndarray | None = None
    tilt_y: np.ndarray | None = None
    part: np.ndarray | None = None
    naive: np.ndarray | None = None
    hops: int = 0

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)`` (6,) of the variables :data:`VARIABLES` (equal where a variable is fixed)."""
        h = float(self.size[2])
        rng = [self.x, self.y, self.yaw, self.z if self.z is not None else (h, h),
               self.tilt_x if self.tilt_x is not None else (0.0, 0.0),
               self.tilt_y if self.tilt_y is not None else (0.0, 0.0)]
        return np.array([float(r[0]) for r in rng]), np.array([float(r[1]) for r in rng])

    def full(self, pose) -> np.ndarray:
        """A (3,) (x, y, yaw) or (6,) pose as the full (6,) vector; z snapped to ``heights``.  A (3,)
        pose takes the table's own height size[2] and no tilt, clipped into their ranges."""
        v = np.asarray(pose, float).ravel()
        if v.shape == (3,):                          # (x, y, yaw): the table's own height, flat (clipped into range)
            lo, hi = self.bounds()
            v = np.concatenate([v, np.clip([float(self.size[2]), 0.0, 0.0], lo[3:], hi[3:])])
        if v.shape != (6,):
            raise InputError(f"pose: expected (x, y, yaw) or (x, y, yaw, z, tilt_x, tilt_y), got {v.tolist()}")
        if self.heights:
            hs = np.asarray(self.heights, float)
            v = v.copy()
            v[3] = hs[int(np.argmin(np.abs(hs - v[3])))]
        return v

    def table_pose(self, pose) -> np.ndarray:
        """World transform of the table-top frame (untilted)."""
        x, y, yaw, z, _, _ = self.full(pose)
        return transform(rot_z(yaw), [x, y, z])

    def part_pose(self, pose) -> np.ndarray:
        """World transform of the part frame: the table top turned by the fixture's tilt."""
        v = self.full(pose)
        return self.table_pose(v) @ transform(rot_x(v[4]) @ rot_y(v[5]))

    def table_geometry(self, pose, shrink: float = 0.0) -> Geometry:
        """The table as a box obstacle (standing on the floor, its top at z)."""
        x, y, yaw, z, _, _ = self.full(pose)
        T = transform(rot_z(yaw), [x, y, z / 2])
        size = np.array([self.size[0], self.size[1], z])
        return Geometry("worktable", T, size=np.maximum(size - 2 * shrink, 1e-6))

    def part_geometry(self, pose) -> list[Geometry]:
        """The part box on its fixture (an obstacle that moves and tilts with it), or none."""
        if self.part is None:
            return []
        T = self.part_pose(pose) @ transform(p=[0.0, 0.0, float(self.part[2]) / 2])
        return [Geometry("part", T, size=np.asarray(self.part, float))]

    def obstacles(self, pose) -> list[Geometry]:
        """The table and, if given, the part box on its fixture."""
        return [self.table_geometry(pose)] + self.part_geometry(pose)

    def world_holes(self, pose) -> list[Hole]:
        """The holes in world coordinates (points, axes and load sets turned with the part)."""
        T = self.part_pose(pose)
        R = T[:3, :3]
        out = []
        for h in self.holes:
            kw = {"point": R @ h.point + T[:3, 3], "axis": None if h.axis is None else R @ h.axis}
            if h.loads is not None:
                kw["loads"] = np.hstack([h.loads[:, :3] @ R.T, h.loads[:, 3:] @ R.T])
            if h.ellipsoid is not None:
                kw["ellipsoid"] = R @ h.ellipsoid
            out.append(replace(h, **kw))
        return out


@dataclass(frozen=True, eq=False)
class PlacementResult:
    """The chosen table pose.

    status : Status (OPTIMAL | INFEASIBLE); reason; pose : (3,) (x [m], y [m], yaw [rad]);
    objective [m]; holes : one PostureResult per hole, in order; map : dict with
    ``x`` (nx,), ``y`` (ny,), ``objective`` (nx, ny) [m] (NaN infeasible) at the best
    yaw (and height and tilt); naive : {"pose", "objective"} of the table centred in front of
    the robot; evaluations : number of placements visited (one visited twice counts twice, it is
    evaluated once); history : (k, 7) every visited
    variable vector and its objective; variables : (6,) the full answer (x, y, yaw, z, tilt_x, tilt_y).
    """

    status: Status
    reason: str
    pose: np.ndarray | None
    objective: float | None
    holes: tuple
    map: dict
    naive: dict
    evaluations: int
    history: np.ndarray = field(default_factory=lambda: np.zeros((0, 7)))
    variables: np.ndarray | None = None

    def to_dict(self) -> dict:
        v = self.variables
        pose = None if self.pose is None else {
            "x_m": self.pose[0], "y_m": self.pose[1], "yaw_deg": float(np.rad2deg(self.pose[2]))}
        if pose is not None and v is not None:
            pose.update({"z_m": v[3], "tilt_x_deg": float(np.rad2deg(v[4])), "tilt_y_deg": float(np.rad2deg(v[5]))})
        return {"status": self.status.value, "reason": self.reason, "pose": pose,
                "objective_m": self.objective, "holes": [h.to_dict() for h in self.holes],
                "naive": self.naive, "evaluations": self.evaluations,
                "map": {"x_m": self.map.get("x"), "y_m": self.map.get("y"),
                        "yaw_deg": None if self.map.get("yaw") is None else float(np.rad2deg(self.map["yaw"])),
                        "objective_m": self.map.get("objective")}}


# --------------------------------------------------------------------------- problem files
def _overlap_reason(problem: PlacementProblem, pose) -> str:
    """'' if the table (and the part) stand clear of the robot's base and the fixed obstacles, else why.

    Only bodies that never move are tested here; link_1 … link_6 and the tool
    are held to the clearance against the table by every hole's posture check
    (the same rule as for every other obstacle).
    """
    cs = problem.scenario.collision()
    for g in [problem.table_geometry(pose, shrink=1e-3)] + problem.part_geometry(pose):
        hit = cs.fixed_overlap(g)
        if hit is not None:
            what = "the table" if g.name == "worktable" else f"the {g.name}"
            return f"{what} overlaps the robot base" if hit == "base_link" else f"{what} overlaps {hit!r}"
    return ""


def evaluate_placement(problem: PlacementProblem, pose, baselines: bool = False, diagnose: bool = True):
    """Objective of one table pose: ``(objective or inf, [PostureResult], reason)``.

    Stops at the first infeasible hole (the placement is then infeasible); ``diagnose=False`` (the
    search's candidates) skips the per-stage diagnosis of why (the costly part of an infeasible hole)
    and the postures' clearance reports (each is still decided exactly; the chosen placement is
    evaluated again in full).
    """
    why = _overlap_reason(problem, pose)
    if why:
        return np.inf, [], why
    scene = problem.scenario.with_obstacles(problem.obstacles(pose))
    res = []
    for h in problem.world_holes(pose):
        r = plan_posture(scene, h, objective=problem.posture_objective, refine=False, baselines=baselines,
                         diagnose=diagnose, report=diagnose)
        res.append(r)
        if not r.status.answered:
            return np.inf, res, f"hole {h.name!r}: {r.reason}"
    vals = np.array([r.objective for r in res])
    return float(vals.max() if problem.objective == "max" else vals.mean()), res, ""


#: a cut-off bound is compared with this relative slack (the sampled objective and the one of the found
#: posture agree to round-off; the slack keeps every accept / reject decision exact)
CUT_SLACK = 1e-8


def placement_objective(problem: PlacementProblem, pose, cutoff: float = np.inf) -> tuple[float, str]:
    """The search's view of one table pose: ``(objective [m] or inf, reason)``, the same decision and
    value as :func:`evaluate_placement` with ``diagnose=False`` — every hole's posture decided exactly
    (limits, margins, exact meshes) — by the posture search's own stages (:mod:`stiffpose.planning.candidates`),
    faster: with the TCP on J6's axis all holes are sampled and screened in one pass
    (:meth:`~stiffpose.planning.search.Search.fixed_axis`), ``first_free`` checks the sampled γ = 0
    posture first, the answers go through the verify stage's pose checks
    (:func:`~stiffpose.planning.posture.pose_checks`; the collision was decided exactly by
    ``first_free``), and no per-hole result is assembled.

    ``cutoff`` [m]: the search needs only to know whether the placement beats it.  Each hole's best
    sampled objective bounds its optimum from below; once the bounds (and the holes decided so far)
    show the objective is at least ``cutoff``, the rest is not checked and the answer is that bound,
    with the reason ``"at least the cutoff"`` — the decision "better than ``cutoff`` or not" is exact.

    >>> import stiffpose as sp
    >>> p = sp.load_problem(sp.data_root() / "problems/worktable_placement.toml").spec
    >>> obj, why = placement_objective(p, [0.8, 0.0, 0.0])
    >>> round(obj * 1e6, 2), why
    (54.73, '')
    >>> placement_objective(p, [0.3, 0.0, 0.0])
    (inf, 'the table overlaps the robot base')
    >>> obj, why = placement_objective(p, [0.8, 0.0, 0.0], cutoff=50e-6)
    >>> obj >= 50e-6, why
    (True, 'at least the cutoff')
    """
    pose = problem.full(pose)
    holes = problem.world_holes(pose)
    robot = problem.scenario.robot
    if not on_axis_tool(robot) or any(h.axis is None for h in holes):
        obj, _, why = evaluate_placement(problem, pose, diagnose=False)
        return obj, why
    why = _overlap_reason(problem, pose)
    if why:
        return np.inf, why
    scene = problem.scenario.with_obstacles(problem.obstacles(pose))
    fine, first = gamma_order(GAMMA_STEP), np.zeros(1, int)
    searches = Search.fixed_axis(scene, holes, problem.posture_objective)
    n, is_max = len(holes), problem.objective == "max"
    bound = np.array([sr.cands.bound(first) for sr in searches])          # per hole, from below
    cut = cutoff * (1 + CUT_SLACK)
    if np.isfinite(cut) and not np.all(np.isfinite(bound)):
        return np.inf, f"hole {holes[int(np.argmin(np.isfinite(bound)))].name!r}: no feasible posture (not diagnosed)"
    qs = [None] * n
    # with a cutoff the hole most likely to decide comes first; without, the holes in order (the first
    # infeasible one is named, as evaluate_placement names it)
    for k in (np.argsort(-bound, kind="stable") if np.isfinite(cut) else range(n)):
        total = bound.max() if is_max else bound.mean()
        if np.isfinite(cut) and total >= cut:
            return float(total), "at least the cutoff"
        # what this hole must reach for the placement to be cut off: the cutoff itself (max), or what
        # the others' bounds leave of n·cutoff (mean; every bound is finite once a cutoff is given)
        limit = cut if is_max or not np.isfinite(cut) else cut * n - (bound.sum() - bound[k])
        hit = searches[k].first_free(first, fine, limit)
        if hit is None:
            if np.isfinite(limit) and np.any(searches[k].obj[first][:, 0, :] >= limit):
                bound[k] = limit                               # its optimum is at least the limit
                return float(max(bound.max() if is_max else bound.mean(), cutoff)), "at least the cutoff"
            return np.inf, f"hole {holes[k].name!r}: no feasible posture (not diagnosed)"
        bound[k] = hit[0]
        qs[k] = hit[3]
    total = bound.max() if is_max else bound.mean()
    if np.isfinite(cut) and total >= cut:
        return float(total), "at least the cutoff"
    Q = np.array(qs)
    T, ok = pose_checks(scene, Q, np.stack([h.point for h in holes]), np.stack([h.axis for h in holes]), 1.0)
    if not ok.all():                                       # pragma: no cover - the full path decides
        obj, _, why = evaluate_placement(problem, pose, diagnose=False)
        return obj, why
    vals = hole_objectives(robot, Q, T[:, :3, 2], np.arange(len(holes)), holes, problem.posture_objective)
    return float(vals.max() if problem.objective == "max" else vals.mean()), ""

