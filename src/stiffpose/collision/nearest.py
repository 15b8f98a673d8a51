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


def violations(cs, q) -> list[tuple[str, str, float, float]]:
    """Every pair posture ``q`` violates: ``(body, obstacle or body, distance [m], penetration [m])`` —
    obstacle pairs closer than the clearance, and touching self pairs.  ``penetration`` is FCL's contact
    depth (0 when the bodies only come too close; approximate between two meshes)."""
    import fcl
    poses = cs.body_poses(q)
    lb_o, lb_s = cs.lower_bounds(np.asarray(q, float).reshape(1, -1))   # sphere bounds: a pair they prove
    out = []                                                           # clear needs no exact distance
    exact = cs.objects(poses, "exact")
    for static, pairs, lb in ((True, cs.obstacle_pairs, lb_o[0]), (False, cs.self_pairs, lb_s[0])):
        for k, (i, j) in enumerate(pairs):
            if lb[k] >= (cs.clearance if static else 0.0) and lb[k] > 0:
                continue
            a = exact[i]
            other = cs.static[j] if static else cs.bodies[j]
            b = cs.static_objects[j] if static else exact[j]
            d = cs.pair_distance(i, j, static, poses, exact)
            if d >= (cs.clearance if static else 0.0) and d > 0:
                continue
            depth = 0.0
            if d <= 0:
                res = fcl.CollisionResult()
                fcl.collide(a, b, fcl.CollisionRequest(num_max_contacts=16, enable_contact=True), res)
                depth = max((c.penetration_depth for c in res.contacts), default=0.0)
            out.append((cs.bodies[i].name, other.name, d, float(depth)))
    return out
