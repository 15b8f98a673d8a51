"""Batched forward kinematics, geometric Jacobian and inverse kinematics.

A serial chain of revolute joints is held in one canonical form (see
``docs/conventions.md``)::

    T_world_tcp = T_base · Rz(θ1) · F1 · Rz(θ2) · F2 · … · Rz(θn) · Fn · T_tip
    θi = sign_i · q_i + offset_i

with constant 4×4 transforms ``F_i``.  A standard DH row (``Rz(θ) Tz(d) Tx(a)
Rx(α)``) is ``F = Tz(d) Tx(a) Rx(α)``; a URDF joint with origin ``O`` and axis
``u`` is folded in with a constant rotation that maps z onto ``u``.  Every
function is vectorised over leading axes of ``q``; internally the batch axis is
last so that each step is a handful of contiguous elementwise operations.

Inverse kinematics: the closed-form ortho-parallel (OPW) solution of
Brandstötter, Angerer & Hofbaur (2014) for robots that have it, with every
in-limit 2π winding; damped least squares from many seeds otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .checks import check_array, check_transform
from .errors import InputError
from .frames import inv_transform, pose_error, rot_y, rot_z

TWO_PI = 2.0 * np.pi
#: FK residual every returned IK solution satisfies [m] and [rad]
IK_TOL = 1e-9
#: poses per block in batched kinematics (keeps temporaries in cache)
CHUNK = 2048


# --------------------------------------------------------------------------- chain
@dataclass(frozen=True, eq=False)
class Chain:
    """A serial chain of revolute joints in canonical form (pure data).

    Attributes
    ----------
    T_base : (4, 4) float
        World ← frame in which joint 1 rotates about its z-axis [m].
    F : (n, 4, 4) float
        Constant transform after each joint's rotation [m].
    sign, offset : (n,) float
        ``θ = sign · q + offset`` maps public joint coordinates to the chain's.
    T_tip : (4, 4) float
        Last frame ← TCP (flange and tool included) [m].
    """

    T_base: np.ndarray
    F: np.ndarray
    sign: np.ndarray
    offset: np.ndarray
    T_tip: np.ndarray = field(default_factory=lambda: np.eye(4))

    @property
    def n(self) -> int:
        return len(self.sign)

    def replace(self, **kw) -> "Chain":
        d = dict(T_base=self.T_base, F=self.F, sign=self.sign, offset=self.offset, T_tip=self.T_tip)
        d.update(kw)
        return Chain(**d)


def _lincomb(cols, coefs):
    """Σ cols[k] · coefs[k], skipping exact zeros and multiplications by ±1."""
    out = None
    for c, a in zip(cols, coefs):
        if a == 0.0:
            continue
        term = c if a == 1.0 else (-c if a == -1.0 else c * a)
        out = term.copy() if out is None and term is c else (term if out is None else out + term)
    if out is None:
        out = np.zeros_like(cols[0])
    return out


def _apply(frame, T):
    """frame · T for a constant T; frame = (X, Y, Z, p) columns, each (3, B)."""
    X, Y, Z, p = frame
    R, t = T[:3, :3], T[:3, 3]
    cols = (X, Y, Z)
    return (_lincomb(cols, R[:, 0]), _lincomb(cols, R[:, 1]), _lincomb(cols, R[:, 2]),
            p + _lincomb(cols, t) if np.any(t != 0.0) else p)


def _theta(chain: Chain, q: np.ndarray) -> np.ndarray:
    """(B, n) public q → (n, B) chain angles."""
    return (q * chain.sign + chain.offset).T


def _walk(chain: Chain, q2: np.ndarray, joints: bool = False):
    """Walk the chain for q2 (B, n). Returns the tip frame and, if asked, each
    joint's (axis z_i, origin p_i) in world, both (n, 3, B)."""
    B = q2.shape[0]
    th = _theta(chain, q2)
    c, s = np.cos(th), np.sin(th)
    T0 = chain.T_base
    frame = tuple(np.repeat(T0[:3, k, None], B, axis=1) for k in range(4))
    zs, ps = [], []
    last = chain.n - 1
    for i in range(chain.n):
        X, Y, Z, p = frame
        if joints:
            zs.append(Z)
            ps.append(p)
        X, Y = c[i] * X + s[i] * Y, c[i] * Y - s[i] * X
        T = chain.F[i] @ chain.T_tip if i == last else chain.F[i]
        frame = _apply((X, Y, Z, p), T)
    return frame, (zs, ps)


def _frame_to_T(frame, batch_shape):
    X, Y, Z, p = frame
    B = X.shape[1]
    T = np.empty((B, 4, 4))
    T[:, :3, 0] = X.T
    T[:, :3, 1] = Y.T
    T[:, :3, 2] = Z.T
    T[:, :3, 3] = p.T
    T[:, 3, :3] = 0.0
    T[:, 3, 3] = 1.0
    return T.reshape(batch_shape + (4, 4))


def _as_q(q, n: int, name: str = "q") -> np.ndarray:
    return check_array(q, name, (n,))


def _blocks(q2: np.ndarray):
    for a in range(0, len(q2), CHUNK):
        yield a, q2[a:a + CHUNK]


def chain_fk(chain: Chain, q) -> np.ndarray:
    """TCP pose ``(..., n) [rad] -> (..., 4, 4) [m]`` in world."""
    q = _as_q(q, chain.n)
    batch = q.shape[:-1]
    q2 = q.reshape(-1, chain.n)
    out = np.empty((len(q2), 4, 4))
    for a, qb in _blocks(q2):
        frame, _ = _walk(chain, qb)
        out[a:a + len(qb)] = _frame_to_T(frame, (len(qb),))
    return out.reshape(batch + (4, 4))


def _jac_block(chain: Chain, qb: np.ndarray):
    frame, (zs, ps) = _walk(chain, qb, joints=True)
    p_tcp = frame[3]
    J = np.empty((qb.shape[0], 6, chain.n))
    for i, (z, p) in enumerate(zip(zs, ps)):
        r = p_tcp - p
        sg = chain.sign[i]
        J[:, 0, i] = (z[1] * r[2] - z[2] * r[1]) * sg
        J[:, 1, i] = (z[2] * r[0] - z[0] * r[2]) * sg
        J[:, 2, i] = (z[0] * r[1] - z[1] * r[0]) * sg
        J[:, 3:, i] = (z * sg).T
    return frame, J


def chain_jacobian(chain: Chain, q) -> np.ndarray:
    """Geometric Jacobian ``(..., n) -> (..., 6, n)``: rows ``[v; ω]`` of the TCP, world axes.

    Column i is ``sign_i · [z_i × (p_tcp − p_i); z_i]``.
    """
    q = _as_q(q, chain.n)
    batch = q.shape[:-1]
    q2 = q.reshape(-1, chain.n)
    out = np.empty((len(q2), 6, chain.n))
    for a, qb in _blocks(q2):
        out[a:a + len(qb)] = _jac_block(chain, qb)[1]
    return out.reshape(batch + (6, chain.n))


def chain_fk_jacobian(chain: Chain, q):
    """Both the TCP pose and the Jacobian in one walk: ``((..., 4, 4), (..., 6, n))``."""
    q = _as_q(q, chain.n)
    batch = q.shape[:-1]
    q2 = q.reshape(-1, chain.n)
    T = np.empty((len(q2), 4, 4))
    J = np.empty((len(q2), 6, chain.n))
    for a, qb in _blocks(q2):
        frame, J[a:a + len(qb)] = _jac_block(chain, qb)
        T[a:a + len(qb)] = _frame_to_T(frame, (len(qb),))
    return T.reshape(batch + (4, 4)), J.reshape(batch + (6, chain.n))


def chain_axes(chain: Chain, q):
    """Joint axes and origins in world: ``z (..., n, 3)``, ``p (..., n, 3)`` [m].

    ``z_i`` is joint i's axis direction for *increasing public* q_i (sign
    applied); ``p_i`` a point on it.
    """
    q = _as_q(q, chain.n)
    batch = q.shape[:-1]
    q2 = q.reshape(-1, chain.n)
    z = np.empty((len(q2), chain.n, 3))
    p = np.empty((len(q2), chain.n, 3))
    for a, qb in _blocks(q2):
        _, (zs, ps) = _walk(chain, qb, joints=True)
        z[a:a + len(qb)] = np.transpose(np.stack(zs), (2, 0, 1)) * chain.sign[:, None]
        p[a:a + len(qb)] = np.transpose(np.stack(ps), (2, 0, 1))
    return z.reshape(batch + (chain.n, 3)), p.reshape(batch + (chain.n, 3))


def chain_frames(chain: Chain, q) -> np.ndarray:
    """Frames just after each joint's rotation, ``(..., n) -> (..., n, 4, 4)``.

    Frame i is rigidly attached to the body that joint i moves; bodies' own
    frames (URDF links, meshes) are constant transforms from these.
    """
    q = _as_q(q, chain.n)
    batch = q.shape[:-1]
    q2 = q.reshape(-1, chain.n)
    B = q2.shape[0]
    th = _theta(chain, q2)
    c, s = np.cos(th), np.sin(th)
    frame = tuple(np.repeat(chain.T_base[:3, k, None], B, axis=1) for k in range(4))
    out = np.empty((B, chain.n, 4, 4))
    for i in range(chain.n):
        X, Y, Z, p = frame
        X, Y = c[i] * X + s[i] * Y, c[i] * Y - s[i] * X
        out[:, i] = _frame_to_T((X, Y, Z, p), (B,))
        frame = _apply((X, Y, Z, p), chain.F[i])
    return out.reshape(batch + (chain.n, 4, 4))


# --------------------------------------------------------------------------- IK result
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


# --------------------------------------------------------------------------- OPW
@dataclass(frozen=True, eq=False)
class OPWParameters:
    """Ortho-parallel basis + spherical wrist geometry (Brandstötter et al. 2014) [m].

    ``offsets`` / ``sign_corrections`` relate the OPW joint angles to the
    public ones exactly as in the ``opw_kinematics`` YAML files of
    ROS-Industrial: ``q = sign · (θ_opw + offset)``, i.e.
    ``θ_opw = sign · q − offset``.
    """

    a1: float
    a2: float
    b: float
    c1: float
    c2: float
    c3: float
    c4: float
    offsets: np.ndarray
    sign_corrections: np.ndarray


def opw_fk(p: OPWParameters, theta) -> np.ndarray:
    """Canonical OPW forward kinematics ``θ (..., 6) -> (..., 4, 4)`` (OPW base → flange)."""
    th = np.asarray(theta, dtype=float)
    t1, t2, t3 = th[..., 0], th[..., 1], th[..., 2]
    t23 = t2 + t3
    x = p.a1 + p.c2 * np.sin(t2) + p.c3 * np.sin(t23) + p.a2 * np.cos(t23)
    z = p.c1 + p.c2 * np.cos(t2) + p.c3 * np.cos(t23) - p.a2 * np.sin(t23)
    c1, s1 = np.cos(t1), np.sin(t1)
    C = np.stack([c1 * x - s1 * p.b, s1 * x + c1 * p.b, z], axis=-1)
    R = rot_z(t1) @ rot_y(t23) @ rot_z(th[..., 3]) @ rot_y(th[..., 4]) @ rot_z(th[..., 5])
    T = np.zeros(th.shape[:-1] + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = C + p.c4 * R[..., :, 2]
    T[..., 3, 3] = 1.0
    return T


def _safe_acos(x, tol=1e-10):
    """acos that clips round-off just outside [−1, 1] and returns NaN beyond ``tol``."""
    out = np.arccos(np.clip(x, -1.0, 1.0))
    return np.where(np.abs(x) <= 1.0 + tol, out, np.nan)


#: |cos| of an arm-triangle angle above which the closed form is re-polished
_NEAR_FOLD = 1.0 - 1e-8


def opw_ik_raw(p: OPWParameters, T):
    """The 8 closed-form OPW solutions of ``T (B, 4, 4)`` (OPW base → flange).

    Returns ``(θ, suspect)``: θ ``(B, 8, 6)`` in OPW joint space, NaN where
    a branch does not reach; ``suspect`` ``(B, 8)`` marks solutions next to a
    fold of the arm triangle (elbow singularity / workspace boundary), where
    acos loses precision and a Newton polish follows.  Slot index =
    4·shoulder + 2·elbow + wrist (:data:`BRANCH_NAMES`).

    The wrist is exact at and near q5 = 0: θ5 = atan2(‖(M02, M12)‖, M22),
    θ4 = atan2(M12, M02) (0 at the singularity) and θ6 is read from
    (Rz(θ4) Ry(θ5))ᵀ M, so the three always compose to M.
    """
    B = T.shape[0]
    r00, r10, r20 = T[:, 0, 0], T[:, 1, 0], T[:, 2, 0]
    r02, r12, r22 = T[:, 0, 2], T[:, 1, 2], T[:, 2, 2]
    cx = T[:, 0, 3] - p.c4 * r02
    cy = T[:, 1, 3] - p.c4 * r12
    cz = T[:, 2, 3] - p.c4 * r22
    rr = cx * cx + cy * cy - p.b * p.b
    reach_b = rr >= -1e-18
    rho = np.sqrt(np.maximum(rr, 0.0))
    zp = cz - p.c1
    k2 = p.a2 * p.a2 + p.c3 * p.c3
    k = np.sqrt(k2)
    psi = np.arctan2(p.a2, p.c3)
    phi = np.arctan2(cy, cx)
    theta = np.empty((B, 8, 6))
    suspect = np.zeros((B, 8), dtype=bool)
    for s_idx, sh in enumerate((1.0, -1.0)):            # shoulder front / back
        h = sh * rho - p.a1                              # in-plane horizontal coordinate from J2
        t1 = phi - np.arctan2(p.b, h + p.a1)
        c1, s1 = np.cos(t1), np.sin(t1)
        # A = Rz(t1)ᵀ R, columns 0 and 2
        a00, a10 = c1 * r00 + s1 * r10, c1 * r10 - s1 * r00
        a02, a12 = c1 * r02 + s1 * r12, c1 * r12 - s1 * r02
        d2 = h * h + zp * zp
        with np.errstate(invalid="ignore", divide="ignore"):
            x3 = (d2 - p.c2 * p.c2 - k2) / (2.0 * p.c2 * k)
            x2 = (d2 + p.c2 * p.c2 - k2) / (2.0 * np.sqrt(d2) * p.c2)
        g3 = _safe_acos(x3)
        g2 = _safe_acos(x2)
        near = (np.abs(x3) > _NEAR_FOLD) | (np.abs(x2) > _NEAR_FOLD) | ~np.isfinite(x2)
        base = np.arctan2(h, zp)
        for e_idx in range(2):
            # front: elbow up is θ2 = base − g2; the back shoulder mirrors the arm plane
            minus = (e_idx == 0) == (sh > 0)
            t2 = base - g2 if minus else base + g2
            t3 = (g3 if minus else -g3) - psi
            ok = reach_b & np.isfinite(t2) & np.isfinite(t3)
            t23 = t2 + t3
            ca, sa = np.cos(t23), np.sin(t23)
            # M = Ry(t23)ᵀ A: columns 0 and 2
            m00, m10, m20 = ca * a00 - sa * r20, a10, sa * a00 + ca * r20
            m02, m12, m22 = ca * a02 - sa * r22, a12, sa * a02 + ca * r22
            t5 = np.arctan2(np.hypot(m02, m12), m22)
            t4 = np.arctan2(m12, m02)
            c4, s4, c5, s5 = np.cos(t4), np.sin(t4), np.cos(t5), np.sin(t5)
            n00 = c5 * (c4 * m00 + s4 * m10) - s5 * m20
            n10 = c4 * m10 - s4 * m00
            t6 = np.arctan2(n10, n00)
            nan = np.where(ok, 0.0, np.nan)
            j = 4 * s_idx + 2 * e_idx
            for w_idx, sol in enumerate(((t1, t2, t3, t4, t5, t6),
                                         (t1, t2, t3, t4 + np.pi, -t5, t6 + np.pi))):
                for col, v in enumerate(sol):
                    theta[:, j + w_idx, col] = v + nan
                suspect[:, j + w_idx] = ok & near
    return theta, suspect


# --------------------------------------------------------------------------- windings + packing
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


# --------------------------------------------------------------------------- numeric IK
def dls_solve(chain: Chain, T_target: np.ndarray, q0: np.ndarray, iters: int = 60,
              damping: float = 1e-6, tol: float = 1e-12):
    """Damped least-squares Newton iterations, batched.

    ``T_target (B, 4, 4)``, ``q0 (B, n)`` → ``(q (B, n), err (B, 2))`` with
    err = [position m, rotation rad] of the final iterate.
    """
    q = q0.copy()
    active = np.ones(len(q), dtype=bool)
    err = np.full((len(q), 2), np.inf)
    for _ in range(iters):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        T, J = chain_fk_jacobian(chain, q[idx])
        e = pose_error(T_target[idx], T)
        err[idx, 0] = np.linalg.norm(e[:, :3], axis=1)
        err[idx, 1] = np.linalg.norm(e[:, 3:], axis=1)
        done = (err[idx, 0] < tol) & (err[idx, 1] < tol)
        active[idx[done]] = False
        idx = idx[~done]
        if idx.size == 0:
            break
        J, e = J[~done], e[~done]
        JJt = J @ np.swapaxes(J, -1, -2)
        step = np.swapaxes(J, -1, -2) @ np.linalg.solve(JJt + damping * np.eye(6), e[..., None])
        q[idx] = q[idx] + step[..., 0]
    T = chain_fk(chain, q)
    e = pose_error(T_target, T)
    err = np.stack([np.linalg.norm(e[:, :3], axis=1), np.linalg.norm(e[:, 3:], axis=1)], axis=1)
    return q, err


def residuals(chain: Chain, T_target: np.ndarray, q: np.ndarray) -> np.ndarray:
    """FK residual of solutions ``q (..., n)`` against ``T_target (..., 4, 4)``: ``(..., 2)``."""
    e = pose_error(T_target, chain_fk(chain, q))
    return np.stack([np.linalg.norm(e[..., :3], axis=-1), np.linalg.norm(e[..., 3:], axis=-1)], axis=-1)


def _check_targets(T) -> tuple[np.ndarray, tuple]:
    T = check_transform(T, "T")
    return T.reshape(-1, 4, 4), T.shape[:-2]


def _polish(chain, T2, q, ok, suspect):
    """Newton-polish the suspect candidates of ``q (B, S, n)`` in place; drop
    those that still miss the target by more than :data:`IK_TOL`."""
    B, S, n = q.shape
    if not np.any(suspect):
        return ok
    b, s = np.nonzero(suspect)
    Tt = T2[b]
    q0 = q[b, s]
    r0 = residuals(chain, Tt, q0).max(axis=1)
    qp, ep = dls_solve(chain, Tt, q0, iters=8, damping=1e-12, tol=1e-14)
    better = ep.max(axis=1) < r0
    q[b[better], s[better]] = qp[better]
    final = np.where(better, ep.max(axis=1), r0)
    ok = ok.copy()
    ok[b, s] = final <= IK_TOL
    return ok


def _pack(chain, T2, packed, batch, complete, solver, verify):
    """Turn padded ``(q, branch, valid)`` arrays into :class:`IKSolutions`."""
    q_out, br_out, valid = packed
    n = q_out.shape[-1]
    M = q_out.shape[1]
    if verify and M:
        res = np.full(valid.shape, np.inf)
        res[valid] = residuals(chain, T2[np.nonzero(valid)[0]], q_out[valid]).max(axis=1)
        drop = valid & (res > IK_TOL)
        if np.any(drop):
            valid &= ~drop
            q_out[drop] = np.nan
            br_out[drop] = -1
    if batch == ():
        v = valid[0]
        return IKSolutions(q_out[0][v], br_out[0][v], v[v], complete, solver)
    return IKSolutions(q_out.reshape(batch + (M, n)), br_out.reshape(batch + (M,)),
                       valid.reshape(batch + (M,)), complete, solver)


def _opw_block(chain, opw, Tc, pre, post):
    """Closed-form candidates of one block of targets in public joint coordinates, polished:
    ``(θ (b, 8, 6), ok (b, 8))``."""
    th, suspect = opw_ik_raw(opw, pre @ Tc @ post)
    th += opw.offsets
    th *= opw.sign_corrections
    ok = _polish(chain, Tc, th, ~np.isnan(th[..., 0]), suspect)
    return th, ok


def opw_ik(chain: Chain, opw: OPWParameters, T_opwflange_tip: np.ndarray, lower, upper, T,
           verify: bool = False):
    """All in-limit solutions of an OPW robot. See :class:`IKSolutions`.

    The closed form is exact to round-off except next to a fold of the arm
    triangle; those candidates get a Newton polish.  ``verify=True``
    additionally checks every returned solution by FK (slower; the test suite
    does this over ≥ 10,000 poses).  Large batches are processed in blocks of
    :data:`CHUNK` poses so that the work stays in cache.
    """
    T2, batch = _check_targets(T)
    pre, post = inv_transform(chain.T_base), inv_transform(T_opwflange_tip)
    parts = []
    for a in range(0, max(len(T2), 1), CHUNK):
        th, ok = _opw_block(chain, opw, T2[a:a + CHUNK], pre, post)
        sol, src, per = wind_rows(th, ok, lower, upper)
        parts.append((sol, src % 8, per))
    return _pack(chain, T2, pack_rows(parts, chain.n), batch, True, "opw", verify)


def opw_ik_candidates(chain: Chain, opw: OPWParameters, T_opwflange_tip: np.ndarray, lower, upper, T):
    """One in-limit representative per OPW branch (no winding expansion): the fast path
    for feasibility searches.

    Returns ``q (..., 8, 6)`` (each joint at the in-limit 2π winding nearest
    to 0, i.e. the least travel from the home pose; NaN where none),
    ``valid (..., 8)``.  Windings change neither FK, the
    Jacobian nor the singularity measures, so a branch is feasible iff its
    representative is.
    """
    T2, batch = _check_targets(T)
    pre, post = inv_transform(chain.T_base), inv_transform(T_opwflange_tip)
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    q_out = np.empty((len(T2), 8, 6))
    v_out = np.empty((len(T2), 8), dtype=bool)
    for a in range(0, len(T2), CHUNK):
        Tc = T2[a:a + CHUNK]
        th, ok = _opw_block(chain, opw, Tc, pre, post)
        with np.errstate(invalid="ignore"):
            qn = np.pi - np.mod(np.pi - th, TWO_PI)              # (−π, π]
            qn = np.where(qn < lo - 1e-12, qn + TWO_PI, qn)
            qn = np.where(qn > hi + 1e-12, qn - TWO_PI, qn)
            inl = np.all((qn >= lo - 1e-12) & (qn <= hi + 1e-12), axis=-1)
        ok &= inl
        q_out[a:a + len(Tc)] = np.where(ok[..., None], np.clip(qn, lo, hi), np.nan)
        v_out[a:a + len(Tc)] = ok
    return q_out.reshape(batch + (8, 6)), v_out.reshape(batch + (8,))


def numeric_ik(chain: Chain, lower, upper, T, seeds: int = 64, rng=None, verify: bool = True):
    """Damped-least-squares IK from many seeds; not guaranteed to find every solution."""
    T2, batch = _check_targets(T)
    B, n = T2.shape[0], chain.n
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    from scipy.stats import qmc
    u = qmc.Halton(d=n, seed=0 if rng is None else rng).random(seeds)
    q0 = lo + u * (hi - lo)
    Q0 = np.broadcast_to(q0, (B, seeds, n)).reshape(-1, n)
    Tt = np.repeat(T2, seeds, axis=0)
    q, err = dls_solve(chain, Tt, Q0, iters=100)
    q = q.reshape(B, seeds, n)
    ok = (err.max(axis=1) <= IK_TOL).reshape(B, seeds)
    # fold every solution into (−π, π] windings, then drop duplicates
    qw = np.pi - np.mod(np.pi - q, TWO_PI)
    key = np.round(qw / 1e-6).astype(np.int64)
    dup = np.zeros_like(ok)
    for i in range(1, seeds):
        same = np.all(key[:, :i] == key[:, i:i + 1], axis=-1) & ok[:, :i]
        dup[:, i] = same.any(axis=1)
    ok &= ~dup
    sol, src, per = wind_rows(qw, ok, lower, upper)
    return _pack(chain, T2, pack_rows([(sol, np.full(src.size, -1), per)], n), batch, False,
                 "numeric-dls", verify)


def check_opw_consistency(chain: Chain, opw: OPWParameters, n_samples: int = 64) -> np.ndarray:
    """Calibrate and verify the OPW model against the chain.

    Returns the constant ``T_opwflange_tip`` (OPW flange → chain TCP) and
    raises :class:`InputError` unless the OPW forward kinematics reproduces the
    chain to 1e-9 over random configurations.
    """
    rng = np.random.default_rng(12345)
    q = rng.uniform(-np.pi, np.pi, (n_samples, 6))
    q[0] = 0.0
    T_chain = inv_transform(chain.T_base) @ chain_fk(chain, q)
    T_opw = opw_fk(opw, q * opw.sign_corrections - opw.offsets)
    X = inv_transform(T_opw[0]) @ T_chain[0]
    err = np.abs(T_opw @ X - T_chain).max()
    if err > 1e-9:
        raise InputError(f"opw: parameters do not reproduce the kinematic chain "
                         f"(max FK difference {err:.3e} over random poses, expected ≤ 1e-9)")
    return X
