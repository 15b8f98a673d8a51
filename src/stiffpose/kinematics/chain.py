"""Canonical serial chain: batched FK, geometric Jacobian, joint axes and body frames.


A serial chain of revolute joints is held in one canonical form (see
``docs/conventions.md``)::

    T_world_tcp = T_base · Rz(θ1) · F1 · Rz(θ2) · F2 · … · Rz(θn) · Fn · T_tip
    θi = sign_i · q_i + offset_i

with constant 4×4 transforms ``F_i``.  A standard DH row (``Rz(θ) Tz(d) Tx(a)
Rx(α)``) is ``F = Tz(d) Tx(a) Rx(α)``; a URDF joint with origin ``O`` and axis
``u`` is folded in with a constant rotation that maps z onto ``u``.  Every
function is vectorised over leading axes of ``q``; internally the batch axis is
last so that each step is a handful of contiguous elementwise operations.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from stiffpose.checks import check_array

#: poses per block in batched kinematics (keeps temporaries in cache)
CHUNK = 2048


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


def walk(chain: Chain, q2: np.ndarray, joints: bool = False):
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


def _one(q, n: int):
    """``q`` as a contiguous float64 ``(n,)`` when it is one joint vector (the compiled path), else None."""
    if type(q) is np.ndarray:
        if q.shape != (n,) or q.dtype != np.float64:
            return None
        return q if q.flags.c_contiguous else np.ascontiguousarray(q)
    if isinstance(q, (list, tuple)) and len(q) == n and all(
            isinstance(v, (float, int, np.floating, np.integer)) and not isinstance(v, (bool, np.bool_)) for v in q):
        return np.array(q, dtype=np.float64)
    return None


def chain_fk(chain: Chain, q) -> np.ndarray:
    """TCP pose ``(..., n) [rad] -> (..., 4, 4) [m]`` in world."""
    q1 = _one(q, chain.n)
    if q1 is not None:
        from stiffpose.kinematics.fast import fk1
        return fk1(chain, q1)
    q = _as_q(q, chain.n)
    batch = q.shape[:-1]
    q2 = q.reshape(-1, chain.n)
    out = np.empty((len(q2), 4, 4))
    for a, qb in _blocks(q2):
        frame, _ = walk(chain, qb)
        out[a:a + len(qb)] = _frame_to_T(frame, (len(qb),))
    return out.reshape(batch + (4, 4))


def _jac_block(chain: Chain, qb: np.ndarray):
    frame, (zs, ps) = walk(chain, qb, joints=True)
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
    q1 = _one(q, chain.n)
    if q1 is not None:
        from stiffpose.kinematics.fast import fk_jac1
        return fk_jac1(chain, q1)[1]
    q = _as_q(q, chain.n)
    batch = q.shape[:-1]
    q2 = q.reshape(-1, chain.n)
    out = np.empty((len(q2), 6, chain.n))
    for a, qb in _blocks(q2):
        out[a:a + len(qb)] = _jac_block(chain, qb)[1]
    return out.reshape(batch + (6, chain.n))


def chain_fk_jacobian(chain: Chain, q):
    """Both the TCP pose and the Jacobian in one walk: ``((..., 4, 4), (..., 6, n))``."""
    q1 = _one(q, chain.n)
    if q1 is not None:
        from stiffpose.kinematics.fast import fk_jac1
        return fk_jac1(chain, q1)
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
        _, (zs, ps) = walk(chain, qb, joints=True)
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

