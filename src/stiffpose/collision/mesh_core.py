"""The core of a mesh body about an axis: a cylinder about the axis that lies inside the mesh's solid.

Turning J6 turns link_6 about J6's axis; with the TCP on that axis the cylinder is the same solid at
every γ, as the tool boxes' cores are (:mod:`stiffpose.collision.core`), and a flange that touches the
forearm with its core touches it at every turn.  The cylinder is found on the mesh itself and then
proved to lie inside it: its centre is inside the (watertight) mesh and no triangle comes within
:data:`INSET` of it (python-fcl), so the connected cylinder cannot cross the surface.  A mesh that is
not watertight, or whose solid does not hold the axis, has no core.
"""

from __future__ import annotations

import numpy as np

from stiffpose.collision.geometry import fcl_transform, load_mesh, make_body
from stiffpose.frames import transform
from stiffpose.threadlocal import per_thread

#: the proved cylinder keeps this much [m] from every triangle of its mesh
INSET = 1e-6
#: axis samples [-] that find the part of the axis inside the mesh
AXIS_SAMPLES = 64
#: the cylinder's ends are tried this far inside the axis' run through the solid (shares of its length)
END_INSETS = (0.0, 0.05, 0.15, 0.3)


def _cylinder(radius: float, t0: float, t1: float, P_tcp_mesh):
    """An FCL cylinder about the TCP's z from ``t0`` to ``t1`` [m], in the mesh's frame."""
    import fcl
    T = np.linalg.inv(P_tcp_mesh) @ transform(np.eye(3), [0.0, 0.0, 0.5 * (t0 + t1)])
    return fcl.CollisionObject(fcl.Cylinder(float(radius), float(t1 - t0)), fcl_transform(T))


def _gap(bvh, cyl) -> float:
    """Distance [m] of the cylinder to the mesh's triangles (0 when one touches or crosses it)."""
    import fcl
    d = fcl.distance(cyl, bvh, fcl.DistanceRequest(), fcl.DistanceResult())
    return max(float(d), 0.0)


def _widest(bvh, t0: float, t1: float, P, r_hi: float, steps: int = 20) -> float:
    """The largest radius [m] (bisection, ``steps`` halvings of ``[0, r_hi]``) at which the cylinder
    from ``t0`` to ``t1`` keeps :data:`INSET` from every triangle (0: none does)."""
    lo, hi = 0.0, r_hi
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if _gap(bvh, _cylinder(mid, t0, t1, P)) > INSET:
            lo = mid
        else:
            hi = mid
    return lo


@per_thread(maxsize=64)
def mesh_core(path: str, scale: tuple, P_tcp_mesh: tuple) -> tuple | None:
    """``(radius, t0, t1)`` [m]: a cylinder about the TCP's z-axis, from ``t0`` to ``t1`` along it, inside
    the solid of the mesh ``path`` (scaled by ``scale``) placed at ``P_tcp_mesh`` (the mesh's pose in the
    TCP frame, a 16-tuple of the row-major 4 × 4 matrix), or None.  Memoised per thread.

    >>> import stiffpose as sp
    >>> p = str(sp.data_root() / "scenarios/robots/fanuc_m10ia/meshes/link_6.stl")
    >>> P = np.array([[0, 0, -1, 0], [0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 1.0]])  # the flange, TCP on its face
    >>> tuple(round(v, 4) for v in mesh_core(p, (1.0, 1.0, 1.0), tuple(P.ravel())))
    (0.031, -0.0119, -0.0006)
    """
    import fcl
    m = load_mesh(path, scale)
    if not m.is_watertight:
        return None
    P = np.asarray(P_tcp_mesh, float).reshape(4, 4)
    v = np.asarray(m.vertices, float) @ P[:3, :3].T + P[:3, 3]                  # vertices, TCP frame
    t = np.linspace(v[:, 2].min(), v[:, 2].max(), AXIS_SAMPLES + 2)[1:-1]
    P_mesh_tcp = np.linalg.inv(P)
    pts = np.c_[np.zeros((len(t), 2)), t] @ P_mesh_tcp[:3, :3].T + P_mesh_tcp[:3, 3]   # the axis, mesh frame
    inside = m.contains(pts)
    if not inside.any():
        return None
    runs = np.flatnonzero(np.diff(np.r_[0, inside.astype(int), 0]))             # starts and ends of runs
    a, b = max(zip(runs[::2], runs[1::2]), key=lambda r: r[1] - r[0])
    step = t[1] - t[0] if len(t) > 1 else 0.0
    ta, tb = t[a] - step, t[b - 1] + step                                      # the run, widened to its bounds
    exact = make_body("", 0, -1, np.eye(4), mesh=path, scale=scale).exact     # the body's own FCL mesh (shared)
    bvh = fcl.CollisionObject(exact, fcl.Transform())
    r_hi = float(np.hypot(v[:, 0], v[:, 1]).max())
    best = None
    for f in END_INSETS:
        t0, t1 = max(ta + f * (tb - ta), v[:, 2].min()), min(tb - f * (tb - ta), v[:, 2].max())
        while t1 - t0 > 4 * INSET and _gap(bvh, _cylinder(INSET, t0, t1, P)) <= INSET:
            t0, t1 = t0 + 0.05 * (t1 - t0), t1 - 0.05 * (t1 - t0)                 # the ends out of the faces
        if t1 - t0 <= 4 * INSET:
            continue
        r = _widest(bvh, t0, t1, P, r_hi)
        if r > 2 * INSET and (best is None or r * r * (t1 - t0) > best[0] ** 2 * (best[2] - best[1])):
            best = (r, t0, t1)
    if best is None:
        return None
    r, t0, t1 = best[0] - INSET, best[1], best[2]
    centre = P_mesh_tcp @ np.r_[0.0, 0.0, 0.5 * (t0 + t1), 1.0]
    if not (m.contains(centre[None, :3])[0] and _gap(bvh, _cylinder(r, t0, t1, P)) > INSET):
        return None                                           # the proof: inside, and clear of every triangle
    return float(r), float(t0), float(t1)
