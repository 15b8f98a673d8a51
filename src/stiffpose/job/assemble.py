"""A routed sequence as the robot runs it: per hole the standoff postures of its candidates and their
linear paths (:func:`standoffs`), then the joint moves with their via-points and each hole's approach,
feed, retract and depart — checked along their paths, timed with their jerk-limited profiles, the
drilling postures compensated (:func:`build`).  The job, its alternative plan and its baselines are all
built here, so their cycles compare like with like."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from stiffpose.analysis.objectives import robot_interval
from stiffpose.errors import InfeasibleError
from stiffpose.frames import winding_key
from stiffpose.job.compensate import compensate
from stiffpose.job.linear import linear_paths
from stiffpose.job.motion import check_path
from stiffpose.job.program import Move, io_events
from stiffpose.job.sequence import Candidates
from stiffpose.job.timing import linear_move_time, linear_speed, move_time


class ProcessBlocked(InfeasibleError):
    """A linear move of candidate ``cand`` of hole ``hole`` collides."""

    def __init__(self, hole: int, cand: int, message: str):
        super().__init__(message)
        self.hole, self.cand = hole, cand


def standoffs(robot, cands: Candidates, hole, process):
    """Standoff postures of each candidate and its linear moves' joint paths ``(up, down)`` (surface →
    standoff, surface → bottom, in its branch); drops candidates whose linear moves fail, and raises
    :class:`InfeasibleError` (why) when none is left."""
    d = np.asarray(cands.optimum.axis, float)
    T = robot.fk(cands.q)                                               # (K, 4, 4)
    Ts, Tb = T.copy(), T.copy()
    Ts[:, :3, 3] -= process.standoff * d
    Tb[:, :3, 3] += process.depth_of(hole) * d
    up, down = linear_paths(robot, cands.q, Ts), linear_paths(robot, cands.q, Tb)
    keep = [k for k, (a, b) in enumerate(zip(up, down)) if a.ok and b.ok]
    if not keep:
        raise InfeasibleError(f"{hole.name or 'hole'}: no posture candidate has in-branch approach and feed moves "
                              f"({up[0].reason or down[0].reason})")
    idx = np.array(keep)
    return (Candidates(np.array([up[k].q[-1] for k in keep]), cands.objective[idx], cands.branch[idx],
                       cands.optimum), [(up[k].q, down[k].q) for k in keep])


def process_moves(scene, feed_scene, name, up, down, process, hole, limits, index, verdicts=None):
    """The approach, feed, retract and depart of one hole (``up``: the joint path surface → standoff,
    ``down``: surface → bottom), each checked along its path (``feed_scene``: the cell with clearance 0,
    for the moves inside the part) and timed with the linear-move profile at its process speed (lower if a
    joint would exceed its velocity limit); a collision raises :class:`InfeasibleError` naming the pair.
    The retract runs the feed's path backwards and the depart the approach's: the same segments in the
    same scene, so the check that proved a path free (every sample clear, no point moving more than
    half the clearance between two) proves its reverse — each path is checked once, going in.
    ``verdicts``: the checks already made, by :func:`path_key` (a 2π winding of a path moves the same
    bodies through the same places: its check is that path's), filled here."""
    depth = process.depth_of(hole)
    verdicts = {} if verdicts is None else verdicts
    out = []
    for kind, path, sc, speed, L in (("approach", up[::-1], scene, process.approach_speed, process.standoff),
                                     ("feed", down, feed_scene, process.feed_speed, depth),
                                     ("retract", down[::-1], feed_scene, process.retract_speed, depth),
                                     ("depart", up, scene, process.retract_speed, process.standoff)):
        if kind in ("approach", "feed"):                                   # retract, depart: reversed
            key = (kind, path_key(path))
            if key not in verdicts:
                verdicts[key] = check_path(sc, path)
            chk = verdicts[key]
            if not chk.ok:
                raise InfeasibleError(f"{name}: the {kind} collides: {chk.pair[0]} ↔ {chk.pair[1]}")
        v = linear_speed(path, L, speed, limits.velocity)
        out.append(Move(kind, f"{name} {kind}", path, path[-1], linear_move_time(limits, L, v), L, v, hole=index))
    return out


def path_key(path) -> bytes:
    """The key of a joint path ``(m, n)`` [rad] up to 2π windings: every joint wrapped into (−π, π],
    rounded to 1e-9 rad.

    >>> p = np.array([[0.1, 3.0], [0.2, 3.1]])
    >>> path_key(p) == path_key(p + [0.0, -2 * np.pi]), path_key(p) == path_key(p + 1e-6)
    (True, False)
    """
    return winding_key(path).tobytes()


@dataclass(frozen=True, eq=False)
class Built:
    """A sequence built into moves: ``holes`` (HolePlan, visiting order), ``moves``, ``io``,
    ``cycle_time_s`` [s], ``flips``, ``via`` (from, to, via-points, how)."""

    holes: tuple
    moves: tuple
    io: tuple
    cycle_time_s: float
    flips: int
    via: tuple

    @property
    def cycle_time(self) -> float:
        """The old name of :attr:`cycle_time_s` [s] (read-only; kept for old callers)."""
        return self.cycle_time_s


def build(scene, holes, stand, lines, optima, seq, vias_of, home, limits, process, hole_plan,
          checked=None, reports=None) -> Built:
    """The moves of ``seq`` (a :class:`~stiffpose.job.sequence.Sequence` over ``holes`` with candidates
    ``stand`` and linear paths ``lines``) and ``vias_of`` (:func:`~stiffpose.job.transitions.choose`),
    the compensated drilling postures and the cycle; ``hole_plan`` the HolePlan class; ``checked`` a
    dict of linear moves already built (keyed by the hole and the joint paths themselves, so that the
    job, its alternative and its baselines build a hole's process moves from one posture once) and,
    under ``"verdicts"``, of the paths' checks (:func:`process_moves`: a winding of a posture checked
    once);
    ``reports`` a dict of the exact clearance reports already made, ``q.tobytes()`` → ``(clearance [m],
    closest pair)`` (the planner's verified optima, and what an earlier plan reported; shared between
    plans, filled here): a surface posture already verified is not measured again.  A linear move that
    collides raises :class:`ProcessBlocked`."""
    r = scene.robot
    checked = {} if checked is None else checked
    feed_scene = scene.with_clearance(0.0)          # the same geometry, held to contact only
    moves, via, reach = [], [], {}
    steps = [(-1, 0)] + [(h, seq.choice[h]) for h in seq.order] + [(-1, 0)]
    q_of = lambda h, k: home if h < 0 else stand[h].q[k]                              # noqa: E731
    name_of = lambda h: "home" if h < 0 else (holes[h].name or f"hole {h + 1}")     # noqa: E731
    pos = {h: m for m, h in enumerate(seq.order)}                  # hole → its index in visiting order
    for (a, i), (b, j) in zip(steps[:-1], steps[1:]):
        v = vias_of[(a, i, b, j)]
        if v.points:
            via.append((name_of(a), name_of(b), len(v.points), v.how))
        pts = [q_of(a, i)] + list(v.points) + [q_of(b, j)]
        label = f"{name_of(a)} → {name_of(b)}" + (f" (via, {v.how})" if v.points else "")
        for k, (x, y) in enumerate(zip(pts[:-1], pts[1:])):
            moves.append(Move("joint", label, np.stack([x, y]), y, move_time(limits, x, y), 0.0, 1.0,
                              hole=pos.get(b, -1), via=k < len(pts) - 2))
            reach[b] = reach.get(b, 0.0) + moves[-1].duration_s
        if b >= 0:
            ck = (id(holes[b]), name_of(b), lines[b][j][0].tobytes(), lines[b][j][1].tobytes())
            if ck not in checked:
                try:
                    checked[ck] = process_moves(scene, feed_scene, name_of(b), *lines[b][j], process, holes[b],
                                                limits, 0, checked.setdefault("verdicts", {}))
                except InfeasibleError as exc:
                    raise ProcessBlocked(b, j, str(exc)) from None
            moves += [replace(m, hole=pos[b]) for m in checked[ck]]
    order = seq.order
    Qh = np.stack([lines[h][seq.choice[h]][0][0] for h in order])      # the surface posture: up's start
    Qb = np.stack([lines[h][seq.choice[h]][1][-1] for h in order])     # the bottom posture: down's end
    W = np.stack([holes[h].wrench(np.asarray(optima[h].axis, float)) for h in order])
    comp, comp_b = compensate(r, Qh, W), compensate(r, Qb, W)
    iv = robot_interval(r, Qh, W)
    cs = scene.collision()
    reports = {} if reports is None else reports
    plans = []
    for m, h in enumerate(order):
        k = seq.choice[h]
        key = Qh[m].tobytes()
        if key not in reports:                     # the distance to the cell (self-collision: proven free)
            reports[key] = cs.obstacle_clearance(Qh[m])
        clearance, closest = reports[key]
        plans.append(hole_plan(holes[h], Qh[m], stand[h].q[k].copy(), Qb[m], int(stand[h].branch[k]),
                               float(stand[h].objective[k]), float(optima[h].objective), comp.q_command[m],
                               comp_b.q_command[m], float(comp.error_before[m]), float(comp.error_after[m]),
                               bool(comp.converged[m] and comp_b.converged[m]), clearance,
                               closest, reach[h],
                               None if iv is None else (float(iv[0][m]), float(iv[1][m]))))
    # the approach ends at the compensated surface posture, the feed at the compensated bottom (the loaded
    # TCP lands on the hole); retract and depart end at the unloaded postures
    for i, m in enumerate(moves):
        if m.kind in ("approach", "feed"):
            hp = plans[m.hole]
            moves[i] = replace(m, q_target=hp.q_command if m.kind == "approach" else hp.bottom_command)
    # a linear move runs between its commanded ends: its length and time are that chord's
    ends = r.fk(np.stack([m.q_target for m in moves]))[:, :3, 3]
    for i, m in enumerate(moves):
        if m.linear:
            L = float(np.linalg.norm(ends[i] - ends[i - 1]))
            moves[i] = replace(m, length_m=L, duration_s=linear_move_time(limits, L, m.speed))
    io = io_events(moves, process.io)
    total = float(sum(m.duration_s for m in moves) + sum(e.seconds for e in io if e.kind == "wait"))
    return Built(tuple(plans), tuple(moves), io, total, seq.flips, tuple(via))
