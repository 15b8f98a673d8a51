"""Joint moves between holes: each checked along its path; a blocked one gets via-points, first from the
retract-height strategy (cheap, predictable), then from OMPL's RRT-Connect, else through home (see
:func:`choose`; candidates that cannot be reached from home are dropped — lazy collision checking).

Retract-height strategy: both standoff postures lifted straight up by the same height, every
:data:`LIFT_STEP` up to :data:`LIFT_MAX` (the lift's joint moves timed, the fastest tried first); then
the home posture; then a swing — fold to the home shape at the current J1, turn J1, unfold — directly
or after a :data:`SWING_LIFT` lift.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from stiffpose.errors import InfeasibleError
from stiffpose.job.linear import linear_path
from stiffpose.job.motion import check_path
from stiffpose.job.sequence import sequence
from stiffpose.job.timing import move_time

#: the lift heights of the retract-height strategy [m]: every LIFT_STEP up to LIFT_MAX
LIFT_STEP, LIFT_MAX = 0.05, 0.6
#: the lift before a swing [m]
SWING_LIFT = 0.2
#: RRT-Connect's budget, in state-validity checks, to find from home a reachable candidate of a hole
#: nothing else reaches (:data:`~stiffpose.job.sampling.CHECKS` is the budget of one blocked move)
HOLE_CHECKS = 25_000
#: when a hole is settled, the candidates nearest (in joint space) the one RRT-Connect reached that are
#: tried by a straight checked move from it; the others are dropped (they cannot be shown reachable cheaply)
SETTLE_JOIN = 8


@dataclass(frozen=True, eq=False)
class Vias:
    """``points`` the via postures (list of (n,) [rad], empty for a direct move) or None when blocked;
    ``how``: "direct", "lift <h> m", "home", "swing", "lift and swing", "RRT-Connect", "through home"
    or ""; ``pair`` the colliding pair of the direct move (when it was blocked)."""

    points: list | None
    how: str
    pair: tuple = ()


class HoleInfeasible(InfeasibleError):
    """A hole none of whose candidates can be reached (``hole``: its index in the job's hole list)."""

    def __init__(self, hole: int, message: str):
        super().__init__(message)
        self.hole = hole


@dataclass(eq=False)
class Routes:
    """What the transitions found, shared by every plan of one job (the job, its alternative, its
    baselines), keyed by the postures themselves: the via-points of each move, the path from home to
    each candidate, and the candidates no strategy reached from home."""

    vias: dict = field(default_factory=dict)
    from_home: dict = field(default_factory=dict)
    unreached: set = field(default_factory=set)

    @staticmethod
    def key(q) -> bytes:
        return np.round(np.asarray(q, float), 12).tobytes()


def _lift_path(robot, q, top):
    """The postures straight above ``q`` (same orientation, same branch) at 1 cm steps up to ``top`` [m]
    (as far as the branch's linear lift reaches): row k is k cm above."""
    T = robot.fk(q)
    T[2, 3] += top
    return linear_path(robot, q, T, step=0.01).q


def lift_options(robot, a, b, limits, top: float = LIFT_MAX, step: float = LIFT_STEP) -> list:
    """The retract-height options of the move ``a → b`` [rad]: ``[(seconds, [la, lb], "lift h m"), …]``,
    both ends lifted by the same height h (every ``step`` up to ``top``), fastest first (the three joint
    moves' times, ``limits``)."""
    pa, pb = _lift_path(robot, a, top), _lift_path(robot, b, top)
    out = []
    for k in range(1, int(round(top / step)) + 1):
        i = int(round(k * step / 0.01))
        if i < len(pa) and i < len(pb):
            la, lb = pa[i], pb[i]
            t = move_time(limits, a, la) + move_time(limits, la, lb) + move_time(limits, lb, b)
            out.append((t, [la, lb], f"lift {k * step:g} m"))
    return sorted(out, key=lambda o: o[0])


def via_points(scene, a, b, home, sampler: bool = True, limits=None) -> Vias:
    """How to move from ``a`` to ``b`` [rad] without collision (see the module text); ``limits``: the
    :class:`~stiffpose.job.timing.MotionLimits` that order the lift heights (default: the robot's)."""
    from stiffpose.job.sampling import rrt_connect
    from stiffpose.job.timing import limits_of
    first = check_path(scene, np.stack([a, b]))
    if first.ok:
        return Vias([], "direct")
    r = scene.robot
    lims = limits if limits is not None else limits_of(r)
    options = [(vias, how) for _, vias, how in lift_options(r, a, b, lims)]
    options.append(([home], "home"))
    fa, fb = home.copy(), home.copy()
    fa[0], fb[0] = a[0], b[0]
    options.append(([fa, fb], "swing"))
    pa, pb = _lift_path(r, a, SWING_LIFT), _lift_path(r, b, SWING_LIFT)
    i = int(round(SWING_LIFT / 0.01))
    if i < len(pa) and i < len(pb):
        options.append(([pa[i], fa, fb, pb[i]], "lift and swing"))
    cs = scene.collision()
    for vias, how in options:
        if all(cs.feasible(v) for v in vias) and check_path(scene, np.stack([a] + vias + [b])).ok:
            return Vias(vias, how, first.pair)
    if sampler:
        pts = rrt_connect(scene, a, b, check_direct=False)             # the straight move was checked above
        if pts is not None:
            return Vias(pts, "RRT-Connect", first.pair)
    return Vias(None, "", first.pair)


def _name(holes, k):
    return "home" if k < 0 else (holes[k].name or f"hole {k + 1}")


def choose(scene, holes, stand, home, limits, tables, routes: Routes | None = None, max_flips=None,
           progress=None, fixed=None):
    """Order, choice and every transition's via-points: ``(sequence, {(a, i, b, j): Vias})`` with hole
    −1 = home; ``tables`` the :func:`~stiffpose.job.tables.move_tables` (flip cost, blocked
    candidates), ``routes`` a :class:`Routes` shared between plans; ``fixed`` ``(order, choice)``: route
    that sequence as it is (a baseline) instead of choosing one.

    A transition nothing frees goes through home: each end's path from home is the retract-height
    strategy's or, when that fails, the hole is *settled* once — RRT-Connect from home to all its
    candidates at once finds one it reaches, the :data:`SETTLE_JOIN` nearest candidates that a checked
    straight move joins to that one share its path, the rest are dropped and the job is sequenced again
    (at most once per hole).  A hole none of whose candidates is reached raises :class:`HoleInfeasible`."""
    from stiffpose.job.sampling import rrt_connect_any
    routes = routes if routes is not None else Routes()
    key = routes.key
    vias_of, settled = {}, set()
    for h, c in enumerate(stand if routes.unreached else ()):      # nothing to look up: no candidate is
        for k, q in enumerate(c.q):                                 # known unreached
            if key(q) in routes.unreached:
                tables.block(h, k)

    def settle(h):
        settled.add(h)
        Q = stand[h].q
        free = [k for k in range(len(Q)) if k not in tables.blocked.get(h, ())]
        found = rrt_connect_any(scene, home, Q[free], checks=HOLE_CHECKS) if free else None
        if found is None:
            for k in free:
                routes.unreached.add(key(Q[k]))
                tables.block(h, k)
            pair = check_path(scene, np.stack([home, Q[0]])).pair
            raise HoleInfeasible(h, f"{_name(holes, h)}: none of its {len(Q)} candidate postures can be reached "
                                    f"from home (retract-height strategy, RRT-Connect within {HOLE_CHECKS} collision checks); the "
                                    f"direct move collides: {pair[0]} ↔ {pair[1]}")
        vias, g = found
        best = free[g]
        routes.from_home[key(Q[best])] = vias
        near = sorted(free, key=lambda k: float(np.abs(Q[k] - Q[best]).max()))[:SETTLE_JOIN + 1]
        for k in free:
            if key(Q[k]) in routes.from_home:
                continue
            if k in near and check_path(scene, np.stack([Q[best], Q[k]])).ok:
                routes.from_home[key(Q[k])] = vias + [Q[best]]
            else:
                routes.unreached.add(key(Q[k]))
                tables.block(h, k)

    def from_home(h, k):
        """Via postures from home to candidate k of hole h, or None (then it is blocked)."""
        q = stand[h].q[k]
        if key(q) not in routes.from_home and key(q) not in routes.unreached and h not in settled:
            v = via_points(scene, home, q, home, sampler=False, limits=limits)
            if v.points is not None:
                routes.from_home[key(q)] = v.points
            else:
                settle(h)
        return routes.from_home.get(key(q))

    if fixed is not None:
        for h in fixed[0]:
            if fixed[1][h] in tables.blocked.get(h, ()):
                raise HoleInfeasible(h, f"{_name(holes, h)}: its posture is not reached from home (neither the "
                                        f"retract-height strategy nor RRT-Connect found a path to it)")
    for _ in range(len(holes) + 2):
        if fixed is None:
            seq = sequence(stand, home, limits, tables=tables, max_flips=max_flips)
        else:
            seq = _fixed(stand, tables, *fixed)
        steps = [(-1, 0)] + [(h, seq.choice[h]) for h in seq.order] + [(-1, 0)]
        again = False
        for n_done, ((a, i), (b, j)) in enumerate(zip(steps[:-1], steps[1:])):
            if (a, i, b, j) in vias_of:
                continue
            if progress:
                progress(n_done, len(steps) - 1)
            x = home if a < 0 else stand[a].q[i]
            y = home if b < 0 else stand[b].q[j]
            kk = (key(x), key(y))
            v = routes.vias.get(kk)
            if v is None:
                v = via_points(scene, x, y, home, limits=limits)
                routes.vias[kk] = v
            if v.points is None:
                pa = [] if a < 0 else from_home(a, i)
                pb = [] if b < 0 else from_home(b, j)
                if pa is None or pb is None:
                    if fixed is not None:
                        h = a if pa is None else b
                        raise HoleInfeasible(h, f"{_name(holes, h)}: its posture is not reached from home "
                                                f"(neither the retract-height strategy nor RRT-Connect within "
                                                f"{HOLE_CHECKS} collision checks found a path to it)")
                    again = True                       # a candidate was dropped: sequence again
                    break
                v = Vias(pa[::-1] + ([home] if a >= 0 and b >= 0 else []) + pb, "through home", v.pair)
            vias_of[(a, i, b, j)] = v
        if not again:
            return seq, vias_of
    raise InfeasibleError("the job's transitions did not settle")          # pragma: no cover - bounded above


def _fixed(stand, tables, order, choice):
    """The :class:`~stiffpose.job.sequence.Sequence` of a given order and choice (by hole index)."""
    from stiffpose.job.ladder import legs
    from stiffpose.job.sequence import Sequence
    mt, flips = legs(tables, order, choice)
    q = np.stack([stand[h].q[choice[h]] for h in range(len(stand))])
    return Sequence(list(order), list(choice), q, mt, float(mt.sum()), flips, 0,
                    objective=float(mt.sum() + tables.flip_cost * flips))
