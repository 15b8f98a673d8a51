"""Every bundled problem runs and gives its stated answer."""

import numpy as np

import stiffpose as sp
from stiffpose import problem as pb
from conftest import ROOT


def test_ik_demo_problem():
    doc = pb.load_problem(ROOT / "problems/ik_demo.toml")
    res = pb.solve_kinematics(doc)
    assert res["status"] == "ok"
    for t in res["targets"]:
        assert t["count"] > 0
        assert t["max_position_error_m"] < 1e-9 and t["max_rotation_error_rad"] < 1e-9
