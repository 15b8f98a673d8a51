"""Structure of a chain read off its geometry: does it have a spherical wrist?"""

from __future__ import annotations

import numpy as np

from stiffpose.kinematics.chain import chain_axes


def spherical_wrist(chain) -> bool:
    """True when the last three joint axes meet in one point and J2 ∥ J3 at random postures
    (the structure the per-type measures need).

    >>> import stiffpose as sp
    >>> spherical_wrist(sp.load_robot("fanuc_m10ia").chain)
    True
    """
    if chain.n != 6:
        return False
    q = np.random.default_rng(7).uniform(-np.pi, np.pi, (8, 6))
    z, p = chain_axes(chain, q)
    c45 = closest_on_line(p[:, 4], z[:, 4], p[:, 3], z[:, 3])
    c56 = closest_on_line(p[:, 4], z[:, 4], p[:, 5], z[:, 5])
    meet = np.all(np.isfinite(c45)) and np.abs(c45 - c56).max() < 1e-9
    d4 = np.linalg.norm(np.cross(c45 - p[:, 3], z[:, 3]), axis=-1).max()
    d6 = np.linalg.norm(np.cross(c45 - p[:, 5], z[:, 5]), axis=-1).max()
    parallel = np.linalg.norm(np.cross(z[:, 1], z[:, 2]), axis=-1).max() < 1e-9
    return bool(meet and d4 < 1e-9 and d6 < 1e-9 and parallel)


def closest_on_line(pa, za, pb, zb):
    """Point of line a (point pa, unit direction za) closest to line b, ``(..., 3)`` (NaN if parallel)."""
    w = pa - pb
    c = np.sum(za * zb, axis=-1)
    den = 1.0 - c * c
    with np.errstate(invalid="ignore", divide="ignore"):
        t = (c * np.sum(zb * w, axis=-1) - np.sum(za * w, axis=-1)) / den
    t = np.where(den > 1e-12, t, np.nan)
    return pa + t[..., None] * za
