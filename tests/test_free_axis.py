"""Free-axis and tilt-cone planning against a dense search that imports nothing from planning/,
and the J1 symmetry of the free-axis optimum."""

import numpy as np
import pytest

import stiffpose as sp
from stiffpose.scenario import bare_scenario, thesis_scene as study_scene
from dense_search import dense_search
from conftest import ROOT

F = 60.0


@pytest.fixture(scope="module")
def m10ia():
    return sp.load_robot("fanuc_m10ia")


@pytest.mark.parametrize("point", [[1.2, 0.0, 0.5], [0.6, 1.03923, 0.5], [1.2, 0.0, 0.1], [0.87, 0.5, 0.1],
                                   [0.4, -0.69, 0.1]])
def test_free_axis_within_half_a_percent_of_a_dense_search(m10ia, point):
    scene = study_scene(m10ia)
    r = sp.plan_posture(scene, sp.Hole(point, None, thrust=F), baselines=False)
    ref, q_ref = dense_search(m10ia, point, F, step_deg=2.5, scene=scene)
    assert r.status == "optimal"
    assert r.objective <= ref * 1.005, (r.objective, ref)
    # and it is a real posture: independent check of the objective
    d = m10ia.fk(r.q)[:3, 2]
    assert r.objective == pytest.approx(np.linalg.norm(sp.deflection(m10ia, r.q, np.r_[-F * d, 0, 0, 0])[:3]), rel=1e-9)


def test_free_axis_optimum_is_the_same_all_around_j1(m10ia):
    # J1 turns over ±3.14 rad: the back-branch optimum at azimuth 0 needs q1 = ±π, 1.6 mrad
    # outside; with J1 over exactly ±π the problem is symmetric about J1 and so is the answer
    from dataclasses import replace
    lo, hi = m10ia.lower.copy(), m10ia.upper.copy()
    lo[0], hi[0] = -np.pi, np.pi
    scene = bare_scenario(replace(m10ia, lower=lo, upper=hi))
    vals = []
    for az in np.deg2rad(np.arange(-150, 181, 30)):
        p = [1.2 * np.cos(az), 1.2 * np.sin(az), 0.5]
        vals.append(sp.plan_posture(scene, sp.Hole(p, None, thrust=F), baselines=False).objective)
    vals = np.array(vals)
    assert vals.max() <= vals.min() * 1.005, np.round(vals * 1e6, 4)
    assert vals.min() == pytest.approx(8.49e-8, rel=0.01)      # the value stated in docs/posture.md


@pytest.mark.parametrize("point, axis", [([0.95, -0.15, 0.55], [0, 0, -1]), ([1.15, 0.05, 0.55], [0, 0, -1])])
def test_tilt_cone_within_half_a_percent_of_a_dense_search(point, axis):
    cell = sp.load_scenario(ROOT / "scenarios/cells/m10ia_drilling_cell.toml")
    r = sp.plan_posture(cell, sp.Hole(point, axis, thrust=250.0, torque=3.0), tilt_deg=15.0, baselines=False)
    ref, _ = dense_search(cell.robot, point, 250.0, 3.0, axis=np.asarray(axis, float), tilt_deg=15.0,
                          step_deg=1.0, scene=cell)
    assert r.status == "optimal" and r.tilt_deg <= 15.0 + 1e-6
    assert r.objective <= ref * 1.005, (r.objective, ref)
