"""A pair's distance, hull first, exact meshes only when needed: :func:`pair_bound`, and what a hull's
distance is trusted to (:data:`HULL_SLACK`); sphere–sphere gaps of many postures at once
(:func:`sphere_gaps`, the bounds' cheapest layer). ``cs`` is a :class:`~stiffpose.collision.scene.CollisionScene`."""

from __future__ import annotations

import numpy as np

#: what a convex hull's GJK distance is trusted to [m]: a hull clears a pair only this far beyond the
#: threshold (GJK against a mesh's hull read up to 21 µm long in the bundled cell, and box–box up to
#: 8 mm at flush faces — boxes are measured exactly, collision.boxes)
HULL_SLACK = 1e-3


def pair_bound(cs, poses, k: int, static: bool, threshold: float, objs=None) -> float:
    """A lower bound [m] on the distance of obstacle pair ``k`` (``static``) or self pair ``k`` with the
    bodies at ``poses (B, 4, 4)``: the convex hulls' distance when it reaches ``threshold``, else the
    exact meshes' distance (0 for contact).  ``objs``: a dict, kind → the FCL objects of these poses
    (:meth:`~stiffpose.collision.scene.CollisionScene.objects`), filled here and kept by the caller to
    measure more pairs of the same poses without building their bodies' objects again."""
    i, j = (cs.obstacle_pairs if static else cs.self_pairs)[k]
    objs = {} if objs is None else objs
    for kind in ("hull", "exact"):
        o = objs.get(kind)
        if o is None:
            o = objs[kind] = cs.objects(poses, kind)
        d = cs.pair_distance(i, j, static, poses, o, kind)
        if kind == "hull" and d - HULL_SLACK >= threshold and d > 0:
            return d - HULL_SLACK
    return d


def sphere_gaps(C, radius, a, b):
    """Gaps [m] between spheres ``a`` and ``b`` (index arrays (P,)) with centres ``C (N, K, 3)`` and radii
    ``radius (K,)``: ``(N, P)``.  ‖c_a − c_b‖ one coordinate at a time on (N, P) planes, summed
    (dx² + dy²) + dz² as np.linalg.norm sums (the same floats, tests/test_collision_exact.py), ~10× faster
    than gathering (N, P, 3) and reducing over its last axis.

    >>> sphere_gaps(np.array([[[0.0, 0, 0], [3.0, 4.0, 0]]]), np.array([1.0, 0.5]), np.array([0]), np.array([1])).tolist()
    [[3.5]]
    """
    d = [x[:, a] - x[:, b] for x in (np.ascontiguousarray(C[..., k]) for k in range(3))]
    return np.sqrt((d[0] * d[0] + d[1] * d[1]) + d[2] * d[2]) - radius[a] - radius[b]
