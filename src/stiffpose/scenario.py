"""Cell files (``scenarios/cells/*.toml``): robot + base pose, tool, obstacles, limits.

Format (SI units unless ``length_unit`` / ``angle_unit`` say otherwise;
world = the robot base frame unless ``[robot]`` gives a base pose)::

    [robot]
    name = "fanuc_m10ia"            # bundled name or path to a robot file
    base_xyz = [0, 0, 0]
    base_rpy = [0, 0, 0]
    [tool]
    tcp_xyz = [0, 0, 0.22]          # TCP in the tool0 frame
    tcp_rpy = [0, 0, 0]
    [[tool.boxes]]                  # collision boxes in the tool0 frame (or tool.mesh = "x.stl")
    size = [0.1, 0.1, 0.15]
    xyz = [0, 0, 0.075]
    [[obstacles]]                   # boxes (size, xyz = centre, rpy) or meshes (mesh, xyz, rpy)
    name = "table"
    size = [0.8, 1.0, 0.6]
    xyz = [0.85, 0, 0.3]
    [limits]                        # defaults shown
    clearance = 0.01
    wrist_deg = 10.0
    shoulder_m = 0.10
    elbow_deg = 5.0
    inv_condition = 0.01            # arm margin of robots without a spherical wrist

Every field is validated; errors name the file, the field and what was expected.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from stiffpose.errors import InputError
from stiffpose.frames import xyz_rpy_to_transform
from stiffpose.robot import Robot, data_root, load_robot  # noqa: F401  (data_root: docstring example)
from stiffpose.analysis.singularity import SingularityLimits
from stiffpose.io.tomlfile import read_toml, resolve
from stiffpose.io.units import factor

#: serialises the first build of a cell's collision scene (the scene itself is immutable)
_BUILD = threading.Lock()


@dataclass(frozen=True, eq=False)
class Geometry:
    """A box (``size`` (3,) [m]) or a mesh (``mesh`` path), placed by ``T`` (4, 4)."""

    name: str
    T: np.ndarray
    size: np.ndarray | None = None
    mesh: Path | None = None


@dataclass(frozen=True, eq=False)
class Scenario:
    """A drilling cell.

    robot : Robot with its base pose and tool (TCP) applied;
    tool : tuple of Geometry in the tool0 frame; obstacles : tuple of Geometry in world;
    clearance : minimum distance [m] between moving bodies and obstacles;
    singularity : SingularityLimits; source : the file.
    """

    robot: Robot
    tool: tuple
    obstacles: tuple
    clearance: float = 0.01
    singularity: SingularityLimits = field(default_factory=SingularityLimits)
    source: str = ""
    name: str = ""

    def __getstate__(self):
        """Pickle without the cached FCL scene (rebuilt on demand in another process)."""
        d = dict(self.__dict__)
        d.pop("_collision", None)
        return d

    def __setstate__(self, d):
        self.__dict__.update(d)

    def with_obstacles(self, extra) -> "Scenario":
        """The same cell with more obstacles (e.g. a placed worktable)."""
        return replace(self, obstacles=tuple(self.obstacles) + tuple(extra))

    def collision(self):
        """The :class:`stiffpose.collision.CollisionScene` of this cell: built on first use (once,
        even when several threads ask at the same time), immutable afterwards."""
        cs = self.__dict__.get("_collision")
        if cs is None:
            with _BUILD:
                cs = self.__dict__.get("_collision")
                if cs is None:
                    from stiffpose.collision import CollisionScene
                    cs = CollisionScene(self.robot, self.tool, self.obstacles, self.clearance)
                    object.__setattr__(self, "_collision", cs)
        return cs


def _num(v, where: str, positive: bool = False, nonneg: bool = False) -> float:
    if not isinstance(v, (int, float)) or isinstance(v, bool) or not np.isfinite(v):
        raise InputError(f"{where}: expected a finite number, got {v!r}")
    if positive and v <= 0:
        raise InputError(f"{where}: expected a positive number, got {v!r}")
    if nonneg and v < 0:
        raise InputError(f"{where}: expected a number ≥ 0, got {v!r}")
    return float(v)


def _vec3(d: dict, key: str, where: str, default=None, positive: bool = False) -> np.ndarray:
    if key not in d:
        if default is None:
            raise InputError(f"{where}: missing field '{key}' (3 numbers)")
        return np.asarray(default, float)
    v = d[key]
    if not isinstance(v, list):
        raise InputError(f"{where}.{key}: expected a list of 3 numbers, got {v!r}")
    if len(v) != 3:
        raise InputError(f"{where}.{key}: expected 3 numbers, got {len(v)}")
    out = np.array([_num(x, f"{where}.{key}[{i}]") for i, x in enumerate(v)])
    if positive and np.any(out <= 0):
        raise InputError(f"{where}.{key}: expected 3 positive sizes, got {v!r}")
    return out


def _table(d: dict, key: str, where: str) -> dict:
    v = d.get(key, {})
    if not isinstance(v, dict):
        raise InputError(f"{where}: [{key}] must be a table, got {v!r}")
    return v


_KNOWN = frozenset({"robot", "tool", "obstacles", "limits", "length_unit", "angle_unit", "name", "description"})


def _geometry(g: dict, where: str, path: Path, lu: float, au: float) -> Geometry:
    if not isinstance(g, dict):
        raise InputError(f"{where}: expected a table")
    T = xyz_rpy_to_transform(_vec3(g, "xyz", where, [0, 0, 0]) * lu, _vec3(g, "rpy", where, [0, 0, 0]) * au)
    name = str(g.get("name", where.rsplit(": ", 1)[-1]))
    if "size" in g and "mesh" in g:
        raise InputError(f"{where}: give size (a box) or mesh, not both")
    if "size" in g:
        return Geometry(name, T, size=_vec3(g, "size", where, positive=True) * lu)
    if "mesh" in g:
        m = g["mesh"]
        if not isinstance(m, str):
            raise InputError(f"{where}.mesh: expected a file name, got {m!r}")
        mp = resolve(path, m)
        if not mp.is_file():
            raise InputError(f"{where}.mesh: mesh file {mp} not found")
        return Geometry(name, T, mesh=mp)
    raise InputError(f"{where}: expected size = [x, y, z] (a box) or mesh = \"file.stl\"")


def load_scenario(path) -> Scenario:
    """Load and validate a cell file.

    Examples
    --------
    >>> s = load_scenario(data_root() / "scenarios/cells/m10ia_drilling_cell.toml")
    >>> s.robot.name, len(s.obstacles) > 0
    ('fanuc_m10ia', True)
    """
    p = Path(path)
    doc = read_toml(p)
    where = str(p)
    unknown = set(doc) - _KNOWN
    if unknown:
        raise InputError(f"{where}: unknown section(s) {sorted(unknown)}; expected {sorted(_KNOWN)}")
    lu = factor(doc.get("length_unit", "m"), f"{where}: length_unit")
    au = factor(doc.get("angle_unit", "rad"), f"{where}: angle_unit")
    rb = _table(doc, "robot", where)
    name = rb.get("name", "fanuc_m10ia")
    if not isinstance(name, str):
        raise InputError(f"{where}: robot.name: expected a bundled name or a path, got {name!r}")
    if name.endswith((".toml", ".urdf")):
        name = str(resolve(p, name))
    try:
        robot = load_robot(name)
    except InputError as exc:
        raise InputError(f"{where}: robot.name: {exc}") from None
    base = xyz_rpy_to_transform(_vec3(rb, "base_xyz", f"{where}: robot", [0, 0, 0]) * lu,
                                _vec3(rb, "base_rpy", f"{where}: robot", [0, 0, 0]) * au)
    tl = _table(doc, "tool", where)
    tw = f"{where}: tool"
    tcp = xyz_rpy_to_transform(_vec3(tl, "tcp_xyz", tw, [0, 0, 0]) * lu, _vec3(tl, "tcp_rpy", tw, [0, 0, 0]) * au)
    robot = robot.with_base(base).with_tool(tcp)
    tool = []
    boxes = tl.get("boxes", [])
    if not isinstance(boxes, list):
        raise InputError(f"{tw}.boxes: expected an array of tables [[tool.boxes]]")
    for i, b in enumerate(boxes):
        tool.append(_geometry(b, f"{tw}.boxes[{i}]", p, lu, au))
    if "mesh" in tl:
        tool.append(_geometry({"mesh": tl["mesh"], "xyz": tl.get("mesh_xyz", [0, 0, 0]),
                               "rpy": tl.get("mesh_rpy", [0, 0, 0]), "name": "tool mesh"}, tw, p, lu, au))
    obs = []
    ol = doc.get("obstacles", [])
    if not isinstance(ol, list):
        raise InputError(f"{where}: obstacles: expected an array of tables [[obstacles]]")
    for i, o in enumerate(ol):
        g = _geometry(o, f"{where}: obstacles[{i}]", p, lu, au)
        obs.append(g)
    lim = _table(doc, "limits", where)
    lw = f"{where}: limits"
    for k in lim:
        if k not in ("clearance", "wrist_deg", "shoulder_m", "elbow_deg", "inv_condition"):
            raise InputError(f"{lw}: unknown field '{k}'; expected clearance, wrist_deg, shoulder_m, elbow_deg, "
                             f"inv_condition")
    clearance = _num(lim.get("clearance", 0.01), f"{lw}.clearance", nonneg=True)
    sl = SingularityLimits(wrist_deg=_num(lim.get("wrist_deg", 10.0), f"{lw}.wrist_deg", nonneg=True),
                           shoulder_m=_num(lim.get("shoulder_m", 0.10), f"{lw}.shoulder_m", nonneg=True),
                           elbow_deg=_num(lim.get("elbow_deg", 5.0), f"{lw}.elbow_deg", nonneg=True),
                           inv_condition=_num(lim.get("inv_condition", 0.01), f"{lw}.inv_condition", nonneg=True))
    return Scenario(robot, tuple(tool), tuple(obs), clearance, sl, where, str(doc.get("name", p.stem)))


def thesis_scene(robot: Robot) -> Scenario:
    """The dissertation's rig as a cell: the bare flange, no tool geometry, and the floor
    (z = 0) as the only obstacle — contact with it is a collision.

    >>> s = thesis_scene(load_robot("fanuc_m10ia"))
    >>> [g.name for g in s.obstacles], s.clearance
    (['floor'], 0.0)
    """
    from stiffpose.frames import transform
    floor = Geometry("floor", transform(p=[0.3, 0.0, -0.025]), size=np.array([4.0, 4.0, 0.05]))
    return replace(bare_scenario(robot), obstacles=(floor,), name=f"{robot.name} on the floor")


def bare_scenario(robot: Robot, clearance: float = 0.0) -> Scenario:
    """A cell with no tool geometry and no obstacles (for studies without collisions)."""
    return Scenario(robot, (), (), clearance, SingularityLimits(), "", robot.name)
