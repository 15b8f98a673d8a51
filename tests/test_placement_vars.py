"""Placement over the table height and the fixture tilt: the geometry written out here, the problem
file's new keys, the bundled fixture problem's stated outcome, and the Dask path for real."""

import numpy as np
import pytest

import stiffpose as sp
from stiffpose.errors import InputError
from stiffpose.planning import placement as PL
from stiffpose.planning.place import naive_pose
from conftest import ROOT

OPEN = ROOT / "scenarios/cells/m10ia_open_cell.toml"

TALL = f'''
kind = "placement"
scenario = "{OPEN}"
[worktable]
size = [0.5, 0.5, 0.6]
[part]
size = [0.25, 0.25, 0.35]
[defaults]
thrust = 300.0
torque = 3.0
[[holes]]
name = "S1"
point = [0.125, 0.0, 0.15]
axis = [-1.0, 0.0, 0.0]
lateral = 0.1
[[holes]]
name = "S2"
point = [0.125, 0.05, 0.25]
axis = [-1.0, 0.0, 0.0]
loads = [[100.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0, 50.0, 300.0, 0.0, 0.0, 1.0]]
[search]
angle_unit = "deg"
x = [0.5, 0.9]
y = [0.2, 0.6]
yaw = [-130.0, -90.0]
heights = [0.4, 0.6, 0.8]
tilt_y = [-30.0, 0.0]
naive = [0.8, 0.0, 180.0, 0.6, 0.0, 0.0]
samples = 8
refine_starts = 1
refine_steps = 1
map_steps = 0
posture_objective = "worst_case"   # the holes' load sets are used (under norm they are an error)
'''


def _rot(axis, a):
    c, s = np.cos(a), np.sin(a)
    return {"x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]), "y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]


@pytest.fixture(scope="module")
def tall(tmp_path_factory):
    p = tmp_path_factory.mktemp("tall") / "tall.toml"
    p.write_text(TALL)
    return sp.load_problem(p).spec


@pytest.fixture(scope="module")
def tall_serial(tall):
    """``sp.place_worktable(tall, workers=1)``, searched once for the module (a frozen result)."""
    return sp.place_worktable(tall, workers=1)


def test_geometry_of_height_and_tilt(tall):
    """Table box, part box and world holes for a full variable vector, against rotations written here;
    z snaps to the listed heights; a (3,) pose keeps the old meaning."""
    v = np.array([0.7, 0.4, np.deg2rad(-110), 0.55, 0.0, np.deg2rad(-20)])
    full = tall.full(v)
    assert full[3] == 0.6                                             # snapped to the nearest height
    R = _rot("z", v[2]) @ _rot("y", v[5])
    o = np.array([0.7, 0.4, 0.6])
    table, part = tall.obstacles(v)
    assert np.allclose(table.size, [0.5, 0.5, 0.6]) and np.allclose(table.T[:3, 3], [0.7, 0.4, 0.3])
    assert np.allclose(part.T[:3, 3], o + R @ [0, 0, 0.175]) and np.allclose(part.T[:3, :3], R)
    h1, h2 = tall.world_holes(v)
    assert np.allclose(h1.point, o + R @ [0.125, 0.0, 0.15]) and np.allclose(h1.axis, R @ [-1.0, 0, 0])
    assert h1.lateral == 0.1 and h1.thrust == 300.0
    assert np.allclose(h2.loads[1, :3], R @ [0.0, 50.0, 300.0]) and np.allclose(h2.loads[1, 3:], R @ [0, 0, 1.0])
    assert np.array_equal(tall.full([0.7, 0.4, 0.1])[3:], [0.6, 0.0, 0.0])     # its own height, flat
    lo, hi = tall.bounds()
    assert np.allclose(lo, [0.5, 0.2, np.deg2rad(-130), 0.4, 0, np.deg2rad(-30)])
    assert np.allclose(hi, [0.9, 0.6, np.deg2rad(-90), 0.8, 0, 0])


def test_search_over_height_and_tilt_keeps_every_body_clear(tall, tall_serial):
    """The answer uses a listed height, stays in the box, beats its naive setup, and every hole's
    posture keeps the clearance to the table and the part (re-checked on a fresh scene)."""
    r = tall_serial
    assert r.status == "optimal" and r.variables[3] in (0.4, 0.6, 0.8)
    lo, hi = tall.bounds()
    assert np.all(r.variables >= lo - 1e-12) and np.all(r.variables <= hi + 1e-12)
    assert r.objective <= r.naive["objective_m"]
    cs = tall.scenario.with_obstacles(tall.obstacles(r.variables)).collision()
    for h in r.holes:
        rep = cs.report(h.q)
        assert rep.clearance >= tall.scenario.clearance - 1e-9
    d = r.to_dict()["pose"]
    assert d["z_m"] == r.variables[3] and d["tilt_y_deg"] == pytest.approx(np.rad2deg(r.variables[5]))
    assert len(r.pose) == 3 and r.history.shape[1] == 7


@pytest.mark.parametrize("edit, msg", [
    (lambda s: s.replace("heights = [0.4, 0.6, 0.8]", "heights = [0.4, 0.6, 0.8]\nz = [0.3, 0.9]"), "not both"),
    (lambda s: s.replace("tilt_y = [-30.0, 0.0]", "tilt_y = [-95.0, 0.0]"), "less than 90"),
    (lambda s: s.replace("tilt_y = [", "tilt_z = ["), "did you mean 'tilt_y'"),
    (lambda s: s.replace("naive = [0.8, 0.0, 180.0, 0.6, 0.0, 0.0]", "naive = [0.8, 0.0]"), "naive"),
    (lambda s: s.replace("[part]\nsize = [0.25, 0.25, 0.35]", "[part]\nsize = [0.25, 0.0, 0.35]"), "part.size"),
    (lambda s: s.replace('angle_unit = "deg"', 'angle_unit = "mm"'), "angle"),
])
def test_bad_placement_variables_are_named(tmp_path, edit, msg):
    p = tmp_path / "bad.toml"
    p.write_text(edit(TALL))
    with pytest.raises(InputError, match=msg):
        sp.load_problem(p)


def test_bundled_fixture_problem_states_its_outcome():
    """problems/fixture_placement.toml: the documented answer is feasible, every hole verified, and
    better than the stated naive setup (the full search and the dense grid: the pinned study)."""
    spec = sp.load_problem(ROOT / "problems/fixture_placement.toml").spec
    best = np.array([0.5576564799062907, 0.4958266273140908, np.deg2rad(-110.96), 0.38685395233333114, 0.0,
                     np.deg2rad(-30.0)])
    obj, holes, why = PL.evaluate_placement(spec, best)
    nv, _, _ = PL.evaluate_placement(spec, naive_pose(spec))
    assert why == "" and all(h.status == "optimal" for h in holes) and obj < nv


def test_dask_local_cluster_gives_the_serial_answer(tall, tall_serial):
    """The Dask path for real: a 2-worker LocalCluster's executor returns the serial answer."""
    distributed = pytest.importorskip("distributed")
    serial = tall_serial
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            distributed.Client(cl) as client:
        r = sp.place_worktable(tall, executor=client.get_executor())
    assert np.allclose(r.variables, serial.variables) and r.objective == pytest.approx(serial.objective, rel=1e-12)
    assert r.evaluations == serial.evaluations
