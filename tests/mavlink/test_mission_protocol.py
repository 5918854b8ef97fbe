"""MissionProtocol: upload, download, retries and time-outs, validation, clear, current."""

import math

import pytest

from autopilot.mavlink.dialect import mavlink as mav
from autopilot.mavlink.mission_protocol import MissionProtocol, MissionStore, item_from_int
from autopilot.navigator import mission_items as mi

GCS = (245, 190)            # MAVSDK
QGC = (255, 190)
LAT, LON = 473977420, 85455940


def wire(msg, src=GCS):
    """The message as the other side receives it: packed by its sender and parsed again."""
    packer = mav.MAVLink(None, srcSystem=src[0], srcComponent=src[1])
    parser = mav.MAVLink(None)
    parser.robust_parsing = True
    return parser.parse_char(msg.pack(packer))


class Vehicle:
    """The callbacks, recording what the protocol hands over."""

    def __init__(self, items=(), refusal=None):
        self.items, self.missions, self.current, self.refusal = list(items), [], [], refusal

    def on_mission(self, items):
        if self.refusal:
            return self.refusal
        self.items = items
        self.missions.append(items)
        return None

    def set_current(self, seq):
        self.current.append(seq)
        return self.refusal


def make(vehicle=None, **kwargs):
    vehicle = vehicle or Vehicle()
    protocol = MissionProtocol(1, 1, vehicle.on_mission, lambda: vehicle.items, vehicle.set_current,
                               **kwargs)
    return protocol, vehicle


def send(protocol, msg, now_s=0.0, src=GCS):
    """Deliver msg from src; our answers as src receives them."""
    return [wire(m, (1, 1)) for m in protocol.handle(wire(msg, src), now_s)]


def item_int(seq, command=16, frame=3, x=LAT, y=LON, z=10.0, p=(0.0, 1.0, 0.0, math.nan),
             mission_type=0, target=(1, 1)):
    return mav.MAVLink_mission_item_int_message(target[0], target[1], seq, frame, command,
                                                int(seq == 0), 1, *p, x, y, z, mission_type)


def count(n, mission_type=0, target=(1, 1)):
    return mav.MAVLink_mission_count_message(target[0], target[1], n, mission_type)


def mavsdk_mission_py():
    """The 25 MAVLink items of MAVSDK 4.1.0's asyncio mission.py (mavsdk-contract §8.5)."""
    def waypoint(k):
        return dict(command=16, frame=3, x=LAT + 1000 * k, y=LON + 1000 * k, z=10.0,
                    p=(0.0, 1.0, 0.0, math.nan))
    speed = dict(command=178, frame=2, x=0, y=0, z=math.nan, p=(1.0, 5.0, -1.0, 0.0))
    gimbal = lambda command: dict(command=command, frame=2, x=0, y=0, z=0.0, p=(-45.0, 0.0, 0.0, 0.0))
    specs = [waypoint(0), speed, gimbal(1001), gimbal(1000)]
    for k, camera in enumerate((2000, 2500, 2501, 2000, 2001), start=1):
        specs += [waypoint(k), speed, gimbal(1000), dict(command=camera, frame=2, x=0, y=0, z=0.0,
                                                         p=(0.0, 0.0, 0.0, 0.0))]
    specs.append(gimbal(1001))
    return [item_int(seq, **spec) for seq, spec in enumerate(specs)]


def upload(protocol, items, src=GCS, now_s=0.0, mission_type=0):
    """A well-behaved client: answer every request with the item asked for; the last answers."""
    answers = send(protocol, count(len(items), mission_type), now_s, src)
    requested = []
    while answers and answers[0].get_type() == "MISSION_REQUEST_INT":
        requested.append(answers[0])
        answers = send(protocol, items[answers[0].seq], now_s, src)
    return requested, answers


def download(protocol, src=QGC, mission_type=0):
    (n,) = send(protocol, mav.MAVLink_mission_request_list_message(1, 1, mission_type), src=src)
    assert (n.get_type(), n.target_system, n.target_component, n.mission_type) == (
        "MISSION_COUNT", *src, mission_type)
    items = [send(protocol, mav.MAVLink_mission_request_int_message(1, 1, seq, mission_type),
                  src=src)[0] for seq in range(n.count)]
    assert send(protocol, mav.MAVLink_mission_ack_message(1, 1, 0, mission_type), src=src) == []
    return items


def types(answers):
    return [m.get_type() for m in answers]


def ack(answers):
    (a,) = [m for m in answers if m.get_type() == "MISSION_ACK"]
    return a.type


WIRE_FIELDS = ("seq", "frame", "command", "autocontinue", "param1", "param2", "param3", "param4",
               "x", "y", "z", "mission_type")


def same(a, b):
    """Equal MISSION_ITEM_INT content, NaN equal to NaN."""
    return all(getattr(a, f) == getattr(b, f) or (isinstance(getattr(a, f), float)
               and math.isnan(getattr(a, f)) and math.isnan(getattr(b, f))) for f in WIRE_FIELDS)


# -- upload --------------------------------------------------------------------------------
def test_mavsdk_25_item_mission_is_requested_in_order_and_accepted():
    protocol, vehicle = make()
    items = mavsdk_mission_py()
    requested, final = upload(protocol, items)
    assert [r.seq for r in requested] == list(range(25))
    assert {(r.target_system, r.target_component, r.mission_type) for r in requested} == {(*GCS, 0)}
    (a,) = final
    assert (a.get_type(), a.type, a.mission_type, a.target_system, a.target_component) == (
        "MISSION_ACK", mav.MAV_MISSION_ACCEPTED, 0, *GCS)
    (mission,) = vehicle.missions
    assert [(i.command, i.frame) for i in mission[:4]] == [(16, 3), (178, 2), (1001, 2), (1000, 2)]
    assert [i.seq for i in mission] == list(range(25)) and not protocol.uploading


def test_download_round_trip_equals_upload():
    protocol, _ = make()
    items = mavsdk_mission_py()
    upload(protocol, items)
    downloaded = download(protocol)
    assert types(downloaded) == ["MISSION_ITEM_INT"] * 25
    assert all(same(d, wire(u)) for d, u in zip(downloaded, items))
    assert {(d.target_system, d.target_component) for d in downloaded} == {QGC}


def test_legacy_mission_item_is_accepted_and_downloaded_as_int():
    protocol, vehicle = make()
    legacy = [mav.MAVLink_mission_item_message(1, 1, 0, 3, 16, 1, 1, 0, 1, 0, 0, 47.397742,
                                               8.545594, 10.0, 0)]
    _, final = upload(protocol, legacy)
    assert ack(final) == mav.MAV_MISSION_ACCEPTED
    (item,) = download(protocol)
    sent = wire(legacy[0])                  # float32 degrees: about 1 m of resolution
    assert (item.x, item.y) == (round(sent.x * 1e7), round(sent.y * 1e7))
    assert abs(item.x - 473977420) < 20 and vehicle.items[0].x == item.x


def test_local_frame_items_are_stored_in_metres_and_round_trip():
    protocol, vehicle = make()
    local = item_int(0, frame=mi.FRAME_LOCAL_NED, x=123_456, y=-20_000, z=-5.0)
    upload(protocol, [local])
    assert (vehicle.items[0].x, vehicle.items[0].y) == (12.3456, -2.0)
    assert same(download(protocol)[0], wire(local))


def test_mavproxy_home_row_is_stored_as_item_zero():
    """MAVProxy `wp load` sends WPL line 0 (ArduPilot's home) as seq 0: PX4 keeps it as item 0."""
    protocol, vehicle = make()
    home = item_int(0, frame=0, z=488.0, p=(0.0, 0.0, 0.0, 0.0))
    _, final = upload(protocol, [home, item_int(1)])
    assert ack(final) == mav.MAV_MISSION_ACCEPTED
    assert [(i.seq, i.frame, i.z) for i in vehicle.items] == [(0, 0, 488.0), (1, 3, 10.0)]


def test_out_of_order_item_is_re_requested_and_not_stored():
    protocol, vehicle = make()
    items = [item_int(s) for s in range(3)]
    send(protocol, count(3))
    send(protocol, items[0])
    (again,) = send(protocol, items[2])
    assert (again.get_type(), again.seq) == ("MISSION_REQUEST_INT", 1)
    send(protocol, items[1])
    assert ack(send(protocol, items[2])) == mav.MAV_MISSION_ACCEPTED
    assert [i.seq for i in vehicle.items] == [0, 1, 2]


def test_retransmitted_item_is_not_stored_twice():
    protocol, vehicle = make()
    items = [item_int(s) for s in range(2)]
    send(protocol, count(2))
    send(protocol, items[0])
    (again,) = send(protocol, items[0])        # our request for 1 was lost: MAVSDK resends 0
    assert again.seq == 1
    assert ack(send(protocol, items[1])) == mav.MAV_MISSION_ACCEPTED
    assert len(vehicle.items) == 2


def test_too_many_wrong_items_end_with_invalid_sequence_and_keep_the_old_mission():
    old = [item_from_int(wire(item_int(0)))]
    protocol, vehicle = make(Vehicle(old))
    send(protocol, count(3))
    answers = [send(protocol, item_int(2)) for _ in range(6)]
    assert [types(a) for a in answers[:5]] == [["MISSION_REQUEST_INT"]] * 5
    assert ack(answers[5]) == mav.MAV_MISSION_INVALID_SEQUENCE
    assert vehicle.items == old and vehicle.missions == [] and not protocol.uploading


def test_silence_is_re_requested_then_cancelled():
    protocol, vehicle = make()
    send(protocol, count(2), now_s=10.0)
    assert protocol.poll(10.4) == []
    re_requests = []
    for k in range(1, 6):
        (r,) = protocol.poll(10.0 + 0.5 * k)
        re_requests.append((r.get_type(), r.seq, r.target_system))
    assert re_requests == [("MISSION_REQUEST_INT", 0, 245)] * 5
    (cancel,) = [wire(m, (1, 1)) for m in protocol.poll(13.0)]
    assert (cancel.type, cancel.target_system, cancel.target_component) == (
        mav.MAV_MISSION_OPERATION_CANCELLED, *GCS)
    assert protocol.poll(20.0) == [] and vehicle.missions == []


def test_progress_restarts_the_retry_budget():
    protocol, _ = make()
    items = [item_int(s) for s in range(2)]
    send(protocol, count(2), now_s=0.0)
    for k in range(1, 6):
        assert types(protocol.poll(0.5 * k)) == ["MISSION_REQUEST_INT"]
    send(protocol, items[0], now_s=2.6)
    assert [m.seq for m in protocol.poll(3.1)] == [1]
    assert ack(send(protocol, items[1], now_s=3.2)) == mav.MAV_MISSION_ACCEPTED


@pytest.mark.parametrize("bad,result", [
    (item_int(1, command=31010), mav.MAV_MISSION_UNSUPPORTED),
    (item_int(1, frame=10), mav.MAV_MISSION_UNSUPPORTED_FRAME),            # GLOBAL_TERRAIN_ALT
    (item_int(1, x=950_000_000), mav.MAV_MISSION_INVALID_PARAM5_X),
    (item_int(1, z=math.nan), mav.MAV_MISSION_INVALID_PARAM7),
    (item_int(1, command=19, p=(math.nan, 0.0, 0.0, 0.0)), mav.MAV_MISSION_INVALID_PARAM1),
    (item_int(1, command=93, frame=2, p=(math.inf, -1.0, -1.0, -1.0)), mav.MAV_MISSION_INVALID_PARAM1),
    # PX4's one parameter check at upload: the ROI mode of DO_SET_ROI / NAV_ROI
    (item_int(1, command=201, frame=2, x=0, y=0, p=(3.0, 0.0, 0.0, 0.0)), mav.MAV_MISSION_INVALID_PARAM1),
    (item_int(1, command=80, p=(1.0, 0.0, 0.0, 0.0)), mav.MAV_MISSION_INVALID_PARAM1),
    (item_int(1, command=177, frame=2, x=0, y=0, p=(0.0, -1.0, 0.0, 0.0)), mav.MAV_MISSION_INVALID_PARAM2),
    (item_int(1, command=177, frame=2, x=0, y=0, p=(math.nan, 1.0, 0.0, 0.0)), mav.MAV_MISSION_INVALID_PARAM1),
    # accepted by PX4 at upload, then refused by its feasibility check: refused here at once
    (item_int(1, command=112, frame=2, x=0, y=0, p=(5.0, 0.0, 0.0, 0.0)), mav.MAV_MISSION_UNSUPPORTED),
    (mav.MAVLink_mission_item_message(1, 1, 1, 3, 16, 0, 1, 0, 0, 0, 0, math.nan, 8.5, 10.0, 0),
     mav.MAV_MISSION_INVALID_PARAM5_X),
    (mav.MAVLink_mission_item_message(1, 1, 1, 3, 16, 0, 1, 0, 0, 0, 0, 47.3, math.inf, 10.0, 0),
     mav.MAV_MISSION_INVALID_PARAM6_Y),
    (mav.MAVLink_mission_item_message(1, 1, 1, 1, 16, 0, 1, 0, 0, 0, 0, 1e6, 0.0, -5.0, 0),
     mav.MAV_MISSION_INVALID_PARAM5_X),                    # local x does not fit MISSION_ITEM_INT
])
def test_invalid_item_is_refused_with_its_result_and_ends_the_upload(bad, result):
    old = [item_from_int(wire(item_int(0)))]
    protocol, vehicle = make(Vehicle(old))
    send(protocol, count(3))
    send(protocol, item_int(0))
    answers = send(protocol, bad)
    assert ack(answers) == result and not protocol.uploading
    assert send(protocol, item_int(2)) == [] and protocol.poll(10.0) == []
    assert vehicle.items == old and vehicle.missions == []


# Parameters PX4 ignores at upload (MavlinkMissionManager::parse_mavlink_mission_item), with
# the items PX4 multicopter plans use: accepted, as PX4 does.
PX4_ACCEPTS = [
    dict(command=16, p=(0.0, 2.0, 5.0, math.nan)),                     # NAV_WAYPOINT param3 (pass radius)
    dict(command=16, p=(math.nan, math.nan, math.nan, math.nan)),      # all NaN (NAV_ACC_RAD, no hold)
    dict(command=20, frame=2, x=0, y=0, z=0.0, p=(1.0, 2.0, 3.0, 4.0)),  # NAV_RETURN_TO_LAUNCH params
    dict(command=93, frame=2, x=0, y=0, z=0.0, p=(2.0, -1.0, -1.0, -1.0)),  # NAV_DELAY (MAVSDK's)
    dict(command=93, frame=2, x=7, y=8, z=9.0, p=(-1.0, 12.0, 30.0, 0.0)),  # time of day: no wait, as PX4
    dict(command=22, p=(15.0, 3.0, 0.0, math.nan)),                    # NAV_TAKEOFF param1 pitch, param2
    dict(command=31, p=(1.0, 5.0, 0.0, 0.0)),                          # NAV_LOITER_TO_ALT
    dict(command=177, frame=2, x=0, y=0, z=0.0, p=(0.0, 2.0, 0.0, 0.0)),   # DO_JUMP
    dict(command=179, frame=2, x=0, y=0, z=0.0, p=(1.0, 0.0, 0.0, 0.0)),   # DO_SET_HOME here
    dict(command=201, frame=2, x=0, y=0, z=0.0, p=(2.0, 0.0, 1.0, 0.0)),   # DO_SET_ROI WPINDEX
    dict(command=195, p=(0.0, 0.0, 0.0, 0.0)),                         # DO_SET_ROI_LOCATION
    dict(command=197, frame=2, x=0, y=0, z=0.0, p=(0.0, 0.0, 0.0, 0.0)),   # DO_SET_ROI_NONE
    dict(command=203, frame=2, x=0, y=0, z=0.0, p=(0.0, 0.0, 0.0, 0.0)),   # DO_DIGICAM_CONTROL
    dict(command=189, frame=2, x=0, y=0, z=0.0, p=(0.0, 0.0, 0.0, 0.0)),   # DO_LAND_START
    dict(command=214, frame=2, x=0, y=0, z=0.0, p=(2.0, 0.0, 0.0, 0.0)),   # DO_SET_CAM_TRIGG_INTERVAL
]


@pytest.mark.parametrize("spec", PX4_ACCEPTS)
def test_items_and_parameters_px4_accepts_are_accepted(spec):
    protocol, vehicle = make()
    requested, final = upload(protocol, [item_int(0), item_int(1, **spec)])
    assert ack(final) == mav.MAV_MISSION_ACCEPTED and len(vehicle.missions) == 1
    assert vehicle.items[1].command == spec["command"]


def test_do_jump_to_an_item_the_mission_does_not_have_is_refused_when_the_count_is_complete():
    protocol, vehicle = make()
    jump = item_int(1, command=177, frame=2, x=0, y=0, z=0.0, p=(2.0, 1.0, 0.0, 0.0))
    requested, final = upload(protocol, [item_int(0), jump])
    assert len(requested) == 2 and ack(final) == mav.MAV_MISSION_INVALID_PARAM1
    text = "".join(m.text for m in final if m.get_type() == "STATUSTEXT")
    assert "DO_JUMP to item 2" in text and vehicle.missions == []


def test_new_count_restarts_the_upload():
    protocol, vehicle = make()
    send(protocol, count(3))
    send(protocol, item_int(0, z=99.0))
    (restart,) = send(protocol, count(1), src=QGC)
    assert (restart.seq, restart.target_system) == (0, QGC[0])
    assert send(protocol, item_int(1)) == []             # the old client's items are ignored
    assert ack(send(protocol, item_int(0), src=QGC)) == mav.MAV_MISSION_ACCEPTED
    assert [i.z for i in vehicle.items] == [10.0]


def test_count_zero_clears_and_too_many_items_is_no_space():
    protocol, vehicle = make(Vehicle([item_from_int(wire(item_int(0)))]))
    assert ack(send(protocol, count(mi.MAX_ITEMS + 1))) == mav.MAV_MISSION_NO_SPACE
    assert not protocol.uploading and len(vehicle.items) == 1
    assert ack(send(protocol, count(0))) == mav.MAV_MISSION_ACCEPTED
    assert vehicle.missions == [[]]


def test_lost_final_ack_is_repeated_for_the_retransmitted_last_item():
    protocol, vehicle = make()
    items = [item_int(s) for s in range(2)]
    upload(protocol, items)
    assert ack(send(protocol, items[1])) == mav.MAV_MISSION_ACCEPTED
    assert len(vehicle.missions) == 1


def test_gcs_cancel_ends_the_upload():
    protocol, vehicle = make()
    send(protocol, count(2))
    assert send(protocol, mav.MAVLink_mission_ack_message(1, 1, mav.MAV_MISSION_OPERATION_CANCELLED, 0)) == []
    assert not protocol.uploading and protocol.poll(5.0) == [] and vehicle.missions == []


def test_refused_mission_is_denied_with_a_statustext():
    protocol, vehicle = make(Vehicle(refusal="mission running"))
    _, final = upload(protocol, [item_int(0)])
    assert ack(final) == mav.MAV_MISSION_DENIED
    assert "mission running" in [m.text for m in final if m.get_type() == "STATUSTEXT"][0]


@pytest.mark.parametrize("target", [(2, 1), (1, 2)])
def test_messages_for_another_system_or_component_are_ignored(target):
    protocol, _ = make()
    assert send(protocol, count(2, target=target)) == [] and not protocol.uploading
    assert send(protocol, mav.MAVLink_mission_request_list_message(*target, 0)) == []


# -- download, clear, current ---------------------------------------------------------------
def test_download_answers_both_request_forms_with_item_int_and_refuses_bad_seq():
    protocol, _ = make()
    upload(protocol, [item_int(0), item_int(1)])
    (legacy,) = send(protocol, mav.MAVLink_mission_request_message(1, 1, 1, 0))
    assert (legacy.get_type(), legacy.seq) == ("MISSION_ITEM_INT", 1)
    (bad,) = send(protocol, mav.MAVLink_mission_request_int_message(1, 1, 2, 0))
    assert (bad.get_type(), bad.type) == ("MISSION_ACK", mav.MAV_MISSION_INVALID_SEQUENCE)


def test_empty_mission_downloads_as_count_zero():
    protocol, _ = make()
    assert download(protocol) == []


@pytest.mark.parametrize("mission_type", [0, 255])
def test_clear_all_clears_and_acks(mission_type):
    protocol, vehicle = make(Vehicle([item_from_int(wire(item_int(0)))]))
    send(protocol, count(2))
    answers = send(protocol, mav.MAVLink_mission_clear_all_message(1, 1, mission_type))
    assert ack(answers) == mav.MAV_MISSION_ACCEPTED and answers[0].mission_type == mission_type
    assert vehicle.missions == [[]] and not protocol.uploading


def test_set_current_calls_back_and_answers_mission_current():
    vehicle = Vehicle([item_from_int(wire(item_int(s))) for s in range(3)])
    protocol, _ = make(vehicle, mission_state=lambda: mav.MISSION_STATE_ACTIVE)
    (current,) = send(protocol, mav.MAVLink_mission_set_current_message(1, 1, 2))
    assert (current.get_type(), current.seq, current.total, current.mission_state) == (
        "MISSION_CURRENT", 2, 3, mav.MISSION_STATE_ACTIVE)
    assert vehicle.current == [2]
    (text,) = send(protocol, mav.MAVLink_mission_set_current_message(1, 1, 3))
    assert text.get_type() == "STATUSTEXT" and vehicle.current == [2]
    vehicle.refusal = "not in mission mode"
    (text,) = send(protocol, mav.MAVLink_mission_set_current_message(1, 1, 1))
    assert "not in mission mode" in text.text


def test_set_current_answers_the_item_the_vehicle_made_current():
    """A set-current onto a DO_JUMP in flight: MISSION_CURRENT is the jump's target."""
    vehicle = Vehicle([item_from_int(wire(item_int(s))) for s in range(4)])
    protocol, _ = make(vehicle, current=lambda: 1)
    (current,) = send(protocol, mav.MAVLink_mission_set_current_message(1, 1, 3))
    assert (current.seq, vehicle.current) == (1, [3])


@pytest.mark.parametrize("mission_type", [1, 2])
def test_fence_and_rally_without_a_store_are_empty(mission_type):
    protocol, _ = make()
    (n,) = send(protocol, mav.MAVLink_mission_request_list_message(1, 1, mission_type))
    assert (n.get_type(), n.count, n.mission_type) == ("MISSION_COUNT", 0, mission_type)
    empty = send(protocol, count(0, mission_type))
    assert (ack(empty), empty[0].mission_type) == (mav.MAV_MISSION_ACCEPTED, mission_type)
    assert ack(send(protocol, count(3, mission_type))) == mav.MAV_MISSION_UNSUPPORTED
    assert ack(send(protocol, mav.MAVLink_mission_clear_all_message(1, 1, mission_type))) == 0
    assert not protocol.uploading


# -- fence and rally -------------------------------------------------------------------------
class Store(Vehicle):
    """A fence or rally store: the same recording callbacks (``missions``: the lists handed over)."""

    def store(self):
        return MissionStore(self.on_mission, lambda: self.items)


def text_of(answers) -> str:
    """The STATUSTEXT among the answers, its 50-character chunks joined."""
    return "".join(m.text for m in answers if m.get_type() == "STATUSTEXT")


def with_stores(fence=None, rally=None):
    fence, rally = fence or Store(), rally or Store()
    protocol, vehicle = make(fence=fence.store(), rally=rally.store())
    return protocol, vehicle, fence, rally


def fence_item(seq, command=5001, n=4.0, group=0.0, x=LAT, y=LON, frame=5):
    """As MAVSDK's Geofence plugin sends them: GLOBAL_INT, autocontinue 0, z 0."""
    return mav.MAVLink_mission_item_int_message(1, 1, seq, frame, command, int(seq == 0), 0,
                                                n, group, 0.0, 0.0, x, y, 0.0, 1)


def square(first_seq=0, command=5001, size=1000, n=4.0, group=0.0):
    corners = [(-size, -size), (-size, size), (size, size), (size, -size)]
    return [fence_item(first_seq + k, command, n, group, LAT + dx, LON + dy)
            for k, (dx, dy) in enumerate(corners)]


def rally_item(seq, x=LAT + 2000, y=LON, z=15.0, frame=6, command=5100):
    """As QGroundControl sends them: relative altitude."""
    return mav.MAVLink_mission_item_int_message(1, 1, seq, frame, command, 0, 1, 0, 0, 0, 0,
                                                x, y, z, 2)


def test_fence_upload_is_stored_and_downloads_as_uploaded_with_its_mission_type():
    protocol, vehicle, fence, _ = with_stores()
    items = square() + [fence_item(4, 5004, n=30.0)] + square(5, 5002, 200)
    requested, final = upload(protocol, items, mission_type=1)
    assert [r.seq for r in requested] == list(range(9))
    assert {r.mission_type for r in requested} == {1}
    assert (final[0].get_type(), final[0].type, final[0].mission_type) == ("MISSION_ACK", 0, 1)
    assert [i.command for i in fence.items] == [5001] * 4 + [5004] + [5002] * 4
    assert vehicle.missions == []                                  # the mission is untouched
    downloaded = download(protocol, mission_type=1)
    assert all(same(d, wire(u)) for d, u in zip(downloaded, items)) and len(downloaded) == 9
    assert download(protocol) == []                                # type 0 is still empty


@pytest.mark.parametrize("items, at, result, text", [
    (square(n=2.0)[:2], 0, mav.MAV_MISSION_ERROR, "at least 3 vertices"),          # PX4's result
    (square()[:2] + [fence_item(2, n=3.0), fence_item(3)], 2, mav.MAV_MISSION_INVALID_PARAM1,
     "has 4 vertices"),
    (square()[:3] + [fence_item(3, 5002)], 3, mav.MAV_MISSION_INVALID_PARAM1, "has 4 vertices"),
    (square()[:3] + [fence_item(3, group=1.0)], 3, mav.MAV_MISSION_INVALID_PARAM1, "has 4 vertices"),
    ([fence_item(0, 5003, n=0.0)], 0, mav.MAV_MISSION_INVALID_PARAM1, "radius"),
    ([fence_item(0, 5004, n=math.nan)], 0, mav.MAV_MISSION_INVALID_PARAM1, "radius"),
    ([fence_item(0, 5003, n=10.0, group=-1.0)], 0, mav.MAV_MISSION_INVALID_PARAM2, "group"),
    ([fence_item(0, 5003, n=10.0, x=950_000_000)], 0, mav.MAV_MISSION_INVALID_PARAM5_X, "latitude"),
    ([fence_item(0, 5003, n=10.0, frame=1)], 0, mav.MAV_MISSION_UNSUPPORTED_FRAME, "frame 1"),
    ([fence_item(0, 16)], 0, mav.MAV_MISSION_UNSUPPORTED, "not a fence item"),
    ([fence_item(0, 5005, n=10.0)], 0, mav.MAV_MISSION_UNSUPPORTED, "not a fence item"),
])
def test_invalid_fence_ends_the_upload_at_the_offending_item(items, at, result, text):
    protocol, _, fence, _ = with_stores(fence=Store())
    fence.items = square()
    requested, final = upload(protocol, items + square(len(items)), mission_type=1)
    assert [r.seq for r in requested] == list(range(at + 1))
    assert ack(final) == result and final[0].mission_type == 1
    warning = text_of(final)
    assert warning.startswith("Geofence refused:") and text in warning, warning
    assert fence.missions == [] and len(fence.items) == 4 and not protocol.uploading


def test_fence_cut_short_by_the_count_is_refused_at_the_last_item():
    protocol, _, fence, _ = with_stores()
    requested, final = upload(protocol, square()[:3], mission_type=1)
    assert len(requested) == 3 and ack(final) == mav.MAV_MISSION_INVALID_PARAM1 and fence.missions == []


def test_legacy_fence_item_with_nan_coordinates_is_refused():
    protocol, _, fence, _ = with_stores()
    send(protocol, count(1, 1))
    answers = send(protocol, mav.MAVLink_mission_item_message(1, 1, 0, 0, 5003, 0, 0, 20.0, 0, 0, 0,
                                                              math.nan, 8.5, 0.0, 1))
    assert ack(answers) == mav.MAV_MISSION_INVALID_PARAM5_X and fence.missions == []


def test_store_refusal_denies_the_fence_with_its_reason():
    protocol, _, fence, _ = with_stores(fence=Store(refusal="doesn't contain Home position"))
    _, final = upload(protocol, square(), mission_type=1)
    assert ack(final) == mav.MAV_MISSION_DENIED
    assert text_of(final) == "Geofence refused: doesn't contain Home position"


def test_too_many_fence_or_rally_items_is_no_space():
    protocol, *_ = with_stores()
    assert ack(send(protocol, count(65, 1))) == mav.MAV_MISSION_NO_SPACE
    assert ack(send(protocol, count(33, 2))) == mav.MAV_MISSION_NO_SPACE
    assert send(protocol, count(64, 1))[0].get_type() == "MISSION_REQUEST_INT"


def test_rally_points_round_trip_and_bad_ones_are_refused():
    protocol, vehicle, fence, rally = with_stores()
    items = [rally_item(0), rally_item(1, y=LON + 3000, frame=5, z=500.0)]
    _, final = upload(protocol, items, mission_type=2)
    assert (ack(final), final[0].mission_type) == (mav.MAV_MISSION_ACCEPTED, 2)
    assert [(i.frame, i.z) for i in rally.items] == [(6, 15.0), (5, 500.0)]
    assert all(same(d, wire(u)) for d, u in zip(download(protocol, mission_type=2), items))
    for bad, result in [(dict(command=16), mav.MAV_MISSION_UNSUPPORTED),
                        (dict(frame=1), mav.MAV_MISSION_UNSUPPORTED_FRAME),
                        (dict(z=math.nan), mav.MAV_MISSION_INVALID_PARAM7),
                        (dict(y=1_900_000_000), mav.MAV_MISSION_INVALID_PARAM5_X)]:
        _, final = upload(protocol, [rally_item(0, **bad)], mission_type=2)
        assert ack(final) == result, bad
    assert len(rally.items) == 2 and fence.missions == [] and vehicle.missions == []


def test_clear_all_types_clears_mission_fence_and_rally():
    protocol, vehicle, fence, rally = with_stores()
    upload(protocol, square(), mission_type=1)
    upload(protocol, [rally_item(0)], mission_type=2)
    (a,) = send(protocol, mav.MAVLink_mission_clear_all_message(1, 1, 1))
    assert (a.type, a.mission_type, fence.items) == (0, 1, [])
    upload(protocol, square(), mission_type=1)
    (a,) = send(protocol, mav.MAVLink_mission_clear_all_message(1, 1, 255))
    assert (a.type, a.mission_type) == (0, 255)
    assert fence.items == [] and rally.items == [] and vehicle.missions == [[]]


def test_an_item_of_another_type_during_an_upload_is_ignored():
    protocol, vehicle, fence, _ = with_stores()
    send(protocol, count(4, 1))
    assert send(protocol, item_int(0)) == []                      # a mission item: not ours now
    requested, final = [], send(protocol, square()[0])
    while final[0].get_type() == "MISSION_REQUEST_INT":
        requested.append(final[0].seq)
        final = send(protocol, square()[final[0].seq])
    assert requested == [1, 2, 3] and ack(final) == 0 and vehicle.missions == []


# -- robustness -----------------------------------------------------------------------------
@pytest.mark.parametrize("msg", [
    mav.MAVLink_mission_count_message(1, 1, None, 0),
    mav.MAVLink_mission_item_int_message(1, 1, 0, 3, 16, 1, 1, 0, 0, 0, 0, "x", None, 10.0, 0),
    mav.MAVLink_mission_item_message(1, 1, 0, 3, 16, 1, 1, 0, 0, 0, 0, None, 8.5, 10.0, 0),
    mav.MAVLink_mission_request_int_message(1, 1, None, 0),
    mav.MAVLink_mission_set_current_message(1, 1, "two"),
    mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3),
])
def test_malformed_locally_built_messages_never_raise(msg):
    protocol, _ = make()
    protocol.handle(wire(count(1)), 0.0)
    assert isinstance(protocol.handle(msg, 0.0), list)
    assert isinstance(protocol.poll(1.0), list)
