"""Every number the README and docs state about results, recomputed in one place.

    python benchmarks/pinned.py            # compare with tests/pinned.json (what the tests do)
    python benchmarks/pinned.py --write    # regenerate tests/pinned.json after an intended change

Each figure has a tolerance and the text it is printed as in a document; ``tests/test_pinned.py``
recomputes every group, compares it with ``tests/pinned.json`` and checks that the document still
prints it.  Speed figures are not pinned (they are measured by the other benchmarks).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

import stiffpose as sp
from stiffpose.robot import data_root

sys.path.insert(0, str(Path(__file__).resolve().parent))
import runs  # noqa: E402  (benchmarks/runs.py: the bundled problems' answers, once per process)

ROOT = Path(__file__).resolve().parents[1]
PINNED = ROOT / "tests" / "pinned.json"
K_TRUE = np.array([13.212, 6.490, 6.436, 0.018, 0.039, 0.0300]) * 1e6


def _um(v):
    return f"{v * 1e6:.2f} µm"


def _pct0(v):
    return f"{100 * v:.0f} %"


# --------------------------------------------------------------------------- groups
def drill_posture():
    """The README's main job: every hole's predicted deflection and branch."""
    out = {}
    for r in runs.solved("drill_posture").results:
        out[f"{r.hole.name} deflection"] = (r.objective, 1e-6, "docs/posture.md", f"{r.objective * 1e6:.2f}")
        out[f"{r.hole.name} branch"] = (r.branch_name, None, "docs/posture.md", r.branch_name)
    return out


def tilt_cone():
    cell = sp.load_scenario(data_root() / "scenarios/cells/m10ia_drilling_cell.toml")
    h = sp.Hole([0.95, -0.2, 0.55], [0, 0, -1], thrust=250.0, torque=3.0)
    base = sp.plan_posture(cell, h, baselines=False).objective
    out = {}
    for t in (5.0, 15.0):
        g = 1 - sp.plan_posture(cell, h, tilt_deg=t, baselines=False).objective / base
        out[f"tilt {t:.0f} deg gain"] = (g, 1e-3, "docs/posture.md", f"{t:.0f}° cone saves {100 * g:.1f} %")
    return out


def placement():
    r = runs.placed("worktable_placement")
    x, y, yaw = r.pose
    nv = r.naive["objective_m"]
    return {
        "x": (x, 1e-6, "docs/placement.md", f"x = {x:.3f} m"),
        "y": (y, 1e-6, "docs/placement.md", f"y = {y:.3f} m"),
        "yaw deg": (float(np.rad2deg(yaw)), 1e-6, "docs/placement.md", f"yaw = {np.rad2deg(yaw):.1f}°".replace("-", "−")),
        "objective": (r.objective, 1e-6, "docs/placement.md", _um(r.objective)),
        "naive": (nv, 1e-6, "docs/placement.md", _um(nv)),
        "gain vs naive": (1 - r.objective / nv, 1e-4, "docs/placement.md", f"{100 * (1 - r.objective / nv):.1f} %"),
    }


def zones():
    from stiffpose.scenario import thesis_scene as study_scene
    robot = sp.load_robot("fanuc_m10ia")
    out = {}
    pts = [[0.4, 0.0, 0.1], [0.4, 0.0, 0.5], [0.8, 0.0, 0.1]]
    for p in pts:
        z = sp.dexterous_zone(robot, p, step_deg=5.0, wrench=[0, 0, -60.0, 0, 0, 0])
        out[f"zone {p} robot"] = (z.fraction, 1e-9, "docs/analyses.md", f"{np.floor(z.fraction * 1000) / 10:.1f} %")
    z = sp.dexterous_zone(robot.with_tool(sp.frames.transform(p=[0, 0, 0.3])), [1.2, 0.0, 0.5], step_deg=5.0)
    out["zone tool 0.3 m r 1.2"] = (z.fraction, 1e-9, "docs/analyses.md", f"{np.floor(z.fraction * 1000) / 10:.1f} %")
    scene = study_scene(robot)
    for p in ([0.4, 0.0, 0.1], [0.8, 0.0, 0.1], [1.2, 0.0, 0.1]):
        z = sp.dexterous_zone(scene, p, step_deg=5.0)
        out[f"zone {p} floor"] = (z.fraction, 1e-9, "docs/analyses.md", f"{np.floor(z.fraction * 1000) / 10:.1f} %")
    cell = sp.load_scenario(data_root() / "scenarios/cells/m10ia_open_cell.toml")
    z = sp.dexterous_zone(cell, [0.8, 0.0, 0.1], step_deg=5.0)
    out["zone open cell 0.8 0.1"] = (z.fraction, 1e-9, "docs/analyses.md", f"{np.floor(z.fraction * 1000) / 10:.1f} %")
    return out


def free_axis_study():
    from posture import free_axis_plans, sigma_max, worst_lateral
    robot = sp.load_robot("fanuc_m10ia")
    F = 60.0
    plans = free_axis_plans(F)                  # shared with robust_study: planned once per process
    nd, lat_nd, lat_opt, sm_nd, sm_opt = [], [], [], [], []
    for q0, q in zip(sp.thesis_postures(robot), plans["q"]):
        d = robot.fk(q0)[:3, 2]
        nd.append(float(np.linalg.norm(sp.deflection(robot, q0, np.r_[-F * d, 0, 0, 0])[:3])))
        lat_nd.append(worst_lateral(robot, q0, F, 0.1))
        lat_opt.append(worst_lateral(robot, q, F, 0.1))
        sm_nd.append(sigma_max(robot, q0, F))
        sm_opt.append(sigma_max(robot, q, F))
    opt = plans["objective"]
    nd, opt = np.array(nd), np.array(opt)
    g = 1 - opt / nd
    gl = 1 - np.array(lat_opt) / np.array(lat_nd)
    worse = int((np.array(sm_opt) > np.array(sm_nd)).sum())
    return {
        "median gain": (float(np.median(g)), 1e-3, "docs/posture.md", f"median {_pct0(np.median(g))}"),
        "median gain lateral 10%": (float(np.median(gl)), 1e-3, "docs/posture.md", f"median {_pct0(np.median(gl))}"),
        "sigma_max worse points": (worse, 0, "docs/posture.md", f"{worse} of 125"),
        "optimum at (0.6, 1.039, 0.5)": (float(opt[122]), 1e-4, "docs/posture.md", f"{opt[122] * 1e6:.3f} µm"),
    }


def identification_study():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from identification import study
    robot = sp.load_robot("fanuc_m10ia")
    out = study(robot, 100)
    res = {}
    for case, rec in out.items():
        for m, rs in rec.items():
            k = np.array([r.stiffness for r in rs])
            with np.errstate(invalid="ignore", divide="ignore"):
                le = np.abs(np.log(np.where(k > 0, k, np.nan) / K_TRUE))
            le[~np.isfinite(le)] = np.inf
            med = np.median(le, 0)
            ci = np.array([r.ci for r in rs])
            cov = ((ci[..., 0] <= K_TRUE) & (K_TRUE <= ci[..., 1])).mean(0)
            if case == "designed":
                for j in range(6):
                    v = float(med[j])
                    res[f"{case} {m} J{j + 1} median"] = (v, 0.02, "docs/identification.md", None)
                res[f"{case} {m} coverage"] = (f"{cov.min():.2f}–{cov.max():.2f}", None, "docs/identification.md",
                                               f"{cov.min():.2f}–{cov.max():.2f}")
            else:
                bad = (np.isnan(k) | ~(k > 0) | ~np.isfinite(k)).any(1).mean()
                res[f"{case} {m} runs without a full estimate"] = (float(bad), 0, "docs/identification.md",
                                                                   f"{100 * bad:.0f} %")
    return res


def consistency():
    robot = sp.load_robot("fanuc_m10ia")
    grid = sp.thesis_grid()
    q = sp.thesis_postures(robot)
    d = robot.fk(q)[:, :3, 2]
    dp = np.linalg.norm(sp.deflection(robot, q, np.hstack([-60.0 * d, np.zeros((len(q), 3))]))[:, :3], axis=1)
    r = np.round(np.hypot(grid[:, 0], grid[:, 1]), 2)
    out = {}
    for rr in (0.4, 1.2):
        v = float(np.median(dp[r == rr]))
        out[f"consistency r {rr}"] = (v, 1e-6, "docs/identification.md", f"{v * 1e6:.1f} µm")
    return out


def drill_job():
    """The README's main job (problems/drill_job.toml) and the job figures of docs/job.md: the job, the
    job with every hole at its own optimum, the operator's baseline and each hole's optimum in pattern
    order (each planned the same way), a tolerance on the per-hole bound, the plate holes as a job."""
    from stiffpose.job.plan import Process, plan_job
    from stiffpose.job.timing import limits_of
    res = runs.job("drill_job")
    jp = res.plan
    d = np.array([h.deflection for h in jp.holes])
    e0 = np.array([h.error_before for h in jp.holes])
    e1 = np.array([h.error_after for h in jp.holes])
    joint = sum(m.duration_s for m in jp.moves if m.kind == "joint")
    k = [h.hole.thrust / h.deflection * 1e-6 for h in jp.holes]
    vias = " and ".join(f"{a} → {b} ({how})" for a, b, _, how in jp.via_home)
    alt, op, opt = jp.alternative, jp.baselines["operator"], jp.baselines["optimum"]
    f1 = next(h for h in jp.holes if h.hole.name == "F1")
    doc, rd = "docs/job.md", "README.md"
    c = lambda p: f"{p['cycle_time_s']:.2f} s"                          # noqa: E731
    out = {
        "cycle": (jp.cycle_time, 1e-4, doc, f"**{jp.cycle_time:.2f} s** | {c(alt)} | {c(op)} | not executable"),
        "cycle README": (jp.cycle_time, 1e-4, rd, f"cycle {jp.cycle_time:.2f} s against {c(op)} for the postures"),
        "alternative": (alt["cycle_time_s"], 1e-4, doc, c(alt)),
        "operator": (op["cycle_time_s"], 1e-4, doc, c(op)),
        "optimum not executable": (opt["reason"].split(" (")[0], None, doc,
                                   "Each hole's optimum in pattern order cannot run"),
        "joint moves": (joint, 1e-4, doc, f"{joint:.2f} s | {alt['joint_moves_s']:.2f} s | {op['joint_moves_s']:.2f} s"),
        "flips": (f"{jp.flips} {alt['flips']} {op['flips']}", None, doc,
                  f"configuration changes | **{jp.flips}** | {alt['flips']} | {op['flips']}"),
        "flips README": (jp.flips, None, rd, "pattern order, no configuration change"),
        "worst and mean": (float(d.max()), 1e-6, doc, f"{d.max() * 1e6:.2f} µm / {d.mean() * 1e6:.2f} µm |"),
        "alternative mean": (alt["deflection_mean_m"], 1e-6, doc, f"{alt['deflection_worst_m'] * 1e6:.2f} µm / "
                                                                  f"{alt['deflection_mean_m'] * 1e6:.2f} µm"),
        "bound": (f1.bound, 1e-6, doc, f"C1's own optimum, {f1.bound * 1e6:.2f} µm"),
        "F1 front": (f"{f1.branch} {f1.deflection * 1e6:.2f}", None, doc,
                     f"F1 is drilled on the front branch ({f1.deflection * 1e6:.2f} µm)"),
        "F1 optimum": (f1.optimum, 1e-4, doc, f"({f1.optimum * 1e6:.2f} µm, J1 turned about"),
        "error range": (float(e0.min()), 1e-4, doc, f"{e0.min() * 1e6:.2f}–{e0.max() * 1e6:.2f} µm"),
        "error README": (float(e0.max()), 0.02, rd, "15–60 µm"),
        "compensated": (float(e1.max()), 0.02, doc, f"at most {e1.max() * 1e6:.3f} µm"),
        "tool stiffness": (float(min(k)), 1e-2, doc, f"{min(k):.1f}–{max(k):.1f} N/µm"),
        "vias": (vias, None, doc, vias),
    }
    # a tolerance on every hole's own optimum: F1's front posture joins at 17 %
    base = sp.load_problem(data_root() / "problems/drill_job.toml")
    tol = plan_job(base.scenario, base.holes, base.home, limits_of(base.scenario.robot),
                   process=replace(base.process, deflection_bound="hole_optimum", tolerance=0.17))
    out["tolerance 0.17"] = (tol.cycle_time, 1e-4, doc, f"to none ({tol.cycle_time:.2f} s against {c(alt)};")
    out["tolerance 0.17 flips"] = (tol.flips, None, doc, "two configuration changes to none")
    # the nine plate holes of drill_posture.toml as a job
    p = sp.load_problem(data_root() / "problems/drill_posture.toml")
    holes = [h for h in p.holes if h.name.startswith("P")]
    plate = plan_job(p.scenario, holes, np.zeros(6), limits_of(p.scenario.robot), process=Process())
    pop = plate.baselines["operator"]
    out["plate"] = (plate.cycle_time, 1e-4, doc, f"{plate.cycle_time:.2f} s against {pop['cycle_time_s']:.2f} s for "
                                                  f"the operator's postures")
    out["plate flips"] = (f"{plate.flips} {pop['flips']}", None, doc, "no configuration change in either")
    # benchmarks/job.py: the planner against brute force on five holes
    import job as bench
    b = bench.brute(sp.load_problem(data_root() / "problems/drill_job.toml"), 5)
    out["brute force"] = (b["brute_force_s"], 1e-6, doc, f"optimum ({b['brute_force_s']:.3f} s")
    out["planner = brute force"] = (b["planner_s"] - b["brute_force_s"], 0, doc, "the planner's cycle")
    out["brute pattern"] = (b["pattern_order_optima_s"], 1e-6, doc, f"pattern order {b['pattern_order_optima_s']:.3f} s")
    return out


def job_memory():
    """docs/job.md's memory section: the numpy arrays the bundled job's plan holds, a hole
    (:func:`big_job.held_nbytes`), and its candidate postures a hole (only their postures are held)."""
    from big_job import held_nbytes
    jp = runs.job("drill_job").plan
    per = held_nbytes(jp) / len(jp.holes)
    K = float(np.mean([len(c.q) for c in jp.candidates]))
    doc = "docs/job.md"
    return {"arrays a hole": (per, 1e-3, doc, f"{per / 1e3:.1f} kB of arrays a hole"),
            "candidates a hole": (K, 1e-9, doc, f"{K:.0f} candidate postures a hole")}


def robust_study():
    """docs/posture.md: nominal-optimal vs robust-optimal postures on the dissertation's grid."""
    from posture import robust_study as study
    s = study()
    g = lambda a, b: float(np.median(1 - a / b))                      # noqa: E731
    doc = "docs/posture.md"
    nn, ns = g(s["nom_nom"], s["thesis_nom"]), g(s["nom_worst"], s["thesis_worst"])
    rn, rs = g(s["rob_nom"], s["thesis_nom"]), g(s["rob_worst"], s["thesis_worst"])
    worse = int((s["rob_worst"] > s["nom_worst"] * (1 + 1e-9)).sum())
    cost = float(np.median(s["rob_nom"] / s["nom_nom"]) - 1)
    return {
        "nominal-optimal gains": (nn, 1e-3, doc, f"| the nominal load (`norm`) | {_pct0(nn)} | {_pct0(ns)} |"),
        "nominal-optimal under set": (ns, 1e-3, doc, f"{_pct0(ns)} |"),
        "robust-optimal gains": (rn, 1e-3, doc, f"| the set (`worst_case`, ρ = 0.1) | {_pct0(rn)} | {_pct0(rs)} |"),
        "robust-optimal under set": (rs, 1e-3, doc, f"{_pct0(rs)} |"),
        "robust never worse": (worse, 0, doc, f"({worse} of 125 points"),
        "robust nominal cost": (cost, 1e-2, doc, f"a median {_pct0(cost)} more deflection"),
    }


def deflection_interval_study():
    """docs/identification.md: coverage of the deflection interval over 200 simulated identifications."""
    robot = sp.load_robot("fanuc_m10ia")
    q = np.array([0.1, 0.3, -0.2, 0.0, -1.1, 0.4])
    w = np.array([0.0, 0.0, 250.0, 0.0, 0.0, 3.0])
    true = float(np.linalg.norm(sp.deflection(robot, q, w)[:3]))
    doc = "docs/identification.md"
    out = {"true deflection": (true, 1e-6, doc, f"true ‖δp‖ {true * 1e6:.2f} µm")}
    for method in ("wls", "bounded"):
        hits, widths = 0, []
        for i in range(200):
            meas = sp.simulate_measurements(robot, sp.thesis_postures(robot), [100, -80, -300, 5, -4, 3],
                                            noise="tracker", rng=100 + i)
            lo, hi = sp.deflection_interval(sp.identify(meas, robot, method=method), q, w)
            hits += lo <= true <= hi
            widths.append((hi - lo) / true)
        cov, wid = hits / 200, float(np.median(widths))
        out[f"{method} coverage"] = (cov, 0, doc, f"| {method} | {100 * cov:.1f} % | {100 * wid:.1f} % |")
        out[f"{method} width"] = (wid, 1e-3, doc, f"{100 * wid:.1f} % |")
    return out


def upper_bound_study():
    """docs/identification.md: the upper-bound optimum against the nominal optimum, sparsely identified robot."""
    from posture import upper_bound_study as study
    s = study()
    doc = "docs/identification.md"
    red = 1 - s["ub_ub"] / s["nom_ub"]
    cost = s["ub_nom"] / s["nom_nom"] - 1
    same = int((np.abs(red) < 1e-6).sum())
    p1 = lambda v: f"{100 * v:.1f} %"                                  # noqa: E731
    return {
        "ub reduction median": (float(np.median(red)), 1e-2, doc, f"{p1(np.median(red))} lower ("),
        "ub reduction range": (float(red.max()), 1e-2, doc, f"({p1(red.min())}–{p1(red.max())})"),
        "nominal cost median": (float(np.median(cost)), 2e-2, doc, f"{p1(np.median(cost))} higher"),
        "nominal cost max": (float(cost.max()), 2e-2, doc, f"(at most {p1(cost.max())})"),
        "same posture": (same, None, doc, f"At {same} of the six holes"),
    }


def design_study():
    """docs/identification.md: D- against V-optimal tests for the bundled job."""
    from design import study
    s = study()
    doc = "docs/identification.md"
    um = lambda v: f"{v * 1e6:.3f} µm"                                 # noqa: E731
    dv, dd = s["V"]["predicted_sd"].mean(), s["D"]["predicted_sd"].mean()
    vs, ds, rr = s["V"]["sampled_sd"].mean(), s["D"]["sampled_sd"].mean(), s["random"]["predicted_sd_mean"]
    gain = 1 - dv / dd
    return {
        "V predicted": (float(dv), 1e-4, doc, f"| V-optimal for the job | {um(dv)} |"),
        "V sampled": (float(vs), 1e-4, doc, f"{um(vs)} |\n| D-optimal"),
        "D predicted": (float(dd), 1e-4, doc, f"| D-optimal | {um(dd)} |"),
        "D sampled": (float(ds), 1e-4, doc, f"{um(ds)} |\n| 15 at random"),
        "random": (float(rr), 1e-4, doc, f"(median of 20 draws) | {um(rr)} |"),
        "V gain": (float(gain), 1e-2, doc, f"{100 * gain:.1f} % better than D"),
    }


def link_study():
    """docs/identification.md: link compliance at full extension and in identification."""
    from links import extension_study, identification_study
    e = extension_study()
    doc = "docs/identification.md"
    um = lambda v: f"{v * 1e6:.1f} µm"                                 # noqa: E731
    pc = lambda v: f"{100 * v:.1f} %"                                  # noqa: E731
    g = lambda v: f"{v:.2g}"                                           # noqa: E731
    out = {"total": (e["total_m"], 1e-4, doc, f"the TCP moves {um(e['total_m'])}"),
           "joints": (e["joints_m"], 1e-4, doc, f"(joints alone {um(e['joints_m'])})")}
    for i in (2, 3, 4):
        k = f"link_{i}"
        out[f"{k} share"] = (e[f"{k}_share"], 1e-3, doc, f"| link {i} | {pc(e[f'{k}_share'])} |")
        out[f"{k} EI model"] = (e[f"{k}_EI_model"], 1e-3, doc, f"| {g(e[f'{k}_EI_model'])} | {g(e[f'{k}_EI_measured'])} |")
        out[f"{k} EI measured"] = (e[f"{k}_EI_measured"], 1e-3, doc, f"{g(e[f'{k}_EI_measured'])} |")
    med, sc = identification_study()
    names = {"ignore": "ignored (the plain VJM)", "known": 'known (`links="known"`)',
             "scale": 'one scale estimated (`links="scale"`)'}
    for m, v in med.items():
        row = f"| {names[m]} | " + " | ".join(pc(x) for x in v) + " |"
        out[f"{m} errors"] = (float(np.max(v)), 1e-3, doc, row)
    out["scale"] = (float(np.median(sc)), 1e-3, doc, f"finds it to {np.median(sc):.3f} (median; "
                    f"{sc.min():.3f}–{sc.max():.3f} over the seeds")
    return out


def fixture_placement():
    """docs/placement.md: the tall part on a tilting fixture, against its naive setup and a dense grid."""
    from placement import fixture_study
    r, (g_obj, g_var, g_n, g_feas) = fixture_study()
    doc = "docs/placement.md"
    v, nv = r.variables, r.naive["objective_m"]
    deg = lambda a: f"{np.rad2deg(a):.1f}°".replace("-", "−")          # noqa: E731
    return {
        "x": (v[0], 1e-4, doc, f"x = {v[0]:.3f} m, y = {v[1]:.3f} m, yaw = {deg(v[2])}"),
        "y": (v[1], 1e-4, doc, f"y = {v[1]:.3f} m"),
        "z": (v[3], 1e-4, doc, f"z = {v[3]:.3f} m"),
        "tilt": (float(np.rad2deg(v[5])), 1e-4, doc, f"tilt {deg(v[5])}"),
        "objective": (r.objective, 1e-4, doc, f"| {_um(r.objective)} |"),
        "naive": (nv, 1e-4, doc, f"{_um(nv)} (+{100 * (nv / r.objective - 1):.1f} %)"),
        "grid": (g_obj, 1e-4, doc, f"{_um(g_obj)} (+{100 * (g_obj / r.objective - 1):.1f} %)"),
        "grid points": (g_n, None, doc, f"{g_n} points, {g_feas} feasible"),
        "planner beats grid": (float(r.objective <= g_obj * (1 + 1e-9)), None, doc, ""),
        "evaluations": (r.evaluations, None, doc, f"{r.evaluations} placements"),
    }


def _pc(v):
    return "∞" if not np.isfinite(v) else f"{100 * v:.1f} %"


def road_plans():
    """docs/identification.md: the bundled cell's plan against the dissertation's rig and random plans."""
    from identification_road import plan_study
    s = plan_study()
    doc = "docs/identification.md"
    names = {"plan": "the plan (40 tests)", "thesis": "the dissertation's rig (125 tests)",
             "random": "40 random tests (median of 20)"}
    out = {}
    for k, v in s.items():
        cells = " | ".join(f"{_pc(a)} / {_pc(b)}" for a, b in zip(v["predicted"], v["monte_carlo"]))
        fin = np.isfinite(v["predicted"])
        out[f"{k} row"] = (float(v["predicted"][fin].sum()), 1e-4, doc, f"| {names[k]} | {cells} |")
        out[f"{k} unseen"] = (int((~fin).sum()), None, doc, "")
        fin = np.isfinite(v["monte_carlo"])
        out[f"{k} monte carlo"] = (float(np.mean(v["monte_carlo"][fin])), 2e-2, doc, "")
    ratio = float(np.max(s["random"]["predicted"] / s["plan"]["predicted"]))
    out["random against plan"] = (ratio, 1e-3, doc, f"up to {ratio:.1f} × the plan's error")
    f = 1.959963984540054 * s["plan"]["prior"] / 0.5
    out["softer"] = (float(f[:3].max()), 1e-3, doc, f"≥ {f[0]:.2g}×, {f[1]:.2g}×, {f[2]:.2g}× softer")
    out["prior half-widths"] = (float(f[3:].max()), 1e-3, doc,
                                f"J4–J6 to {100 * 0.5 * f[3]:.0f} %, {100 * 0.5 * f[4]:.0f} %, {100 * 0.5 * f[5]:.0f} %")
    return out


def road_example():
    """docs/identification.md: the worked example on the bundled simulated tracker data."""
    from identification_road import example
    e = example()
    b = e["batch"]
    doc = "docs/identification.md"
    reg = b.registration
    hub = next(r for r in b.results if r.method == "huber")
    v = next(x for x in b.validation if x.method == "huber")
    row = lambda err: " | ".join(f"{100 * x:+.1f} %".replace("-", "−") for x in err)    # noqa: E731
    out = {"axes off": (e["axes_off_deg"], 1e-6, doc, f"its axes {e['axes_off_deg']:.2f}° off the robot's"),
           "rotation error": (e["rotation_error_deg"], 0.05, doc, f"to {e['rotation_error_deg']:.4f}°"),
           "position error": (e["position_error_m"], 0.05, doc, f"its position to {e['position_error_m'] * 1e3:.3f} mm"),
           "residual": (reg.rms, 1e-3, doc, f"residual {reg.rms * 1e3:.3f} mm RMS"),
           "huber errors": (float(np.abs(e["errors"]["huber"]).max()), 1e-3, doc,
                            f"| `huber` | {row(e['errors']['huber'])} |"),
           "naive errors": (float(np.abs(e["naive"]).max()), 1e-3, doc, f"| {row(e['naive'])} |"),
           "outliers found": (" ".join(map(str, hub.downweighted_rows[:2])), None, doc,
                              f"rows {hub.downweighted_rows[0]} and {hub.downweighted_rows[1]} (weights "
                              f"{hub.row_weights[list(hub.row_numbers).index(hub.downweighted_rows[0])]:.2f} and "
                              f"{hub.row_weights[list(hub.row_numbers).index(hub.downweighted_rows[1])]:.2f})"),
           "coverage": (v.coverage, 1e-9, doc, f"{v.coverage * len(v.rows):.0f} of the {len(v.rows)} held-out readings"),
           "recommended": (b.recommended[0], None, doc, f"recommended: {b.recommended[0]}")}
    others = [r for r in b.results if r.method != "huber"]
    gaps = {", ".join(f"J{j + 1}" for j in np.flatnonzero(~r.identifiable)) for r in others}
    txt = ", ".join(f"`{r.method}`" for r in others) + f" leave {' / '.join(sorted(gaps))} unidentified"
    out["others unidentified"] = (" | ".join(sorted(gaps)), None, doc, txt.replace(", J", " and J"))
    return out


def placement_search():
    """docs/placement.md: the search against the dense references (benchmarks/placement_reference.json)."""
    import json
    from placement_reference import PROBLEMS, STORE
    ref, doc, out = json.loads(STORE.read_text()), "docs/placement.md", {}
    for name, path in PROBLEMS.items():
        r, e = runs.placed(path), ref[name]
        gap = r.objective / e["objective_m"] - 1
        sign = "+" if gap >= 0 else "−"
        out[f"{name} objective"] = (r.objective, 1e-6, doc, f"| {r.objective * 1e6:.4f} µm ({r.evaluations}) |")
        out[f"{name} evaluations"] = (r.evaluations, None, doc, f"({r.evaluations}) | {sign}{100 * abs(gap):.3f} % |")
        out[f"{name} reference"] = (e["objective_m"], 1e-12, doc, f"| {e['objective_m'] * 1e6:.4f} µm ({e['evaluations']}) |")
    out.update(_fixture_basins(ref["fixture_placement"], doc))
    return out


def _fixture_basins(ref: dict, doc: str) -> dict:
    """The reference's placement of the fixture problem, and both its and the search's distance from
    J1's axis and heading relative to it (the same basin, turned about J1)."""
    from placement_reference import PROBLEMS
    job = sp.load_problem(PROBLEMS["fixture_placement"])
    r, v = runs.placed(PROBLEMS["fixture_placement"]), ref["variables"]

    def deg(a, digits=1):
        return f"{np.rad2deg(a):.{digits}f}°".replace("-", "−")
    out = {"fixture reference pose": (v[2], 1e-9, doc, f"x = {v[0]:.3f} m, y = {v[1]:.3f} m, ".replace("-", "−") + f"yaw = {deg(v[2])}, "
                                                      f"z = {v[3]:.3f} m, tilt {deg(v[5])}")}
    c = job.spec.scenario.robot.chain.T_base[:2, 3]                 # J1's axis (vertical in this cell)
    for who, w in (("reference", np.asarray(v)), ("answer", r.variables)):
        dist, az = float(np.hypot(*(w[:2] - c))), np.arctan2(w[1] - c[1], w[0] - c[0])
        rel = float(np.angle(np.exp(1j * (w[2] - az))))
        out[f"fixture {who} J1 distance"] = (dist, 1e-4, doc, f"axis, {dist:.2f} m,")
        out[f"fixture {who} J1 heading"] = (rel, 1e-4, doc, f"relative to it, {deg(rel, 0)}")
    return out


GROUPS = {"road_plans": road_plans, "road_example": road_example, "fixture_placement": fixture_placement, "link_study": link_study, "design_study": design_study, "upper_bound_study": upper_bound_study, "drill_job": drill_job, "job_memory": job_memory, "robust_study": robust_study, "deflection_interval": deflection_interval_study, "drill_posture": drill_posture, "tilt_cone": tilt_cone, "placement": placement, "placement_search": placement_search, "zones": zones,
          "free_axis_study": free_axis_study, "identification_study": identification_study,
          "consistency": consistency}


def compute(group: str) -> dict:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    return GROUPS[group]()


def to_json(values: dict) -> dict:
    return {k: {"value": v, "tol": t, "doc": d, "text": x} for k, (v, t, d, x) in values.items()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--write", action="store_true")
    ap.add_argument("groups", nargs="*", default=list(GROUPS))
    a = ap.parse_args()
    data = json.loads(PINNED.read_text()) if PINNED.exists() else {}
    for g in a.groups:
        vals = to_json(compute(g))
        for k, e in vals.items():
            old = data.get(g, {}).get(k)
            print(f"{g:22s} {k:40s} {e['value']!s:>24}  (pinned: {None if old is None else old['value']})")
        data[g] = vals
    if a.write:
        PINNED.write_text(json.dumps(data, indent=1, ensure_ascii=False) + "\n")
        print(f"wrote {PINNED}")


if __name__ == "__main__":
    main()
