"""D-optimal experiment design: which poses and wrench directions to measure."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stiffpose.errors import InputError, SolverError
from stiffpose.identification.model import observation_matrix


@dataclass(frozen=True, eq=False)
class DesignResult:
    """Chosen experiment.

    index : (m,) chosen candidate indices; weights : (K,) the relaxed optimum
    on the simplex; logdet : log det of the chosen information matrix;
    condition_number : of the chosen scaled B̃; se_rel : (n,) predicted
    relative standard error of each compliance (σ_x / x_prior).
    """

    index: np.ndarray
    weights: np.ndarray
    logdet: float
    condition_number: float
    se_rel: np.ndarray

    def to_dict(self) -> dict:
        return {"index": self.index, "logdet": self.logdet, "condition_number": self.condition_number,
                "se_rel": self.se_rel}


def information(robot, q, wrench, sigma=(1e-4, 1e-3), rows: int = 6, prior=None) -> np.ndarray:
    """Per-candidate Fisher information ``Ãᵢᵀ Ãᵢ`` of the scaled problem, ``(K, n, n)``."""
    kp = robot.require_stiffness() if prior is None else np.asarray(prior, float)
    A = observation_matrix(robot, q, wrench, rows=rows)
    s = np.array([sigma[0]] * 3 + [sigma[1]] * 3)[:rows]
    At = A / s[:, None] / kp[None, :]
    return np.swapaxes(At, -1, -2) @ At


def summary(M_sum):
    """(log det, condition number of B̃, relative standard errors) of an information matrix."""
    s, V = np.linalg.eigh(M_sum)
    null = s <= 1e-12 * s.max()
    cond = float(np.sqrt(s.max() / s.min())) if not null.any() else float("inf")
    inv = np.where(null, np.inf, 1.0 / np.where(null, 1.0, s))
    V2 = V ** 2
    with np.errstate(invalid="ignore"):
        se = np.sqrt(np.where(V2 > 1e-20, V2 * inv, 0.0).sum(axis=1))
    sign, ld = np.linalg.slogdet(M_sum)
    return (float(ld) if sign > 0 else -np.inf), cond, se


def design_experiment(robot, candidates, m: int, sigma=(1e-4, 1e-3), rows: int = 6,
                      prior=None) -> DesignResult:
    """Choose ``m`` of ``K`` candidate (pose, wrench) tests maximising log det of the information.

    The convex relaxation (weights on the simplex, cvxpy ``log_det``, Clarabel)
    is rounded by taking the ``m`` largest weights, then improved by greedy
    one-for-one exchanges while log det grows.

    Parameters
    ----------
    candidates : ``(q (K, n) [rad], wrench (K, 6) [N, N·m])`` or anything with ``.q`` and
        ``.wrench`` (e.g. :class:`Measurements`) — the candidate tests
    m : number to choose
    sigma : (translation [m], rotation [rad]) measurement standard deviations

    Examples
    --------
    >>> import stiffpose as sp
    >>> r = sp.load_robot("fanuc_m10ia")
    >>> g = np.random.default_rng(0)
    >>> q = g.uniform(r.lower, r.upper, (60, 6))
    >>> w = np.hstack([g.normal(0, 300, (60, 3)), g.normal(0, 20, (60, 3))])
    >>> d = design_experiment(r, (q, w), 12)
    >>> len(d.index), bool(np.isfinite(d.logdet))
    (12, True)
    """
    import cvxpy as cp
    if hasattr(candidates, "q") and hasattr(candidates, "wrench"):
        q, wrench = candidates.q, candidates.wrench
    else:
        try:
            q, wrench = candidates
        except (TypeError, ValueError):
            raise InputError("candidates: expected (q (K, n), wrench (K, 6)) or an object with .q and .wrench") from None
    q = np.asarray(q, float)
    if q.ndim != 2 or q.shape[1] != robot.n:
        raise InputError(f"candidates: q must have shape (K, {robot.n}), got {q.shape}")
    wrench = np.broadcast_to(np.asarray(wrench, float), (len(q), 6))
    K = len(q)
    if not 1 <= m <= K:
        raise InputError(f"m: expected 1 ≤ m ≤ {K} candidates, got {m}")
    Mi = information(robot, q, wrench, sigma, rows, prior)
    n = Mi.shape[-1]
    # congruence scaling D M D with D = diag(mean M)^(-1/2): log det shifts by a
    # constant (same optimum) and the conic solver sees a well-conditioned problem
    dg = np.sqrt(np.maximum(np.diagonal(Mi.mean(0)), 1e-300))
    Mi_s = Mi / dg[None, :, None] / dg[None, None, :]
    lam = cp.Variable(K, nonneg=True)
    Mflat = Mi_s.reshape(K, n * n)
    Msum = cp.reshape(Mflat.T @ lam, (n, n), order="C")
    prob = cp.Problem(cp.Maximize(cp.log_det(0.5 * (Msum + Msum.T))), [cp.sum(lam) == 1])
    errors = []
    for solver in (cp.CLARABEL, cp.SCS):
        try:
            prob.solve(solver=solver)
        except cp.error.SolverError as exc:
            errors.append(f"{solver}: {exc}")
            continue
        if lam.value is not None:
            break
        errors.append(f"{solver}: status {prob.status}")
    if lam.value is None:
        raise SolverError("design_experiment: the relaxation failed: " + "; ".join(errors))
    wts = np.maximum(lam.value, 0.0)
    chosen = list(np.argsort(-wts)[:m])
    cur = Mi_s[chosen].sum(0)

    def ld(M):
        s, v = np.linalg.slogdet(M + 1e-12 * np.eye(n))
        return v if s > 0 else -np.inf

    best = ld(cur)
    for _ in range(3 * m):                                    # greedy exchange passes
        improved = False
        rest = np.setdiff1d(np.arange(K), chosen)
        for pos in range(m):
            base = cur - Mi_s[chosen[pos]]
            cand = base[None] + Mi_s[rest]
            s, v = np.linalg.slogdet(cand + 1e-12 * np.eye(n))
            v = np.where(s > 0, v, -np.inf)
            j = int(np.argmax(v))
            if v[j] > best + 1e-9:
                chosen[pos], rest[j] = rest[j], chosen[pos]
                cur, best, improved = cand[j], float(v[j]), True
        if not improved:
            break
    idx = np.array(sorted(chosen))
    logdet, cond, se = summary(Mi[idx].sum(0))
    return DesignResult(idx, wts, logdet, cond, se)
