"""Robot files: bundled data, URDF loading, tools, validation."""

import numpy as np
import pytest

import stiffpose as sp
from stiffpose.frames import transform
from conftest import ROOT, random_q

URDF = ROOT / "scenarios/robots/fanuc_m10ia/m10ia.urdf"
TOML = ROOT / "scenarios/robots/fanuc_m10ia/robot.toml"


def test_bundled_robot_data(robot):
    assert robot.joint_names == tuple(f"joint_{i}" for i in range(1, 7))
    np.testing.assert_allclose(robot.lower, [-3.14, -1.57, -3.14, -3.31, -3.31, -6.28])
    np.testing.assert_allclose(robot.upper, [3.14, 2.79, 4.61, 3.31, 3.31, 6.28])
    np.testing.assert_allclose(robot.velocity, [3.67, 3.32, 3.67, 6.98, 6.98, 10.47])
    np.testing.assert_allclose(robot.stiffness, [13.980e6, 6.600e6, 6.827e6, 0.0252e6, 0.0468e6, 0.0327e6])
    assert "Table 8-5" in robot.stiffness_source
    assert len(robot.meshes) == 7 and all(m.path.is_file() for m in robot.meshes)


def test_bundled_data_ships_in_the_installed_package():
    from stiffpose.robot import data_root
    import stiffpose
    root = data_root()
    assert (root / "scenarios/robots/fanuc_m10ia/robot.toml").is_file()
    assert (root / "scenarios/robots/fanuc_m10ia/LICENSE").is_file()
    # the tests run against an installed (non-editable) package: data is inside it
    if "site-packages" in stiffpose.__file__:
        assert "_data" in str(root)


def test_urdf_and_toml_agree(robot):
    u = sp.load_robot(URDF)
    q = random_q(robot, 100, seed=1)
    np.testing.assert_allclose(u.fk(q), robot.fk(q), atol=1e-12)
    np.testing.assert_allclose(u.jacobian(q), robot.jacobian(q), atol=1e-12)
    np.testing.assert_allclose(u.mesh_poses(q), robot.mesh_poses(q), atol=1e-12)
    np.testing.assert_allclose(u.lower, robot.lower)
    assert u.stiffness is None
    with pytest.raises(ValueError, match="no joint stiffness"):
        u.require_stiffness()


def test_urdf_robot_gets_numeric_ik_flagged_incomplete(robot):
    u = sp.load_robot(URDF)
    q0 = np.array([0.3, 0.5, -0.4, 0.8, 0.9, -0.2])
    sols = u.ik(u.fk(q0))
    assert not sols.complete and sols.solver == "numeric-lm"
    np.testing.assert_allclose(u.fk(sols.q), np.broadcast_to(u.fk(q0), (len(sols), 4, 4)), atol=1e-9)
    assert np.abs(sols.q - q0).max(axis=1).min() < 1e-6


def test_with_tool_moves_the_tcp(robot):
    r = robot.with_tool(transform(p=[0.0, 0.0, 0.22]))
    q = random_q(robot, 10, seed=2)
    T0, T1 = robot.fk(q), r.fk(q)
    np.testing.assert_allclose(T1[:, :3, 3], T0[:, :3, 3] + 0.22 * T0[:, :3, 2], atol=1e-12)
    sols = r.ik(T1[0])
    assert np.abs(sols.q - q[0]).max(axis=1).min() < 1e-7


def test_with_base(robot):
    B = sp.frames.xyz_rpy_to_transform([1.0, 2.0, 0.1], [0, 0, 0.5])
    r = robot.with_base(B)
    q = random_q(robot, 5, seed=3)
    np.testing.assert_allclose(r.fk(q), B @ robot.fk(q), atol=1e-12)
    assert np.abs(r.ik(r.fk(q[0])).q - q[0]).max(axis=1).min() < 1e-7


def _write(tmp_path, text):
    p = tmp_path / "robot.toml"
    p.write_text(text)
    (tmp_path / "meshes").mkdir(exist_ok=True)
    return p


@pytest.mark.parametrize("edit, msg", [
    (lambda s: s.replace("[limits]", "[limitz]"), "unknown key 'limitz' \\(did you mean 'limits'\\?\\)"),
    (lambda s: s.replace("lower = [-3.14,", "lower = ["), "limits.lower: expected 6 numbers"),
    (lambda s: s.replace('values = [13.980', 'values = [-13.980'), "strictly positive"),
    (lambda s: s.replace("sign = -1 }", "sign = 2 }", 1), "sign: expected 1 or -1"),
    (lambda s: s.replace("c2 = 0.60", "c2 = 0.61"), "\\[opw\\] and \\[chain\\] disagree: parameters do not reproduce"),
    (lambda s: s.replace("[chain]", "[chain"), "TOML syntax error"),
    (lambda s: s.replace('file = "meshes/link_6.stl"', 'file = "meshes/nope.stl"'), "not found"),
])
def test_bad_robot_files(tmp_path, edit, msg):
    text = edit(TOML.read_text()).replace('file = "meshes/', f'file = "{TOML.parent}/meshes/')
    with pytest.raises(ValueError, match=msg):
        sp.load_robot(_write(tmp_path, text))


def test_unknown_robot_name():
    with pytest.raises(ValueError, match="unknown robot 'kuka'"):
        sp.load_robot("kuka")


def test_replace_gives_a_consistent_robot():
    """The derived chain, wrist structure and OPW frames follow every field (no desync)."""
    from dataclasses import replace
    from stiffpose.frames import transform
    r = sp.load_robot("fanuc_m10ia")
    T = transform(p=[0.0, 0.05, 0.22])
    q = np.array([0.1, 0.2, -0.3, 0.4, 0.5, 0.6])
    a = replace(r, T_flange_tcp=T)
    np.testing.assert_allclose(a.fk(q), r.fk(q) @ T, atol=1e-12)
    np.testing.assert_allclose(a.fk(a.ik(a.fk(q)).q), np.broadcast_to(a.fk(q), (len(a.ik(a.fk(q))), 4, 4)),
                               atol=1e-9)
    b = replace(r, T_world_base=transform(p=[1.0, 0.0, 0.0]))
    np.testing.assert_allclose(b.fk(q)[:3, 3], r.fk(q)[:3, 3] + [1.0, 0, 0], atol=1e-12)
    with pytest.raises(ValueError, match="lower .* must be < upper"):
        replace(r, lower=r.upper)
    with pytest.raises(ValueError):
        r.lower[0] = 5.0                        # the model's arrays are read-only


def test_pools_start_clean():
    from stiffpose.pools import pool_context
    assert pool_context().get_start_method() in ("forkserver", "spawn")
