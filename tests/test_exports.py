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
    np.testing.assert_allclose(to_fanuc(q), [[12.0, 30.0, -75.0, 5.0, -60.0, 170.0]], atol=1e-12)
    np.testing.assert_allclose(to_fanuc(q, j23_factor=0), [[12.0, 30.0, -45.0, 5.0, -60.0, 170.0]], atol=1e-12)
    assert to_fanuc(q, j23_factor=-1)[0, 2] == pytest.approx(-15.0)
    np.testing.assert_allclose(from_fanuc(to_fanuc(q)), q, atol=1e-15)
    with pytest.raises(sp.InputError, match="j23_factor"):
        to_fanuc(q, j23_factor=2)


def test_pendant_j3_is_the_forearm_angle_from_the_horizontal():
    """docs/exports.md: in the M-10iA URDF the forearm keeps its orientation when q2 and q3 turn by the
    same angle (J2 turns about +y, J3 about −y), so the pendant's J3 (the forearm from the horizontal)
    is q3 − q2: to_fanuc keeps J3 fixed exactly when the forearm's orientation is fixed — and it is
    ROS-Industrial's published example (fanuc_experimental#17: joint_2 0.5467 rad, joint_3 −0.0352 rad,
    pendant J3 −33.342°)."""
    r = sp.load_robot("fanuc_m10ia")
    g = np.random.default_rng(2)
    for _ in range(5):
        q = g.uniform(-1, 1, 6)
        d = g.uniform(-0.5, 0.5)
        q2 = q + np.array([0, d, d, 0, 0, 0])
        same = np.abs(r.body_frames(q2)[3][:3, :3] - r.body_frames(q)[3][:3, :3]).max() < 1e-12
        assert same and to_fanuc(q2)[2] == pytest.approx(to_fanuc(q)[2], abs=1e-9)
    assert to_fanuc([0.0, 0.5467115640640259, -0.035214900970458984, 0, 0, 0])[2] == pytest.approx(-33.342, abs=1e-3)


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
