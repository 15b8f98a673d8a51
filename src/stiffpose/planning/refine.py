"""Local refinement of a drilling posture with CasADi / IPOPT.

Decision variables: the joint vector q.  The NLP is built once per robot and
objective and re-solved with new parameters::

    min   f(q)              predicted deflection² under w = [−F d(q), −M d(q)]
    s.t.  p_tcp(q) = p      the hole point
          d(q)·n ≥ cos t    the tool axis d(q) inside the tilt cone (n, t)
          lower ≤ q ≤ upper (tightened to stay in the branch's wrist sign)
          singularity margins (wrist |sin q5|, shoulder distance, elbow angle)

Collision is not in the NLP (not smooth); every refined posture is verified
exactly afterwards and dropped if it fails.
"""

from __future__ import annotations

import numpy as np

from stiffpose.threadlocal import per_thread


def _chain_expr(robot, q):
    """Symbolic TCP position, tool axis, Jacobian, joint points and body frames of the canonical chain."""
    import casadi as ca
    ch = robot.chain
    T = ca.DM(ch.T_base)
    zs, ps, bodies = [], [], []
    for i in range(ch.n):
        th = ch.sign[i] * q[i] + ch.offset[i]
        zs.append(T[:3, 2] * ch.sign[i])
        ps.append(T[:3, 3])
        c, s = ca.cos(th), ca.sin(th)
        Rz = ca.vertcat(ca.horzcat(c, -s, 0, 0), ca.horzcat(s, c, 0, 0),
                        ca.horzcat(0, 0, 1, 0), ca.horzcat(0, 0, 0, 1))
        bodies.append(T @ Rz)
        F = ch.F[i] @ ch.T_tip if i == ch.n - 1 else ch.F[i]
        T = bodies[-1] @ ca.DM(F)
    p = T[:3, 3]
    cols = [ca.vertcat(ca.cross(z, p - pi), z) for z, pi in zip(zs, ps)]
    J = ca.horzcat(*cols)
    return p, T[:3, 2], J, ps, bodies


def _link_term(robot, p, bodies):
    """Σ_l G_l C_l G_lᵀ (6 × 6, symbolic) of the robot's compliant links (analysis/links.py)."""
    import casadi as ca
    out = ca.DM.zeros(6, 6)
    for lk in robot.links:
        F = bodies[lk.body - 1] @ ca.DM(lk.T_body_frame)
        R, r = F[:3, :3], p - F[:3, 3]
        sk = ca.vertcat(ca.horzcat(0, -r[2], r[1]), ca.horzcat(r[2], 0, -r[0]), ca.horzcat(-r[1], r[0], 0))
        G = ca.vertcat(ca.horzcat(R, -sk @ R), ca.horzcat(ca.DM.zeros(3, 3), R))
        out = out + G @ ca.DM(lk.C) @ G.T
    return out


def _key(robot, objective):
    ch = robot.chain
    S = robot.compliance_covariance if objective == "upper_bound" else None
    links = tuple((lk.body, lk.T_body_frame.tobytes(), lk.C.tobytes()) for lk in robot.links)
    return (ch.T_base.tobytes(), ch.F.tobytes(), ch.sign.tobytes(), ch.offset.tobytes(), ch.T_tip.tobytes(),
            robot.require_stiffness().tobytes(), objective, None if S is None else S.tobytes(), links)


@per_thread(maxsize=16, key=_key)
def _build(robot, objective: str):
    """The IPOPT solver of ``robot``'s chain and stiffness for ``objective``: built once per
    thread (an ``nlpsol`` is not safe to call from two threads at once)."""
    import casadi as ca
    q = ca.SX.sym("q", robot.n)
    par = ca.SX.sym("par", 3 + 3 + 1 + 2 + 1 + 9)   # p, n, cos_tilt, F, M, lateral fraction ρ, ellipsoid E
    p_t, n, ct, F, M, rho = par[0:3], par[3:6], par[6], par[7], par[8], par[9]
    E = ca.reshape(par[10:19], 3, 3)                 # column-major: E's columns are par[10:13], …
    p, d, J, ps, bodies = _chain_expr(robot, q)
    k = robot.require_stiffness()
    w = ca.vertcat(-F * d, -M * d)
    tau = J.T @ w
    Jt = J[:3, :]
    Cff = (Jt / ca.repmat(ca.DM(k).T, 3, 1)) @ Jt.T         # the force → translation block of J K⁻¹ Jᵀ
    dt = J @ (tau / ca.DM(k))
    if robot.links:                                          # the extended VJM: + Σ G C Gᵀ
        Cl = _link_term(robot, p, bodies)
        Cff, dt = Cff + Cl[:3, :3], dt + Cl @ w
    dp = dt[:3]
    if objective == "norm":
        f = ca.sumsqr(dp)
    elif objective == "lateral":
        f = ca.sumsqr(dp - ca.dot(dp, d) * d)
    elif objective == "expected_disc":
        # E‖δp‖² over a lateral force of magnitude ρF with a uniform direction ⟂ d (docs/method.md §11):
        # ‖δp_0‖² + ½ (ρF)² tr(C_ff P C_ffᵀ), P = I − d dᵀ; also the smooth stand-in for the disc's worst case
        P = ca.DM.eye(3) - d @ d.T
        f = ca.sumsqr(dp) + 0.5 * (rho * F) ** 2 * ca.trace(Cff @ P @ Cff.T)
    elif objective == "expected_ellipsoid":
        # E‖δp_0 + C_ff E u‖² for u uniform on the unit sphere: ‖δp_0‖² + ⅓ ‖C_ff E‖_F² (the worst
        # case's smooth stand-in too)
        f = ca.sumsqr(dp) + ca.sumsqr(Cff @ E) / 3.0
    elif objective == "upper_bound":
        # (‖δp‖ + z σ)², σ² = gᵀ S g, g = Aᵀ δp / ‖δp‖, A = J_t diag(τ) (objectives.deflection_spread)
        from stiffpose.analysis.objectives import Z_UPPER
        A = Jt * ca.repmat(tau.T, 3, 1)
        nrm = ca.sqrt(ca.sumsqr(dp) + 1e-30)
        g = A.T @ dp / nrm
        sd = ca.sqrt(ca.bilin(ca.DM(robot.compliance_covariance), g, g) + 1e-30)
        f = (nrm + Z_UPPER * sd) ** 2
    else:  # worst_case: F² · λ_max(C_tt) has no smooth closed form; use the Frobenius norm² as
        # a smooth upper bound for the refinement (the verified answer reports the true value)
        f = F * F * ca.sumsqr(Cff)
    wc, j1, j2, j3 = ps[4], ps[0], ps[1], ps[2]
    z1 = ca.DM(robot.chain.T_base[:3, 2])
    dwc = wc - j1
    h = dwc - ca.dot(dwc, z1) * z1
    u, v = j2 - j3, wc - j3
    cos_elbow = ca.dot(u, v) / (ca.norm_2(u) * ca.norm_2(v))
    g = ca.vertcat(p - p_t, ca.dot(d, n) - ct, ca.sumsqr(h), cos_elbow, ca.sin(q[4]) ** 2)
    scale = 1e12                                      # deflections are µm: scale f to O(1)
    nlp = {"x": q, "p": par, "f": f * scale, "g": g}
    opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes", "ipopt.max_iter": 200,
            "ipopt.tol": 1e-12, "ipopt.constr_viol_tol": 1e-11, "ipopt.acceptable_tol": 1e-9}
    return ca.nlpsol("posture", "ipopt", nlp, opts)


#: IPOPT outcomes whose last iterate is kept: it stopped at a point it could not improve (tol 1e-12
#: is below what a square root in the objective — upper_bound — lets it certify). The caller verifies
#: every refined posture exactly and keeps it only if it beats the sampled one
CONVERGED_ENOUGH = ("Search_Direction_Becomes_Too_Small", "Solved_To_Acceptable_Level")


def refine(robot, q0, point, axis, cos_tilt, thrust, torque, objective, limits, lateral: float = 0.0,
           ellipsoid=None):
    """IPOPT from ``q0``; returns ``(q, status)`` (q None if the solver did not succeed or stop at a point
    it could not improve, :data:`CONVERGED_ENOUGH`).  ``objective``
    "norm", "lateral", "worst_case", "upper_bound", "expected_disc" (with the lateral fraction
    ``lateral``) or "expected_ellipsoid" (``ellipsoid (3, 3)`` [N], world)."""
    solver = _build(robot, objective)
    lo, hi = robot.lower.copy(), robot.upper.copy()
    s5 = np.sin(np.deg2rad(limits.wrist_deg))
    # stay on the start's side of q5 = 0 / ±π (the wrist flip); other joints inside the limits
    q5 = float(q0[4])
    k = np.floor(q5 / np.pi)
    lo[4] = max(lo[4], k * np.pi)
    hi[4] = min(hi[4], (k + 1) * np.pi)
    ce = np.cos(np.deg2rad(limits.elbow_deg))
    E = np.zeros((3, 3)) if ellipsoid is None else np.asarray(ellipsoid, float)
    par = np.concatenate([point, axis, [cos_tilt, thrust, torque, lateral], E.ravel(order="F")])
    eps = 1e-9        # IPOPT may violate inequalities by ~1e-11: aim strictly inside them
    lbg = np.concatenate([np.zeros(3), [eps], [limits.shoulder_m ** 2 + eps], [-ce + eps], [s5 ** 2 + eps]])
    ubg = np.concatenate([np.zeros(3), [np.inf], [np.inf], [ce - eps], [np.inf]])
    try:
        sol = solver(x0=q0, p=par, lbx=lo, ubx=hi, lbg=lbg, ubg=ubg)
    except RuntimeError as exc:  # pragma: no cover - IPOPT crash
        return None, f"ipopt error: {exc}"
    st = solver.stats()
    status = st.get("return_status", "")
    if not st.get("success", False) and status not in CONVERGED_ENOUGH:
        return None, status
    return np.asarray(sol["x"]).ravel(), status
