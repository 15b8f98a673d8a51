"""Exact clearance figures of a posture on a :class:`~stiffpose.collision.scene.CollisionScene`: the least
distances and their pairs (:func:`report`) — the exact meshes asked only where the spheres and hulls
cannot settle it (:mod:`stiffpose.collision.distance`)."""

from __future__ import annotations

import numpy as np

from stiffpose.collision.objects import ClearanceReport
from stiffpose.collision.distance import HULL_SLACK


def report(cs, q) -> ClearanceReport:
    """Exact clearance and self-distance of posture ``q (6,)``.

    The minimum over pairs of the exact-mesh distances: pairs are visited in
    order of their sphere bound, skipped when their hull distance (a lower
    bound too) exceeds the smallest exact distance found, and the search stops
    when the next sphere bound does — the result is the same as computing every
    pair on the meshes.

    >>> import stiffpose as sp
    >>> cell = sp.load_scenario(sp.robot.data_root() / "scenarios/cells/m10ia_drilling_cell.toml")
    >>> rep = cell.collision().report(np.zeros(6))
    >>> rep.ok, rep.closest, round(rep.clearance, 3)
    (True, ('link_1', 'floor'), 0.278)
    """
    poses, hull, ex, (lo, ls) = _prepared(cs, q)
    best, pair = _minimum(cs, cs.obstacle_pairs, True, lo[0], poses, hull, ex)
    sbest, spair = _minimum(cs, cs.self_pairs, False, ls[0], poses, hull, ex)
    return ClearanceReport(float(best), pair, float(sbest), spair,
                           bool(best >= cs.clearance and best > 0.0 and sbest > 0.0))


def obstacle_clearance(cs, q) -> tuple[float, tuple]:
    """``(clearance [m], (body, obstacle))`` of posture ``q (6,)``: :func:`report`'s least distance to an
    obstacle and its pair, the same floats, without the self-distance (its exact mesh pairs — the wrist
    against the forearm — are most of a report's time).

    >>> import stiffpose as sp
    >>> cell = sp.load_scenario(sp.robot.data_root() / "scenarios/cells/m10ia_drilling_cell.toml")
    >>> d, pair = obstacle_clearance(cell.collision(), np.zeros(6))
    >>> pair, round(d, 3)
    (('link_1', 'floor'), 0.278)
    """
    poses, hull, ex, (lo, _) = _prepared(cs, q)
    best, pair = _minimum(cs, cs.obstacle_pairs, True, lo[0], poses, hull, ex)
    return float(best), pair


def _prepared(cs, q):
    """The poses, the lazy hull and exact FCL objects and the sphere bounds of posture ``q``."""
    poses = cs.body_poses(q)
    return poses, cs.objects(poses, "hull"), cs.objects(poses, "exact"), cs.lower_bounds(np.asarray(q, float)[None])


def _minimum(cs, pairs, static, sph, poses, hull, ex):
    """The least exact distance over ``pairs`` and its pair's names: pairs in order of their sphere bounds
    ``sph``, passed over when their hull distance is above the least so far, done when the next sphere
    bound is."""
    if not pairs:
        return np.inf, ("", "")
    best, who = np.inf, ("", "")
    for k in np.argsort(sph, kind="stable"):
        if sph[k] > best:
            break
        i, j = pairs[k]
        if cs.pair_distance(i, j, static, poses, hull, "hull") - HULL_SLACK > best:
            continue
        d = cs.pair_distance(i, j, static, poses, ex)
        if d < best:
            best = d
            who = (cs.bodies[i].name, cs.static[j].name if static else cs.bodies[j].name)
    return best, who
