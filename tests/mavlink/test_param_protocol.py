"""ParamProtocol: list, read, set, encoding per identity, refusals, guard, bad input."""

import math
import struct

import pytest

from airframes import load_airframe
from autopilot.mavlink.dialect import mavlink as mav
from autopilot.mavlink.param_protocol import (INT32, PARAM_ERROR_TYPE_MISMATCH, REAL32, ParamProtocol,
                                              float_to_int32, int32_to_float, param_name)
from autopilot.params import ParamStore

GCS = (245, 190)            # MAVSDK's sysid/compid


def wire(msg, src=GCS):
    """The message as a client would deliver it: packed by its sender and parsed again."""
    packer = mav.MAVLink(None, srcSystem=src[0], srcComponent=src[1])
    parser = mav.MAVLink(None)
    parser.robust_parsing = True
    return parser.parse_char(msg.pack(packer))


def round_trip(messages):
    """Our answers as the client receives them."""
    return [wire(m, (1, 1)) for m in messages]


class Recorder:
    def __init__(self, refusal=None):
        self.changes, self.guarded, self.refusal = [], [], refusal

    def guard(self, name, value):
        self.guarded.append((name, value))
        return self.refusal

    def on_change(self, name, value):
        self.changes.append((name, value))


@pytest.fixture
def store():
    return ParamStore(load_airframe("starmac"))


def protocol(store, identity="px4", recorder=None):
    recorder = recorder or Recorder()
    return ParamProtocol(store, 1, 1, identity, guard=recorder.guard, on_change=recorder.on_change)


def param_set(name, value, param_type, target=(1, 1)):
    raw = name.encode() if isinstance(name, str) else name
    return wire(mav.MAVLink_param_set_message(target[0], target[1], raw, value, param_type))


def values(answers):
    return [m for m in answers if m.get_type() == "PARAM_VALUE"]


def errors(answers):
    return [m for m in answers if m.get_type() == "PARAM_ERROR"]


def texts(answers):
    """The STATUSTEXTs, chunks joined."""
    chunks = [m for m in answers if m.get_type() == "STATUSTEXT"]
    return ["".join(m.text for m in chunks)] if chunks else []


# -- list and read -------------------------------------------------------------------------
@pytest.mark.parametrize("target_component", [0, 1])
def test_request_list_sends_every_parameter_with_count_and_index(store, target_component):
    answers = round_trip(protocol(store).handle(
        wire(mav.MAVLink_param_request_list_message(1, target_component))))
    assert [m.param_id for m in answers] == [d.name for d in store.definitions]
    assert [m.param_index for m in answers] == list(range(len(store)))
    assert {m.param_count for m in answers} == {len(store)}


@pytest.mark.parametrize("target", [(2, 1), (1, 2), (0, 190)])
def test_messages_for_another_system_or_component_are_ignored(store, target):
    p = protocol(store)
    assert p.handle(wire(mav.MAVLink_param_request_list_message(*target))) == []
    assert p.handle(param_set("MIS_TAKEOFF_ALT", 10.0, REAL32, target)) == []
    assert store.get("MIS_TAKEOFF_ALT") == 2.5


def test_read_by_name_when_index_is_minus_one_and_by_index_otherwise(store):
    p = protocol(store)
    by_name = round_trip(p.handle(wire(mav.MAVLink_param_request_read_message(
        1, 1, b"RTL_RETURN_ALT", -1))))
    index = store.index("RTL_RETURN_ALT")
    assert [(m.param_id, m.param_value, m.param_index) for m in by_name] == [
        ("RTL_RETURN_ALT", 30.0, index)]
    by_index = round_trip(p.handle(wire(mav.MAVLink_param_request_read_message(
        1, 1, b"IGNORED", index))))
    assert [m.param_id for m in by_index] == ["RTL_RETURN_ALT"]


@pytest.mark.parametrize("param_id,index", [
    (b"NO_SUCH_PARAM", -1), (b"", -1), (b"\xff\xfe\x80", -1), (b"MIS_TAKEOFF_ALT", 9999),
    (b"MIS_TAKEOFF_ALT", -2)])
def test_unknown_reads_get_no_answer(store, param_id, index):
    assert protocol(store).handle(wire(mav.MAVLink_param_request_read_message(
        1, 1, param_id, index))) == []


# -- encoding ------------------------------------------------------------------------------
@pytest.mark.parametrize("value", [0, 1, -1, 4001, 1310988, 2**31 - 1, -2**31])
def test_int32_bytewise_encoding_round_trips(value):
    assert float_to_int32(int32_to_float(value)) == value


def test_px4_identity_sends_int32_bytewise_and_real32_as_float(store):
    answers = {m.param_id: m for m in round_trip(protocol(store, "px4").handle(
        wire(mav.MAVLink_param_request_list_message(1, 1))))}
    autostart = answers["SYS_AUTOSTART"]
    assert autostart.param_type == INT32
    assert struct.pack("<f", autostart.param_value) == struct.pack("<i", 4001)
    assert answers["MIS_TAKEOFF_ALT"].param_type == REAL32
    assert answers["MIS_TAKEOFF_ALT"].param_value == 2.5


def test_generic_identity_sends_everything_as_cast_real32(store):
    answers = {m.param_id: m for m in round_trip(protocol(store, "generic").handle(
        wire(mav.MAVLink_param_request_list_message(1, 1))))}
    assert {m.param_type for m in answers.values()} == {REAL32}
    assert answers["SYS_AUTOSTART"].param_value == 4001.0
    assert answers["LEAD_EN"].param_value == 1.0


def test_px4_int32_set_is_decoded_bytewise_and_echoed_bytewise(store):
    rec = Recorder()
    answers = round_trip(protocol(store, "px4", rec).handle(
        param_set("LEAD_EN", int32_to_float(0), INT32)))
    assert store.get("LEAD_EN") == 0 and rec.changes == [("LEAD_EN", 0)]
    (echo,) = values(answers)
    assert (echo.param_type, float_to_int32(echo.param_value)) == (INT32, 0)


def test_generic_int_parameter_set_as_real32(store):
    rec = Recorder()
    answers = round_trip(protocol(store, "generic", rec).handle(param_set("COM_RC_IN_MODE", 0.0, REAL32)))
    assert store.get("COM_RC_IN_MODE") == 0 and rec.changes == [("COM_RC_IN_MODE", 0)]
    assert [(m.param_type, m.param_value) for m in values(answers)] == [(REAL32, 0.0)]


# -- set -----------------------------------------------------------------------------------
def test_mavsdk_set_takeoff_altitude_is_echoed_with_same_id_type_and_value(store):
    rec = Recorder()
    request = param_set("MIS_TAKEOFF_ALT", 10.1, REAL32)
    answers = round_trip(protocol(store, "px4", rec).handle(request))
    assert answers and [m.get_type() for m in answers] == ["PARAM_VALUE"]
    echo = answers[0]
    assert (echo.param_id, echo.param_type) == (request.param_id, request.param_type)
    assert struct.pack("<f", echo.param_value) == struct.pack("<f", request.param_value)
    assert echo.param_index == store.index("MIS_TAKEOFF_ALT") and echo.param_count == len(store)
    assert rec.changes == [("MIS_TAKEOFF_ALT", request.param_value)]


def test_retransmitted_set_is_echoed_again_without_a_second_change(store):
    rec = Recorder()
    p = protocol(store, "px4", rec)
    first = p.handle(param_set("MIS_TAKEOFF_ALT", 10.0, REAL32))
    again = p.handle(param_set("MIS_TAKEOFF_ALT", 10.0, REAL32))
    assert len(values(first)) == len(values(again)) == 1
    assert rec.changes == [("MIS_TAKEOFF_ALT", 10.0)]


@pytest.mark.parametrize("identity,name,value,param_type,reason", [
    ("px4", "MIS_TAKEOFF_ALT", 1000.0, REAL32, "outside"),
    ("px4", "MIS_TAKEOFF_ALT", math.nan, REAL32, "not a finite number"),
    ("px4", "MIS_TAKEOFF_ALT", math.inf, REAL32, "not a finite number"),
    ("px4", "MIS_TAKEOFF_ALT", int32_to_float(10), INT32, "INT32 sent, REAL32 expected"),
    ("px4", "SYS_AUTOSTART", 4002.0, REAL32, "REAL32 sent, INT32 expected"),
    ("px4", "LEAD_EN", int32_to_float(2), INT32, "outside"),
    ("px4", "LEAD_EN", math.nan, INT32, "outside"),            # bits of -1
    ("px4", "ATT_K_YW", 1.0, 77, "type 77 sent"),
    ("generic", "LEAD_EN", 0.5, REAL32, "expected an integer"),
    ("generic", "LEAD_EN", int32_to_float(0), INT32, "INT32 sent, REAL32 expected"),
])
def test_refused_set_echoes_old_value_and_says_why(store, identity, name, value, param_type, reason):
    rec = Recorder()
    p = protocol(store, identity, rec)
    old = store.get(name)
    answers = round_trip(p.handle(param_set(name, value, param_type)))
    assert store.get(name) == old and rec.changes == []
    (echo,) = values(answers)
    assert echo.param_id == name and echo.param_type == p.wire_type(store.definition(name))
    assert struct.pack("<f", echo.param_value) == struct.pack("<f", p.encode(store.definition(name), old))
    (text,) = texts(answers)
    assert reason in text and text.startswith(name) and len(text) <= 50
    assert all(m.severity == mav.MAV_SEVERITY_WARNING for m in answers if m.get_type() == "STATUSTEXT")
    (error,) = errors(answers)                      # first, so that MAVSDK fails the set at once
    assert answers[0] is error and error.param_id == name and error.param_index == store.index(name)
    assert (error.target_system, error.target_component) == GCS
    type_wrong = "sent" in reason
    assert error.error == (PARAM_ERROR_TYPE_MISMATCH if type_wrong else mav.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE)


def test_set_of_unknown_name_gets_param_error_does_not_exist_and_a_statustext(store):
    answers = round_trip(protocol(store).handle(param_set(b"NO_SUCH_PARAM", 1.0, REAL32)))
    assert values(answers) == []
    (error,) = errors(answers)
    assert (error.param_id, error.param_index, error.error) == ("NO_SUCH_PARAM", -1,
                                                                mav.MAV_PARAM_ERROR_DOES_NOT_EXIST)
    assert "unknown parameter NO_SUCH_PARAM" in texts(answers)[0]


@pytest.mark.parametrize("param_id", [b"\xff\xfe\x80\x01", b""])
def test_set_of_garbage_name_gets_only_a_statustext(store, param_id):
    answers = round_trip(protocol(store).handle(param_set(param_id, 1.0, REAL32)))
    assert values(answers) == [] and errors(answers) == []
    assert "unknown parameter" in texts(answers)[0]


def test_guard_refusal_echoes_old_value(store):
    rec = Recorder(refusal="sector coefficient 0.8 would violate Corollary 1")
    old = store.get("ATT_K_YW")
    answers = round_trip(protocol(store, "px4", rec).handle(param_set("ATT_K_YW", old * 2, REAL32)))
    assert store.get("ATT_K_YW") == old and rec.changes == []
    assert rec.guarded == [("ATT_K_YW", pytest.approx(old * 2))]
    assert values(answers)[0].param_value == pytest.approx(old)
    assert [e.error for e in errors(answers)] == [mav.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE]
    assert "Corollary 1" in "".join(texts(answers))


def test_guard_is_not_consulted_when_sec_gain_guard_is_off(store):
    rec = Recorder(refusal="would violate Corollary 1")
    p = protocol(store, "px4", rec)
    p.handle(param_set("SEC_GAIN_GUARD", int32_to_float(0), INT32))
    assert rec.guarded == [("SEC_GAIN_GUARD", 0)] and store.get("SEC_GAIN_GUARD") == 1
    rec.refusal = None
    p.handle(param_set("SEC_GAIN_GUARD", int32_to_float(0), INT32))
    rec.refusal = "would violate Corollary 1"
    p.handle(param_set("ATT_K_YW", 5.0, REAL32))
    assert store.get("ATT_K_YW") == 5.0 and rec.guarded[-1][0] == "SEC_GAIN_GUARD"


def test_long_refusal_text_is_chunked_not_lost(store):
    rec = Recorder(refusal="x" * 120)
    answers = round_trip(protocol(store, "px4", rec).handle(param_set("ATT_K_YW", 5.0, REAL32)))
    chunks = [m for m in answers if m.get_type() == "STATUSTEXT"]
    assert len(chunks) == 3 and len({m.id for m in chunks}) == 1 and chunks[0].id != 0


# -- robustness ----------------------------------------------------------------------------
@pytest.mark.parametrize("raw,name", [
    (b"MIS_TAKEOFF_ALT", "MIS_TAKEOFF_ALT"), ("MIS_TAKEOFF_ALT\0junk", "MIS_TAKEOFF_ALT"),
    (b"A" * 17, None), ("\u00e9t\u00e9", None), (b"\x01\x02", None), (None, None), (42, None)])
def test_param_name_accepts_only_printable_ascii_up_to_16(raw, name):
    assert param_name(raw) == name


@pytest.mark.parametrize("param_id,value,param_type", [
    (b"MIS_TAKEOFF_ALT", "ten", REAL32), (b"MIS_TAKEOFF_ALT", None, REAL32),
    (b"MIS_TAKEOFF_ALT", 1e40, REAL32), (b"X" * 40, 1.0, REAL32), (b"SYS_AUTOSTART", 1e40, INT32),
    (b"SYS_AUTOSTART", 1.0, None)])
def test_malformed_locally_built_messages_never_raise(store, param_id, value, param_type):
    msg = mav.MAVLink_param_set_message(1, 1, param_id, value, param_type)
    answers = protocol(store).handle(msg)
    assert all(m.get_type() in ("PARAM_VALUE", "PARAM_ERROR", "STATUSTEXT") for m in answers)
    assert store.get("MIS_TAKEOFF_ALT") == 2.5 and store.get("SYS_AUTOSTART") == 4001


def test_other_messages_are_not_answered(store):
    assert protocol(store).handle(wire(mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3))) == []


def test_unknown_identity_is_a_programming_error(store):
    with pytest.raises(ValueError, match="identity"):
        ParamProtocol(store, 1, 1, "ardupilot")


def test_set_of_an_alias_echoes_both_names_and_is_guarded(store):
    rec = Recorder()
    answers = round_trip(protocol(store, "px4", rec).handle(param_set("MPC_XY_P", 1.2, REAL32)))
    assert [(v.param_id, round(v.param_value, 4)) for v in values(answers)] == [("MPC_XY_P", 1.2),
                                                                                ("POS_K_ZETA", 1.2)]
    assert rec.guarded == [("MPC_XY_P", pytest.approx(1.2))] and store.get("POS_K_ZETA") == pytest.approx(1.2)
    (refused,) = values(round_trip(protocol(store, "px4", Recorder("k >= -1/a")).handle(
        param_set("MPC_XY_P", 2.0, REAL32))))
    assert refused.param_value == pytest.approx(1.2) and store.get("POS_K_ZETA") == pytest.approx(1.2)
