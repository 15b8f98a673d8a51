"""Files in and out: reading text safely (size-bounded, no FIFOs), JSON-safe conversion, atomic writes."""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from stiffpose.errors import InputError


def jsonable(x):
    """Recursively convert numpy values / dataclass dicts to JSON-safe Python.

    NaN and inf become ``None`` (JSON has neither).

    >>> jsonable({"a": np.array([1.0, np.nan])})
    {'a': [1.0, None]}
    """
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, Path):
        return str(x)
    return x


def dumps(x) -> str:
    """JSON text of :func:`jsonable` ``x``."""
    return json.dumps(jsonable(x), indent=2, allow_nan=False)


def json_chunks(head: dict, key: str, items):
    """JSON text of ``{**head, key: [*items]}`` in pieces, one item at a time: a long list is never held
    as one string (nor as one converted object).

    >>> json.loads("".join(json_chunks({"a": 1}, "holes", iter([{"b": np.float64(2.0)}, {"b": np.nan}]))))
    {'a': 1, 'holes': [{'b': 2.0}, {'b': None}]}
    """
    yield "{\n"
    for k, v in head.items():
        yield f"  {json.dumps(str(k))}: {json.dumps(jsonable(v), allow_nan=False)},\n"
    yield f"  {json.dumps(key)}: ["
    sep = "\n    "
    for it in items:
        yield sep + json.dumps(jsonable(it), allow_nan=False)
        sep = ",\n    "
    yield "\n  ]\n}\n"


def write_atomic(path: Path, data) -> Path:
    """Write a file so that it is either complete or absent (temp file + rename); ``data`` is text,
    bytes or an iterable of text pieces (written as they come)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    mode = "wb" if isinstance(data, bytes) else "w"
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode) as f:
            if isinstance(data, (str, bytes)):
                f.write(data)
            else:
                for piece in data:
                    f.write(piece)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


#: the largest input text file read [bytes]; problem, cell, robot and CSV files are far smaller
MAX_TEXT_BYTES = 64 * 2 ** 20


def read_text_file(path, what: str = "file", max_bytes: int = MAX_TEXT_BYTES) -> str:
    """The text of a regular file; a missing file, a folder, a FIFO or device, a file larger
    than ``max_bytes``, an unreadable path or binary data is an :class:`InputError` naming it.

    >>> read_text_file("/nonexistent.toml")
    Traceback (most recent call last):
    ...
    stiffpose.errors.InputError: /nonexistent.toml: file not found
    """
    import stat
    p = Path(path)
    try:
        st = p.stat()
        if stat.S_ISDIR(st.st_mode):
            raise InputError(f"{p}: is a directory, expected a {what}")
        if not stat.S_ISREG(st.st_mode):
            raise InputError(f"{p}: not a regular file (a pipe or device?), expected a {what}")
        if st.st_size > max_bytes:
            raise InputError(f"{p}: {st.st_size / 2 ** 20:.1f} MiB, larger than the {max_bytes / 2 ** 20:.0f} MiB "
                             f"a {what} may have")
        with open(p, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except FileNotFoundError:
        raise InputError(f"{p}: file not found") from None
    except OSError as exc:
        raise InputError(f"{p}: cannot read: {exc.strerror or exc}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{p}: not a UTF-8 text file, expected a {what}") from None
