"""Drilling posture planner: minimum predicted deflection under joint-limit,
singularity and collision constraints (docs/method.md §8).

For a hole point p with axis n, thrust F and torque M (the load on the tool is
``w = [−F d, −M d]`` along the tool's actual axis d):

1. **global sampling**, vectorised: every tool direction (the axis, or a tilt
   cone around it, or with no axis the whole (α, β) sphere), every OPW branch,
   and γ about the tool axis.  With the TCP on the J6 axis the compliance does
   not depend on γ (nor on the wrist flip), so the objective is evaluated once
   per direction and branch, and γ is searched only for clearance;
2. **collision filter** in objective order: sphere bounds, convex hulls, exact
   meshes (:mod:`stiffpose.collision`) — the first collision-free candidate is
   the best sampled one;
3. **local refinement** with CasADi/IPOPT inside the branch where a continuous
   variable changes the objective (a tilt cone, a free axis, an off-axis TCP);
4. **exact verification** (FK residual, axis, limits, margins, exact-mesh
   clearance); an answer that fails it is never returned.

Baselines beside every answer: ``fixed_gamma`` — the dissertation's single
posture, γ = 0 in the frame R(α, β, 0) (α = 0 for a vertical axis), best
feasible branch; ``coarse_20deg`` — a RoboDK-style search over γ in 20° steps
and all branches.  Both on the exact axis (straight down when the hole has
no axis).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from stiffpose.checks import check_array
from stiffpose.analysis.objectives import OBJECTIVES, on_axis_tool, predicted_objective
from stiffpose.errors import InputError
from stiffpose.status import Status
from stiffpose.frames import abg_to_matrix, matrix_to_abg, rot_z, transform
from stiffpose.kinematics import BRANCH_NAMES
from stiffpose.analysis.singularity import joint_margins, within_margins
from stiffpose.analysis.workspace import sphere_directions

#: γ search step for clearance [deg]
GAMMA_STEP = 2.5
#: collision lower bounds are computed for this many γ values at a time
_LB_CHUNK = 16
#: local refinements (IPOPT) per hole with a tilt cone, a free axis or an off-axis TCP
REFINE_STARTS = 8

#: the largest hole load accepted [N, N·m] and the largest coordinate of a hole [m]
MAX_LOAD = 1e7
MAX_REACH = 1e3


@dataclass(frozen=True, eq=False)
class Hole:
    """A hole to drill.

    point : (3,) [m] in world; axis : (3,) drilling direction (into the
    material; normalised) or None to let the planner choose; thrust [N] ≥ 0
    (default 250 N) and torque [N·m]: the load on the tool is
    ``[−thrust·n, −torque·n]``; name : for reports.

    >>> (Hole([0.8, 0.0, 0.56], [0, 0, -1], thrust=300.0).wrench([0, 0, -1.0]) + 0.0).tolist()
    [0.0, 0.0, 300.0, 0.0, 0.0, 0.0]
    """

    point: np.ndarray
    axis: np.ndarray | None = None
    thrust: float = 250.0
    torque: float = 0.0
    name: str = ""

    def __post_init__(self):
        tag = f"hole {self.name!r}: " if self.name else "hole: "
        p = check_array(self.point, tag + "point")
        if p.shape != (3,):
            raise InputError(f"{tag}point: expected 3 numbers, got shape {p.shape}")
        object.__setattr__(self, "point", p)
        if self.axis is not None:
            a = check_array(self.axis, tag + "axis")
            if a.shape != (3,):
                raise InputError(f"{tag}axis: expected 3 numbers, got shape {a.shape}")
            nrm = np.linalg.norm(a)
            if nrm < 1e-9:
                raise InputError(f"{tag}axis: expected a non-zero direction, got {a.tolist()}")
            object.__setattr__(self, "axis", a / nrm)
        for k in ("thrust", "torque"):
            v = getattr(self, k)
            if not isinstance(v, (int, float, np.floating)) or isinstance(v, bool) or not np.isfinite(v):
                raise InputError(f"{tag}{k}: expected a finite number, got {v!r}")
            object.__setattr__(self, k, float(v))
        if self.thrust < 0:
            raise InputError(f"{tag}thrust: expected a force ≥ 0 N (it pushes the tool back along "
                             f"the axis), got {self.thrust}")
        if self.thrust > MAX_LOAD or abs(self.torque) > MAX_LOAD:
            raise InputError(f"{tag}thrust/torque: expected at most {MAX_LOAD:g} N (N·m), got "
                             f"{self.thrust:g} N, {self.torque:g} N·m")
        if np.abs(p).max() > MAX_REACH:
            raise InputError(f"{tag}point: {p.tolist()} is more than {MAX_REACH:g} m from the origin; not a cell")

    def wrench(self, d) -> np.ndarray:
        """Load on the tool for tool axis ``d (..., 3)``: ``(..., 6)`` [N, N·m]."""
        d = np.asarray(d, float)
        return np.concatenate([-self.thrust * d, -self.torque * d], axis=-1)

    def to_dict(self) -> dict:
        return {"name": self.name, "point": self.point, "axis": self.axis, "thrust_N": self.thrust,
                "torque_Nm": self.torque}


@dataclass(frozen=True, eq=False)
class PostureResult:
    """The planned posture of one hole.

    status : :class:`~stiffpose.status.Status` (OPTIMAL or INFEASIBLE); reason : why not (out of reach,
    outside the joint limits, only singular, only colliding) or "";
    q : (6,) [rad]; objective [m]; deflection : (6,) [m, rad] predicted TCP
    twist; clearance [m] exact, between the closest pair ``closest`` =
    (moving body, obstacle) — every body that moves (link_1 … link_6, the
    tool) is held to the cell's clearance; margins : dict; branch : int (name in
    branch_name); gamma [rad]; axis : (3,) the tool axis used; tilt_deg;
    baselines : {"fixed_gamma": objective or None, "coarse_20deg": …};
    refined : IPOPT improved the sampled answer; refine_status; candidates :
    sampled (direction, branch) pairs that were feasible before collisions.
    """

    status: Status
    reason: str
    hole: Hole
    objective_name: str
    q: np.ndarray | None = None
    objective: float | None = None
    deflection: np.ndarray | None = None
    clearance: float | None = None
    closest: tuple = ()
    margins: dict = field(default_factory=dict)
    branch: int = -1
    branch_name: str = ""
    gamma: float | None = None
    axis: np.ndarray | None = None
    tilt_deg: float = 0.0
    baselines: dict = field(default_factory=dict)
    refined: bool = False
    refine_status: str = ""
    candidates: int = 0

    def gain(self, baseline: str) -> float | None:
        """Relative reduction of the objective against a baseline (0.2 = 20 % less deflection)."""
        b = self.baselines.get(baseline)
        if b is None or self.objective is None or b <= 0:
            return None
        return 1.0 - self.objective / b

    def to_dict(self) -> dict:
        return {"hole": self.hole.to_dict(), "status": self.status.value, "reason": self.reason,
                "objective_name": self.objective_name, "objective_m": self.objective, "q": self.q,
                "deflection": self.deflection, "clearance_m": self.clearance,
                "closest_pair": {"body": self.closest[0], "obstacle": self.closest[1]} if self.closest else None,
                "margins": self.margins,
                "branch": self.branch, "branch_name": self.branch_name,
                "gamma_deg": None if self.gamma is None else float(np.rad2deg(self.gamma)),
                "axis": self.axis, "tilt_deg": self.tilt_deg, "baselines_m": self.baselines,
                "gain_vs_fixed_gamma": self.gain("fixed_gamma"),
                "gain_vs_coarse_20deg": self.gain("coarse_20deg"),
                "refined": self.refined, "refine_status": self.refine_status}


# --------------------------------------------------------------------------- directions
def _frames(dirs: np.ndarray) -> np.ndarray:
    """R(α, β, 0) for each tool direction ``(D, 3)`` (α = 0 when vertical)."""
    beta = np.arcsin(np.clip(dirs[:, 2], -1.0, 1.0))
    horiz = np.hypot(dirs[:, 0], dirs[:, 1])
    alpha = np.where(horiz < 1e-12, 0.0, np.arctan2(dirs[:, 1], dirs[:, 0]))
    return abg_to_matrix(alpha, beta, 0.0)


def _cone(n: np.ndarray, tilt: float, rings: int = 3, per_ring: int = 12) -> np.ndarray:
    """The axis plus rings of directions at up to ``tilt`` [rad] from it."""
    R = _frames(n[None])[0]
    out = [n]
    for k in range(1, rings + 1):
        t = tilt * k / rings
        for a in np.linspace(0, 2 * np.pi, per_ring * k, endpoint=False):
            v = np.array([np.sin(t) * np.cos(a), np.sin(t) * np.sin(a), np.cos(t)])
            out.append(R @ v)
    return np.array(out)


# --------------------------------------------------------------------------- the planner
class _Search:
    """Shared state of one hole's search: candidates, memoised collision answers."""

    def __init__(self, scene, hole, dirs, gam0, objective):
        self.scene, self.hole, self.objective = scene, hole, objective
        self.robot = scene.robot
        self.dirs = dirs
        self.R0 = _frames(dirs)
        self.gam0 = gam0
        self.cs = scene.collision()
        self.on_axis = on_axis_tool(self.robot)
        R = self.R0[:, None] @ rot_z(gam0)[None]                            # (D, G, 3, 3)
        T = transform(R, np.broadcast_to(hole.point, R.shape[:-2] + (3,)))
        q, valid, br = self.robot.ik_candidates(T.reshape(-1, 4, 4))
        D, G, S = len(dirs), len(gam0), valid.shape[-1]
        self.S = S
        self.q = q.reshape(D, G, S, -1)
        self.valid = valid.reshape(D, G, S)
        self.branch = np.asarray(br).reshape(D, G, S)
        feas = self.valid.copy()
        if feas.any():
            feas[feas] = within_margins(self.robot, self.q[feas], scene.singularity)
        self.feas = feas
        self.obj = np.full((D, G, S), np.inf)
        if feas.any():
            d_all = np.broadcast_to(dirs[:, None, None, :], (D, G, S, 3))[feas]
            self.obj[feas] = predicted_objective(self.robot, self.q[feas], d_all, self.hole.wrench(d_all),
                                                 objective)[0]
        self._memo: dict = {}

    def _arm_bounds(self, d: int, s: int):
        """Sphere bounds of the sampled posture (d, γ0, s); computed in batches of the next
        candidates in objective order, so a search that stops early pays for few."""
        if not hasattr(self, "_lb_cache"):
            idx = np.argwhere(self.feas[:, 0, :])
            o = self.obj[idx[:, 0], 0, idx[:, 1]]
            self._lb_queue = [tuple(map(int, idx[k])) for k in np.argsort(o, kind="stable")]
            self._lb_cache = {}
        if (d, s) not in self._lb_cache:
            batch = [(d, s)] + [g for g in self._lb_queue if g not in self._lb_cache and g != (d, s)][:63]
            qs = np.array([self.q[a, 0, b] for a, b in batch])
            lo, ls = self.cs.lower_bounds(qs)
            for k, g in enumerate(batch):
                self._lb_cache[g] = (lo[k], ls[k])
        return self._lb_cache[(d, s)]

    def postures(self, d: int, s: int, gammas: np.ndarray):
        """In-limit, margin-feasible postures of branch slot ``s`` at direction ``d`` for γ values."""
        R = self.R0[d] @ rot_z(gammas)
        T = transform(R, np.broadcast_to(self.hole.point, (len(gammas), 3)))
        q, valid, _ = self.robot.ik_candidates(T)
        q, ok = q[:, s], valid[:, s]
        if ok.any():
            ok[ok] = within_margins(self.robot, q[ok], self.scene.singularity)
        return q, ok

    def free(self, d: int, s: int, gammas: np.ndarray):
        """First collision-free posture over ``gammas`` (in the given order), or None.

        With the TCP on the J6 axis, γ turns only J6: link_1 … link_5 stand
        still, so their pairs are checked once per (direction, branch) and only
        link_6 and the tool per γ.
        """
        arm_key = (d, s, "arm")
        if self._memo.get(arm_key) is False:
            return None
        todo = []
        for g in gammas:
            key = (d, s, round(float(g), 9))
            if key in self._memo:
                if self._memo[key] is not None:
                    return self._memo[key]
                continue
            todo.append(g)
        todo = np.asarray(todo, float)
        split = self.on_axis
        if split and arm_key not in self._memo and len(todo) and self.feas[d, 0, s]:
            # the arm (link_1 … link_5) is the same for every γ: one check of the sampled
            # γ = 0 posture decides the group (its sphere bounds come from one batched call)
            lo1, ls1 = self._arm_bounds(d, s)
            self._memo[arm_key] = self.cs.feasible(self.q[d, 0, s], (lo1, ls1), part="arm")
            if not self._memo[arm_key]:
                return None
        for a in range(0, len(todo), _LB_CHUNK):
            gg = todo[a:a + _LB_CHUNK]
            q, ok = self.postures(d, s, gg)
            idx = np.flatnonzero(ok)
            if idx.size:
                lo, ls = self.cs.lower_bounds(q[idx])
            for j, g in enumerate(gg):
                key = (d, s, round(float(g), 9))
                if not ok[j]:
                    self._memo[key] = None
                    continue
                r = int(np.searchsorted(idx, j))
                lb = (lo[r], ls[r])
                if split and arm_key not in self._memo:
                    self._memo[arm_key] = self.cs.feasible(q[j], lb, part="arm")
                    if not self._memo[arm_key]:
                        return None
                if self.cs.feasible(q[j], lb, part="wrist" if split else "all"):
                    self._memo[key] = (q[j], float(g))
                    return self._memo[key]
                self._memo[key] = None
        return None


def _seeds(sr, free_at, k: int) -> list:
    """Starts for the local refinement: sampled local minima of the objective over the direction
    neighbourhood graph, one list over all branch slots, best first, collision-free (k at most).

    Returns ``[(objective, d, s, q), …]``.  The deflection over the sphere of tool directions
    has narrow valleys (the load line through joint axes), so refining only the best sample
    misses the optimum; every basin with a sampled minimum gets its own start.
    """
    obj = sr.obj.min(axis=1)                                   # (D, S): best γ per direction, branch
    D = len(sr.dirs)
    if D < 2:
        return []
    from scipy.spatial import cKDTree
    _, nb = cKDTree(sr.dirs).query(sr.dirs, k=min(9, D))
    is_min = np.isfinite(obj) & (obj <= obj[nb].min(axis=1))
    cand = np.argwhere(is_min)
    out = []
    for d, s in cand[np.argsort(obj[is_min], kind="stable")]:
        hit = free_at(d, s)
        if hit is not None:
            out.append((hit[0], int(d), int(s), hit[1]))
            if len(out) >= k:
                break
    return out


def _order(obj: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Flat candidate order: objective first (ties within 1e-9 relative — e.g. the
    wrist-flip twins — count as equal), then the least joint travel from q = 0."""
    finite = np.isfinite(obj)
    ref = obj[finite].min() if finite.any() else 1.0
    key = np.where(finite, np.round(obj / max(ref, 1e-300), 9), np.inf)
    travel = np.where(finite, np.nan_to_num(np.abs(q), nan=1e9).sum(-1), np.inf)
    return np.lexsort((travel.ravel(), key.ravel()))


def _gamma_order(step_deg: float, allowed=None) -> np.ndarray:
    """γ values at ``step_deg``, ordered by |γ| (0, +s, −s, +2s, …)."""
    n = int(round(180.0 / step_deg))
    k = np.arange(1, n + 1)
    vals = np.concatenate([[0.0], np.ravel(np.stack([k, -k], 1))]) * step_deg
    vals = vals[(vals > -180.0 - 1e-9) & (vals <= 180.0 + 1e-9)]
    vals = vals[~np.isclose(vals, -180.0)]
    if allowed is not None:
        vals = vals[np.isclose(np.mod(vals, allowed), 0) | np.isclose(np.mod(vals, allowed), allowed)]
    return np.deg2rad(vals)


def _verify(scene, hole, q, d_target, cos_tilt):
    """Exact checks of a final posture: FK on the hole, axis in the cone, limits, margins, meshes."""
    r = scene.robot
    T = r.fk(q)
    if np.linalg.norm(T[:3, 3] - hole.point) > 1e-9:
        return None
    d = T[:3, 2]
    if d_target is not None and float(d @ d_target) < cos_tilt - 1e-12:
        return None
    if not r.within_limits(q):
        return None
    if not within_margins(r, q, scene.singularity):
        return None
    w_, s_, e_ = joint_margins(r, q)
    rep = scene.collision().report(q)
    if not rep.ok:
        return None
    return T, rep, (w_, s_, e_)


def _branch_of(robot, q) -> int:
    """The OPW branch of posture ``q`` (−1 if none matches)."""
    qc, v, br = robot.ik_candidates(robot.fk(q))
    diff = np.abs(np.angle(np.exp(1j * (qc - q)))).max(axis=-1)
    diff = np.where(v, diff, np.inf)
    i = int(np.argmin(diff))
    return int(br[i]) if diff[i] < 1e-6 else -1


def _reason(scene, hole, dirs) -> str:
    """Name what failed for an infeasible hole."""
    r = scene.robot
    R = _frames(dirs)[:, None] @ rot_z(np.deg2rad(np.arange(0, 360, 30.0)))[None]
    T = transform(R, np.broadcast_to(hole.point, R.shape[:-2] + (3,))).reshape(-1, 4, 4)
    wide = replace(r, lower=np.full(r.n, -1e3), upper=np.full(r.n, 1e3)) if r.opw is not None else r
    if not wide.ik_candidates(T)[1].any():
        return "out of reach"
    q, v, _ = r.ik_candidates(T)
    if not v.any():
        return "outside the joint limits"
    if not within_margins(r, q[v], scene.singularity).any():
        return "only singular (every in-limit posture violates a singularity margin)"
    return "only colliding (every feasible posture violates the clearance or self-collides)"


def plan_posture(scene, hole: Hole, objective: str = "norm", tilt_deg: float = 0.0,
                 gamma_step_deg: float = GAMMA_STEP, refine: bool = True,
                 direction_step_deg: float = 10.0, baselines: bool = True) -> PostureResult:
    """Plan the least-deflection drilling posture for one hole.

    Parameters
    ----------
    scene : Scenario
    hole : Hole
    objective : "norm" (‖δp‖), "lateral" (δp ⟂ axis) or "worst_case" (F · σ_max of C_tt)
    tilt_deg : tolerance cone around the hole axis [deg]
    gamma_step_deg : γ step of the clearance search [deg]
    refine : run the CasADi/IPOPT refinement where it can change the objective
    direction_step_deg : (α, β) grid step when the hole has no axis
    baselines : also compute the two baselines (False for inner loops such as placement)

    Examples
    --------
    >>> import stiffpose as sp
    >>> s = sp.load_scenario(sp.data_root() / "scenarios/cells/m10ia_drilling_cell.toml")
    >>> r = sp.plan_posture(s, sp.Hole([0.75, -0.2, 0.55], [0, 0, -1], thrust=250.0, torque=3.0))
    >>> r.status.value, r.objective < r.baselines["coarse_20deg"] * 1.0000001
    ('optimal', True)
    """
    if objective not in OBJECTIVES:
        raise InputError(f"objective: expected one of {', '.join(OBJECTIVES)}, got {objective!r}")
    if not isinstance(tilt_deg, (int, float)) or not np.isfinite(tilt_deg) or not 0 <= tilt_deg < 90:
        raise InputError(f"tilt_deg: expected an angle in [0, 90) degrees, got {tilt_deg!r}")
    if not 0 < gamma_step_deg <= 45:
        raise InputError(f"gamma_step_deg: expected a step in (0, 45] degrees, got {gamma_step_deg}")
    robot = scene.robot
    tilt = np.deg2rad(tilt_deg)
    if hole.axis is not None:
        n_ref = hole.axis
        dirs = _cone(hole.axis, tilt) if tilt > 0 else hole.axis[None]
        cos_tilt = np.cos(tilt)
    else:
        n_ref = np.array([0.0, 0.0, -1.0])
        nd = max(12, int(round(4 * np.pi / np.deg2rad(direction_step_deg) ** 2)))
        dirs = np.concatenate([n_ref[None], sphere_directions(nd)])
        cos_tilt = -1.0
    on_axis = on_axis_tool(robot)
    gam0 = np.zeros(1) if on_axis else _gamma_order(gamma_step_deg)
    sr = _Search(scene, hole, dirs, gam0, objective)
    fine = _gamma_order(gamma_step_deg)
    coarse = _gamma_order(20.0)

    def best_free(d_sel, gam_filter=None):
        """Best collision-free candidate over directions ``d_sel``; (obj, d, s, q, γ) or None."""
        D, G, S = sr.obj.shape
        o = sr.obj[d_sel]
        if on_axis:
            # one objective per (direction, branch); γ searched for clearance only
            flat = o[:, 0, :]
            order = _order(flat, sr.q[d_sel][:, 0])
            for idx in order:
                di, s = np.unravel_index(idx, flat.shape)
                if not np.isfinite(flat[di, s]):
                    break
                gl = fine if gam_filter is None else gam_filter
                hit = sr.free(int(d_sel[di]), int(s), gl)
                if hit is not None:
                    return float(flat[di, s]), int(d_sel[di]), int(s), hit[0], hit[1]
            return None
        # off-axis TCP: the objective depends on γ; candidates in objective order
        gmask = np.ones(G, bool) if gam_filter is None else np.isin(np.round(sr.gam0, 9), np.round(gam_filter, 9))
        oo = np.where(gmask[None, :, None], o, np.inf)
        order = _order(oo, sr.q[d_sel])
        for idx in order:
            di, g, s = np.unravel_index(idx, oo.shape)
            if not np.isfinite(oo[di, g, s]):
                break
            hit = sr.free(int(d_sel[di]), int(s), np.array([sr.gam0[g]]))
            if hit is not None:
                return float(oo[di, g, s]), int(d_sel[di]), int(s), hit[0], hit[1]
        return None

    def best_free_at(d, s_):
        """Collision-free sampled posture of direction d, branch slot s_ (best γ), or None."""
        if on_axis:
            hit = sr.free(int(d), int(s_), fine)
            return None if hit is None else (float(sr.obj[d, 0, s_]), hit[0])
        for g_ in np.argsort(sr.obj[d, :, s_]):
            if not np.isfinite(sr.obj[d, g_, s_]):
                return None
            hit = sr.free(int(d), int(s_), np.array([sr.gam0[g_]]))
            if hit is not None:
                return float(sr.obj[d, g_, s_]), hit[0]
        return None

    all_d = np.arange(len(dirs))
    best = best_free(all_d)
    ref = np.array([0])      # the exact axis (or straight down) is direction 0
    if baselines:
        base_fixed = best_free(ref, np.zeros(1))
        base_coarse = best_free(ref, coarse)
        baselines = {"fixed_gamma": None if base_fixed is None else base_fixed[0],
                     "coarse_20deg": None if base_coarse is None else base_coarse[0]}
    else:
        baselines = {}
    n_cand = int(sr.feas.any(axis=1).sum())
    if best is None:
        return PostureResult(Status.INFEASIBLE, _reason(scene, hole, dirs), hole, objective, baselines=baselines,
                             tilt_deg=float(tilt_deg), candidates=n_cand)
    obj, di, s, q, g = best
    refined, rstatus = False, ""
    can_improve = (tilt > 0) or hole.axis is None or not on_axis
    if refine and can_improve:
        from stiffpose.planning.refine import refine as ipopt
        axis_t = n_ref if hole.axis is not None else np.zeros(3)
        ct = cos_tilt if hole.axis is not None else -1.0
        starts = [(obj, di, s, q)] + [st for st in _seeds(sr, best_free_at, REFINE_STARTS) if st[1:3] != (di, s)]
        for o0, d0, s0, q0 in starts[:REFINE_STARTS]:
            qr, st = ipopt(robot, q0, hole.point, axis_t, ct, hole.thrust, hole.torque, objective,
                           scene.singularity)
            if qr is None:
                rstatus = rstatus or st
                continue
            qr = np.clip(qr, robot.lower, robot.upper)
            chk = _verify(scene, hole, qr, n_ref if hole.axis is not None else None, cos_tilt)
            if chk is None or _branch_of(robot, qr) != int(sr.branch[d0, 0, s0]):
                continue
            d_r = chk[0][:3, 2]
            o_r = float(predicted_objective(robot, qr, d_r, hole.wrench(d_r), objective)[0])
            if o_r < obj * (1 - 1e-9):
                q, obj, di, s, refined, rstatus = qr, o_r, d0, s0, True, st
    chk = _verify(scene, hole, q, n_ref if hole.axis is not None else None, cos_tilt)
    if chk is None:  # pragma: no cover - the exact filters above make this unreachable
        return PostureResult(Status.INFEASIBLE, "the best candidate failed exact verification", hole, objective,
                             baselines=baselines, tilt_deg=float(tilt_deg), candidates=n_cand)
    T, rep, (w_, s_, e_) = chk
    d = T[:3, 2]
    obj, dt = predicted_objective(robot, q, d, hole.wrench(d), objective)
    obj = float(obj)
    br = int(sr.branch[di, 0, s])
    return PostureResult(
        Status.OPTIMAL, "", hole, objective, q=q, objective=obj, deflection=dt, clearance=rep.clearance,
        closest=tuple(rep.closest),
        margins={"wrist_deg": float(np.rad2deg(np.arcsin(min(1.0, w_)))), "shoulder_m": float(s_),
                 "elbow_deg": float(np.rad2deg(e_)), "self_distance_m": rep.self_distance,
                 "self_pair": list(rep.self_pair),
                 "closest_obstacle": list(rep.closest)},     # kept for old readers; see closest_pair
        branch=br, branch_name=BRANCH_NAMES[br] if br >= 0 else "numeric",
        gamma=float(matrix_to_abg(T[:3, :3])[2]), axis=d,
        tilt_deg=float(np.rad2deg(np.arccos(np.clip(d @ n_ref, -1, 1)))) if hole.axis is not None else 0.0,
        baselines=baselines, refined=refined, refine_status=rstatus, candidates=n_cand)


def plan_postures(scene, holes, objective: str = "norm", tilt_deg: float = 0.0, progress: bool = False,
                  **kw) -> list[PostureResult]:
    """:func:`plan_posture` for every hole, in order (with an optional progress bar).

    >>> import stiffpose as sp
    >>> s = sp.load_scenario(sp.data_root() / "scenarios/cells/m10ia_drilling_cell.toml")
    >>> rs = plan_postures(s, [Hole([0.75, y, 0.55], [0, 0, -1]) for y in (-0.3, -0.1)])
    >>> [r.status.value for r in rs]
    ['optimal', 'optimal']
    """
    holes = list(holes)
    it = holes
    if progress and len(holes) > 1:
        from rich.progress import track
        it = track(holes, description="planning postures")
    return [plan_posture(scene, h, objective, tilt_deg, **kw) for h in it]
