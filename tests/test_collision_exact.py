"""Exact distances between boxes where FCL's GJK is wrong, against a convex QP solved here (cvxpy +
Clarabel: min ‖x − y‖ over the two boxes).

FCL's box–box distance overestimates by millimetres when faces are coplanar — a spindle housing
ending flush with the table edge read 12.1 mm for a true 0.38 mm, so a posture was "verified" with the
housing inside the cell's 10 mm clearance. The scene now measures box pairs with its own exact
routine (collision.boxes).
"""

import itertools

import cvxpy as cp
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import stiffpose as sp
from conftest import ROOT
from stiffpose.collision.boxes import box_box

CELL = ROOT / "scenarios/cells/m10ia_drilling_cell.toml"


def qp_distance(s1, T1, s2, T2) -> float:
    x, y = cp.Variable(3), cp.Variable(3)
    cons = [cp.abs(T1[:3, :3].T @ (x - T1[:3, 3])) <= np.asarray(s1) / 2,
            cp.abs(T2[:3, :3].T @ (y - T2[:3, 3])) <= np.asarray(s2) / 2]
    p = cp.Problem(cp.Minimize(cp.norm(x - y)), cons)
    p.solve(solver="CLARABEL")
    return float(p.value)


def scene_distance(s1, T1, s2, T2) -> float:
    """What the scene computes for two boxes (collision.boxes)."""
    return float(box_box(np.ascontiguousarray(T1, float), np.asarray(s1, float) / 2,
                         np.ascontiguousarray(T2, float), np.asarray(s2, float) / 2))


def _T(R, p):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def test_coplanar_boxes_measure_what_the_qp_says():
    """A 90 × 90 × 150 mm box turned about its long axis, its end face flush with a table edge (x = 0.55),
    just above the table top: the configurations where GJK was wrong by up to 8 mm."""
    rng = np.random.default_rng(1)
    table, T_table = [0.8, 1.0, 0.55], _T(np.eye(3), [0.95, 0.0, 0.275])
    worst = 0.0
    for k in range(60):
        R = Rotation.from_euler("y", 90, degrees=True).as_matrix() @ Rotation.from_euler("z", rng.uniform(0, np.pi)).as_matrix()
        T = _T(R, [0.475, rng.uniform(-0.4, 0.4), 0.55 + rng.uniform(0.04, 0.09)])
        ref = qp_distance([0.09, 0.09, 0.15], T, table, T_table)
        got = scene_distance([0.09, 0.09, 0.15], T, table, T_table)
        worst = max(worst, abs(got - ref))
    assert worst < 1e-6, worst


def test_nested_and_crossing_boxes_are_overlaps():
    big, small = [1.0, 1.0, 1.0], [0.1, 0.1, 0.1]
    I = np.eye(4)
    assert scene_distance(small, I, big, I) == 0.0 and scene_distance(big, I, small, I) == 0.0     # nested
    rod_x, rod_y = [2.0, 0.1, 0.1], [0.1, 2.0, 0.1]                                                 # a plus sign
    assert scene_distance(rod_x, I, rod_y, I) == 0.0
    for s in itertools.product([-1, 1], repeat=3):                                                  # apart
        p = np.array(s) * 0.8
        assert scene_distance(small, _T(np.eye(3), p), big, I) == pytest.approx(
            qp_distance(small, _T(np.eye(3), p), big, I), abs=1e-7)


def test_the_flush_housing_posture_is_not_feasible():
    """The posture the planner once returned for a fixture-face hole 51 mm above the table: the housing
    is 0.38 mm from the table edge (QP), inside the 10 mm clearance."""
    cell = sp.load_scenario(CELL)
    cs = cell.collision()
    q = np.array([0.7955438187355508, -0.4678586144061243, -1.3817105040874509, 2.2307026880319225,
                  -1.1291517213310573, -1.198208263023588])
    poses = cs.body_poses(q)
    i = next(k for k, b in enumerate(cs.bodies) if b.name == "spindle housing")
    j = next(k for k, s in enumerate(cs.static) if s.name == "worktable")
    ref = qp_distance([0.09, 0.09, 0.15], poses[i], [0.8, 1.0, 0.55], cs.static[j].T_local)
    assert ref == pytest.approx(3.81e-4, abs=2e-5)
    assert cs.pair_distance(i, j, True, poses, cs.objects(poses, "exact")) == pytest.approx(ref, abs=1e-6)
    assert not cs.feasible(q) and not cs.report(q).ok
    r = sp.plan_posture(cell, sp.Hole([0.62, 0.30615, 0.60087], [1, 0, 0], thrust=200.0, torque=2.0))
    assert r.status == "infeasible"


def test_random_box_pairs_measure_what_the_qp_says():
    rng = np.random.default_rng(4)
    worst, overlaps = 0.0, 0
    for k in range(120):
        s1, s2 = rng.uniform(0.02, 0.8, 3), rng.uniform(0.02, 0.8, 3)
        T1 = _T(Rotation.random(random_state=int(rng.integers(1e9))).as_matrix(), np.zeros(3))
        T2 = _T(np.eye(3) if k % 3 == 0 else Rotation.random(random_state=int(rng.integers(1e9))).as_matrix(),
                rng.normal(size=3) * 0.5)
        ref = qp_distance(s1, T1, s2, T2)
        got = scene_distance(s1, T1, s2, T2)
        if ref < 1e-7:
            overlaps += 1
            assert got == 0.0
        else:
            worst = max(worst, abs(got - ref))
    assert worst < 1e-6 and 10 < overlaps < 110, (worst, overlaps)


def test_boxes_apart_only_along_an_edge_cross_axis():
    """Two unit cubes that no face normal separates, only the cross product of two edges: 0.114 m apart
    by the QP (a separating-axis test without the 9 edge axes calls them overlapping)."""
    Ra = [[-0.2515151884889347, 0.3269675755437643, 0.9109513238929993],
          [0.21591845485740324, -0.8985318439952926, 0.3821253016726454],
          [0.9434613562893642, 0.2928015195818688, 0.15539607240590536]]
    Rb = [[-0.32321236357065974, 0.5011643251243592, 0.8027254121165676],
          [-0.7794645693830902, -0.6220021349115362, 0.07448710789072777],
          [0.5366272012407697, -0.601620863491399, 0.5916786150439797]]
    Ta, Tb = _T(np.array(Ra), np.zeros(3)), _T(np.array(Rb), [1.4529107404227817, -0.7039484482276696, -0.08531662823445843])
    ref = qp_distance([1, 1, 1], Ta, [1, 1, 1], Tb)
    assert ref == pytest.approx(0.1137, abs=2e-4)
    assert scene_distance([1, 1, 1], Ta, [1, 1, 1], Tb) == pytest.approx(ref, abs=1e-6)


def test_hull_distances_are_trusted_only_with_their_slack():
    """A mesh's convex hull is a lower bound of its distance — but FCL's GJK reads hull–box distances
    slightly long (21 µm seen here); the scene lets a hull clear a pair only HULL_SLACK (1 mm) beyond the
    threshold, ten times what random postures of the bundled cell show."""
    from stiffpose.collision.distance import HULL_SLACK
    cell = sp.load_scenario(CELL)
    cs = cell.collision()
    worst = 0.0
    for q in np.random.default_rng(3).uniform(cell.robot.lower, cell.robot.upper, (200, 6)):
        P = cs.body_poses(q)
        ex, hu = cs.objects(P, "exact"), cs.objects(P, "hull")
        for i, j in cs.obstacle_pairs:
            d = cs.pair_distance(i, j, True, P, ex)
            if 0 < d < 0.05:
                worst = max(worst, cs.pair_distance(i, j, True, P, hu, "hull") - d)
    assert worst < HULL_SLACK / 10, worst


def test_self_pair_sphere_bounds_are_the_norm_of_the_centres_to_the_bit():
    """The self pairs' sphere bounds (computed one coordinate at a time) are, bit for bit,
    ``min over the pair's spheres of np.linalg.norm(c_a − c_b) − r_a − r_b`` at 600 postures (the drill
    job's cell, its drill as a body; small to large joint offsets from home)."""
    prob = sp.load_problem("drill_job")
    cs = prob.scenario.moving().collision()
    rng = np.random.default_rng(11)
    q = np.asarray(prob.home, float) + rng.normal(0.0, 1.0, (600, 6)) * rng.choice([0.05, 0.5, 2.0], (600, 1))
    _, ls = cs.lower_bounds(q)
    C = cs.spheres(cs.body_poses(q))[0]
    want = np.minimum.reduceat(np.linalg.norm(C[:, cs._sa] - C[:, cs._sb], axis=-1) - cs._rad[cs._sa]
                               - cs._rad[cs._sb], cs._sseg, axis=1)
    assert ls.shape == (600, len(cs.self_pairs)) and ls.tobytes() == want.tobytes()


def test_obstacle_sphere_bounds_are_the_numpy_box_gaps_to_the_bit():
    """The obstacle pairs' sphere bounds (compiled: collision.sphere_kernels) are, bit for bit, the numpy
    expressions written out — each sphere centre in the box's frame ``(c − t) @ R``, the gap
    ``max(|·| − h, 0)``, ``√(einsum(g, g)) − r``, the least over each body's spheres — at 600 postures of
    the drill job's cell (its drill as a body), one box turned 0.4 rad off the world's axes added."""
    from stiffpose.scenario import Geometry
    prob = sp.load_problem("drill_job")
    T = np.eye(4)
    T[:3, :3] = [[np.cos(0.4), -np.sin(0.4), 0.0], [np.sin(0.4), np.cos(0.4), 0.0], [0.0, 0.0, 1.0]]
    T[:3, 3] = [0.9, 0.2, 0.6]
    cs = prob.scenario.moving().collision().with_obstacles([Geometry("turned", T, size=np.array([0.2, 0.3, 0.1]))])
    assert cs._box_turned.tolist() == [False] * (len(cs._boxes) - 1) + [True]
    rng = np.random.default_rng(12)
    q = np.asarray(prob.home, float) + rng.normal(0.0, 1.0, (600, 6)) * rng.choice([0.05, 0.5, 2.0], (600, 1))
    lo, _ = cs.lower_bounds(q)
    C = cs.spheres(cs.body_poses(q))[0]
    X, d = C.reshape(-1, 3), np.full((600, len(cs._rad), len(cs.static)), np.inf)
    for b, j in enumerate(cs._boxes):
        gap = np.maximum(np.abs((X - cs._box_t[b]) @ cs._box_R[b]) - cs._box_h[b], 0.0)
        d[:, :, j] = np.sqrt(np.einsum("ij,ij->i", gap, gap)).reshape(600, -1) - cs._rad[None, :]
    want = np.minimum.reduceat(d, cs._seg, axis=1)[:, cs._pair_o[:, 0], cs._pair_o[:, 1]]
    assert lo.shape == (600, len(cs.obstacle_pairs)) and lo.tobytes() == want.tobytes()


def test_the_obstacle_clearance_is_the_report_s_and_the_oracle_s():
    """CollisionScene.obstacle_clearance (what a job's holes report: the self pairs are proven free by
    then) is the report's clearance and pair to the bit, and the least distance of the URDF oracle's
    triangles (its own FK, every link and tool box against every obstacle) to 1e-6 m, at random postures
    near the table and far from it."""
    import oracle
    cell = sp.load_scenario(CELL)
    cs = cell.collision()
    g = np.random.default_rng(21)
    base = np.array([0.0, 0.4, -0.2, 0.0, -1.4, 0.0])
    apart = 0
    for k in range(10):
        q = base + g.normal(0, 0.25 if k % 2 else 0.6, 6)
        rep = cs.report(q)
        d, pair = cs.obstacle_clearance(q)
        assert (d, pair) == (rep.clearance, rep.closest)
        ref = oracle.body_obstacle_distances(q, CELL)
        assert d == pytest.approx(min(ref.values()), abs=1e-6)
        if d > 1e-6:                                   # in contact several pairs are at 0
            assert pair == min(ref, key=ref.get)
            apart += 1
    assert apart >= 4
