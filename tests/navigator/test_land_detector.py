"""The land detector: on the ground after a still second near the ground, airborne above 0.1 m."""

import numpy as np

from autopilot.core import VehicleState
from autopilot.navigator.land_detector import LandDetector


def at(down, v_down=0.0, v_north=0.0):
    return VehicleState(np.array([0.0, 0.0, down]), np.array([v_north, 0.0, v_down]), np.zeros(3), np.zeros(3))


def test_takes_off_above_the_airborne_height_only():
    d = LandDetector()
    assert d.update(0.0, at(-0.08, -0.5))
    assert not d.update(0.1, at(-0.12, -0.5))


def test_lands_after_the_trigger_time_of_rest_near_the_ground():
    d = LandDetector(trigger_time_s=1.0, on_ground=False)
    for k in range(50):
        assert not d.update(k * 0.02, at(-0.03))
    assert d.update(1.0, at(-0.03))


def test_moving_or_too_high_restarts_the_timer():
    d = LandDetector(trigger_time_s=1.0, on_ground=False)
    d.update(0.0, at(0.0))
    assert not d.update(0.9, at(0.0, v_down=0.5))             # still sinking
    assert not d.update(1.5, at(0.0))
    assert not d.update(2.0, at(0.0, v_north=1.0))            # sliding
    assert not d.update(2.1, at(-0.2))                        # too high
    d.update(3.0, at(0.0))
    assert d.update(4.0, at(0.0))


def test_ground_down_is_the_reference():
    d = LandDetector(ground_down_m=-10.0, on_ground=False)
    d.update(0.0, at(-10.0))
    assert d.update(1.0, at(-10.0))
    assert d.height_m(at(-12.0)) == 2.0


def test_on_an_estimate_low_thrust_and_no_vertical_motion_land_it_wherever_the_height_says():
    d = LandDetector(trigger_time_s=1.0, on_ground=False)
    for k in range(50):                     # hovering 0.7 m "above" the ground: thrust at hover
        assert not d.update(k * 0.02, at(-0.7), low_thrust=False)
    for k in range(50, 100):
        assert not d.update(k * 0.02, at(-0.7), low_thrust=True)
    assert d.update(2.0, at(-0.7), low_thrust=True)
    d = LandDetector(trigger_time_s=1.0, on_ground=False)
    assert not any(d.update(k * 0.02, at(-3.0), low_thrust=True) for k in range(100))   # too high


def test_held_on_the_ground_the_reference_follows_the_estimate():
    d = LandDetector()
    assert not d.update(0.0, at(-0.5))      # the estimate's wander alone looks like a takeoff
    d.hold_on_ground(at(-0.5))
    assert d.on_ground and d.update(0.02, at(-0.55))
    assert not d.update(0.04, at(-0.65))    # 0.15 m above the new reference: airborne


def test_on_an_estimate_landed_its_height_rising_with_low_thrust_is_no_takeoff():
    """After a touchdown on an estimate the collective stays low (the landing pushes down) while
    the estimate's height wanders: that is not a takeoff; the collective rising is."""
    d = LandDetector(on_ground=True)
    assert d.update(0.0, at(-0.3), low_thrust=True)            # 0.3 m "up", thrust low: landed
    assert not d.update(0.02, at(-0.3), low_thrust=False)      # thrust up and the height: airborne
