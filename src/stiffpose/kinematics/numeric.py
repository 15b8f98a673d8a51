"""Numerical IK: damped least squares / Levenberg–Marquardt from many seeds, FK residuals."""

from __future__ import annotations

import numpy as np

from stiffpose.checks import check_transform
from stiffpose.frames import pose_error
from stiffpose.kinematics.chain import Chain, chain_fk, chain_fk_jacobian
from stiffpose.kinematics.opw import duplicates
from stiffpose.kinematics.solutions import TWO_PI, IKSolutions, wind_rows

#: FK residual every returned IK solution satisfies [m] and [rad]
IK_TOL = 1e-9


def dls_solve(chain: Chain, T_target: np.ndarray, q0: np.ndarray, iters: int = 60,
              damping: float = 1e-6, tol: float = 1e-12, adaptive: bool = False):
    """Damped least-squares Newton iterations, batched.

    ``T_target (B, 4, 4)``, ``q0 (B, n)`` → ``(q (B, n), err (B, 2))`` with
    err = [position m, rotation rad] of the final iterate.  With ``adaptive``
    the damping is Levenberg–Marquardt's, per pose: a step that lowers the
    error is taken and the damping divided by 3, one that does not is refused
    and the damping multiplied by 4 — so the iteration neither stalls next to
    a singularity (fixed small damping) nor crawls far from one (fixed large
    damping); a final undamped Newton step (least-squares, pseudo-inverse)
    brings a converged pose to round-off.
    """
    q = q0.copy()
    B = len(q)
    lam = np.full(B, damping)
    active = np.ones(B, dtype=bool)
    T, J = chain_fk_jacobian(chain, q)
    e = pose_error(T_target, T)
    cost = np.einsum("bi,bi->b", e, e)
    I6 = np.eye(6)
    for _ in range(iters):
        done = (np.abs(e[:, :3]).max(axis=1) < tol) & (np.abs(e[:, 3:]).max(axis=1) < tol)
        active &= ~done
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        Ja, ea = J[idx], e[idx]
        JJt = Ja @ np.swapaxes(Ja, -1, -2)
        step = np.swapaxes(Ja, -1, -2) @ np.linalg.solve(JJt + lam[idx, None, None] * I6, ea[..., None])
        qn = q[idx] + step[..., 0]
        Tn, Jn = chain_fk_jacobian(chain, qn)
        en = pose_error(T_target[idx], Tn)
        cn = np.einsum("bi,bi->b", en, en)
        take = cn < cost[idx] if adaptive else np.ones(idx.size, dtype=bool)
        ti = idx[take]
        q[ti], J[ti], e[ti], cost[ti] = qn[take], Jn[take], en[take], cn[take]
        if adaptive:
            lam[ti] = np.maximum(lam[ti] / 3.0, 1e-15)
            ri = idx[~take]
            lam[ri] = lam[ri] * 4.0
            active[ri[lam[ri] > 1e8]] = False          # no progress possible: give up on this seed
    if adaptive:
        # undamped Newton steps where they help (converged or nearly so)
        for _ in range(3):
            near = np.flatnonzero((cost < 1e-8) & (cost > 0))
            if not near.size:
                break
            dq = (np.linalg.pinv(J[near], rcond=1e-12) @ e[near][..., None])[..., 0]
            qn = q[near] + dq
            Tn, Jn = chain_fk_jacobian(chain, qn)
            en = pose_error(T_target[near], Tn)
            cn = np.einsum("bi,bi->b", en, en)
            better = cn < cost[near]
            nb = near[better]
            q[nb], e[nb], J[nb], cost[nb] = qn[better], en[better], Jn[better], cn[better]
    err = np.stack([np.linalg.norm(e[:, :3], axis=1), np.linalg.norm(e[:, 3:], axis=1)], axis=1)
    return q, err


def residuals(chain: Chain, T_target: np.ndarray, q: np.ndarray) -> np.ndarray:
    """FK residual of solutions ``q (..., n)`` against ``T_target (..., 4, 4)``: ``(..., 2)``."""
    e = pose_error(T_target, chain_fk(chain, q))
    return np.stack([np.linalg.norm(e[..., :3], axis=-1), np.linalg.norm(e[..., 3:], axis=-1)], axis=-1)


def check_targets(T) -> tuple[np.ndarray, tuple]:
    T = check_transform(T, "T")
    return T.reshape(-1, 4, 4), T.shape[:-2]


def pack(chain, T2, compact, batch, complete, solver, verify):
    """Turn compact ``(rows (R, n), branch (R,), per_target (B,))`` into :class:`IKSolutions`; with
    ``verify`` drop the rows whose FK misses their target by more than :data:`IK_TOL`."""
    rows, branch, per = compact
    if verify and len(rows):
        target = np.repeat(np.arange(per.size), per)
        keep = residuals(chain, T2[target], rows).max(axis=1) <= IK_TOL
        if not keep.all():
            rows, branch = rows[keep], branch[keep]
            per = np.bincount(target[keep], minlength=per.size)
    return IKSolutions(rows, branch, per.reshape(batch), complete, solver, single=batch == ())


def _converge(chain, T2, Q0, seeds):
    """LM from ``Q0 (B·seeds, n)``: solutions folded to (−π, π] ``(B, seeds, n)`` and their mask."""
    B = T2.shape[0]
    Tt = np.repeat(T2, seeds, axis=0)
    q, err = dls_solve(chain, Tt, Q0, iters=800, damping=1e-3, adaptive=True)
    q = np.pi - np.mod(np.pi - q.reshape(B, seeds, -1), TWO_PI)
    return q, (err.max(axis=1) <= IK_TOL).reshape(B, seeds)


def numeric_ik(chain: Chain, lower, upper, T, seeds: int = 64, rng=None, verify: bool = True):
    """Levenberg–Marquardt IK from many seeds; not guaranteed to find every solution.

    Round 1 starts from ``seeds`` Halton points of the joint box; round 2 from
    images of every solution found (each joint turned by π, each joint
    mirrored, q_j → −q_j, and the wrist flip (q4 + π, −q5, q6 + π)): the
    branches of a 6R arm are near such images of each other, and their basins next to a singularity are too small for random
    seeds alone.  Solutions are compared modulo 2π with a tolerance, then every
    in-limit winding is returned.
    """
    T2, batch = check_targets(T)
    B, n = T2.shape[0], chain.n
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    from scipy.stats import qmc
    u = qmc.Halton(d=n, seed=0 if rng is None else rng).random(seeds)
    q0 = lo + u * (hi - lo)
    q, ok = _converge(chain, T2, np.broadcast_to(q0, (B, seeds, n)).reshape(-1, n), seeds)
    ok &= ~duplicates(q, ok, tol=1e-7)
    # round 2: images of what was found
    K = int(ok.sum(axis=1).max(initial=0))
    if K:
        order = np.argsort(~ok, axis=1, kind="stable")[:, :K]
        base = np.take_along_axis(q, order[..., None], axis=1)          # (B, K, n)
        bok = np.take_along_axis(ok, order, axis=1)
        var = []
        for j in range(n):
            a = base.copy()
            a[..., j] += np.pi
            var.append(a)
            b = base.copy()
            b[..., j] = -b[..., j]
            var.append(b)
        if n >= 3:                                   # the wrist flip of the last three joints
            c = base.copy()
            c[..., -3] += np.pi
            c[..., -2] = -c[..., -2]
            c[..., -1] += np.pi
            var.append(c)
        nv = len(var)
        V = np.stack(var, axis=2).reshape(B, K * nv, n)                 # (B, K·nv, n)
        q2, ok2 = _converge(chain, T2, V.reshape(-1, n), K * nv)
        ok2 &= np.repeat(bok, nv, axis=1)
        q = np.concatenate([q, q2], axis=1)
        ok = np.concatenate([ok, ok2], axis=1)
        ok &= ~duplicates(q, ok, tol=1e-7)
    sol, src, per = wind_rows(q, ok, lower, upper)
    return pack(chain, T2, (sol, np.full(src.size, -1), per), batch, False, "numeric-lm", verify)

