"""IK completeness at singular and special geometry, for other OPW robots and URDF chains.

Truths: the OPW forward kinematics written from the paper (tests/opw_robots.py) and the URDF
FK written in tests/oracle.py; the generating joint vector must be among the solutions.
"""

import numpy as np
import pytest

import stiffpose as sp
from stiffpose.kinematics import OPWParameters
import opw_robots as O
import oracle


def _robot(name, lower, upper, tmp_path):
    p = O.OPW_SETS[name]
    f = tmp_path / f"{name}.urdf"
    f.write_text(O.urdf(p, lower, upper, name))
    opw = OPWParameters(p["a1"], p["a2"], p["b"], p["c1"], p["c2"], p["c3"], p["c4"],
                        np.asarray(p["offsets"], float), np.asarray(p["signs"], float))
    return sp.load_robot(f).with_opw(opw), f


def _wrap(a):
    return np.pi - np.mod(np.pi - a, 2 * np.pi)


def _found(robot, q, path, family=False):
    """Solutions of FK(q): every one reproduces the oracle's pose; q is among them (or, at a
    wrist singularity, a member of q's family: same q1, q2, q3, q5 and the same pose)."""
    T = oracle.link_poses(q, str(path))["tool0"]
    s = robot.ik(T)
    for qs in s.q:
        Ts = oracle.link_poses(qs, str(path))["tool0"]
        assert np.abs(Ts - T).max() < 1e-8
    if not len(s.q):
        return False
    d = np.abs(_wrap(s.q - q))
    if family:
        return bool(np.any(d[:, [0, 1, 2, 4]].max(axis=1) < 1e-6))
    return bool(np.any(d.max(axis=1) < 1e-6))


@pytest.mark.parametrize("name", ["abb_irb2400", "kuka_kr6_r700", "staubli_tx40"])
def test_generic_poses_complete(name, tmp_path):
    lim = np.array([3.1, 3.1, 3.1, 3.3, 2.2, 6.2])
    robot, f = _robot(name, -lim, lim, tmp_path)
    rng = np.random.default_rng(1)
    miss = [q for q in rng.uniform(-lim, lim, (300, 6)) if not _found(robot, q, f)]
    assert not miss, f"{len(miss)} of 300 generating postures not returned, e.g. {miss[0]}"


@pytest.mark.parametrize("name", ["abb_irb2400", "kuka_kr6_r700", "staubli_tx40"])
def test_wrist_singularity_with_narrow_j4_j6(name, tmp_path):
    lim = np.array([3.1, 3.1, 3.1, np.deg2rad(170), 2.2, np.deg2rad(170)])
    robot, f = _robot(name, -lim, lim, tmp_path)
    rng = np.random.default_rng(2)
    qs = rng.uniform(-lim, lim, (400, 6))
    p = O.OPW_SETS[name]
    qs[:, 4] = p["offsets"][4] * p["signs"][4] * 0 + 0.0      # θ5 = 0: the wrist singularity
    miss = [q for q in qs if not _found(robot, q, f, family=True)]
    assert not miss, f"{len(miss)} of {len(qs)} q5 = 0 postures lost, e.g. {miss[0]}"


def test_published_irb2400_wrist_singular_pose(tmp_path):
    lim = np.array([3.1, 3.1, 3.1, np.deg2rad(170), 2.2, np.deg2rad(170)])
    robot, f = _robot("abb_irb2400", -lim, lim, tmp_path)
    q = np.array([-1.18025779, 1.49725626, -1.71652427, -0.53974154, 0, -2.49695482])
    assert _found(robot, q, f, family=True)


def test_m10ia_narrowed_wrist_singularity(robot, tmp_path):
    r = sp.load_robot("fanuc_m10ia")
    lo, hi = r.lower.copy(), r.upper.copy()
    lo[[3, 5]], hi[[3, 5]] = -2.9, 2.9
    from dataclasses import replace
    rn = replace(r, lower=lo, upper=hi)
    rng = np.random.default_rng(3)
    qs = rng.uniform(lo, hi, (3000, 6))
    qs[:, 4] = 0.0
    s = rn.ik(rn.fk(qs))
    assert s.count.min() > 0
    # every returned solution reproduces its target
    T = rn.fk(qs)
    for i in range(0, 3000, 97):
        for qq in s.q[i][s.valid[i]]:
            np.testing.assert_allclose(rn.fk(qq), T[i], atol=1e-9)


def test_staubli_folded_elbow_and_wrist_at_offset_distance(tmp_path):
    lim = np.array([3.1, 3.1, 3.1, 3.3, 2.2, 6.2])
    robot, f = _robot("staubli_tx40", -lim, lim, tmp_path)
    assert _found(robot, np.array([0, 0, np.pi / 2, 0, np.pi / 4, 0]), f, family=False) or \
        _found(robot, np.array([0, 0, np.pi / 2, 0, np.pi / 4, 0]), f, family=True)
    # the folded elbow puts the wrist centre on the J2 axis (c2 = c3): poses of that family
    rng = np.random.default_rng(4)
    qs = rng.uniform(-lim, lim, (300, 6))
    qs[:, 2] = np.pi / 2
    bad = [q for q in qs if not robot.ik(oracle.link_poses(q, str(f))["tool0"]).q.size]
    assert not bad, f"{len(bad)} of 300 folded-elbow poses return nothing"


def test_stretched_elbow_has_no_duplicates():
    r = sp.load_robot("fanuc_m10ia")
    o = r.opw
    q = np.array([0.3, 0.2, 0.0, 0.4, 0.7, 0.1])
    q[2] = o.sign_corrections[2] * (-np.arctan2(o.a2, o.c3) + o.offsets[2])    # θ3 = −ψ: stretched
    assert sp.singularity_margins(r, q).elbow == pytest.approx(np.pi, abs=1e-7)
    s = r.ik(r.fk(q))
    d = np.abs(s.q[:, None] - s.q[None]).max(-1) + np.eye(len(s.q)) * 10
    assert d.min() > 1e-6, "duplicate solutions at the stretched elbow"
    assert len(s.q) == 4 and set(s.branch.tolist()) <= {0, 1, 4, 5, 2, 3, 6, 7}


def test_numeric_ik_on_the_bundled_urdf_has_no_duplicates(root):
    u = sp.load_robot(root / "scenarios/robots/fanuc_m10ia/m10ia.urdf")
    T = sp.load_robot("fanuc_m10ia").fk(np.array([0.0, 0.3, -0.2, 0.0, -1.0, 0.0]))
    s = u.ik(T)
    d = np.abs(s.q[:, None] - s.q[None]).max(-1) + np.eye(len(s.q)) * 10
    assert d.min() > 1e-6


# ---------------------------------------------------------------- numeric IK (UR5: not OPW)
@pytest.fixture(scope="module")
def ur5(tmp_path_factory):
    f = tmp_path_factory.mktemp("ur5") / "ur5.urdf"
    f.write_text(O.ur5_urdf())
    return sp.load_robot(f), f


def _has(sols, q, tol=1e-6):
    return bool(len(sols) and np.any(np.abs(_wrap(sols - q)).max(axis=1) < tol))


def test_numeric_ik_finds_the_original_near_singularities(ur5):
    robot, f = ur5
    rng = np.random.default_rng(5)
    qs = [np.array([-0.1863, 1.2324, 0.9513, 2.9861, 2.424, 0.8404])]
    for _ in range(30):
        q = rng.uniform(-np.pi, np.pi, 6)
        q[4] = 1e-3                                           # next to the wrist singularity
        qs.append(q)
    miss = [q for q in qs if not _has(robot.ik(oracle.link_poses(q, str(f))["tool0"]).q, q)]
    assert not miss, f"{len(miss)} of {len(qs)} originals missing, e.g. {miss[0]}"


def _oracle_solutions(f, T, seeds=160):
    """Every distinct IK solution (mod 2π) scipy's least_squares finds from many seeds on the
    test's own URDF FK: the reference set for completeness."""
    from scipy.optimize import least_squares

    def res(q):
        P = oracle.link_poses(q, str(f))["tool0"]
        return np.concatenate([P[:3, 3] - T[:3, 3], 0.5 * (np.cross(P[:3, 0], T[:3, 0]) + np.cross(P[:3, 1], T[:3, 1])
                                                          + np.cross(P[:3, 2], T[:3, 2]))])

    found = []
    rng = np.random.default_rng(0)
    for q0 in rng.uniform(-np.pi, np.pi, (seeds, 6)):
        r = least_squares(res, q0, xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=300)
        P = oracle.link_poses(r.x, str(f))["tool0"]
        if np.abs(P - T).max() < 1e-9:
            qw = _wrap(r.x)
            if not any(np.abs(_wrap(qw - g)).max() < 1e-6 for g in found):
                found.append(qw)
    return found


def test_numeric_ik_complete_against_an_independent_multistart(ur5):
    robot, f = ur5
    rng = np.random.default_rng(8)
    for q in rng.uniform(-np.pi, np.pi, (3, 6)):
        T = oracle.link_poses(q, str(f))["tool0"]
        ref = _oracle_solutions(f, T)
        got = robot.ik(T).q
        assert len(ref) >= 4
        missing = [g for g in ref if not _has(got, g)]
        assert not missing, f"{len(missing)} of {len(ref)} solutions missing"


def test_planning_with_a_numeric_ik_robot_unreachable_hole(root):
    from stiffpose.scenario import bare_scenario
    m = sp.load_robot("fanuc_m10ia")
    u = sp.load_robot(root / "scenarios/robots/fanuc_m10ia/m10ia.urdf").with_stiffness(m.stiffness)
    r = sp.plan_posture(bare_scenario(u), sp.Hole([3.0, 0.0, 0.5], [0, 0, -1]))
    assert r.status == "infeasible" and r.reason.startswith("out of reach")
    ok = sp.plan_posture(bare_scenario(u), sp.Hole([0.9, 0.1, 0.5], [0, 0, -1]))
    ref = sp.plan_posture(bare_scenario(m), sp.Hole([0.9, 0.1, 0.5], [0, 0, -1]))
    assert ok.status == "optimal" and ok.objective == pytest.approx(ref.objective, rel=1e-9)


def test_with_opw_rejects_parameters_that_do_not_fit_the_chain(root):
    u = sp.load_robot(root / "scenarios/robots/fanuc_m10ia/m10ia.urdf")
    p = O.OPW_SETS["abb_irb2400"]
    wrong = OPWParameters(p["a1"], p["a2"], p["b"], p["c1"], p["c2"], p["c3"], p["c4"],
                          np.asarray(p["offsets"], float), np.asarray(p["signs"], float))
    with pytest.raises(ValueError, match="opw: parameters do not reproduce the kinematic chain"):
        u.with_opw(wrong)
