"""The cylinders about J6's axis that hold link_6 and the tool (collision.envelope): against the URDF
oracle's own FK and FCL on the meshes placed by it, the bound measured at one turn of J6 is below the
pair's exact distance at every turn, and it clears the bundled job's postures (what lets the job's
collision stage measure the wrist's self pairs once per arm posture instead of once per γ)."""

import numpy as np
import pytest

import oracle
import stiffpose as sp
from conftest import ROOT
from stiffpose.collision.envelope import turn_bounds

CELL = ROOT / "scenarios/cells/m10ia_drilling_cell.toml"


@pytest.fixture(scope="module")
def cs():
    return sp.load_scenario(CELL).collision()


def _postures(rng, k):
    """Random arm postures, half of them with the wrist folded towards the forearm (|J5| 1.6–2.4 rad)."""
    q = rng.uniform(-1.0, 1.0, (k, 6)) * np.array([1.5, 0.8, 0.8, 2.0, 1.5, 3.0])
    q[::2, 4] = rng.choice([-1, 1], len(q[::2])) * rng.uniform(1.6, 2.4, len(q[::2]))
    return q


def test_the_bound_at_one_turn_holds_at_every_turn(cs):
    names = [b.name for b in cs.bodies]
    rng = np.random.default_rng(4)
    checked = close = 0
    for q in _postures(rng, 10):
        b = turn_bounds(cs, cs.body_poses(q))
        for turn in np.linspace(0, 2 * np.pi, 7, endpoint=False):
            x = q.copy()
            x[5] += turn
            d = oracle.self_distances(x, CELL)
            for k, w, o, *_ in cs.turn_envelopes:
                pair = (names[o], names[w])
                assert b[k] <= d[pair] + 1e-9, (pair, b[k], d[pair], turn)
                checked += 1
                close += d[pair] < 0.03
    assert checked == 10 * 7 * len(cs.turn_envelopes) and close > 0          # near pairs met too


def test_the_bound_clears_the_bundled_job_s_wrist(cs):
    """At the bundled job's postures the forearm (link_4) is 3–5 cm from the flange's and the spindle
    housing's cylinders: every envelope pair is cleared without a per-turn check."""
    job = sp.load_problem(ROOT / "problems/drill_job.toml")
    qs = [sp.plan_posture(job.scenario, h, baselines=False, report=False).q for h in job.holes[:4]]
    for q in qs:
        b = turn_bounds(cs, cs.body_poses(q))
        env = [k for k, *_ in cs.turn_envelopes]
        assert np.all(b[env] > 0.01), b[env]
