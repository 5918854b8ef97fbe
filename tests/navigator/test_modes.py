"""Mode numbers: PX4 custom_mode both ways, MAVLink standard modes, the AVAILABLE_MODES table."""

import pytest

from autopilot.navigator import (MODES, FlightMode, mode_from_custom_mode, mode_from_px4,
                                 mode_from_standard, px4_custom_mode, standard_mode)
from autopilot.navigator.modes import PROPERTY_NOT_USER_SELECTABLE, mode_info, mode_name

PX4 = {  # mavsdk-contract 7.1 / gcs-expectations 2.1
    FlightMode.POSITION: (3, 0, 0x00030000),
    FlightMode.ALTITUDE: (2, 0, 0x00020000),
    FlightMode.STABILIZED: (7, 0, 0x00070000),
    FlightMode.TAKEOFF: (4, 2, 0x02040000),
    FlightMode.HOLD: (4, 3, 0x03040000),
    FlightMode.MISSION: (4, 4, 0x04040000),
    FlightMode.RETURN: (4, 5, 0x05040000),
    FlightMode.LAND: (4, 6, 0x06040000),
    FlightMode.OFFBOARD: (6, 0, 0x00060000),
}


@pytest.mark.parametrize("mode", list(PX4))
def test_px4_custom_mode_round_trip(mode):
    main, sub, packed = PX4[mode]
    assert px4_custom_mode(mode) == packed
    assert packed & 0xFFFF == 0
    assert mode_from_px4(main, sub) is mode
    assert mode_from_custom_mode(packed) is mode


def test_failsafe_only_modes_are_reported_as_px4_does_and_cannot_be_selected():
    assert px4_custom_mode(FlightMode.DESCEND) == 0x06040000          # AUTO.LAND (get_px4_custom_mode)
    assert px4_custom_mode(FlightMode.TERMINATION) == 0x00010000      # MANUAL
    assert mode_from_custom_mode(0x06040000) is FlightMode.LAND
    assert mode_from_custom_mode(0x00010000) is None
    assert FlightMode.DESCEND not in {info.mode for info in MODES}


def test_modes_we_do_not_fly_are_unknown():
    assert mode_from_px4(1, 0) is None           # MANUAL
    assert mode_from_px4(5, 0) is None           # ACRO
    assert mode_from_px4(4, 1) is None           # AUTO.READY
    assert mode_from_px4(4, 8) is None           # AUTO.FOLLOW_TARGET
    assert mode_from_custom_mode(0) is None


def test_non_auto_main_modes_ignore_the_sub_mode():
    assert mode_from_px4(6, 3) is FlightMode.OFFBOARD
    assert mode_from_px4(3, 1) is FlightMode.POSITION
    assert mode_from_px4(7, 2) is FlightMode.STABILIZED


STANDARD = {FlightMode.POSITION: 1, FlightMode.ALTITUDE: 4, FlightMode.RETURN: 5, FlightMode.MISSION: 6,
            FlightMode.LAND: 7, FlightMode.TAKEOFF: 8}


@pytest.mark.parametrize("mode", list(FlightMode))
def test_standard_modes(mode):
    expected = STANDARD.get(mode, 0)
    assert standard_mode(mode) == expected
    assert mode_info(mode).is_standard == (expected != 0)
    if expected:
        assert mode_from_standard(expected) is mode


def test_offboard_and_hold_are_custom_only_and_unknown_standard_modes_refused():
    assert not mode_info(FlightMode.OFFBOARD).is_standard
    assert not mode_info(FlightMode.HOLD).is_standard
    assert not mode_info(FlightMode.STABILIZED).is_standard
    for unflown in (0, 2, 3, 99):                # NON_STANDARD, ORBIT, CRUISE
        assert mode_from_standard(unflown) is None


def test_available_modes_table():
    assert [info.mode for info in MODES] == [FlightMode.POSITION, FlightMode.ALTITUDE,
                                             FlightMode.STABILIZED, FlightMode.HOLD, FlightMode.MISSION,
                                             FlightMode.RETURN, FlightMode.LAND, FlightMode.TAKEOFF,
                                             FlightMode.OFFBOARD]
    hidden = {info.mode for info in MODES if info.properties & PROPERTY_NOT_USER_SELECTABLE}
    assert hidden == {FlightMode.TAKEOFF, FlightMode.LAND}
    assert {info.name for info in MODES} == {"Position", "Altitude", "Stabilized", "Hold", "Mission",
                                             "Return", "Land", "Takeoff", "Offboard"}


@pytest.mark.parametrize("custom_mode, name", [(0x03040000, "Hold"), (0x00030000, "Position"),
                                               (0x05040000, "Return"), (0x00060000, "Offboard"),
                                               (0x00020000, "Altitude"), (0x00070000, "Stabilized"),
                                               (0x12340000, "custom 0x12340000")])
def test_mode_names_are_px4s(custom_mode, name):
    assert mode_name(custom_mode) == name


def test_every_mode_we_fly_is_named_as_px4_names_it():
    for info in MODES:
        assert mode_name(info.custom_mode) == info.name
