"""Problem files (``problems/*.toml``): loading, validation, dispatch.

Every problem file has ``kind = "..."``; paths inside it are relative to the
file.  This module knows the schemas and turns a file into a result dict; the
CLI prints it.  Kinds implemented: ``"kinematics"`` (FK/IK round trip on
listed poses) and ``"identification"`` (see :mod:`stiffpose.identification`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from stiffpose.errors import InputError
from stiffpose.frames import abg_to_matrix, pose_error, rpy_to_matrix, transform
from stiffpose.robot import Robot, data_root, load_robot  # noqa: F401  (data_root: docstring example)
from stiffpose.io.tomlfile import numbers, read_toml, resolve
from stiffpose.io.units import factor

KINDS = ("posture", "placement", "kinematics", "identification", "zone", "workspace")


def load_problem(path) -> dict:
    """Read and validate the common part of a problem file.

    Returns the parsed document with ``_path`` set.

    >>> doc = load_problem(data_root() / "problems" / "ik_demo.toml")
    >>> doc["kind"]
    'kinematics'
    """
    doc = read_toml(path)
    kind = doc.get("kind")
    if kind not in KINDS:
        raise InputError(f"{path}: kind: expected one of {', '.join(KINDS)}, got {kind!r}")
    doc["_path"] = Path(path)
    return doc


def _robot_of(doc: dict, where: str) -> Robot:
    name = doc.get("robot", "fanuc_m10ia")
    if not isinstance(name, str):
        raise InputError(f"{where}: robot: expected a name or path, got {name!r}")
    if name.endswith((".toml", ".urdf")):
        name = str(resolve(doc["_path"], name))
    return load_robot(name)


def solve_kinematics(doc: dict) -> dict:
    """The FK/IK demonstration: for each listed pose, every IK solution.

    A target is ``{ q = [...] }`` (joint vector, FK gives the pose) or
    ``{ xyz = [...], rpy = [...] }`` or ``{ xyz = [...], abg = [...] }``;
    ``angle_unit`` applies to q, rpy and abg.
    """
    where = str(doc["_path"])
    robot = _robot_of(doc, where)
    au = factor(doc.get("angle_unit", "rad"), f"{where}: angle_unit")
    lu = factor(doc.get("length_unit", "m"), f"{where}: length_unit")
    targets = doc.get("targets")
    if not isinstance(targets, list) or not targets:
        raise InputError(f"{where}: targets: expected a non-empty array of tables [[targets]]")
    out = []
    for i, t in enumerate(targets):
        tw = f"{where}: targets[{i}]"
        if not isinstance(t, dict):
            raise InputError(f"{tw}: expected a table")
        if "q" in t:
            T = robot.fk(numbers(t, "q", tw, robot.n) * au)
        elif "xyz" in t and ("rpy" in t or "abg" in t):
            p = numbers(t, "xyz", tw, 3) * lu
            R = rpy_to_matrix(numbers(t, "rpy", tw, 3) * au) if "rpy" in t else \
                abg_to_matrix(*(numbers(t, "abg", tw, 3) * au))
            T = transform(R, p)
        else:
            raise InputError(f"{tw}: expected q = [...] or xyz = [...] with rpy or abg")
        sols = robot.ik(T)
        res = pose_error(T, robot.fk(sols.q)) if len(sols) else np.zeros((0, 6))
        out.append({
            "name": str(t.get("name", f"target {i + 1}")),
            "T_world_tcp": T,
            "solutions": sols.q,
            "branches": sols.branch_names(),
            "max_position_error_m": float(np.abs(res[:, :3]).max(initial=0.0)),
            "max_rotation_error_rad": float(np.abs(res[:, 3:]).max(initial=0.0)),
            "count": len(sols),
        })
    return {"kind": "kinematics", "robot": robot.name, "status": "ok" if all(o["count"] for o in out)
            else "unreachable", "targets": out}


def solve_zone(doc: dict) -> dict:
    """Dexterous zones at listed points: ``points``, ``step_deg``, optional ``wrench`` (tool axes)."""
    from stiffpose.analysis.zone import dexterous_zone
    where = str(doc["_path"])
    robot = _robot_of(doc, where)
    pts = doc.get("points")
    if not isinstance(pts, list) or not pts:
        raise InputError(f"{where}: points: expected a non-empty list of [x, y, z]")
    step = doc.get("step_deg", 5.0)
    if not isinstance(step, (int, float)) or isinstance(step, bool):
        raise InputError(f"{where}: step_deg: expected a number, got {step!r}")
    w = numbers(doc, "wrench", where, 6) if "wrench" in doc else None
    zones = []
    for i, p in enumerate(pts):
        pv = numbers({"p": p}, "p", f"{where}: points[{i}]", 3)
        zones.append(dexterous_zone(robot, pv, float(step), w))
    return {"kind": "zone", "robot": robot.name, "zones": zones}


def solve_workspace(doc: dict) -> dict:
    """A workspace cloud: ``samples``, ``method`` (random | grid), ``seed``."""
    from stiffpose.analysis.workspace import workspace_cloud
    where = str(doc["_path"])
    robot = _robot_of(doc, where)
    n = doc.get("samples", 100000)
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise InputError(f"{where}: samples: expected a positive integer, got {n!r}")
    return {"kind": "workspace", "robot": robot.name,
            "cloud": workspace_cloud(robot, n, doc.get("method", "random"), rng=doc.get("seed", 0))}


def load_posture_problem(doc: dict):
    """``kind = "posture"``: ``scenario``, ``objective``, ``tilt_deg``, ``[defaults]``
    (thrust, torque, axis for holes that do not give them), ``[[holes]]`` and/or
    ``holes_csv``.  Returns ``(scenario, holes, options)``."""
    from stiffpose.planning.holes import hole_from_table, read_holes
    from stiffpose.scenario import load_scenario
    where = str(doc["_path"])
    sc = doc.get("scenario")
    if not isinstance(sc, str):
        raise InputError(f"{where}: scenario: expected the path of a cell file, got {sc!r}")
    scene = load_scenario(resolve(doc["_path"], sc))
    lu = factor(doc.get("length_unit", "m"), f"{where}: length_unit")
    dflt = doc.get("defaults", {})
    if not isinstance(dflt, dict):
        raise InputError(f"{where}: [defaults] must be a table")
    defaults = {}
    for k in ("thrust", "torque"):
        if k in dflt:
            v = dflt[k]
            if not isinstance(v, (int, float)) or isinstance(v, bool):
                raise InputError(f"{where}: defaults.{k}: expected a number, got {v!r}")
            defaults[k] = float(v)
    if "axis" in dflt:
        defaults["axis"] = numbers(dflt, "axis", f"{where}: defaults", 3)
    holes = []
    tbl = doc.get("holes", [])
    if not isinstance(tbl, list):
        raise InputError(f"{where}: holes: expected an array of tables [[holes]]")
    for i, t in enumerate(tbl):
        holes.append(hole_from_table(t, f"{where}: holes[{i}]", defaults, lu, name=f"hole {i + 1}"))
    if "holes_csv" in doc:
        holes += read_holes(resolve(doc["_path"], str(doc["holes_csv"])), defaults)
    if not holes:
        raise InputError(f"{where}: no holes: give [[holes]] tables or holes_csv = \"file.csv\"")
    opts = {"objective": doc.get("objective", "norm"), "tilt_deg": doc.get("tilt_deg", 0.0)}
    if not isinstance(opts["tilt_deg"], (int, float)) or isinstance(opts["tilt_deg"], bool):
        raise InputError(f"{where}: tilt_deg: expected a number, got {opts['tilt_deg']!r}")
    return scene, holes, opts
