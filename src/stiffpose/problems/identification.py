"""CLI glue for identification: tables and problem files."""

from __future__ import annotations


import numpy as np
from rich.table import Table

from stiffpose.errors import InputError
from stiffpose.io.tomlfile import numbers
from stiffpose.identification.estimators import METHODS, identify
from stiffpose.identification.simulate import simulate_measurements, thesis_postures


def results_table(results, robot, title) -> Table:
    t = Table(title=title)
    t.add_column("method")
    for j in robot.joint_names:
        t.add_column(f"{j} k [MN·m/rad] (95 % CI)", justify="right")
    t.add_column("cond", justify="right")
    t.add_column("resid", justify="right")
    for r in results:
        cells = []
        for j in range(robot.n):
            k, (lo, hi) = r.stiffness[j] / 1e6, r.ci[j] / 1e6
            mark = "" if r.identifiable[j] else " ✗"
            cells.append(f"{k:.4g} [{lo:.3g}, {hi:.3g}]{mark}")
        t.add_row(r.method, *cells, f"{r.condition_number:.2e}", f"{r.residual_rms:.3g}")
    t.caption = ("✗ = not identifiable from these data: unseen (in the null space of B; no estimate, nan) or its "
                 "95 % half-interval over 50 % of the prior")
    return t


def missing(results, robot) -> list[str]:
    """What the data cannot tell, in words (empty when every joint is identified).

    One line per distinct note of the estimators (rank, noise degrees of
    freedom), then which joints no method identifies and what would excite them.
    """
    lines = []
    for r in results:
        for t in r.notes:
            if (t.startswith("rank") or t.startswith("no residual")) and t not in lines:
                lines.append(t)
    none = np.ones(robot.n, bool)
    for r in results:
        none &= ~r.identifiable
    if none.any():
        names = ", ".join(robot.joint_names[j] for j in np.flatnonzero(none))
        lines.append(f"not identifiable by any method: {names} — add measurements whose loads put a torque "
                     f"on these joints' axes (forces off their axes, or an applied torque: with the TCP on the "
                     f"J6 axis only a torque about the tool axis excites J6)")
    return lines


def run_methods(meas, robot, method: str):
    methods = METHODS if method == "all" else (method,)
    if method != "all" and method not in METHODS:
        raise InputError(f"--method: expected one of {', '.join(METHODS)} or all, got {method!r}")
    return [identify(meas, robot, m) for m in methods]


def solve_identification(doc: dict, as_json: bool, outdir):
    """``kind = "identification"``: simulate the described rig, identify with each method."""
    from stiffpose import cli
    from stiffpose.problems.legacy import _robot_of
    where = str(doc["_path"])
    robot = _robot_of(doc, where)
    grid = doc.get("grid", "thesis")
    if grid != "thesis":
        raise InputError(f"{where}: grid: expected 'thesis', got {grid!r}")
    q = thesis_postures(robot)
    w = numbers(doc, "wrench", where, 6)
    k_true = numbers(doc, "k_true", where, robot.n) if "k_true" in doc else None
    seed = doc.get("seed", 0)
    meas = simulate_measurements(robot, q, w, k_true=k_true, noise=doc.get("noise", "thesis"), rng=seed)
    results = run_methods(meas, robot, doc.get("method", "all"))
    gaps = missing(results, robot)
    res = {"kind": "identification", "robot": robot.name, "k_true": k_true,
           "results": [r.to_dict() for r in results], "missing": gaps}
    cli._emit(res, as_json, outdir)
    if not as_json:
        cli.out.print(results_table(results, robot, f"{where}: identification"))
        for line in gaps:
            cli.out.print(line, markup=False, style="yellow")
