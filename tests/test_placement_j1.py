"""The placement coordinates about J1 (stiffpose.planning.j1) against closed forms: the axis of the
bundled robot through the world origin, the angle of a circle's point inside a box, the reduced
vector of a pose and back, and a turn about J1 that leaves the fixture problem's objective alike."""

import numpy as np
import pytest
from conftest import ROOT

import stiffpose as sp
from stiffpose.planning.j1 import applies, j1_centre, reduced_box, to_pose, to_reduced, turn_in_box
from stiffpose.planning.placement import placement_objective


def test_the_j1_axis_of_a_moved_base_moves_with_it():
    r = sp.load_robot("fanuc_m10ia")
    assert np.allclose(j1_centre(r), [0.0, 0.0], atol=1e-12)
    T = np.eye(4)
    T[:3, 3] = [0.4, -0.25, 0.1]
    assert np.allclose(j1_centre(r.with_base(T)), [0.4, -0.25], atol=1e-12)
    T[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]              # J1 turned horizontal: no floor turn
    assert j1_centre(r.with_base(T)) is None


def test_the_turn_in_a_box_is_the_nearest_feasible_angle():
    box = (0.4, 1.3, -0.8, 0.8)                                # the fixture problem's x, y ranges
    assert turn_in_box(0.65, box, 0.0) == 0.0                  # straight ahead fits
    assert turn_in_box(0.3, box, 0.0) is None                  # the circle misses the box
    # beyond x = 1.3 the nearest angle to 0 is where the circle crosses x = 1.3: θ = arccos(1.3 / r)
    assert turn_in_box(1.4, box, 0.0) == pytest.approx(np.arccos(1.3 / 1.4), abs=1e-12)
    # seen from behind (ref = π) the nearest feasible angle is the end of the arc x ≥ 0.4: arccos(0.4 / r)
    assert turn_in_box(0.65, box, np.pi) == pytest.approx(np.arccos(0.4 / 0.65), abs=1e-12)
    assert turn_in_box(0.65, box, -np.pi / 2) == pytest.approx(-np.arccos(0.4 / 0.65), abs=1e-12)
    # the farthest corner (1.3, 0.8): a single angle
    r = np.hypot(1.3, 0.8)
    assert turn_in_box(r, box, 0.0) == pytest.approx(np.arctan2(0.8, 1.3), abs=1e-9)


def test_a_reduced_vector_and_back():
    p = sp.load_problem(ROOT / "problems/fixture_placement.toml").spec
    c = j1_centre(p.scenario.robot)
    assert applies(p)
    lo, hi = reduced_box(p, c)
    assert lo[0] == pytest.approx(0.4) and hi[0] == pytest.approx(np.hypot(1.3, 0.8))
    assert (lo[1], hi[1], lo[2], hi[2]) == (0.0, 0.0, -np.pi, np.pi)
    u = np.r_[0.65, 0.0, np.deg2rad(-163.0), 0.31, 0.0, np.deg2rad(-27.0)]
    v = to_pose(p, c, u)
    assert np.allclose(v, [0.65, 0.0, np.deg2rad(-163.0), 0.31, 0.0, np.deg2rad(-27.0)], atol=1e-12)
    u2 = np.r_[1.4, 0.0, np.deg2rad(30.0), 0.5, 0.0, 0.0]    # beyond x = 1.3: turned onto the box's edge
    v2 = to_pose(p, c, u2)
    t = np.arccos(1.3 / 1.4)
    assert np.allclose(v2[:3], [1.3, 1.4 * np.sin(t), t + np.deg2rad(30.0)], atol=1e-12)
    assert np.allclose(to_reduced(c, v2), u2, atol=1e-12)
    # any pose, turned about J1: the same reduced vector
    w = np.r_[0.6, -0.3, 2.9, 0.4, 0.0, -0.2]
    a = np.deg2rad(25.0)
    turned = np.r_[np.cos(a) * w[0] - np.sin(a) * w[1], np.sin(a) * w[0] + np.cos(a) * w[1], w[2] + a, w[3:]]
    assert np.allclose(to_reduced(c, turned), to_reduced(c, w), atol=1e-12)


def test_the_reduced_pose_has_the_objective_of_the_turned_setup():
    """The fixture problem: a placement and the reduced vector's pose (the setup turned about J1 onto
    the box's heading) are drilled equally stiff (no fixed obstacle decides there)."""
    p = sp.load_problem(ROOT / "problems/fixture_placement.toml").spec
    c = j1_centre(p.scenario.robot)
    w = np.r_[0.477, 0.437, np.deg2rad(-120.4), 0.30, 0.0, np.deg2rad(-27.5)]
    v = to_pose(p, c, to_reduced(c, w))
    assert abs(v[1]) < 1e-12
    assert placement_objective(p, v)[0] == pytest.approx(placement_objective(p, w)[0], rel=1e-9)


def test_the_walk_leaves_a_basin_a_compass_search_stops_in():
    """A closed-form row of basins: f = |x − 0.68| + 0.3 |sin 15πx| on [0, 1], local minima at
    x = k / 15, the best at 10 / 15.  A compass search from the basin at 3 / 15 stays in it; the walk
    (samples around the incumbent, searches from them, pattern moves) reaches the best basin."""
    from stiffpose.planning.basins import walk
    from stiffpose.planning.compass import compass

    def f(U, cutoff=np.inf):
        return [(np.asarray(u, float), float(abs(u[0] - 0.68) + 0.3 * abs(np.sin(15 * np.pi * u[0]))), "") for u in U]
    lo, hi, span = np.zeros(6), np.r_[1.0, 0, 0, 0, 0, 0], np.r_[1.0, 0, 0, 0, 0, 0]
    u0 = np.r_[0.2, 0, 0, 0, 0, 0]
    o0 = f([u0])[0][1]
    tol = span * 1e-6
    stuck = compass(f, u0, o0, span / 32, lo, hi, tol)
    assert stuck.pose[0] == pytest.approx(3 / 15, abs=1e-5)
    u, o = walk(f, [(stuck.pose, stuck.objective)], lo, hi, span, np.zeros(6), tol, 16, (0,))
    assert u[0] == pytest.approx(10 / 15, abs=1e-5) and o == pytest.approx(0.68 - 10 / 15, abs=1e-5)
    again = walk(f, [(stuck.pose, stuck.objective)], lo, hi, span, np.zeros(6), tol, 16, (0,))
    assert np.array_equal(again[0], u) and again[1] == o                       # the same calls, the same answer
