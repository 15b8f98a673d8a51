"""The same question gives the same bytes on a quiet and on a fully loaded machine, on 1 core or 2
(issue 22 §1): every search stops on a count of work (solutions, collision checks, moves), never on
a clock.  Each case runs in a fresh process pinned to its cores (``sched_setaffinity``) beside
CPU-burning neighbour processes pinned to the same cores, and is compared with the quiet answer."""

import json
import os
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT

pytestmark = pytest.mark.skipif(not hasattr(os, "sched_setaffinity"), reason="needs sched_setaffinity (Linux)")
CORES = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else [0]
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")])}


@contextmanager
def burning(cores, per_core: int = 2):
    """``per_core`` busy-looping processes on each of ``cores`` for the duration (ended by their pid)."""
    procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"],
                              preexec_fn=lambda c=c: os.sched_setaffinity(0, {c}))
             for c in cores for _ in range(per_core)]
    try:
        yield
    finally:
        for p in procs:
            p.kill()
        for p in procs:
            p.wait()


def child(args, cores, cwd=None) -> str:
    """stdout of ``python args…`` run on ``cores`` only."""
    out = subprocess.run([sys.executable, *args], preexec_fn=lambda: os.sched_setaffinity(0, set(cores)),
                         capture_output=True, text=True, env=ENV, cwd=cwd, timeout=1800)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout


def quiet_and_loaded(args, cwd=None) -> dict:
    """The answers quiet (every core), loaded on one core (the child gets a third of it) and on two (half
    of each: a search that stopped on a clock would stop at another place in each)."""
    runs = {"quiet": child(args, CORES, cwd)}
    one, two = CORES[:1], CORES[:2]
    with burning(one, 2):
        runs["1 core, 2 neighbours"] = child(args, one, cwd)
    if len(two) == 2:
        with burning(two, 1):
            runs["2 cores, 2 neighbours"] = child(args, two, cwd)
    return runs


ORDER = """
import numpy as np
from stiffpose.job.order import tsp_order
g = np.random.default_rng(3)
for n in (16, 120):
    P = g.random((n, 6)) * 3
    C = np.abs(P[:, None] - P[None]).max(-1)                 # Chebyshev joint distances: move times
    print(n, tsp_order(C))
"""


def test_hole_order_is_the_same_under_load():
    runs = quiet_and_loaded(["-c", ORDER])
    assert len(set(runs.values())) == 1, runs


RRT = f"""
import numpy as np, stiffpose as sp
from stiffpose.job.sampling import rrt_connect
scene = sp.load_scenario({str(ROOT / "scenarios/cells/m10ia_drilling_cell.toml")!r})
prob = sp.load_problem({str(ROOT / "problems/drill_posture.toml")!r})
a = sp.plan_posture(scene, prob.holes[0], baselines=False).q
b = sp.plan_posture(scene, prob.holes[9], baselines=False).q.copy()
b[2] += 2 * np.pi
for _ in range(2):                                  # the second call of a process plans the same path
    v = rrt_connect(scene, a, b)
    print(None if v is None else np.round(np.array(v), 9).tolist())
"""


def test_rrt_connect_is_the_same_under_load_and_in_every_call():
    runs = quiet_and_loaded(["-c", RRT])
    assert len(set(runs.values())) == 1, runs
    first, second = runs["quiet"].splitlines()
    assert first == second and first != "None"


def _small_job(tmp_path) -> Path:
    """Four holes of the bundled job — two on the plate, the fixture face's F1 (its optimum on the back
    branch, blocked moves) and F3 — written as a job file."""
    text = (ROOT / "problems/drill_job.toml").read_text().replace('"../scenarios/', f'"{ROOT}/scenarios/')
    head, *holes = text.split("[[holes]]")
    keep = [h for h in holes if any(f'name = "{n}"' in h for n in ("A1", "C3", "F1", "F3"))]
    p = tmp_path / "small_job.toml"
    p.write_text(head.replace('formats = ["csv", "trajectory", "fanuc", "view"]', 'formats = ["csv", "trajectory", "fanuc"]')
                 + "".join("[[holes]]" + h for h in keep))
    return p


#: result.json keys that are timings of the run, not the answer
TIMINGS = ("stages_s",)


def test_a_job_gives_the_same_bytes_under_load(tmp_path):
    """result.json (its timings aside) and every program, byte for byte."""
    job = _small_job(tmp_path)
    outs = {}
    for name, cores, burn in (("quiet", CORES, 0), ("loaded", CORES[:1], 2)):
        out = tmp_path / name
        with burning(CORES[:1], burn) if burn else burning([], 0):
            child(["-m", "stiffpose.cli", "job", str(job), "--out", str(out), "--json"], cores)
        files = sorted(p.name for p in out.iterdir() if p.suffix in (".csv", ".json", ".ls"))
        d = json.loads((out / "result.json").read_text().replace(str(out), "OUT"))   # the folder's name aside
        for k in TIMINGS:
            d.pop(k, None)
        outs[name] = (files, json.dumps(d, sort_keys=True),
                      {f: (out / f).read_bytes() for f in files if f != "result.json"})
    assert outs["quiet"][0] == outs["loaded"][0]
    assert outs["quiet"][1] == outs["loaded"][1]
    for f, data in outs["quiet"][2].items():
        assert outs["loaded"][2][f] == data, f
    assert len(outs["quiet"][2]) >= 3                               # job.csv, job_trajectory.json, a .ls


def test_the_fallback_order_answers_and_says_so(monkeypatch):
    """OR-Tools made to give no route: the nearest-neighbour tour polished by 2-opt / Or-opt answers,
    the job's status is ``fallback`` and its notes say why (never an exit 3)."""
    import stiffpose as sp
    from stiffpose.job import order
    monkeypatch.setattr(order, "_ortools", lambda M, s: None)
    o = order.solve_order(np.array([[0, 1, 9, 1], [1, 0, 1, 9], [9, 1, 0, 1], [1, 9, 1, 0]], float))
    assert o.nodes in ([1, 2, 3], [3, 2, 1]) and "OR-Tools gave no route" in o.note
    res = sp.plan_job("drill_job")
    assert res.status is sp.Status.FALLBACK and res.status.exit_code == 0
    assert any("OR-Tools gave no route for 12 holes" in n for n in res.notes)
    assert len(res.plan.holes) == 12 and res.plan.flips == 0                # the default bound: F1 on the front branch
