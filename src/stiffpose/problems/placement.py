"""``kind = "placement"``: place the worktable so the whole hole pattern is drilled stiffest.

Keys: ``scenario``, ``[worktable] size``, ``[part] size`` (optional: a box on the fixture, an obstacle
that moves with it), ``[defaults]``, ``[[holes]]`` (in the part frame: the table-top frame when untilted),
``[search]`` (x, y, yaw ranges; optional z range or heights list, tilt_x, tilt_y ranges, angle_unit for
yaw and tilts; objective, samples, refine_starts, refine_steps, hops, map_steps, posture_objective).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from stiffpose.errors import InputError
from stiffpose.io import schema
from stiffpose.planning.hole import MAX_REACH
from stiffpose.planning.holes import check_distinct, check_load_sets, hole_from_table
from stiffpose.planning.place import place_worktable
from stiffpose.planning.placement import PlacementProblem, PlacementResult
from stiffpose.problems.base import Problem, Result
from stiffpose.problems.common import hole_defaults, kv_table, scenario_of
from stiffpose.problems.posture import OBJECTIVES, posture_table
from stiffpose.progress import Progress

KIND = "placement"
KEYS = ("scenario", "worktable", "part", "defaults", "holes", "search")
SEARCH_KEYS = ("x", "y", "yaw", "objective", "samples", "refine_starts", "refine_steps", "hops", "map_steps",
               "posture_objective", "z", "heights", "tilt_x", "tilt_y", "angle_unit", "naive")
#: bounds on the work one file may ask for (each sample plans every hole)
MAX_SAMPLES = 100_000
MAX_STEPS = 200


@dataclass(frozen=True, eq=False)
class PlacementOutcome(Result):
    """The placement and its problem (``placement``: the :class:`PlacementResult`)."""

    placement: PlacementResult = None
    spec: PlacementProblem = None

    @property
    def payload(self):
        """This kind's typed answer (the same object as ``.placement``):
        the :class:`~stiffpose.planning.placement.PlacementResult`."""
        return self.placement

    def to_dict(self) -> dict:
        return {"kind": KIND, **self.placement.to_dict(), "notes": list(self.notes)}

    def tables(self) -> list:
        r, p = self.placement, self.spec
        if not r.status.answered:
            return []
        x, y, yaw = r.pose
        nv = r.naive.get("objective_m")
        lo, hi = p.bounds()
        extra = []
        if hi[3] > lo[3]:
            extra.append(("table height [m]", f"{r.variables[3]:.3f}"))
        if np.any(hi[4:] > lo[4:]):
            extra.append(("fixture tilt about x, y [deg]", f"{np.rad2deg(r.variables[4]):.1f}, "
                                                           f"{np.rad2deg(r.variables[5]):.1f}"))
        rows = [("table centre x, y [m]", f"{x:.3f}, {y:.3f}"), ("table yaw [deg]", f"{np.rad2deg(yaw):.1f}"),
                *extra,
                (f"{p.objective} predicted deflection [µm]", f"{r.objective * 1e6:.2f}"),
                ("naive placement [µm]", f"{nv * 1e6:.2f}" if nv else
                 f"infeasible — {r.naive.get('reason') or 'no feasible posture for every hole'}"),
                ("gain over naive", "–" if not nv else f"{100 * (1 - r.objective / nv):.1f} %"),
                ("placements evaluated", str(r.evaluations))]
        return [kv_table(f"{p.name}: worktable placement", rows, justify="left"),
                posture_table(list(r.holes), f"{p.name}: hole postures at the chosen placement")]

    def figures(self, out_dir: Path) -> list[Path]:
        if not self.placement.status.answered:
            return []
        from stiffpose.output.plots import plot_placement
        return [plot_placement(self.spec, self.placement, Path(out_dir) / "floor.png",
                               title=f"{self.spec.name}: worktable placement")]


@dataclass(frozen=True, eq=False, kw_only=True)
class PlacementJob(Problem):
    """A placement problem file (``spec``: the :class:`PlacementProblem` the planner takes)."""

    spec: PlacementProblem
    KIND = KIND

    OPTIONS = ("executor", "workers", "seed")

    def solve(self, *, progress: Progress = None, workers: int | None = None, **options) -> PlacementOutcome:
        self.check_options(options)
        r = place_worktable(self.spec, progress=progress, workers=workers, **options)
        return PlacementOutcome(r.status, r.reason, placement=r, spec=self.spec)


def load(doc: dict, path) -> PlacementJob:
    where = str(path)
    schema.fields(doc, where, ("scenario", "worktable", "holes", "search"), Problem.COMMON_KEYS + KEYS)
    scene = scenario_of(doc, path)
    wt = schema.fields(schema.table(doc, "worktable", where, required=True), f"{where}: worktable", ("size",))
    size = schema.numbers(wt, "size", f"{where}: worktable", 3)
    if np.any(size <= 0) or np.any(size > MAX_REACH):
        raise InputError(f"{where}: worktable.size: expected 3 positive sizes of at most {MAX_REACH:g} m, "
                         f"got {size.tolist()}")
    defaults = hole_defaults(doc, where)
    tbl = schema.tables(doc, "holes", where)
    if not tbl:
        raise InputError(f"{where}: holes: expected a non-empty array of tables [[holes]]")
    holes = tuple(hole_from_table(t, f"{where}: holes[{i}]", defaults, name=f"hole {i + 1}")
                  for i, t in enumerate(tbl))
    check_distinct(holes, where)
    sw = f"{where}: search"
    s = schema.fields(schema.table(doc, "search", where, required=True), sw, ("x", "y", "yaw"), SEARCH_KEYS[3:])
    check_load_sets(holes, schema.string(s, "posture_objective", sw, "norm", OBJECTIVES), where,
                    "[search] posture_objective")
    au = schema.unit(s, "angle_unit", sw, "angle", "rad")
    rng = {}
    for k in ("x", "y", "yaw", "z", "tilt_x", "tilt_y"):
        if k not in s:
            rng[k] = None
            continue
        v = schema.numbers(s, k, sw, 2)
        v = schema.angles(v, f"{sw}.{k}", au) if k in ("yaw", "tilt_x", "tilt_y") else v
        if not v[0] <= v[1]:
            raise InputError(f"{sw}.{k}: expected [low, high] with low ≤ high, got {v.tolist()}")
        if k in ("x", "y") and np.abs(v).max() > MAX_REACH:
            raise InputError(f"{sw}.{k}: expected a range within {MAX_REACH:g} m of the origin, got {v.tolist()}")
        rng[k] = v
    for k in ("tilt_x", "tilt_y"):
        if rng[k] is not None and np.abs(rng[k]).max() > np.pi / 2:
            raise InputError(f"{sw}.{k}: a fixture tilts by less than 90°, got {np.rad2deg(rng[k]).tolist()} deg")
    heights = None
    if "heights" in s:
        if "z" in s:
            raise InputError(f"{sw}: give z = [low, high] or heights = [...], not both")
        hs = schema.numbers(s, "heights", sw)
        if not len(hs) or np.any(hs <= 0) or np.any(hs > MAX_REACH):
            raise InputError(f"{sw}.heights: expected table heights within {MAX_REACH:g} m (> 0), got {hs.tolist()}")
        heights, rng["z"] = tuple(float(h) for h in hs), np.array([hs.min(), hs.max()])
    if rng["z"] is not None and (rng["z"][0] <= 0 or rng["z"][1] > MAX_REACH):
        raise InputError(f"{sw}.z: expected table heights within {MAX_REACH:g} m (> 0), got {rng['z'].tolist()}")
    naive = None
    if "naive" in s:
        naive = schema.numbers(s, "naive", sw, 6)
        schema.angles(naive[[2, 4, 5]], f"{sw}.naive (yaw, tilt_x, tilt_y)", au)
        naive = naive * np.array([1, 1, au, 1, au, au])
        if np.abs(naive[[0, 1, 3]]).max() > MAX_REACH:
            raise InputError(f"{sw}.naive: expected x, y and z within {MAX_REACH:g} m, got {naive[[0, 1, 3]].tolist()}")
    part = None
    if "part" in doc:
        pw = f"{where}: part"
        part = schema.numbers(schema.fields(schema.table(doc, "part", where), pw, ("size",)), "size", pw, 3)
        if np.any(part <= 0) or np.any(part > MAX_REACH):
            raise InputError(f"{pw}.size: expected 3 positive sizes of at most {MAX_REACH:g} m, got {part.tolist()}")
    ints = {k: schema.integer(s, k, sw, dv, lo=lo, hi=hi) for k, dv, lo, hi in (
        ("samples", 64, 4, MAX_SAMPLES), ("refine_starts", 3, 0, 100), ("refine_steps", 4, 0, MAX_STEPS),
        ("hops", 0, 0, MAX_STEPS), ("map_steps", 9, 0, MAX_STEPS))}
    spec = PlacementProblem(scene, size, holes, rng["x"], rng["y"], rng["yaw"],
                            schema.string(s, "objective", sw, "max", ("max", "mean")), ints["samples"],
                            ints["refine_starts"], ints["refine_steps"], ints["map_steps"],
                            schema.string(s, "posture_objective", sw, "norm", OBJECTIVES), where, Path(where).stem,
                            rng["z"], heights, rng["tilt_x"], rng["tilt_y"], part, naive, ints["hops"])
    return PlacementJob(source=path, name=path.stem, spec=spec)
