"""The one shape of every problem kind: a typed, frozen :class:`Problem` that solves to a
:class:`Result` with a :class:`~stiffpose.status.Status`, ``to_dict()``, a rich table and its figures.

A kind is one module of :mod:`stiffpose.problems` with ``KIND`` (the file's
``kind = "…"``) and ``load(doc, path) -> Problem``; the registry in
``stiffpose/problems/__init__.py`` lists them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from stiffpose.status import Status


@dataclass(frozen=True, eq=False)
class Result:
    """What a problem's solve returns.

    ``status`` is a :class:`Status`; ``reason`` says why when infeasible;
    ``notes`` are the solver's remarks (fallbacks, tolerances) as fields, not text
    to parse.
    """

    status: Status
    reason: str = ""
    notes: tuple = ()

    def to_dict(self) -> dict:
        """JSON-safe content (units in the key names or a ``units`` entry)."""
        return {"status": self.status.value, "reason": self.reason, "notes": list(self.notes)}

    def json_stream(self):
        """``(head dict, key, iterable of item dicts)`` when the result is a long list best written item
        by item (:func:`stiffpose.io.files.json_chunks`), else None (then :meth:`to_dict` is written)."""
        return None

    def tables(self) -> list:
        """Rich renderables for the terminal, most important first."""
        return []

    def figures(self, out_dir: Path) -> list[Path]:
        """Write this result's figures into ``out_dir``; the paths written."""
        return []


@dataclass(frozen=True, eq=False)
class Problem:
    """A problem file, loaded and validated (``source``: the file; ``name``: its stem)."""

    source: Path
    name: str = field(default="")

    #: the file's ``kind``
    KIND = ""
    #: keys every problem file of this kind may have besides its own
    COMMON_KEYS = ("kind", "name", "description")

    def solve(self, progress: bool = False, **options) -> Result:  # pragma: no cover - abstract
        raise NotImplementedError
