"""URDF robots: a serial chain of revolute joints."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from stiffpose.errors import InputError
from stiffpose.frames import inv_transform, transform, xyz_rpy_to_transform
from stiffpose.robot.model import Mesh, Robot, make_robot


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
    return make_robot(root.get("name", Path(path).stem), names, T_base, F,
                       np.ones(len(names)), np.zeros(len(names)), T_last_flange, lower, upper,
                       None if np.any(np.isnan(vel_a)) else vel_a,
                       None if stiffness is None else np.asarray(stiffness, float),
                       "user" if stiffness is not None else "", meshes, None, where)

