"""The sampled search behind the posture planner: the tilt cone, the (direction, branch, γ) search
over the sampled candidates (planning/candidates.py) with its collision filter, and the refinement
seeds."""

from __future__ import annotations

import numpy as np

from stiffpose.analysis.objectives import on_axis_tool
from stiffpose.analysis.singularity import within_margins
from stiffpose.collision.core import core_hits_arm
from stiffpose.collision.envelope import turn_bounds
from stiffpose.frames import rot_z, transform
from stiffpose.kinematics import follow, nearest_winding
from stiffpose.planning.candidates import sample, screen

#: γ search step for clearance [deg]
GAMMA_STEP = 2.5
#: collision lower bounds are computed for this many γ values at a time
LB_CHUNK = 16
#: :func:`free_postures` computes sphere bounds for this many postures at a time (larger batches are
#: slower: their arrays leave the cache)
LB_ROWS = 256
#: local refinements (IPOPT) per hole with a tilt cone, a free axis or an off-axis TCP
REFINE_STARTS = 8
#: candidates per hole whose sphere bounds :meth:`Search.fixed_axis` computes up front
FIRST_BOUNDS = 3
#: numerical IK: the largest γ step [rad] over which a posture is followed (:meth:`Search.postures`)
FOLLOW_STEP = np.deg2rad(5.0)


# --------------------------------------------------------------------------- the planner
class Search:
    """The collision stage (``first_free``) of one hole's :class:`~stiffpose.planning.candidates.CandidateSet`
    ``cands`` (sampled and screened): the best collision-free candidate in objective order, with the
    collision answers memoised (a γ turn or a direction asked for again is not checked again)."""

    def __init__(self, scene, hole, cands):
        self.scene, self.hole, self.cands = scene, hole, cands
        self.robot = scene.robot
        self.dirs, self.gam0 = cands.dirs, cands.gammas
        self.cs = scene.collision()
        self.on_axis = on_axis_tool(self.robot)
        self.R0, self.q, self.valid, self.branch = cands.R0, cands.q, cands.valid, cands.branch
        self.blocked, self.feas, self.obj = cands.blocked, cands.feasible, cands.objective
        self.S = self.valid.shape[-1]
        self._memo: dict = {}
        self._lb_cache: dict = {}            # (d, s) → (sphere bounds, body poses) of the sampled posture
        self._lb_queue = None

    @classmethod
    def fixed_axis(cls, scene, holes, objective) -> list[Search]:
        """One search per hole along its own axis (no tilt; every hole has an axis), all sampled and
        screened in one pass — γ sampled at 0 only, so for a TCP on J6's axis."""
        dirs = np.stack([h.axis for h in holes])[:, None]
        gam0 = np.zeros(1)
        pts = np.stack([h.point for h in holes])
        sets = screen(scene, sample(scene, pts, dirs, gam0), holes, objective)
        out = [cls(scene, h, c) for h, c in zip(holes, sets)]
        # the sphere bounds of the best FIRST_BOUNDS feasible candidates of every hole, in one call
        # (most holes need no more; the rest come in the hole's own batch when asked)
        idx = []
        for k, sr in enumerate(out):
            feas = np.flatnonzero(sr.feas[0, 0])
            idx += [(k, int(s)) for s in feas[np.argsort(sr.obj[0, 0, feas], kind="stable")][:FIRST_BOUNDS]]
        if idx:
            cs = scene.collision()
            Q = np.array([out[k].q[0, 0, s] for k, s in idx])
            P = cs.body_poses(Q)
            lo, ls = cs.lower_bounds(Q, poses=P)
            for m, (k, s) in enumerate(idx):
                out[k]._lb_cache[(0, s)] = ((lo[m], ls[m]), P[m])
        return out

    def _arm_bounds(self, d: int, s: int):
        """Sphere bounds and body poses of the sampled posture (d, γ0, s): ``((obstacle, self), poses)``;
        computed in batches of the next candidates in objective order, so a search that stops early
        pays for few."""
        if (d, s) not in self._lb_cache:
            if self._lb_queue is None:
                idx = np.argwhere(self.feas[:, 0, :])
                o = self.obj[idx[:, 0], 0, idx[:, 1]]
                self._lb_queue = [tuple(map(int, idx[k])) for k in np.argsort(o, kind="stable")]
            batch = [(d, s)] + [g for g in self._lb_queue if g not in self._lb_cache and g != (d, s)][:63]
            qs = np.array([self.q[a, 0, b] for a, b in batch])
            P = self.cs.body_poses(qs)
            lo, ls = self.cs.lower_bounds(qs, poses=P)
            for k, g in enumerate(batch):
                self._lb_cache[g] = ((lo[k], ls[k]), P[k])
        return self._lb_cache[(d, s)]

    def _T(self, d: int, gamma: float) -> np.ndarray:
        """The tool frame of direction ``d`` turned by ``gamma`` [rad] about its axis, at the hole."""
        return self.cands.frames(d, [gamma])[0]

    def _arm_clear(self, d: int, q, lb, gamma: float, poses=None) -> bool:
        """The arm (link_1 … link_5) of posture ``q`` at direction ``d``, turn ``gamma``, is clear — its
        pairs (sphere bounds ``lb``) and the tool's axis core against it (collision.core); with the
        TCP on J6's axis this holds for every γ of the (direction, branch).  ``poses``: q's body poses."""
        poses = self.cs.body_poses(q) if poses is None else poses
        return (self.cs.feasible(q, lb, part="arm", poses=poses)
                and core_hits_arm(self.cs, q, self._T(d, gamma), poses) is None)

    def postures(self, d: int, s: int, gammas: np.ndarray):
        """In-limit, margin-feasible postures of branch slot ``s`` at direction ``d`` for γ values."""
        if self.robot.opw is None:
            q, ok = self._followed(d, s, np.asarray(gammas, float))
        else:
            R = self.R0[d] @ rot_z(gammas)
            T = transform(R, np.broadcast_to(self.hole.point, (len(gammas), 3)))
            q, valid, _ = self.robot.ik_candidates(T)
            q, ok = q[:, s], valid[:, s]
        if ok.any():
            ok[ok] = within_margins(self.robot, q[ok], self.scene.singularity)
        return q, ok

    def _followed(self, d: int, s: int, gammas: np.ndarray):
        """Numerical IK: slot s of another γ is not the same solution, so the posture of slot ``s`` at
        γ is the sampled one (γ in ``gam0``) or followed from the nearest sampled γ in steps of at most
        :data:`FOLLOW_STEP` (:func:`~stiffpose.kinematics.follow`; each γ's posture kept)."""
        r = self.robot
        out = np.full((len(gammas), r.n), np.nan)
        ok = np.zeros(len(gammas), dtype=bool)
        seen = self._memo.setdefault(("followed", d, s), {})
        for j, g in enumerate(gammas):
            dist = np.abs(np.angle(np.exp(1j * (self.gam0 - g))))
            roots = np.flatnonzero(self.valid[d, :, s])
            if not roots.size:
                break
            k = int(roots[np.argmin(dist[roots])])
            if dist[k] < 1e-9:
                out[j], ok[j] = self.q[d, k, s], True
                continue
            known = seen.setdefault(k, {0.0: self.q[d, k, s]})             # offsets from gam0[k] → q
            off = float(np.angle(np.exp(1j * (g - self.gam0[k]))))
            start = min(known, key=lambda o: abs(o - off))
            if known[start] is None:
                continue
            m = max(1, int(np.ceil(abs(off - start) / FOLLOW_STEP - 1e-9)))
            offs = start + (off - start) * np.arange(1, m + 1) / m
            T = transform(self.R0[d] @ rot_z(self.gam0[k] + offs), np.broadcast_to(self.hole.point, (m, 3)))
            qs, good = follow(r.chain, known[start][None], T[None], max_step=4 * FOLLOW_STEP)
            for o, qq, gd in zip(offs, qs[0], good[0]):
                known[float(o)] = qq if gd else None
            if good[0, -1]:
                out[j], ok[j] = nearest_winding(qs[0, -1], True, r.lower, r.upper)
        return out, ok

    def first_free(self, d_sel: np.ndarray, gammas: np.ndarray, limit: float = np.inf):
        """Best collision-free candidate over directions ``d_sel`` with the TCP on J6's axis (one
        objective per direction and branch, γ over ``gammas`` for clearance only), candidates in
        :func:`objective_order`: ``(objective, d, s, q, γ)`` or None.  ``limit``: candidates whose
        objective is at least this are not checked (None then says: none below it is free)."""
        flat = self.obj[d_sel][:, 0, :]
        for idx in objective_order(flat, self.q[d_sel][:, 0]):
            di, s = np.unravel_index(idx, flat.shape)
            if not np.isfinite(flat[di, s]) or flat[di, s] >= limit:
                break
            hit = self.free(int(d_sel[di]), int(s), gammas)
            if hit is not None:
                return float(flat[di, s]), int(d_sel[di]), int(s), hit[0], hit[1]
        return None

    def free(self, d: int, s: int, gammas: np.ndarray):
        """First collision-free posture over ``gammas`` (in the given order), or None.

        With the TCP on the J6 axis, γ turns only J6: link_1 … link_5 stand
        still, so their pairs are checked once per (direction, branch) and only
        link_6 and the tool per γ.
        """
        arm_key = (d, s, "arm")
        if self._memo.get(arm_key) is False:
            return None
        split = self.on_axis
        if split and arm_key not in self._memo and self.feas[d, 0, s]:
            # the arm (link_1 … link_5) is the same for every γ: one check of the sampled
            # γ = 0 posture decides the group (its sphere bounds come from one batched call);
            # so does the tool's axis core against the arm (collision.core)
            lb, poses = self._arm_bounds(d, s)
            self._memo[arm_key] = self._arm_clear(d, self.q[d, 0, s], lb, 0.0, poses)
            if not self._memo[arm_key]:
                return None
        seen = self._memo.setdefault((d, s), {})        # γ (rounded) → posture or None, this (d, s)
        keys = np.round(np.asarray(gammas, float), 9).tolist()
        todo = []
        for g, key in zip(gammas, keys):
            if key in seen:
                if seen[key] is not None:
                    return seen[key]
                continue
            todo.append(g)
        todo = np.asarray(todo, float)
        if split and len(todo) and todo[0] == self.gam0[0] and self.feas[d, 0, s] and self._memo.get(arm_key):
            # the sampled posture is this γ's own (same frame, same IK): its sphere bounds are known
            # and its arm is clear, only the wrist is left to check
            key = round(float(todo[0]), 9)
            q0 = self.q[d, 0, s].copy()
            lb, poses = self._arm_bounds(d, s)
            seen[key] = (q0, float(todo[0])) if self.cs.feasible(q0, lb, part="wrist", poses=poses) else None
            if seen[key] is not None:
                return seen[key]
            todo = todo[1:]
        a, size = 0, 1                       # the first γ alone (it usually clears), then chunks
        while a < len(todo):
            gg = todo[a:a + size]
            a, size = a + size, LB_CHUNK
            q, ok = self.postures(d, s, gg)
            idx = np.flatnonzero(ok)
            if idx.size:
                lo, ls = self.cs.lower_bounds(q[idx])
            for j, (g, key) in enumerate(zip(gg, np.round(gg, 9).tolist())):
                if not ok[j]:
                    seen[key] = None
                    continue
                r = int(np.searchsorted(idx, j))
                lb = (lo[r], ls[r])
                if split and arm_key not in self._memo:
                    self._memo[arm_key] = self._arm_clear(d, q[j], lb, float(g))
                    if not self._memo[arm_key]:
                        return None
                if self.cs.feasible(q[j], lb, part="wrist" if split else "all"):
                    seen[key] = (q[j], float(g))
                    return seen[key]
                seen[key] = None
        return None


def free_postures(cs, q, skip=None, verdicts=None) -> np.ndarray:
    """The collision stage for a batch: ``(K,)`` bool, posture k of ``q (K, n)`` [rad] keeps the clearance
    and touches nothing (:meth:`~stiffpose.collision.scene.CollisionScene.feasible`, exact).

    Each physical posture is checked once: postures equal to 1e-9 rad after wrapping every joint into
    (−π, π] (the 2π windings of one posture: the same bodies in the same places) share one answer, and
    their pairs without the last body group (link_1 … link_5 of a 6-axis arm) are decided once per arm
    posture ``q[:-1]`` — the γ turns of a TCP on J6's axis share it — so that only the pairs of the last
    link and the tool are checked per posture, and those with a bound at every turn of J6 that clears
    them (:func:`~stiffpose.collision.envelope.turn_bounds`, measured once per arm posture) not even
    those.  Sphere bounds for all in one call.  ``skip (K,)`` bool:
    postures not to check (False in the answer: those verified already, or dropped anyway).
    ``verdicts``: a dict of the answers already known on this scene, by that key (filled here: a later
    batch of the same scene — a job's operator postures after its candidates — checks only the new ones).

    >>> import stiffpose as sp
    >>> s = sp.load_scenario(sp.data_root() / "scenarios/cells/m10ia_drilling_cell.toml")
    >>> q = np.array([[0.1, 0.3, -0.2, 0.0, -1.1, 0.4], [0.1, 0.3, -0.2, 0.0, -1.1, 0.4 - 2 * np.pi]])
    >>> free_postures(s.collision(), q).tolist(), free_postures(s.collision(), q, skip=[True, False]).tolist()
    ([True, True], [False, True])
    """
    q = np.asarray(q, float).reshape(-1, cs.robot.n)
    ok = np.zeros(len(q), dtype=bool)
    todo = np.flatnonzero(np.ones(len(q), bool) if skip is None else ~np.asarray(skip, bool))
    if not len(todo):
        return ok
    key = np.round(np.angle(np.exp(1j * q[todo])), 9) + 0.0                   # + 0.0: −0 and 0 alike
    _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    verdicts = {} if verdicts is None else verdicts
    kb = [key[f].tobytes() for f in first]
    free = np.array([verdicts.get(b, False) for b in kb], dtype=bool)
    new = np.array([b not in verdicts for b in kb], dtype=bool)
    rep = todo[first[new]]                                                    # one posture per new key
    if len(rep):
        P = cs.body_poses(q[rep])
        lo, ls = (np.concatenate(x) for x in zip(*[cs.lower_bounds(q[rep[a:a + LB_ROWS]], poses=P[a:a + LB_ROWS])
                                                    for a in range(0, len(rep), LB_ROWS)]))
        arm: dict = {}
        got = np.zeros(len(rep), dtype=bool)
        rk = key[first[new]]
        for m, i in enumerate(rep):
            lb = (lo[m], ls[m])
            ak = rk[m, :-1].tobytes()
            if ak not in arm:                # the arm, and the last link's pairs at every turn of J6
                arm[ak] = [cs.feasible(q[i], lb, part="arm", poses=P[m]), np.full(len(ls[m]), -np.inf),
                           np.zeros(len(ls[m]), bool)]
            clear, tb, done = arm[ak]
            if clear:
                want = ~(lb[1] > 0) & ~done                # measured once a group, for the pairs spheres miss
                if want.any():
                    arm[ak][1] = tb = np.maximum(tb, turn_bounds(cs, P[m], want))
                    done |= want
            got[m] = clear and cs.feasible(q[i], (lb[0], np.maximum(lb[1], tb)), part="wrist", poses=P[m])
        free[new] = got
        verdicts.update(zip([b for b, n in zip(kb, new) if n], got.tolist()))
    ok[todo] = free[np.ravel(inv)]
    return ok


def refine_seeds(sr, free_at, k: int) -> list:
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


def objective_order(obj: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Flat candidate order: objective first (ties within 1e-9 relative — e.g. the
    wrist-flip twins — count as equal), then the least joint travel from q = 0."""
    finite = np.isfinite(obj)
    ref = obj[finite].min() if finite.any() else 1.0
    key = np.where(finite, np.round(obj / max(ref, 1e-300), 9), np.inf)
    travel = np.where(finite, np.nan_to_num(np.abs(q), nan=1e9).sum(-1), np.inf)
    return np.lexsort((travel.ravel(), key.ravel()))
