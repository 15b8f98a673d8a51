"""The ``stiffpose`` command (typer).

Exit status: 0 answered; 1 no feasible answer (which target, why); 2 bad input
(which argument / file / field, what was expected).  A user's mistake never
prints a traceback.
"""

from __future__ import annotations

import functools
import sys
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from stiffpose import frames
from stiffpose.io import files as report
from stiffpose.errors import InfeasibleError, InputError, StiffposeError
from stiffpose.kinematics import BRANCH_NAMES

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Posture planning for stiff robot drilling (VJM stiffness model).")
out = Console(markup=False, width=None if sys.stdout.isatty() else 150)
err = Console(stderr=True)

def _version(value: bool):
    if value:
        from stiffpose import __version__
        typer.echo(f"stiffpose {__version__}")
        raise typer.Exit()


@app.callback()
def _root(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                       help="Print the version and exit.")):
    """Posture planning for stiff robot drilling (VJM stiffness model)."""


JSON = typer.Option(False, "--json", help="Print one JSON object on stdout instead of tables.")
OUT = typer.Option(None, "--out", help="Folder for result files (written atomically).")
ROBOT = typer.Option("fanuc_m10ia", "--robot", help="Bundled robot name, robot .toml or .urdf path.")
DEG = typer.Option(False, "--deg", help="Angles in degrees (input and output).")
QARG = typer.Argument(..., help="Joint angles q1,…,q6 (URDF convention).")
TOOL_XYZ = typer.Option(None, help="TCP position in tool0 [m], x,y,z.")
TOOL_RPY = typer.Option(None, help="TCP roll,pitch,yaw in tool0 (degrees with --deg).")


def guarded(fn):
    """Map the package's errors to exit codes 2 (bad input) and 1 (infeasible)."""
    @functools.wraps(fn)
    def wrapper(*a, **kw):
        try:
            return fn(*a, **kw)
        except InputError as exc:
            err.print(f"[bold red]error:[/] {escape(str(exc))}", markup=True, highlight=False, soft_wrap=True)
            raise typer.Exit(2)
        except InfeasibleError as exc:
            err.print(f"[bold yellow]infeasible:[/] {escape(str(exc))}", markup=True, highlight=False,
                      soft_wrap=True)
            raise typer.Exit(1)
        except StiffposeError as exc:
            err.print(f"[bold red]error:[/] {escape(str(exc))}", markup=True, highlight=False, soft_wrap=True)
            raise typer.Exit(1)
    return wrapper


def parse_vec(text: str, n: int, name: str) -> np.ndarray:
    """``"1,2,3"`` → array of ``n`` finite numbers; errors name the option."""
    parts = [p for p in str(text).replace(" ", "").split(",") if p != ""]
    try:
        v = np.array([float(p) for p in parts])
    except ValueError:
        raise InputError(f"{name}: expected {n} comma-separated numbers, got {text!r}") from None
    if v.shape != (n,):
        raise InputError(f"{name}: expected {n} comma-separated numbers, got {len(v)} in {text!r}")
    if not np.all(np.isfinite(v)):
        raise InputError(f"{name}: expected finite numbers, got {text!r}")
    return v


def _robot(name: str, tool_xyz: Optional[str], tool_rpy: Optional[str], deg: bool):
    from stiffpose.robot import load_robot
    r = load_robot(name)
    if tool_xyz or tool_rpy:
        xyz = parse_vec(tool_xyz or "0,0,0", 3, "--tool-xyz")
        rpy = parse_vec(tool_rpy or "0,0,0", 3, "--tool-rpy")
        r = r.with_tool(frames.xyz_rpy_to_transform(xyz, np.deg2rad(rpy) if deg else rpy))
    return r


def _robot_q(name, tool_xyz, tool_rpy, deg, q):
    """The robot (with its tool) and the joint vector of a command, in SI."""
    r = _robot(name, tool_xyz, tool_rpy, deg)
    qv = parse_vec(q, r.n, "q")
    return r, (np.deg2rad(qv) if deg else qv)


def _emit(result: dict, as_json: bool, outdir: Optional[Path], name: str = "result.json"):
    text = report.dumps(result)
    if outdir is not None:
        report.write_atomic(Path(outdir) / name, text + "\n")
    if as_json:
        sys.stdout.write(text + "\n")


def _pose_table(T: np.ndarray, deg: bool, title: str) -> Table:
    u = "deg" if deg else "rad"
    f = np.rad2deg if deg else (lambda x: x)
    t = Table(title=title)
    for c in ("x [m]", "y [m]", "z [m]", f"roll [{u}]", f"pitch [{u}]", f"yaw [{u}]",
              f"α [{u}]", f"β [{u}]", f"γ [{u}]"):
        t.add_column(c, justify="right")
    rpy = f(frames.matrix_to_rpy(T[:3, :3]))
    abg = f(frames.matrix_to_abg(T[:3, :3]))
    t.add_row(*[f"{v:.6f}" for v in T[:3, 3]], *[f"{v:.4f}" for v in rpy], *[f"{v:.4f}" for v in abg])
    return t


@app.command()
@guarded
def fk(q: str = QARG,
       robot: str = ROBOT, deg: bool = DEG,
       tool_xyz: Optional[str] = TOOL_XYZ, tool_rpy: Optional[str] = TOOL_RPY,
       json: bool = JSON, out_dir: Optional[Path] = OUT):
    """Forward kinematics: the TCP pose in world for joint angles q."""
    r, qv = _robot_q(robot, tool_xyz, tool_rpy, deg, q)
    T = r.fk(qv)
    f = np.rad2deg if deg else (lambda x: x)
    res = {"robot": r.name, "q": f(qv), "T_world_tcp": T, "xyz": T[:3, 3],
           "rpy": f(frames.matrix_to_rpy(T[:3, :3])), "abg": f(frames.matrix_to_abg(T[:3, :3])),
           "angle_unit": "deg" if deg else "rad"}
    _emit(res, json, out_dir)
    if not json:
        out.print(_pose_table(T, deg, f"{r.name}: TCP in world"))


@app.command()
@guarded
def ik(xyz: str = typer.Argument(..., help="TCP position x,y,z in world [m]."),
       rpy: Optional[str] = typer.Option(None, help="TCP orientation roll,pitch,yaw (URDF)."),
       abg: Optional[str] = typer.Option(None, help="Tool direction α,β and roll γ (docs/method.md §5)."),
       robot: str = ROBOT, deg: bool = DEG,
       tool_xyz: Optional[str] = TOOL_XYZ, tool_rpy: Optional[str] = TOOL_RPY,
       json: bool = JSON, out_dir: Optional[Path] = OUT):
    """Inverse kinematics: every solution inside the joint limits (all branches and windings)."""
    r = _robot(robot, tool_xyz, tool_rpy, deg)
    p = parse_vec(xyz, 3, "xyz")
    if rpy and abg:
        raise InputError("--rpy and --abg: give one orientation, not both")
    ang = parse_vec(rpy or abg or "0,0,0", 3, "--rpy" if rpy or not abg else "--abg")
    ang = np.deg2rad(ang) if deg else ang
    R = frames.abg_to_matrix(*ang) if abg else frames.rpy_to_matrix(ang)
    T = frames.transform(R, p)
    sols = r.ik(T)
    f = np.rad2deg if deg else (lambda x: x)
    res_err = frames.pose_error(T, r.fk(sols.q)) if len(sols) else np.zeros((0, 6))
    res = {"robot": r.name, "T_world_tcp": T, "count": len(sols), "complete": sols.complete,
           "solver": sols.solver, "q": f(sols.q), "branch": sols.branch,
           "branch_name": sols.branch_names(), "angle_unit": "deg" if deg else "rad",
           "status": "ok" if len(sols) else "unreachable"}
    _emit(res, json, out_dir)
    if not json:
        u = "deg" if deg else "rad"
        t = Table(title=f"{r.name}: {len(sols)} IK solutions ({sols.solver}"
                        f"{'' if sols.complete else ', not guaranteed complete'})")
        t.add_column("#", justify="right")
        t.add_column("branch", no_wrap=True)
        for j in range(r.n):
            t.add_column(f"q{j + 1} [{u}]", justify="right", no_wrap=True)
        t.add_column("FK err [m]", justify="right", no_wrap=True)
        for i in range(len(sols)):
            t.add_row(str(i + 1), sols.branch_names()[i], *[f"{v:.3f}" for v in f(sols.q[i])],
                      f"{np.abs(res_err[i, :3]).max():.1e}")
        out.print(t)
    if not len(sols):
        raise InfeasibleError(f"pose at {p.tolist()} is out of reach within the joint limits")


@app.command()
@guarded
def solve(problem: Path = typer.Argument(..., help="A problem file, problems/<name>.toml."),
          json: bool = JSON, out_dir: Optional[Path] = OUT):
    """Run any problem file (kind = posture | placement | kinematics | identification | zone | workspace).

    Posture and placement problems write result.json and a figure to --out (default out/<problem name>/).
    """
    from stiffpose.problems import legacy as pb
    doc = pb.load_problem(problem)
    if doc["kind"] == "kinematics":
        res = pb.solve_kinematics(doc)
        _emit(res, json, out_dir)
        if not json:
            t = Table(title=f"{problem}: FK/IK round trip, {res['robot']}")
            for c in ("target", "x [m]", "y [m]", "z [m]", "IK sols", "arm branches",
                      "FK err [m]", "FK err [rad]"):
                t.add_column(c)
            for o in res["targets"]:
                arms = sorted({b.rsplit("/", 1)[0] for b in o["branches"]},
                              key=lambda a: BRANCH_NAMES.index(a + "/noflip"))
                t.add_row(o["name"], *[f"{v:.3f}" for v in o["T_world_tcp"][:3, 3]], str(o["count"]),
                          " ".join(arms), f"{o['max_position_error_m']:.0e}",
                          f"{o['max_rotation_error_rad']:.0e}")
            out.print(t)
        bad = [o["name"] for o in res["targets"] if not o["count"]]
        if bad:
            raise InfeasibleError(f"{problem}: unreachable targets: {', '.join(bad)}")
    elif doc["kind"] == "zone":
        res = pb.solve_zone(doc)
        zones = res.pop("zones")
        res["zones"] = [z.to_dict() for z in zones]
        if out_dir is not None:
            from stiffpose.output.plots import plot_zone
            for i, z in enumerate(zones):
                plot_zone(z, Path(out_dir) / f"zone_{i + 1}.png")
        _emit(res, json, out_dir)
        if not json:
            t = Table(title=f"{problem}: exact dexterous zones, {res['robot']}")
            for c in ("point [m]", "reachable", "dissertation estimate", "exact inside estimate",
                      "least deflection [µm]", "at α, β [deg]"):
                t.add_column(c, justify="right")
            for z, d in zip(zones, res["zones"]):
                b = d.get("best", {})
                t.add_row(", ".join(f"{v:.2f}" for v in z.point), f"{z.fraction:.1%}",
                          f"{d['thesis']['fraction']:.1%}" if z.thesis else "–",
                          f"{d['thesis']['exact_fraction_inside_thesis']:.0%}" if z.thesis and z.thesis.mask.any() else "–",
                          f"{b['deflection_m'] * 1e6:.2f}" if b else "–",
                          f"{b['alpha_deg']:.0f}, {b['beta_deg']:.0f}" if b else "–")
            out.print(t)
    elif doc["kind"] == "posture":
        from stiffpose.planning.posture import plan_postures
        scene, holes, opts = pb.load_posture_problem(doc)
        results = plan_postures(scene, holes, progress=not json, **opts)
        outd = out_dir if out_dir is not None else Path("out") / Path(problem).stem
        _posture_output(results, json, outd, f"{Path(problem).name}: {scene.name}", figure=True)
    elif doc["kind"] == "placement":
        from stiffpose.planning.placement import load_placement
        outd = out_dir if out_dir is not None else Path("out") / Path(problem).stem
        _placement_run(load_placement(doc), json, outd, outd / "floor.png", None)
    elif doc["kind"] == "workspace":
        res = pb.solve_workspace(doc)
        cloud = res.pop("cloud")
        res.update(cloud.to_dict())
        if out_dir is not None:
            from stiffpose.output.plots import plot_workspace
            res["plot"] = plot_workspace(cloud, Path(out_dir) / "workspace.png")
        _emit(res, json, out_dir)
        if not json:
            out.print(f"{res['robot']}: {res['samples']} samples, {res['singular_fraction']:.1%} near-singular, "
                      f"bbox {np.round(res['bbox_min'], 3).tolist()} … {np.round(res['bbox_max'], 3).tolist()} m")
    else:
        from stiffpose.problems.identification import solve_identification
        solve_identification(doc, json, out_dir)


@app.command()
@guarded
def simulate(robot: str = ROBOT, grid: str = typer.Option("thesis", help="Test grid: thesis (125 points)."),
             noise: str = typer.Option("thesis", help="thesis | tracker | none"),
             wrench: str = typer.Option("0,0,-60,0,0,0", help="Load on the tool Fx,Fy,Fz,Mx,My,Mz [N, N·m]."),
             seed: int = typer.Option(0, help="Random seed."),
             output: Path = typer.Option(..., "-o", "--output", help="Measurement CSV to write."),
             json: bool = JSON):
    """Synthetic measurements of the dissertation's rig (VJM model plus its noise)."""
    from stiffpose.identification import simulate_measurements, thesis_postures, write_measurements
    from stiffpose.robot import load_robot
    r = load_robot(robot)
    if grid != "thesis":
        raise InputError(f"--grid: expected 'thesis', got {grid!r}")
    m = simulate_measurements(r, thesis_postures(r), parse_vec(wrench, 6, "--wrench"), noise=noise, rng=seed)
    write_measurements(m, output)
    res = {"robot": r.name, "rows": m.m, "file": output}
    if json:
        _emit(res, True, None)
    else:
        out.print(f"wrote {m.m} measurements to {output}")


@app.command()
@guarded
def identify(data: Path = typer.Argument(..., help="Measurement CSV."), robot: str = ROBOT,
             method: str = typer.Option("all", help="mp | wls | bounded | ridge | all"),
             json: bool = JSON, out_dir: Optional[Path] = OUT):
    """Identify joint stiffness from measurements; compare the estimators."""
    from stiffpose.identification import read_measurements
    from stiffpose.problems.identification import missing, results_table, run_methods
    from stiffpose.robot import load_robot
    r = load_robot(robot)
    meas = read_measurements(data, r.n)
    results = run_methods(meas, r, method)
    gaps = missing(results, r)
    _emit({"robot": r.name, "data": data, "results": [x.to_dict() for x in results], "missing": gaps},
          json, out_dir)
    if not json:
        out.print(results_table(results, r, f"{data}: {meas.m} measurements"))
        for line in gaps:
            out.print(f"[yellow]{escape(line)}[/yellow]")
    if not any(x.identifiable.any() for x in results):
        raise InfeasibleError(f"{data}: no joint is identifiable from these {meas.m} measurements"
                              + (f" ({gaps[0]})" if gaps else ""))


@app.command()
@guarded
def deflection(q: str = QARG,
               wrench: str = typer.Option(..., help="Load on the tool Fx,Fy,Fz,Mx,My,Mz [N, N·m], world axes."),
               robot: str = ROBOT, deg: bool = DEG,
               complementary: bool = typer.Option(False, help="Include the load-dependent K_X."),
               tool_xyz: Optional[str] = TOOL_XYZ, tool_rpy: Optional[str] = TOOL_RPY,
               json: bool = JSON, out_dir: Optional[Path] = OUT):
    """Predicted TCP deflection (VJM model) of a posture under a load."""
    from stiffpose.analysis.stiffness import deflection as _defl
    r, qv = _robot_q(robot, tool_xyz, tool_rpy, deg, q)
    w = parse_vec(wrench, 6, "--wrench")
    dt = _defl(r, qv, w, complementary=complementary)
    res = {"robot": r.name, "q": qv, "wrench": w, "deflection": dt, "translation_norm_m": float(np.linalg.norm(dt[:3])),
           "complementary": complementary, "stiffness_source": r.stiffness_source}
    _emit(res, json, out_dir)
    if not json:
        t = _kv_table(f"{r.name}: predicted deflection ({'with' if complementary else 'without'} K_X)")
        for k, lab in enumerate(("dx", "dy", "dz")):
            t.add_row(f"{lab} [µm]", f"{dt[k] * 1e6:.3f}")
        for k, lab in enumerate(("rx", "ry", "rz")):
            t.add_row(f"{lab} [µrad]", f"{dt[3 + k] * 1e6:.3f}")
        t.add_row("‖δp‖ [µm]", f"{np.linalg.norm(dt[:3]) * 1e6:.3f}")
        out.print(t)


def _kv_table(title: str) -> Table:
    """A two-column quantity / value table."""
    t = Table(title=title)
    t.add_column("quantity")
    t.add_column("value", justify="right")
    return t


@app.command()
@guarded
def workspace(robot: str = ROBOT, samples: int = typer.Option(100_000, help="Joint-space samples."),
              method: str = typer.Option("random", help="random | grid (n steps per joint)"),
              seed: int = typer.Option(0, help="Random seed."),
              plot: Optional[Path] = typer.Option(None, help="Figure to write (PNG)."),
              capability: Optional[Path] = typer.Option(None, help="Also compute the capability map and "
                                                                   "save it here (.npz)."),
              voxel: float = typer.Option(0.05, help="Capability-map voxel size [m]."),
              directions: int = typer.Option(50, help="Capability-map tool directions per voxel."),
              json: bool = JSON, out_dir: Optional[Path] = OUT):
    """Workspace cloud: reachable vs near-singular samples (3-D and top/front/side views)."""
    from stiffpose.robot import load_robot
    from stiffpose.analysis.workspace import capability_map, workspace_cloud
    r = load_robot(robot)
    c = workspace_cloud(r, samples, method, rng=seed)
    res = {"robot": r.name, **c.to_dict()}
    if capability is not None:
        cm = capability_map(r, voxel=voxel, directions=directions, progress=not json)
        res["capability"] = {**cm.to_dict(), "file": cm.save(capability)}
    if plot:
        from stiffpose.output.plots import plot_workspace
        res["plot"] = plot_workspace(c, plot, title=f"{r.name}: {len(c.points)} samples")
    _emit(res, json, out_dir)
    if not json:
        t = _kv_table(f"{r.name}: workspace, {len(c.points)} samples ({method})")
        t.add_row("near-singular fraction", f"{c.singular.mean():.1%}")
        for k, lab in ((0, "x"), (1, "y"), (2, "z")):
            t.add_row(f"{lab} range [m]", f"{c.points[:, k].min():.3f} … {c.points[:, k].max():.3f}")
        t.add_row("max distance from base origin [m]", f"{np.linalg.norm(c.points, axis=1).max():.3f}")
        out.print(t)


@app.command()
@guarded
def zone(point: str = typer.Option(..., help="Point x,y,z in world [m]."), robot: str = ROBOT,
         wrench: Optional[str] = typer.Option(None, help="Load in tool axes Fx,Fy,Fz,Mx,My,Mz [N, N·m], "
                                                         "e.g. 0,0,-250,0,0,-3 for drilling."),
         step: float = typer.Option(5.0, help="Grid step [deg]."),
         objective: str = typer.Option("norm", help="norm | lateral | worst_case"),
         tool_xyz: Optional[str] = TOOL_XYZ, tool_rpy: Optional[str] = TOOL_RPY,
         plot: Optional[Path] = typer.Option(None, help="Figure to write (PNG)."),
         scenario: Optional[Path] = typer.Option(None, help="A cell file: its robot, tool, margins, and "
                                                             "collisions (self, floor, obstacles) count too."),
         json: bool = JSON, out_dir: Optional[Path] = OUT):
    """Exact α/β dexterous zone at a point (all branches, limits, singularity margins[, collisions])."""
    from stiffpose.analysis.zone import dexterous_zone
    r = _robot(robot, tool_xyz, tool_rpy, False)
    p = parse_vec(point, 3, "--point")
    w = parse_vec(wrench, 6, "--wrench") if wrench else None
    if scenario is not None:
        from stiffpose.scenario import load_scenario
        sc = load_scenario(scenario)
        r = sc.robot
        with out.status(f"dexterous zone at {p.tolist()} with the collisions of {sc.name}…"):
            z = dexterous_zone(sc, p, step, w, objective=objective)
    else:
        z = dexterous_zone(r, p, step, w, objective=objective)
    res = {"robot": r.name, **z.to_dict()}
    if plot:
        from stiffpose.output.plots import plot_zone
        res["plot"] = plot_zone(z, plot)
    _emit(res, json, out_dir)
    if not json:
        t = _kv_table(f"{r.name}: dexterous zone at {p.tolist()} m ({step:g}° grid)")
        t.add_row("reachable directions", f"{np.floor(z.fraction * 1000) / 10:.1f} % of the sphere "
                                          f"({z.reachable.sum()} of {z.reachable.size} cells)")
        t.add_row("collisions", f"checked in {z.scene}" if z.scene else "not checked (robot alone)")
        if z.thesis is not None:
            t.add_row("dissertation estimate covers", f"{res['thesis']['fraction']:.1%} of the sphere")
            t.add_row("β range of the estimate [deg]", " … ".join(f"{v:.1f}" for v in np.rad2deg(z.thesis.beta_range)))
        d = res.get("best")
        if d:
            t.add_row("least deflection [µm]", f"{d['deflection_m'] * 1e6:.2f}")
            t.add_row("at α, β, γ [deg]", f"{d['alpha_deg']:.1f}, {d['beta_deg']:.1f}, {d['gamma_deg']:.1f}")
            t.add_row("worst reachable deflection [µm]", f"{np.nanmax(z.deflection) * 1e6:.2f}")
        out.print(t)
    if not z.reachable.any():
        raise InfeasibleError(f"point {p.tolist()}: no tool direction is reachable within the joint "
                              f"limits and singularity margins")


def _posture_table(results, title: str) -> Table:
    t = Table(title=title)
    for c, j in (("hole", "left"), ("status", "left"), ("branch", "left"), ("γ [deg]", "right"),
                 ("q [deg]", "left"), ("deflection [µm]", "right"), ("vs fixed γ", "right"),
                 ("vs 20° search", "right"), ("clearance [mm]", "right"), ("closest pair", "left")):
        t.add_column(c, justify=j)

    def pct(g):
        return "–" if g is None else f"{100 * g + 0.0:+.1f} %" if abs(g) >= 5e-4 else "0.0 %"

    for r in results:
        if r.status != "optimal":
            t.add_row(r.hole.name, "infeasible", r.reason, "", "", "", "", "", "", "")
            continue
        t.add_row(r.hole.name, "optimal", r.branch_name, f"{np.rad2deg(r.gamma) + 0.0:.1f}",
                  " ".join(f"{v:.0f}" for v in np.rad2deg(r.q) + 0.0), f"{r.objective * 1e6:.2f}",
                  pct(r.gain("fixed_gamma")), pct(r.gain("coarse_20deg")), f"{r.clearance * 1e3:.1f}",
                  " ↔ ".join(r.closest))
    t.caption = "vs …: reduction of the predicted deflection against that baseline"
    return t


def _posture_output(results, as_json, out_dir, title, figure: bool):
    res = {"kind": "posture", "holes": [r.to_dict() for r in results],
           "status": "ok" if all(r.status == "optimal" for r in results) else "infeasible"}
    if out_dir is not None and figure:
        from stiffpose.output.plots import plot_postures
        res["figure"] = plot_postures(results, Path(out_dir) / "postures.png", title=title)
    _emit(res, as_json, out_dir)
    if not as_json:
        out.print(_posture_table(results, title))
        if out_dir is not None:
            out.print(f"wrote {Path(out_dir) / 'result.json'}" + (f" and {res['figure']}" if figure else ""))
    bad = [f"{r.hole.name or 'hole'}: {r.reason}" for r in results if r.status != "optimal"]
    if bad:
        raise InfeasibleError("no feasible posture for " + "; ".join(bad))


@app.command()
@guarded
def posture(hole: Optional[str] = typer.Option(None, help="Hole point x,y,z in world [m]."),
            holes: Optional[Path] = typer.Option(None, help="Or a hole list CSV: name, x, y, z[, nx, ny, nz]"
                                                            "[, thrust, torque]."),
            scenario: Optional[Path] = typer.Option(None, help="Cell file (default: the bundled drilling cell)."),
            axis: Optional[str] = typer.Option(None, help="Drilling axis nx,ny,nz (into the material); "
                                                          "omit to let the planner choose."),
            thrust: float = typer.Option(250.0, help="Thrust [N]."),
            torque: float = typer.Option(0.0, help="Drilling torque [N·m]."),
            objective: str = typer.Option("norm", help="norm | lateral | worst_case"),
            tilt: float = typer.Option(0.0, help="Tilt tolerance cone around the axis [deg]."),
            json: bool = JSON, out_dir: Optional[Path] = OUT):
    """Plan the least-deflection drilling posture for one hole."""
    from stiffpose.planning.posture import Hole, plan_posture
    from stiffpose.robot import data_root
    from stiffpose.scenario import load_scenario
    from stiffpose.planning.holes import read_holes
    from stiffpose.planning.posture import plan_postures
    if (hole is None) == (holes is None):
        raise InputError("--hole / --holes: give one hole point (--hole x,y,z) or a hole CSV (--holes FILE)")
    sc = load_scenario(scenario or data_root() / "scenarios/cells/m10ia_drilling_cell.toml")
    if holes is not None:
        hl = read_holes(holes, {"thrust": thrust, "torque": torque,
                                **({"axis": parse_vec(axis, 3, "--axis")} if axis else {})})
        rs = plan_postures(sc, hl, objective=objective, tilt_deg=tilt, progress=not json)
        _posture_output(rs, json, out_dir, f"{sc.name}: postures for {holes}", figure=out_dir is not None)
        return
    h = Hole(parse_vec(hole, 3, "--hole"), parse_vec(axis, 3, "--axis") if axis else None,
             thrust=thrust, torque=torque, name="hole")
    r = plan_posture(sc, h, objective=objective, tilt_deg=tilt)
    _posture_output([r], json, out_dir, f"{sc.name}: posture for {h.point.tolist()}", figure=False)


def _placement_run(problem_obj, as_json, out_dir, plot, workers):
    from stiffpose.planning.placement import place_worktable
    r = place_worktable(problem_obj, progress=not as_json, workers=workers)
    res = {"kind": "placement", **r.to_dict()}
    if plot is not None and r.status == "optimal":
        from stiffpose.output.plots import plot_placement
        res["plot"] = plot_placement(problem_obj, r, plot, title=f"{problem_obj.name}: worktable placement")
    _emit(res, as_json, out_dir)
    if not as_json:
        if r.status == "optimal":
            x, y, yaw = r.pose
            nv = r.naive.get("objective_m")
            gain = "" if not nv else f" ({100 * (1 - r.objective / nv):.1f} % less than the naive placement)"
            out.print(f"table centre at x = {x:.3f} m, y = {y:.3f} m, yaw = {np.rad2deg(yaw):.1f}°; "
                      f"{problem_obj.objective} predicted deflection {r.objective * 1e6:.2f} µm{gain}; "
                      f"{r.evaluations} placements evaluated")
            out.print(_posture_table(list(r.holes), f"{problem_obj.name}: hole postures at the chosen placement"))
    if r.status != "optimal":
        raise InfeasibleError(f"{problem_obj.source}: {r.reason}")


@app.command()
@guarded
def place(problem: Path = typer.Argument(..., help="A placement problem file."),
          plot: Optional[Path] = typer.Option(None, help="Floor heat map to write (PNG)."),
          workers: Optional[int] = typer.Option(None, help="Worker processes (default: all cores)."),
          json: bool = JSON, out_dir: Optional[Path] = OUT):
    """Place the worktable so the whole hole pattern is drilled with the least predicted deflection."""
    from stiffpose.planning.placement import load_placement
    from stiffpose.problems import legacy as pb
    doc = pb.load_problem(problem)
    if doc["kind"] != "placement":
        raise InputError(f"{problem}: kind: expected 'placement' for stiffpose place, got {doc['kind']!r}")
    _placement_run(load_placement(doc), json, out_dir, plot, workers)


def main():  # pragma: no cover - entry point
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
