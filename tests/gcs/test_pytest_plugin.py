"""The `sitl` fixture, used from a test project outside this tree, as a user would."""

import subprocess
import sys
import textwrap

USER_TEST = textwrap.dedent('''
    import time
    import pytest
    from pymavlink import mavutil

    @pytest.mark.sitl(airframe="hummingbird", speed="10")
    def test_vehicle_answers_and_takes_off(sitl):
        conn = mavutil.mavlink_connection(sitl.gcs_url, source_system=255)
        hb = conn.wait_heartbeat(timeout=30)
        assert hb is not None and conn.target_system == sitl.sysid
        conn.mav.command_long_send(sitl.sysid, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)      # arm
        conn.mav.command_long_send(sitl.sysid, 1, 22, 0, 0, 0, 0, float("nan"), 0, 0, 3.0)  # takeoff 3 m
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            pos = conn.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=1)
            if pos is not None and pos.z < -2.7:
                break
        else:
            raise AssertionError("never climbed")
        assert sitl.api_url.startswith("udpin://") and sitl.log_dir.is_dir()

    def test_the_cli_option_sets_the_airframe(sitl, request):
        assert request.config.getoption("--sitl-airframe") == "starmac"
        assert sitl.endpoints.sysid == 1

    @pytest.mark.sitl(signing_key=True)
    def test_a_signing_vehicle_answers_a_signed_client_only(sitl):
        conn = mavutil.mavlink_connection(sitl.gcs_url, source_system=255)
        conn.setup_signing(sitl.signing_key)        # no unsigned callback: only signed frames
        hb = conn.wait_heartbeat(timeout=30)
        assert hb is not None and hb.get_signed() and len(sitl.signing_key) == 32
        conn.mav.command_long_send(sitl.sysid, 1, 520, 0, 1, 0, 0, 0, 0, 0, 0)   # capabilities
        assert conn.recv_match(type="AUTOPILOT_VERSION", blocking=True, timeout=10) is not None

    SHARED = dict(shared=True, airframe="hummingbird", speed="10", record=True)
    vehicles = []

    @pytest.mark.sitl(**SHARED)
    def test_shared_first_flies_and_leaves_the_vehicle_in_the_air(sitl):
        vehicles.append(sitl)
        conn = mavutil.mavlink_connection(sitl.gcs_url, source_system=255)
        conn.wait_heartbeat(timeout=30)
        conn.mav.param_set_send(sitl.sysid, 1, b"MIS_TAKEOFF_ALT", 4.0, 9)
        assert conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=10).param_value == 4.0
        conn.mav.command_long_send(sitl.sysid, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)      # arm
        conn.mav.command_long_send(sitl.sysid, 1, 22, 0, 0, 0, 0, float("nan"), 0, 0, float("nan"))
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            pos = conn.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=1)
            if pos is not None and pos.z < -3.7:
                break
        else:
            raise AssertionError("never climbed")
        assert max(-r["down"] for r in sitl.truth()) > 3.7

    def test_between_its_tests_the_shared_vehicle_is_paused():
        """Waiting for its next test, the vehicle costs no CPU: both processes stopped."""
        procs = [vehicles[0].sitl.sim.proc, vehicles[0].sitl.autopilot.proc]

        def stat(proc):
            fields = open(f"/proc/{proc.pid}/stat").read().rsplit(")", 1)[1].split()
            return fields[0], int(fields[11]) + int(fields[12])
        before = [stat(p) for p in procs]
        time.sleep(0.5)
        assert [stat(p) for p in procs] == before and all(s == "T" for s, _ in before)

    @pytest.mark.sitl(**SHARED)
    def test_shared_second_gets_the_same_vehicle_reset_on_the_ground(sitl):
        assert sitl is vehicles[0]                          # no new processes
        rows = sitl.truth()                                 # since the reset: on the ground
        assert rows and all(r["landed"] == 1.0 and r["down"] == 0.0 for r in rows)
        conn = mavutil.mavlink_connection(sitl.gcs_url, source_system=255)
        conn.wait_heartbeat(timeout=30)
        conn.mav.param_request_read_send(sitl.sysid, 1, b"MIS_TAKEOFF_ALT", -1)
        assert conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=10).param_value == 2.5
        t = sitl.reset(north=2.0, yaw_deg=90.0)
        assert t == sitl.reset_time_s and sitl.time_s() >= t
        last = sitl.truth()[-1]
        assert (last["north"], last["east"], last["landed"]) == (2.0, 0.0, 1.0)
''')


def test_the_sitl_fixture_works_from_a_test_outside_the_project(tmp_path):
    """A user's pytest run in a subprocess: four vehicles started one after another (a fixture,
    the command-line option, a signing key, one shared between two tests), each a pair of
    processes aligning its estimator: 25-35 s, more when the suite shares the cores."""
    (tmp_path / "test_user.py").write_text(USER_TEST)
    basetemp = tmp_path / "basetemp"
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           f"--basetemp={basetemp}", str(tmp_path / "test_user.py")],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "6 passed" in proc.stdout
    # the fixture's logs are there, and every vehicle was stopped: no child is left
    assert len(list(basetemp.glob("sitl-logs[0-9]*/*.tlog"))) == 4      # one per vehicle
    leftover = subprocess.run(["pgrep", "-f", f"--log-dir {basetemp}"], capture_output=True, text=True)
    assert leftover.stdout.strip() == ""
