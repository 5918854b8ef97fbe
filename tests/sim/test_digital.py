"""Digital effects: delay, quantization, noise, jitter, and the effect-name parser."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sim import (AERO_EFFECTS, DIGITAL_EFFECTS, EFFECTS, DigitalEffects, Simulator,
                 parse_effects)
from sim.attitude import quaternion_from_euler

from .helpers import hover_thrust_N

SIGNALS = ("position_ned_m", "velocity_ned_m_s", "euler_rad", "body_rate_frd_rad_s",
           "specific_force_frd_m_s2")


def _manoeuvre(sim, periods, Ts):
    """Open-loop commands around hover; yields after every period."""
    T = hover_thrust_N(sim.airframe)
    for k in range(periods):
        a = 0.05 * math.sin(0.2 * k)
        sim.advance((T * (1 + a), T * (1 - a), T * (1 + a), T * (1 - 0.5 * a)), Ts)
        yield k


def _content(m):
    return dataclasses.replace(m, time_s=0.0)


@pytest.mark.parametrize("n_delay", [1, 3])
def test_delay_returns_the_state_from_n_samples_ago(starmac, n_delay):
    sim = Simulator(starmac, effects="delay,flapping", start_hovering=True,
                    initial_position_ned_m=(0.0, 0.0, -5.0),
                    digital=DigitalEffects(delay_samples=n_delay))
    truths = [sim.truth()]
    assert _content(sim.measure()) == _content(truths[0])
    for k in _manoeuvre(sim, 40, 0.02):
        truths.append(sim.truth())
        m = sim.measure()
        assert m.time_s == sim.time_s
        assert _content(m) == _content(truths[max(k + 1 - n_delay, 0)])
    assert _content(sim.measure()) != _content(sim.truth())


def test_quantization_error_is_bounded_by_half_a_step(hummingbird):
    digital = DigitalEffects()
    steps = dict(zip(SIGNALS, (digital.range_position_m, digital.range_velocity_m_s,
                               digital.range_attitude_rad, digital.range_body_rate_rad_s,
                               digital.range_specific_force_m_s2)))
    steps = {k: r / 2 ** (digital.quantization_bits - 1) for k, r in steps.items()}
    sim = Simulator(hummingbird, effects="quantization,drag", start_hovering=True,
                    initial_position_ned_m=(1.234567, -2.345678, -3.456789),
                    initial_yaw_rad=3.1)
    for _ in _manoeuvre(sim, 50, 0.01):
        m, t = sim.measure(), sim.truth()
        for name, step in steps.items():
            measured, exact = np.array(getattr(m, name)), np.array(getattr(t, name))
            assert np.all(np.abs(measured - exact) <= step / 2 * (1 + 1e-9)), name
            codes = measured / step
            assert np.allclose(codes, np.round(codes), atol=1e-6), name
        assert np.allclose(m.quaternion_wxyz, quaternion_from_euler(*m.euler_rad), atol=1e-15)
    assert m != t


def test_motor_commands_are_quantized_over_0_Tmax(hummingbird):
    bits = 8
    Tmax = hummingbird.physical.Tmax_N
    step = Tmax / (2**bits - 1)
    sim = Simulator(hummingbird, effects="quantization",
                    digital=DigitalEffects(quantization_bits=bits))
    for request in (0.123, 1.0, 2.71828, 3.69):
        sim.advance((request, request / 2, 0.0, -1.0), 0.01)
        held = np.array(sim.thrust_command_N)
        assert np.abs(held - (request, request / 2, 0.0, 0.0)).max() <= step / 2 + 1e-15
        assert np.allclose(held / step, np.round(held / step), atol=1e-9)
    sim.advance((2 * Tmax,) * 4, 0.01)
    assert sim.thrust_command_N == pytest.approx((Tmax,) * 4, rel=1e-15)


def _noise_run(seed, effects="noise", periods=400):
    sim = Simulator("starmac", effects=effects, seed=seed, start_hovering=True,
                    initial_position_ned_m=(0.0, 0.0, -5.0), initial_yaw_rad=math.pi - 1e-4)
    T = hover_thrust_N(sim.airframe)
    out = []
    for _ in range(periods):
        sim.advance((T,) * 4, 0.02)
        out.append((sim.measure(), sim.truth()))
    return out


def test_noise_is_seeded_and_reproducible_and_leaves_the_truth_alone():
    a, b, c = _noise_run(1), _noise_run(1), _noise_run(2)
    assert [m for m, _ in a] == [m for m, _ in b]
    assert [m for m, _ in a] != [m for m, _ in c]
    assert [t for _, t in a] == [t for _, t in _noise_run(1, effects="none")]


def test_noise_has_the_configured_standard_deviation():
    digital = DigitalEffects()
    expected = dict(zip(SIGNALS, (digital.noise_position_m, digital.noise_velocity_m_s,
                                  digital.noise_attitude_rad, digital.noise_body_rate_rad_s,
                                  digital.noise_specific_force_m_s2)))
    run = _noise_run(3)
    for name, std in expected.items():
        err = np.array([np.array(getattr(m, name)) - getattr(t, name) for m, t in run])
        if name == "euler_rad":
            err = (err + np.pi) % (2 * np.pi) - np.pi
        assert np.allclose(err.std(axis=0), std, rtol=0.2), name
    yaws = [m.euler_rad[2] for m, _ in run]
    assert all(-math.pi <= y <= math.pi for y in yaws)
    assert min(yaws) < 0.0 < max(yaws)   # noise around +pi wraps to -pi


def _late_steps(seed, effects):
    """Physics steps by which the new command was late, read off the rotor lag."""
    sim = Simulator("starmac", effects=effects, seed=seed)      # landed, rotors stopped
    sim.advance((1.0,) * 4, 0.02)
    assert sim.time_s == pytest.approx(0.02, abs=1e-15)
    T1 = sim.state.thrust_N[0]
    effective_steps = -0.1 * math.log(1.0 - T1) / 0.001
    assert abs(effective_steps - round(effective_steps)) < 1e-6
    return 20 - round(effective_steps)


def test_jitter_delays_the_new_command_by_up_to_10_percent_of_the_period():
    late = {_late_steps(seed, "jitter") for seed in range(40)}
    assert late == {0, 1, 2}
    assert {_late_steps(seed, "none") for seed in range(3)} == {0}


def test_jitter_keeps_time_exact():
    sim = Simulator("hummingbird", effects="jitter", start_hovering=True,
                    initial_position_ned_m=(0.0, 0.0, -5.0))
    for k in range(1, 1001):
        sim.advance((1.2,) * 4, 0.01)
    assert sim.time_s == pytest.approx(10.0, abs=1e-12)


def test_effect_names():
    assert EFFECTS == ("flapping", "drag", "wind", "noise", "delay", "quantization", "jitter")
    assert AERO_EFFECTS == ("flapping", "drag", "wind")
    assert set(DIGITAL_EFFECTS) == set(EFFECTS) - set(AERO_EFFECTS)


@pytest.mark.parametrize("spec, expected", [
    ("all", set(EFFECTS)), ("none", set()), ("", set()), ("flapping,drag", {"flapping", "drag"}),
    (" Wind , noise ", {"wind", "noise"}), (["delay", "jitter"], {"delay", "jitter"}),
    (frozenset({"quantization"}), {"quantization"}),
])
def test_parse_effects(spec, expected):
    assert parse_effects(spec) == frozenset(expected)


@pytest.mark.parametrize("spec, bad", [("flaping", "'flaping'"), ("drag,gusts,wind", "'gusts'"),
                                       (["noise", "lag"], "'lag'"), ("all,drag", "'all'")])
def test_parse_effects_refuses_unknown_names_and_lists_the_valid_ones(spec, bad):
    with pytest.raises(ValueError) as err:
        parse_effects(spec)
    message = str(err.value)
    assert bad in message
    assert all(name in message for name in EFFECTS)


@pytest.mark.parametrize("bad", [dict(delay_samples=-1), dict(delay_samples=1.5),
                                 dict(quantization_bits=1), dict(jitter_max_fraction=1.0),
                                 dict(noise_position_m=float("nan"))])
def test_invalid_digital_magnitudes_are_refused(bad):
    with pytest.raises(ValueError, match="DigitalEffects"):
        DigitalEffects(**bad)
