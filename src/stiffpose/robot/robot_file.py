"""Robot TOML files (format in ``docs/file-formats.md``)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from stiffpose import kinematics as kin
from stiffpose.errors import InputError
from stiffpose.frames import rot_x, transform, xyz_rpy_to_transform
from stiffpose.io.tomlfile import numbers, read_toml
from stiffpose.io.units import factor
from stiffpose.robot.model import Mesh, Robot, make_robot


def _get(d: dict, key: str, where: str, kind=None):
    if key not in d:
        raise InputError(f"{where}: missing field '{key}'")
    v = d[key]
    if kind is not None and not isinstance(v, kind) or isinstance(v, bool):
        raise InputError(f"{where}.{key}: expected {getattr(kind, '__name__', kind)}, got {v!r}")
    return v


def _dh(theta_offset, d, a, alpha):
    return transform(rot_x(alpha), [a, 0.0, 0.0]) if d == 0 else \
        transform(p=[0.0, 0.0, d]) @ transform(rot_x(alpha), [a, 0.0, 0.0])


def load_robot_toml(path: Path) -> Robot:
    """Load a robot TOML file (format in ``docs/file-formats.md``)."""
    where = str(path)
    doc = read_toml(path)
    name = str(doc.get("name", Path(path).parent.name))
    ch = _get(doc, "chain", where, dict)
    cw = f"{where}: chain"
    lu = factor(ch.get("length_unit", "m"), f"{cw}.length_unit")
    au = factor(ch.get("angle_unit", "rad"), f"{cw}.angle_unit")
    conv = ch.get("convention", "dh")
    if conv != "dh":
        raise InputError(f"{cw}.convention: expected 'dh', got {conv!r}")
    rows = _get(ch, "dh", cw, list)
    joints = ch.get("joints", [f"joint_{i + 1}" for i in range(len(rows))])
    F, sign, offset = [], [], []
    for i, row in enumerate(rows):
        rw = f"{cw}.dh[{i}]"
        if not isinstance(row, dict):
            raise InputError(f"{rw}: expected a table with a, d, alpha, offset, sign")
        vals = {}
        for key in ("a", "d", "alpha", "offset"):
            v = _get(row, key, rw)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                raise InputError(f"{rw}.{key}: expected a finite number, got {v!r}")
            vals[key] = float(v)
        s = row.get("sign", 1)
        if s not in (1, -1):
            raise InputError(f"{rw}.sign: expected 1 or -1, got {s!r}")
        F.append(_dh(0.0, vals["d"] * lu, vals["a"] * lu, vals["alpha"] * au))
        sign.append(float(s))
        offset.append(vals["offset"] * au)
    n = len(rows)
    T_last_flange = xyz_rpy_to_transform(numbers(ch, "flange_xyz", cw, 3, [0, 0, 0]) * lu,
                                         numbers(ch, "flange_rpy", cw, 3, [0, 0, 0]) * au)
    lim = _get(doc, "limits", where, dict)
    lw = f"{where}: limits"
    lau = factor(lim.get("angle_unit", "rad"), f"{lw}.angle_unit")
    lower = numbers(lim, "lower", lw, n) * lau
    upper = numbers(lim, "upper", lw, n) * lau
    velocity = numbers(lim, "velocity", lw, n) * lau if "velocity" in lim else None
    stiffness, ssrc = None, ""
    if "stiffness" in doc:
        st = _get(doc, "stiffness", where, dict)
        sw = f"{where}: stiffness"
        k = numbers(st, "values", sw, n) * factor(st.get("unit", "N*m/rad"), f"{sw}.unit")
        if np.any(k <= 0):
            raise InputError(f"{sw}.values: expected strictly positive stiffness, got {k.tolist()}")
        stiffness, ssrc = k, str(st.get("source", ""))
    meshes = []
    for i, m in enumerate(doc.get("meshes", [])):
        mw = f"{where}: meshes[{i}]"
        body = _get(m, "body", mw, int)
        if not 0 <= body <= n:
            raise InputError(f"{mw}.body: expected 0…{n}, got {body}")
        mp = Path(path).parent / str(_get(m, "file", mw, str))
        if not mp.is_file():
            raise InputError(f"{mw}.file: mesh {mp} not found")
        X = xyz_rpy_to_transform(numbers(m, "xyz", mw, 3, [0, 0, 0]) * lu, numbers(m, "rpy", mw, 3, [0, 0, 0]) * au)
        # mesh poses are given in DH frame `body`; store them relative to the rotated frame
        L = X if body == 0 else F[body - 1] @ X
        meshes.append(Mesh(str(m.get("link", mp.stem)), body, mp, L))
    opw = None
    if "opw" in doc:
        o = _get(doc, "opw", where, dict)
        ow = f"{where}: opw"
        vals = {k: float(_get(o, k, ow)) * lu for k in ("a1", "a2", "b", "c1", "c2", "c3", "c4")}
        opw = kin.OPWParameters(**vals, offsets=numbers(o, "offsets", ow, 6) * au,
                                sign_corrections=numbers(o, "sign_corrections", ow, 6))
    T_base = xyz_rpy_to_transform(numbers(ch, "base_xyz", cw, 3, [0, 0, 0]) * lu,
                                  numbers(ch, "base_rpy", cw, 3, [0, 0, 0]) * au)
    return make_robot(name, joints, T_base, F, sign, offset, T_last_flange, lower, upper,
                       velocity, stiffness, ssrc, meshes, opw, where)

