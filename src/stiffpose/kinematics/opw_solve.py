"""OPW inverse kinematics of a chain: the model placed on the chain and checked, every in-limit
solution (polished, windings), one representative per branch."""

from __future__ import annotations

import numpy as np

from stiffpose.errors import InputError
from stiffpose.frames import inv_transform, wrap_angle
from stiffpose.kinematics.chain import CHUNK, Chain, chain_axes, chain_fk
from stiffpose.kinematics.lm import IK_TOL, check_targets, dls_solve, pack, residuals
from stiffpose.kinematics.numeric_seeds import merge
from stiffpose.kinematics.opw import OPWParameters, opw_fk, opw_ik_raw, wrist_family
from stiffpose.kinematics.opw_family import folded_members, on_j1_axis, shoulder_members
from stiffpose.kinematics.solutions import TWO_PI, wind_rows


#: joint distance [rad] below which two solutions of a degenerate target are one whatever the pose says
#: (beyond it, up to numeric_seeds.MERGE, when their midpoint reaches the pose; see _opw_block)
FOLD_TOL = 1e-7


def _polish(chain, T2, q, ok, suspect):
    """Newton-polish the suspect candidates of ``q (B, S, n)`` in place; drop
    those that still miss the target by more than :data:`IK_TOL`."""
    B, S, n = q.shape
    if not np.any(suspect):
        return ok
    b, s = np.nonzero(suspect)
    Tt = T2[b]
    q0 = q[b, s]
    r0 = residuals(chain, Tt, q0).max(axis=1)
    qp, ep = dls_solve(chain, Tt, q0, iters=8, damping=1e-12, tol=1e-14)
    better = ep.max(axis=1) < r0
    q[b[better], s[better]] = qp[better]
    final = np.where(better, ep.max(axis=1), r0)
    ok = ok.copy()
    ok[b, s] = final <= IK_TOL
    return ok



def _opw_block(chain, opw, Tc, frames, lower, upper):
    """Closed-form candidates of one block of targets ``Tc (b, 4, 4)`` in public joint coordinates,
    polished, singular wrists placed inside the limits, duplicates removed: ``(θ (b, 8, 6), ok (b, 8))``.
    The compiled kernel does the closed form; the rare targets with the wrist centre on the J2 axis
    go through the reference :func:`opw_ik_raw`."""
    from stiffpose.kinematics import backend
    kf = backend.opw()
    th = np.empty((len(Tc), 8, 6))
    fl = np.empty((len(Tc), 8), dtype=np.uint8)
    seen = kf.candidates(opw.geometry, opw.sign_corrections, opw.offsets, frames[0], frames[1], Tc, th, fl)
    ok = (fl & kf.OK) != 0
    if not seen & (kf.SUSPECT | kf.SINGULAR | kf.FOLDED):           # the usual case: nothing to mend
        return th, ok
    suspect = (fl & kf.SUSPECT) != 0
    singular = (fl & kf.SINGULAR) != 0
    folded = np.flatnonzero((fl & kf.FOLDED).any(axis=1))
    pre, post = inv_transform(frames[0]), inv_transform(frames[1])
    if folded.size and lower is not None:
        To = pre @ Tc[folded] @ post
        t, su, si = opw_ik_raw(opw, To, lower, upper)
        th[folded] = (t + opw.offsets) * opw.sign_corrections
        suspect[folded], singular[folded] = su, si
        ok = ~np.isnan(th[..., 0])
        th[folded], ok[folded] = folded_members(opw, To, th[folded], ok[folded], lower, upper)
    # the wrist centre on the J1 axis (flagged suspect: the shoulders meet there): θ1 is free
    sus = np.flatnonzero(suspect.any(axis=1))
    if sus.size and lower is not None:
        To = pre @ Tc[sus] @ post
        axis = on_j1_axis(opw, To)
        if axis.any():
            rows = sus[axis]
            th[rows], ok[rows] = shoulder_members(opw, To[axis], th[rows], ok[rows], lower, upper)
    if singular.any():
        ok &= ~wrist_family(th, singular & ok, opw, lower, upper)
    if suspect.any():
        ok = _polish(chain, Tc, th, ok, suspect)
    # branches coincide only at degenerate geometry (a fold of the arm triangle, the shoulder
    # circle — both flagged suspect — or a singular wrist): compare just those targets. At a fold
    # the pose fixes the elbow only to ~√ε (the FK error is quadratic in it), so the two members
    # can stay 1e-7 rad and more apart with equal residuals: they are one solution when their
    # joint-space midpoint still reaches the pose (numeric_seeds.merge: a tolerance of the pose)
    deg = np.flatnonzero((suspect | singular).any(axis=1))
    if deg.size:
        ok[deg] &= ~merge(chain, Tc[deg], th[deg], ok[deg], same=FOLD_TOL)
    return th, ok


def _targets(T):
    """Checked targets ``(N, 4, 4)`` (float64, contiguous) and their batch shape."""
    from stiffpose.kinematics import backend
    kf = backend.opw()
    T2, batch = None, None
    if type(T) is np.ndarray and T.dtype == np.float64 and T.ndim >= 2 and T.shape[-2:] == (4, 4):
        T2 = np.ascontiguousarray(T.reshape(-1, 4, 4))
        if kf.check_poses(T2) >= 0:
            T2 = None                                    # the checker below names what is wrong
        batch = T.shape[:-2]
    if T2 is None:
        T2, batch = check_targets(T)
        T2 = np.ascontiguousarray(T2)
    return T2, batch


def opw_ik(chain: Chain, opw: OPWParameters, frames, lower, upper, T, verify: bool = False):
    """All in-limit solutions of an OPW robot. See :class:`IKSolutions`.

    The closed form is exact to round-off except next to a fold of the arm
    triangle; those candidates get a Newton polish.  ``verify=True``
    additionally checks every returned solution by FK (slower; the test suite
    does this over ≥ 10,000 poses).  Large batches are processed in blocks of
    :data:`CHUNK` poses, and only the solutions are kept (no padded array).
    ``frames`` = ``(T_world_opwbase, T_opwflange_tip)`` from :func:`check_opw_consistency`.
    """
    T2, batch = _targets(T)
    lo, hi = np.ascontiguousarray(lower, float), np.ascontiguousarray(upper, float)
    rows, branch, per = [], [], []
    for a in range(0, max(len(T2), 1), CHUNK):
        th, ok = _opw_block(chain, opw, T2[a:a + CHUNK], frames, lo, hi)
        sol, src, pt = wind_rows(th, ok, lo, hi)
        rows.append(sol)
        branch.append(src % 8)
        per.append(pt)
    one = len(rows) == 1
    return pack(chain, T2, (rows[0], branch[0], per[0]) if one else
                (np.concatenate(rows), np.concatenate(branch), np.concatenate(per)), batch, True, "opw", verify)


def opw_branches(chain: Chain, opw: OPWParameters, frames, lower, upper, T):
    """The closed-form candidates of :func:`opw_ik` before their windings are expanded: ``θ (..., 8, 6)``
    [rad] (any 2π winding) and ``ok (..., 8)`` — the values :func:`opw_ik` hands to
    :func:`~stiffpose.kinematics.solutions.wind_rows`, from the same blocks of :data:`CHUNK` targets, so
    a winding a caller computes from them with the kernel's expressions is :func:`opw_ik`'s row bit for
    bit (the job's linear moves: :func:`stiffpose.job.linear.linear_paths`)."""
    T2, batch = _targets(T)
    lo, hi = np.ascontiguousarray(lower, float), np.ascontiguousarray(upper, float)
    th, ok = np.empty((len(T2), 8, 6)), np.empty((len(T2), 8), dtype=bool)
    for a in range(0, len(T2), CHUNK):
        th[a:a + CHUNK], ok[a:a + CHUNK] = _opw_block(chain, opw, T2[a:a + CHUNK], frames, lo, hi)
    return th.reshape(batch + (8, 6)), ok.reshape(batch + (8,))


def opw_ik_candidates(chain: Chain, opw: OPWParameters, frames, lower, upper, T):
    """One in-limit representative per OPW branch (no winding expansion): the fast path
    for feasibility searches.

    Returns ``q (..., 8, 6)`` (each joint at the in-limit 2π winding nearest
    to 0, i.e. the least travel from the home pose; NaN where none),
    ``valid (..., 8)``.  Windings change neither FK, the
    Jacobian nor the singularity measures, so a branch is feasible iff its
    representative is.
    """
    T2, batch = _targets(T)
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    q_out = np.empty((len(T2), 8, 6))
    v_out = np.empty((len(T2), 8), dtype=bool)
    for a in range(0, len(T2), CHUNK):
        Tc = T2[a:a + CHUNK]
        th, ok = _opw_block(chain, opw, Tc, frames, lo, hi)
        with np.errstate(invalid="ignore"):
            qn = wrap_angle(th)                                  # (−π, π]
            qn = np.where(qn < lo - 1e-12, qn + TWO_PI, qn)
            qn = np.where(qn > hi + 1e-12, qn - TWO_PI, qn)
            inl = np.all((qn >= lo - 1e-12) & (qn <= hi + 1e-12), axis=-1)
        ok &= inl
        q_out[a:a + len(Tc)] = np.where(ok[..., None], np.clip(qn, lo, hi), np.nan)
        v_out[a:a + len(Tc)] = ok
    return q_out.reshape(batch + (8, 6)), v_out.reshape(batch + (8,))


def check_opw_consistency(chain: Chain, opw: OPWParameters, n_samples: int = 64):
    """Place the OPW model on the chain and verify it.

    The OPW base frame is found from the chain's geometry at the OPW zero pose
    (θ = 0, i.e. ``q = sign · offset``): its z-axis is the J1 axis (the
    direction in which θ1 grows), its y-axis the J2 axis, its origin on the J1
    axis ``c1`` below the J2 axis — so a URDF whose root frame is anywhere, or
    a base pose, is handled.  Returns ``(T_world_opwbase, T_opwflange_tip)``
    (the latter: OPW flange → chain TCP) and raises :class:`InputError` unless
    the OPW forward kinematics then reproduces the chain to 1e-9 over random
    configurations.
    """
    q0 = opw.sign_corrections * opw.offsets                     # θ_opw = 0
    z, p = chain_axes(chain, q0)
    zb = opw.sign_corrections[0] * z[0]
    yb = opw.sign_corrections[1] * z[1]
    yb = yb - (yb @ zb) * zb
    if np.linalg.norm(yb) < 1e-9:
        raise InputError("opw: the J2 axis is parallel to the J1 axis; not an ortho-parallel robot")
    yb /= np.linalg.norm(yb)
    origin = p[0] + ((p[1] - p[0]) @ zb - opw.c1) * zb
    P = np.eye(4)
    P[:3, :3] = np.column_stack([np.cross(yb, zb), yb, zb])
    P[:3, 3] = origin
    rng = np.random.default_rng(12345)
    q = rng.uniform(-np.pi, np.pi, (n_samples, 6))
    q[0] = 0.0
    T_chain = inv_transform(P) @ chain_fk(chain, q)
    T_opw = opw_fk(opw, q * opw.sign_corrections - opw.offsets)
    X = inv_transform(T_opw[0]) @ T_chain[0]
    err = np.abs(T_opw @ X - T_chain).max()
    if err > 1e-9:
        raise InputError(f"opw: parameters do not reproduce the kinematic chain "
                         f"(max FK difference {err:.3e} over random poses, expected ≤ 1e-9)")
    return P, X
