"""What turning the last joint cannot change: a cylinder about the last joint's axis that holds a body on
the last frame (the last link, the tool), for each self pair of such a body with one before it.

The last frame turns about its own z-axis through its origin (the chain's ``Rz(θ_n)`` is its last
factor), so the cylinder — radius the farthest of the body's points from that axis, from the lowest to
the highest of them along it — is the same solid at every turn, and it holds the body's convex hull
(the hull of those points).  Its distance to the other body's hull, less the hulls' slack
(:data:`~stiffpose.collision.distance.HULL_SLACK`), is therefore a lower bound on the pair's distance
at every value of the last joint: one measurement per arm posture decides the pair for every γ of a
TCP on that axis (:func:`~stiffpose.planning.search.free_postures`)."""

from __future__ import annotations

import itertools

import numpy as np

from stiffpose.collision.distance import HULL_SLACK
from stiffpose.collision.geometry import fcl_transform


def turn_envelopes(bodies, frame_of, place, self_pairs, n: int) -> tuple:
    """``((k, w, o, cylinder, T_body_cylinder (4, 4)), …)``: for each self pair ``k`` of a body ``w`` on
    the last frame ``n`` and a body ``o`` on an earlier one, the FCL cylinder about frame n's z-axis that
    holds ``w`` (its mesh vertices or box corners placed by ``place[w]`` in frame n) and its pose in
    ``w``'s frame; ``frame_of (B,)`` each body's frame.

    >>> import stiffpose as sp
    >>> cs = sp.load_scenario(sp.data_root() / "scenarios/cells/m10ia_drilling_cell.toml").collision()
    >>> env = cs.turn_envelopes
    >>> sorted({cs.bodies[w].name for _, w, *_ in env}), round(env[0][3].radius, 4)
    (['chuck', 'link_6', 'spindle housing'], 0.031)
    """
    import fcl
    out = []
    for k, (i, j) in enumerate(self_pairs):
        if (frame_of[i] == n) == (frame_of[j] == n):
            continue
        w, o = (i, j) if frame_of[i] == n else (j, i)
        b = bodies[w]
        v = (b.vertices if b.vertices is not None else
             np.array(list(itertools.product((-1.0, 1.0), repeat=3))) * b.box_half)
        p = v @ place[w][:3, :3].T + place[w][:3, 3]                      # in frame n
        r, z0, z1 = float(np.hypot(p[:, 0], p[:, 1]).max()), float(p[:, 2].min()), float(p[:, 2].max())
        T = np.eye(4)
        T[2, 3] = 0.5 * (z0 + z1)
        out.append((k, w, o, fcl.Cylinder(r * (1 + 1e-9) + 1e-9, (z1 - z0) * (1 + 1e-9) + 1e-9),
                    np.linalg.inv(place[w]) @ T))
    return tuple(out)


def turn_bounds(cs, poses, pairs=None) -> np.ndarray:
    """``(P_s,)`` [m]: a lower bound on each self pair's distance at every turn of the last joint from the
    posture whose body poses are ``poses (B, 4, 4)`` (−inf for the pairs without an envelope and those
    ``pairs (P_s,)`` bool leaves out, 0 where the envelope comes within the hulls' slack).

    >>> import stiffpose as sp
    >>> cs = sp.load_scenario(sp.data_root() / "scenarios/cells/m10ia_drilling_cell.toml").collision()
    >>> b = turn_bounds(cs, cs.body_poses(np.array([0.1, 0.3, -0.2, 0.0, -1.1, 0.4])))
    >>> int(np.isfinite(b).sum()), bool(b[np.isfinite(b)].min() > 0.01)
    (15, True)
    """
    import fcl
    out = np.full(len(cs.self_pairs), -np.inf)
    hull = cs.objects(poses, "hull")
    for k, w, o, cyl, T in cs.turn_envelopes:
        if pairs is not None and not pairs[k]:
            continue
        d = cs.distance(fcl.CollisionObject(cyl, fcl_transform(poses[w] @ T)), hull[o])
        out[k] = max(d - HULL_SLACK, 0.0)
    return out
