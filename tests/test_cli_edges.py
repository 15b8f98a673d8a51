"""Every command's edges: paths checked before the work, counts that must be positive, a solver
failure with its own exit code, help text with its units, JSON with its units."""

import json

import pytest
from typer.testing import CliRunner

from stiffpose.cli import app
from conftest import ROOT


def run(*args):
    return CliRunner().invoke(app, list(map(str, args)))


@pytest.fixture
def afile(tmp_path):
    p = tmp_path / "file.txt"
    p.write_text("x")
    return p


@pytest.mark.parametrize("args, msg", [
    (lambda f, d: ["fk", "0,0,0,0,0,0", "--out", f], "exists and is not a folder"),
    (lambda f, d: ["fk", "0,0,0,0,0,0", "--out", f / "sub"], "is a file, not a folder"),
    (lambda f, d: ["fk", "0,0,0,0,0,0", "--out", ""], "--out: expected a folder, got an empty path"),
    (lambda f, d: ["simulate", "-o", d], "-o " + "{d}: expected a file name, got a folder"),
    (lambda f, d: ["zone", "--point", "0.8,0,0.5", "--plot", d], "expected a file name, got a folder"),
    (lambda f, d: ["zone", "--point", "0.8,0,0.5", "--plot", d / "x.jpgx"], "expected a file ending in .png, .pdf, .svg"),
    (lambda f, d: ["place", "worktable_placement", "--plot", d], "--plot {d}: expected a file name"),
    (lambda f, d: ["workspace", "--samples", "100", "--capability", d / "c.npz", "--directions", "0"],
     "--directions: expected a positive integer, got 0"),
    (lambda f, d: ["workspace", "--samples", "100", "--capability", d / "c.npz", "--directions", "-3"],
     "--directions: expected a positive integer, got -3"),
    (lambda f, d: ["place", "worktable_placement", "--workers", "0"], "--workers: expected a positive integer"),
    (lambda f, d: ["solve", "worktable_placement", "--workers", "-2"], "--workers: expected a positive integer"),
    (lambda f, d: ["posture", "--hole", "0.8,0,0.6", "--tilt", "10"], "--tilt: a tilt cone is around the hole axis"),
    (lambda f, d: ["workspace", "--samples", str(10 ** 10)], "would need about"),
    (lambda f, d: ["zone", "--point", "0.8,0,0.5", "--step", "0.01"], "directions; at most"),
    (lambda f, d: ["identify", ROOT / "problems/drill_posture.toml"], "header"),
])
def test_bad_paths_and_counts_exit_2_before_the_work(afile, tmp_path, args, msg):
    a = args(afile, tmp_path)
    res = run(*a)
    assert res.exit_code == 2, (a, res.exit_code, res.stderr, res.stdout[-300:])
    assert msg.format(d=tmp_path) in " ".join(res.stderr.split()), res.stderr
    assert "Traceback" not in res.stderr


def test_fk_far_outside_the_limits_warns_and_flags_it():
    res = run("fk", "0,90,0,0,0,0", "--json")
    assert res.exit_code == 0
    assert "outside the joint limits: joint_2 = 90.000 rad" in res.stderr and "--deg" in res.stderr
    assert json.loads(res.stdout)["within_limits"] is False
    assert json.loads(run("fk", "0,90,0,0,0,0", "--deg", "--json").stdout)["within_limits"] is True


def test_help_shows_units():
    h = " ".join(run("posture", "--help").stdout.split())
    assert "Hole point x,y,z in world [m]" in h and "Thrust [N]" in h
    assert "in radians unless --deg" in " ".join(run("fk", "--help").stdout.split())


def test_simulate_has_out(tmp_path):
    res = run("simulate", "--out", tmp_path, "--noise", "none", "--json")
    assert res.exit_code == 0, res.stderr
    assert (tmp_path / "measurements.csv").is_file() and (tmp_path / "result.json").is_file()


def test_solver_failure_has_its_own_exit_code(tmp_path, monkeypatch):
    from stiffpose.errors import SolverError
    from stiffpose.identification import estimators

    def boom(*a, **k):
        raise SolverError("identify: both Clarabel and OSQP failed: test")
    monkeypatch.setattr(estimators, "solve_bounded_ls", boom)
    assert run("simulate", "-o", tmp_path / "m.csv").exit_code == 0
    res = run("identify", tmp_path / "m.csv", "--method", "bounded")
    assert res.exit_code == 3 and "solver failure" in res.stderr and "Traceback" not in res.stderr


def test_deflection_json_carries_units():
    d = json.loads(run("deflection", "0,30,-20,0,-60,0", "--deg", "--wrench", "0,0,-60,0,0,0", "--json").stdout)
    assert d["angle_unit"] == "deg" and d["q"][1] == pytest.approx(30.0)
    assert d["units"]["deflection"] == "m, rad"


def test_design_and_capability_plot(tmp_path):
    res = run("design", "--tests", "10", "--wrench", "100,-80,-300,5,-4,3", "--json")
    assert res.exit_code == 0, res.stderr
    assert len(json.loads(res.stdout)["index"]) == 10
    res = run("workspace", "--samples", "2000", "--capability", tmp_path / "c.npz", "--voxel", "0.2",
              "--directions", "8", "--capability-plot", tmp_path / "cap.png", "--json")
    assert res.exit_code == 0, res.stderr
    assert (tmp_path / "cap.png").stat().st_size > 1000
