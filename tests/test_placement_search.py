"""The placement search against a dense reference written without it (benchmarks/placement_reference.py:
a grid over every variable that varies, then a zooming grid — every axis and every diagonal of two —
from its best distinct points, each placement evaluated from public pieces only: the table's overlap
with the fixed bodies and ``sp.plan_posture`` for every hole).  On the two bundled problems and two of
benchmarks/problems/ (a ring of holes on a high table with the mean objective; angled holes with a
lateral load set, a table height from a list and a tilting fixture) the search is within 0.1 % of the
reference; the stored reference still evaluates to its value; the search's answer is what the
reference's evaluator says of it, and its postures keep every body clear on the URDF + FCL oracle."""

import json

import numpy as np
import pytest

import oracle
import runs
import stiffpose as sp
from conftest import ROOT
from placement_reference import PROBLEMS, STORE, reference_objective

#: the gap allowed to the dense reference on every problem (the fixture problem with the default
#: settings: no hops; the search about J1 gets it there, docs/placement.md)
GAP = 0.001


@pytest.mark.parametrize("name", list(PROBLEMS))
def test_search_within_a_tenth_of_a_percent_of_the_dense_reference(name):
    ref = json.loads(STORE.read_text())[name]
    path = str(PROBLEMS[name])
    assert reference_objective(path, ref["variables"]) == pytest.approx(ref["objective_m"], rel=1e-12)
    r = runs.placed(path)                   # sp.place_worktable, searched once per session (benchmarks/runs.py)
    assert r.objective <= ref["objective_m"] * (1 + GAP), (r.objective, ref)
    assert reference_objective(path, r.variables) == pytest.approx(r.objective, rel=1e-9)


def test_the_fixture_search_needs_no_hops():
    """The fixture problem's file leaves every search setting but the samples' at its default (no
    hops), and its search is within 0.1 % of the reference — with the bundled scrambling (seed 0) and
    with seed 3, where the search before the one about J1 stopped 1.2 % above even with six hops."""
    ref = json.loads(STORE.read_text())["fixture_placement"]
    job = sp.load_problem(PROBLEMS["fixture_placement"])
    assert job.spec.hops == 0
    assert runs.placed(str(PROBLEMS["fixture_placement"])).objective <= ref["objective_m"] * (1 + GAP)
    r = sp.place_worktable(job, seed=3, workers=2)
    assert r.objective <= ref["objective_m"] * (1 + GAP), r.objective


def test_a_turn_about_j1_keeps_the_fixture_objective():
    """docs/placement.md: away from the fixed obstacles the setup turned about J1's (vertical) axis is drilled
    with the same postures, J1 turned: the reference placement turned by −40° and +30° evaluates to the
    same objective (by the reference's own evaluator), so the search's answer 51° away is in its basin."""
    ref = json.loads(STORE.read_text())["fixture_placement"]
    path = str(PROBLEMS["fixture_placement"])
    v = np.array(ref["variables"])
    for turn in np.deg2rad([-40.0, 30.0]):
        c, s = np.cos(turn), np.sin(turn)
        w = np.r_[c * v[0] - s * v[1], s * v[0] + c * v[1], np.angle(np.exp(1j * (v[2] + turn))), v[3:]]
        assert reference_objective(path, w) == pytest.approx(ref["objective_m"], rel=1e-9), np.rad2deg(turn)


def test_the_worktable_answer_is_clear_on_the_oracle(worktable_placement_result):
    """The bundled worktable problem's answer: every hole's posture keeps the cell's clearance to the
    table from every body, link_1 included, by FCL on the URDF meshes placed by the oracle's FK."""
    p = sp.load_problem(PROBLEMS["worktable_placement"]).spec
    r = worktable_placement_result
    x, y, yaw, z = r.variables[:4]
    box = ("worktable", np.array([p.size[0], p.size[1], z]), np.array([[np.cos(yaw), -np.sin(yaw), 0, x],
                                                          [np.sin(yaw), np.cos(yaw), 0, y],
                                                          [0, 0, 1, z / 2], [0, 0, 0, 1.0]]))
    for h in r.holes:
        d = oracle.body_obstacle_distances(h.q, ROOT / "scenarios/cells/m10ia_open_cell.toml", [box])
        assert min(d.values()) >= p.scenario.clearance - 1e-9, (h.hole.name, min(d, key=d.get))


def test_turned_polls_leave_an_edge_the_axes_stall_at():
    """A closed-form edge: feasible where y ≥ x, f = y − 3x, in [−1, 1]²; from (0, 0) on the edge every
    axis move is infeasible or worse (the optimum, f = −2 at (1, 1), lies along the diagonal).  The axes
    stay put; the turned bases (OrthoMADS) walk the edge to within the tolerance of (1, 1)."""
    from stiffpose.planning.compass import compass

    def f(P, cutoff):
        return [(np.asarray(p), float(p[1] - 3 * p[0]) if p[1] >= p[0] else np.inf, "") for p in P]
    z, lo, hi = np.zeros(6), np.r_[-1.0, -1, 0, 0, 0, 0], np.r_[1.0, 1, 0, 0, 0, 0]
    step, tol = np.r_[0.25, 0.25, 0, 0, 0, 0], np.full(6, 1e-4)
    axes = compass(f, z, 0.0, step, lo, hi, tol)
    turned = compass(f, z, 0.0, step, lo, hi, tol, max_rounds=400, turn=True)
    assert axes.objective == 0.0 and np.all(axes.pose == 0)
    assert turned.objective == pytest.approx(-2.0, abs=1e-3), turned


def test_turned_bases_are_orthonormal_and_leave_fixed_variables_alone():
    from stiffpose.planning.compass import basis
    free = np.array([True, True, True, False, True, False])
    for k in range(6):
        D = basis(k, free)
        assert D.shape == (8, 6) and np.all(D[:, ~free] == 0)
        H = D[0::2][:, free]
        assert np.allclose(H @ H.T, np.eye(4), atol=1e-12) and np.array_equal(D[1::2], -D[0::2])
    assert np.array_equal(basis(0, free)[0::2][:, free], np.eye(4))


def test_a_heading_wraps_around_the_turn():
    """yaw in [−π, π] with the optimum just past +π (at −π + 0.1): a search started at +π − 0.1 steps
    across the seam with a period of 2π and stops at the bound without one."""
    from stiffpose.planning.compass import compass
    target = -np.pi + 0.1

    def f(P, cutoff):
        return [(np.asarray(p), float(abs(np.angle(np.exp(1j * (p[2] - target))))), "") for p in P]
    p0 = np.r_[0, 0, np.pi - 0.1, 0, 0, 0]
    lo, hi = np.r_[0, 0, -np.pi, 0, 0, 0], np.r_[0, 0, np.pi, 0, 0, 0]
    step, tol = np.r_[0, 0, 0.15, 0, 0, 0], np.full(6, 1e-5)
    o0 = f([p0], None)[0][1]
    wrapped = compass(f, p0, o0, step, lo, hi, tol, period=np.r_[0, 0, 2 * np.pi, 0, 0, 0])
    clipped = compass(f, p0, o0, step, lo, hi, tol)
    assert wrapped.pose[2] == pytest.approx(target, abs=1e-4) and wrapped.objective < 1e-4
    assert clipped.pose[2] == pytest.approx(np.pi, abs=1e-4) and clipped.objective == pytest.approx(0.1, abs=1e-4)
