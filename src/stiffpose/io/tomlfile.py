"""TOML reading helpers shared by the file loaders: clear errors, relative paths."""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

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
    except RecursionError:
        raise InputError(f"{p}: TOML nested too deeply") from None


def resolve(base: Path, rel: str, where: str = "path") -> Path:
    """A path named in a file: absolute, or relative to that file's folder — never anything else
    (a missing file is an error naming both, not a bundled file of the same name)."""
    if not isinstance(rel, str) or not rel.strip():
        raise InputError(f"{where}: expected a file path, got {rel!r}")
    p = Path(rel)
    return p if p.is_absolute() else Path(os.path.normpath(Path(base).parent / p))
