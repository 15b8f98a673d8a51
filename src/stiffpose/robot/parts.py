"""Parts a robot model is made of besides its chain: collision meshes and compliant links (with the
Euler–Bernoulli cantilever of a square hollow section, the dissertation's link model)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from stiffpose.checks import check_covariance, check_transform
from stiffpose.errors import InputError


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
    scale: tuple = (1.0, 1.0, 1.0)


@dataclass(frozen=True, eq=False)
class LinkCompliance:
    """A compliant link: ``body`` (1 … n, the body joint ``body`` moves), ``T_body_frame (4, 4)`` [m]
    the frame ``F_l`` on it, ``C (6, 6)`` the compliance in ``F_l``'s axes, rows/columns
    (translation; rotation) [m/N, m/(N·m); rad/N, rad/(N·m)], symmetric positive semidefinite."""

    body: int
    T_body_frame: np.ndarray
    C: np.ndarray
    name: str = ""

    def __post_init__(self):
        tag = f"link {self.name or self.body}"
        if isinstance(self.body, bool) or not isinstance(self.body, (int, np.integer)) or self.body < 1:
            raise InputError(f"{tag}: body: expected a moving body 1 … n, got {self.body!r}")
        T = np.array(check_transform(self.T_body_frame, f"{tag}: T_body_frame"), float)
        C = check_covariance(self.C, f"{tag}: C", 6)
        for a in (T, C):
            a.flags.writeable = False
        object.__setattr__(self, "T_body_frame", T)
        object.__setattr__(self, "C", C)


def hollow_square(outer: float, wall: float) -> tuple[float, float, float]:
    """Area [m²], second moment of area about either axis [m⁴] and torsion constant [m⁴] (Bredt)
    of a square hollow section, ``outer`` side and ``wall`` thickness [m].

    >>> [float(f"{v:.4g}") for v in hollow_square(0.1, 0.005)]
    [0.0019, 2.866e-06, 4.287e-06]
    """
    if not (0 < wall < outer / 2):
        raise InputError(f"hollow_square: expected 0 < wall < outer / 2, got outer {outer}, wall {wall}")
    inner = outer - 2 * wall
    A = outer ** 2 - inner ** 2
    I = (outer ** 4 - inner ** 4) / 12.0                                           # noqa: E741
    return A, I, (outer - wall) ** 3 * wall


def beam_compliance(length: float, E: float, G: float, A: float, I: float, J: float) -> np.ndarray:
    """6 × 6 tip compliance of a cantilever along its local x (clamped at x = 0, tip at x = L),
    rows (translation; rotation) in the tip frame; the same I about y and z.

    >>> C = beam_compliance(1.0, 2e11, 8e10, 1e-3, 1e-6, 2e-6)
    >>> float(C[1, 1]), float(C[1, 5]), float(C[2, 4])           # L³/3EI, L²/2EI, −L²/2EI
    (1.6666666666666667e-06, 2.5e-06, -2.5e-06)
    """
    if min(length, E, G, A, I, J) <= 0:
        raise InputError("beam_compliance: length, E, G, A, I and J must be positive")
    L = length
    C = np.zeros((6, 6))
    C[0, 0] = L / (E * A)
    C[1, 1] = C[2, 2] = L ** 3 / (3 * E * I)
    C[3, 3] = L / (G * J)
    C[4, 4] = C[5, 5] = L / (E * I)
    C[1, 5] = C[5, 1] = L ** 2 / (2 * E * I)          # a force along y bends about +z
    C[2, 4] = C[4, 2] = -L ** 2 / (2 * E * I)         # a force along z bends about −y
    return C


def beam_link(robot, body: int, outer: float, wall: float, E: float, G: float, name: str = "") -> LinkCompliance:
    """The beam of ``body`` from joint ``body``'s axis to the next joint's (the flange for the last body),
    a square hollow section (``outer``, ``wall`` [m]; ``E``, ``G`` [Pa]): its :class:`LinkCompliance` at
    the distal end, x along the beam.

    >>> import stiffpose as sp
    >>> lk = beam_link(sp.load_robot("fanuc_m10ia"), 2, 0.16, 0.008, 7.0e10, 2.6e10)
    >>> round(float(np.linalg.norm(lk.T_body_frame[:3, 3])), 3)            # the 0.6 m upper arm
    0.6
    """
    n = robot.n
    if not 1 <= body <= n:
        raise InputError(f"beam_link: body: expected 1 … {n}, got {body}")
    ch = robot.chain
    end = ch.F[body - 1] if body < n else ch.F[-1] @ robot.arm.T_tip
    p = end[:3, 3]                      # the next joint's axis point in this body's frame (its origin: this joint's)
    L = float(np.linalg.norm(p))
    if L < 1e-9:
        raise InputError(f"beam_link: body {body} has no length between its joints (a wrist housing: give C directly)")
    x = p / L
    ref = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    y = np.cross(ref, x)
    y /= np.linalg.norm(y)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, np.cross(x, y)])
    T[:3, 3] = p
    return LinkCompliance(body, T, beam_compliance(L, E, G, *hollow_square(outer, wall)),
                          name or robot.joint_names[body - 1].replace("joint", "link"))
