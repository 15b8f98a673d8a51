"""The whole job: per hole the posture candidates, their standoff and feed paths, the order and choice
(:mod:`~stiffpose.job.sequence`), every motion checked along its path, cycle time and compensation.

Motions per hole: joint move to the standoff posture (``standoff`` m before the hole along its axis),
linear approach to the surface at ``approach_speed``, feed to ``depth`` at ``feed_speed``, linear
retract to the standoff at ``retract_speed``.  Joint moves are checked with the cell's clearance; a
blocked one gets via-points by the retract-height strategy (:data:`LIFTS`: the two standoff postures
lifted straight up; then the home posture; then a swing — fold to the home shape at the current J1,
turn J1, unfold — directly or after a lift); if every option is blocked the job is infeasible, naming
the two holes and the colliding pair.  Linear moves stay in one branch; the feed, where the tool
enters the part, must only not touch (clearance 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from stiffpose.errors import InfeasibleError, InputError
from stiffpose.job.compensate import compensate
from stiffpose.job.linear import linear_path
from stiffpose.job.motion import check_joint_move
from stiffpose.job.sequence import Candidates, hole_candidates, move_tables, sequence
from stiffpose.job.timing import MotionLimits, move_times
from stiffpose.planning.posture import plan_posture


#: how many unreachable candidate postures the planner drops and re-sequences around before it gives up
MAX_REPAIRS = 200
#: heights [m] the retract-height strategy lifts a standoff posture by, lowest first
LIFTS = (0.1, 0.2, 0.35, 0.5)


def _lift(robot, q, dz):
    """The posture ``dz`` straight above ``q`` (same orientation, same branch), or None."""
    T = robot.fk(q)
    T[2, 3] += dz
    p = linear_path(robot, q, T, step=0.01)
    return p.q[-1] if p.ok else None


def _via_points(scene, a, b, home):
    """Via postures for a blocked joint move a → b: [] when the direct move is free, else the first
    free option of the retract-height strategy; ``(None, pair)`` when nothing works."""
    first = check_joint_move(scene, a, b)
    if first.ok:
        return [], ()
    r = scene.robot
    options = []
    for dz in LIFTS:
        la, lb = _lift(r, a, dz), _lift(r, b, dz)
        if la is not None and lb is not None:
            options.append([la, lb])
    options.append([home])
    # swing: fold to the home shape at the current J1, turn J1 there, unfold (lifted first if possible)
    fa, fb = home.copy(), home.copy()
    fa[0], fb[0] = a[0], b[0]
    options.append([fa, fb])
    la, lb = _lift(r, a, LIFTS[1]), _lift(r, b, LIFTS[1])
    if la is not None and lb is not None:
        options.append([la, fa, fb, lb])
    for vias in options:
        pts = [a] + vias + [b]
        if all(check_joint_move(scene, x, y).ok for x, y in zip(pts[:-1], pts[1:])):
            return vias, ()
    return None, first.pair


@dataclass(frozen=True, eq=False)
class Process:
    """Drilling process: ``standoff``, ``depth`` [m]; ``approach_speed``, ``feed_speed``, ``retract_speed``
    [m/s]; ``tolerance`` (relative deflection slack per hole); ``gamma_step_deg`` (candidate sampling)."""

    standoff: float = 0.05
    depth: float = 0.01
    approach_speed: float = 0.1
    feed_speed: float = 0.005
    retract_speed: float = 0.1
    tolerance: float = 0.0
    gamma_step_deg: float = 30.0

    def __post_init__(self):
        for k in ("standoff", "depth", "approach_speed", "feed_speed", "retract_speed", "gamma_step_deg"):
            if not getattr(self, k) > 0:
                raise InputError(f"process.{k}: expected a positive number, got {getattr(self, k)!r}")
        if not 0 <= self.tolerance <= 1:
            raise InputError(f"process.tolerance: expected 0 … 1 (a fraction), got {self.tolerance!r}")


@dataclass(frozen=True, eq=False)
class HolePlan:
    """One hole of the job: the chosen surface posture ``q`` and its ``standoff`` and ``bottom`` postures,
    ``branch``, ``deflection`` [m] (the objective), ``optimum`` [m] (its own best), compensation
    (``q_command`` at the surface and ``bottom_command`` at the feed's end, ``error_before``, ``error_after`` [m]
    at the surface, ``compensated``), ``clearance`` [m] and ``pair``."""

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


@dataclass(frozen=True, eq=False)
class JobPlan:
    """``holes`` in visiting order; ``moves`` list of (kind, label, q path (m, n), duration [s]);
    ``cycle_time`` [s]; ``flips``; ``baseline`` {cycle_time, flips} of each hole's own optimum in
    pattern order; ``via_home`` transitions that needed the home posture."""

    holes: tuple
    moves: tuple
    cycle_time: float
    flips: int
    baseline: dict = field(default_factory=dict)
    via_home: tuple = ()


def _standoffs(robot, cands: Candidates, hole, process: Process):
    """Standoff and bottom postures of each candidate (linear moves in its branch); drops candidates whose
    linear moves fail."""
    d = np.asarray(cands.optimum.axis, float)
    keep, st, bot = [], [], []
    for k, q in enumerate(cands.q):
        T = robot.fk(q)
        Ts, Tb = T.copy(), T.copy()
        Ts[:3, 3] -= process.standoff * d
        Tb[:3, 3] += process.depth * d
        a, b = linear_path(robot, q, Ts), linear_path(robot, q, Tb)
        if a.ok and b.ok:
            keep.append(k)
            st.append(a.q[-1])
            bot.append(b.q[-1])
    if not keep:
        raise InfeasibleError(f"{hole.name or 'hole'}: no posture candidate has in-branch approach and feed moves")
    idx = np.array(keep)
    return (Candidates(np.array(st), cands.objective[idx], cands.branch[idx], cands.optimum),
            cands.q[idx], np.array(bot))


def plan_job(scene, holes, home, limits: MotionLimits, process: Process = Process(), objective: str = "norm",
             progress=None) -> JobPlan:
    """Plan the job (see the module text). ``progress``: a callable taking a message, or None."""
    r = scene.robot
    say = progress or (lambda msg: None)
    home = np.asarray(home, float)
    say("postures per hole")
    optima = [plan_posture(scene, h, objective=objective, baselines=False) for h in holes]
    bad = [f"{h.name or i}: {o.reason}" for i, (h, o) in enumerate(zip(holes, optima)) if not o.status.answered]
    if bad:
        raise InfeasibleError("no feasible posture for " + "; ".join(bad))
    say("candidates and their approach, feed and retract moves")
    stand, surf, bott = [], [], []
    for h, o in zip(holes, optima):
        c, s_, b_ = _standoffs(r, hole_candidates(scene, h, o, process.tolerance, process.gamma_step_deg), h, process)
        stand.append(c)
        surf.append(s_)
        bott.append(b_)
    say("order and choice, transitions checked along their paths")
    tables = move_tables(stand, home, limits)
    dead, vias_of, reach = set(), {}, {}

    def reachable(h, k):
        """Candidate k of hole h can be reached from home (directly or by the strategy): then any two such
        candidates are connected at least through home."""
        if (h, k) not in reach:
            reach[(h, k)] = _via_points(scene, home, stand[h].q[k], home)[0] is not None
        return reach[(h, k)]

    for _ in range(MAX_REPAIRS):
        seq = sequence(stand, home, limits, blocked=dead, tables=tables)
        steps = [(-1, 0)] + [(h, seq.choice[h]) for h in seq.order] + [(-1, 0)]
        bad = None
        for (a, i), (b, j) in zip(steps[:-1], steps[1:]):
            if (a, i, b, j) in vias_of:
                continue
            x = home if a < 0 else stand[a].q[i]
            y = home if b < 0 else stand[b].q[j]
            vias, pair = _via_points(scene, x, y, home)
            if vias is None:
                bad = [(h, k) for h, k in ((a, i), (b, j)) if h >= 0 and not reachable(h, k)]
                if not bad:                     # both reach home, so home connects them (checked by legs)
                    raise InfeasibleError(f"inconsistent move checks between {a} and {b}")  # pragma: no cover
                last = (a, b, pair)
                break
            vias_of[(a, i, b, j)] = vias
        if bad is None:
            break
        dead.update(bad)                        # lazy collision checking: drop those candidates, sequence again
    else:
        a, b, pair = last
        names = ["home" if k < 0 else (holes[k].name or f"hole {k + 1}") for k in (a, b)]
        raise InfeasibleError(f"no collision-free move from {names[0]} to {names[1]}: {pair[0]} ↔ {pair[1]} "
                              f"(direct, lifted by up to {LIFTS[-1]} m, through home, or swung at the home shape; "
                              f"{len(dead)} candidate postures dropped)")
    feed_scene = replace(scene, clearance=0.0)
    say("every motion along its path")
    moves, via, prev, prev_name, prev_idx = [], [], home, "home", None
    plans = []
    for h_idx in seq.order + [None]:
        target = home if h_idx is None else stand[h_idx].q[seq.choice[h_idx]]
        name = "home" if h_idx is None else (holes[h_idx].name or f"hole {h_idx + 1}")
        key = (-1 if prev_idx is None else prev_idx, 0 if prev_idx is None else seq.choice[prev_idx],
               -1 if h_idx is None else h_idx, 0 if h_idx is None else seq.choice[h_idx])
        vias = vias_of[key]
        if vias:
            via.append((prev_name, name, len(vias)))
        pts = [prev] + vias + [target]
        for x, y in zip(pts[:-1], pts[1:]):
            moves.append(("joint", f"{prev_name} → {name}" + (" (via)" if vias else ""), np.stack([x, y]),
                          float(move_times(limits, x[None], y[None])[0, 0])))
        if h_idx is None:
            break
        k = seq.choice[h_idx]
        q_s, q_h, q_b = stand[h_idx].q[k], surf[h_idx][k], bott[h_idx][k]
        hole = holes[h_idx]
        d = np.asarray(optima[h_idx].axis, float)
        for kind, a, b, sc, speed, L in (("approach", q_s, q_h, scene, process.approach_speed, process.standoff),
                                         ("feed", q_h, q_b, feed_scene, process.feed_speed, process.depth),
                                         ("retract", q_b, q_h, feed_scene, process.retract_speed, process.depth),
                                         ("retract", q_h, q_s, scene, process.retract_speed, process.standoff)):
            path = linear_path(r, a, r.fk(b))
            for x, y in zip(path.q[:-1], path.q[1:]):
                chk = check_joint_move(sc, x, y)
                if not chk.ok:
                    raise InfeasibleError(f"{name}: the {kind} collides: {chk.pair[0]} ↔ {chk.pair[1]}")
            moves.append((kind, f"{name} {kind}", path.q, L / speed))
        comp = compensate(r, q_h, hole.wrench(d))
        comp_b = compensate(r, q_b, hole.wrench(d))
        rep = scene.collision().report(q_h)
        plans.append(HolePlan(hole, q_h, q_s, q_b, int(stand[h_idx].branch[k]), float(stand[h_idx].objective[k]),
                              float(optima[h_idx].objective), comp.q_command, comp_b.q_command,
                              float(comp.error_before),
                              float(comp.error_after), bool(comp.converged and comp_b.converged), float(rep.clearance),
                              tuple(rep.closest)))
        prev, prev_name, prev_idx = q_s, name, h_idx
    total = float(sum(m[3] for m in moves))
    # baseline: each hole's own optimum, in pattern order, the same process moves
    base_q = [home] + [c.q[0] for c in stand] + [home]
    base_t = sum(float(move_times(limits, a[None], b[None])[0, 0]) for a, b in zip(base_q[:-1], base_q[1:]))
    base_t += len(holes) * (process.standoff / process.approach_speed + process.depth / process.feed_speed
                            + (process.standoff + process.depth) / process.retract_speed)
    br = [int(o.branch) for o in optima]
    return JobPlan(tuple(plans), tuple(moves), total, seq.flips,
                   {"cycle_time_s": base_t, "flips": int(sum(a != b for a, b in zip(br[:-1], br[1:])))}, tuple(via))
