"""`sectorpilot offboard FILE.csv`: the vehicle follows the file (true trajectory), ends in Hold."""

from __future__ import annotations

import math

from .ground import assert_one_line_error, near_truth, sectorpilot, vehicle  # noqa: F401

CSV = """t,north,east,down,yaw
0,0,0,-2,0
8,2,0,-2,90
16,2,2,-3,180
24,0,2,-2,-90
30,0,2,-2,-90
"""
POINTS = [((0, 0, -2), 0), ((2, 0, -2), 90), ((2, 2, -3), 180), ((0, 2, -2), -90)]


def test_offboard_follows_the_csv_from_the_ground(vehicle, tmp_path):  # noqa: F811
    (tmp_path / "sq.csv").write_text(CSV)
    p = sectorpilot("offboard", tmp_path / "sq.csv", "--connect", vehicle.connect, "--hold", "4")
    assert p.returncode == 0, p.stderr
    assert "starting offboard" in p.stderr and "now Hold" in p.stderr
    assert vehicle.listener.get("HEARTBEAT").custom_mode == 0x03040000        # HOLD
    assert vehicle.listener.seen("HEARTBEAT", lambda m: m.custom_mode == 0x00060000)   # was OFFBOARD
    rows = vehicle.truth()
    for (n, e, d), yaw in POINTS:
        near = [r for r in rows if near_truth(r, (n, e, d), 0.25)]
        assert near, f"never within 0.25 m (+ the estimate's error) of {(n, e, d)}"
        assert any(abs((math.degrees(r["yaw"]) - yaw + 180) % 360 - 180) < 10 for r in near), yaw
    last = rows[-1]
    assert near_truth(last, (0, 2, -2), 0.3), last


def test_offboard_csv_missing_columns_exit_2(tmp_path):
    (tmp_path / "bad.csv").write_text("t,north,east,down\n0,0,0,-1\n5,1,0,-1\n")
    p = sectorpilot("offboard", tmp_path / "bad.csv", "--timeout", "1", timeout=30)
    assert_one_line_error(p, status=2, contains="missing column(s) yaw")
    (tmp_path / "nan.csv").write_text("t,north,east,down,yaw\n0,0,0,-1,0\n5,x,0,-1,0\n")
    assert_one_line_error(sectorpilot("offboard", tmp_path / "nan.csv"), contains="not a number")
    assert_one_line_error(sectorpilot("offboard", tmp_path / "none.csv"), contains="no such file")
