"""`sectorpilot mission run|upload|download|clear` with a .plan and a WPL file, checked on the
simulator's true trajectory and by downloading what the vehicle stored."""

from __future__ import annotations

import json
import math

import pytest

from gcs_tools.missionfile import parse_plan, parse_wpl
from mavkit.geo import ned_to_geodetic

from tests.clients.common import ESTIMATE_V_M

from .ground import HOME, assert_one_line_error, near_truth, sectorpilot, vehicle  # noqa: F401

ALT = 3.0


def latlon(n: float, e: float) -> tuple[float, float]:
    return ned_to_geodetic(n, e, 0.0, HOME)[:2]


def write_plan(path, points):
    def item(command, frame, params):
        return {"type": "SimpleItem", "command": command, "frame": frame, "params": params,
                "autoContinue": True, "doJumpId": 1}
    items = [item(22, 3, [0, 0, 0, None, *latlon(0, 0), ALT])]
    items += [item(16, 3, [0, 0.3, 0, None, *latlon(n, e), ALT]) for n, e in points]
    items.append(item(21, 3, [0, 0, 0, None, *latlon(*points[-1]), 0]))
    path.write_text(json.dumps({"fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
                                "mission": {"version": 2, "items": items,
                                            "plannedHomePosition": list(HOME)}}))


def write_wpl(path, points):
    rows = ["QGC WPL 110",
            f"0\t1\t0\t16\t0\t0\t0\t0\t{HOME[0]}\t{HOME[1]}\t{HOME[2]}\t1",   # ArduPilot's home row
            f"1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t{ALT}\t1"]
    for i, (n, e) in enumerate(points, start=2):
        rows.append(f"{i}\t0\t1\t16\t0\t0.3\t0\t0\t{n}\t{e}\t{-ALT}\t1")         # LOCAL_NED
    rows.append(f"{len(points) + 2}\t0\t3\t21\t0\t0\t0\t0\t0\t0\t0\t1")
    path.write_text("\n".join(rows) + "\n")


def passed_near(rows, n, e, alt, tol=0.6):
    return any(near_truth(r, (n, e, -alt), tol) for r in rows)


def test_mission_run_plan_then_wpl_download_clear(vehicle, tmp_path):  # noqa: F811
    """A .plan mission flown to the end, then downloaded, re-uploaded from .waypoints and
    cleared: five `sectorpilot` processes and a whole mission at speed 10 (about 30 s)."""
    c = ("--connect", vehicle.connect)
    plan_points = [(4.0, 0.0), (4.0, 3.0)]
    write_plan(tmp_path / "square.plan", plan_points)
    p = sectorpilot("mission", "run", tmp_path / "square.plan", *c)
    assert p.returncode == 0, p.stderr
    for k in range(1, 5):
        assert f"item {k}/4" in p.stderr
    assert "landed and disarmed" in p.stderr

    # what the vehicle stored comes back as the same items
    assert sectorpilot("mission", "download", tmp_path / "back.plan", *c).returncode == 0
    sent = parse_plan((tmp_path / "square.plan").read_text(), "sent")
    back = parse_plan((tmp_path / "back.plan").read_text(), "back")
    assert [(i.command, i.frame) for i in back] == [(i.command, i.frame) for i in sent]
    for a, b in zip(sent, back):
        assert b.x == pytest.approx(a.x, abs=2e-7) and b.y == pytest.approx(a.y, abs=2e-7)
        assert b.z == pytest.approx(a.z, abs=1e-4)

    wpl_points = [(-3.0, 2.0)]
    write_wpl(tmp_path / "hop.waypoints", wpl_points)
    p = sectorpilot("mission", "run", tmp_path / "hop.waypoints", *c)
    assert p.returncode == 0, p.stderr
    assert "home row: not uploaded" in p.stderr and "item 3/3" in p.stderr

    assert sectorpilot("mission", "download", tmp_path / "back.txt", *c).returncode == 0
    back = parse_wpl((tmp_path / "back.txt").read_text(), "back")
    assert [(i.command, i.frame) for i in back] == [(22, 3), (16, 1), (21, 3)]
    assert (back[1].x, back[1].y, back[1].z) == pytest.approx((-3.0, 2.0, -ALT), abs=1e-3)

    assert sectorpilot("mission", "clear", *c).returncode == 0
    assert sectorpilot("mission", "download", tmp_path / "empty.txt", *c).returncode == 0
    assert (tmp_path / "empty.txt").read_text().strip() == "QGC WPL 110"

    rows = vehicle.truth()
    for n, e in plan_points + wpl_points:
        assert passed_near(rows, n, e, ALT), (n, e)
    assert max(-r["down"] for r in rows) < ALT + 1.0 + ESTIMATE_V_M
    last = rows[-1]
    assert last["landed"] == 1.0 and math.hypot(last["north"] + 3.0, last["east"] - 2.0) < 1.5, last


def test_mission_upload_only_does_not_fly(vehicle, tmp_path):  # noqa: F811
    c = ("--connect", vehicle.connect)
    write_plan(tmp_path / "m.plan", [(2.0, 0.0)])
    assert sectorpilot("mission", "upload", tmp_path / "m.plan", *c).returncode == 0
    assert sectorpilot("mission", "download", tmp_path / "m.txt", *c).returncode == 0
    assert len(parse_wpl((tmp_path / "m.txt").read_text(), "m")) == 3
    assert not vehicle.listener.get("HEARTBEAT").base_mode & 128


BAD_PLANS = {
    "notjson.plan": ("{mission", "not JSON"),
    "nomission.plan": ('{"fileType": "Plan"}', "no \"mission\" object"),
    "noframe.plan": ('{"mission": {"items": [{"type": "SimpleItem", "command": 16, "params": [0,0,0,0,0,0,0]}]}}',
                     "no 'frame'"),
    "sixparams.plan": ('{"mission": {"items": [{"type": "SimpleItem", "command": 16, "frame": 3, '
                       '"params": [0,0,0,0,0,0]}]}}', "7 numbers"),
    "complex.plan": ('{"mission": {"items": [{"type": "ComplexItem", "complexItemType": "survey"}]}}',
                     "only SimpleItem"),
    "empty.plan": ('{"mission": {"items": []}}', "no items"),
}
BAD_WPLS = {
    "noheader.txt": ("0\t1\t0\t16\t0\t0\t0\t0\t47\t8\t488\t1\n", "first line"),
    "short.txt": ("QGC WPL 110\n0\t1\t0\t16\t0\t0\n", "expected 12"),
    "text.txt": ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\tlat\t8\t488\t1\n", "not a number"),
    "seq.txt": ("QGC WPL 110\n3\t1\t0\t16\t0\t0\t0\t0\t47\t8\t488\t1\n", "seq 3"),
}


@pytest.mark.parametrize("name", sorted(BAD_PLANS) + sorted(BAD_WPLS))
def test_malformed_mission_files_exit_2_one_line(tmp_path, name):
    text, why = {**BAD_PLANS, **BAD_WPLS}[name]
    (tmp_path / name).write_text(text)
    for action in ("run", "upload"):
        p = sectorpilot("mission", action, tmp_path / name, "--timeout", "1", timeout=30)
        assert_one_line_error(p, status=2, contains=why)


def test_missing_mission_file_and_unreachable(tmp_path):
    assert_one_line_error(sectorpilot("mission", "run", tmp_path / "nope.plan"), contains="no such file")
    from gcs_tools.launcher import free_udp_port
    p = sectorpilot("mission", "clear", "--connect", f"udpin://127.0.0.1:{free_udp_port()}",
                    "--timeout", "1", timeout=30)
    assert_one_line_error(p, status=2, contains="no vehicle answered")
