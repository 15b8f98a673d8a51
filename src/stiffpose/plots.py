"""Figures (matplotlib, Agg backend): workspace clouds, zone heat maps."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from .report import write_atomic


def _fig():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(fig, path) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, dpi=110, format=Path(path).suffix.lstrip(".") or "png")
    import matplotlib.pyplot as plt
    plt.close(fig)
    return write_atomic(Path(path), buf.getvalue())


def plot_workspace(cloud, path, max_points: int = 60_000, title: str = "") -> Path:
    """3-D cloud plus top / front / side views, functional vs near-singular samples."""
    plt = _fig()
    g = np.random.default_rng(0)
    idx = g.permutation(len(cloud.points))[:max_points]
    P, S = cloud.points[idx], cloud.singular[idx]
    fig = plt.figure(figsize=(13, 9.5))
    ax = fig.add_subplot(2, 2, 1, projection="3d")
    for mask, col, lab in ((~S, "tab:blue", "functional"), (S, "tab:red", "near-singular")):
        ax.scatter(*P[mask].T, s=0.3, c=col, alpha=0.25, label=lab, rasterized=True)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title("TCP workspace")
    ax.legend(markerscale=20, loc="upper left")
    for k, (i, j, name) in enumerate(((0, 1, "top (x–y)"), (0, 2, "front (x–z)"), (1, 2, "side (y–z)"))):
        a = fig.add_subplot(2, 2, k + 2)
        a.scatter(P[~S, i], P[~S, j], s=0.2, c="tab:blue", alpha=0.15, rasterized=True)
        a.scatter(P[S, i], P[S, j], s=0.2, c="tab:red", alpha=0.15, rasterized=True)
        a.set_aspect("equal")
        a.set_xlabel("xyz"[i] + " [m]")
        a.set_ylabel("xyz"[j] + " [m]")
        a.set_title(name)
        a.grid(alpha=0.3)
    fig.suptitle(title or f"{len(cloud.points)} samples, {cloud.singular.mean():.0%} near-singular")
    fig.tight_layout()
    return _save(fig, path)


def plot_zone(zone, path, title: str = "") -> Path:
    """α/β heat map of the predicted deflection (or reachability) with the exact
    boundary and the dissertation's estimate overlaid."""
    plt = _fig()
    A, B = np.rad2deg(zone.alpha), np.rad2deg(zone.beta)
    fig, ax = plt.subplots(figsize=(10, 5.2))
    if zone.deflection is not None:
        im = ax.pcolormesh(A, B, (zone.deflection * 1e6).T, shading="nearest", cmap="viridis")
        fig.colorbar(im, ax=ax, label=f"predicted deflection ({zone.objective}) [µm]")
    else:
        ax.pcolormesh(A, B, zone.reachable.T.astype(float), shading="nearest", cmap="Greens", vmin=0, vmax=1.4)
    ax.pcolormesh(A, B, np.where(zone.reachable, np.nan, 1.0).T, shading="nearest", cmap="Greys", vmin=0, vmax=1.5)
    if zone.reachable.any() and not zone.reachable.all():
        ax.contour(A, B, zone.reachable.T.astype(float), levels=[0.5], colors="k", linewidths=1.5)
    if zone.thesis is not None and zone.thesis.mask.any():
        ax.contour(A, B, zone.thesis.mask.T.astype(float), levels=[0.5], colors="tab:red",
                   linewidths=1.5, linestyles="--")
        ax.plot([], [], "r--", label="dissertation estimate (eqs. 6-2…6-11)")
    ax.plot([], [], "k-", label="exact reachable boundary")
    if zone.deflection is not None and zone.reachable.any():
        i = np.nanargmin(np.where(zone.reachable, zone.deflection, np.inf))
        a, b = np.unravel_index(i, zone.reachable.shape)
        ax.plot(A[a], B[b], "w*", ms=14, mec="k", label="least deflection")
    ax.set_xlabel("α [deg] (azimuth of the tool axis)")
    ax.set_ylabel("β [deg] (elevation of the tool axis)")
    p = zone.point
    ax.set_title(title or f"dexterous zone at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) m — "
                 f"{zone.fraction:.0%} of directions reachable (grey: unreachable)")
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    return _save(fig, path)
