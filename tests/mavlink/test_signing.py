"""MAVLink 2 signing on a ground-station link, against pymavlink's own signing (the stock
common dialect, an independent client): key files, policies, replays, counters,
timestamps across restarts, SETUP_SIGNING."""

from __future__ import annotations

import json
import os
import socket
import stat
import time

import pytest
from pymavlink.dialects.v20 import common as C

from autopilot.__main__ import POLICIES as CLI_POLICIES
from autopilot.mavlink.dialect import mavlink as mav
from autopilot.mavlink.links import UdpLink
from autopilot.mavlink.signing import (NEW_STREAM_WINDOW, POLICIES, RESTART_MARGIN, Signing,
                                       SigningError, load_key, now_timestamp, timestamps_path,
                                       write_key)

KEY = bytes(range(32))
OTHER_KEY = bytes(range(1, 33))


def client(key: bytes | None, link_id: int = 0, timestamp: int | None = None, sysid: int = 255):
    """A pymavlink packer (stock common dialect) signing with ``key`` (None: unsigned)."""
    m = C.MAVLink(None, srcSystem=sysid, srcComponent=190)
    if key is not None:
        m.signing.secret_key = key
        m.signing.sign_outgoing = True
        m.signing.link_id = link_id
        m.signing.timestamp = now_timestamp() if timestamp is None else timestamp
    return m


def arm(m) -> bytes:
    return C.MAVLink_command_long_message(1, 1, C.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                          1, 0, 0, 0, 0, 0, 0).pack(m)


def signed_timestamp(frame: bytes) -> int:
    return int.from_bytes(frame[-12:-6], "little")


def heartbeats(link, n: int = 1) -> list[bytes]:
    """``n`` HEARTBEAT frames as the node sends them on ``link``: packed once, signed by it."""
    msg = C.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3)
    packer = C.MAVLink(None, srcSystem=1, srcComponent=1)
    return [link.sign(msg.pack(packer), msg.crc_extra) for _ in range(n)]


@pytest.fixture
def key_file(tmp_path):
    path = tmp_path / "vehicle.key"
    write_key(path, KEY)
    return path


class Rig:
    """One UdpLink of a Signing vehicle and a raw socket sending to it."""

    def __init__(self, key_path, policy: str, bind: str = "127.0.0.1", wall_s=time.time):
        self.signing = Signing(key_path, wall_s=wall_s)
        self.link = UdpLink("gcs", (bind, 0), None,
                            self.signing.link("gcs", policy, bind, 1, 1))
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))

    def deliver(self, *frames: bytes) -> list:
        for f in frames:
            self.sock.sendto(f, ("127.0.0.1", self.link.local[1]))
        deadline = time.monotonic() + 2.0
        got = []
        while time.monotonic() < deadline:
            got += self.link.receive()
            c = self.link.signing.counters
            if len(got) + c.rejected() + c.bad_crc >= len(frames) and (got or c.rejected()):
                break
            time.sleep(0.005)
        return got

    @property
    def counters(self):
        return self.link.signing.counters

    def close(self):
        self.link.close()
        self.sock.close()
        self.signing.close()


@pytest.fixture
def rig(key_file):
    made = []

    def make(policy="require", path=key_file, **kw):
        r = Rig(path, policy, **kw)
        made.append(r)
        return r
    yield make
    for r in made:
        r.close()


def test_the_command_line_names_the_same_policies():
    assert CLI_POLICIES == POLICIES


# -- the key file ---------------------------------------------------------------------------------
def test_key_file_round_trip_mode_0600_and_bad_files_are_one_line_errors(tmp_path):
    path = tmp_path / "k"
    assert load_key(path) is None                   # not there yet
    write_key(path, KEY)
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert path.read_text().strip() == KEY.hex()
    assert load_key(path) == KEY
    os.chmod(path, 0o640)
    with pytest.raises(SigningError, match="chmod 600"):
        load_key(path)
    for text in ("zz" * 32, KEY.hex()[:-2], KEY.hex() + "00", ""):
        path.write_text(text)
        os.chmod(path, 0o600)
        with pytest.raises(SigningError, match="64 hex digits"):
            load_key(path)


def test_a_policy_other_than_off_needs_a_key_file():
    with pytest.raises(SigningError, match="--signing-key"):
        Signing(None).link("gcs", "require", "127.0.0.1", 1, 1)
    Signing(None).link("gcs", "off", "127.0.0.1", 1, 1)


# -- require ---------------------------------------------------------------------------------------
def test_require_drops_unsigned_accepts_signed_rejects_replays_and_other_keys(rig):
    r = rig("require")
    assert r.deliver(arm(client(None))) == []
    assert r.counters.unsigned_dropped == 1

    good = client(KEY)
    frame = arm(good)
    [msg] = r.deliver(frame)
    assert msg.get_type() == "COMMAND_LONG" and msg.get_signed() and msg.command == 400
    assert r.counters.signed_accepted == 1

    assert r.deliver(frame) == []                   # the same signed bytes again
    assert r.counters.replayed == 1

    assert r.deliver(arm(client(OTHER_KEY))) == []
    assert r.counters.bad_signature == 1

    tampered = bytearray(arm(good))
    tampered[14] ^= 0x01                            # a payload byte (CRC fixed up below)
    crc = C.x25crc(bytes(tampered[1:-15]) + bytes([C.MAVLink_command_long_message.crc_extra])).crc
    tampered[-15:-13] = crc.to_bytes(2, "little")
    assert r.deliver(bytes(tampered)) == []
    assert r.counters.bad_signature == 2

    assert r.deliver(arm(good))[0].get_signed()     # the real client still gets through
    assert (r.counters.signed_accepted, r.counters.unsigned_dropped) == (2, 1)


def test_require_accepts_unsigned_radio_status_only(rig):
    r = rig("require")
    radio = C.MAVLink_radio_status_message(200, 190, 50, 10, 12, 0, 0).pack(client(None))
    [msg] = r.deliver(radio)
    assert msg.get_type() == "RADIO_STATUS"
    heartbeat = C.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3).pack(client(None))
    assert r.deliver(heartbeat) == []
    assert r.link.peers == {}                       # an unsigned sender is not answered


def test_a_forged_frame_with_a_future_timestamp_does_not_lock_out_the_real_client(rig):
    """pymavlink's own check records the stream's timestamp before the signature: a forged
    frame far in the future would make every genuine frame look like a replay."""
    r = rig("require")
    forged = arm(client(OTHER_KEY, timestamp=2 ** 48 - 10))
    assert r.deliver(forged) == []
    assert r.counters.bad_signature == 1
    assert r.deliver(arm(client(KEY)))[0].get_signed()


def test_a_new_stream_more_than_a_minute_old_is_a_replay(rig):
    r = rig("require")
    old = arm(client(KEY, timestamp=now_timestamp() - NEW_STREAM_WINDOW - 100_000))
    assert r.deliver(old) == []
    assert r.counters.replayed == 1


def test_crc_errors_are_counted_on_every_link(rig):
    for policy in ("off", "require"):
        r = rig(policy)
        frame = bytearray(arm(client(None)))
        frame[-1] ^= 0xFF
        assert r.deliver(bytes(frame)) == []
        assert r.counters.bad_crc == 1, policy


# -- accept and off --------------------------------------------------------------------------------
def test_accept_takes_unsigned_and_good_signed_frames_but_checks_signatures(rig):
    r = rig("accept")
    assert len(r.deliver(arm(client(None)))) == 1
    assert r.deliver(arm(client(KEY)))[0].get_signed()
    assert r.deliver(arm(client(OTHER_KEY))) == []
    c = r.counters
    assert (c.unsigned_accepted, c.signed_accepted, c.bad_signature) == (1, 1, 1)


def test_off_takes_everything_without_checking(rig):
    r = rig("off")
    got = r.deliver(arm(client(None)), arm(client(OTHER_KEY)))
    assert len(got) == 2 and not any(m.get_signed() for m in got)
    assert not r.link.signing.signs


# -- outgoing --------------------------------------------------------------------------------------
@pytest.mark.parametrize("policy", ["require", "accept"])
def test_outgoing_frames_verify_with_the_key_in_pymavlink(rig, policy):
    r = rig(policy)
    frames = heartbeats(r.link.signing, 3)
    receiver = C.MAVLink(None)
    receiver.signing.secret_key = KEY               # no unsigned callback: unsigned is refused
    msgs = [receiver.parse_char(f) for f in frames]
    assert all(m is not None and m.get_signed() and m.get_link_id() == 0 for m in msgs)
    assert receiver.signing.goodsig_count == 3
    stamps = [signed_timestamp(f) for f in frames]
    assert stamps == sorted(set(stamps)) and abs(stamps[0] - now_timestamp()) < 200_000
    wrong = C.MAVLink(None)
    wrong.robust_parsing = True
    wrong.signing.secret_key = OTHER_KEY
    assert wrong.parse_char(frames[0]).get_type() == "BAD_DATA"
    assert wrong.signing.badsig_count == 1


def test_each_link_signs_with_its_own_link_id(key_file):
    signing = Signing(key_file)
    links = [signing.link(name, "require", "127.0.0.1", 1, 1) for name in ("gcs", "api", "extra0")]
    assert [heartbeats(link)[0][-13] for link in links] == [0, 1, 2]


# -- timestamps across restarts --------------------------------------------------------------------
def test_timestamps_never_go_back_across_a_restart_even_if_the_clock_does(key_file):
    wall = [time.time()]
    first = Signing(key_file, wall_s=lambda: wall[0])
    link = first.link("gcs", "require", "127.0.0.1", 1, 1)
    frames = heartbeats(link, 1000)
    last = signed_timestamp(frames[-1])
    first.tick(10.0)                                # saves
    saved = json.loads(timestamps_path(key_file).read_text())
    assert saved["timestamp"] >= last
    assert stat.S_IMODE(timestamps_path(key_file).stat().st_mode) == 0o600

    wall[0] -= 3600.0                               # the clock went back an hour
    second = Signing(key_file, wall_s=lambda: wall[0]).link("gcs", "require", "127.0.0.1", 1, 1)
    [again] = heartbeats(second)
    assert signed_timestamp(again) > last
    assert signed_timestamp(again) >= saved["timestamp"] + RESTART_MARGIN


def test_a_frame_accepted_before_a_restart_is_a_replay_after_it(key_file, rig):
    frame = arm(client(KEY))
    r = rig("require")
    assert len(r.deliver(frame)) == 1
    r.close()                                       # saves the streams' timestamps
    after = rig("require")
    assert after.deliver(frame) == []
    assert after.counters.replayed == 1
    assert len(after.deliver(arm(client(KEY)))) == 1


def test_a_corrupt_timestamps_file_is_a_one_line_error(key_file):
    timestamps_path(key_file).write_text("{not json")
    with pytest.raises(SigningError, match="timestamps"):
        Signing(key_file)


# -- SETUP_SIGNING ---------------------------------------------------------------------------------
def setup_signing(m, key: bytes, timestamp: int = 0) -> bytes:
    return C.MAVLink_setup_signing_message(1, 1, key, timestamp).pack(m)


def test_setup_signing_signed_with_the_current_key_rotates_it(rig, key_file):
    r = rig("require")
    new_key = bytes(range(100, 132))
    [msg] = r.deliver(setup_signing(client(KEY), new_key, now_timestamp() + 5))
    r.signing.setup(r.link.signing, msg)
    assert load_key(key_file) == new_key
    assert "installed" in r.signing.take_events()[0].text
    assert r.deliver(arm(client(KEY))) == []                # the old key no longer works
    assert r.deliver(arm(client(new_key)))[0].get_signed()


@pytest.mark.parametrize("case", ["unsigned on accept", "zeros", "off link"])
def test_setup_signing_is_refused_where_it_is_not_allowed(rig, key_file, case):
    policy = {"unsigned on accept": "accept", "zeros": "require", "off link": "off"}[case]
    r = rig(policy)
    frame = (setup_signing(client(None), OTHER_KEY) if case != "zeros" else
             setup_signing(client(KEY), bytes(32)))
    [msg] = r.deliver(frame)
    r.signing.setup(r.link.signing, msg)
    assert load_key(key_file) == KEY
    assert r.signing.take_events()[0].text.startswith("SETUP_SIGNING refused")


def test_the_first_key_is_installed_from_loopback_only(tmp_path, rig):
    path = tmp_path / "new.key"                      # given, not created yet
    r = rig("require", path=path)
    assert not r.link.signing.signs                  # nothing to sign with yet
    assert r.deliver(arm(client(None))) == []        # require without a key: nothing gets in
    [msg] = r.deliver(setup_signing(client(None), KEY, now_timestamp()))
    r.signing.setup(r.link.signing, msg)
    assert load_key(path) == KEY
    assert r.link.signing.signs
    assert r.deliver(arm(client(KEY)))[0].get_signed()


def test_the_first_key_is_refused_on_a_link_other_machines_reach(tmp_path):
    path = tmp_path / "new.key"
    signing = Signing(path)
    link = signing.link("gcs", "accept", "0.0.0.0", 1, 1)
    msg = link.parser().parse_char(setup_signing(client(None), KEY))
    signing.setup(link, msg)
    assert load_key(path) is None
    assert "reachable from other machines" in signing.take_events()[0].text


# -- reports ---------------------------------------------------------------------------------------
def test_counters_are_reported_twice_a_second_and_a_warning_at_most_once_per_interval(rig):
    r = rig("require")
    r.deliver(arm(client(None)), arm(client(OTHER_KEY)))
    [status] = r.signing.report(100.0, 1234)
    assert status.get_type() == "LINK_SECURITY_STATUS"
    assert (status.link_name, status.policy, status.unsigned_dropped, status.bad_signature) == (
        "gcs", mav.LINK_SIGNING_POLICY_REQUIRE, 1, 1)
    assert status.flags & mav.LINK_SECURITY_FLAGS_SIGNING_OUTGOING
    assert not status.flags & mav.LINK_SECURITY_FLAGS_EXPOSED
    [warning] = r.signing.take_events()
    assert "2 frames rejected" in warning.text
    assert r.signing.report(100.4, 1234) == []      # within the period
    r.deliver(arm(client(None)))
    assert len(r.signing.report(101.0, 1234)) == 1
    assert r.signing.take_events() == []            # the next warning waits for its interval
    r.signing.report(106.0, 1234)
    assert "1 frame rejected" in r.signing.take_events()[0].text
    # it packs and decodes as the dialect says
    packed = status.pack(mav.MAVLink(None, 1, 1))
    assert mav.MAVLink(None).parse_char(packed).unsigned_dropped == 1


def test_setup_signing_with_a_timestamp_beyond_48_bits_is_refused(rig):
    """It would have pushed the link's timestamp past what pymavlink can pack: the next
    outgoing frame raised struct.error out of the node's loop."""
    r = rig("require")
    [msg] = r.deliver(setup_signing(client(KEY), OTHER_KEY, 2 ** 64 - 1))
    r.signing.setup(r.link.signing, msg)
    assert "48 bits" in r.signing.take_events()[0].text
    heartbeats(r.link.signing, 3)
