"""One body wholly inside another: what a triangle-to-triangle distance cannot see.

FCL's distance between two triangle BVHs is exact where the surfaces are apart or cross, but a body
entirely inside another has no triangle near the other's and reads as clear. Every convex shape here
(a box, a mesh's convex hull) carries its vertices and face planes, so "a vertex of one inside the
other's hull" settles it: if neither body has a vertex inside the other's hull and the surfaces do not
cross, the solids are apart.
"""

from __future__ import annotations

import numpy as np

#: a vertex this close outside a face still counts as inside [m] (the surfaces then touch anyway)
TOL = 1e-12


def vertex_inside(a, Ta: np.ndarray, b, Tb: np.ndarray) -> bool:
    """Whether a hull vertex of body ``a`` at pose ``Ta (4, 4)`` lies inside the convex hull of body ``b`` at ``Tb``.

    >>> from stiffpose.collision.geometry import make_body
    >>> big, small = make_body("big", -1, -1, np.eye(4), [1, 1, 1]), make_body("small", -1, -1, np.eye(4), [0.1] * 3)
    >>> vertex_inside(small, np.eye(4), big, np.eye(4)), vertex_inside(big, np.eye(4), small, np.eye(4))
    (True, False)
    """
    if a.hull_vertices is None or b.hull_planes is None:
        return False
    M = np.linalg.solve(Tb, Ta)                          # a's frame → b's frame
    v = a.hull_vertices @ M[:3, :3].T + M[:3, 3]
    return bool(np.any(np.all(v @ b.hull_planes[:, :3].T <= b.hull_planes[:, 3] + TOL, axis=1)))


def contained(a, Ta, b, Tb, exact: bool) -> bool:
    """One body inside the other: a vertex of either inside the other's hull. With ``exact`` only a
    box's hull is the body itself, so only containment in a box is asked (a mesh's hull is larger
    than the mesh)."""
    return ((not exact or b.box_half is not None) and vertex_inside(a, Ta, b, Tb)) or \
        ((not exact or a.box_half is not None) and vertex_inside(b, Tb, a, Ta))
