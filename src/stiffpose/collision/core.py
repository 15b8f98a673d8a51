"""Proofs that a tool direction — or a direction and arm branch — cannot work, from the part of the
tool that no turn about its axis moves.

Turning the tool about its axis (γ) moves every tool point except those on the axis; a cylinder
about the axis inside a tool box is the same solid at every γ. So:

* along a direction d, the tool's axis core sits at the same place in every posture (any branch,
  any γ); if it comes closer to an obstacle than the clearance, every posture along d fails
  (:func:`blocked_directions`: an infeasible hole inside a fixture, or one whose axis points out of
  the part);
* with the TCP on J6's axis, γ turns only J6: the arm up to link_5 stands still, and if the core
  cylinder touches one of the arm's links, every γ of that (direction, branch) fails
  (:func:`core_hits_arm`: a wrist folded back into its own forearm).

One test replaces an exhaustive search over branches and 144 γ values. The core is built from tool
boxes with a face normal along the axis (the usual spindle housing and chuck); mesh tool bodies
give no core and the search decides as before.  The drill bit is a core of its own (:func:`~stiffpose.collision.drill.drill_core`):
at a hole it runs in its own bore, so only its part in front of the surface is checked, and only for
contact (clearance 0) — a hole whose point lies inside an obstacle, or whose drill would graze
another body on the way in, fails here with the drill bit named. Obstacles and links are tested on their exact
geometry (python-fcl), so a blocked verdict is exact.
"""

from __future__ import annotations

import numpy as np

from stiffpose.collision.drill import drill_entries
from stiffpose.collision.geometry import ADJACENT, fcl_transform
from stiffpose.frames import transform

#: tolerance for "the axis is along a box axis" [-]
EPS = 1e-9
#: the core is inset this far inside its box [m], so a core that FCL finds touching a body is
#: inside the box by more than FCL's precision: the box itself then certainly touches it
INSET = 1e-6
def core_cylinders(cs, named: bool = False) -> list[tuple]:
    """Cylinders about the tool axis inside the tool boxes (and the flange's mesh, :func:`_link_cores`): ``(radius, t0, t1)`` [m] with the axis
    running from ``t0`` to ``t1`` along the TCP's z (negative: behind the tip); ``named``: with the
    tool box's name, ``(radius, t0, t1, name)``.

    >>> import stiffpose as sp
    >>> s = sp.load_scenario(sp.data_root() / "scenarios/cells/m10ia_drilling_cell.toml")
    >>> [tuple(round(v, 3) for v in c) for c in core_cylinders(s.collision())]
    [(0.045, -0.22, -0.07), (0.015, -0.07, -0.02), (0.031, -0.232, -0.221)]
    """
    r = cs.robot
    T_tcp = r.T_flange_tcp
    o, z = T_tcp[:3, 3], T_tcp[:3, 2]
    out = []
    for b in cs.bodies:
        if b.link != r.n or b.mesh_index >= 0 or b.box_half is None:
            continue
        R, c = b.T_local[:3, :3], b.T_local[:3, 3]
        po, dz = R.T @ (o - c), R.T @ z                  # the axis in the box frame: po + t dz
        k = int(np.argmax(np.abs(dz)))
        if abs(abs(dz[k]) - 1.0) > EPS:                  # axis not along a box axis: no simple core
            continue
        others = [i for i in range(3) if i != k]
        radius = min(b.box_half[i] - abs(po[i]) for i in others)
        t0, t1 = sorted(((-b.box_half[k] - po[k]) / dz[k], (b.box_half[k] - po[k]) / dz[k]))
        if radius > 2 * INSET and t1 - t0 > 2 * INSET:
            out.append((float(radius - INSET), float(t0 + INSET), float(t1 - INSET)) + ((b.name,) if named else ()))
    return out + _link_cores(cs, named)


def _link_cores(cs, named: bool) -> list[tuple]:
    """The cores of the last link's meshes (the flange) when the TCP lies on J6's axis and points along
    it: turning the tool about its axis is then turning J6, and a cylinder about that axis inside the
    mesh (:func:`~stiffpose.collision.mesh_core.mesh_core`) stands still like a tool box's core."""
    from stiffpose.collision.mesh_core import mesh_core
    r = cs.robot
    T = r.chain.F[-1] @ r.chain.T_tip                   # the TCP in the frame J6 turns about z
    if np.hypot(T[0, 3], T[1, 3]) > 1e-12 or abs(abs(T[2, 2]) - 1.0) > 1e-12:
        return []
    out = []
    for i, b in enumerate(cs.bodies):
        if b.link != r.n or b.mesh_index < 0 or b.source is None:
            continue
        P = np.linalg.inv(r.chain.T_tip) @ cs._place[i]        # the mesh in the TCP frame
        core = mesh_core(b.source[0], b.source[1], tuple(float(v) for v in P.ravel()))
        if core is not None:
            out.append(core + ((b.name,) if named else ()))
    return out


def _cores(cs, T_tcp):
    """FCL objects of the core cylinders with the TCP at ``T_tcp (4, 4)``."""
    import fcl
    out = []
    for radius, t0, t1 in cs.cores:
        T = T_tcp @ transform(np.eye(3), [0.0, 0.0, 0.5 * (t0 + t1)])
        out.append(fcl.CollisionObject(fcl.Cylinder(radius, t1 - t0), fcl_transform(T)))
    return out


def _fails(cs, a, b, static: bool, clearance: float | None = None) -> bool:
    """The pair (a, b) violates the clearance (static; by more than :data:`INSET`; ``clearance``: the
    core's own, default the cell's) or touches (self) — so the tool box around the core fails
    :meth:`CollisionScene.feasible` too."""
    d = cs.distance(a, b)
    c = cs.clearance if clearance is None else clearance
    return (d < c - INSET or d <= 0.0) if static else d <= 0.0


def _frame_along(d) -> np.ndarray:
    """A rotation whose z-axis is the unit vector ``d`` (the core is symmetric about z: any will do)."""
    zx, zy, zz = (float(v) for v in np.asarray(d, float) / np.linalg.norm(d))
    # x = e × z with e = y (or x when z is near y), normalised; y = z × x
    x = (zz, 0.0, -zx) if abs(zy) < 0.9 else (0.0, -zz, zy)
    n = (x[0] ** 2 + x[1] ** 2 + x[2] ** 2) ** 0.5
    xx, xy, xz = x[0] / n, x[1] / n, x[2] / n
    return np.array([[xx, zy * xz - zz * xy, zx],
                     [xy, zz * xx - zx * xz, zy],
                     [xz, zx * xy - zy * xx, zz]])


def _lower_bounds(cs, point, dirs, cyl, samples: int = 9):
    """``(D, C, J)`` lower bounds [m] on the distance of core cylinder c at ``point[d]`` along
    ``dirs[d]`` to static body j: the nearest of ``samples`` axis points (box distance, or covering
    spheres for a mesh) minus half their spacing and the radius — for a box, the gap along one of
    its axes where that is larger; and ``(D, C, J)`` bool: an axis point lies strictly inside box j
    (the core, so the tool, overlaps it — a case triangle distances cannot see)."""
    D, J = len(dirs), len(cs.static)
    out = np.empty((D, len(cyl), J))
    inside = np.zeros((D, len(cyl), J), dtype=bool)
    for c, (radius, t0, t1) in enumerate(cyl):
        t = np.linspace(t0, t1, samples)
        slack = 0.5 * (t1 - t0) / (samples - 1) + radius
        P = point[:, None] + t[None, :, None] * dirs[:, None]                    # (D, K, 3)
        for j, b in enumerate(cs.static):
            R, o = b.T_local[:3, :3], b.T_local[:3, 3]
            x = (P - o) @ R
            if b.box_half is not None:
                gap = np.linalg.norm(np.maximum(np.abs(x) - b.box_half, 0.0), axis=-1)
                inside[:, c, j] = (np.abs(x) < b.box_half - INSET).all(axis=-1).any(axis=1)
                # and the gap along the box's own axes (a separating plane): the cylinder spans its axis
                # segment widened by radius · sin(angle to that axis) — exact for a core facing a box face
                a = dirs @ R                                                     # (D, 3) axis, box frame
                lo_c = np.minimum(x[:, 0], x[:, -1]) - radius * np.sqrt(np.maximum(1.0 - a * a, 0.0))
                hi_c = np.maximum(x[:, 0], x[:, -1]) + radius * np.sqrt(np.maximum(1.0 - a * a, 0.0))
                sep = np.maximum(lo_c - b.box_half, -b.box_half - hi_c).max(axis=1)
                out[:, c, j] = np.maximum(gap.min(axis=1) - slack, sep)
            else:
                gap = (np.linalg.norm(x[:, :, None] - b.centres[None, None], axis=-1) - b.radii).min(axis=-1)
                out[:, c, j] = gap.min(axis=1) - slack
    return out, inside


def blocked_directions(cs, point, dirs, which: bool = False):
    """For each tool direction ``dirs (D, 3)`` drilling ``point (3,)`` — or each row of ``dirs`` at the
    same row of ``point (D, 3)`` (several holes at once): the index of an obstacle a core of the tool
    (its part about the axis that no turn moves) comes closer to than that core's clearance (so every
    posture along that direction fails), −1 where none does. ``(D,)`` int; ``which``: also the core that
    fails, ``(D,)`` int (an index of ``cs.cores`` / ``cs.core_names``). Cheap bounds clear most
    (direction, obstacle) pairs; FCL decides the rest on the exact geometry.

    >>> import stiffpose as sp
    >>> s = sp.load_scenario(sp.data_root() / "scenarios/cells/m10ia_drilling_cell.toml")
    >>> blocked_directions(s.collision(), [0.75, -0.2, 0.55], np.array([[0, 0, -1.0], [0, 0, 1.0]])).tolist()
    [-1, 0]
    """
    import fcl
    dirs = np.asarray(dirs, float).reshape(-1, 3)
    dirs = dirs / np.linalg.norm(dirs, axis=1, keepdims=True)
    point = np.broadcast_to(np.asarray(point, float), dirs.shape)
    D = len(dirs)
    hit, core = np.full(D, -1), np.full(D, -1)
    cyl = cs.cores
    if not D or not cyl or not cs.static:
        return (hit, core) if which else hit
    clr = np.asarray(getattr(cs, "core_clearance", np.full(len(cyl), cs.clearance)), float)
    lb, inside = _lower_bounds(cs, point, dirs, cyl)
    dc = getattr(cs, "drill_core", -1)
    if dc >= 0:                    # the drill bit toward its hole's host: only its part behind the entry
        t_in, host, box = drill_entries(cs, point, dirs, cyl[dc][0])
        inside[:, dc][host] = False
        lb[:, dc][box] = np.inf
    into = inside.any(axis=1)                                                       # (D, J)
    hit = np.where(into.any(axis=1), np.argmax(into, axis=1), -1)
    core = np.where(hit >= 0, np.argmax(inside[np.arange(D), :, np.maximum(hit, 0)], axis=1), -1)
    maybe = (lb < clr[None, :, None]) & (hit < 0)[:, None, None]                    # (D, C, J)
    shapes = [(fcl.Cylinder(r, t1 - t0), 0.5 * (t0 + t1)) for r, t0, t1 in cyl]
    for d in np.flatnonzero(maybe.any(axis=(1, 2))):
        R = _frame_along(dirs[d])
        for j in np.flatnonzero(maybe[d].any(axis=0)):
            for c in np.flatnonzero(maybe[d, :, j]):
                shape, mid = shapes[c]
                if c == dc and host[d, j]:                                          # a mesh host: the bit behind its entry
                    r0, t0, t1 = cyl[c][0], cyl[c][1], min(cyl[c][2], float(t_in[d, j]))
                    if t1 <= t0:
                        continue
                    shape, mid = fcl.Cylinder(r0, t1 - t0), 0.5 * (t0 + t1)
                obj = fcl.CollisionObject(shape, fcl_transform(transform(R, point[d] + mid * dirs[d])))
                if _fails(cs, obj, cs.static_objects[j], True, float(clr[c])):
                    hit[d], core[d] = j, c
                    break
            if hit[d] >= 0:
                break
    return (hit, core) if which else hit


def core_hits_arm(cs, q, T_tcp, poses=None) -> str | None:
    """The arm link (fixed while J6 turns) that the core cylinders touch with the robot at ``q (6,)``
    and the TCP at ``T_tcp``, or None (``poses``: ``cs.body_poses(q)`` when known). Only links the
    self-collision rule pairs with the tool, the forearm first; a link's covering spheres, then its
    convex hull clear most of them before its exact mesh is asked."""
    import fcl
    last = cs.robot.n
    arm = [i for i, b in enumerate(cs.bodies) if 0 <= b.link and last - b.link >= ADJACENT]
    if not arm or not cs.cores:
        return None
    poses = cs.body_poses(q) if poses is None else poses
    o, z = T_tcp[:3, 3], T_tcp[:3, 2]
    C, rad, start = cs.spheres(poses)
    v = C - o                                                               # sphere centres from the TCP
    t = v @ z
    rho = np.linalg.norm(v - t[:, None] * z, axis=1)
    cyl = np.array(cs.cores)                                                # (c, 3): radius, t0, t1
    gap = np.hypot(np.maximum(rho - cyl[:, :1], 0.0),
                   np.maximum(np.maximum(cyl[:, 1:2] - t, t - cyl[:, 2:3]), 0.0))   # (c, K) sphere centre → cylinder
    reach = np.logical_or.reduceat(gap <= rad, start, axis=1)               # (c, B): a sphere of body b reaches core c
    cores = None
    for i in sorted(arm, key=lambda k: -cs.bodies[k].link):
        b = cs.bodies[i]
        near = np.flatnonzero(reach[:, i])
        if not near.size:
            continue
        cores = _cores(cs, T_tcp) if cores is None else cores
        tf = fcl_transform(poses[i])
        hull = fcl.CollisionObject(b.hull, tf)
        near = [cores[k] for k in near if cs.distance(cores[k], hull) <= 0.0]
        if near and any(_fails(cs, c, fcl.CollisionObject(b.exact, tf), False) for c in near):
            return b.name
    return None


def corridor_hit(cs, point, d, radius: float, t0: float, t1: float, entry: bool = False) -> int:
    """The first obstacle (index in ``cs.static``) that the cylinder of ``radius`` [m] about the line
    ``point + t d``, ``t0 ≤ t ≤ t1`` [m], touches (exact geometry, FCL); −1 when it touches none — e.g. the
    way a drill bit takes into its hole (``entry``: toward the surface that holds ``point``, only the part
    behind the bit's entry, :func:`~stiffpose.collision.drill.drill_entries`).

    >>> import stiffpose as sp
    >>> s = sp.load_scenario(sp.data_root() / "scenarios/cells/m10ia_drilling_cell.toml")
    >>> corridor_hit(s.collision(), np.array([0.75, -0.2, 0.55]), np.array([0, 0, -1.0]), 0.004, -0.07, -1e-4)
    -1
    >>> corridor_hit(s.collision(), np.array([0.75, -0.2, 0.54]), np.array([0, 0, -1.0]), 0.004, -0.07, -1e-4)
    0
    """
    import fcl
    d = np.asarray(d, float) / np.linalg.norm(d)
    T = transform(_frame_along(d), np.asarray(point, float) + 0.5 * (t0 + t1) * d)
    obj = fcl.CollisionObject(fcl.Cylinder(float(radius), float(t1 - t0)), fcl_transform(T))
    t_in, host, box = (drill_entries(cs, np.asarray(point, float)[None], d[None], radius) if entry else
                       (None, np.zeros((1, len(cs.static)), bool), None))
    for j, so in enumerate(cs.static_objects):
        if host[0, j]:
            if box[0, j]:
                continue
            e = min(float(t1), float(t_in[0, j]))
            if e <= t0:
                continue
            Tj = transform(_frame_along(d), np.asarray(point, float) + 0.5 * (t0 + e) * d)
            if cs.distance(fcl.CollisionObject(fcl.Cylinder(float(radius), e - t0), fcl_transform(Tj)), so) <= 0.0:
                return j
        elif cs.distance(obj, so) <= 0.0:
            return j
    return -1
