import numpy as np
import pytest
from typer.testing import CliRunner

import stiffpose as sp
from stiffpose.cli import app


def test_cloud_matches_fk_and_margins(robot):
    c = sp.workspace_cloud(robot, 3000, rng=1)
    np.testing.assert_allclose(c.points, robot.fk(c.q)[:, :3, 3], atol=1e-12)
    m = sp.singularity_margins(robot, c.q)
    np.testing.assert_allclose(c.shoulder, m.shoulder, atol=1e-12)
    np.testing.assert_allclose(c.elbow, m.elbow, atol=1e-12)
    np.testing.assert_array_equal(c.singular, ~m.ok())


def test_grid_sampling_is_n_per_joint(robot):
    q = sp.analysis.workspace.joint_samples(robot, 3 ** 6, "grid")
    assert q.shape == (729, 6)
    assert np.allclose(q.min(0), robot.lower) and np.allclose(q.max(0), robot.upper)


def test_reach_bound(robot):
    c = sp.workspace_cloud(robot, 20000, rng=2)
    j2 = np.stack([0.15 * np.cos(c.q[:, 0]), 0.15 * np.sin(c.q[:, 0]), np.full(len(c.q), 0.45)], 1)
    assert np.linalg.norm(c.points - j2, axis=1).max() <= 0.6 + np.hypot(0.64, 0.2) + 0.1 + 1e-9


@pytest.mark.parametrize("limits", [None, sp.SingularityLimits(wrist_deg=30.0, shoulder_m=0.3, elbow_deg=25.0)])
def test_capability_map_against_brute_force(robot, limits):
    """The compiled reachability test (closed-form margins) against every IK solution with the geometric
    margins, voxel by voxel (the defaults, and wide margins so that each one decides some cells)."""
    m = sp.capability_map(robot, voxel=0.25, directions=12, limits=limits)
    dirs = m.directions
    lim = sp.SingularityLimits() if limits is None else limits
    g = np.random.default_rng(0)
    idx = g.choice(len(m.centres), 40, replace=False)
    for i in idx:
        hits = 0
        for d in dirs:
            a, b = np.arctan2(d[1], d[0]), np.arcsin(d[2])
            R = sp.abg_to_matrix(a, b, 0.0)
            sols = robot.ik(sp.frames.transform(R, m.centres[i]))
            hits += bool(len(sols) and sp.singularity_margins(robot, sols.q).ok(lim).any())
        assert m.fraction[i] == hits / len(dirs), (i, m.centres[i])
    assert 0 < m.fraction[idx].mean() < 1


def test_capability_map_saves_npz(robot, tmp_path):
    m = sp.capability_map(robot, voxel=0.6, directions=6, wrench=[0, 0, -100, 0, 0, 0])
    p = m.save(tmp_path / "cap.npz")
    d = np.load(p)
    np.testing.assert_allclose(d["fraction"], m.fraction)
    assert np.nanmin(d["best_deflection"]) > 0


def test_workspace_cli(tmp_path):
    res = CliRunner().invoke(app, ["workspace", "--samples", "5000", "--json", "--plot", str(tmp_path / "w.png")])
    assert res.exit_code == 0
    assert (tmp_path / "w.png").stat().st_size > 10000
    res = CliRunner().invoke(app, ["workspace", "--samples", "5000", "--method", "sobol"])
    assert res.exit_code == 2 and "method" in res.stderr
