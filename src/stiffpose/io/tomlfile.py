"""TOML reading helpers shared by the file loaders: clear errors, relative paths."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np

from stiffpose.io.files import read_text_file
from stiffpose.errors import InputError


def read_toml(path) -> dict:
    """Parse a TOML file; errors name the file and, for syntax errors, the line."""
    p = Path(path)
    text = read_text_file(p, "TOML file")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{p}: TOML syntax error: {exc}") from None


def resolve(base: Path, rel: str) -> Path:
    """A path from a problem file: absolute, relative to the file, or bundled."""
    p = Path(rel)
    if p.is_absolute():
        return p
    cand = (Path(base).parent / p)
    if cand.exists():
        return cand
    from stiffpose.io.paths import data_root
    bundled = data_root() / Path(*[part for part in p.parts if part != ".."])
    return bundled if bundled.exists() else cand


def numbers(d: dict, key: str, where: str, n: int | None = None, default=None) -> np.ndarray:
    """A list of finite numbers from a TOML table, validated."""
    if key not in d:
        if default is not None:
            return np.asarray(default, float)
        raise InputError(f"{where}: missing field '{key}'")
    v = d[key]
    if not isinstance(v, list) or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        raise InputError(f"{where}.{key}: expected a list of numbers, got {v!r}")
    if n is not None and len(v) != n:
        raise InputError(f"{where}.{key}: expected {n} numbers, got {len(v)}")
    a = np.asarray(v, float)
    if not np.all(np.isfinite(a)):
        raise InputError(f"{where}.{key}: expected finite numbers, got {v!r}")
    return a


