"""Experiment design: which poses and wrench directions to measure — D-optimal (the best-determined
compliances overall) or V-optimal (the least predicted-deflection variance at given target postures,
e.g. a job's)."""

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
    relative standard error of each compliance (σ_x / x_prior); criterion : "D" or "V";
    target_sd : (T,) [m] predicted standard deviation of ‖δp‖ at each target posture after these
    tests (delta method, the prior as the linearisation point; None without targets).
    """

    index: np.ndarray
    weights: np.ndarray
    logdet: float
    condition_number: float
    se_rel: np.ndarray
    criterion: str = "D"
    target_sd: np.ndarray | None = None

    def to_dict(self) -> dict:
        return {"criterion": self.criterion, "index": self.index, "logdet": self.logdet,
                "condition_number": self.condition_number, "se_rel": self.se_rel, "target_sd_m": self.target_sd}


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


def target_gradients(robot, targets, prior=None) -> np.ndarray:
    """``(T, n)`` gradients of ‖δp‖ at the target (posture, wrench) pairs w.r.t. the scaled compliances
    z = x / x_prior (so Var‖δp‖ = gᵀ M⁻¹ g with the information M of :func:`information`); ``robot``
    gives the Jacobian (its base and tool: where δp is wanted), ``prior`` the linearisation point."""
    from stiffpose.analysis.objectives import deflection_spread
    q, w = _pairs(targets, robot, "targets")
    kp = robot.require_stiffness() if prior is None else np.asarray(prior, float)
    n = robot.n
    _, _, g = deflection_spread(robot.jacobian(q), w, 1.0 / kp, np.zeros((n, n)))
    return g / kp[None, :]


def _pairs(candidates, robot, name):
    if hasattr(candidates, "q") and hasattr(candidates, "wrench"):
        q, wrench = candidates.q, candidates.wrench
    else:
        try:
            q, wrench = candidates
        except (TypeError, ValueError):
            raise InputError(f"{name}: expected (q (K, n), wrench (K, 6)) or an object with .q and .wrench") from None
    q = np.asarray(q, float)
    if q.ndim != 2 or q.shape[1] != robot.n:
        raise InputError(f"{name}: q must have shape (K, {robot.n}), got {q.shape}")
    try:
        wrench = np.broadcast_to(np.asarray(wrench, float), (len(q), 6))
    except ValueError:
        raise InputError(f"{name}: wrench must be (6,) or ({len(q)}, 6)") from None
    return q, wrench


def _v_value(M, G):
    """tr(G M⁻¹ Gᵀ) for ``M (..., n, n)``: inf where M is singular."""
    n = M.shape[-1]
    Mr = M + 1e-12 * np.trace(M, axis1=-2, axis2=-1)[..., None, None] / n * np.eye(n)
    try:
        X = np.linalg.solve(Mr, np.broadcast_to(G.T, M.shape[:-2] + G.T.shape))
    except np.linalg.LinAlgError:
        return np.full(M.shape[:-2], np.inf)
    v = np.einsum("tj,...jt->...", G, X)
    return np.where(np.linalg.matrix_rank(M, hermitian=True) < n, np.where(v > 0, v, np.inf), v)


def design_experiment(robot, candidates, m: int, sigma=(1e-4, 1e-3), rows: int = 6,
                      prior=None, criterion: str = "D", targets=None, target_robot=None) -> DesignResult:
    """Choose ``m`` of ``K`` candidate (pose, wrench) tests: ``criterion="D"`` maximises log det of the
    information; ``"V"`` minimises the summed predicted variance of ‖δp‖ at ``targets`` — the
    postures and wrenches the robot will work at (e.g. a job's holes) — ``Σ_t g_tᵀ M⁻¹ g_t``
    (:func:`target_gradients`).

    The convex relaxation (weights on the simplex; cvxpy ``log_det`` or ``matrix_frac``, Clarabel,
    SCS as the fallback) is rounded by taking the ``m`` largest weights, then improved by greedy
    one-for-one exchanges while the criterion improves.

    Parameters
    ----------
    candidates : ``(q (K, n) [rad], wrench (K, 6) [N, N·m])`` or anything with ``.q`` and
        ``.wrench`` (e.g. :class:`Measurements`) — the candidate tests
    m : number to choose
    sigma : (translation [m], rotation [rad]) measurement standard deviations
    targets : ``(q (T, n) [rad], wrench (T, 6) [N, N·m])`` — required for "V", optional for "D"
        (then ``target_sd`` is reported for comparison)
    target_robot : the robot as it works at the targets (e.g. a cell's, with base and tool; default
        ``robot``): its Jacobian gives δp at the working TCP; the same joint stiffness prior applies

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
    >>> t = (q[:5], np.tile([0, 0, -250.0, 0, 0, 0], (5, 1)))
    >>> v = design_experiment(r, (q, w), 12, criterion="V", targets=t)
    >>> bool(v.target_sd.mean() <= design_experiment(r, (q, w), 12, targets=t).target_sd.mean())
    True
    """
    import cvxpy as cp
    if criterion not in ("D", "V"):
        raise InputError(f"criterion: expected 'D' or 'V', got {criterion!r}")
    if criterion == "V" and targets is None:
        raise InputError("criterion 'V': give targets=(q, wrench), the postures the predictions are for")
    q, wrench = _pairs(candidates, robot, "candidates")
    K = len(q)
    if not 1 <= m <= K:
        raise InputError(f"m: expected 1 ≤ m ≤ {K} candidates, got {m}")
    Mi = information(robot, q, wrench, sigma, rows, prior)
    n = Mi.shape[-1]
    # congruence scaling D M D with D = diag(mean M)^(-1/2): log det shifts by a
    # constant (same optimum) and the conic solver sees a well-conditioned problem
    dg = np.sqrt(np.maximum(np.diagonal(Mi.mean(0)), 1e-300))
    Mi_s = Mi / dg[None, :, None] / dg[None, None, :]
    kp = robot.require_stiffness() if prior is None else np.asarray(prior, float)
    G = None if targets is None else target_gradients(robot if target_robot is None else target_robot, targets, kp)
    Gs = None if G is None else G / dg[None, :]              # the same congruence: gᵀ M⁻¹ g = (g/dg)ᵀ M_s⁻¹ (g/dg)
    Gs_n = None if Gs is None else Gs / max(np.abs(Gs).max(), 1e-300)       # objective scale only
    lam = cp.Variable(K, nonneg=True)
    Mflat = Mi_s.reshape(K, n * n)
    Msum = cp.reshape(Mflat.T @ lam, (n, n), order="C")
    Msym = 0.5 * (Msum + Msum.T)
    goal = cp.Maximize(cp.log_det(Msym)) if criterion == "D" else cp.Minimize(cp.matrix_frac(Gs_n.T, Msym))
    prob = cp.Problem(goal, [cp.sum(lam) == 1])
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

    def score(M):                                            # larger is better
        if criterion == "V":
            return -_v_value(M, Gs_n)
        s, v = np.linalg.slogdet(M + 1e-12 * np.eye(n))
        return np.where(s > 0, v, -np.inf)

    best = float(score(cur))
    for _ in range(3 * m):                                    # greedy exchange passes
        improved = False
        rest = np.setdiff1d(np.arange(K), chosen)
        for pos in range(m):
            base = cur - Mi_s[chosen[pos]]
            cand = base[None] + Mi_s[rest]
            v = score(cand)
            j = int(np.argmax(v))
            if v[j] > best + 1e-9:
                chosen[pos], rest[j] = rest[j], chosen[pos]
                cur, best, improved = cand[j], float(v[j]), True
        if not improved:
            break
    idx = np.array(sorted(chosen))
    M = Mi[idx].sum(0)
    logdet, cond, se = summary(M)
    sd = None
    if G is not None:
        sd = np.sqrt(np.maximum(np.array([_v_value(M, g[None, :]) for g in G]), 0.0))
    return DesignResult(idx, wts, logdet, cond, se, criterion, sd)
