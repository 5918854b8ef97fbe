"""A short closed-loop flight pinned to the numbers of the numpy implementation.

The control law's hot path is written on Python floats for speed (see
``autopilot/core/controller.py``). This flight, against the in-test rigid-body
plant, pins its outputs and the sector monitor's sums to the values recorded
with the original numpy implementation (commit de75477), so any change to the
arithmetic shows. It covers position steps, a yaw setpoint crossing +-pi, a
velocity setpoint phase, a gain change, and both the lead compensator and its
bypass.

The tolerances allow for the last-bit differences of numpy's fused
multiply-adds in small matrix products (``@`` goes through BLAS, which uses
FMA); the Python float code rounds every product.

Regenerate (only when the control law is meant to change) with
``python -m tests.core.test_pinned_trajectory``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from airframes import load_airframe
from autopilot.core import (ControllerConfig, FlightController, Loop, PositionSetpoint,
                            StabilityMonitor, VelocitySetpoint)

from .rigid_body import RigidBodyPlant

REFERENCE = Path(__file__).with_name("pinned_trajectory.json")
CASES = {"starmac_lead": ("starmac", True), "hummingbird_no_lead": ("hummingbird", False)}
SECONDS = 6.0
EVERY = 25


def _setpoint(t: float):
    if t < 2.0:
        return PositionSetpoint(np.array([1.0, -0.5, -1.5]), 3.0)
    if t < 3.5:
        return PositionSetpoint(np.array([1.0, -0.5, -1.5]), -3.0)      # yaw through +-pi
    if t < 4.5:
        return VelocitySetpoint(np.array([0.8, 0.6, -0.2]), -3.0)
    return PositionSetpoint(np.array([0.0, 0.0, -1.0]), 0.5)


def fly(name: str, lead: bool) -> dict[str, list]:
    """Every ``EVERY``-th step's outputs, and the monitor's sums at the end."""
    config = ControllerConfig.from_airframe(load_airframe(name), lead_enabled=lead)
    plant = RigidBodyPlant(config, zeta0=(0.0, 0.0, -1.0), dt=0.005)
    fc = FlightController(config, zeta0_ned_m=(0.0, 0.0, -1.0))
    fc.reset(plant.state(), rotor_thrust_N=config.hover_thrust_N / 4)
    monitor = StabilityMonitor(config.Ts_s, {loop: 1e-8 for loop in Loop}, 2.0)
    steps = int(round(SECONDS / config.Ts_s))
    outputs = []
    for k in range(steps):
        t = k * config.Ts_s
        if k == steps // 2:
            fc.configure(config.with_values(k_yw=1.2 * config.k_yw, k_zeta=0.9 * config.k_zeta))
        out = fc.step(plant.state(), _setpoint(t))
        monitor.update(out.signals)
        plant.advance(out.thrust_cmd_N, config.Ts_s)
        if k % EVERY == 0:
            s = out.signals
            outputs.append([*out.thrust_cmd_N, *out.zeta_d_ned_m, out.psi_d_rad, *out.v_d_ned_m_s,
                            *out.f_Ic_ned_N, *out.eta_set_rad, out.T_c_N, *out.Gamma_c_frd_Nm,
                            *s.y_yw, *s.x_eta, *s.y_eta, *s.x_vI, *s.x_zeta])
    sums = [[e.yx, e.xx, e.yx_w, e.xx_w, e.samples] for e in monitor.loops.values()]
    return {"outputs": np.asarray(outputs).tolist(), "sums": sums, "state": plant.x.tolist()}


@pytest.fixture(scope="module")
def reference():
    return json.loads(REFERENCE.read_text())


@pytest.mark.parametrize("case", CASES)
def test_flight_matches_the_numpy_implementation(case, reference):
    got, want = fly(*CASES[case]), reference[case]
    # atol for the outputs that are differences of nearly equal numbers (errors near 0)
    np.testing.assert_allclose(got["outputs"], want["outputs"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(got["state"], want["state"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(got["sums"], want["sums"], rtol=1e-12)


def test_the_flight_exercises_what_it_pins(reference):
    """The pinned flight really crosses +-pi in yaw and tilts."""
    outputs = np.array(reference["starmac_lead"]["outputs"])
    psi_d = outputs[:, 7]
    assert psi_d.max() > 3.0 and psi_d.min() < -3.0
    assert np.abs(outputs[:, 14:16]).max() > math.radians(2.0)


if __name__ == "__main__":
    REFERENCE.write_text(json.dumps({case: fly(*args) for case, args in CASES.items()}) + "\n")
    print(f"wrote {REFERENCE}")
