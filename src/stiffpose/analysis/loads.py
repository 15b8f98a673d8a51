"""Load sets of a hole and the deflection measures over them (docs/method.md §11).

A drilling load is rarely one exact wrench. A hole's load set is either

* a **lateral disc**: the nominal thrust and torque along the tool axis plus a lateral force of up to
  ``lateral · thrust`` in any direction perpendicular to it, or
* a **polytope**: the convex hull of listed wrenches (cutting-force vertices, world axes), or
* an **ellipsoid**: the nominal load plus a force ``E u``, ``‖u‖ ≤ 1``, ``E (3, 3)`` [N] in world axes
  (its columns the semi-axes; a flat E is a disc or a segment).

Over a set, ``worst_case`` is the largest ‖δp‖ and ``expected`` the root mean square of ‖δp‖ under a
stated distribution. Both are exact: δp is linear in the wrench, so ‖δp‖ is convex in it and its
maximum over a polytope is at a vertex; over the disc (and the ellipsoid) it is on the rim, where
the secular equation of the ball-constrained maximum has one root above the largest eigenvalue of
BᵀB (:func:`ball_worst`; a disc is its two-column case). A rim sampled at 24 points with Newton's
method on the best, used until 2026-12-18, fell up to 0.26 % short on 3 of 1000 random discs.
``expected``: for the disc, the lateral force of full magnitude with a uniform direction,
``E‖a + B u‖² = ‖a‖² + ½‖B‖_F²`` exactly; for a polytope, equal weights on the vertices; for the
ellipsoid u uniform on the unit sphere, ``E‖a + B u‖² = ‖a‖² + ⅓‖B‖_F²``.
"""

from __future__ import annotations

import numpy as np

def lateral_basis(d) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors ``(e1, e2)`` (each ``(..., 3)``) perpendicular to the axis ``d (..., 3)`` and to
    each other."""
    d = np.asarray(d, float)
    ref = np.where(np.abs(d[..., :1]) < 0.9, np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
    e1 = np.cross(d, ref)
    e1 /= np.linalg.norm(e1, axis=-1, keepdims=True)
    return e1, np.cross(d, e1)


def disc_terms(Ct, w0, d, lateral_force):
    """``δp(u) = a + B u`` over the unit disc u: ``a (..., 3) = Ct w0`` and ``B (..., 3, 2)`` the
    translational compliance ``Ct (..., 3, 6)`` times the lateral force basis of magnitude
    ``lateral_force (...)`` [N]."""
    e1, e2 = lateral_basis(d)
    a = np.einsum("...ij,...j->...i", Ct, w0)
    E = np.stack([e1, e2], axis=-1) * np.asarray(lateral_force, float)[..., None, None]     # (..., 3, 2)
    return a, Ct[..., :, :3] @ E


def disc_worst(a, B) -> np.ndarray:
    """``max_{‖u‖ ≤ 1} ‖a + B u‖`` over the unit disc (``B (..., 3, 2)``, broadcast over leading axes),
    exact to round-off: :func:`ball_worst` with two columns.

    >>> float(disc_worst(np.array([1.0, 0, 0]), np.array([[0.0, 0], [2.0, 0], [0, 0]])).round(9))
    2.236067977
    """
    return ball_worst(a, B)


def disc_rms(a, B) -> np.ndarray:
    """``sqrt(E‖a + B u‖²)`` for u uniform on the unit circle: ``sqrt(‖a‖² + ½‖B‖_F²)``.

    >>> float(disc_rms(np.array([1.0, 0, 0]), np.array([[0.0, 0], [2.0, 0], [0, 0]])).round(12))
    1.732050807569
    """
    return np.sqrt(np.sum(a * a, axis=-1) + 0.5 * np.sum(B * B, axis=(-2, -1)))


def polytope(Ct, vertices) -> tuple[np.ndarray, np.ndarray]:
    """``(worst, rms)`` of ‖δp‖ over the convex hull of ``vertices (m, 6)`` [N, N·m, world]:
    the largest and the root mean square over the vertices."""
    dp = np.einsum("...ij,mj->...mi", Ct, np.asarray(vertices, float))
    n = np.linalg.norm(dp, axis=-1)
    return n.max(axis=-1), np.sqrt(np.mean(n * n, axis=-1))


def ball_worst(a, B) -> np.ndarray:
    """``max_{‖u‖ ≤ 1} ‖a + B u‖`` for ``a (..., 3)``, ``B (..., 3, k)`` (batched), exact to round-off.

    The maximiser lies on the sphere and solves ``(μ I − BᵀB) u = Bᵀa`` with ``μ ≥ λ_max(BᵀB)``; in the
    eigenbasis ``‖u(μ)‖² = Σ b_i² / (μ − s_i)²`` decreases in μ, so μ is found by bisection (the "hard
    case" b_max = 0 adds the top eigenvector to fill the unit norm).

    >>> float(ball_worst(np.array([1.0, 0, 0]), np.diag([0.0, 2.0, 0.5])).round(9))
    2.236067977
    """
    from stiffpose.analysis.secular import secular_root
    a, B = np.broadcast_arrays(np.asarray(a, float)[..., None], np.asarray(B, float))
    a = a[..., 0]
    s, V = np.linalg.eigh(np.swapaxes(B, -1, -2) @ B)                     # ascending
    b = np.einsum("...ji,...j->...i", V, np.einsum("...ji,...j->...i", B, a))
    smax = s[..., -1]
    lo = smax + 0.0
    hi = smax + np.linalg.norm(b, axis=-1) + 1e-12 * np.maximum(smax, 1e-300)   # ‖u(hi)‖ ≤ 1 there
    k = s.shape[-1]
    mu = secular_root(np.ascontiguousarray(s.reshape(-1, k)), np.ascontiguousarray(b.reshape(-1, k)),
                      np.ascontiguousarray(lo.reshape(-1)), np.ascontiguousarray(hi.reshape(-1))).reshape(lo.shape)
    gap = np.maximum(mu[..., None] - s, 1e-300)
    u = b / gap
    n2 = np.sum(u * u, axis=-1)
    # the hard case (b_max ≈ 0): the part along the top eigenvector is free; it fills the unit norm
    rest = n2 - u[..., -1] ** 2
    u[..., -1] = np.where(n2 < 1, np.where(u[..., -1] < 0, -1.0, 1.0) * np.sqrt(np.maximum(1 - rest, 0.0)),
                          u[..., -1])
    ux = np.einsum("...ij,...j->...i", V, u)
    return np.linalg.norm(a + np.einsum("...ij,...j->...i", B, ux), axis=-1)


def ellipsoid_terms(Ct, w0, E):
    """``δp(u) = a + B u`` over the unit ball: ``a = Ct w0``, ``B = Ct[:, :3] E`` (``E (3, 3)`` [N] world)."""
    a = np.einsum("...ij,...j->...i", Ct, w0)
    return a, Ct[..., :, :3] @ np.asarray(E, float)


def ball_rms(a, B) -> np.ndarray:
    """``sqrt(E‖a + B u‖²)`` for u uniform on the unit sphere of dimension k: ``sqrt(‖a‖² + ‖B‖_F² / k)``."""
    return np.sqrt(np.sum(a * a, axis=-1) + np.sum(B * B, axis=(-2, -1)) / B.shape[-1])
