"""``load_robot``: a bundled name, a robot TOML file or a URDF file."""

from __future__ import annotations

from pathlib import Path

from stiffpose.errors import InputError
from stiffpose.io.paths import data_root
from stiffpose.robot.model import Robot
from stiffpose.robot.robot_file import load_robot_toml
from stiffpose.robot.urdf import load_urdf


def bundled_robots() -> dict[str, Path]:
    """Bundled robot names → their ``robot.toml``."""
    root = data_root() / "scenarios" / "robots"
    return {p.parent.name: p for p in sorted(root.glob("*/robot.toml"))}



def load_robot(name_or_path: str | Path = "fanuc_m10ia") -> Robot:
    """Load a robot by bundled name, robot TOML path or URDF path.

    Examples
    --------
    >>> r = load_robot("fanuc_m10ia")
    >>> r.n, r.opw is not None
    (6, True)
    """
    s = str(name_or_path)
    bundled = bundled_robots()
    if s in bundled:
        return load_robot_toml(bundled[s])
    p = Path(s)
    if p.suffix.lower() == ".urdf":
        return load_urdf(p)
    if p.suffix.lower() == ".toml":
        return load_robot_toml(p)
    if p.is_dir() and (p / "robot.toml").is_file():
        return load_robot_toml(p / "robot.toml")
    raise InputError(f"robot: unknown robot {s!r}; expected a bundled name "
                     f"({', '.join(bundled) or 'none'}), a robot .toml or a .urdf path")
