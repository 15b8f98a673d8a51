"""What the job report compares and what the job drills, against independent truths: the URDF + FCL
oracle (tests/oracle.py) for collisions — the drill bit included —, a deflection recomputed here from the
URDF's finite-difference Jacobian, flips counted here, and the bundled job (the session's
``drill_job_result``): its deflection bound, its baselines planned like the job, both plans shown."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import oracle
import stiffpose as sp
from conftest import ROOT

CELL = ROOT / "scenarios/cells/m10ia_drilling_cell.toml"
#: a B1 and an F3 standoff posture of a 4 × 3 plate + the fixture face (benchmarks/job.py fifteen_holes)
#: between which only a 0.15 m lift of the retract-height strategy is free
QB1 = [-0.37724905964235894, 0.234334411671004, -0.23879400001215934, -3.141592653589793, 1.0976679151117341,
       2.471644162035555]
QF3 = [0.9888912086550108, -0.5233002502689107, -1.272959138592368, -1.1493717390924014, 1.1567947601355884,
       5.967349076112858]


def _min_distance(path, drill=True, steps=40):
    """The least oracle distance of any moving body (with the drill bit) to any obstacle along the joint
    polyline ``path`` (``steps`` samples per segment)."""
    out = np.inf
    for a, b in zip(path[:-1], path[1:]):
        for t in np.linspace(0.0, 1.0, steps):
            out = min(out, min(oracle.body_obstacle_distances(a + t * (b - a), CELL, drill=drill).values()))
    return out


@pytest.fixture(scope="module")
def cell():
    return sp.load_scenario(CELL)


def test_the_lift_height_is_searched(cell):
    """Of the fixed heights 0.1, 0.2, 0.35 and 0.5 m none frees the move — lifted 0.1 m it collides (the
    oracle finds a sample inside the clearance), and the F3 posture cannot rise 0.2 m straight up in its
    branch (its wrist would flip on the way: a joint step of over 2 rad) —; the strategy's search finds the 0.15 m lift, and the oracle finds it clear."""
    from stiffpose.job.linear import linear_path
    from stiffpose.job.timing import limits_of
    from stiffpose.job.transitions import lift_options, via_points
    scene = cell.moving()
    a, b = np.array(QB1), np.array(QF3)
    v = via_points(scene, a, b, np.zeros(6), sampler=False, limits=limits_of(scene.robot))
    assert v.how == "lift 0.15 m", v.how
    assert _min_distance(np.stack([a] + v.points + [b])) >= scene.clearance / 2
    old = {how: vias for _, vias, how in lift_options(scene.robot, a, b, limits_of(scene.robot))
           if how in ("lift 0.1 m", "lift 0.2 m", "lift 0.35 m", "lift 0.5 m")}
    assert set(old) == {"lift 0.1 m"}
    assert _min_distance(np.stack([a] + old["lift 0.1 m"] + [b]), steps=25) < scene.clearance
    T = scene.robot.fk(b)
    T[2, 3] += 0.2
    p = linear_path(scene.robot, b, T, step=0.01)
    assert not p.ok and "change configuration" in p.reason
    assert np.abs(np.diff(p.q, axis=0)).max() < 0.05                  # the reachable part is smooth


def test_a_hole_inside_the_block_is_refused_and_the_drill_bit_named(cell):
    """A hole 5 mm below the fixture block's top face: the drill bit in front of the point is inside the
    block at every posture (the oracle: the drill box overlaps it at each IK posture); the planner says
    so instead of planning it with the chuck's clearance."""
    h = sp.Hole([0.70, 0.30, 0.745], [0, 0, -1], thrust=250.0)
    r = sp.plan_posture(cell, h)
    assert r.status == "infeasible"
    assert "the drill bit meets 'fixture block' in front of the hole: the hole's point is inside" in r.reason
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])                  # the tool's z straight down
    T[:3, 3] = h.point
    sols = cell.robot.ik(T)
    assert len(sols.q)
    for q in sols.q[:4]:
        d = oracle.body_obstacle_distances(q, CELL, drill=True)
        assert d[("drill bit", "fixture block")] == 0.0


def _oblique(theta_deg, depth=0.0):
    """A table-top hole of the bundled cell whose axis is ``theta_deg`` off the surface normal (tilted
    toward +y), its point ``depth`` [m] below the surface."""
    t = np.deg2rad(theta_deg)
    return sp.Hole([0.75, -0.2, 0.55 - depth], [0.0, np.sin(t), -np.cos(t)], thrust=250.0)


@pytest.mark.parametrize("theta_deg", [10.0, 20.0, 25.0])
def test_an_oblique_hole_is_drilled_the_bit_entering_its_own_bore(cell, theta_deg):
    """Drilled θ off the surface's normal, the bit's rim meets the table before its tip reaches the hole
    point — material the bit is about to cut, not a collision: the hole is planned (it was refused while
    the whole bit in front of the tip was held to contact).  On the oracle (URDF FK, FCL on the meshes):
    every other body keeps the cell's clearance to every obstacle, the drill box touches no obstacle but
    the table, and no corner of it lies deeper in the table than its rim's dip, r·√2·sin θ (a square
    prism of side 2r) — and some corner does dip (the case the old check refused)."""
    r = sp.plan_posture(cell, _oblique(theta_deg))
    assert r.status == "optimal", r.reason
    d = oracle.body_obstacle_distances(r.q, CELL, drill=True)
    for (body, obstacle), v in d.items():
        if body != "drill bit":
            assert v >= cell.clearance - 1e-9, (body, obstacle, v)
        elif obstacle != "worktable":
            assert v > 0.0, (obstacle, v)
    tool, obs = oracle.read_cell(CELL, drill=True)
    name, size, T = next(b for b in tool if b[0] == "drill bit")
    Tw = oracle.link_poses(r.q)["tool0"] @ T
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * size / 2
    z = (corners @ Tw[:3, :3].T + Tw[:3, 3])[:, 2]
    dip = 0.5 * size[0] * np.sqrt(2) * np.sin(np.deg2rad(theta_deg))
    assert 0.0 < 0.55 - z.min() <= dip + 1e-9


def test_a_steeper_hole_is_refused_by_the_chuck_not_the_bit(cell):
    """At 30° the chuck's core (radius 15 mm, from 20 mm behind the tip) comes down to
    20 cos 30° − 15 sin 30° = 9.82 mm above the table — inside the 10 mm clearance (closed form): refused,
    the chuck named, not the drill bit."""
    assert 20 * np.cos(np.deg2rad(30)) - 15 * np.sin(np.deg2rad(30)) < 1e3 * cell.clearance
    r = sp.plan_posture(cell, _oblique(30.0))
    assert r.status == "infeasible" and "the chuck" in r.reason and "drill bit" not in r.reason, r.reason


def test_an_oblique_hole_below_the_surface_is_still_refused(cell):
    """The same 20° hole with its point 1 mm inside the table: the bit's axis lies in the table in front
    of the point — refused, the drill bit named."""
    r = sp.plan_posture(cell, _oblique(20.0, depth=0.001))
    assert r.status == "infeasible" and "the drill bit meets 'worktable'" in r.reason, r.reason


def test_a_mesh_table_gives_the_oblique_hole_the_box_s_answer(cell, tmp_path):
    """The table as a triangle mesh (trimesh's box, written to STL) instead of a box: the host's face
    is then its nearest triangle and the bit behind its entry is checked on the mesh — the same plan
    as with the box, and the same refusal of the buried hole."""
    import trimesh
    from dataclasses import replace
    from stiffpose.scenario import Geometry
    i = next(k for k, g in enumerate(cell.obstacles) if g.name == "worktable")
    g = cell.obstacles[i]
    path = tmp_path / "table.stl"
    trimesh.creation.box(extents=g.size).export(path)
    obstacles = list(cell.obstacles)
    obstacles[i] = Geometry("worktable", g.T, mesh=path)
    mesh_cell = replace(cell, obstacles=tuple(obstacles))
    a, b = sp.plan_posture(cell, _oblique(20.0)), sp.plan_posture(mesh_cell, _oblique(20.0))
    assert b.status == a.status == "optimal" and b.objective == pytest.approx(a.objective, rel=1e-9)
    assert np.allclose(b.q, a.q, atol=1e-9)
    buried = sp.plan_posture(mesh_cell, _oblique(20.0, depth=0.001))
    assert buried.status == "infeasible" and "the drill bit meets 'worktable'" in buried.reason, buried.reason


def test_the_tool_body_that_collides_is_named(cell):
    """A hole 20 mm beside the fixture block: the 90 mm spindle housing comes within the clearance of the
    block at every posture (oracle, 12 turns about the axis) — the reason names the housing, not "the
    tool's own axis"."""
    from stiffpose.frames import rot_z, transform
    h = sp.Hole([0.60, 0.30, 0.55], [0, 0, -1], thrust=250.0)
    r = sp.plan_posture(cell, h)
    assert r.status == "infeasible" and "the spindle housing" in r.reason and "'fixture block'" in r.reason
    assert "axis runs through" not in r.reason
    R = np.diag([1.0, -1.0, -1.0]) @ rot_z(np.deg2rad(np.arange(0, 360, 30.0)))
    sols = cell.robot.ik(transform(R, np.broadcast_to(h.point, (12, 3))))
    qs = sols.q[sols.valid]
    assert len(qs)
    for q in qs[:: max(1, len(qs) // 8)]:
        assert oracle.body_obstacle_distances(q, CELL)[("spindle housing", "fixture block")] < cell.clearance


def test_the_drill_bit_is_a_body_on_every_joint_move(cell):
    """5 mm above a plate hole the chuck is 25 mm clear but the drill's tip only 5 mm (oracle): the
    posture is fine at the hole (the drill is in its bore), but a joint move that ends there violates the
    clearance, and the check names the drill bit."""
    from stiffpose.job.motion import check_path
    h = sp.plan_posture(cell, sp.Hole([0.95, -0.15, 0.55], [0, 0, -1], thrust=250.0), baselines=False)
    T = cell.robot.fk(h.q)
    T[2, 3] += 0.005
    q = min(cell.robot.ik(T).q, key=lambda x: np.abs(x - h.q).max())
    d = oracle.body_obstacle_distances(q, CELL, drill=True)
    assert d[("drill bit", "worktable")] == pytest.approx(0.005, abs=1e-6)
    assert d[("chuck", "worktable")] == pytest.approx(0.025, abs=1e-6)
    assert cell.collision().feasible(q) and not cell.moving().collision().feasible(q)
    above = q.copy()
    above[1] -= 0.3                                        # J2 back: the tool well clear of the table
    chk = check_path(cell.moving(), np.stack([above, q]))
    assert not chk.ok and chk.pair == ("drill bit", "worktable")


JOB = """
kind = "job"
scenario = "{cell}"
angle_unit = "deg"
home = [0, 0, 0, 0, 0, 0]
[process]
thrust = 250.0
gamma_step_deg = 90.0
{extra}
[output]
formats = ["csv", "program"]
[[holes]]
name = "P1"
point = [0.95, -0.15, 0.55]
axis = [0.0, 0.0, -1.0]
[[holes]]
name = "FAR"
point = [2.5, 0.0, 0.55]
axis = [0.0, 0.0, -1.0]
[[holes]]
name = "P2"
point = [1.05, 0.05, 0.55]
axis = [0.0, 0.0, -1.0]
[[holes]]
name = "INSIDE"
point = [0.70, 0.30, 0.745]
axis = [0.0, 0.0, -1.0]
"""


def test_a_job_plans_the_holes_that_can_be_drilled(tmp_path):
    """Two holes out of reach or inside the fixture: the job drills the other two, lists those with the
    reason, writes the programs for the two, and its status says partial (exit 4); --strict and
    [process] all_holes = true keep all-or-nothing (exit 1, naming the first hole that fails)."""
    from stiffpose.cli import app
    f = tmp_path / "job.toml"
    f.write_text(JOB.format(cell=CELL, extra=""))
    res = CliRunner().invoke(app, ["job", str(f), "--out", str(tmp_path / "o"), "--json"])
    assert res.exit_code == 4, res.stderr
    d = json.loads(res.stdout)
    assert d["status"] == "partial" and sorted(h["name"] for h in d["holes"]) == ["P1", "P2"]
    why = {s["name"]: s["reason"] for s in d["skipped"]}
    assert why.keys() == {"FAR", "INSIDE"}
    assert "out of reach" in why["FAR"] and "the drill bit meets 'fixture block'" in why["INSIDE"]
    assert "FAR" in d["reason"] and "INSIDE" in d["reason"]
    ls = (tmp_path / "o" / "job.ls").read_text()
    assert "P1" in ls and "P2" in ls and "FAR" not in ls and "INSIDE" not in ls
    assert (tmp_path / "o" / "job.csv").is_file()
    strict = CliRunner().invoke(app, ["job", str(f), "--strict"])
    assert strict.exit_code == 1 and "FAR: out of reach" in " ".join(strict.stderr.split())
    f.write_text(JOB.format(cell=CELL, extra="all_holes = true"))
    assert CliRunner().invoke(app, ["job", str(f)]).exit_code == 1
    assert sp.Status.PARTIAL.exit_code == 4 and sp.Status.PARTIAL.answered


def test_the_default_bound_is_the_job_s_worst_necessary_deflection(drill_job_result):
    """No hole beyond the largest of the holes' own optima (C1's); within it F1 leaves its back-branch
    optimum for the front branch and the job makes no configuration change (home included, counted here
    from the postures' branches), where every hole at its own optimum needs two; both plans are in the
    report, with the same worst deflection."""
    from stiffpose.problems.job_report import comparison_table
    jp = drill_job_result.plan
    worst = max(h.optimum for h in jp.holes)
    for h in jp.holes:
        assert h.bound == pytest.approx(worst) and h.optimum * (1 - 1e-9) <= h.deflection <= worst * (1 + 1e-6)
    br = [0] + [h.branch for h in jp.holes] + [0]                      # home is front/up/noflip (branch 0)
    assert jp.flips == sum(a != b for a, b in zip(br[:-1], br[1:])) == 0
    alt = jp.alternative
    assert alt["executable"] and alt["flips"] == 2 and alt["cycle_time_s"] > jp.cycle_time
    assert alt["deflection_worst_m"] == pytest.approx(max(h.deflection for h in jp.holes), rel=1e-9)
    built = jp.compared["alternative"]
    br = [0] + [h.branch for h in built.holes] + [0]
    assert alt["flips"] == sum(a != b for a, b in zip(br[:-1], br[1:]))
    heads = [c.header for c in comparison_table(drill_job_result).columns]
    assert "this job" in heads and "every hole at its own optimum" in heads


def test_baselines_are_planned_like_the_job(drill_job_result):
    """The operator's baseline runs: its postures are on the holes with the tool along their axes (URDF
    oracle), its every joint move is clear by the oracle (the drill bit included), and where it needed
    via-points the straight move collides by the oracle; each hole's optimum in pattern order cannot run
    (F1's posture is not reached from home) and says so."""
    jp = drill_job_result.plan
    op = jp.compared["operator"]
    assert jp.baselines["operator"]["executable"] and [h.hole.name for h in op.holes] == \
        [h.name for h in drill_job_result.problem.holes]
    for h in op.holes:
        T = oracle.tcp_pose(h.q, tcp_xyz=(0, 0, 0.22))
        np.testing.assert_allclose(T[:3, 3], h.hole.point, atol=1e-9)
        assert T[:3, 2] @ h.hole.axis > 1 - 1e-9
    joints = [m for m in op.moves if m.kind == "joint"]
    for m in joints:
        for t in (0.1, 0.35, 0.5, 0.65, 0.9):
            q = m.q_path[0] + t * (m.q_path[-1] - m.q_path[0])
            assert oracle.obstacles_clear(q, CELL, 0.005, drill=True), m.label
    assert op.via and jp.baselines["operator"]["cycle_time_s"] == pytest.approx(op.cycle_time)
    routed = {m.label.split(" (via")[0] for m in joints if "(via" in m.label}
    ends = {}
    for m in joints:
        ends.setdefault(m.label.split(" (via")[0], []).append(m)
    for label in routed:
        a, b = ends[label][0].q_path[0], ends[label][-1].q_path[-1]
        assert _min_distance(np.stack([a, b]), steps=30) < 0.01, label     # the straight move collides
    opt = jp.baselines["optimum"]
    assert not opt["executable"] and opt["reason"].startswith("F1: its posture is not reached from home")
    assert jp.baseline == {"cycle_time_s": None, "flips": None}


def _oracle_deflection(q, w, k):
    """‖δp‖ [m] of posture q under wrench w (world), K = diag(k): J K⁻¹ Jᵀ w with the URDF's finite-
    difference Jacobian at the TCP."""
    J = oracle.jacobian_fd(q, tcp_xyz=(0, 0, 0.22))
    return float(np.linalg.norm((J @ np.linalg.solve(np.diag(k), J.T @ w))[:3]))


def test_a_tolerance_widens_the_candidates_and_buys_cycle_time(cell):
    """Every hole at its own optimum, widened by 0 %, 10 % and 17 %: each candidate's deflection (recomputed
    here from the URDF) within the bound, the candidate sets growing, and the exact order × choice cycle
    never longer; at 17 % F1's front posture (18.41 µm, 16.7 % above its back-branch optimum) joins and
    the configuration changes drop from 2 to 0."""
    from stiffpose.job.sequence import hole_candidates, sequence
    from stiffpose.job.tables import move_tables
    from stiffpose.job.timing import limits_of
    prob = sp.load_problem("drill_job")
    holes = [h for h in prob.holes if h.name in ("A3", "B2", "F1", "F2", "C1")]
    lim = limits_of(cell.robot)
    opts = [sp.plan_posture(cell, h, baselines=False) for h in holes]
    out = []
    for tol in (0.0, 0.1, 0.17):
        cands = [hole_candidates(cell, h, o, tol, 60.0) for h, o in zip(holes, opts)]
        for h, o, c in zip(holes, opts, cands):
            w = h.wrench(o.axis)
            for q in c.q[:: max(1, len(c.q) // 6)]:
                assert _oracle_deflection(q, w, cell.robot.stiffness) <= o.objective * (1 + tol) * (1 + 1e-5)
        seq = sequence(cands, np.zeros(6), lim, tables=move_tables(cands, np.zeros(6), lim, 5.0, 0))
        out.append(([len(c.q) for c in cands], seq.objective, seq.flips))
    for (n0, c0, _), (n1, c1, _) in zip(out[:-1], out[1:]):
        assert all(a <= b for a, b in zip(n0, n1)) and c1 <= c0 * (1 + 1e-12)
    assert out[0][2] == 2 and out[-1][2] == 0 and out[-1][1] < out[0][1]


@pytest.mark.parametrize("bound", ["job_worst", "hole_optimum"])
def test_a_larger_flip_cost_never_gives_more_flips_on_the_bundled_job(drill_job_result, bound):
    """The bundled job's 12 holes (order and ladder alternating, not the exact search): the flips of the
    chosen order and postures never grow with the flip cost; every hole at its own optimum keeps F1 on
    the back branch, so at least two changes (into it and home)."""
    from stiffpose.job.sequence import REL_EPS, sequence
    from stiffpose.job.tables import move_tables
    jp = drill_job_result.plan
    cands = list(jp.candidates)
    lim = jp.limits
    flips = []
    for cost in (0.0, 1.0, 5.0, 50.0):
        t = move_tables(cands, np.zeros(6), lim, cost, 0)
        if bound == "hole_optimum":
            for a, c in enumerate(cands):
                for k in np.flatnonzero(c.objective > c.optimum.objective * (1 + REL_EPS)):
                    t.block(a, int(k))
        flips.append(sequence(cands, np.zeros(6), lim, tables=t).flips)
    assert flips == sorted(flips, reverse=True), flips
    assert min(flips) >= (2 if bound == "hole_optimum" else 0)


def test_the_fifteen_hole_pattern_makes_at_most_one_flip():
    """A 4 × 3 plate grid and the three fixture holes (benchmarks/job.py): at the default bound and flip
    cost at most one configuration change (home included, counted here from the branches); the figures
    docs/job.md prints."""
    import job as bench
    prob = sp.load_problem("drill_job")
    jp = bench.plan_job(prob.scenario, bench.fifteen_holes(prob), prob.home, bench.limits_of(prob.scenario.robot),
                        process=prob.process)
    br = [0] + [h.branch for h in jp.holes] + [0]
    assert jp.flips == sum(a != b for a, b in zip(br[:-1], br[1:])) <= 1
    alt, op = jp.alternative, jp.baselines["operator"]
    assert alt["flips"] == 2 and alt["cycle_time_s"] > jp.cycle_time and op["cycle_time_s"] > jp.cycle_time
    doc = " ".join((ROOT / "docs/job.md").read_text().split())
    assert (f"**{jp.cycle_time:.2f} s**, against {alt['cycle_time_s']:.2f} s with two changes for every hole at its "
            f"own optimum and {op['cycle_time_s']:.2f} s for the operator's postures") in doc


def test_the_first_run_says_the_kernels_compile(monkeypatch, tmp_path):
    """An empty numba cache: the kernels are reported missing, and a command says it compiles them (not fk,
    which runs none of them)."""
    import subprocess
    import sys
    env = {"NUMBA_CACHE_DIR": str(tmp_path / "cold"), "PYTHONPATH": str(ROOT / "src"), "PATH": "/usr/bin:/bin"}
    out = subprocess.run([sys.executable, "-c", "from stiffpose.cli.kernels import uncompiled; print(len(uncompiled()))"],
                         env=env, capture_output=True, text=True, check=True)
    assert int(out.stdout) == 14                       # kernels.CORE: IK, chain, boxes, spheres, margins, the job's
    from stiffpose.cli import app, kernels
    monkeypatch.setattr(kernels, "uncompiled", lambda: ["stiffpose.kinematics.fast._walk"])
    res = CliRunner().invoke(app, ["deflection", "0,0,0,0,0,0", "--wrench", "0,0,-100,0,0,0"])
    assert res.exit_code == 0 and "first run: numba compiles" in res.stderr
    res = CliRunner().invoke(app, ["fk", "0,0,0,0,0,0"])             # the plain kernels: nothing compiles
    assert res.exit_code == 0 and "first run" not in res.stderr
