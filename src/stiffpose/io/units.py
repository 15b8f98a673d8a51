"""Unit conversion at file boundaries (inside the code everything is SI).

>>> to_si(100.0, "mm")
0.1
>>> round(to_si(90.0, "deg"), 12)
1.570796326795
"""

from __future__ import annotations

import math
from types import MappingProxyType

import numpy as np

from stiffpose.errors import InputError

#: factor that turns a value in the unit into SI (m, rad, N, N·m)
FACTORS = MappingProxyType({
    "m": 1.0, "mm": 1e-3, "cm": 1e-2, "um": 1e-6, "µm": 1e-6,
    "rad": 1.0, "deg": math.pi / 180.0,
    "n": 1.0, "kn": 1e3,
    "nm": 1.0, "n*m": 1.0, "n.m": 1.0, "n·m": 1.0,
    "n*m/rad": 1.0, "n.m/rad": 1.0, "n·m/rad": 1.0, "nm/rad": 1.0,
    "mn*m/rad": 1e6, "mn.m/rad": 1e6, "mn·m/rad": 1e6, "mnm/rad": 1e6,
    "kn*m/rad": 1e3, "kn.m/rad": 1e3, "kn·m/rad": 1e3, "knm/rad": 1e3,
})


def factor(unit: str, where: str = "unit") -> float:
    """SI factor of ``unit`` (case-insensitive); ``where`` names the field in errors."""
    key = str(unit).strip().lower()
    if key not in FACTORS:
        raise InputError(f"{where}: unknown unit {unit!r}, expected one of "
                         f"{sorted(set(k for k in FACTORS if k.isascii()))}")
    return FACTORS[key]


def to_si(value, unit: str, where: str = "unit"):
    """Value in ``unit`` → SI; arrays stay arrays."""
    f = factor(unit, where)
    return value * f if np.isscalar(value) else np.asarray(value, dtype=float) * f
