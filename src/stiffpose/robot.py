"""The robot model: chain, limits, tool, stiffness and meshes; ``load_robot``.

A :class:`Robot` is immutable; per-call work lives in :mod:`stiffpose.kinematics`.
Robots come from a bundled name (``"fanuc_m10ia"``), a robot TOML file
(``scenarios/robots/<name>/robot.toml``) or a URDF file (a serial chain of
revolute joints, parsed with the standard library).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from . import kinematics as kin
from .checks import check_transform
from .errors import InputError
from .frames import inv_transform, rot_x, transform, xyz_rpy_to_transform
from .tomlio import numbers, read_toml
from .units import factor


# --------------------------------------------------------------------------- data locations
def data_root() -> Path:
    """Folder holding the bundled ``scenarios/`` and ``problems/``.

    Inside an installed wheel they live in the package (``stiffpose/_data``);
    in a source checkout they are the repository's top-level folders.
    """
    here = Path(__file__).resolve().parent
    packaged = here / "_data"
    if (packaged / "scenarios").is_dir():
        return packaged
    return here.parent.parent


def bundled_robots() -> dict[str, Path]:
    """Bundled robot names → their ``robot.toml``."""
    root = data_root() / "scenarios" / "robots"
    return {p.parent.name: p for p in sorted(root.glob("*/robot.toml"))}


# --------------------------------------------------------------------------- the model
@dataclass(frozen=True, eq=False)
class Mesh:
    """A collision mesh rigidly attached to a body of the chain.

    ``body`` is 0 for the base, i ≥ 1 for the body joint i moves;
    ``T_body_mesh`` places the mesh in that body's frame (see
    :func:`stiffpose.kinematics.chain_frames`).
    """

    link: str
    body: int
    path: Path
    T_body_mesh: np.ndarray


@dataclass(frozen=True, eq=False)
class Robot:
    """A serial robot: kinematics, limits, tool, stiffness, meshes.

    Attributes
    ----------
    name : str
    joint_names : tuple of str
    chain : Chain
        Canonical kinematic chain, TCP included (``chain.T_tip``).
    lower, upper : (n,) float [rad]
        Joint limits in public (URDF) joint coordinates.
    velocity : (n,) float [rad/s] or None
    stiffness : (n,) float [N·m/rad] or None
        Joint stiffness of the VJM model; ``None`` when the source has none.
    stiffness_source : str
    meshes : tuple of Mesh
    T_flange_tcp : (4, 4) float [m]
        TCP in the flange (``tool0``) frame; identity for the bare flange.
    T_last_flange : (4, 4) float [m]
        Flange in the chain's last frame.
    opw : OPWParameters or None
        Present when the robot has the closed-form ortho-parallel IK.
    spherical_wrist : bool
        The J4–J6 axes meet in a point and J2 ∥ J3 (set from the chain): the
        singularity margins are then per type (:mod:`stiffpose.singularity`).
    """

    name: str
    joint_names: tuple
    chain: kin.Chain
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray | None
    stiffness: np.ndarray | None
    stiffness_source: str
    meshes: tuple
    T_flange_tcp: np.ndarray
    T_last_flange: np.ndarray
    T_world_base: np.ndarray
    T_base_chain: np.ndarray
    opw: kin.OPWParameters | None = None
    source: str = ""
    _opw_frames: tuple | None = field(default=None, repr=False)
    spherical_wrist: bool = False

    # ------------------------------------------------------------------ properties
    @property
    def n(self) -> int:
        """Number of joints."""
        return self.chain.n

    # ------------------------------------------------------------------ kinematics
    def fk(self, q) -> np.ndarray:
        """TCP pose in world, ``q : (..., n) [rad] -> (..., 4, 4) [m]``.

        Examples
        --------
        >>> r = load_robot("fanuc_m10ia")
        >>> np.round(r.fk(np.zeros(6))[:3, 3], 6) + 0.0   # + 0.0 drops signed zeros
        array([0.89, 0.  , 1.25])
        """
        return kin.chain_fk(self.chain, q)

    def jacobian(self, q) -> np.ndarray:
        """Geometric Jacobian at the TCP, world axes: ``(..., n) -> (..., 6, n)``, rows ``[v; ω]``.

        Examples
        --------
        >>> r = load_robot("fanuc_m10ia")
        >>> np.round(r.jacobian(np.zeros(6))[:, 0], 6) + 0.0   # J1 column at q = 0
        array([0.  , 0.89, 0.  , 0.  , 0.  , 1.  ])
        """
        return kin.chain_jacobian(self.chain, q)

    def fk_jacobian(self, q):
        """``(fk(q), jacobian(q))`` from one pass over the chain."""
        return kin.chain_fk_jacobian(self.chain, q)

    def ik(self, T_world_tcp, verify: bool = False) -> kin.IKSolutions:
        """Every IK solution inside the joint limits.

        ``T_world_tcp : (4, 4)`` → ``.q (m, n)``, ``.branch (m,)``;
        ``(N, 4, 4)`` → padded ``.q (N, M, n)`` with ``.valid (N, M)``.
        Analytic (OPW, complete) when the robot has OPW parameters, otherwise
        numerical damped least squares from many seeds (``.complete`` False).
        ``verify=True`` re-checks every solution by FK (the analytic path is
        exact by construction and polished where it is not; see
        :func:`stiffpose.kinematics.opw_ik`).

        Examples
        --------
        >>> r = load_robot("fanuc_m10ia")
        >>> sols = r.ik(r.fk([0.1, 0.2, -0.3, 0.4, 0.5, 0.6]))
        >>> bool(np.any(np.all(np.isclose(sols.q, [0.1, 0.2, -0.3, 0.4, 0.5, 0.6]), axis=1)))
        True
        """
        if self.opw is not None:
            return kin.opw_ik(self.chain, self.opw, self._opw_frames, self.lower, self.upper,
                              T_world_tcp, verify=verify)
        return kin.numeric_ik(self.chain, self.lower, self.upper, T_world_tcp)

    def ik_candidates(self, T_world_tcp):
        """One in-limit solution per branch, for feasibility searches.

        ``T (..., 4, 4)`` → ``q (..., S, n)``, ``valid (..., S)``, ``branch (..., S)``:
        S = 8 OPW branches (each joint at the in-limit winding nearest to 0); for a
        numerical robot every solution :meth:`ik` finds.

        >>> r = load_robot("fanuc_m10ia")
        >>> q, valid, branch = r.ik_candidates(r.fk([0.1, 0.2, -0.3, 0.4, 0.5, 0.6]))
        >>> q.shape, int(valid.sum())
        ((8, 6), 6)
        """
        if self.opw is not None:
            q, v = kin.opw_ik_candidates(self.chain, self.opw, self._opw_frames, self.lower,
                                         self.upper, T_world_tcp)
            return q, v, np.broadcast_to(np.arange(8), v.shape)
        s = self.ik(np.asarray(T_world_tcp)[None] if np.ndim(T_world_tcp) == 2 else T_world_tcp)
        q, v, b = s.q, s.valid, s.branch
        if q.shape[-2] == 0:                 # nothing reached anywhere: one empty slot, not zero
            q = np.full(q.shape[:-2] + (1, self.n), np.nan)
            v = np.zeros(v.shape[:-1] + (1,), dtype=bool)
            b = np.full(b.shape[:-1] + (1,), -1)
        if np.ndim(T_world_tcp) == 2:
            q, v, b = q[0], v[0], b[0]
        return q, v, b

    def body_frames(self, q) -> np.ndarray:
        """Body frames ``(..., n) -> (..., n + 1, 4, 4)``: base, then each moving body."""
        F = kin.chain_frames(self.chain, q)
        base = np.broadcast_to(self.chain.T_base, F.shape[:-3] + (1, 4, 4))
        return np.concatenate([base, F], axis=-3)

    def mesh_poses(self, q) -> np.ndarray:
        """World pose of every mesh in :attr:`meshes`, ``(..., n) -> (..., len(meshes), 4, 4)``."""
        F = self.body_frames(q)
        idx = [m.body for m in self.meshes]
        L = np.stack([m.T_body_mesh for m in self.meshes])
        return F[..., idx, :, :] @ L

    def within_limits(self, q, margin: float = 0.0) -> np.ndarray:
        """``(..., n) -> (...)`` bool: every joint within ``[lower + margin, upper − margin]``.

        >>> load_robot("fanuc_m10ia").within_limits([[0, 0, 0, 0, 0, 0], [0, 3.0, 0, 0, 0, 0]]).tolist()
        [True, False]
        """
        q = np.asarray(q, dtype=float)
        return np.all((q >= self.lower + margin) & (q <= self.upper - margin), axis=-1)

    # ------------------------------------------------------------------ variants
    def with_tool(self, T_flange_tcp) -> "Robot":
        """The same robot with a tool: TCP at ``T_flange_tcp (4, 4) [m]`` in the flange (tool0) frame.

        Examples
        --------
        >>> from stiffpose.frames import transform
        >>> r = load_robot("fanuc_m10ia").with_tool(transform(p=[0, 0, 0.22]))
        >>> np.round(r.fk(np.zeros(6))[:3, 3], 6) + 0.0
        array([1.11, 0.  , 1.25])
        """
        T = check_transform(T_flange_tcp, "T_flange_tcp")
        return self._rebuild(T_flange_tcp=T)

    def with_base(self, T_world_base) -> "Robot":
        """The same robot standing at ``T_world_base (4, 4) [m]`` in the world.

        >>> from stiffpose.frames import transform
        >>> r = load_robot("fanuc_m10ia").with_base(transform(p=[1.0, 0.0, 0.0]))
        >>> np.round(r.fk(np.zeros(6))[:3, 3], 6) + 0.0
        array([1.89, 0.  , 1.25])
        """
        T = check_transform(T_world_base, "T_world_base")
        return self._rebuild(T_world_base=T)

    def with_stiffness(self, k, source: str = "user") -> "Robot":
        """The same robot with joint stiffness ``k (n,) [N·m/rad]``.

        >>> load_robot("fanuc_m10ia").with_stiffness([1e7, 6e6, 6e6, 2e4, 4e4, 3e4]).stiffness[3]
        np.float64(20000.0)
        """
        from .checks import check_positive
        k = check_positive(k, "stiffness", (self.n,))
        return replace(self, stiffness=k, stiffness_source=source)

    def with_opw(self, opw: kin.OPWParameters) -> "Robot":
        """The same robot with the closed-form OPW inverse kinematics (complete, all branches).

        ``opw`` uses the ROS-Industrial ``opw_kinematics`` convention
        ``q = sign · (θ_opw + offset)``; it must reproduce this robot's chain (checked to
        1e-9 over random poses, else :class:`InputError`) — e.g. a URDF plus the
        parameters of its ``opw_parameters_*.yaml``.

        >>> r = load_robot("fanuc_m10ia")
        >>> u = load_robot(data_root() / "scenarios/robots/fanuc_m10ia/m10ia.urdf").with_opw(r.opw)
        >>> u.ik(u.fk([0.1, 0.2, -0.3, 0.4, 0.5, 0.6])).complete
        True
        """
        if self.n != 6:
            raise InputError(f"robot {self.name!r}: OPW kinematics needs 6 joints, it has {self.n}")
        return self._rebuild(opw=opw)

    def _rebuild(self, **kw) -> "Robot":
        r = replace(self, **kw)
        chain = self.chain.replace(T_base=r.T_world_base @ r.T_base_chain,
                                   T_tip=r.T_last_flange @ r.T_flange_tcp)
        from .singularity import spherical_wrist
        r = replace(r, chain=chain, spherical_wrist=spherical_wrist(chain))
        if r.opw is not None:
            object.__setattr__(r, "_opw_frames", kin.check_opw_consistency(chain, r.opw))
        return r

    def require_stiffness(self) -> np.ndarray:
        """The joint stiffness, or a clear error when the robot has none."""
        if self.stiffness is None:
            raise InputError(f"robot {self.name!r} has no joint stiffness: give [stiffness] in its "
                             f"robot file or pass k=…")
        return self.stiffness


def _make_robot(name, joint_names, T_base_chain, F, sign, offset, T_last_flange, lower, upper,
                velocity, stiffness, stiffness_source, meshes, opw, source) -> Robot:
    n = len(joint_names)
    lower = np.asarray(lower, float)
    upper = np.asarray(upper, float)
    if lower.shape != (n,) or upper.shape != (n,):
        raise InputError(f"{source}: limits: expected {n} lower and {n} upper values")
    if np.any(lower >= upper):
        j = int(np.argmax(lower >= upper))
        raise InputError(f"{source}: limits of {joint_names[j]}: lower {lower[j]} must be < upper {upper[j]}")
    chain = kin.Chain(T_base=T_base_chain, F=np.asarray(F, float), sign=np.asarray(sign, float),
                      offset=np.asarray(offset, float), T_tip=T_last_flange)
    r = Robot(name=name, joint_names=tuple(joint_names), chain=chain, lower=lower, upper=upper,
              velocity=None if velocity is None else np.asarray(velocity, float),
              stiffness=None if stiffness is None else np.asarray(stiffness, float),
              stiffness_source=stiffness_source, meshes=tuple(meshes),
              T_flange_tcp=np.eye(4), T_last_flange=T_last_flange, T_world_base=np.eye(4),
              T_base_chain=T_base_chain, opw=opw, source=str(source))
    return r._rebuild()


# --------------------------------------------------------------------------- TOML robots
def _get(d: dict, key: str, where: str, kind=None):
    if key not in d:
        raise InputError(f"{where}: missing field '{key}'")
    v = d[key]
    if kind is not None and not isinstance(v, kind) or isinstance(v, bool):
        raise InputError(f"{where}.{key}: expected {getattr(kind, '__name__', kind)}, got {v!r}")
    return v


def _dh(theta_offset, d, a, alpha):
    return transform(rot_x(alpha), [a, 0.0, 0.0]) if d == 0 else \
        transform(p=[0.0, 0.0, d]) @ transform(rot_x(alpha), [a, 0.0, 0.0])


def load_robot_toml(path: Path) -> Robot:
    """Load a robot TOML file (format in ``docs/file-formats.md``)."""
    where = str(path)
    doc = read_toml(path)
    name = str(doc.get("name", Path(path).parent.name))
    ch = _get(doc, "chain", where, dict)
    cw = f"{where}: chain"
    lu = factor(ch.get("length_unit", "m"), f"{cw}.length_unit")
    au = factor(ch.get("angle_unit", "rad"), f"{cw}.angle_unit")
    conv = ch.get("convention", "dh")
    if conv != "dh":
        raise InputError(f"{cw}.convention: expected 'dh', got {conv!r}")
    rows = _get(ch, "dh", cw, list)
    joints = ch.get("joints", [f"joint_{i + 1}" for i in range(len(rows))])
    F, sign, offset = [], [], []
    for i, row in enumerate(rows):
        rw = f"{cw}.dh[{i}]"
        if not isinstance(row, dict):
            raise InputError(f"{rw}: expected a table with a, d, alpha, offset, sign")
        vals = {}
        for key in ("a", "d", "alpha", "offset"):
            v = _get(row, key, rw)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                raise InputError(f"{rw}.{key}: expected a finite number, got {v!r}")
            vals[key] = float(v)
        s = row.get("sign", 1)
        if s not in (1, -1):
            raise InputError(f"{rw}.sign: expected 1 or -1, got {s!r}")
        F.append(_dh(0.0, vals["d"] * lu, vals["a"] * lu, vals["alpha"] * au))
        sign.append(float(s))
        offset.append(vals["offset"] * au)
    n = len(rows)
    T_last_flange = xyz_rpy_to_transform(numbers(ch, "flange_xyz", cw, 3, [0, 0, 0]) * lu,
                                         numbers(ch, "flange_rpy", cw, 3, [0, 0, 0]) * au)
    lim = _get(doc, "limits", where, dict)
    lw = f"{where}: limits"
    lau = factor(lim.get("angle_unit", "rad"), f"{lw}.angle_unit")
    lower = numbers(lim, "lower", lw, n) * lau
    upper = numbers(lim, "upper", lw, n) * lau
    velocity = numbers(lim, "velocity", lw, n) * lau if "velocity" in lim else None
    stiffness, ssrc = None, ""
    if "stiffness" in doc:
        st = _get(doc, "stiffness", where, dict)
        sw = f"{where}: stiffness"
        k = numbers(st, "values", sw, n) * factor(st.get("unit", "N*m/rad"), f"{sw}.unit")
        if np.any(k <= 0):
            raise InputError(f"{sw}.values: expected strictly positive stiffness, got {k.tolist()}")
        stiffness, ssrc = k, str(st.get("source", ""))
    meshes = []
    for i, m in enumerate(doc.get("meshes", [])):
        mw = f"{where}: meshes[{i}]"
        body = _get(m, "body", mw, int)
        if not 0 <= body <= n:
            raise InputError(f"{mw}.body: expected 0…{n}, got {body}")
        mp = Path(path).parent / str(_get(m, "file", mw, str))
        if not mp.is_file():
            raise InputError(f"{mw}.file: mesh {mp} not found")
        X = xyz_rpy_to_transform(numbers(m, "xyz", mw, 3, [0, 0, 0]) * lu, numbers(m, "rpy", mw, 3, [0, 0, 0]) * au)
        # mesh poses are given in DH frame `body`; store them relative to the rotated frame
        L = X if body == 0 else F[body - 1] @ X
        meshes.append(Mesh(str(m.get("link", mp.stem)), body, mp, L))
    opw = None
    if "opw" in doc:
        o = _get(doc, "opw", where, dict)
        ow = f"{where}: opw"
        vals = {k: float(_get(o, k, ow)) * lu for k in ("a1", "a2", "b", "c1", "c2", "c3", "c4")}
        opw = kin.OPWParameters(**vals, offsets=numbers(o, "offsets", ow, 6) * au,
                                sign_corrections=numbers(o, "sign_corrections", ow, 6))
    T_base = xyz_rpy_to_transform(numbers(ch, "base_xyz", cw, 3, [0, 0, 0]) * lu,
                                  numbers(ch, "base_rpy", cw, 3, [0, 0, 0]) * au)
    return _make_robot(name, joints, T_base, F, sign, offset, T_last_flange, lower, upper,
                       velocity, stiffness, ssrc, meshes, opw, where)


# --------------------------------------------------------------------------- URDF robots
def _origin(el) -> np.ndarray:
    o = el.find("origin")
    if o is None:
        return np.eye(4)
    xyz = [float(v) for v in o.get("xyz", "0 0 0").split()]
    rpy = [float(v) for v in o.get("rpy", "0 0 0").split()]
    return xyz_rpy_to_transform(xyz, rpy)


def _z_to(u) -> np.ndarray:
    """A rotation whose z column is the unit vector u."""
    u = np.asarray(u, float) / np.linalg.norm(u)
    a = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(a, u)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(u, x), u])


def load_urdf(path: Path, tip: str | None = None, stiffness=None) -> Robot:
    """Load a serial chain of revolute joints from a URDF file.

    The chain runs from the root link to ``tip`` (default: ``tool0`` if
    present, else the only leaf).  Public joint coordinates are the URDF's.
    URDF has no joint stiffness: pass ``stiffness`` or set it later with
    :meth:`Robot.with_stiffness`.
    """
    where = str(path)
    try:
        root = ET.parse(path).getroot()
    except FileNotFoundError:
        raise InputError(f"{where}: file not found") from None
    except ET.ParseError as exc:
        raise InputError(f"{where}: XML error: {exc}") from None
    joints = {j.find("child").get("link"): j for j in root.findall("joint")}
    links = {lk.get("name"): lk for lk in root.findall("link")}
    parents = {j.find("parent").get("link") for j in joints.values()}
    if tip is None:
        tip = "tool0" if "tool0" in links else None
        leaves = [lk for lk in links if lk not in parents]
        if tip is None:
            if len(leaves) != 1:
                raise InputError(f"{where}: several leaf links {leaves}; name the tip link")
            tip = leaves[0]
    if tip not in links:
        raise InputError(f"{where}: tip link {tip!r} not found")
    path_joints = []
    cur = tip
    while cur in joints:
        path_joints.append(joints[cur])
        cur = joints[cur].find("parent").get("link")
    path_joints.reverse()
    names, lower, upper, vel = [], [], [], []
    T_acc = np.eye(4)            # fixed transform accumulated since the last moving frame
    F, T_base, A_prev = [], None, None
    for j in path_joints:
        jt = j.get("type")
        child = j.find("child").get("link")
        O = _origin(j)
        if jt == "fixed":
            T_acc = T_acc @ O
        elif jt == "revolute":
            lim = j.find("limit")
            if lim is None or lim.get("lower") is None or lim.get("upper") is None:
                raise InputError(f"{where}: joint {j.get('name')!r} has no limits")
            ax = j.find("axis")
            u = [float(v) for v in (ax.get("xyz") if ax is not None else "1 0 0").split()]
            A = _z_to(u)
            G = T_acc @ O @ transform(A)
            if T_base is None:
                T_base = G
            else:
                F.append(transform(A_prev.T) @ G)
            A_prev = A
            T_acc = np.eye(4)
            names.append(j.get("name"))
            lower.append(float(lim.get("lower")))
            upper.append(float(lim.get("upper")))
            vel.append(float(lim.get("velocity", "nan")))
        else:
            raise InputError(f"{where}: joint {j.get('name')!r} has type {jt!r}; only revolute and "
                             f"fixed joints are supported")
        cur = child
    if not names:
        raise InputError(f"{where}: no revolute joints between the root and {tip!r}")
    F.append(transform(A_prev.T) @ T_acc)
    T_last_flange = np.eye(4)
    # link frames relative to body frames: walk again, accumulating fixed offsets
    meshes = []
    rel = {path_joints[0].find("parent").get("link"): (0, inv_transform(T_base))}
    bi = 0
    for j in path_joints:
        child = j.find("child").get("link")
        parent = j.find("parent").get("link")
        b, Lp = rel[parent]
        if j.get("type") == "fixed":
            rel[child] = (b, Lp @ _origin(j))
        else:
            bi += 1
            ax = j.find("axis")
            u = [float(v) for v in (ax.get("xyz") if ax is not None else "1 0 0").split()]
            rel[child] = (bi, transform(_z_to(u).T))
    for lname, (b, L) in rel.items():
        lk = links.get(lname)
        if lk is None:
            continue
        for col in lk.findall("collision"):
            g = col.find("geometry/mesh")
            if g is None:
                continue
            fn = g.get("filename", "")
            mp = (Path(path).parent / fn) if "://" not in fn else None
            if mp is None or not mp.is_file():
                continue
            meshes.append(Mesh(lname, b, mp, L @ _origin(col)))
    vel_a = np.asarray(vel)
    return _make_robot(root.get("name", Path(path).stem), names, T_base, F,
                       np.ones(len(names)), np.zeros(len(names)), T_last_flange, lower, upper,
                       None if np.any(np.isnan(vel_a)) else vel_a,
                       None if stiffness is None else np.asarray(stiffness, float),
                       "user" if stiffness is not None else "", meshes, None, where)


# --------------------------------------------------------------------------- entry point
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
