"""What a job is compared with, planned as the job is — the same candidates' linear paths, the same
transitions (via-points, RRT-Connect, through home), the same process moves, timing and compensation
(:func:`~stiffpose.job.assemble.build`) — or reported as not executable, with the reason:

* ``operator``: the holes in the file's order, each at the posture an operator would teach — the tool
  along the hole axis, γ = 0 (the tool frame R(α, β, 0)), the front/up/noflip branch when it is feasible
  there, else the stiffest feasible branch at γ = 0; of its joint windings the one nearest home;
* ``optimum``: the holes in the file's order, each at its own least-deflection posture (what
  ``stiffpose posture`` gives);
* the *alternative*: the job itself with every hole at its own optimum (the bound "hole_optimum"),
  shown beside the default plan when the two differ.

Configuration changes count the moves from and back to home."""

from __future__ import annotations

import numpy as np

from stiffpose.errors import InfeasibleError
from stiffpose.job.assemble import ProcessBlocked, build, standoffs
from stiffpose.job.sequence import REL_EPS, Candidates
from stiffpose.job.tables import move_tables
from stiffpose.job.transitions import choose
from stiffpose.planning.candidates import sample, screen
from stiffpose.planning.search import free_postures

#: the branch an operator teaches when it is feasible (OPW branch 0)
OPERATOR_BRANCH = 0


def home_branch(robot, q) -> int:
    """The OPW branch of posture ``q`` (−1: none matches, or the robot has no OPW kinematics).

    >>> import stiffpose as sp
    >>> home_branch(sp.load_robot("fanuc_m10ia"), np.zeros(6))
    0
    """
    if getattr(robot, "opw", None) is None:
        return -1
    qc, v, br = robot.ik_candidates(robot.fk(np.asarray(q, float)))
    diff = np.where(v, np.abs(np.angle(np.exp(1j * (qc - q)))).max(axis=-1), np.inf)
    i = int(np.argmin(diff))
    return int(br[i]) if diff[i] < 1e-6 else -1


def drill_corridor(scene, hole, axis, standoff: float) -> str:
    """Why the drill bit cannot take its way into ``hole`` along ``axis`` — the cylinder of the drill from
    ``standoff`` + its length in front of the surface to the surface (the approach and the depart) touches
    an obstacle — or "" when it can (or the cell models no drill)."""
    if scene.drill is None:
        return ""
    from stiffpose.collision.core import corridor_hit
    from stiffpose.collision.drill import DRILL_GAP
    cs = scene.collision()
    j = corridor_hit(cs, hole.point, axis, 0.5 * scene.drill_diameter, -(standoff + scene.drill_length), -DRILL_GAP,
                    entry=True)
    if j < 0:
        return ""
    return (f"the drill bit's way in meets {cs.static[j].name!r} (drill bit ↔ {cs.static[j].name}: the "
            f"{(standoff + scene.drill_length) * 1e3:.0f} mm in front of the hole along its axis): the hole's point "
            f"is inside {cs.static[j].name!r}, or another body stands in front of it")


def operator_posture(scene, hole, optimum, home):
    """``(q (n,), branch, objective [m])`` of the posture an operator would teach (module text), or
    ``(None, reason)`` when no branch is feasible at γ = 0."""
    return operator_postures(scene, [hole], [optimum], home)[0]


#: holes whose operator postures are sampled, screened and checked in one pass (bounds the batch's memory)
CHUNK = 32


def operator_postures(scene, holes, optima, home, verdicts=None) -> list:
    """:func:`operator_posture` of every hole, :data:`CHUNK` holes at a time through the posture search's
    stages (as :func:`~stiffpose.job.sequence.job_candidates`: one sample, one screen per objective,
    one collision pass per chunk; each hole's postures in the same order as alone); ``verdicts`` the
    collision answers already known on this scene (the job's candidates': :func:`job_candidates`)."""
    out = []
    for a in range(0, len(holes), CHUNK):
        hs, os_ = holes[a:a + CHUNK], optima[a:a + CHUNK]
        d = np.stack([np.asarray(o.axis, float) for o in os_])
        # the posture search's stages at γ = 0 along the optimum's axis: every winding, screened, collision
        sets = sample(scene, np.stack([np.asarray(h.point, float) for h in hs]), d[:, None], np.zeros(1),
                      windings=True)
        for name in dict.fromkeys(o.objective_name for o in os_):        # one screen per objective
            k = [i for i, o in enumerate(os_) if o.objective_name == name]
            for i, c in zip(k, screen(scene, [sets[i] for i in k], [hs[i] for i in k], name)):
                sets[i] = c
        rows = [(c.q[c.feasible], c.branch[c.feasible], c.objective[c.feasible]) for c in sets]
        ok = free_postures(scene.collision(), np.concatenate([r[0] for r in rows]).reshape(-1, scene.robot.n),
                           verdicts=verdicts)
        cuts = np.cumsum([len(r[0]) for r in rows])[:-1]
        for (q, br, obj), hole, f in zip(rows, hs, np.split(ok, cuts)):
            q, br, obj = q[f], br[f], obj[f]
            if not len(q):
                out.append((None, f"{hole.name}: no feasible posture at γ = 0 (the tool frame R(α, β, 0))"))
                continue
            pick = np.flatnonzero(br == OPERATOR_BRANCH)
            if not len(pick):
                pick = np.flatnonzero(obj <= obj.min() * (1 + REL_EPS))
            k = pick[int(np.argmin(np.abs(q[pick] - home).max(axis=1)))]
            out.append((q[k], int(br[k]), float(obj[k])))
    return out


def summary(built) -> dict:
    """The figures of a built plan a report compares: cycle, joint moves, changes, deflections, order."""
    d = np.array([h.deflection for h in built.holes])
    return {"executable": True, "cycle_time_s": built.cycle_time,
            "joint_moves_s": float(sum(m.duration_s for m in built.moves if m.kind == "joint")),
            "flips": built.flips, "deflection_worst_m": float(d.max()), "deflection_mean_m": float(d.mean()),
            "order": [h.hole.name for h in built.holes],
            "via": [{"from": a, "to": b, "points": n, "how": how} for a, b, n, how in built.via]}


def _route(moving, scene, holes, stand, lines, optima, home, limits, process, routes, hole_plan, fixed=None,
           blocked=(), checked=None, reports=None):
    """Choose (or route ``fixed``) and build, re-choosing without a candidate whose linear moves collide."""
    tables = move_tables(stand, home, limits, process.flip_cost_s, home_branch(scene.robot, home))
    for h, k in blocked:
        tables.block(h, k)
    checked = {} if checked is None else checked
    for _ in range(sum(len(c.q) for c in stand) + 1):
        seq, vias = choose(moving, holes, stand, home, limits, tables, routes,
                           None if fixed is not None else process.max_flips, fixed=fixed)
        try:
            return build(scene, holes, stand, lines, optima, seq, vias, home, limits, process, hole_plan, checked,
                         reports)
        except ProcessBlocked as exc:
            if fixed is not None:
                raise
            tables.block(exc.hole, exc.cand)
    raise InfeasibleError("no candidate's process moves are free")            # pragma: no cover


def baselines(moving, scene, holes, optima, home, limits, process, routes, hole_plan,
              reports=None, checked=None, known=None, verdicts=None) -> tuple[dict, dict]:
    """``({"operator": …, "optimum": …}, built)``: each a :func:`summary` (``executable`` True) or
    ``{"executable": False, "reason": …}``, and the :class:`~stiffpose.job.assemble.Built` plans of those
    that can run; ``holes`` the planned holes in the file's order, ``optima`` their PostureResults;
    ``reports`` the clearance reports already made and ``checked`` the process moves already checked
    (:func:`~stiffpose.job.assemble.build`); ``known`` ``(stand, lines)`` the job's candidates and their
    linear moves per hole: a baseline's posture among them (the same floats) takes its standoff and
    linear moves from there instead of following them again; ``verdicts`` the job's collision answers
    (:func:`operator_postures`)."""
    found = [{ln[0][0].tobytes(): k for k, ln in enumerate(lines)} for lines in known[1]] if known else None
    out, plans = {}, {}
    taught = None
    for name in ("operator", "optimum"):
        try:
            cands = []
            for n, (h, o) in enumerate(zip(holes, optima)):
                if name == "optimum":
                    q, b, obj = o.q, o.branch, o.objective
                else:
                    if taught is None:
                        taught = operator_postures(scene, holes, optima, home, verdicts)
                    q, *rest = taught[n]
                    if q is None:
                        raise InfeasibleError(rest[0])
                    b, obj = rest
                k = found[n].get(np.asarray(q, float).tobytes()) if found else None
                if k is not None:
                    st = known[0][n]
                    cands.append((Candidates(st.q[k:k + 1], np.array([obj]), np.array([b]), o), [known[1][n][k]]))
                else:
                    cands.append(standoffs(scene.robot, Candidates(np.asarray(q)[None], np.array([obj]), np.array([b]), o),
                                           h, process))
            stand, lines = [c for c, _ in cands], [ln for _, ln in cands]
            n = len(holes)
            built = _route(moving, scene, holes, stand, lines, optima, home, limits, process, routes, hole_plan,
                           fixed=(list(range(n)), [0] * n), checked=checked, reports=reports)
            out[name], plans[name] = summary(built), built
        except InfeasibleError as exc:
            out[name] = {"executable": False, "reason": str(exc), "cycle_time_s": None, "flips": None}
    return out, plans


def alternative(moving, scene, holes, stand, lines, optima, home, limits, process, routes, checked, main,
                hole_plan, reports=None) -> tuple[dict | None, object]:
    """The job with every hole at its own optimum (within ``process.tolerance``): ``(summary, built)`` —
    its :func:`summary` (``executable`` False with the reason when it cannot be planned) and its
    :class:`~stiffpose.job.assemble.Built` plan, or ``(None, None)`` when it is the plan ``main`` itself:
    when every hole of ``main`` is already at its own optimum (``main`` is then a plan of the stricter
    bound, searched over more postures: it is not planned again), or when its plan comes out the same.

    >>> from types import SimpleNamespace as NS
    >>> at = NS(holes=[NS(deflection=1.0, optimum=1.0), NS(deflection=2.0 * (1 + 1e-7), optimum=2.0)])
    >>> alternative(None, None, [], [], [], [], None, None, NS(tolerance=0.0), None, None, at, None)
    (None, None)
    """
    tol = (1 + process.tolerance) * (1 + REL_EPS)
    if all(h.deflection <= h.optimum * tol for h in main.holes):
        return None, None
    keep = [np.flatnonzero(c.objective <= o.objective * tol) for c, o in zip(stand, optima)]
    if all(len(k) == len(c.q) for k, c in zip(keep, stand)):
        return None, None
    blocked = []
    if all(len(k) for k in keep):                  # the candidates kept, alone: the same plan as blocking the
        stand = [Candidates(c.q[k], c.objective[k], c.branch[k], c.optimum) for c, k in zip(stand, keep)]
        lines = [[ln[i] for i in k] for ln, k in zip(lines, keep)]            # others, on tables of their size
    else:
        blocked = [(h, int(k)) for h, c in enumerate(stand) for k in np.setdiff1d(np.arange(len(c.q)), keep[h])]
    try:
        built = _route(moving, scene, holes, stand, lines, optima, home, limits, process, routes, hole_plan,
                       blocked=blocked, checked=checked, reports=reports)
    except InfeasibleError as exc:
        return {"executable": False, "reason": str(exc), "cycle_time_s": None, "flips": None}, None
    same = len(built.holes) == len(main.holes) and all(
        a.hole is b.hole and np.array_equal(a.q, b.q) for a, b in zip(built.holes, main.holes))
    return (None, None) if same else (summary(built), built)
