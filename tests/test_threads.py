"""Concurrent calls give exactly the sequential answers and never crash; no shared mutable caches."""

import ast
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

import stiffpose as sp
from conftest import ROOT

SRC = ROOT / "src/stiffpose"
CELL = ROOT / "scenarios/cells/m10ia_drilling_cell.toml"


def _measurements(robot, seed):
    rng = np.random.default_rng(seed)
    q = sp.identification.thesis_postures(robot)[:: 3 + seed % 3]
    w = rng.normal(0, 200.0, (len(q), 6)) * [1, 1, 1, 0.05, 0.05, 0.05]
    return sp.simulate_measurements(robot, q, w, noise={"translation": 2e-6, "rotation": 2e-5}, rng=seed)


def test_identify_from_threads_equals_sequential(robot):
    jobs = [(_measurements(robot, s), m) for s in range(8) for m in ("bounded", "ridge")]
    seq = [sp.identify(me, robot, method=m).stiffness for me, m in jobs]
    with ThreadPoolExecutor(8) as ex:
        par = list(ex.map(lambda jm: sp.identify(jm[0], robot, method=jm[1]).stiffness, jobs * 3))
    for i, k in enumerate(par):
        np.testing.assert_array_equal(k, seq[i % len(jobs)])


def test_refined_planning_from_threads_equals_sequential():
    cell = sp.load_scenario(CELL)
    holes = [sp.Hole([0.95, y, 0.55], [0, 0, -1], thrust=250.0, torque=3.0) for y in (-0.2, 0.0, 0.15)]
    kw = [dict(tilt_deg=10.0), dict(tilt_deg=5.0)]
    jobs = [(h, k) for h in holes for k in kw]
    seq = [sp.plan_posture(cell, h, **k, baselines=False) for h, k in jobs]
    fresh = sp.load_scenario(CELL)      # its collision scene is built by the threads, concurrently
    with ThreadPoolExecutor(4) as ex:
        par = list(ex.map(lambda hk: sp.plan_posture(fresh, hk[0], **hk[1], baselines=False), jobs * 2))
    for i, r in enumerate(par):
        s = seq[i % len(jobs)]
        assert r.status == s.status == "optimal"
        np.testing.assert_array_equal(r.q, s.q)
        assert r.objective == s.objective


def test_collision_scene_built_from_many_threads():
    cells = [sp.load_scenario(CELL) for _ in range(6)]
    q = np.random.default_rng(1).uniform(cells[0].robot.lower, cells[0].robot.upper, (20, 6))
    ref = cells[0].collision().lower_bounds(q)

    def go(c):
        return c.collision().lower_bounds(q)

    with ThreadPoolExecutor(6) as ex:
        outs = list(ex.map(go, cells[1:] * 3))
    for lo, ls in outs:
        np.testing.assert_array_equal(lo, ref[0])
        np.testing.assert_array_equal(ls, ref[1])


def _module_level_mutables(path: Path):
    tree = ast.parse(path.read_text())
    bad = []
    for node in tree.body:
        targets, value = [], None
        if isinstance(node, ast.Assign):
            targets, value = node.targets, node.value
        elif isinstance(node, ast.AnnAssign) and node.value is not None:
            targets, value = [node.target], node.value
        mutable = isinstance(value, (ast.Dict, ast.List, ast.Set, ast.DictComp, ast.ListComp, ast.SetComp)) or (
            isinstance(value, ast.Call) and getattr(value.func, "id", getattr(value.func, "attr", "")) in
            ("dict", "list", "set", "defaultdict", "OrderedDict"))
        if mutable:
            bad += [ast.unparse(t) for t in targets if ast.unparse(t) != "__all__"]
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            for d in node.decorator_list:
                name = ast.unparse(d)
                if "lru_cache" in name or name.endswith("cache") or "functools.cache" in name:
                    bad.append(f"{node.name} (@{name})")
        if isinstance(node, ast.ClassDef):
            for b in node.body:
                if isinstance(b, (ast.Assign, ast.AnnAssign)) and isinstance(
                        getattr(b, "value", None), (ast.Dict, ast.List, ast.Set)):
                    bad.append(f"{node.name}.{ast.unparse(b.targets[0] if isinstance(b, ast.Assign) else b.target)}")
    return bad


def test_no_module_level_mutable_state():
    found = {str(p.relative_to(SRC)): _module_level_mutables(p) for p in SRC.rglob("*.py")}
    found = {k: v for k, v in found.items() if v}
    assert not found, f"module-level mutable state (use stiffpose.threadlocal.per_thread or a tuple): {found}"


def test_the_mutable_state_check_can_fail(tmp_path):
    p = tmp_path / "m.py"
    p.write_text("import functools\n_CACHE = {}\nclass Q:\n    _cache: dict = {}\n"
                 "@functools.lru_cache(8)\ndef f():\n    pass\n")
    assert set(_module_level_mutables(p)) == {"_CACHE", "Q._cache", "f (@functools.lru_cache(8))"}
