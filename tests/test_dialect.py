"""The sectorpilot MAVLink dialect: generated code, wire format, mavutil by name, stock receivers."""

from __future__ import annotations

import importlib.util
import json
import math
import os
import struct
import subprocess
import sys
import textwrap
import time
import xml.etree.ElementTree as ET
from importlib.metadata import version
from pathlib import Path

import pytest

from autopilot.mavlink import dialect
from autopilot.mavlink.dialect import mavlink as sp

ROOT = Path(__file__).resolve().parent.parent
GEN_SCRIPT = ROOT / "tools" / "gen_dialect.py"
DEFINITIONS = ROOT / "autopilot" / "mavlink" / "message_definitions"
GENERATED = ROOT / "autopilot" / "mavlink" / "dialect" / "sectorpilot.py"

MSG = sp.MAVLink_sector_stability_status_message
CRC_EXTRA = 104          # pinned: changes only if a base field is renamed, retyped or reordered
PAYLOAD_LEN = 30         # uint32 + 6 float + 2 uint8
# MAVLink 2 wire order: fields sorted by type size (stable), no extensions.
WIRE_FIELDS = [("uint32_t", "time_boot_ms"), ("float", "k"), ("float", "a"), ("float", "bound"),
               ("float", "margin"), ("float", "input_energy"), ("float", "a_windowed"),
               ("uint8_t", "loop"), ("uint8_t", "status")]
NAN = float("nan")


def _gen_module():
    spec = importlib.util.spec_from_file_location("gen_dialect", GEN_SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def _same(got: float, want: float) -> bool:
    return math.isnan(got) if math.isnan(want) else got == _f32(want)


@pytest.fixture
def mavutil_state():
    """use_dialect() changes process-global mavutil state: restore it for other tests."""
    from pymavlink import mavutil

    saved_env = os.environ.get("MAVLINK20")
    saved = (mavutil.mavlink, mavutil.current_dialect)
    conns = []
    yield mavutil, conns
    for c in conns:
        c.close()
    mavutil.mavlink, mavutil.current_dialect = saved
    if saved_env is None:
        os.environ.pop("MAVLINK20", None)
    else:
        os.environ["MAVLINK20"] = saved_env


# One report per loop: excited and satisfied, violated, not excited (NaN, status 0), a >= 0.
REPORTS = [
    dict(time_boot_ms=123456, loop=sp.SECTOR_LOOP_ANGULAR_MOMENTUM, k=1.0, a=-0.5, bound=2.0,
         margin=0.5, input_energy=12.25, a_windowed=-0.4375, status=sp.SECTOR_STATUS_SATISFIED),
    dict(time_boot_ms=123457, loop=sp.SECTOR_LOOP_ATTITUDE, k=1.1, a=-1.9993, bound=1 / 1.9993,
         margin=1.1 * 1.9993, input_energy=17.93, a_windowed=-2.1, status=sp.SECTOR_STATUS_VIOLATED),
    dict(time_boot_ms=123458, loop=sp.SECTOR_LOOP_VELOCITY, k=0.2, a=NAN, bound=NAN,
         margin=NAN, input_energy=1e-7, a_windowed=NAN,
         status=sp.SECTOR_STATUS_INSUFFICIENT_EXCITATION),
    dict(time_boot_ms=4294967295, loop=sp.SECTOR_LOOP_POSITION, k=3.0, a=0.25, bound=NAN,
         margin=-0.75, input_energy=1e6, a_windowed=0.0, status=sp.SECTOR_STATUS_SATISFIED),
]


# --------------------------------------------------------------------------- generation

def test_committed_module_matches_regeneration(tmp_path):
    gen = _gen_module()
    fresh = gen.generate()
    out = tmp_path / "sectorpilot.py"
    assert gen.main(["--output", str(out)]) == 0          # the script's write path, into a temp dir
    assert out.read_bytes() == fresh
    committed = GENERATED.read_bytes()
    if committed != fresh:
        header = committed.split(b"\n", 3)[2].decode(errors="replace")
        pytest.fail("autopilot/mavlink/dialect/sectorpilot.py is stale: run "
                    f"`python tools/gen_dialect.py` and commit it (installed pymavlink "
                    f"{version('pymavlink')}; committed file says: {header.strip()})")
    assert b"/tmp" not in committed and str(ROOT).encode() not in committed


def test_generation_validates_the_xml(tmp_path):
    """mavgen's XSD validation is really on: a bad field type is rejected."""
    gen = _gen_module()
    for name in ("development.xml", "common.xml", "standard.xml", "minimal.xml"):
        (tmp_path / name).symlink_to(DEFINITIONS / name)
    bad = (DEFINITIONS / "sectorpilot.xml").read_text().replace(
        'type="float" name="margin"', 'type="float32" name="margin"')
    assert "float32" in bad
    (tmp_path / "sectorpilot.xml").write_text(bad)
    with pytest.raises(gen.GenerationError):
        gen.generate(tmp_path / "sectorpilot.xml")


def test_crc_extra_is_pinned_and_matches_the_wire_definition():
    def mcrf4xx(data: bytes, crc: int = 0xFFFF) -> int:
        for b in data:
            t = (b ^ crc) & 0xFF
            t = (t ^ (t << 4)) & 0xFF
            crc = ((crc >> 8) ^ (t << 8) ^ (t << 3) ^ (t >> 4)) & 0xFFFF
        return crc

    sig = "SECTOR_STABILITY_STATUS " + "".join(f"{t} {n} " for t, n in WIRE_FIELDS)
    crc = mcrf4xx(sig.encode())
    assert (crc & 0xFF) ^ (crc >> 8) == CRC_EXTRA
    assert MSG.crc_extra == CRC_EXTRA
    assert sp.mavlink_map[dialect.MSG_ID].crc_extra == CRC_EXTRA
    assert MSG.ordered_fieldnames == [n for _, n in WIRE_FIELDS]
    assert MSG.unpacker.size == PAYLOAD_LEN


def test_message_id_instance_field_and_xml_metadata():
    assert dialect.MSG_ID == sp.MAVLINK_MSG_ID_SECTOR_STABILITY_STATUS == MSG.id
    assert 62000 <= dialect.MSG_ID <= 62099
    assert MSG.msgname == "SECTOR_STABILITY_STATUS"
    assert MSG.fieldnames == ["time_boot_ms", "loop", "k", "a", "bound", "margin",
                              "input_energy", "a_windowed", "status"]
    assert MSG.instance_field == "loop"
    assert MSG.instance_offset == 28                       # after the uint32 and six floats
    assert MSG.fieldenums_by_name == {"loop": "SECTOR_LOOP", "status": "SECTOR_STATUS"}
    assert MSG.fieldunits_by_name == {"time_boot_ms": "ms"}

    root = ET.fromstring(dialect.xml_text())               # the packaged XML (MAVSDK uses this)
    assert [i.text for i in root.iter("include")] == ["development.xml"]
    (msg,) = [m for m in root.iter("message") if m.get("name") == MSG.msgname]
    assert msg.get("id") == str(dialect.MSG_ID)
    fields = {f.get("name"): f for f in msg.iter("field")}
    assert fields["loop"].get("instance") == "true"
    assert all(f.text and f.text.strip() for f in fields.values())   # every field documented


def test_every_message_is_in_the_reserved_range_and_documented():
    root = ET.fromstring(dialect.xml_text())
    ids = [int(m.get("id")) for m in root.iter("message")]
    assert len(ids) == len(set(ids)) and all(62000 <= i <= 62099 for i in ids), ids
    for m in root.iter("message"):
        assert m.find("description").text.strip(), m.get("name")
        assert all(f.text and f.text.strip() for f in m.iter("field")), m.get("name")


def test_link_security_status_layout():
    cls = sp.MAVLink_link_security_status_message
    assert cls.id == 62002 and cls.instance_field == "link_id"
    assert cls.fieldenums_by_name == {"policy": "LINK_SIGNING_POLICY", "flags": "LINK_SECURITY_FLAGS"}
    assert (sp.LINK_SIGNING_POLICY_OFF, sp.LINK_SIGNING_POLICY_ACCEPT, sp.LINK_SIGNING_POLICY_REQUIRE) == (0, 1, 2)
    msg = cls(5, 2, b"extra0", 2, 7, 1, 2, 3, 4, 5, 6)
    back = sp.MAVLink(None).parse_char(msg.pack(sp.MAVLink(None, 1, 1)))
    assert (back.link_name, back.replayed, back.bad_crc, back.flags) == ("extra0", 5, 6, 7)


def test_failsafe_status_is_pinned_and_carries_the_failsafe_and_the_failures():
    fs = sp.MAVLink_failsafe_status_message
    assert fs.id == 62001 and fs.crc_extra == 199 and fs.unpacker.size == 45
    assert fs.ordered_fieldnames == ["time_boot_ms", "delay", "conditions", "user_custom_mode", "action",
                                     "delayed_action", "cause", "user_takeover", "failure_count",
                                     "failure_unit", "failure_type", "failure_instance"]
    assert fs.fieldenums_by_name["action"] == "FAILSAFE_ACTION"
    assert fs.fieldenums_by_name["failure_unit"] == "FAILURE_UNIT"
    commander = pytest.importorskip("autopilot.commander")
    for a in commander.Action:
        name = {"FALLBACK_STAB": "FALLBACK_STABILIZED"}.get(a.name, a.name)
        assert getattr(sp, "FAILSAFE_ACTION_" + name) == int(a)
    for c in commander.Cause:
        assert getattr(sp, "FAILSAFE_CAUSE_" + c.name) == int(c)
    tx, rx = sp.MAVLink(None, srcSystem=1, srcComponent=1), sp.MAVLink(None)
    msg = fs(1234, sp.FAILSAFE_ACTION_HOLD, sp.FAILSAFE_ACTION_RTL, 3.5, sp.FAILSAFE_CAUSE_GCS_CONNECTION_LOSS,
             sp.FAILSAFE_CONDITION_GCS_LOST, 0x03040000, 0, 1, [101, 0, 0, 0, 0, 0, 0, 0],
             [1] + [0] * 7, [2] + [0] * 7)
    m = rx.decode(bytearray(msg.pack(tx)))
    assert (m.action, m.delayed_action, m.delay, m.failure_count) == (5, 6, 3.5, 1)
    assert list(m.failure_unit[:1]) == [101] and list(m.failure_instance[:1]) == [2]


def test_enums():
    assert (sp.SECTOR_LOOP_ANGULAR_MOMENTUM, sp.SECTOR_LOOP_ATTITUDE,
            sp.SECTOR_LOOP_VELOCITY, sp.SECTOR_LOOP_POSITION) == (0, 1, 2, 3)
    assert (sp.SECTOR_STATUS_INSUFFICIENT_EXCITATION, sp.SECTOR_STATUS_SATISFIED,
            sp.SECTOR_STATUS_VIOLATED) == (0, 1, 2)
    assert {v: e.name for v, e in sp.enums["SECTOR_LOOP"].items() if v < 4} == {
        0: "SECTOR_LOOP_ANGULAR_MOMENTUM", 1: "SECTOR_LOOP_ATTITUDE",
        2: "SECTOR_LOOP_VELOCITY", 3: "SECTOR_LOOP_POSITION"}
    assert {v: e.name for v, e in sp.enums["SECTOR_STATUS"].items() if v < 3} == {
        0: "SECTOR_STATUS_INSUFFICIENT_EXCITATION", 1: "SECTOR_STATUS_SATISFIED",
        2: "SECTOR_STATUS_VIOLATED"}


def test_enums_match_the_monitor():
    stability = pytest.importorskip("autopilot.core.stability")
    assert {l.name: int(l) for l in stability.Loop} == {
        "ANGULAR_MOMENTUM": 0, "ATTITUDE": 1, "VELOCITY": 2, "POSITION": 3}
    for l in stability.Loop:
        assert getattr(sp, "SECTOR_LOOP_" + l.name) == int(l)
    for s in stability.Status:
        assert getattr(sp, "SECTOR_STATUS_" + s.name) == int(s)


def test_codec_roundtrip_without_mavutil():
    """The generated module alone (what the autopilot core uses), incl. MAVLink 2 zero truncation."""
    tx = sp.MAVLink(None, srcSystem=1, srcComponent=1)
    rx = sp.MAVLink(None)
    for r in REPORTS:
        buf = MSG(**r).pack(tx)
        assert buf[0] == 0xFD
        assert buf[7:10] == dialect.MSG_ID.to_bytes(3, "little")
        m = rx.decode(bytearray(buf))
        assert m.get_type() == "SECTOR_STABILITY_STATUS"
        assert all(_same(getattr(m, n), r[n]) if isinstance(r[n], float) else getattr(m, n) == r[n]
                   for n in MSG.fieldnames)
    # trailing zero bytes (here status 0 and loop 0) are not sent; the receiver zero-fills
    zero = dict(REPORTS[2], loop=0, a_windowed=0.0)
    buf = MSG(**zero).pack(tx)
    assert buf[1] == PAYLOAD_LEN - 2 - 4
    m = rx.decode(bytearray(buf))
    assert (m.loop, m.status, m.a_windowed, m.input_energy) == (0, 0, 0.0, _f32(1e-7))


# --------------------------------------------------------------------------- mavutil over UDP

def test_udp_roundtrip_by_name_with_mavutil(mavutil_state):
    mavutil, conns = mavutil_state
    assert dialect.use_dialect() is sp
    assert os.environ["MAVLINK20"] == "1"
    assert mavutil.current_dialect == "sectorpilot" and mavutil.mavlink is sp
    import pymavlink.dialects.v20 as v20
    assert sys.modules["pymavlink.dialects.v20.sectorpilot"] is sp and v20.sectorpilot is sp
    mavutil.set_dialect("sectorpilot")                     # the by-name lookup works on its own
    assert mavutil.mavlink is sp

    rx = mavutil.mavlink_connection("udpin:127.0.0.1:0", dialect="sectorpilot")
    conns.append(rx)
    port = rx.port.getsockname()[1]
    assert port not in (14540, 14550, 4560)                 # a free port, never a default
    tx = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", dialect="sectorpilot",
                                    source_system=1, source_component=1)
    conns.append(tx)
    assert isinstance(rx.mav, sp.MAVLink) and isinstance(tx.mav, sp.MAVLink)

    for r in REPORTS:
        tx.mav.sector_stability_status_send(**r)
    got = [rx.recv_match(type="SECTOR_STABILITY_STATUS", blocking=True, timeout=5) for _ in REPORTS]
    assert None not in got, "SECTOR_STABILITY_STATUS not received over UDP"

    for m, r in zip(got, REPORTS):
        assert m.get_type() == "SECTOR_STABILITY_STATUS"
        assert m.get_msgId() == dialect.MSG_ID
        assert (m.get_srcSystem(), m.get_srcComponent()) == (1, 1)
        assert m.get_msgbuf()[0] == 0xFD
        d = m.to_dict()
        assert set(d) == {"mavpackettype", *MSG.fieldnames}
        for name in MSG.fieldnames:
            want, val = r[name], getattr(m, name)
            assert (_same(val, want) if isinstance(want, float) else val == want), (name, val, want)
    nan_msg = got[2]
    assert all(math.isnan(getattr(nan_msg, n)) for n in ("a", "bound", "margin", "a_windowed"))
    assert sp.enums["SECTOR_LOOP"][got[1].loop].name == "SECTOR_LOOP_ATTITUDE"
    assert sp.enums["SECTOR_STATUS"][got[1].status].name == "SECTOR_STATUS_VIOLATED"
    # `loop` is the instance field: mavutil keeps one cached message per loop (per source system;
    # `rx.messages` is the view for the system whose HEARTBEAT was seen, none here)
    cache = rx.sysid_state[1].messages
    for r in REPORTS:
        assert cache[f"SECTOR_STABILITY_STATUS[{r['loop']}]"].time_boot_ms == r["time_boot_ms"]
    assert cache["SECTOR_STABILITY_STATUS"].loop == REPORTS[-1]["loop"]


STOCK_RECEIVER = textwrap.dedent("""
    import json, sys, time
    from pymavlink import mavutil
    conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", dialect="common")
    print(json.dumps({"port": conn.port.getsockname()[1], "codec": type(conn.mav).__module__}),
          flush=True)
    seen = []
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        m = conn.recv_match(blocking=True, timeout=0.5)
        if m is None:
            continue
        seen.append({"type": m.get_type(), "sysid": m.get_srcSystem()})
        if m.get_type() == "HEARTBEAT":
            break
    print(json.dumps({"seen": seen,
                      "ours_loaded": any(n.split(".")[0] == "autopilot" or n.endswith("sectorpilot")
                                         for n in sys.modules)}), flush=True)
""")


def test_stock_common_receiver_ignores_it_and_still_decodes_heartbeat(mavutil_state, tmp_path):
    """A pymavlink receiver that only knows `common` (separate process, never saw our dialect)."""
    mavutil, conns = mavutil_state
    env = {k: v for k, v in os.environ.items() if k not in ("MAVLINK_DIALECT", "PYTHONPATH")}
    env["MAVLINK20"] = "1"
    proc = subprocess.Popen([sys.executable, "-c", STOCK_RECEIVER], cwd=tmp_path, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        hello = json.loads(proc.stdout.readline() or "{}")
        assert hello.get("codec") == "pymavlink.dialects.v20.common", proc.stderr.read()
        dialect.use_dialect()
        tx = mavutil.mavlink_connection(f"udpout:127.0.0.1:{hello['port']}", dialect="sectorpilot",
                                        source_system=1, source_component=1)
        conns.append(tx)
        deadline = time.monotonic() + 15
        while proc.poll() is None and time.monotonic() < deadline:
            for r in REPORTS:                               # custom messages first ...
                tx.mav.sector_stability_status_send(**r)
            tx.mav.heartbeat_send(sp.MAV_TYPE_QUADROTOR, sp.MAV_AUTOPILOT_GENERIC, 0, 0,
                                  sp.MAV_STATE_ACTIVE)      # ... then a standard one
            time.sleep(0.2)
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err
    result = json.loads(out.strip().splitlines()[-1])
    types = [s["type"] for s in result["seen"]]
    assert not result["ours_loaded"]
    assert types and types[-1] == "HEARTBEAT", types
    assert result["seen"][-1]["sysid"] == 1
    assert "SECTOR_STABILITY_STATUS" not in types
    assert types.count("UNKNOWN_62000") >= len(REPORTS), types   # raw bytes only, no fields
    assert set(types) <= {"UNKNOWN_62000", "HEARTBEAT", "BAD_DATA"}, types


def test_pinned_include_files_are_unmodified():
    import hashlib
    import re

    table = dict(re.findall(r"^\| (\w+\.xml) \| ([0-9a-f]{64}) \|$",
                            (DEFINITIONS / "README.md").read_text(), re.M))
    assert set(table) == {"development.xml", "common.xml", "standard.xml", "minimal.xml"}
    for name, digest in table.items():
        assert hashlib.sha256((DEFINITIONS / name).read_bytes()).hexdigest() == digest, name


def test_stock_cli_tool_via_module_runner(tmp_path):
    """`python -m autopilot.mavlink.dialect mavlogdump --dialect sectorpilot x.tlog` decodes it."""
    mav = sp.MAVLink(None, srcSystem=1, srcComponent=1)
    tlog = tmp_path / "flight.tlog"
    t0 = 1_700_000_000_000_000
    frames = [sp.MAVLink_heartbeat_message(sp.MAV_TYPE_QUADROTOR, 0, 0, 0, sp.MAV_STATE_ACTIVE, 3),
              MSG(**REPORTS[1])]
    tlog.write_bytes(b"".join(struct.pack(">Q", t0 + i) + m.pack(mav) for i, m in enumerate(frames)))
    run = subprocess.run([sys.executable, "-m", "autopilot.mavlink.dialect", "mavlogdump",
                          "--dialect", "sectorpilot", str(tlog)],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert "SECTOR_STABILITY_STATUS {time_boot_ms : 123457, loop : 1," in run.stdout
    assert "UNKNOWN_62000" not in run.stdout


def test_the_reset_command_of_the_dialect_is_the_one_both_ends_of_the_hil_link_use():
    from autopilot.mavlink.dialect import mavlink as dialect
    from mavkit.reset import MAV_CMD_SECTORPILOT_RESET
    assert dialect.MAV_CMD_SECTORPILOT_RESET == MAV_CMD_SECTORPILOT_RESET == 62000
    assert dialect.enums["MAV_CMD"][62000].name == "MAV_CMD_SECTORPILOT_RESET"
