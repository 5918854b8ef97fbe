"""``sectorpilot sitl --count``, ``python -m autopilot --count`` and ``python -m sim --count``:
bad values exit 2 with one line, before any port is bound; the homes of a fleet."""

from __future__ import annotations

import subprocess
import sys

import pytest

from gcs_tools.cli import UsageError
from gcs_tools.launcher import DEFAULT_HOME, SitlOptions, grid_homes
from gcs_tools.sitl_cmd import read_homes
from mavkit.geo import geodetic_to_ned


def one_line_exit_2(argv: list[str], *needles: str) -> str:
    proc = subprocess.run([sys.executable, *argv], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    err = proc.stderr.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for needle in needles:
        assert needle in err, err
    return err


@pytest.mark.parametrize("args, needles", [
    (["--count", "0"], ("--count",)),
    (["--count", "11"], ("--instance/--count", "14550", "--api-port")),
    (["--instance", "10"], ("--instance/--count", "instance 10", "14550")),
    (["--instance", "8", "--count", "3"], ("instance 10",)),
    (["--instance", "-1"], ("--instance/--count",)),
    (["--count", "3", "--api-port", "18569"], ("--instance/--count", "18570")),
    (["--count", "2", "--spacing", "-1"], ("--spacing",)),
    (["--count", "2", "--spacing", "nan"], ("--spacing",)),
    (["--count", "2", "--signing-key", "x.key"], ("--signing-key", "one key file per vehicle")),
    (["--count", "2", "--homes", "/nonexistent/homes.csv"], ("/nonexistent/homes.csv", "no such file")),
    (["--count", "2", "--home", "95,8,488"], ("--home",)),
])
def test_bad_fleet_arguments_of_sitl_exit_2_with_one_line(args, needles):
    one_line_exit_2(["-m", "gcs_tools", "sitl", *args], *needles)


@pytest.mark.parametrize("text, needles", [
    ("47.39,8.54,488\n47.39,8.55\n", ("line 2", "three numbers")),
    ("47.39,8.54,488\n", ("1 homes for --count 2",)),
    ("47.39,8.54,488\n91,8.55,488\n", ("line 2", "latitude")),
    ("lat,lon,alt\n47.39,8.54,488\n47.39,x,488\n", ("line 3",)),
])
def test_bad_homes_csv_exits_2_naming_the_file_and_the_row(tmp_path, text, needles):
    path = tmp_path / "homes.csv"
    path.write_text(text)
    err = one_line_exit_2(["-m", "gcs_tools", "sitl", "--count", "2", "--homes", str(path)], *needles)
    assert str(path) in err


def test_bad_homes_toml_exits_2(tmp_path):
    path = tmp_path / "homes.toml"
    path.write_text("[[vehicle]]\nlat = 47.39\nlon = 8.54\n")
    one_line_exit_2(["-m", "gcs_tools", "sitl", "--count", "1", "--homes", str(path)],
                    "vehicle 1", "lat, lon and alt")
    path.write_text("[[vehicle]\n")
    one_line_exit_2(["-m", "gcs_tools", "sitl", "--count", "1", "--homes", str(path)], "not TOML")


def test_homes_from_csv_with_header_and_comments_and_from_toml(tmp_path):
    csv_path = tmp_path / "homes.csv"
    csv_path.write_text("lat,lon,alt\n# two vehicles\n47.5, 8.5, 400\n\n47.6,8.6,410.5  # the second\n")
    assert read_homes(csv_path, 2) == ["47.5,8.5,400.0", "47.6,8.6,410.5"]
    toml_path = tmp_path / "homes.toml"
    toml_path.write_text("[[vehicle]]\nlat = 47.5\nlon = 8.5\nalt = 400\n[[vehicle]]\nlat = 47.6\nlon = 8.6\nalt = 410.5\n")
    assert read_homes(toml_path, 2) == ["47.5,8.5,400.0", "47.6,8.6,410.5"]
    with pytest.raises(UsageError, match="2 homes for --count 3"):
        read_homes(toml_path, 3)


def test_grid_homes_are_spacing_apart_north_and_east_row_by_row():
    homes = grid_homes(DEFAULT_HOME, 5, 10.0)              # 3 columns: rows of 3
    origin = tuple(float(v) for v in DEFAULT_HOME.split(","))
    ne = [geodetic_to_ned(*(float(v) for v in h.split(",")), origin)[:2] for h in homes]
    expected = [(0, 0), (0, 10), (0, 20), (10, 0), (10, 10)]
    for (n, e), (en, ee) in zip(ne, expected):
        assert abs(n - en) < 0.01 and abs(e - ee) < 0.01, (n, e, en, ee)
    assert grid_homes(DEFAULT_HOME, 1, 10.0)[0].split(",")[:2] == [f"{origin[0]:.7f}", f"{origin[1]:.7f}"]


def test_fleet_records_one_file_per_vehicle(tmp_path):
    o = SitlOptions(count=3, instance=2, record=tmp_path / "truth.csv", api_port=30000)
    assert [o.vehicle_record(k).name for k in range(3)] == ["truth-i2.csv", "truth-i3.csv", "truth-i4.csv"]
    assert SitlOptions(record=tmp_path / "t.csv").vehicle_record(0) == tmp_path / "t.csv"


@pytest.mark.parametrize("args, needles", [
    (["--count", "0"], ("--count",)),
    (["--instance", "10"], ("14550",)),
    (["--count", "2", "--sysid", "7"], ("--sysid",)),
    (["--count", "3", "--hil", "127.0.0.1:1", "--hil", "127.0.0.1:2"], ("--hil given 2 times for 3",)),
    (["--count", "3", "--home", "47,8,400", "--home", "47,8,401"], ("--home given 2 times for 3",)),
    (["--count", "2", "--signing-key", "x.key"], ("--signing-key",)),
])
def test_bad_fleet_arguments_of_the_autopilot_exit_2(args, needles):
    one_line_exit_2(["-m", "autopilot", *args], *needles)


@pytest.mark.parametrize("args, needles", [
    (["--count", "0"], ("--count",)),
    (["--count", "2", "--record", "one.csv"], ("--record", "once per vehicle")),
    (["--count", "3", "--home", "47,8,400", "--home", "47,8,401"], ("--home given 2 times for 3",)),
    (["--count", "3", "--hil-port", "65534"], ("65535",)),
])
def test_bad_fleet_arguments_of_the_simulator_exit_2(args, needles):
    one_line_exit_2(["-m", "sim", "--airframe", "starmac", *args], *needles)


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (from /proc)."""
    from pathlib import Path
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def test_sitl_count_prints_the_table_and_ctrl_c_stops_every_process(tmp_path):
    """`sectorpilot sitl --count 3 --per-process 2`: two process pairs hosting three vehicles,
    each aligning its estimator at speed 1 (what the command runs by default), before Ctrl-C
    stops them (about 30 s)."""
    import os
    import signal
    import time

    from gcs_tools.launcher import free_udp_port, free_udp_port_range

    gcs, api = free_udp_port(), free_udp_port_range(3)
    proc = subprocess.Popen([sys.executable, "-m", "gcs_tools", "sitl", "--count", "3", "--per-process", "2",
                             "--spacing", "8", "--gcs-port", str(gcs), "--api-port", str(api),
                             "--hil-port", "0", "--gcs-local-port", "0", "--api-local-port", "0",
                             "--log-dir", str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    try:
        lines = []
        deadline = time.monotonic() + 120
        while not any("Ctrl-C stops every vehicle" in line for line in lines):
            assert time.monotonic() < deadline and proc.poll() is None, "".join(lines)
            lines.append(proc.stdout.readline())
        children = _children(proc.pid)
        assert len(children) == 4                        # two pairs: 2 + 1 vehicles
        table = "".join(lines)
        assert "3 vehicles (starmac) are up, speed 1, in 2 simulator/autopilot process pairs" in table
        assert f"UDP {gcs} (every vehicle)" in table
        rows = [line.split() for line in lines if line.strip()[:1].isdigit()]
        assert [(r[0], r[1], r[4]) for r in rows] == [("0", "1", str(api)), ("1", "2", str(api + 1)),
                                                       ("2", "3", str(api + 2))]
        assert rows[0][6:8] == ["47.3977420,", "8.5455940,"]
        proc.send_signal(signal.SIGINT)                  # Ctrl-C
        assert proc.wait(30) in (0, 1)
        time.sleep(0.5)
        for pid in children:
            assert not os.path.exists(f"/proc/{pid}") or "Z" in open(f"/proc/{pid}/stat").read().split()[2], pid
        assert len(list(tmp_path.glob("*.tlog"))) == 3    # one log per vehicle
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
