"""Collision and clearance with python-fcl on trimesh meshes.

Bodies: the robot's link meshes placed by FK (base_link, link_1 … link_6),
the tool geometry on tool0 (counted with link_6), and the cell's obstacles.

* clearance: the minimum distance between every body that moves with a joint
  (link_1 … link_6 and the tool) and every obstacle; it must be ≥ the cell's
  clearance (the base does not move and is not held to it: a floor it stands
  on is an obstacle too);
* self-collision: bodies two or more apart in the chain base_link, link_1 …
  link_6 must not touch.

Three levels, each conservative, so the answer is that of the exact meshes:

1. spheres covering each body's convex hull slab by slab (numpy, batched over
   candidate postures) give a lower bound on every pair distance; a pair whose
   bound clears the threshold needs nothing more;
2. the convex hull (FCL GJK, a few µs) is a lower bound too;
3. only a pair whose hull distance is below the threshold is settled with the
   exact meshes (FCL BVH, ~100 µs) — unless one of the mesh's own vertices is
   already closer to a box than the clearance, which proves the failure
   (:meth:`CollisionScene.vertex_distance`, an upper bound: it never passes a pair).

No proxy ever declares a contact that the exact meshes would not have; the
exact meshes verify every returned answer (:meth:`CollisionScene.report`).
"""

from __future__ import annotations

import numpy as np

from stiffpose.collision import clearance, distance
from stiffpose.collision.distance import HULL_SLACK
from stiffpose.collision.envelope import turn_envelopes
from stiffpose.collision.geometry import ADJACENT, Body, fcl_transform, make_body
from stiffpose.collision.objects import ClearanceReport, LazyObjects
from stiffpose.collision.sweep import body_joints, sweep_radii

__all__ = ["CollisionScene"]


class CollisionScene:
    """Robot + tool + obstacles, with batched conservative filtering and exact checks."""

    def __init__(self, robot, tool=(), obstacles=(), clearance: float = 0.01, drill=None):
        self.robot = robot
        self.clearance = float(clearance)
        self.bodies: list[Body] = []
        for i, m in enumerate(robot.meshes):
            self.bodies.append(make_body(m.link, m.body, i, np.eye(4), mesh=m.path, scale=m.scale))
        for g in tool:
            self.bodies.append(make_body(g.name, robot.n, -1, g.T, g.size, g.mesh))
        self.self_pairs = [(i, j) for i in range(len(self.bodies)) for j in range(i + 1, len(self.bodies))
                           if abs(self.bodies[i].link - self.bodies[j].link) >= ADJACENT]
        # which pairs the last body group (link_6 and the tool, what J6 turns) takes part in
        self._wrist_s = np.array([robot.n in (self.bodies[i].link, self.bodies[j].link) for i, j in self.self_pairs],
                                 dtype=bool)
        # everything the batched queries need is built here, once: a scene is immutable
        # after construction and safe to query from several threads
        r = robot
        T_tool0 = r.chain.F[-1] @ r.T_last_flange
        self._frame_of = np.array([r.meshes[b.mesh_index].body if b.mesh_index >= 0 else r.n
                                   for b in self.bodies], dtype=int)
        self._place = np.stack([(r.meshes[b.mesh_index].T_body_mesh if b.mesh_index >= 0 else T_tool0)
                                @ b.T_local for b in self.bodies]) if self.bodies else np.zeros((0, 4, 4))
        self._prepare_spheres()
        self._sweep = sweep_radii(r.chain.F, self._frame_of, self._place, self.bodies)
        self._sweep.setflags(write=False)
        #: ``(B, n)`` bool, read-only: the joints that move each body (:func:`~stiffpose.collision.sweep.body_joints`)
        self.body_joints = body_joints(self._frame_of, r.n)
        #: the cylinders about the last joint's axis (:func:`~stiffpose.collision.envelope.turn_envelopes`)
        self.turn_envelopes = turn_envelopes(self.bodies, self._frame_of, self._place, self.self_pairs, r.n)
        from stiffpose.collision.core import core_cylinders
        from stiffpose.collision.drill import drill_core
        cores = core_cylinders(self, named=True)
        if drill is not None:                     # the drill bit in front of the surface (drill: radius, length),
            cores.insert(0, drill_core(*drill))   # first: it names a hole point inside an obstacle
        #: which core is the drill bit's (−1: none) — held only to its hole's host behind its entry
        self.drill_core = 0 if drill is not None else -1
        self.cores = tuple(c[:3] for c in cores)
        #: per core: the tool body it belongs to and the clearance it is held to (the drill bit's: 0)
        self.core_names = tuple(c[3] for c in cores)
        self.core_clearance = np.array([c[4] if len(c) > 4 else self.clearance for c in cores])
        self.core_clearance.setflags(write=False)
        self._set_static(obstacles)

    def with_obstacles(self, extra) -> "CollisionScene":
        """The same robot and tool with more obstacles (:class:`stiffpose.scenario.Geometry` in world):
        a new scene that shares this one's robot part (meshes, spheres, self pairs — nothing of it is
        rebuilt), e.g. for every candidate worktable of a placement search.

        >>> import stiffpose as sp
        >>> from stiffpose.scenario import Geometry
        >>> cs = sp.load_scenario(sp.data_root() / "scenarios/cells/m10ia_open_cell.toml").collision()
        >>> box = Geometry("box", np.eye(4), size=np.array([0.1, 0.1, 0.1]))
        >>> more = cs.with_obstacles([box])
        >>> len(more.static) - len(cs.static), more.bodies is cs.bodies
        (1, True)
        """
        import copy
        out = copy.copy(self)
        out._set_static(tuple(self.obstacles) + tuple(extra))
        return out

    def _set_static(self, obstacles) -> None:
        """The obstacle part of the scene (constructor and :meth:`with_obstacles` only)."""
        import fcl
        self.obstacles = tuple(obstacles)
        self.static = [make_body(g.name, -1, -1, g.T, g.size, g.mesh) for g in self.obstacles]
        self.static_objects = [fcl.CollisionObject(b.exact, fcl_transform(b.T_local)) for b in self.static]
        self._static_hull = [fcl.CollisionObject(b.hull, fcl_transform(b.T_local)) for b in self.static]
        moving = [i for i, b in enumerate(self.bodies) if b.link >= 1]
        self.obstacle_pairs = [(i, j) for i in moving for j in range(len(self.static))]
        self._wrist_o = np.array([self.bodies[i].link == self.robot.n for i, _ in self.obstacle_pairs], dtype=bool)
        # static sphere centres in world
        self._sc = [b.T_local[:3, :3] @ b.centres.T + b.T_local[:3, 3:4] for b in self.static]
        boxes = [j for j, s in enumerate(self.static) if s.box_half is not None]
        self._boxes = boxes
        self._box_R = np.stack([self.static[j].T_local[:3, :3] for j in boxes]) if boxes else np.zeros((0, 3, 3))
        self._box_t = np.stack([self.static[j].T_local[:3, 3] for j in boxes]) if boxes else np.zeros((0, 3))
        self._box_h = np.stack([self.static[j].box_half for j in boxes]) if boxes else np.zeros((0, 3))
        self._box_turned = np.array([not np.all(np.isin(r, (-1.0, 0.0, 1.0))) for r in self._box_R], bool)
        self._pair_o = np.array(self.obstacle_pairs, dtype=int).reshape(-1, 2)

    # ------------------------------------------------------------------ poses
    def body_poses(self, q) -> np.ndarray:
        """World poses of every robot/tool body, ``(..., 6) -> (..., B, 4, 4)``."""
        q = np.asarray(q, float)
        F = self.robot.body_frames(q)                                      # (..., n + 1, 4, 4)
        return F[..., self._frame_of, :, :] @ self._place

    def sweep_radii(self) -> np.ndarray:
        """``ρ (n,)`` [m] (read-only, computed once with the scene): no point of any moving body is
        farther than ρ_j from joint j's axis, in any posture.  So a joint-space segment of Δq moves no
        point more than ``Σ_j |Δq_j| ρ_j``.

        (:func:`~stiffpose.collision.sweep.sweep_radii`: the bound.)"""
        return self._sweep

    # ------------------------------------------------------------------ broad phase
    def _prepare_spheres(self):
        """Stacked sphere data of the moving bodies for the vectorised bounds (constructor only)."""
        ks = [len(b.radii) for b in self.bodies]
        self._seg = np.concatenate([[0], np.cumsum(ks)[:-1]])
        self._owner = np.repeat(np.arange(len(self.bodies)), ks)
        self._loc = np.concatenate([b.centres for b in self.bodies] or [np.zeros((0, 3))])   # (K, 3) local
        self._rad = np.concatenate([b.radii for b in self.bodies] or [np.zeros(0)])         # (K,)
        ia, ib, seg = [], [], []
        for i, j in self.self_pairs:
            a = self._seg[i] + np.arange(len(self.bodies[i].radii))
            b = self._seg[j] + np.arange(len(self.bodies[j].radii))
            seg.append(len(ia))
            A, Bm = np.meshgrid(a, b, indexing="ij")
            ia.extend(A.ravel())
            ib.extend(Bm.ravel())
        self._sa, self._sb = np.array(ia, int), np.array(ib, int)
        self._sseg = np.array(seg, int)

    def spheres(self, poses) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The covering spheres of the robot's bodies at ``poses (..., B, 4, 4)`` (:meth:`body_poses`):
        ``centres (..., K, 3)`` world [m], ``radii (K,)`` [m] and ``start (B,)``, where each body's run
        of spheres begins (body b owns ``start[b]`` up to the next start)."""
        Po = poses[..., self._owner, :, :]
        return (np.einsum("...kab,kb->...ka", Po[..., :3, :3], self._loc) + Po[..., :3, 3], self._rad,
                self._seg)

    def lower_bounds(self, q, poses=None) -> tuple[np.ndarray, np.ndarray]:
        """Sphere lower bounds on every pair distance for postures ``q (N, 6)`` (``poses``: their
        :meth:`body_poses` (N, B, 4, 4), when known).

        Returns ``(obstacle (N, P_o), self (N, P_s))`` [m]; the true distance of a
        pair is never below its bound.
        """
        if not self.bodies:                                              # nothing moves that has geometry
            n = len(np.asarray(q).reshape(-1, self.robot.n))
            return np.zeros((n, 0)), np.zeros((n, 0))
        P = self.body_poses(q) if poses is None else poses              # (N, B, 4, 4)
        N, B = P.shape[:2]
        # every body's spheres against every static body → per (body, static) minimum (boxes compiled)
        from stiffpose.collision.sphere_kernels import box_bounds, centres, pair_gaps
        C = np.empty((N, len(self._rad), 3))                             # spheres(P)'s centres, compiled
        centres(np.ascontiguousarray(P, float), self._owner, self._loc, C)
        per_body = np.empty((N, B, len(self.static)))                    # (N, B, S)
        if self._boxes:
            box_bounds(self, C, per_body)
        for j, s in enumerate(self.static):
            if s.box_half is None:
                dc = np.linalg.norm(C[:, :, None, :] - self._sc[j].T[None, None], axis=-1)
                d = (dc - s.radii[None, None, :]).min(axis=2) - self._rad[None, :]
                per_body[:, :, j] = np.minimum.reduceat(d, self._seg, axis=1)
        lb_o = per_body[:, self._pair_o[:, 0], self._pair_o[:, 1]] if len(self._pair_o) else np.zeros((N, 0))
        # self pairs: the least sphere–sphere gap of each listed pair
        lb_s = np.empty((N, len(self._sseg)))
        if len(self._sa):
            pair_gaps(C, self._rad, self._sa, self._sb, self._sseg, lb_s)
        else:
            lb_s = np.zeros((N, 0))
        return lb_o, lb_s

    def fixed_overlap(self, geometry) -> str | None:
        """Name of the first body that never moves (the robot base, a static obstacle) that
        ``geometry`` (a box or mesh :class:`stiffpose.scenario.Geometry` in world) overlaps, or None.

        >>> import stiffpose as sp
        >>> from stiffpose.scenario import Geometry
        >>> cs = sp.load_scenario(sp.robot.data_root() / "scenarios/cells/m10ia_open_cell.toml").collision()
        >>> cs.fixed_overlap(Geometry("box", np.eye(4), size=np.array([0.1, 0.1, 0.1])))
        'base_link'
        """
        import fcl
        g = make_body(geometry.name, -1, -1, geometry.T, geometry.size, geometry.mesh)
        obj = fcl.CollisionObject(g.exact, fcl_transform(g.T_local))
        poses = self.body_poses(np.zeros(self.robot.n))
        req = fcl.CollisionRequest
        for i, b in enumerate(self.bodies):
            if b.link == 0 and fcl.collide(fcl.CollisionObject(b.exact, fcl_transform(poses[i])), obj, req(),
                                           fcl.CollisionResult()):
                return b.name
        for s, so in zip(self.static, self.static_objects):
            if fcl.collide(so, obj, req(), fcl.CollisionResult()):
                return s.name
        return None

    # ------------------------------------------------------------------ narrow phase
    def objects(self, poses, kind: str):
        """FCL objects of the bodies at ``poses``, each built on first use (a check needs two or three)."""
        return LazyObjects(self.bodies, poses, kind)

    @staticmethod
    def distance(o1, o2) -> float:
        """FCL distance [m] of two collision objects, 0 when they touch or overlap."""
        import fcl
        d = fcl.distance(o1, o2, fcl.DistanceRequest(), fcl.DistanceResult())
        return max(float(d), 0.0) if d >= 0 else 0.0

    def pair_distance(self, i: int, j: int, static: bool, poses, objs, kind: str = "exact") -> float:
        """Distance [m] of body ``i`` to static body ``j`` (``static``) or to body ``j`` at ``poses``:
        two boxes exactly (:mod:`stiffpose.collision.boxes` — FCL's GJK box–box distance is off by
        millimetres at coplanar faces), anything else by FCL on ``objs``, the poses' objects of
        ``kind`` ("hull": convex hulls, a lower bound; "exact": the meshes; :meth:`objects`)."""
        a = self.bodies[i]
        other, To = (self.static[j], self.static[j].T_local) if static else (self.bodies[j], poses[j])
        if a.box_half is not None and other.box_half is not None:
            from stiffpose.collision.boxes import box_box
            return float(box_box(np.ascontiguousarray(poses[i], float), a.box_half,
                                 np.ascontiguousarray(To, float), other.box_half))
        ob = ((self._static_hull if kind == "hull" else self.static_objects)[j] if static else objs[j])
        return self.distance(objs[i], ob)

    def feasible(self, q, lb=None, part: str = "all", poses=None) -> bool:
        """Exact answer to "does posture ``q (6,)`` keep the clearance and not self-collide?".

        ``lb`` (its two rows of :meth:`lower_bounds`) skips pairs the spheres
        already clear; hull distances skip most of the rest.  ``part`` limits
        the check to the pairs without the last body group (``"arm"``: link_6
        and the tool do not take part) or with it (``"wrist"``) — turning J6
        moves only the latter.  ``poses``: its :meth:`body_poses`, when known.
        """
        if lb is None:
            lo, ls = self.lower_bounds(np.asarray(q, float)[None])
            lb = (lo[0], ls[0])
        poses = self.body_poses(q) if poses is None else poses
        hull, exact = None, None
        for pairs, bounds, static, wrist in ((self.obstacle_pairs, lb[0], True, self._wrist_o),
                                             (self.self_pairs, lb[1], False, self._wrist_s)):
            # touching is a collision even with a zero clearance (FCL reports 0 for contact)
            passes = (lambda d: d >= self.clearance and d > 0.0) if static else (lambda d: d > 0.0)
            b = np.asarray(bounds, float)
            todo = ~((b >= self.clearance) & (b > 0.0) if static else b > 0.0)      # not cleared by spheres
            if part != "all":
                todo &= wrist if part == "wrist" else ~wrist
            for k in np.flatnonzero(todo):
                i, j = pairs[k]
                if hull is None:
                    hull = self.objects(poses, "hull")
                if passes(self.pair_distance(i, j, static, poses, hull, "hull") - HULL_SLACK):
                    continue
                if static and not passes(self.vertex_distance(i, j, poses, self.clearance)):
                    return False                        # a vertex of the mesh is too close: so is the mesh
                if exact is None:
                    exact = self.objects(poses, "exact")
                if not passes(self.pair_distance(i, j, static, poses, exact)):
                    return False
        return True

    def vertex_distance(self, i: int, j: int, poses, below: float = 0.0) -> float:
        """An upper bound [m] on the distance of mesh body ``i`` at ``poses`` to static box ``j``: its
        vertices' least distance to the box (or the first found below ``below``); inf when the pair is
        not a mesh and a box.  A value under the clearance proves the pair fails without the
        exact meshes (FCL's mesh distance is slowest when the mesh reaches into the box)."""
        a, s = self.bodies[i], self.static[j]
        if a.vertices is None or s.box_half is None:
            return np.inf
        from stiffpose.collision.boxes import points_box
        return float(points_box(a.vertices, np.ascontiguousarray(poses[i], float), s.T_local, s.box_half, below))

    def pair_bound(self, poses, k: int, static: bool, threshold: float, objs=None) -> float:
        """A lower bound [m] on the distance of obstacle pair ``k`` (``static``) or self pair ``k`` with the
        bodies at ``poses (B, 4, 4)``: the convex hulls' distance when it reaches ``threshold``, else the
        exact meshes' distance (0 for contact); ``objs`` the poses' FCL objects by kind, kept between
        calls (:func:`stiffpose.collision.distance.pair_bound`)."""
        return distance.pair_bound(self, poses, k, static, threshold, objs)

    def report(self, q) -> ClearanceReport:
        """Exact clearance and self-distance of posture ``q (6,)``
        (:func:`stiffpose.collision.clearance.report`, with an example)."""
        return clearance.report(self, q)

    def obstacle_clearance(self, q) -> tuple[float, tuple]:
        """``(clearance [m], (body, obstacle))`` of posture ``q (6,)``: :meth:`report`'s first two fields
        alone (:func:`stiffpose.collision.clearance.obstacle_clearance`, with an example)."""
        return clearance.obstacle_clearance(self, q)
