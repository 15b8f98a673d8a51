"""The posture search's stages (planning/candidates.py, planning/search.py): the candidate set against
FK, the limits and the margins; the batched collision stage against a posture-by-posture check; the job's
candidates against the search written out from its parts (IK per γ, margins, objective, exact meshes)."""

import numpy as np
import pytest

import stiffpose as sp
from stiffpose.analysis.objectives import predicted_objective
from stiffpose.analysis.singularity import within_margins
from stiffpose.frames import rot_z, transform
from stiffpose.job.sequence import JOB_GAMMA_STEP, hole_candidates, job_candidates
from stiffpose.planning.candidates import CandidateSet, sample, screen, tool_frames
from stiffpose.planning.search import free_postures

CELL = "scenarios/cells/m10ia_drilling_cell.toml"


@pytest.fixture(scope="module")
def cell():
    return sp.load_scenario(sp.data_root() / CELL)


def _holes():
    return [sp.Hole([0.75, y, 0.55], [0, 0, -1], thrust=250.0, torque=3.0, name=f"y{y}") for y in (-0.25, 0.0, -0.12)]


@pytest.mark.parametrize("windings", [False, True])
def test_every_sampled_posture_reaches_its_frame(cell, windings):
    """Each valid slot's FK is its tool frame R0 · Rz(γ) at the hole (1e-9 m, 1e-9), inside the limits; a
    winding id k > 0 is the same posture as the branch's winding 0 turned by 2π multiples; screen's
    feasible set is the valid postures inside the margins (no direction is blocked here)."""
    h = _holes()[0]
    dirs = np.array([[0, 0, -1.0], [np.sin(0.2), 0, -np.cos(0.2)]])
    g = np.deg2rad([0.0, 90.0, 200.0])
    c = screen(cell, sample(cell, [h.point], dirs[None], g, windings=windings), [h], "norm")[0]
    assert isinstance(c, CandidateSet) and c.shape == c.q.shape[:3] and c.q.shape[:2] == (2, 3)
    r = cell.robot
    for d in range(2):
        for k in range(3):
            T_want = transform(tool_frames(dirs[d][None])[0] @ rot_z(g[k]), h.point)
            assert np.allclose(c.frames(d, [g[k]])[0], T_want, atol=1e-15)
            v = c.valid[d, k]
            assert v.any()
            T = r.fk(c.q[d, k][v])
            assert np.abs(T - T_want).max() < 1e-9
            assert r.within_limits(c.q[d, k][v]).all()
            for s in np.flatnonzero(v & (c.winding[d, k] > 0)):
                base = np.flatnonzero(v & (c.branch[d, k] == c.branch[d, k, s]) & (c.winding[d, k] == 0))
                assert len(base) == 1
                turns = (c.q[d, k, s] - c.q[d, k, base[0]]) / (2 * np.pi)
                assert np.allclose(turns, np.round(turns), atol=1e-9)
    assert (c.blocked < 0).all()
    assert np.array_equal(c.feasible[c.valid], within_margins(r, c.q[c.valid], cell.singularity))
    assert np.isinf(c.objective[~c.feasible]).all() and np.isfinite(c.objective[c.feasible]).all()
    assert c.bound() == c.objective.min()


def test_a_blocked_direction_is_screened_out(cell):
    """Pointing out of the part (up through the table) the tool's axis core meets the table: every
    posture of that direction fails the screen, the other keeps its postures."""
    h = _holes()[0]
    c = screen(cell, sample(cell, [h.point], np.array([[[0, 0, -1.0], [0, 0, 1.0]]]), np.zeros(1)), [h], "norm")[0]
    assert c.blocked.tolist()[0] == -1 and c.blocked[1] >= 0
    assert not c.feasible[1].any() and c.feasible[0].any()


def test_free_postures_is_the_check_of_each_posture(cell):
    """The batched collision stage (windings and arm postures share answers) decides every posture as
    the scene's exact check of that posture alone does; ``skip`` leaves postures out (False)."""
    h = _holes()[1]
    c = sample(cell, [h.point], np.array([[[0, 0, -1.0]]]), np.deg2rad(np.arange(0, 360, 45.0)), windings=True)[0]
    q = c.q[c.valid]
    cs = cell.collision()
    want = np.array([cs.feasible(x) for x in q])
    assert want.any() and not want.all()
    assert np.array_equal(free_postures(cs, q), want)
    skip = np.arange(len(q)) % 3 == 0
    assert np.array_equal(free_postures(cs, q, skip=skip), want & ~skip)
    # answers kept in ``verdicts``: a second batch (the skipped ones, a turn of J6 by 2π) checks only the
    # postures it has not seen, and answers the rest as the first batch did
    verdicts = {}
    assert np.array_equal(free_postures(cs, q, skip=skip, verdicts=verdicts), want & ~skip)
    assert len(verdicts) == len(np.unique(np.round(np.angle(np.exp(1j * q[~skip])), 9) + 0.0, axis=0))
    seen = []

    class Counting:                                           # the scene, its exact checks counted
        def __getattr__(self, name):
            return getattr(cs, name)

        def feasible(self, x, *a, **k):
            seen.append(x)
            return cs.feasible(x, *a, **k)
    cs_count = Counting()
    turned = q + np.r_[np.zeros(5), 2 * np.pi]
    assert np.array_equal(free_postures(cs_count, turned, verdicts=verdicts), want)
    keys = {np.round(np.angle(np.exp(1j * x)), 9).tobytes() for x in q[skip]} - \
        {np.round(np.angle(np.exp(1j * x)), 9).tobytes() for x in q[~skip]}
    assert 0 < len({np.round(np.angle(np.exp(1j * x)), 9).tobytes() for x in seen}) <= len(keys)


def _reference(cell, hole, opt, step):
    """The job's candidates written out from their parts: every IK solution of every γ, the margins, the
    objective within the optimum's (1e-6), the exact meshes posture by posture; the optimum first."""
    r = cell.robot
    d = np.asarray(opt.axis, float)
    g = np.deg2rad(np.arange(0.0, 360.0, step))
    sols = r.ik(transform(tool_frames(d[None])[0][None] @ rot_z(g), np.broadcast_to(hole.point, (len(g), 3))))
    q = sols.q[sols.valid]
    q = q[within_margins(r, q, cell.singularity)]
    D = np.broadcast_to(d, q.shape[:-1] + (3,))
    obj = predicted_objective(r, q, D, hole.wrench(D), opt.objective_name, hole)[0]
    q, obj = q[obj <= opt.objective * (1 + 1e-6)], obj[obj <= opt.objective * (1 + 1e-6)]
    cs = cell.collision()
    ok = np.array([cs.feasible(x) for x in q], bool)
    q = np.vstack([opt.q[None], q[ok]])
    _, first = np.unique(np.round(q, 9), axis=0, return_index=True)
    return q[np.sort(first)], np.concatenate([[opt.objective], obj[ok]])[np.sort(first)]


def test_the_job_candidates_are_the_search_written_out(cell):
    """hole_candidates and job_candidates (several holes in one pass) give the reference's postures, in its
    order, with its objectives — bit for bit; the optimum first."""
    holes = _holes()
    opts = [sp.plan_posture(cell, h, baselines=False) for h in holes]
    batch = job_candidates(cell, holes, opts)
    for h, o, b in zip(holes, opts, batch):
        q, obj = _reference(cell, h, o, JOB_GAMMA_STEP)
        one = hole_candidates(cell, h, o)
        assert len(q) > 4
        for c in (one, b):
            assert np.array_equal(c.q, q) and np.array_equal(c.objective, obj)
            assert np.array_equal(c.q[0], o.q) and c.optimum is o


def test_the_job_keeps_its_stated_gamma_step():
    from stiffpose.job.plan import Process
    from stiffpose.planning.search import GAMMA_STEP
    assert Process().gamma_step_deg == JOB_GAMMA_STEP == 30.0 and GAMMA_STEP == 2.5
