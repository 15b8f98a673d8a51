"""Every body that moves (link_1 … link_6 and the tool) keeps the clearance to every obstacle,
checked by an oracle that imports nothing from stiffpose (tests/oracle.py: URDF FK + FCL)."""

import numpy as np
import pytest

import stiffpose as sp
from stiffpose.planning import placement as PL
from conftest import ROOT
import oracle

OPEN = ROOT / "scenarios/cells/m10ia_open_cell.toml"
DRILL = ROOT / "scenarios/cells/m10ia_drilling_cell.toml"
PLACEMENT = ROOT / "problems/worktable_placement.toml"


def _table_box(problem, pose):
    g = problem.table_geometry(pose)
    return ("worktable", np.asarray(g.size, float), np.asarray(g.T, float))


def test_scene_checks_link_1_against_obstacles():
    cs = sp.load_scenario(OPEN).collision()
    names = {cs.bodies[i].name for i, _ in cs.obstacle_pairs}
    assert "link_1" in names and "base_link" not in names


def test_a_posture_with_link_1_in_the_table_is_rejected():
    # table centre 0.56 m in front of J1: at q1 = -0.52 link_1 (0.26 m from the axis, below the
    # 0.55 m top) is inside the table; the rest of the arm is above it
    p = sp.load_problem(PLACEMENT).spec
    pose = [0.56, 0.0, 0.0]
    q = np.array([-0.52, 0.0, 0.0, 0.0, 0.0, 0.0])
    d = oracle.body_obstacle_distances(q, OPEN, [_table_box(p, pose)])
    assert d[("link_1", "worktable")] == 0.0
    assert min(v for (b, o), v in d.items() if o == "worktable" and b != "link_1") > 0.01
    cs = p.scenario.with_obstacles([p.table_geometry(pose)]).collision()
    assert not cs.feasible(q)
    rep = cs.report(q)
    assert not rep.ok and rep.closest == ("link_1", "worktable") and rep.clearance == 0.0


@pytest.mark.parametrize("pose", [[0.56, 0.0, 0.0], [0.62, -0.1, 0.2], [0.75, 0.2, -0.3]])
def test_placement_postures_keep_every_body_clear(pose):
    p = sp.load_problem(PLACEMENT).spec
    obj, res, why = PL.evaluate_placement(p, np.array(pose))
    box = _table_box(p, pose)
    for r in res:
        if r.status != "optimal":
            continue
        d = oracle.body_obstacle_distances(r.q, OPEN, [box])
        worst = min(d, key=d.get)
        assert d[worst] >= p.scenario.clearance - 1e-9, (r.hole.name, worst, d[worst])
        assert r.clearance == pytest.approx(d[worst], abs=1e-7)
        assert tuple(r.closest) == worst


def test_report_names_the_closest_pair_like_the_oracle():
    cs = sp.load_scenario(DRILL).collision()
    rng = np.random.default_rng(3)
    robot = cs.robot
    for q in rng.uniform(robot.lower, robot.upper, (12, 6)):
        rep = cs.report(q)
        d = oracle.body_obstacle_distances(q, DRILL)
        worst = min(d, key=d.get)
        assert rep.clearance == pytest.approx(d[worst], abs=1e-7)
        if d[worst] > 1e-6:
            assert rep.closest == worst
        s = oracle.self_distances(q, DRILL)
        assert rep.self_distance == pytest.approx(min(s.values()), abs=1e-7)


def test_zero_clearance_still_forbids_contact():
    from stiffpose.scenario import Geometry, bare_scenario
    from stiffpose.frames import transform
    robot = sp.load_robot("fanuc_m10ia")
    floor = Geometry("floor", transform(p=[0.3, 0.0, -0.025]), size=np.array([4.0, 4.0, 0.05]))
    scene = bare_scenario(robot, clearance=0.0).with_obstacles([floor])
    q = np.array([0.0, 1.4, -0.2, 0.0, 0.5, 0.0])          # arm reaching down into the floor
    d = oracle.body_obstacle_distances(q, OPEN)             # the open cell has the same floor
    assert min(v for (b, o), v in d.items() if o == "floor") == 0.0
    cs = scene.collision()
    assert not cs.feasible(q) and not cs.report(q).ok


def test_violations_name_every_pair_the_oracle_finds_too_close():
    """The infeasible-hole diagnosis (`collision.nearest.violations`, which skips pairs its sphere bounds
    prove clear) names exactly the body–obstacle pairs an independent URDF-FK + FCL computation finds
    closer than the clearance, at postures that reach into the cell."""
    from stiffpose.collision.nearest import violations
    cell = ROOT / "scenarios/cells/m10ia_drilling_cell.toml"
    s = sp.load_scenario(cell)
    cs = s.collision()
    g = np.random.default_rng(7)
    Q = g.uniform(s.robot.lower * 0.7, s.robot.upper * 0.7, (40, 6))
    seen = 0
    for q in Q:
        mine = {(a, b) for a, b, d, _ in violations(cs, q) if b in {o.name for o in s.obstacles}}
        ref = {k for k, d in oracle.body_obstacle_distances(q, cell).items() if d < s.clearance - 1e-6}
        near = {k for k, d in oracle.body_obstacle_distances(q, cell).items() if abs(d - s.clearance) <= 1e-6}
        assert ref <= mine <= ref | near, (q, mine ^ ref)
        seen += bool(ref)
    assert seen >= 5                                     # the postures do collide, so the check means something
