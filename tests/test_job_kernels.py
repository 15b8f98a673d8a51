"""The job's compiled kernels (:mod:`stiffpose.job.kernels`) against numpy references written out here:
the least move cost between two holes' candidates is the minimum of the whole cost table, and a linear
move followed from the closed-form branches is the path chosen among ``robot.ik``'s every winding —
both bit for bit (the job's answers must not move); the 2π windings of one move follow the first one's
poses (the same bodies in the same places), each from its own start."""

import numpy as np
import pytest

import stiffpose as sp
from stiffpose.job.linear import MAX_JOINT_STEP, linear_paths
from stiffpose.job.sequence import Candidates
from stiffpose.job.tables import MoveTables
from stiffpose.job.timing import least_cost, limits_of, move_times
from stiffpose.robot import data_root


def every_winding_paths(robot, Q0, T):
    """The reference: at each step of ``T (K, m, 4, 4)`` the solution of ``robot.ik`` (every branch,
    every in-limit winding) with the least largest joint change from the step before, the first on a tie;
    ``(path (K, m, n), fail (K,))``, a move stopping at its first change above MAX_JOINT_STEP."""
    sols = robot.ik(T)
    K, m = T.shape[:2]
    path, fail = np.empty((K, m, robot.n)), np.full(K, -1)
    path[:, 0] = Q0
    for c in range(K):
        for i in range(1, m):
            q, v = sols.q[c, i], sols.valid[c, i]
            jump = np.where(v, np.abs(q - path[c, i - 1]).max(axis=1), np.inf)
            k = int(np.argmin(jump))
            if not jump[k] <= MAX_JOINT_STEP:
                fail[c] = i
                break
            path[c, i] = q[k]
    return path, fail


@pytest.fixture(scope="module")
def job_postures():
    """Candidate postures of three holes of the bundled job (every branch and winding, γ in 60° steps)."""
    from stiffpose.job.sequence import job_candidates
    prob = sp.load_problem(data_root() / "problems/drill_job.toml")
    holes = [h for h in prob.holes if h.name in ("A1", "C3", "F2")]
    optima = [sp.plan_posture(prob.scenario, h, baselines=False) for h in holes]
    return prob.scenario.robot, job_candidates(prob.scenario, holes, optima, 1.0, 60.0)


@pytest.mark.parametrize("offset", [-0.05, 0.01, -0.4])
def test_linear_moves_are_the_every_winding_choice_to_the_bit(job_postures, offset):
    """The standoff (5 cm back), the feed (1 cm in) and a 40 cm retreat, which leaves the reach of some
    branches (failures met, asserted): the same paths, the same stops, with the reasons' joint steps."""
    robot, cands = job_postures
    fails = twins = 0
    for c in cands:
        T = robot.fk(c.q)
        T[:, :3, 3] += offset * np.asarray(c.optimum.axis, float)
        got = linear_paths(robot, c.q, T)
        T0 = robot.fk(c.q)
        L = np.linalg.norm(T[:, :3, 3] - T0[:, :3, 3], axis=1)
        steps = np.linspace(0.0, 1.0, max(2, int(np.ceil(L.max() / 0.002 - 1e-9)) + 1))
        Ts = np.repeat(T[:, None], len(steps), axis=1)
        Ts[:, :, :3, 3] = T0[:, None, :3, 3] + steps[None, :, None] * (T[:, :3, 3] - T0[:, :3, 3])[:, None]
        # a winding of an earlier move (start equal after wrapping, the same end) is followed on its poses
        w = np.angle(np.exp(1j * c.q))
        rep = [next(j for j in range(k + 1) if np.abs(w[j] - w[k]).max() < 1e-9
                    and np.abs(T[j, :3] - T[k, :3]).max() < 1e-9) for k in range(len(c.q))]
        path, fail = every_winding_paths(robot, c.q, Ts[rep])
        twins += sum(j != k for k, j in enumerate(rep))
        for k, p in enumerate(got):
            n = len(steps) if fail[k] < 0 else fail[k]
            assert p.ok == (fail[k] < 0) and p.q.tobytes() == path[k, :n].tobytes()
            fails += not p.ok
    assert (fails > 0) == (offset == -0.4) and twins > 0


def test_the_least_cost_is_the_cost_table_s_minimum_to_the_bit(robot):
    """Candidate sets from 1 µrad to 3 rad apart (the cube-root, square-root and cruise regimes of the move
    times), with and without a flip cost, blocked candidates (∞ in the table) and a hole all blocked."""
    rng = np.random.default_rng(7)
    lim = limits_of(robot)
    for t, scale in enumerate((1e-6, 1e-4, 1e-3, 1e-2, 0.05, 0.1, 0.3, 1.0, 3.0) * 4):
        base = rng.uniform(-1, 1, robot.n)
        A, B = rng.integers(1, 40, 2)
        Qa, Qb = base + rng.normal(0, scale, (A, robot.n)), base + rng.normal(0, scale, (B, robot.n))
        Qb[:min(A, B) // 2] = Qa[:min(A, B) // 2]
        cands = [Candidates(Qa, np.zeros(A), rng.integers(0, 3, A), None),
                 Candidates(Qb, np.zeros(B), rng.integers(0, 3, B), None)]
        tables, ref = (MoveTables(cands, np.zeros(robot.n), lim, (0.0, 5.0, 0.3)[t % 3], 0) for _ in range(2))
        for i in range(A) if t == 5 else rng.integers(0, A, A // 3):     # t = 5: every candidate of hole 0
            tables.block(0, int(i))
            ref.block(0, int(i))
        assert tables.least(0, 1) == ref.pair(0, 1).min() and tables.least(1, 0) == ref.pair(1, 0).min()
        assert len(tables._pair) == 0                                # no table was computed for it
    assert least_cost(lim, np.zeros((0, robot.n)), np.zeros((3, robot.n)), [], [0, 0, 0]) == np.inf
    assert least_cost(lim, Qa, Qb, cands[0].branch, cands[1].branch) == move_times(lim, Qa, Qb).min()
