"""Controller exports: the FANUC J2/J3 interaction in closed form, the .ls round trip, the CSV and
JointTrajectory contents, and the M-10iA's pendant convention on a posture worked by hand."""

import json
import re

import numpy as np
import pytest

import stiffpose as sp
from stiffpose.output.exports import (fanuc_ls, from_fanuc, joint_csv, joint_trajectory, read_fanuc_ls_joints,
                                      to_fanuc, write_joint_trajectory)


def test_j2_j3_interaction_closed_form():
    q = np.deg2rad([[12.0, 30.0, -45.0, 5.0, -60.0, 170.0]])
    np.testing.assert_allclose(to_fanuc(q), [[12.0, 30.0, -15.0, 5.0, -60.0, 170.0]], atol=1e-12)
    np.testing.assert_allclose(to_fanuc(q, j23_factor=0), [[12.0, 30.0, -45.0, 5.0, -60.0, 170.0]], atol=1e-12)
    assert to_fanuc(q, j23_factor=-1)[0, 2] == pytest.approx(-75.0)
    np.testing.assert_allclose(from_fanuc(to_fanuc(q)), q, atol=1e-15)
    with pytest.raises(sp.InputError, match="j23_factor"):
        to_fanuc(q, j23_factor=2)


def test_the_urdf_fact_behind_the_open_sign_question():
    """docs/exports.md: in the M-10iA URDF the forearm keeps its orientation when q2 and q3 turn by the
    same angle (J2 turns about +y, J3 about −y) — the fact to check the driver's J23 sign against."""
    r = sp.load_robot("fanuc_m10ia")
    F0 = r.body_frames(np.zeros(6))[3][:3, :3]
    assert np.abs(r.body_frames(np.deg2rad([0, 30, 30, 0, 0, 0]))[3][:3, :3] - F0).max() < 1e-12
    assert np.abs(r.body_frames(np.deg2rad([0, 30, -30, 0, 0, 0]))[3][:3, :3] - F0).max() > 0.5


def test_ls_round_trip_and_structure():
    g = np.random.default_rng(0)
    q = g.uniform(-2, 2, (5, 6))
    motions = [("J", 100, "FINE")] + [("L", 200, "CNT50")] * 3 + [("J", 50, "FINE")]
    text = fanuc_ls("drill job 1", q, motions, uframe=2, utool=3)
    np.testing.assert_allclose(read_fanuc_ls_joints(text), q, atol=np.deg2rad(1e-3))   # 3 decimals of a degree
    assert text.startswith("/PROG  DRILL_JOB_1\n") and text.rstrip().endswith("/END")
    assert re.search(r"LINE_COUNT\t= 6;", text)
    assert "  2:J P[1] 100% FINE    ;" in text and "  3:L P[2] 200mm/sec CNT50    ;" in text
    assert text.count("UF : 2, UT : 3") == 5
    for bad in (("X", 1, "FINE"), ("J", 1, "CNT101")):
        with pytest.raises(sp.InputError):
            fanuc_ls("p", q[:1], [bad])


def test_csv_and_joint_trajectory(tmp_path):
    q = np.deg2rad([[0.0, 10.0, 20.0, 0.0, -90.0, 0.0], [1.0, 11.0, 21.0, 0.0, -89.0, 0.0]])
    names = [f"joint_{i + 1}" for i in range(6)]
    rows = joint_csv(names, q, [("J", 100, "FINE"), ("L", 50, "FINE")]).splitlines()
    assert rows[0].split(",")[5:] == [f"joint_{i + 1}[deg]" for i in range(6)]
    assert rows[2].split(",")[:5] == ["2", "L", "50", "mm/s", "FINE"] and float(rows[2].split(",")[6]) == 11.0
    d = joint_trajectory(names, q, [0.0, 1.25])
    assert d["points"][1]["time_from_start"] == {"sec": 1, "nanosec": 250000000}
    p = write_joint_trajectory(tmp_path / "t.json", names, q, [0.0, 1.25])
    assert json.loads(p.read_text())["joint_names"] == names
    with pytest.raises(sp.InputError):
        joint_trajectory(names, q, [1.0, 0.5])
