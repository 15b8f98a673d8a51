import os
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def robot():
    import stiffpose as sp
    return sp.load_robot("fanuc_m10ia")


@pytest.fixture(scope="session")
def root():
    return ROOT


def random_q(robot, n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(robot.lower, robot.upper, (n, robot.n))

import sys  # noqa: E402

sys.path.insert(0, str(ROOT / "benchmarks"))   # dense_search: the planner-free reference search


# The bundled problems' answers, computed once per test session and shared with tests/test_pinned.py
# (benchmarks/runs.py memoises them per process; benchmarks/pinned.py reads the same objects).  They are
# shared: a test must not modify them.

@pytest.fixture(scope="session")
def drill_job_result():
    """``sp.plan_job("drill_job")`` (problems/drill_job.toml), planned once per test session."""
    import runs
    return runs.job("drill_job")


@pytest.fixture(scope="session")
def drill_posture_result():
    """``sp.solve("drill_posture")`` (problems/drill_posture.toml), once per test session."""
    import runs
    return runs.solved("drill_posture")


@pytest.fixture(scope="session")
def worktable_placement_result():
    """``sp.place_worktable`` of problems/worktable_placement.toml, searched once per test session."""
    import runs
    return runs.placed("worktable_placement")


@pytest.fixture
def drill_job_solved_once(monkeypatch, drill_job_result):
    """Within the test, ``JobProblem.solve`` of the bundled job as loaded from problems/drill_job.toml
    (the same problem, pickled byte for byte; no option; progress None or False) returns
    ``drill_job_result`` — the session's answer to that very call — instead of planning the job again.
    Any other problem, a changed one or one with options is solved as usual.  For the tests that run
    the bundled job through the CLI: what they check is the CLI's handling of the job's answer."""
    import pickle

    from stiffpose.problems.job import JobProblem
    real = JobProblem.solve
    want = pickle.dumps(drill_job_result.problem)

    def solve(self, *, progress=None, **options):
        if not options and (progress is None or progress is False):
            try:
                same = pickle.dumps(self) == want
            except (pickle.PicklingError, TypeError, AttributeError):      # unpicklable: not the bundled one
                same = False
            if same:
                return drill_job_result
        return real(self, progress=progress, **options)
    monkeypatch.setattr(JobProblem, "solve", solve)


# Under pytest-xdist (the README's `-n auto`, `--dist loadgroup`) the tests that share a once-per-process
# answer run in one worker, so that it is still computed once per test run: by the fixtures they ask for,
# the pinned groups that read the same answer, and the tests that call benchmarks/runs.py themselves.
SHARED = MappingProxyType({
    "drill_job": ({"drill_job_result", "drill_job_solved_once"}, {"drill_job", "job_memory"}, ()),
    "placements": ({"worktable_placement_result"}, {"placement", "placement_search", "fixture_placement"},
                   ("test_search_within_a_tenth_of_a_percent_of_the_dense_reference",)),
    "free_axis_plans": (set(), {"free_axis_study", "robust_study"}, ()),
    "drill_posture": ({"drill_posture_result"}, {"drill_posture"}, ()),
})


def pytest_collection_modifyitems(config, items):
    for item in items:
        pinned = getattr(getattr(item, "callspec", None), "params", {}).get("group")
        for name, (fixtures, groups, tests) in SHARED.items():
            if (fixtures & set(item.fixturenames) or (pinned in groups and "test_pinned" in item.nodeid)
                    or item.originalname in tests):
                item.add_marker(pytest.mark.xdist_group(name))
                break
