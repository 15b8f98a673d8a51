"""Every planner on a robot without a spherical wrist: a UR5-type URDF (numerical IK), its stiffness
in the cell file, one hole, a drilling job and a worktable placement; the command line's --robot and
--stiffness.  Truths: the URDF FK written in tests/oracle.py, the UR5 closed form (tests/opw_robots.py)
and a compliance written here from a central-difference Jacobian of that FK."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import stiffpose as sp
import opw_robots as O
import oracle
from conftest import ROOT

K_MN = [14.0, 6.6, 6.8, 0.025, 0.047, 0.033]          # MN·m/rad
TCP = 0.12                                              # m along tool0's z
CELL = '''name = "ur5_cell"
[robot]
name = "ur5.urdf"
base_xyz = [0.0, 0.0, 0.5]
{stiffness}
[tool]
tcp_xyz = [0.0, 0.0, {tcp}]
[[tool.boxes]]
name = "spindle"
size = [0.06, 0.06, 0.08]
xyz = [0.0, 0.0, 0.04]
{table}
[limits]
clearance = 0.005
'''
TABLE = '''[[obstacles]]
name = "worktable"
size = [0.5, 0.6, 0.3]
xyz = [0.45, 0.0, 0.15]
'''
STIFF = f'stiffness = {K_MN}\nstiffness_unit = "MN*m/rad"'


@pytest.fixture(scope="module")
def cell(tmp_path_factory):
    d = tmp_path_factory.mktemp("ur5cell")
    (d / "ur5.urdf").write_text(O.ur5_urdf(limit=3.1))
    (d / "cell.toml").write_text(CELL.format(stiffness=STIFF, tcp=TCP, table=TABLE))
    (d / "bare.toml").write_text(CELL.format(stiffness="", tcp=TCP, table=TABLE))
    (d / "open.toml").write_text(CELL.format(stiffness=STIFF, tcp=TCP, table=""))
    return d


def _tcp(q, d):
    """The TCP in the world by the oracle: base 0.5 m up, tool0 from the URDF, TCP 0.12 m out."""
    T = oracle.link_poses(q, str(d / "ur5.urdf"))["tool0"].copy()
    T[2, 3] += 0.5
    return T @ np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, TCP], [0, 0, 0, 1.0]])


def _jac(q, d):
    """The TCP's geometric Jacobian [v; ω] (world axes) by central differences of the oracle FK."""
    J = np.zeros((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = 1e-6
        Tp, Tm = _tcp(q + e, d), _tcp(q - e, d)
        J[:3, j] = (Tp[:3, 3] - Tm[:3, 3]) / 2e-6
        J[3:, j] = oracle._log_rot(Tp[:3, :3] @ Tm[:3, :3].T) / 2e-6
    return J


def _deflection(q, d, thrust, axis):
    """‖δp‖ [m] of the TCP under the drilling thrust along ``axis``: J K⁻¹ Jᵀ w."""
    J = _jac(q, d)
    w = np.concatenate([-thrust * np.asarray(axis, float), np.zeros(3)])
    return float(np.linalg.norm((J @ np.diag(1e-6 / np.array(K_MN)) @ J.T @ w)[:3]))


def _best_closed_form(point, axis, thrust, d):
    """The least ‖δp‖ over every closed-form UR5 solution of the tool pointing along ``axis`` at
    ``point`` (γ does not change it: the TCP is on J6's axis) within the limits (±3.1 rad) and the
    cell's margins: |sin q5| ≥ sin 10°, σ_min/σ_max of the Jacobian ≥ 0.01."""
    assert np.allclose(axis, [0, 0, -1])
    R = sp.abg_to_matrix(0.0, -np.pi / 2, 0.0)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, point
    T0 = T @ np.linalg.inv(np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, TCP], [0, 0, 0, 1.0]]))
    T0[2, 3] -= 0.5
    best = np.inf
    for q in O.ur5_ik(T0):
        if np.abs(q).max() > 3.1 or abs(np.sin(q[4])) < np.sin(np.deg2rad(10.0)):
            continue
        sv = np.linalg.svd(_jac(q, d), compute_uv=False)
        if sv[-1] / sv[0] < 0.01:
            continue
        best = min(best, _deflection(q, d, thrust, axis))
    return best


def test_cell_carries_the_stiffness_of_a_urdf_robot(cell):
    sc = sp.load_scenario(cell / "cell.toml")
    assert not sc.robot.spherical_wrist and sc.robot.opw is None
    np.testing.assert_allclose(sc.robot.stiffness, np.array(K_MN) * 1e6)
    assert "[robot] stiffness" in sc.robot.stiffness_source
    bare = sp.load_scenario(cell / "bare.toml")
    with pytest.raises(sp.InputError, match=r"a URDF or an OPW YAML carries none; give the cell's \[robot\] "
                                            r"stiffness = \[k1, …, k6\]"):
        sp.plan_posture(bare, sp.Hole([0.35, -0.1, 0.3], [0, 0, -1], thrust=100.0))


def test_plan_posture_on_a_ur5(cell):
    """The posture planner on a UR5: the best closed-form posture (the oracle's least deflection), on
    the hole by the oracle FK — it crashed with a TypeError in the singularity check before."""
    sc = sp.load_scenario(cell / "cell.toml")
    point, axis = np.array([0.35, -0.1, 0.3]), np.array([0.0, 0.0, -1.0])
    r = sp.plan_posture(sc, sp.Hole(point, axis, thrust=100.0))
    assert r.status is sp.Status.FEASIBLE and "not collision-checked" in r.reason
    T = _tcp(r.q, cell)
    assert np.abs(T[:3, 3] - point).max() < 1e-9 and T[:3, 2] @ axis > 1 - 1e-12
    ref = _best_closed_form(point, axis, 100.0, cell)
    assert r.objective == pytest.approx(ref, rel=1e-6)
    assert r.objective == pytest.approx(_deflection(r.q, cell, 100.0, axis), rel=1e-6)
    assert r.branch == -1 and r.branch_name == "numeric"


def _job_file(cell, holes):
    rows = "".join(f'[[holes]]\nname = "{n}"\npoint = {list(p)}\naxis = [0.0, 0.0, -1.0]\n' for n, p in holes)
    f = cell / "job.toml"
    f.write_text(f'kind = "job"\nscenario = "cell.toml"\nhome = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]\n'
                 f'[part]\nxyz = [0.4, 0.0, 0.3]\n[process]\nthrust = 100.0\ngamma_step_deg = 45.0\n'
                 f'[output]\nformats = ["csv"]\n{rows}')
    return f


def test_plan_job_on_a_ur5(cell):
    """A drilling job: every hole at its own optimum (the planner's, checked above against the closed
    form), on its hole by the oracle FK, the approach and feed in one branch."""
    holes = [("A", (-0.05, -0.1, 0.0)), ("B", (0.05, -0.1, 0.0)), ("C", (0.05, 0.1, 0.0))]
    res = sp.plan_job(_job_file(cell, holes))
    assert res.status is sp.Status.FEASIBLE, res.reason
    jp = res.plan
    assert sorted(h.hole.name for h in jp.holes) == ["A", "B", "C"] and jp.cycle_time > 0
    sc = sp.load_scenario(cell / "cell.toml")
    for h in jp.holes:
        assert np.abs(_tcp(h.q, cell)[:3, 3] - h.hole.point).max() < 1e-9
        assert h.deflection == pytest.approx(h.optimum, rel=1e-6)
        assert h.optimum == pytest.approx(sp.plan_posture(sc, h.hole, baselines=False).objective, rel=1e-9)
        assert h.deflection == pytest.approx(_deflection(h.q, cell, 100.0, [0, 0, -1]), rel=1e-6)
    for m in jp.moves:
        if m.kind in ("approach", "feed", "retract"):
            assert np.abs(np.diff(m.q_path, axis=0)).max() <= 0.05


def test_place_worktable_on_a_ur5(cell):
    """A small placement on the UR5's open cell: every hole's posture on its placed hole by the oracle
    FK, and never worse than the naive placement."""
    f = cell / "place.toml"
    f.write_text('kind = "placement"\nscenario = "open.toml"\n[worktable]\nsize = [0.3, 0.3, 0.3]\n'
                 '[defaults]\nthrust = 100.0\n'
                 '[[holes]]\npoint = [-0.05, 0.0, 0.0]\naxis = [0.0, 0.0, -1.0]\n'
                 '[[holes]]\npoint = [0.05, 0.0, 0.0]\naxis = [0.0, 0.0, -1.0]\n'
                 '[search]\nx = [0.3, 0.6]\ny = [-0.3, 0.3]\nyaw = [-0.5, 0.5]\nsamples = 8\n'
                 'refine_starts = 1\nrefine_steps = 0\nmap_steps = 0\n')
    r = sp.place_worktable(sp.load_problem(f), workers=1)
    assert r.status.answered, r.reason
    for h in r.holes:
        assert h.status.answered
        assert np.abs(_tcp(h.q, cell)[:3, 3] - h.hole.point).max() < 1e-9
    assert r.naive.get("objective_m") is None or r.objective <= r.naive["objective_m"] * (1 + 1e-9)


def test_cli_robot_and_stiffness_on_every_planning_command(cell):
    """--robot replaces the cell's robot (where it stood, with the cell's tool), --stiffness gives its
    stiffness: posture, job, place and zone."""
    runner = CliRunner()
    from stiffpose.cli import app
    k = ",".join(str(v * 1e6) for v in K_MN)
    urdf = str(cell / "ur5.urdf")

    def run(*a):
        res = runner.invoke(app, list(a))
        assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
        return res
    res = run("posture", "--scenario", str(cell / "bare.toml"), "--hole", "0.35,-0.1,0.3", "--axis", "0,0,-1",
              "--thrust", "100", "--json")
    assert res.exit_code == 2 and "--stiffness k1,…,k6" in " ".join(res.stderr.split())
    res = run("posture", "--scenario", str(cell / "bare.toml"), "--hole", "0.35,-0.1,0.3", "--axis", "0,0,-1",
              "--thrust", "100", "--stiffness", k, "--json")
    assert res.exit_code == 0, res.stderr
    d = json.loads(res.stdout)
    ref = sp.plan_posture(sp.load_scenario(cell / "cell.toml"), sp.Hole([0.35, -0.1, 0.3], [0, 0, -1], thrust=100.0))
    assert d["holes"][0]["objective_m"] == pytest.approx(ref.objective, rel=1e-9)
    # the bundled M-10iA cell planned with the UR5 standing where the M-10iA stood
    res = run("posture", "--robot", urdf, "--stiffness", k, "--hole", "0.45,0,0.2", "--axis", "0,0,-1", "--json")
    assert res.exit_code == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["holes"][0]["status"] == "feasible"
    res = run("job", str(_job_file(cell, [("A", (0.0, 0.0, 0.0))])), "--robot", urdf, "--stiffness", k, "--json",
              "--out", str(cell / "out_job"))
    assert res.exit_code == 0, res.stderr
    (cell / "iiwa.urdf").write_text(O.iiwa_urdf())
    res = run("job", str(cell / "job.toml"), "--robot", str(cell / "iiwa.urdf"), "--json")
    assert res.exit_code == 2 and "home: not a posture of --robot" in " ".join(res.stderr.split())
    res = run("zone", "--point", "0.4,0,0.3", "--scenario", str(cell / "bare.toml"), "--stiffness", k,
              "--wrench", "0,0,-100,0,0,0", "--step", "30", "--json")
    assert res.exit_code == 0, res.stderr
    assert json.loads(res.stdout)["robot"] == "ur5"
    res = run("zone", "--point", "0.4,0,0.3", "--robot", urdf, "--wrench", "0,0,-100,0,0,0", "--step", "30")
    assert res.exit_code == 2 and "has no joint stiffness" in " ".join(res.stderr.split())
    res = run("posture", "--hole", "0.9,0,0.5", "--tip", "tool0", "--json")
    assert res.exit_code == 2 and "give --robot" in res.stderr


def test_a_cell_names_any_robot_file(tmp_path):
    """A cell's [robot] name: an OPW YAML (with its URDF beside it), a robot TOML with [opw] only; the
    stiffness in the cell; its errors."""
    y = ROOT / "scenarios/robots/fanuc_m10ia/opw_parameters_m10ia.yaml"
    f = tmp_path / "c.toml"
    f.write_text(f'[robot]\nname = "{y}"\nstiffness = {K_MN}\nstiffness_unit = "MN*m/rad"\n')
    sc = sp.load_scenario(f)
    assert sc.robot.opw is not None and len(sc.robot.meshes) == 7
    f.write_text('[robot]\nname = "abb_irb2400"\nstiffness = [1e7, 6e6, 6e6, 3e4, 4e4, 3e4]\n')
    r = sp.plan_posture(sp.load_scenario(f), sp.Hole([0.9, 0.0, 0.8], [0, 0, -1], thrust=200.0))
    assert r.status is sp.Status.FEASIBLE and r.branch >= 0
    for body, msg in [
        ('stiffness = [1, 2, 3]', r"robot.stiffness: expected 6 numbers"),
        ('stiffness = [1e7, 6e6, 6e6, 3e4, 4e4, 0]', r"robot.stiffness: expected 6 stiffness values > 0"),
        ('stiffness = [1e7, 6e6, 6e6, 3e4, 4e4, 3e4]\nstiffness_unit = "mm"', r"stiffness_unit"),
        ('stiffness_unit = "N*m/rad"', r"stiffness_unit goes with stiffness"),
        ('stiffness = [1e7, 6e6, 6e6, 3e4, 4e4, 3e4]\nstiffness_file = "x.json"', r"not both"),
        ('package_paths = "ws"', r"package_paths: expected a list of folders"),
    ]:
        f.write_text(f'[robot]\nname = "abb_irb2400"\n{body}\n')
        with pytest.raises(sp.InputError, match=msg):
            sp.load_scenario(f)


def test_a_numeric_robot_turns_the_tool_about_its_axis_to_clear_it(cell):
    """A side-mounted motor on the spindle collides with a post at γ = 0: the planner turns the tool
    about the drill axis and keeps the stiffest closed-form branch (the motor's pose does not depend on
    the branch) — the posture at the turned γ is that branch's, not another solution of the turned pose."""
    import fcl
    import trimesh
    f = cell / "motor.toml"
    f.write_text(CELL.format(stiffness=STIFF, tcp=TCP, table=TABLE).replace(
        "[limits]", '[[tool.boxes]]\nname = "motor"\nsize = [0.06, 0.04, 0.04]\nxyz = [0.07, 0.0, 0.06]\n'
        '[[obstacles]]\nname = "post"\nsize = [0.04, 0.04, 0.3]\nxyz = [0.42, -0.1, 0.45]\n[limits]'))
    sc = sp.load_scenario(f)
    point, axis = np.array([0.35, -0.1, 0.3]), np.array([0.0, 0.0, -1.0])
    r = sp.plan_posture(sc, sp.Hole(point, axis, thrust=100.0))
    assert r.status is sp.Status.FEASIBLE and abs(r.gamma) > np.deg2rad(20)
    assert r.objective == pytest.approx(_best_closed_form(point, axis, 100.0, cell), rel=1e-6)
    # the motor and the spindle clear the post and the table by the cell's 5 mm, by FCL on boxes placed here
    T = _tcp(r.q, cell) @ np.linalg.inv(np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, TCP], [0, 0, 0, 1.0]]))

    def box(size, X):
        m = trimesh.creation.box(extents=size)
        b = fcl.BVHModel()
        b.beginModel(len(m.vertices), len(m.faces))
        b.addSubModel(np.asarray(m.vertices, float), np.asarray(m.faces, np.int64))
        b.endModel()
        return fcl.CollisionObject(b, fcl.Transform(X[:3, :3], X[:3, 3]))

    def at(xyz, base=np.eye(4)):
        X = np.eye(4)
        X[:3, 3] = xyz
        return base @ X
    tools = [box([0.06, 0.06, 0.08], at([0, 0, 0.04], T)), box([0.06, 0.04, 0.04], at([0.07, 0, 0.06], T))]
    obst = [box([0.04, 0.04, 0.3], at([0.42, -0.1, 0.45])), box([0.5, 0.6, 0.3], at([0.45, 0.0, 0.15]))]
    d = min(fcl.distance(a, b, fcl.DistanceRequest(), fcl.DistanceResult()) for a in tools for b in obst)
    assert d >= 0.005 - 1e-9
