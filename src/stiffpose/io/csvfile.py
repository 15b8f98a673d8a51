"""CSV reading shared by the measurement and hole readers: headers with unit
suffixes (``dx[mm]``), comment lines, errors naming the file, row and column."""

from __future__ import annotations

import csv
import io
import re
from pathlib import Path

import numpy as np

from stiffpose.io.files import read_text_file
from stiffpose.errors import InputError
from stiffpose.io.units import factor

_HEAD = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[\s*([^\]]+)\s*\])?\s*$")


def read_table(path) -> tuple[Path, list[str], list[float], list[tuple[int, list[str]]]]:
    """``(path, columns, SI factors, [(row number, cells), …])`` of a CSV with a header row.

    Column names are lower-cased; ``name[unit]`` gives the factor to SI.
    """
    p = Path(path)
    text = read_text_file(p, "CSV file")
    rows = [(i, r) for i, r in enumerate(csv.reader(io.StringIO(text)), start=1)
            if r and any(c.strip() for c in r) and not r[0].lstrip().startswith("#")]
    if not rows:
        raise InputError(f"{p}: empty file, expected a header row")
    cols, scale = [], []
    for h in rows[0][1]:
        m = _HEAD.match(h)
        if not m:
            raise InputError(f"{p}: header {h!r} is not a column name (like 'dx' or 'dx[mm]')")
        cols.append(m.group(1).lower())
        scale.append(1.0 if m.group(2) is None else factor(m.group(2), f"{p}: column {h!r}"))
    body = rows[1:]
    for i, r in body:
        if len(r) != len(cols):
            raise InputError(f"{p}: row {i}: expected {len(cols)} values, got {len(r)}")
    return p, cols, scale, body


def number(p: Path, row: int, col: str, text: str) -> float:
    """One finite number from a cell; errors name the file, row and column."""
    try:
        x = float(text)
    except ValueError:
        raise InputError(f"{p}: row {row}, column {col}: expected a number, got {text!r}") from None
    if not np.isfinite(x):
        raise InputError(f"{p}: row {row}, column {col}: expected a finite number, got {text!r}")
    return x
