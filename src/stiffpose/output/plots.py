"""Figures (matplotlib, Agg backend): workspace clouds, capability maps, zone heat maps, postures,
worktable floor maps.  Big batches are summarised, never drawn one bar per hole."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from stiffpose.io.files import write_atomic


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save_figure(fig, path) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, dpi=110, format=Path(path).suffix.lstrip(".") or "png")
    import matplotlib.pyplot as plt
    plt.close(fig)
    return write_atomic(Path(path), buf.getvalue())


def plot_workspace(cloud, path, max_points: int = 60_000, title: str = "") -> Path:
    """3-D cloud plus top / front / side views, functional vs near-singular samples."""
    plt = pyplot()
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
    return save_figure(fig, path)


def plot_zone(zone, path, title: str = "") -> Path:
    """α/β heat map of the predicted deflection (or reachability) with the exact
    boundary and the dissertation's estimate overlaid."""
    plt = pyplot()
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
    frac = np.floor(zone.fraction * 1000) / 10           # rounded down: 99.96 % is not "100 %"
    where = f" in {zone.scene}" if zone.scene else " (robot alone)"
    ax.set_title(title or f"dexterous zone at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) m{where} — "
                 f"{frac:.1f} % of the sphere of directions reachable (grey: unreachable)", fontsize=9)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)


#: above this many holes the posture figure is a histogram, not one bar group per hole
MAX_BARS = 60


def _plot_posture_summary(results, path, title: str) -> Path:
    plt = pyplot()
    ok = [r for r in results if r.status.answered]
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for lab, f, col in (("fixed γ = 0 (dissertation)", lambda r: r.baselines.get("fixed_gamma"), "0.7"),
                        ("stiffpose", lambda r: r.objective, "tab:blue")):
        v = np.array([f(r) for r in ok if f(r) is not None], float) * 1e6
        if v.size:
            ax.hist(v, bins=40, alpha=0.6, label=f"{lab} (median {np.median(v):.2f} µm)", color=col)
    ax.set_xlabel("predicted deflection [µm]")
    ax.set_ylabel("holes")
    ax.set_title(title or f"{len(results)} holes ({len(results) - len(ok)} infeasible)", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_postures(results, path, title: str = "", note: str = "") -> Path:
    """Per-hole predicted deflection: planned posture vs the two baselines; ``note`` (why the bars are
    equal, when they are) printed under the chart."""
    plt = pyplot()
    if len(results) > MAX_BARS:
        return _plot_posture_summary(results, path, title)
    names = [r.hole.name or f"#{i + 1}" for i, r in enumerate(results)]
    x = np.arange(len(results))

    def vals(f):
        return np.array([np.nan if f(r) is None else f(r) * 1e6 for r in results], float)

    fig, ax = plt.subplots(figsize=(max(6, 0.6 * len(results) + 2), 4.2))
    w = 0.27
    ax.bar(x - w, vals(lambda r: r.baselines.get("fixed_gamma")), w, label="fixed γ = 0 (dissertation)", color="0.7")
    ax.bar(x, vals(lambda r: r.baselines.get("coarse_20deg")), w, label="coarse γ, 20° steps", color="0.45")
    ax.bar(x + w, vals(lambda r: r.objective), w, label="stiffpose", color="tab:blue")
    bad = [i for i, r in enumerate(results) if not r.status.answered]
    for i in bad:
        ax.text(i, 0, "infeasible", rotation=90, ha="center", va="bottom", color="tab:red")
    ax.set_xticks(x, names, rotation=45 if len(results) > 8 else 0)
    ax.set_ylabel(f"predicted deflection ({results[0].objective_name if results else ''}) [µm]")
    ax.set_title(title or "drilling postures")
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    if note:
        import textwrap
        fig.text(0.01, 0.01, "\n".join(textwrap.wrap(note, 150)), fontsize=7.5, color="0.25", va="bottom")
        fig.set_size_inches(fig.get_size_inches()[0], 5.4)
        fig.tight_layout(rect=(0, 0.14, 1, 1))
    else:
        fig.tight_layout()
    return save_figure(fig, path)


def _rect(ax, x, y, yaw, sx, sy, **kw):
    c, s = np.cos(yaw), np.sin(yaw)
    pts = np.array([[-sx / 2, -sy / 2], [sx / 2, -sy / 2], [sx / 2, sy / 2], [-sx / 2, sy / 2], [-sx / 2, -sy / 2]])
    R = np.array([[c, -s], [s, c]])
    P = pts @ R.T + [x, y]
    ax.plot(P[:, 0], P[:, 1], **kw)


def plot_placement(problem, result, path, title: str = "") -> Path:
    """Floor map of the placement objective at the best yaw, the robot, the chosen and the naive table."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 7))
    m = result.map
    if m.get("objective") is not None:
        im = ax.pcolormesh(m["x"], m["y"], (m["objective"] * 1e6).T, shading="nearest", cmap="viridis")
        at = f"yaw {np.rad2deg(m['yaw']):.0f}°"
        v = getattr(result, "variables", None)
        if v is not None and hasattr(problem, "bounds"):
            lo, hi = problem.bounds()
            at += f", top {v[3]:.2f} m" if hi[3] > lo[3] else ""
            at += (f", tilt {np.rad2deg(v[4]):.0f}°/{np.rad2deg(v[5]):.0f}°" if np.any(hi[4:] > lo[4:]) else "")
        fig.colorbar(im, ax=ax, label=f"{problem.objective} predicted hole deflection [µm] (blank: infeasible)")
        title = (title + "\n" if title else "") + f"map: the table centre moved, {at}"
    th = np.linspace(0, 2 * np.pi, 200)
    base = [m for m in problem.scenario.robot.meshes if m.body == 0]
    if base:
        from scipy.spatial import ConvexHull
        from stiffpose.collision.geometry import load_mesh
        v = np.asarray(load_mesh(str(base[0].path)).vertices)
        T = problem.scenario.robot.chain.T_base @ base[0].T_body_mesh
        xy = (v @ T[:3, :3].T + T[:3, 3])[:, :2]
        hv = xy[ConvexHull(xy).vertices]
        ax.fill(hv[:, 0], hv[:, 1], color="0.3", label="robot base")
    o = problem.scenario.robot.opw
    if o is not None:
        reach = o.a1 + o.c2 + np.hypot(o.c3, o.a2)
        ax.plot(reach * np.cos(th), reach * np.sin(th), "k:", lw=1, label="wrist-centre reach")
    for s in problem.scenario.obstacles:
        if s.size is not None and s.T[2, 3] - s.size[2] / 2 > 0.01:
            yaw = np.arctan2(s.T[1, 0], s.T[0, 0])
            _rect(ax, s.T[0, 3], s.T[1, 3], yaw, s.size[0], s.size[1], color="tab:red", lw=2)
    sx, sy = problem.size[:2]
    if result.naive.get("pose"):
        nv = result.naive["pose"]
        _rect(ax, nv["x_m"], nv["y_m"], np.deg2rad(nv["yaw_deg"]), sx, sy, color="w", ls="--", lw=1.5,
              label="naive table")
    if result.pose is not None:
        x, y, yaw = result.pose
        _rect(ax, x, y, yaw, sx, sy, color="tab:orange", lw=2.5, label="chosen table")
        if getattr(problem, "part", None) is not None:
            _rect(ax, x, y, yaw, problem.part[0], problem.part[1], color="tab:orange", lw=1, ls=":",
                  label="part on the fixture")
        W = np.array([h.hole.point for h in result.holes])
        ax.plot(W[:, 0], W[:, 1], "o", color="tab:orange", ms=4)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_xlim(min(-0.4, problem.x[0] - 0.5), problem.x[1] + 0.5)
    ax.set_ylim(problem.y[0] - 0.5, problem.y[1] + 0.5)
    ax.plot(0, 0, "w+", ms=10)
    ax.legend(loc="lower left", fontsize=8, facecolor="0.85")
    ax.set_title(title or "worktable placement")
    fig.tight_layout()
    return save_figure(fig, path)


def plot_capability(cmap, path, title: str = "") -> Path:
    """Capability map: the best reachable fraction of tool directions over each vertical column
    (top view) and over each x–z column (side view)."""
    plt = pyplot()
    c, f, h = cmap.centres, cmap.fraction, cmap.voxel
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.8))
    for ax, (i, j), lab in zip(axes, ((0, 1), (0, 2)), ("top view: x, y [m]", "side view: x, z [m]")):
        lo = c[:, [i, j]].min(axis=0)
        keys = np.round((c[:, [i, j]] - lo) / h).astype(int)          # voxel indices, not rounded coordinates
        uk, inv = np.unique(keys, axis=0, return_inverse=True)
        best = np.zeros(len(uk))
        np.maximum.at(best, inv.ravel(), f)
        sc = ax.scatter(lo[0] + uk[:, 0] * h, lo[1] + uk[:, 1] * h, c=100 * best, s=12, marker="s", cmap="viridis", vmin=0, vmax=100)
        ax.set_aspect("equal")
        ax.set_title(lab, fontsize=9)
        ax.grid(alpha=0.3)
    fig.colorbar(sc, ax=axes, label="reachable tool directions [%] (best over the hidden axis)")
    fig.suptitle(title or f"capability map, {h * 100:.0f} cm voxels, {len(cmap.directions)} directions", fontsize=10)
    return save_figure(fig, path)
