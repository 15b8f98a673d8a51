"""Collision geometry: meshes loaded once per thread, their convex hulls and covering spheres
(the conservative broad phase), FCL objects, and the :class:`Body` that carries them."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from stiffpose.errors import InputError
from stiffpose.threadlocal import per_thread

#: spheres per body for the batched broad phase
SLABS = 4
#: bodies with chain index difference below this are not checked against each other
ADJACENT = 2


@per_thread(maxsize=64)
def load_mesh(path: str):
    import trimesh
    m = trimesh.load(path, force="mesh")
    if m.is_empty or len(m.faces) == 0:
        raise InputError(f"{path}: mesh has no triangles")
    return m


def _cover_spheres(hull, k: int = SLABS):
    """k spheres whose union contains the convex mesh ``hull`` (slabs along its principal axis)."""
    v = np.asarray(hull.vertices)
    c0 = v.mean(0)
    _, _, Vt = np.linalg.svd(v - c0, full_matrices=False)
    ax = Vt[0]
    t = (v - c0) @ ax
    lo, hi = t.min(), t.max()
    edges = np.asarray(hull.edges_unique)
    a, b = v[edges[:, 0]], v[edges[:, 1]]
    ta, tb = t[edges[:, 0]], t[edges[:, 1]]
    cuts = np.linspace(lo, hi, k + 1)
    centres, radii = [], []
    for i in range(k):
        s0, s1 = cuts[i], cuts[i + 1]
        pts = [v[(t >= s0 - 1e-12) & (t <= s1 + 1e-12)]]
        for s in (s0, s1):                       # hull edges crossing the slab planes
            cross = (ta - s) * (tb - s) < 0
            if cross.any():
                u = ((s - ta[cross]) / (tb[cross] - ta[cross]))[:, None]
                pts.append(a[cross] + u * (b[cross] - a[cross]))
        P = np.concatenate(pts)
        if len(P) == 0:
            continue
        c = 0.5 * (P.min(0) + P.max(0))
        centres.append(c)
        radii.append(np.linalg.norm(P - c, axis=1).max() * (1 + 1e-9) + 1e-9)
    return np.array(centres), np.array(radii)


def _box_spheres(size, k: int = SLABS):
    """k spheres covering a box centred at the origin, sliced along its longest side."""
    size = np.asarray(size, float)
    ax = int(np.argmax(size))
    L = size[ax]
    cs = (np.arange(k) + 0.5) / k * L - L / 2
    half = size / 2
    half_slab = half.copy()
    half_slab[ax] = L / (2 * k)
    centres = np.zeros((k, 3))
    centres[:, ax] = cs
    return centres, np.full(k, np.linalg.norm(half_slab) * (1 + 1e-9))


@dataclass(eq=False)
class Body:
    """One rigid body: FCL objects (hull and exact), covering spheres, placement.

    ``link`` is the chain index (0 base … 6 link_6, the tool counts as 6, −1
    for a static obstacle); ``mesh_index`` which of the robot's meshes places it
    (or −1: the tool on tool0, or a static body); ``T_local`` the geometry in that
    frame.
    """

    name: str
    link: int
    mesh_index: int
    T_local: np.ndarray
    hull: object
    exact: object
    centres: np.ndarray
    radii: np.ndarray
    box_half: np.ndarray | None = None


def _fcl_mesh(m):
    import fcl
    bvh = fcl.BVHModel()
    bvh.beginModel(len(m.vertices), len(m.faces))
    bvh.addSubModel(np.asarray(m.vertices, float), np.asarray(m.faces, np.int64))
    bvh.endModel()
    return bvh


def _fcl_convex(h):
    import fcl
    faces = np.hstack([np.full((len(h.faces), 1), 3), h.faces]).ravel()
    return fcl.Convex(np.asarray(h.vertices, float), len(h.faces), faces)


@per_thread(maxsize=256)
def _geometry(size: tuple | None, mesh: str | None):
    """FCL geometries (hull, exact) and covering spheres of a box or a mesh file, memoised per
    thread: FCL geometries are shared by the CollisionObjects of that thread's scenes."""
    import fcl
    if size is not None:
        box = fcl.Box(*size)
        c, r = _box_spheres(size)
        return box, box, c, r
    m = load_mesh(mesh)
    h = m.convex_hull
    c, r = _cover_spheres(h)
    return _fcl_convex(h), _fcl_mesh(m), c, r


def make_body(name, link, mesh_index, T_local, size=None, mesh: Path | None = None) -> Body:
    hull, exact, c, r = _geometry(None if size is None else tuple(float(v) for v in size),
                                  None if mesh is None else str(mesh))
    half = None if size is None else np.asarray(size, float) / 2
    return Body(name, link, mesh_index, np.asarray(T_local, float), hull, exact, c, r, half)


def fcl_transform(T):
    import fcl
    return fcl.Transform(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


