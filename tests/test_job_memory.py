"""The job's memory stays proportional to what it must keep (issue 22: a 1000-hole job peaked at 3.1 GB):
the move tables' pair cache is bounded in bytes and gives the same order, choice and cycle as the
unbounded one; the move times computed in blocks are the one-piece values to the bit; the planned job
holds no per-candidate paths or pair tables (its numpy arrays counted, per hole); the trajectory is
written point by point, byte for byte ``json.dumps`` of the message.  No test here reads the machine's
memory or clock (benchmarks/big_job.py measures those)."""

import json

import numpy as np
from big_job import held_nbytes

from stiffpose.job import timing
from stiffpose.job.sequence import Candidates, sequence
from stiffpose.job.tables import MoveTables
from stiffpose.job.timing import limits_of, move_times, rest_to_rest


def _cands(robot, n_holes, k, seed=0):
    """``n_holes`` synthetic holes of ``k`` candidates each (random postures in the limits, two branches)."""
    rng = np.random.default_rng(seed)
    centre = rng.uniform(-0.5, 0.5, (n_holes, robot.n))
    return [Candidates(c + rng.normal(0.0, 0.3, (k, robot.n)), np.zeros(k), np.arange(k) % 2, None) for c in centre]


def test_a_bounded_pair_cache_gives_the_same_sequence(robot):
    """40 holes × 12 candidates: each ladder over an order asks for 40 pair tables (the first order's costs
    towards the nearest holes are their least values, no table: MoveTables.least); with room for 6 of
    them the cache stays within its bound and the order, choice, cycle and flips are the same."""
    cands, home = _cands(robot, 40, 12), np.zeros(robot.n)
    lim = limits_of(robot)
    full = MoveTables(cands, home, lim, 5.0, 0, max_bytes=None)
    small = MoveTables(cands, home, lim, 5.0, 0, max_bytes=6 * 12 * 12 * 8)
    a, b = sequence(cands, home, lim, tables=full), sequence(cands, home, lim, tables=small)
    assert 0 < small.cached_bytes <= 6 * 12 * 12 * 8      # the cache is the one MoveTables fills, and bounded
    assert full.cached_bytes > 5 * small.cached_bytes
    assert (a.order, a.choice, a.flips) == (b.order, b.choice, b.flips)
    assert a.cycle_time_s == b.cycle_time_s and a.objective == b.objective


def test_move_times_in_blocks_are_the_one_piece_values(robot, monkeypatch):
    """Blocks of 7 elements (rows of one move each, the tail shorter) against the whole (A, B, n) array."""
    rng = np.random.default_rng(3)
    Q0, Q1 = rng.uniform(-3, 3, (23, robot.n)), rng.uniform(-3, 3, (5, robot.n))
    Q1[0] = Q0[0]                                               # a zero move
    lim = limits_of(robot)
    whole = rest_to_rest(Q1[None] - Q0[:, None], lim.velocity, lim.acceleration, lim.jerk).max(axis=-1)
    monkeypatch.setattr(timing, "BLOCK", 7)
    blocked = move_times(lim, Q0, Q1)
    assert blocked.shape == (23, 5) and blocked.tobytes() == whole.tobytes()
    assert blocked[0, 0] == 0.0


def test_move_times_one_joint_at_a_time_are_rest_to_rest_to_the_bit(robot):
    """Moves from 1 µrad to 3 rad (every regime of :func:`rest_to_rest`: cube root, square root, cruise —
    each met, asserted) : :func:`move_times` (one joint at a time, the root branches only where needed)
    equals the whole ``(A, B, n)`` :func:`rest_to_rest` reduced over the joints, bit for bit."""
    rng = np.random.default_rng(5)
    lim = limits_of(robot)
    Dv = lim.velocity * (lim.velocity / lim.acceleration + lim.acceleration / lim.jerk)
    Da = 2.0 * lim.acceleration ** 3 / lim.jerk ** 2
    seen = np.zeros(3, bool)
    for scale in (1e-6, 1e-4, 1e-2, 0.1, 1.0, 3.0):
        Q0 = rng.uniform(-1, 1, (31, robot.n))
        Q1 = Q0[rng.integers(0, 31, 17)] + rng.uniform(-scale, scale, (17, robot.n))
        D = np.abs(Q1[None] - Q0[:, None])
        seen |= [np.any(D < Da), np.any((D >= Da) & (D < Dv)), np.any(D >= Dv)]
        whole = rest_to_rest(Q1[None] - Q0[:, None], lim.velocity, lim.acceleration, lim.jerk).max(axis=-1)
        assert move_times(lim, Q0, Q1).tobytes() == whole.tobytes()
    assert seen.all()


def test_blocked_candidates_tables_are_the_whole_tables_rows(robot):
    """A table between holes with blocked candidates (only the free rows and columns computed) is the
    unblocked table with ∞ at the blocked ones, bit for bit; a block added later still reads as ∞."""
    cands, home = _cands(robot, 3, 9, seed=4), np.zeros(robot.n)
    lim = limits_of(robot)
    full, part = MoveTables(cands, home, lim, 5.0, 0), MoveTables(cands, home, lim, 5.0, 0)
    for a, i in ((0, 1), (0, 4), (1, 0), (1, 8)):
        part.block(a, i)
    for a, b in ((0, 1), (1, 0), (0, 2), (2, 1)):
        want = full.pair(a, b).copy()
        want[sorted(part.blocked.get(a, ())), :] = np.inf
        want[:, sorted(part.blocked.get(b, ()))] = np.inf
        assert part.pair(a, b).tobytes() == want.tobytes()
    part.block(1, 3)
    assert np.isinf(part.times(0, 1)[:, 3]).all() and np.isinf(part.times(1, 2)[3]).all()


def test_a_pair_table_is_its_reverse_transposed(robot):
    """``times(b, a)`` served as ``times(a, b).T`` (one table per pair of holes) is the table computed
    the other way, bit for bit, blocked candidates included."""
    cands, home = _cands(robot, 2, 11, seed=6), np.zeros(robot.n)
    lim = limits_of(robot)
    t = MoveTables(cands, home, lim, 5.0, 0)
    t.block(1, 2)
    ab, ba = t.pair(0, 1), t.pair(1, 0)
    assert len(t._pair) == 1
    assert ba.tobytes() == np.ascontiguousarray(ab.T).tobytes()
    want = move_times(lim, cands[1].q, cands[0].q) + 5.0 * t.flips(1, 0)
    want[2] = np.inf
    assert np.ascontiguousarray(ba).tobytes() == want.tobytes()


def test_the_planned_job_holds_no_per_candidate_paths(drill_job_result):
    """What a JobPlan keeps (the job's holes, moves, the compared plans' moves, each hole's candidate
    postures) is ~20 kB of arrays a hole; the per-candidate linear paths (~1.5 kB a candidate, ~100
    candidates a hole) or the pair tables (~74 kB each, 12 a hole) would be ≥ 150 kB a hole."""
    jp = drill_job_result.plan
    per_hole = held_nbytes(jp) / len(jp.holes)
    K = np.mean([len(c.q) for c in jp.candidates])
    assert K > 20                                      # the candidates are many; only their postures are held
    assert 2e3 < per_hole < 40e3, per_hole


def test_the_trajectory_is_written_point_by_point_as_json_dumps_would(drill_job_result):
    """The streamed text of the bundled job's trajectory is ``json.dumps(msg, indent=1) + "\\n"``."""
    from stiffpose.output.trajectory import trajectory_json, trajectory_msg
    prog, r = drill_job_result.program(), drill_job_result.problem.scenario.robot
    pieces = list(trajectory_json(prog, r))
    text = "".join(pieces)
    assert text == json.dumps(trajectory_msg(prog, r), indent=1) + "\n"
    assert len(pieces) == len(json.loads(text)["points"]) + 2 and max(map(len, pieces)) < 2000


def test_a_trajectory_point_is_written_as_json_dumps_writes_it():
    """The point text written out (json's indenting encoder is pure Python) against ``json.dumps`` on
    2000 random points: magnitudes 1e-20 … 1e20, 0 to 7 joints, NaN and ±inf (``allow_nan``), −0.0."""
    from stiffpose.output.trajectory import _point, _point_text
    rng = np.random.default_rng(0)
    for i in range(2000):
        n = int(rng.integers(0, 8))
        a = [rng.normal(0, 10 ** rng.uniform(-20, 20), n) for _ in range(3)]
        if n and i % 7 == 0:
            a[1][0], a[2][-1], a[0][0] = np.nan, -np.inf, -0.0
        p = _point(float(rng.uniform(0, 1e4)), *a)
        assert _point_text(p) == "\n".join("  " + line for line in json.dumps(p, indent=1).split("\n"))
