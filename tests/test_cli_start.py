"""A command loads only what it uses: ``stiffpose --help`` / ``fk`` / ``ik`` never import the solvers, the
collision and mesh libraries, the plotting libraries, nor numba and scipy (fk and ik run the plain twins
of the compiled kernels: tests/test_plain_kernels.py) — a fresh interpreter per command; no timing.
(A URDF robot is read with yourdfpy, which imports trimesh: not a light command.)
Every exit code of the CLI comes from :class:`~stiffpose.status.Status` or the constants of
``status.py`` / ``cli.common``, never a number written in ``cli/``."""

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT

#: libraries none of these commands needs (numba: the compiled kernels of the batched hot paths; it would
#: bring llvmlite and scipy.linalg with it)
HEAVY = {"numba", "llvmlite", "scipy", "trimesh", "fcl", "cvxpy", "clarabel", "osqp", "casadi", "ortools", "ruckig",
         "ompl", "matplotlib", "plotly", "yourdfpy", "dask", "PIL", "pydantic"}

PROBE = """
import contextlib, io, json, sys
from stiffpose.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    try:
        main(sys.argv[1:])
    except SystemExit as e:
        code = e.code
print(json.dumps({"code": code, "modules": sorted(sys.modules)}))
"""


def loaded(*args) -> tuple[int, set]:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", "")}
    out = subprocess.run([sys.executable, "-c", PROBE, *args], capture_output=True, text=True, env=env, check=True)
    d = json.loads(out.stdout.strip().splitlines()[-1])
    return d["code"], set(d["modules"])


@pytest.mark.parametrize("args", [["--help"], ["fk", "0,0,0,0,0,0"], ["fk", "0.1,0.2,0.3,0.4,0.5,0.6", "--json"],
                                  ["ik", "0.8,0,0.9", "--abg", "0,180,0"], ["ik", "0.8,0,0.9", "--abg", "0,180,0", "--json"],
                                  ["fk", "0,0,0,0,0,0", "--robot", "abb_irb2400"]],
                         ids=["help", "fk", "fk-json", "ik", "ik-json", "fk-abb"])
def test_a_one_pose_command_imports_no_heavy_library(args):
    code, mods = loaded(*args)
    assert code == 0
    roots = {m.split(".")[0] for m in mods}
    assert not roots & HEAVY, sorted(roots & HEAVY)
    assert "stiffpose.kinematics.fast" not in mods and "stiffpose.kinematics.opw_fast" not in mods
    assert "stiffpose.planning.posture" not in mods and "stiffpose.collision.scene" not in mods


def test_the_probe_sees_a_heavy_import():
    """The probe is not blind: ``stiffpose posture`` on a cell loads the collision library."""
    _, mods = loaded("posture", "--hole", "0.8,0,0.5", "--json")
    assert "fcl" in {m.split(".")[0] for m in mods}


def _literal_exit_codes(path: Path) -> list:
    """``sys.exit(1)``, ``typer.Exit(2)``, ``code == 1`` and literal codes in tuples named like exit
    tables: every int literal 1, 2 or 3 passed to an exit or compared with a code."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", "")) in ("exit", "Exit"):
            found += [f"{path.name}:{node.lineno}" for a in node.args if isinstance(a, ast.Constant) and a.value in (1, 2, 3)]
        if isinstance(node, ast.Compare) and any(isinstance(n, ast.Name) and "code" in n.id for n in [node.left, *node.comparators]):
            found += [f"{path.name}:{node.lineno}" for n in node.comparators if isinstance(n, ast.Constant) and n.value in (1, 2, 3)]
        if isinstance(node, ast.Tuple) and any(isinstance(e, ast.Name) and e.id.endswith("Error") for e in node.elts):
            found += [f"{path.name}:{node.lineno}" for e in node.elts if isinstance(e, ast.Constant) and e.value in (1, 2, 3)]
    return found


def test_no_exit_code_is_a_number_in_the_cli():
    bad = [f for p in sorted((ROOT / "src/stiffpose/cli").glob("*.py")) for f in _literal_exit_codes(p)]
    assert not bad, bad


def test_the_exit_code_check_can_fail(tmp_path):
    p = tmp_path / "m.py"
    p.write_text("import sys, typer\nT = ((ValueError, 'x', 1),)\nif code == 1:\n    sys.exit(3)\nraise typer.Exit(2)\n")
    assert sorted(_literal_exit_codes(p)) == ["m.py:2", "m.py:3", "m.py:4", "m.py:5"]


def test_the_lazy_names_are_all_there():
    """``import stiffpose as sp`` imports nothing heavy, yet every public name, every module of the package
    (``sp.scenario``, ``sp.robot``, ``sp.identification.plan``) and ``dir(sp)`` answer as before."""
    code = ("import json, sys, stiffpose as sp\n"
            "light = not {m.split('.')[0] for m in sys.modules} & {'numba', 'scipy', 'fcl', 'trimesh', 'cvxpy'}\n"
            "names = {n: type(getattr(sp, n)).__name__ for n in sp.__all__}\n"
            "mods = [sp.scenario.thesis_scene.__module__, sp.robot.data_root.__module__,\n"
            "        sp.identification.plan.plan_candidates.__module__, sp.identification.identify.__module__]\n"
            "print(json.dumps({'light': light, 'names': names, 'mods': mods, 'dir': set(sp.__all__) <= set(dir(sp))}))")
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", "")}
    d = json.loads(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                                  check=True).stdout)
    assert d["light"] and d["dir"]
    assert len(d["names"]) == 58 and d["names"]["load_robot"] == "function" and d["names"]["Robot"] == "type"
    assert d["names"]["identify_all"] == "function" and d["names"]["PostureSettings"] == "type"
    assert d["mods"] == ["stiffpose.scenario", "stiffpose.io.paths", "stiffpose.identification.plan",
                         "stiffpose.identification.estimators"]
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        import stiffpose
        stiffpose.no_such_name
