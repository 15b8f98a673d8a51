"""Worktable placement: feasibility of every answer, the executor path, bad problem files."""

from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
import json

import numpy as np
import pytest
from typer.testing import CliRunner

import stiffpose as sp
from stiffpose.cli import app
from stiffpose.planning import placement as PL
from conftest import ROOT

OPEN = ROOT / "scenarios/cells/m10ia_open_cell.toml"

SMALL = f'''
kind = "placement"
scenario = "{OPEN}"
[worktable]
size = [0.6, 0.8, 0.55]
[[holes]]
point = [-0.15, -0.2, 0.0]
axis = [0.0, 0.0, -1.0]
thrust = 300.0
[[holes]]
point = [0.15, 0.2, 0.0]
axis = [0.0, 0.0, -1.0]
thrust = 300.0
[[holes]]
point = [0.0, 0.0, 0.0]
axis = [0.0, 0.0, -1.0]
thrust = 300.0
[search]
x = [0.5, 1.0]
y = [-0.4, 0.4]
yaw = [-0.5, 0.5]
samples = 8
refine_starts = 1
refine_steps = 1
map_steps = 3
'''


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    p = tmp_path_factory.mktemp("pl") / "small.toml"
    p.write_text(SMALL)
    return sp.load_problem(p).spec


@pytest.fixture(scope="module")
def placed(small):
    with ProcessPoolExecutor(max_workers=2) as ex:
        return sp.place_worktable(small, executor=ex)


def test_every_hole_posture_is_feasible_with_the_table(small, placed):
    assert placed.status == "optimal" and len(placed.holes) == 3
    scene = small.scenario.with_obstacles([small.table_geometry(placed.pose)])
    world = small.world_holes(placed.pose)
    for r, h in zip(placed.holes, world):
        assert r.status == "optimal"
        np.testing.assert_allclose(scene.robot.fk(r.q)[:3, 3], h.point, atol=1e-9)
        rep = scene.collision().report(r.q)
        assert rep.ok and rep.clearance >= scene.clearance
        assert sp.singularity_margins(scene.robot, r.q).ok()
    assert placed.objective == pytest.approx(max(r.objective for r in placed.holes))
    assert PL._overlap_reason(small, placed.pose) == ""


def test_never_worse_than_naive_and_deterministic(small, placed):
    assert placed.naive["objective_m"] is None or placed.objective <= placed.naive["objective_m"] * (1 + 1e-12)
    again = sp.place_worktable(small, executor=ThreadPoolExecutor(max_workers=2))
    np.testing.assert_allclose(again.pose, placed.pose)
    serial = sp.place_worktable(small, workers=1)
    np.testing.assert_allclose(serial.pose, placed.pose)


def test_holes_follow_the_table(small):
    pose = np.array([0.8, 0.1, np.pi / 2])
    w = small.world_holes(pose)
    np.testing.assert_allclose(w[0].point, [0.8 + 0.2, 0.1 - 0.15, 0.55], atol=1e-12)
    np.testing.assert_allclose(w[0].axis, [0, 0, -1], atol=1e-12)


def test_table_may_not_overlap_the_base(small):
    assert "robot base" in PL._overlap_reason(small, [0.0, 0.0, 0.0])
    obj, _, why = PL.evaluate_placement(small, [0.0, 0.0, 0.0])
    assert not np.isfinite(obj) and "robot base" in why


def test_infeasible_search_box(tmp_path):
    p = tmp_path / "far.toml"
    p.write_text(SMALL.replace("x = [0.5, 1.0]", "x = [2.5, 3.0]").replace("map_steps = 3", "map_steps = 0"))
    r = sp.place_worktable(sp.load_problem(p), workers=1)
    assert r.status == "infeasible" and "out of reach" in r.reason
    res = CliRunner().invoke(app, ["place", str(p), "--workers", "1"])
    assert res.exit_code == 1 and "out of reach" in " ".join(res.stderr.split())


@pytest.mark.parametrize("edit, msg", [
    (lambda s: s.replace("[worktable]\nsize = [0.6, 0.8, 0.55]", ""), "missing key 'worktable'"),
    (lambda s: s.replace("size = [0.6, 0.8, 0.55]", "size = [0.6, -0.8, 0.55]"), "worktable.size: expected 3 positive"),
    (lambda s: s.replace("x = [0.5, 1.0]", "x = [1.0, 0.5]"), "search.x: expected [low, high]"),
    (lambda s: s.replace("samples = 8", "samples = 8\nobjective = \"median\""), "search.objective"),
    (lambda s: s.replace("axis = [0.0, 0.0, -1.0]", "axis = [0.0, 0.0, 0.0]", 1), "holes[0]: hole 'hole 1': axis"),
    (lambda s: s.replace("thrust = 300.0", "thrust = -1.0", 1), "holes[0].thrust: expected a number ≥ 0"),
    (lambda s: s.replace("samples = 8", "samples = 2.5"), "search.samples: expected an integer"),
    (lambda s: s.replace("samples = 8", "samples = 8\nhops = -1"), "search.hops"),
    (lambda s: s.replace(f'scenario = "{OPEN}"', 'scenario = "nope.toml"'), "nope.toml: file not found"),
])
def test_bad_placement_files(tmp_path, edit, msg):
    p = tmp_path / "bad.toml"
    p.write_text(edit(SMALL))
    with pytest.raises(ValueError, match=msg.replace("[", r"\[").replace("]", r"\]").replace("(", r"\(")):
        sp.load_problem(p)
    res = CliRunner().invoke(app, ["place", str(p)])
    assert res.exit_code == 2 and "Traceback" not in res.stderr


def test_hops_only_add_placements(small):
    """``hops`` rounds run after the local searches: the samples are the same, the answer no worse, with
    more placements (HOP_SAMPLES of them at least); the same bytes again."""
    from dataclasses import replace

    from stiffpose.planning.place import HOP_SAMPLES
    r0, r1 = sp.place_worktable(small), sp.place_worktable(replace(small, hops=1))
    again = sp.place_worktable(replace(small, hops=1))
    assert r1.objective <= r0.objective and r1.evaluations >= r0.evaluations + HOP_SAMPLES
    assert np.array_equal(r1.history[:small.samples + 1], r0.history[:small.samples + 1])
    assert r1.history.tobytes() == again.history.tobytes() and r1.variables.tobytes() == again.variables.tobytes()


def test_place_cli_json_and_plot(tmp_path):
    p = tmp_path / "small.toml"
    p.write_text(SMALL)
    res = CliRunner().invoke(app, ["place", str(p), "--json", "--plot", str(tmp_path / "floor.png"), "--workers", "2"])
    assert res.exit_code == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["status"] == "optimal" and len(d["holes"]) == 3
    assert (tmp_path / "floor.png").stat().st_size > 10000
