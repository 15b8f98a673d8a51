"""``check_*`` validators used at the edges of the package.

Each one names the argument, says what was expected and what was received,
and raises :class:`~stiffpose.errors.InputError` (a ``ValueError``).
"""

from __future__ import annotations

import numpy as np

from stiffpose.errors import InputError


def _describe(a: np.ndarray) -> str:
    return f"shape {a.shape}"


def check_array(x, name: str, last: tuple[int, ...] = (), *, finite: bool = True,
                min_ndim: int | None = None) -> np.ndarray:
    """Return ``x`` as a float array whose trailing shape is ``last``.

    Parameters
    ----------
    x : array_like
    name : str
        Argument name used in the error message.
    last : tuple of int
        Required trailing dimensions, e.g. ``(6,)`` for joint vectors or
        ``(4, 4)`` for homogeneous transforms; leading batch axes are free.
    finite : bool
        Reject NaN / inf.

    Examples
    --------
    >>> check_array([0.0] * 6, "q", (6,)).shape
    (6,)
    """
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected numbers, got {x!r} ({exc})") from None
    k = len(last)
    if a.ndim < k or tuple(a.shape[a.ndim - k:]) != tuple(last):
        want = "(..., " + ", ".join(map(str, last)) + ")" if last else "any shape"
        raise InputError(f"{name}: expected an array of shape {want}, got {_describe(a)}")
    if min_ndim is not None and a.ndim < min_ndim:
        raise InputError(f"{name}: expected at least {min_ndim} dimensions, got {_describe(a)}")
    if finite and not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        raise InputError(f"{name}: expected finite numbers, found {a[tuple(bad)]} at index {tuple(int(i) for i in bad)}")
    return a


def check_transform(T, name: str) -> np.ndarray:
    """Validate homogeneous transforms ``(..., 4, 4)``: finite, orthonormal rotation, last row [0 0 0 1].

    Examples
    --------
    >>> check_transform(np.eye(4), "T").shape
    (4, 4)
    """
    a = check_array(T, name, (4, 4))
    R = a.reshape(-1, 4, 4)[:, :3, :3]
    c = [R[:, :, k] for k in range(3)]                       # columns, (N, 3) each
    dots = [np.einsum("ni,ni->n", c[i], c[j]) - (1.0 if i == j else 0.0)
            for i in range(3) for j in range(i, 3)]
    err = max((np.abs(d).max(initial=0.0) for d in dots), default=0.0)
    if err > 1e-6:
        raise InputError(f"{name}: rotation part is not orthonormal (|RᵀR − I| = {err:.2e}, expected ≤ 1e-6)")
    det = np.einsum("ni,ni->n", c[0], np.cross(c[1], c[2]))
    if np.any(det < 0):
        raise InputError(f"{name}: rotation part has determinant −1 (a reflection), expected +1")
    if np.abs(a[..., 3, :] - [0.0, 0.0, 0.0, 1.0]).max(initial=0.0) > 1e-12:
        raise InputError(f"{name}: last row must be [0, 0, 0, 1]")
    return a


def check_positive(x, name: str, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Finite, strictly positive numbers (e.g. stiffness in N·m/rad).

    Examples
    --------
    >>> check_positive([1.0, 2.0], "k").tolist()
    [1.0, 2.0]
    """
    a = check_array(x, name)
    if shape is not None and a.shape != shape:
        raise InputError(f"{name}: expected shape {shape}, got {a.shape}")
    if np.any(a <= 0):
        raise InputError(f"{name}: expected strictly positive values, got {a.tolist()}")
    return a


def check_covariance(S, name: str, n: int) -> np.ndarray:
    """A symmetric positive semidefinite, finite ``(n, n)`` matrix (symmetrised copy), else InputError.

    >>> check_covariance([[1.0, 0.0], [0.0, -1.0]], "S", 2)
    Traceback (most recent call last):
    ...
    stiffpose.errors.InputError: S: expected a symmetric positive semidefinite matrix
    """
    S = np.array(S, dtype=float)
    if S.shape != (n, n) or not np.all(np.isfinite(S)):
        raise InputError(f"{name}: expected a finite {n} × {n} matrix, got shape {S.shape}"
                         + ("" if S.shape != (n, n) else " with non-finite entries (a joint the data cannot see)"))
    scale = max(float(np.abs(S).max()), 1e-300)
    if np.abs(S - S.T).max() > 1e-9 * scale or np.linalg.eigvalsh(0.5 * (S + S.T))[0] < -1e-9 * scale:
        raise InputError(f"{name}: expected a symmetric positive semidefinite matrix")
    return 0.5 * (S + S.T)
