"""Where the bundled data lives (robots, cells, problems) and how a name finds it."""

from __future__ import annotations

from pathlib import Path


def data_root() -> Path:
    """Folder holding the bundled ``scenarios/`` and ``problems/``.

    Inside an installed wheel they live in the package (``stiffpose/_data``);
    in a source checkout they are the repository's top-level folders.
    """
    here = Path(__file__).resolve().parent.parent
    packaged = here / "_data"
    if (packaged / "scenarios").is_dir():
        return packaged
    return here.parent.parent

