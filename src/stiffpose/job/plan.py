"""The whole job: per hole the posture candidates within its deflection bound, their standoff and feed
paths, the order and choice (:mod:`~stiffpose.job.sequence`) for the least cycle plus flip cost, every
transition checked along its path with via-points where needed (:mod:`~stiffpose.job.transitions`), the
process motions, cycle time and compensation (:mod:`~stiffpose.job.assemble`); the holes that cannot be
drilled are listed with the reason; the same job with every hole at its own optimum, and the baselines,
are planned the same way (:mod:`~stiffpose.job.baselines`).

Motions per hole (typed :class:`~stiffpose.job.program.Move` objects): joint move to the standoff
posture (``standoff`` m before the hole along its axis), linear approach to the surface at
``approach_speed``, feed to ``depth`` at ``feed_speed``, linear retract to the surface and depart to the
standoff at ``retract_speed``; every move ends FINE and is timed with its jerk-limited rest-to-rest
profile (:mod:`~stiffpose.job.timing`).  Linear moves stay in one branch; the feed and the retract,
where the tool is in the part, must only not touch (clearance 0); every other motion keeps the cell's
clearance at its samples and half of it between them — the joint moves with the drill bit as a body
(:meth:`~stiffpose.scenario.Scenario.moving`), the linear moves with the drill in its bore and its
corridor in front of the hole checked once.  The process I/O (spindle, clamp, coolant, the spindle's
run-up and the dwell at the bottom) comes from ``Process.io``; its waits count in the cycle.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from types import MappingProxyType

import numpy as np

from stiffpose.errors import InfeasibleError, InputError
from stiffpose.job.assemble import ProcessBlocked, build, standoffs
from stiffpose.job.baselines import alternative, baselines, drill_corridor, home_branch
from stiffpose.job.program import ProcessIO
from stiffpose.job.sequence import JOB_GAMMA_STEP, job_candidates
from stiffpose.job.tables import move_tables
from stiffpose.job.timing import MotionLimits
from stiffpose.job.transitions import HoleInfeasible, Routes, choose
from stiffpose.planning.posture import plan_posture
from stiffpose.progress import reporter

#: the accepted range of each process quantity (they bound the work a job file can ask for: the linear
#: paths have a 2 mm step, the candidates one IK per γ step)
BOUNDS = MappingProxyType({"standoff": (1e-3, 1.0, "m"), "depth": (1e-4, 0.5, "m"), "approach_speed": (1e-4, 5.0, "m/s"),
          "feed_speed": (1e-4, 5.0, "m/s"), "retract_speed": (1e-4, 5.0, "m/s"), "gamma_step_deg": (0.5, 180.0, "deg"),
          "flip_cost_s": (0.0, 600.0, "s")})
#: the deflection bounds: every hole within the job's worst necessary deflection, or each at its own optimum
DEFLECTION_BOUNDS = ("job_worst", "hole_optimum")
#: the default cost of one configuration change [s of cycle]: what a shop would pay to avoid a flip
FLIP_COST_S = 5.0


@dataclass(frozen=True, eq=False)
class Process:
    """Drilling process: ``standoff``, ``depth`` [m]; ``approach_speed``, ``feed_speed``, ``retract_speed``
    [m/s]; the deflection bound of every hole — ``deflection_bound`` "job_worst" (no hole beyond the
    job's worst necessary deflection: the largest of the holes' own optima) or "hole_optimum" (each hole
    at its own optimum), either widened by ``tolerance`` (relative); ``flip_cost_s`` [s] the cost of one
    configuration change against cycle time and ``max_flips`` the most allowed (None: no limit);
    ``all_holes``: a hole that cannot be drilled makes the job infeasible (else the job is planned for the
    others, ``partial``); ``gamma_step_deg`` the γ step [deg] of the candidates (default
    :data:`~stiffpose.job.sequence.JOB_GAMMA_STEP`, 30°: stated, not the planner's 2.5°); ``io`` the process I/O
    (:class:`~stiffpose.job.program.ProcessIO`: signals, run-up and dwell)."""

    standoff: float = 0.05
    depth: float = 0.01
    approach_speed: float = 0.1
    feed_speed: float = 0.005
    retract_speed: float = 0.1
    tolerance: float = 0.0
    gamma_step_deg: float = JOB_GAMMA_STEP
    io: ProcessIO = field(default_factory=ProcessIO)
    deflection_bound: str = "job_worst"
    flip_cost_s: float = FLIP_COST_S
    max_flips: int | None = None
    all_holes: bool = False

    def __post_init__(self):
        for k, (lo, hi, unit) in BOUNDS.items():
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and lo <= v <= hi):
                raise InputError(f"process.{k}: expected {lo:g} … {hi:g} {unit}, got {v!r}")
        if not 0 <= self.tolerance <= 1:
            raise InputError(f"process.tolerance: expected 0 … 1 (a fraction), got {self.tolerance!r}")
        if self.deflection_bound not in DEFLECTION_BOUNDS:
            raise InputError(f"process.deflection_bound: expected one of {', '.join(DEFLECTION_BOUNDS)}, got "
                             f"{self.deflection_bound!r}")
        if self.max_flips is not None and not (isinstance(self.max_flips, int) and 0 <= self.max_flips <= 10000):
            raise InputError(f"process.max_flips: expected an integer 0 … 10000, got {self.max_flips!r}")

    def depth_of(self, hole) -> float:
        """The feed depth [m] of ``hole``: its own ``depth``, else the process's.

        >>> from stiffpose.planning.hole import Hole
        >>> Process().depth_of(Hole([0.9, 0, 0.5], [0, 0, -1], depth=0.025)), Process().depth_of(Hole([0.9, 0, 0.5]))
        (0.025, 0.01)
        """
        if hole.depth is None:
            return self.depth
        lo, hi, _ = BOUNDS["depth"]
        if not lo <= hole.depth <= hi:
            raise InputError(f"hole {hole.name!r}: depth {hole.depth:g} m; expected {lo:g} … {hi:g} m")
        return hole.depth

    def bounds(self, own) -> np.ndarray:
        """The deflection bound [m] of each hole, ``own (N,)`` their optima [m].

        >>> Process().bounds([1.0, 3.0]).tolist(), Process(deflection_bound="hole_optimum", tolerance=0.1).bounds([1.0, 3.0]).tolist()
        ([3.0, 3.0], [1.1, 3.3000000000000003])
        """
        own = np.asarray(own, float)
        base = np.maximum(own, own.max(initial=0.0)) if self.deflection_bound == "job_worst" else own
        return base * (1.0 + self.tolerance)


@dataclass(frozen=True, eq=False)
class HolePlan:
    """One hole of the job: the chosen surface posture ``q`` and its ``standoff`` and ``bottom`` postures,
    ``branch``, ``deflection`` [m] (the objective), ``optimum`` [m] (its own best), compensation
    (``q_command`` at the surface and ``bottom_command`` at the feed's end, ``error_before``, ``error_after`` [m]
    at the surface — the model-predicted loaded TCP error without and with compensation —, ``compensated``),
    ``clearance`` [m] and ``pair`` (the least distance of any body but the drill bit, which is in the hole,
    at the surface posture); ``reach_time`` [s] of the joint moves from the previous hole (or home) to its
    standoff; ``interval`` ``(lo, hi)`` [m] of ‖δp‖ at the surface posture, the 95 % interval from the
    robot's ``compliance_covariance`` (None without one); ``bound`` [m] its deflection bound in the job."""

    hole: object
    q: np.ndarray
    standoff: np.ndarray
    bottom: np.ndarray
    branch: int
    deflection: float
    optimum: float
    q_command: np.ndarray
    bottom_command: np.ndarray
    error_before: float
    error_after: float
    compensated: bool
    clearance: float
    pair: tuple
    reach_time: float = 0.0
    interval: tuple | None = None
    bound: float | None = None


@dataclass(frozen=True, eq=False)
class JobPlan:
    """``holes`` in visiting order; ``moves`` (tuple of :class:`~stiffpose.job.program.Move`) and ``io``
    (tuple of :class:`~stiffpose.job.program.IOEvent`) of the program; ``cycle_time_s`` [s] (moves and
    waits); ``flips`` (configuration changes, the moves from and back to home included); ``baselines``
    {"operator", "optimum"}: the pattern-order baselines planned the same way
    (:func:`~stiffpose.job.baselines.baselines`), ``baseline`` the "optimum" one ({cycle_time_s, flips},
    None where it cannot run); ``alternative``: the job with every hole at its own optimum when the
    default bound gave another plan (else None); ``skipped`` ((hole, reason), …) the holes that cannot be
    drilled; ``via_home`` (from, to, via-points, how) of the transitions that needed via-points;
    ``candidates`` the planned holes' candidate postures (file order); ``compared`` {"operator", "optimum",
    "alternative"}: the :class:`~stiffpose.job.assemble.Built` plans of those that run (their moves, for
    a look or a check); ``stages`` {stage: seconds} of the planning (wall time: kept out of the answer's JSON);
    ``notes`` what the result's notes must say (a fallback hole order)."""

    holes: tuple
    moves: tuple
    cycle_time_s: float
    flips: int
    baseline: dict = field(default_factory=dict)
    via_home: tuple = ()
    stages: dict = field(default_factory=dict)
    io: tuple = ()
    limits: MotionLimits | None = None
    baselines: dict = field(default_factory=dict)
    alternative: dict | None = None
    skipped: tuple = ()
    flip_cost_s: float = 0.0
    candidates: tuple = ()
    compared: dict = field(default_factory=dict)
    notes: tuple = ()

    @property
    def cycle_time(self) -> float:
        """The old name of :attr:`cycle_time_s` [s] (read-only; kept for old callers)."""
        return self.cycle_time_s

    def program(self, frames=None, name: str = "job"):
        """The :class:`~stiffpose.job.program.Program` of this plan (``frames``: its
        :class:`~stiffpose.job.program.Frames`; default: the world as the part frame, the bare flange)."""
        from stiffpose.job.program import Frames, Program
        return Program(self.moves, self.io, frames or Frames(), self.holes, name, self.limits)


def plan_job(scene, holes, home, limits: MotionLimits, *, process: Process = Process(), objective: str = "norm",
             progress=None) -> JobPlan:
    """Plan the job (see the module text); the options are keyword-only.  ``progress``: the one progress
    type (:mod:`stiffpose.progress`: None, a bool, or a callable ``(stage, done, total)``); a stage the
    planner starts over (the transitions, after a hole is dropped) counts from 0 again."""
    with reporter(progress) as say:
        return _plan(scene, holes, home, limits, process, objective, say)


def _plan(scene, holes, home, limits, process, objective, say) -> JobPlan:
    """:func:`plan_job` reporting to ``say(stage, done, total)``."""
    import time
    r = scene.robot
    home = np.asarray(home, float)
    stages, t0 = {}, time.perf_counter()
    skipped = {}

    def lap(stage):
        nonlocal t0
        t = time.perf_counter()
        stages[stage] = t - t0
        t0 = t

    def drop(i, reason):
        if process.all_holes:
            raise InfeasibleError(reason)
        skipped[i] = reason

    optima = []
    for i, h in enumerate(holes):
        o = plan_posture(scene, h, objective=objective, baselines=False, report=False)  # decided exactly, no report
        say("postures per hole", i + 1, len(holes))
        optima.append(o)
        if not o.status.answered:
            drop(i, f"{h.name or f'hole {i + 1}'}: {o.reason}")
        else:
            hit = drill_corridor(scene, h, o.axis, process.standoff)
            if hit:
                drop(i, f"{h.name or f'hole {i + 1}'}: {hit}")
    lap("postures")
    kept = [i for i in range(len(holes)) if i not in skipped]
    bound = dict(zip(kept, process.bounds([optima[i].objective for i in kept]))) if kept else {}
    stand, lines, verdicts = {}, {}, {}           # verdicts: the collision stage's answers, kept for the baselines
    cands = dict(zip(kept, job_candidates(scene, [holes[i] for i in kept], [optima[i] for i in kept], 0.0,
                                          process.gamma_step_deg, [bound[i] for i in kept], verdicts)))
    for n, i in enumerate(kept):
        c = cands[i]
        try:
            stand[i], lines[i] = standoffs(r, c, holes[i], process)
        except InfeasibleError as exc:
            drop(i, str(exc))
        say("candidates and their linear moves", n + 1, len(kept))
    lap("candidates")
    moving, hb = scene.moving(), home_branch(r, home)
    routes, checked, blocked = Routes(), {}, set()
    # the clearance reports of the surface postures drilled (the job's, its alternative's, its baselines'):
    # each measured once (the optima are decided exactly without one: only the postures drilled report)
    reports = {}
    while True:
        kept = [i for i in range(len(holes)) if i not in skipped]
        if not kept:
            raise InfeasibleError("no hole can be drilled: " + "; ".join(skipped[i] for i in sorted(skipped)))
        st = [stand[i] for i in kept]
        tables = move_tables(st, home, limits, process.flip_cost_s, hb)
        for i, k in blocked:
            if i in kept:
                tables.block(kept.index(i), k)
        try:
            seq, vias = choose(moving, [holes[i] for i in kept], st, home, limits, tables, routes, process.max_flips,
                               progress=lambda d, t: say("order, choice and transitions", d, t))
            lap("order and transitions")
            built = build(scene, [holes[i] for i in kept], st, [lines[i] for i in kept], [optima[i] for i in kept],
                          seq, vias, home, limits, process, HolePlan, checked, reports)
        except HoleInfeasible as exc:
            drop(kept[exc.hole], str(exc))
            continue
        except ProcessBlocked as exc:
            i = kept[exc.hole]
            blocked.add((i, exc.cand))
            if all((i, k) in blocked or k in tables.blocked.get(exc.hole, ()) for k in range(len(stand[i].q))):
                drop(i, str(exc))
            continue
        break
    lap("process motions and compensation")
    del tables                                     # its pair tables: the alternative builds its own
    sub = ([holes[i] for i in kept], st, [lines[i] for i in kept], [optima[i] for i in kept])
    alt, alt_built = None, None
    if process.deflection_bound == "job_worst":
        alt, alt_built = alternative(moving, scene, *sub, home, limits, process, routes, checked, built, HolePlan,
                                     reports)
    base, compared = baselines(moving, scene, sub[0], sub[3], home, limits, process, routes, HolePlan, reports,
                               checked, known=(sub[1], sub[2]), verdicts=verdicts)
    if alt_built is not None:
        compared["alternative"] = alt_built
    lap("alternative and baselines")
    opt = base["optimum"]
    by = {id(holes[i]): float(bound[i]) for i in kept}
    planned = tuple(replace(hp, bound=by[id(hp.hole)]) for hp in built.holes)
    return JobPlan(planned, built.moves, built.cycle_time_s, built.flips,
                   {"cycle_time_s": opt.get("cycle_time_s"), "flips": opt.get("flips")}, built.via, stages,
                   built.io, limits, base, alt, tuple((holes[i], skipped[i]) for i in sorted(skipped)),
                   process.flip_cost_s, tuple(st), compared, seq.notes)
