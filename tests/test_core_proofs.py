"""The tool-axis core proofs (collision.core) against the oracle: every posture a proof rules out
really fails — URDF FK and FCL on the meshes and boxes placed by it, written in tests/oracle.py.

The postures are generated with the package's IK and checked on the oracle's FK first; the verdict
(collides or comes closer than the clearance) is the oracle's alone.
"""

import numpy as np
import pytest

import oracle
import stiffpose as sp
from conftest import ROOT
from stiffpose.collision.core import blocked_directions, core_cylinders, core_hits_arm
from stiffpose.frames import rot_z, transform
from stiffpose.planning.candidates import tool_frames

CELL = ROOT / "scenarios/cells/m10ia_drilling_cell.toml"
TCP = (0.0, 0.0, 0.22)


@pytest.fixture(scope="module")
def cell():
    return sp.load_scenario(CELL)


def _postures(robot, point, d, turns=4):
    """Every IK solution drilling ``point`` along ``d`` at ``turns`` turns about the axis, checked on the oracle."""
    R = tool_frames(np.asarray(d, float)[None])[0][None] @ rot_z(np.arange(turns) * 2 * np.pi / turns)
    T = transform(R, np.broadcast_to(point, (turns, 3)))
    s = robot.ik(T)
    q = s.rows
    for x in q:
        Tx = oracle.tcp_pose(x, TCP)
        assert np.abs(Tx[:3, 3] - point).max() < 1e-9 and Tx[:3, 2] @ d > 1 - 1e-9
    return q


def test_the_core_is_inside_the_tool_boxes(cell):
    """Cylinders about the TCP axis within the spindle housing and the chuck (cell file: 90 × 90 × 150 mm
    at 75 mm, 30 × 30 × 50 mm at 175 mm on tool0; TCP 220 mm out), then the flange's (link_6's mesh)."""
    c = core_cylinders(cell.collision())
    np.testing.assert_allclose(c[:2], [(0.045, -0.22, -0.07), (0.015, -0.07, -0.02)], atol=2e-6)
    assert all(r < 0.045 and -0.22 < t0 < t1 < -0.02 for r, t0, t1 in c[:2])    # strictly inside (inset)
    assert len(c) == 3


def test_the_flange_core_is_inside_the_flange_mesh(cell):
    """The flange's core, placed by the oracle's FK at two postures and two turns of J6, lies inside
    link_6's mesh (trimesh's inside test on 4000 points of the cylinder, its surface included), and is
    not a sliver: within 0.5 mm of the disc's radius (31 mm), 10 mm of its 12.5 mm thickness."""
    import trimesh
    r, t0, t1 = core_cylinders(cell.collision())[2]
    assert 0.0305 < r < 0.031 and 0.010 < t1 - t0 < 0.0125
    assert r == pytest.approx(0.03096, abs=5e-6) and t1 - t0 == pytest.approx(0.01125, abs=5e-6)   # docs/posture.md
    _, meshes = oracle.urdf_model()
    mesh = trimesh.load(str(meshes["link_6"]), force="mesh")
    g = np.random.default_rng(5)
    n = 4000
    rho, phi, t = r * np.sqrt(g.random(n)), g.random(n) * 2 * np.pi, g.uniform(t0, t1, n)
    rho[: n // 4] = r                                                      # a quarter on the mantle
    pts = np.c_[rho * np.cos(phi), rho * np.sin(phi), t, np.ones(n)]      # the TCP frame
    for q in ([0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.3, -0.2, 0.4, 1.0, -0.7, 2.5]):
        for turn in (0.0, 1.1):
            x = np.array(q) + [0, 0, 0, 0, 0, turn]
            P = oracle.link_poses(x)
            local = (np.linalg.inv(P["link_6"]) @ oracle.tcp_pose(x, TCP) @ pts.T).T[:, :3]
            assert mesh.contains(local).all()
    bigger = np.c_[(r + 1e-3) * np.cos(phi), (r + 1e-3) * np.sin(phi), t, np.ones(n)]
    P = oracle.link_poses(np.zeros(6))
    local = (np.linalg.inv(P["link_6"]) @ oracle.tcp_pose(np.zeros(6), TCP) @ bigger.T).T[:, :3]
    assert not mesh.contains(local).all()                                 # 1 mm wider is outside


def test_a_blocked_direction_fails_in_every_branch_and_turn(cell):
    cs = cell.collision()
    rng = np.random.default_rng(7)
    cases = []
    for _ in range(60):
        p = rng.uniform([0.2, -0.8, 0.0], [1.3, 1.2, 1.2])
        dirs = rng.normal(size=(30, 3))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        hit = blocked_directions(cs, p, dirs)
        cases += [(p, dirs[k], cs.static[hit[k]].name) for k in np.flatnonzero(hit >= 0)]
    assert len(cases) > 100                                   # the proof fires often in this cell
    checked = 0
    for p, d, name in cases[::40]:
        for q in _postures(cell.robot, p, d):
            assert not oracle.obstacles_clear(q, CELL, cell.clearance, obstacle=name), (p, d, name)
            checked += 1
    assert checked >= 10, checked
    # and it does not fire where the tool is clear: a table-top hole drilled straight down
    assert blocked_directions(cs, [0.75, -0.2, 0.55], np.array([[0, 0, -1.0]])).tolist() == [-1]
    assert sp.plan_posture(cell, sp.Hole([0.75, -0.2, 0.55], [0, 0, -1])).status == "optimal"


def test_a_core_that_touches_the_arm_fails_at_every_turn(cell):
    """Where the core touches an arm link at one turn, the tool box touches it at every turn of J6."""
    cs = cell.collision()
    r = cell.robot
    rng = np.random.default_rng(11)
    found = []
    while len(found) < 6:
        p = rng.uniform([0.2, -0.8, 0.3], [1.0, 1.0, 1.3])
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        T = transform(tool_frames(d[None])[0], p)
        q, v, _ = r.ik_candidates(T)
        for s in np.flatnonzero(v):
            link = core_hits_arm(cs, q[s], T)
            if link is not None:
                found.append((q[s], link))
    tool = ("spindle housing", "chuck", "link_6")
    for q, link in found:
        for g in np.deg2rad(np.arange(0, 360, 45.0)):
            x = q.copy()
            x[5] += g
            dist = oracle.self_distances(x, CELL)
            assert min(dist[(link, t)] for t in tool) <= 0.0, (q, link, g)


def test_the_flange_core_alone_proves_a_folded_wrist():
    """The robot without a tool (the dissertation's scene, TCP on the flange): the flange's core is its
    only core, and where it touches an arm link at one turn, link_6 touches that link at all 8 turns
    of J6 by the oracle (URDF FK, FCL on the meshes)."""
    robot = sp.load_robot("fanuc_m10ia")
    cs = sp.scenario.thesis_scene(robot).collision()
    assert cs.core_names == ("link_6",)
    rng = np.random.default_rng(3)
    found = []
    for _ in range(4000):
        if len(found) >= 6:
            break
        p = rng.uniform([0.2, -0.8, 0.3], [1.0, 1.0, 1.3])
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        T = transform(tool_frames(d[None])[0], p)
        q, v, _ = cs.robot.ik_candidates(T)
        for s in np.flatnonzero(v):
            link = core_hits_arm(cs, q[s], T)
            if link is not None:
                found.append((q[s], link))
    assert len(found) >= 6
    for q, link in found:
        for g in np.deg2rad(np.arange(0, 360, 45.0)):
            x = q.copy()
            x[5] += g
            assert oracle.self_distances(x, CELL)[(link, "link_6")] <= 0.0, (q, link, g)
