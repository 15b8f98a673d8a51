"""Load sets of a hole and the deflection measures over them (docs/method.md §11).

A drilling load is rarely one exact wrench. A hole's load set is either

* a **lateral disc**: the nominal thrust and torque along the tool axis plus a lateral force of up to
  ``lateral · thrust`` in any direction perpendicular to it, or
* a **polytope**: the convex hull of listed wrenches (cutting-force vertices, world axes), or
* an **ellipsoid**: the nominal load plus a force ``E u``, ``‖u‖ ≤ 1``, ``E (3, 3)`` [N] in world axes
  (its columns the semi-axes; a flat E is a disc or a segment).

Over a set, ``worst_case`` is the largest ‖δp‖ and ``expected`` the root mean square of ‖δp‖ under a
stated distribution. Both are exact: δp is linear in the wrench, so ‖δp‖ is convex in it and its
maximum over a polytope is at a vertex; over the disc it is on the rim, a trigonometric polynomial of
degree 2 in the force's angle, maximised here by sampling its 24 rim points and Newton's method on
the best (at most two maxima; the sampling brackets the global one). ``expected``: for the disc, the
lateral force of full magnitude with a uniform direction, ``E‖a + B u‖² = ‖a‖² + ½‖B‖_F²`` exactly;
for a polytope, equal weights on the vertices; for the ellipsoid u uniform on the unit sphere,
``E‖a + B u‖² = ‖a‖² + ⅓‖B‖_F²``, and its worst case ``max_{‖u‖ ≤ 1} ‖a + B u‖`` exactly through the
secular equation of the ball-constrained maximum (:func:`ball_worst`).
"""

from __future__ import annotations

import numpy as np

#: rim samples of the disc before Newton's method
RIM_SAMPLES = 24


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
    """``max_{‖u‖ ≤ 1} ‖a + B u‖`` (broadcast over leading axes), exact to round-off.

    >>> float(disc_worst(np.array([1.0, 0, 0]), np.array([[0.0, 0], [2.0, 0], [0, 0]])).round(9))
    2.236067977
    """
    t = np.linspace(0.0, 2 * np.pi, RIM_SAMPLES, endpoint=False)
    U = np.stack([np.cos(t), np.sin(t)], axis=-1)                                # (S, 2)
    P = a[..., None, :] + np.einsum("...ij,sj->...si", B, U)                     # (..., S, 3)
    t0 = t[np.argmax(np.einsum("...si,...si->...s", P, P), axis=-1)]
    for _ in range(8):                                                           # Newton on g(t) = ‖a + B u(t)‖²
        u = np.stack([np.cos(t0), np.sin(t0)], axis=-1)
        du = np.stack([-np.sin(t0), np.cos(t0)], axis=-1)
        r = a + np.einsum("...ij,...j->...i", B, u)
        Bu, Bdu = np.einsum("...ij,...j->...i", B, u), np.einsum("...ij,...j->...i", B, du)
        g1 = 2 * np.sum(r * Bdu, axis=-1)
        g2 = 2 * (np.sum(Bdu * Bdu, axis=-1) - np.sum(r * Bu, axis=-1))
        step = np.where(g2 < 0, -g1 / np.where(g2 < 0, g2, -1.0), 0.0)
        t0 = t0 + np.clip(step, -0.3, 0.3)
    u = np.stack([np.cos(t0), np.sin(t0)], axis=-1)
    rim = np.linalg.norm(a + np.einsum("...ij,...j->...i", B, u), axis=-1)
    return np.maximum(rim, np.sqrt(np.max(np.einsum("...si,...si->...s", P, P), axis=-1)))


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
    a = np.asarray(a, float)
    B = np.asarray(B, float)
    s, V = np.linalg.eigh(np.swapaxes(B, -1, -2) @ B)                     # ascending
    b = np.einsum("...ji,...j->...i", V, np.einsum("...ji,...j->...i", B, a))
    smax = s[..., -1:]
    scale = np.maximum(smax[..., 0], 1e-300)
    lo = smax[..., 0] + 0.0
    hi = smax[..., 0] + np.linalg.norm(b, axis=-1) + 1e-12 * scale         # ‖u(hi)‖ ≤ 1 there
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        with np.errstate(divide="ignore", invalid="ignore"):
            n2 = np.sum(b * b / np.maximum(mid[..., None] - s, 1e-300) ** 2, axis=-1)
        big = n2 > 1
        lo, hi = np.where(big, mid, lo), np.where(big, hi, mid)
        if np.all(hi - lo <= 1e-15 * np.maximum(hi, 1e-300)):          # noqa: SIM102
            break
    mu = hi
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
