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


def opw_ik_raw(p: OPWParameters, T, lower=None, upper=None):
    """The 8 closed-form OPW solutions of ``T (B, 4, 4)`` (OPW base → flange).

    Returns ``(θ, suspect, singular)``: θ ``(B, 8, 6)`` in OPW joint space, NaN
    where a branch does not reach; ``suspect`` ``(B, 8)`` marks solutions next
    to a fold of the arm triangle (elbow singularity / workspace boundary),
    where acos loses precision and a Newton polish follows; ``singular``
    ``(B, 8)`` marks a wrist at its singularity (θ5 = 0 or π to 1e-10), where
    only θ4 ± θ6 is determined (:func:`_opw_block` picks the member inside the
    limits).  Slot index = 4·shoulder + 2·elbow + wrist (:data:`BRANCH_NAMES`).

    The wrist is exact at and near q5 = 0: θ5 = atan2(‖(M02, M12)‖, M22),
    θ4 = atan2(M12, M02) and θ6 is read from (Rz(θ4) Ry(θ5))ᵀ M, so the three
    always compose to M.  Degenerate arm geometry is handled explicitly:
    tolerances are relative to the robot's size, a wrist centre at distance
    b from the J1 axis (both shoulders meet) is reached, and a wrist centre
    on the J2 axis (a folded elbow with c2 = √(a2² + c3²)) takes the member
    of its family (θ2 is free there) with the least |q2| whose q2 and q5 fit
    the public limits ``lower``, ``upper`` (θ2 = −offset2 without limits).
    """
    B = T.shape[0]
    r00, r10, r20 = T[:, 0, 0], T[:, 1, 0], T[:, 2, 0]
    r02, r12, r22 = T[:, 0, 2], T[:, 1, 2], T[:, 2, 2]
    cx = T[:, 0, 3] - p.c4 * r02
    cy = T[:, 1, 3] - p.c4 * r12
    cz = T[:, 2, 3] - p.c4 * r22
    rr = cx * cx + cy * cy - p.b * p.b
    scale = p.c2 + np.hypot(p.a2, p.c3) + abs(p.a1) + abs(p.b)      # the robot's size [m]
    tol_rr = 1e-12 * (cx * cx + cy * cy + p.b * p.b + scale * scale)
    reach_b = rr >= -tol_rr
    on_circle = np.abs(rr) <= tol_rr          # wrist centre at distance b from J1: shoulders meet
    rho = np.where(on_circle, 0.0, np.sqrt(np.maximum(rr, 0.0)))
    zp = cz - p.c1
    k2 = p.a2 * p.a2 + p.c3 * p.c3
    k = np.sqrt(k2)
    psi = np.arctan2(p.a2, p.c3)
    phi = np.arctan2(cy, cx)
    theta = np.empty((B, 8, 6))
    suspect = np.zeros((B, 8), dtype=bool)
    singular = np.zeros((B, 8), dtype=bool)
    for s_idx, sh in enumerate((1.0, -1.0)):            # shoulder front / back
        h = sh * rho - p.a1                              # in-plane horizontal coordinate from J2
        t1 = phi - np.arctan2(p.b, h + p.a1)
        c1, s1 = np.cos(t1), np.sin(t1)
        # A = Rz(t1)ᵀ R, columns 0 and 2
        a00, a10 = c1 * r00 + s1 * r10, c1 * r10 - s1 * r00
        a02, a12 = c1 * r02 + s1 * r12, c1 * r12 - s1 * r02
        d2 = h * h + zp * zp
        on_j2 = d2 <= (1e-12 * scale) ** 2                 # wrist centre on the J2 axis: θ2 is free
        with np.errstate(invalid="ignore", divide="ignore"):
            x3 = (d2 - p.c2 * p.c2 - k2) / (2.0 * p.c2 * k)
            x2 = np.where(on_j2, 1.0, (d2 + p.c2 * p.c2 - k2) / (2.0 * np.sqrt(d2) * p.c2))
        g3 = _safe_acos(x3)
        g2 = _safe_acos(x2)
        near = (np.abs(x3) > _NEAR_FOLD) | (np.abs(x2) > _NEAR_FOLD) | ~np.isfinite(x2) | on_circle
        base = np.where(on_j2, -p.offsets[1], np.arctan2(h, zp))
        if on_j2.any() and lower is not None:
            base = _folded_theta2(p, T, on_j2, base, phi - np.arctan2(p.b, h + p.a1), psi, lower, upper)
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
            h5 = np.hypot(m02, m12)
            t5 = np.arctan2(h5, m22)
            t4 = np.arctan2(m12, m02)
            sing = h5 < 1e-10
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
                singular[:, j + w_idx] = ok & sing
    return theta, suspect, singular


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


def _folded_theta2(p, T, rows, base, t1, psi, lower, upper, n: int = 720):
    """θ2 for targets whose wrist centre lies on the J2 axis (any θ2 reaches it): the grid value
    with the least |q2| (public, some winding inside the limits) for which the wrist's q5 is
    inside the limits too; the old value where none is."""
    base = base.copy()
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    sg, off = p.sign_corrections, p.offsets
    t2 = np.linspace(-np.pi, np.pi, n, endpoint=False)
    t3 = np.pi - psi                                         # folded elbow
    for r in np.flatnonzero(rows):
        c1, s1 = np.cos(t1[r]), np.sin(t1[r])
        R = T[r, :3, :3]
        a02, r22 = c1 * R[0, 2] + s1 * R[1, 2], R[2, 2]
        a12 = c1 * R[1, 2] - s1 * R[0, 2]
        ca, sa = np.cos(t2 + t3), np.sin(t2 + t3)
        m02, m22 = ca * a02 - sa * r22, sa * a02 + ca * r22
        t5 = np.arctan2(np.hypot(m02, a12), m22)
        fits = np.zeros(n, dtype=bool)
        for th5 in (t5, -t5):
            q5 = sg[4] * (th5 + off[4])
            fits |= np.any(np.abs(q5[:, None] + TWO_PI * np.arange(-1, 2) - 0.5 * (lo[4] + hi[4]))
                           <= 0.5 * (hi[4] - lo[4]), axis=1)
        q2 = sg[1] * (t2 + off[1])
        k = np.ceil((lo[1] - q2) / TWO_PI)
        q2w = q2 + TWO_PI * k
        fits &= q2w <= hi[1]
        if fits.any():
            cost = np.where(fits, np.abs(q2w), np.inf)       # q2w: the smallest in-limit winding
            base[r] = t2[int(np.argmin(cost))]
    return base


def _wrist_family(q, singular, opw, lower, upper):
    """At a wrist singularity only θ4 ± θ6 is fixed: move every singular solution of ``q (B, 8, 6)``
    (public coordinates, in place) along its family to the member with q4 nearest 0 for which
    some winding of q6 lies inside the limits.  Returns the mask of those with no such member."""
    b, s = np.nonzero(singular)
    v = q[b, s]
    sg, off = opw.sign_corrections, opw.offsets
    c5 = np.cos(sg[4] * v[:, 4] - off[4])
    # θ5 ≈ 0: θ4 + θ6 fixed; θ5 ≈ π: θ4 − θ6 fixed; in public coordinates q6 = q6₀ + κ (q4 − q4₀)
    kappa = np.where(c5 > 0, -sg[3] * sg[5], sg[3] * sg[5])
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    best = np.full(len(v), np.inf)
    q4n, q6n = v[:, 3].copy(), v[:, 5].copy()
    for m in range(-3, 4):
        a = kappa * (lo[5] - v[:, 5] - TWO_PI * m)
        c = kappa * (hi[5] - v[:, 5] - TWO_PI * m)
        i_lo = np.maximum(v[:, 3] + np.minimum(a, c), lo[3])
        i_hi = np.minimum(v[:, 3] + np.maximum(a, c), hi[3])
        cand = np.clip(0.0, i_lo, i_hi)
        take = (i_lo <= i_hi) & (np.abs(cand) < best)
        best = np.where(take, np.abs(cand), best)
        q6c = v[:, 5] + kappa * (cand - v[:, 3]) + TWO_PI * m
        q4n = np.where(take, cand, q4n)
        q6n = np.where(take, q6c, q6n)
    q[b, s, 3] = q4n
    q[b, s, 5] = q6n
    none = np.zeros(singular.shape, dtype=bool)
    none[b, s] = ~np.isfinite(best)
    return none


def _duplicates(q, ok, tol: float = 1e-9):
    """Slots of ``q (B, S, n)`` that repeat an earlier valid slot of the same target (mod 2π):
    elbow up = elbow down at a stretched or folded elbow, front = back with the wrist centre on
    the shoulder circle, the two wrist flips of a singular wrist."""
    B, S, _ = q.shape
    dup = np.zeros((B, S), dtype=bool)
    with np.errstate(invalid="ignore"):
        for j in range(1, S):
            d = np.abs(np.pi - np.mod(np.pi - (q[:, :j] - q[:, j:j + 1]), TWO_PI)).max(axis=-1)   # (B, j)
            dup[:, j] = ok[:, j] & np.any(ok[:, :j] & (d < tol), axis=1)
    return dup


def _opw_block(chain, opw, Tc, pre, post, lower, upper):
    """Closed-form candidates of one block of targets in public joint coordinates, polished,
    singular wrists placed inside the limits, duplicates removed: ``(θ (b, 8, 6), ok (b, 8))``."""
    th, suspect, singular = opw_ik_raw(opw, pre @ Tc @ post, lower, upper)
    th += opw.offsets
    th *= opw.sign_corrections
    ok = ~np.isnan(th[..., 0])
    if singular.any():
        ok &= ~_wrist_family(th, singular & ok, opw, lower, upper)
    ok = _polish(chain, Tc, th, ok, suspect)
    # branches coincide only at degenerate geometry (a fold of the arm triangle, the shoulder
    # circle — both flagged suspect — or a singular wrist): compare just those targets
    deg = np.flatnonzero((suspect | singular).any(axis=1))
    if deg.size:
        ok[deg] &= ~_duplicates(th[deg], ok[deg])
    return th, ok


def opw_ik(chain: Chain, opw: OPWParameters, frames, lower, upper, T, verify: bool = False):
    """All in-limit solutions of an OPW robot. See :class:`IKSolutions`.

    The closed form is exact to round-off except next to a fold of the arm
    triangle; those candidates get a Newton polish.  ``verify=True``
    additionally checks every returned solution by FK (slower; the test suite
    does this over ≥ 10,000 poses).  Large batches are processed in blocks of
    :data:`CHUNK` poses so that the work stays in cache.  ``frames`` =
    ``(T_world_opwbase, T_opwflange_tip)`` from :func:`check_opw_consistency`.
    """
    T2, batch = _check_targets(T)
    pre, post = inv_transform(frames[0]), inv_transform(frames[1])
    parts = []
    for a in range(0, max(len(T2), 1), CHUNK):
        th, ok = _opw_block(chain, opw, T2[a:a + CHUNK], pre, post, lower, upper)
        sol, src, per = wind_rows(th, ok, lower, upper)
        parts.append((sol, src % 8, per))
    return _pack(chain, T2, pack_rows(parts, chain.n), batch, True, "opw", verify)


def opw_ik_candidates(chain: Chain, opw: OPWParameters, frames, lower, upper, T):
    """One in-limit representative per OPW branch (no winding expansion): the fast path
    for feasibility searches.

    Returns ``q (..., 8, 6)`` (each joint at the in-limit 2π winding nearest
    to 0, i.e. the least travel from the home pose; NaN where none),
    ``valid (..., 8)``.  Windings change neither FK, the
    Jacobian nor the singularity measures, so a branch is feasible iff its
    representative is.
    """
    T2, batch = _check_targets(T)
    pre, post = inv_transform(frames[0]), inv_transform(frames[1])
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    q_out = np.empty((len(T2), 8, 6))
    v_out = np.empty((len(T2), 8), dtype=bool)
    for a in range(0, len(T2), CHUNK):
        Tc = T2[a:a + CHUNK]
        th, ok = _opw_block(chain, opw, Tc, pre, post, lo, hi)
        with np.errstate(invalid="ignore"):
            qn = np.pi - np.mod(np.pi - th, TWO_PI)              # (−π, π]
            qn = np.where(qn < lo - 1e-12, qn + TWO_PI, qn)
            qn = np.where(qn > hi + 1e-12, qn - TWO_PI, qn)
            inl = np.all((qn >= lo - 1e-12) & (qn <= hi + 1e-12), axis=-1)
        ok &= inl
        q_out[a:a + len(Tc)] = np.where(ok[..., None], np.clip(qn, lo, hi), np.nan)
        v_out[a:a + len(Tc)] = ok
    return q_out.reshape(batch + (8, 6)), v_out.reshape(batch + (8,))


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
    T2, batch = _check_targets(T)
    B, n = T2.shape[0], chain.n
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    from scipy.stats import qmc
    u = qmc.Halton(d=n, seed=0 if rng is None else rng).random(seeds)
    q0 = lo + u * (hi - lo)
    q, ok = _converge(chain, T2, np.broadcast_to(q0, (B, seeds, n)).reshape(-1, n), seeds)
    ok &= ~_duplicates(q, ok, tol=1e-7)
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
        ok &= ~_duplicates(q, ok, tol=1e-7)
    sol, src, per = wind_rows(q, ok, lower, upper)
    return _pack(chain, T2, pack_rows([(sol, np.full(src.size, -1), per)], n), batch, False,
                 "numeric-lm", verify)


def check_opw_consistency(chain: Chain, opw: OPWParameters, n_samples: int = 64):
    """Place the OPW model on the chain and verify it.

    The OPW base frame is found from the chain's geometry at the OPW zero pose
    (θ = 0, i.e. ``q = sign · offset``): its z-axis is the J1 axis (the
    direction in which θ1 grows), its y-axis the J2 axis, its origin on the J1
    axis ``c1`` below the J2 axis — so a URDF whose root frame is anywhere, or
    a base pose, is handled.  Returns ``(T_world_opwbase, T_opwflange_tip)``
    (the latter: OPW flange → chain TCP) and raises :class:`InputError` unless
    the OPW forward kinematics then reproduces the chain to 1e-9 over random
    configurations.
    """
    q0 = opw.sign_corrections * opw.offsets                     # θ_opw = 0
    z, p = chain_axes(chain, q0)
    zb = opw.sign_corrections[0] * z[0]
    yb = opw.sign_corrections[1] * z[1]
    yb = yb - (yb @ zb) * zb
    if np.linalg.norm(yb) < 1e-9:
        raise InputError("opw: the J2 axis is parallel to the J1 axis; not an ortho-parallel robot")
    yb /= np.linalg.norm(yb)
    origin = p[0] + ((p[1] - p[0]) @ zb - opw.c1) * zb
    P = np.eye(4)
    P[:3, :3] = np.column_stack([np.cross(yb, zb), yb, zb])
    P[:3, 3] = origin
    rng = np.random.default_rng(12345)
    q = rng.uniform(-np.pi, np.pi, (n_samples, 6))
    q[0] = 0.0
    T_chain = inv_transform(P) @ chain_fk(chain, q)
    T_opw = opw_fk(opw, q * opw.sign_corrections - opw.offsets)
    X = inv_transform(T_opw[0]) @ T_chain[0]
    err = np.abs(T_opw @ X - T_chain).max()
    if err > 1e-9:
        raise InputError(f"opw: parameters do not reproduce the kinematic chain "
                         f"(max FK difference {err:.3e} over random poses, expected ≤ 1e-9)")
    return P, X
