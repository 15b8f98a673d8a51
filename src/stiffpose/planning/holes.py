"""Hole lists: TOML tables in problem files and CSV files.

CSV columns: ``x, y, z`` (required), ``nx, ny, nz`` (the axis; all three or
none), ``thrust``, ``torque``, ``name`` (optional). Units SI, or a suffix in
the header: ``x[mm]``, ``thrust[kN]``.
"""

from __future__ import annotations

import numpy as np

from stiffpose.io.csvfile import number, read_table
from stiffpose.errors import InputError
from stiffpose.planning.posture import Hole


def hole_from_table(t: dict, where: str, defaults: dict | None = None, lu: float = 1.0,
                    name: str = "") -> Hole:
    """A :class:`Hole` from a TOML table ``{point, axis, thrust, torque, name}``."""
    defaults = defaults or {}
    if not isinstance(t, dict):
        raise InputError(f"{where}: expected a table with point = [x, y, z]")
    for k in t:
        if k not in ("point", "axis", "thrust", "torque", "name"):
            raise InputError(f"{where}: unknown field '{k}'; expected point, axis, thrust, torque, name")
    if "point" not in t:
        raise InputError(f"{where}: missing field 'point' (3 numbers)")

    def vec(key):
        v = t[key]
        if not isinstance(v, list) or len(v) != 3 or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            raise InputError(f"{where}.{key}: expected 3 numbers, got {v!r}")
        a = np.asarray(v, float)
        if not np.all(np.isfinite(a)):
            raise InputError(f"{where}.{key}: expected finite numbers, got {v!r}")
        return a

    nm = str(t.get("name", name))
    axis = vec("axis") if "axis" in t else defaults.get("axis")
    try:
        return Hole(vec("point") * lu, axis, thrust=t.get("thrust", defaults.get("thrust", 250.0)),
                    torque=t.get("torque", defaults.get("torque", 0.0)), name=nm)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None


def read_holes(path, defaults: dict | None = None) -> list[Hole]:
    """Read a hole CSV; errors name the file, row and column.

    >>> import tempfile, os
    >>> p = os.path.join(tempfile.mkdtemp(), "h.csv")
    >>> _ = open(p, "w").write("name,x[mm],y[mm],z[mm],nx,ny,nz,thrust\\nA1,800,0,550,0,0,-1,300\\n")
    >>> h = read_holes(p)[0]
    >>> h.name, h.point.tolist(), h.thrust
    ('A1', [0.8, 0.0, 0.55], 300.0)
    """
    defaults = defaults or {}
    p, cols, scale, body = read_table(path)
    for c in ("x", "y", "z"):
        if c not in cols:
            raise InputError(f"{p}: missing column {c}; expected x, y, z[, nx, ny, nz][, thrust, torque][, name]")
    has_axis = all(c in cols for c in ("nx", "ny", "nz"))
    if any(c in cols for c in ("nx", "ny", "nz")) and not has_axis:
        raise InputError(f"{p}: give all of nx, ny, nz or none")
    holes = []
    for i, r in body:
        vals = {c: (v.strip() if c == "name" else number(p, i, c, v) * s) for c, s, v in zip(cols, scale, r)}
        axis = np.array([vals["nx"], vals["ny"], vals["nz"]]) if has_axis else defaults.get("axis")
        try:
            holes.append(Hole([vals["x"], vals["y"], vals["z"]], axis,
                              thrust=vals.get("thrust", defaults.get("thrust", 250.0)),
                              torque=vals.get("torque", defaults.get("torque", 0.0)),
                              name=vals.get("name") or f"row {i}"))
        except InputError as exc:
            raise InputError(f"{p}: row {i}: {exc}") from None
    if not holes:
        raise InputError(f"{p}: no data rows")
    return holes
