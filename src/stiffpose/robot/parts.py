"""Parts a robot model is made of besides its chain: collision meshes and compliant links."""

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
