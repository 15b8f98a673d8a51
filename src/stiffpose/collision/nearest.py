"""The nearest points of a posture's closest pair (for pictures: where the clearance is smallest)."""

from __future__ import annotations

import numpy as np

from stiffpose.collision.geometry import fcl_transform


def closest_points(cs, q) -> tuple[np.ndarray, np.ndarray, tuple, float]:
    """``(point on the moving body (3,), point on the obstacle (3,), (body, obstacle), distance [m])`` of
    the pair :meth:`~stiffpose.collision.scene.CollisionScene.report` names closest, in world [m].

    >>> import stiffpose as sp
    >>> cell = sp.load_scenario(sp.robot.data_root() / "scenarios/cells/m10ia_drilling_cell.toml")
    >>> a, b, pair, d = closest_points(cell.collision(), np.zeros(6))
    >>> pair, round(d, 3), round(float(np.linalg.norm(a - b)), 3)
    (('link_1', 'floor'), 0.278, 0.278)
    """
    import fcl
    rep = cs.report(q)
    if not rep.closest or not rep.closest[0]:
        return np.full(3, np.nan), np.full(3, np.nan), (), float("inf")
    poses = cs.body_poses(q)
    i = next(k for k, b in enumerate(cs.bodies) if b.name == rep.closest[0] and b.link >= 1)
    j = next(k for k, s in enumerate(cs.static) if s.name == rep.closest[1])
    a = fcl.CollisionObject(cs.bodies[i].exact, fcl_transform(poses[i]))
    b = fcl.CollisionObject(cs.static[j].exact, fcl_transform(cs.static[j].T_local))
    res = fcl.DistanceResult()
    d = fcl.distance(a, b, fcl.DistanceRequest(enable_nearest_points=True), res)
    return np.array(res.nearest_points[0]), np.array(res.nearest_points[1]), tuple(rep.closest), float(max(d, 0.0))
