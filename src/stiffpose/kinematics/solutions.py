"""IK results: the branch names, the padded solution set, every in-limit 2π winding."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TWO_PI = 2.0 * np.pi

#: names of the 8 OPW branches: index = 4·shoulder + 2·elbow + wrist
BRANCH_NAMES = tuple(f"{s}/{e}/{w}" for s in ("front", "back") for e in ("up", "down")
                     for w in ("noflip", "flip"))


@dataclass(frozen=True, eq=False)
class IKSolutions:
    """All inverse-kinematics solutions inside the joint limits.

    For one target pose ``(4, 4)``: ``q`` is ``(m, n)`` [rad], ``branch`` ``(m,)``
    and ``valid`` all True.  For a batch ``(..., 4, 4)``: ``q`` is padded to
    ``(..., M, n)`` with NaN, ``branch`` ``(..., M)`` with −1 and ``valid``
    ``(..., M)`` says which slots hold a solution.

    ``branch`` is the OPW arm/wrist branch, ``4·shoulder + 2·elbow + wrist``
    (see :data:`BRANCH_NAMES`); −1 for the numerical solver, which has no
    branch labels.  ``complete`` is True when the solver is guaranteed to have
    found every solution (analytic OPW), False for the numerical fallback.
    """

    q: np.ndarray
    branch: np.ndarray
    valid: np.ndarray
    complete: bool
    solver: str

    def __len__(self) -> int:
        return int(self.q.shape[0]) if self.q.ndim == 2 else int(self.valid.sum())

    @property
    def count(self) -> np.ndarray:
        """Number of solutions per target, ``(...)``."""
        return self.valid.sum(axis=-1)

    def branch_names(self) -> list[str]:
        """Branch names of a single-pose result."""
        return [BRANCH_NAMES[b] if b >= 0 else "numeric" for b in np.ravel(self.branch)]



def wind_rows(q: np.ndarray, ok: np.ndarray, lower, upper, tol: float = 1e-12):
    """Every in-limit 2π winding of candidate solutions, as compact rows.

    Parameters
    ----------
    q : (B, S, n) float [rad]
        Candidate solutions (any winding).
    ok : (B, S) bool
        Which candidates exist.
    lower, upper : (n,) float [rad]
        Joint limits; a value within ``tol`` outside a limit is clipped onto it.

    Returns
    -------
    sol : (R, n) float
        One row per solution, ordered by target then candidate.
    src : (R,) int
        Flat candidate index ``b·S + s`` each row came from.
    per_target : (B,) int
        Number of rows per target.
    """
    B, S, n = q.shape
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    qT = np.moveaxis(q, -1, 0).reshape(n, B * S)                 # joint-major, contiguous rows
    with np.errstate(invalid="ignore"):
        qmin = qT + TWO_PI * np.ceil((lo[:, None] - tol - qT) / TWO_PI)
        cnt = np.floor((hi[:, None] + tol - qmin) / TWO_PI) + 1.0
    cnt = np.where(np.isfinite(cnt) & ok.reshape(-1), np.maximum(cnt, 0.0), 0.0).astype(np.int64)
    total = cnt.prod(axis=0)                                      # (B·S,)
    per_target = total.reshape(B, S).sum(axis=1)
    src = np.repeat(np.arange(B * S), total)
    rem = np.arange(src.size) - (np.cumsum(total) - total)[src]  # index within the winding product
    sol = np.empty((n, src.size))
    for j in range(n):
        qj = sol[j]
        np.take(qmin[j], src, out=qj)
        top = int(cnt[j].max(initial=1))
        if top > 1:
            cj = cnt[j][src]
            if top == 2:                   # the usual case: bit arithmetic
                m = cj - 1
                wind = rem & m
                rem = rem >> m
            else:
                wind, rem = rem % cj, rem // cj
            qj += TWO_PI * wind
        np.maximum(qj, lo[j], out=qj)
        np.minimum(qj, hi[j], out=qj)
    return sol.T, src, per_target


def pack_rows(parts, n: int):
    """Scatter compact blocks ``(sol, branch, per_target)`` into padded arrays.

    Returns ``q (B, M, n)`` NaN-padded, ``branch (B, M)`` −1-padded and
    ``valid (B, M)``, with ``M`` the largest count over all targets.
    """
    per = np.concatenate([p[2] for p in parts]) if parts else np.zeros(0, np.int64)
    B = per.size
    M = int(per.max(initial=0))
    q = np.full((B, M, n), np.nan)
    br = np.full((B, M), -1, dtype=np.int64)
    valid = np.zeros((B, M), dtype=bool)
    a = 0
    for sol, brr, pt in parts:
        b = pt.size
        target = np.repeat(np.arange(b), pt)
        slot = np.arange(target.size) - (np.cumsum(pt) - pt)[target]
        qv, bv, vv = q[a:a + b], br[a:a + b], valid[a:a + b]
        qv[target, slot] = sol
        bv[target, slot] = brr
        vv[target, slot] = True
        a += b
    return q, br, valid

