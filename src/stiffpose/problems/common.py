"""What problem files share: the robot or cell they name, units, hole lists, small table helpers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rich.table import Table

from stiffpose.errors import InputError
from stiffpose.io import schema
from stiffpose.io.tomlfile import resolve
from stiffpose.robot import Robot, load_robot


def robot_of(doc: dict, path: Path) -> Robot:
    """The robot a problem names (``robot = "fanuc_m10ia"`` or a robot .toml / .urdf path)."""
    name = schema.string(doc, "robot", str(path))
    if name.endswith((".toml", ".urdf", ".yaml", ".yml")) or "/" in name:
        name = str(resolve(path, name, f"{path}: robot"))
    try:
        return load_robot(name)
    except InputError as exc:
        raise InputError(f"{path}: robot: {exc}") from None


def scenario_of(doc: dict, path: Path):
    """The cell a problem names (``scenario = "../scenarios/cells/….toml"``), relative to the file."""
    from stiffpose.scenario import load_scenario
    return load_scenario(resolve(path, schema.string(doc, "scenario", str(path)), f"{path}: scenario"))


def hole_defaults(doc: dict, where: str) -> dict:
    """``[defaults]``: thrust [N], torque [N·m], axis for holes that do not give their own."""
    d = schema.fields(schema.table(doc, "defaults", where), f"{where}: defaults", (), ("thrust", "torque", "axis"))
    out = {}
    for k in ("thrust", "torque"):
        if k in d:
            out[k] = schema.number(d, k, f"{where}: defaults", nonneg=True)
    if "axis" in d:
        out["axis"] = schema.numbers(d, "axis", f"{where}: defaults", 3)
    return out


def kv_table(title: str, rows) -> Table:
    """A two-column quantity / value table."""
    t = Table(title=title)
    t.add_column("quantity")
    t.add_column("value", justify="right")
    for k, v in rows:
        t.add_row(k, v)
    return t


def fmt(v: float, spec: str = ".3f") -> str:
    """A number for a table, never ``-0.000``."""
    s = format(float(v) + 0.0, spec)
    return s[1:] if s.startswith("-") and float(s) == 0 else s


def xyz(p) -> str:
    return ", ".join(fmt(v, ".3f") for v in np.asarray(p, float))
