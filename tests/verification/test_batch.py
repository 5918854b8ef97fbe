"""The batch kernel flies each vehicle as run_verification flies it alone.

Tolerance: every sector number (a, a_windowed, margin, input energy) and the tracking
statistics agree to TOL relative; the verdicts, stability, flown time and the time of the
first violation are equal. (Measured: the trajectories and sector sums are identical bit
for bit; only the tracking RMS differs, in its last bits, because numpy sums the squares
in another order.)
"""

import math
from dataclasses import replace

import numpy as np
import pytest

from airframes import load_airframe
from autopilot.core import Status
from autopilot.flights import Flight
from autopilot.params import ParamStore
from sim import Wind, parse_effects
from verification.batch._jit import AVAILABLE
from verification.batch.fly import BatchVehicle, fly_batch
from verification.run import run_verification

pytestmark = pytest.mark.skipif(not AVAILABLE, reason="the batch kernel needs numba")

TOL = 1e-9


def steps_flight(duration_s, rows, name="steps"):
    """Setpoints (t, (n, e, d), yaw) held until the next row, like a CSV flight."""
    times = [t for t, _, _ in rows]

    def setpoint(t):
        i = max(k for k, t0 in enumerate(times) if t0 <= t) if t >= times[0] else 0
        return np.array(rows[i][1], dtype=float), rows[i][2]
    return Flight(name, duration_s, tuple(map(float, rows[0][1])), rows[0][2], setpoint)


SHORT = steps_flight(6.0, [(0.0, (0, 0, -1), 0.0), (1.0, (2, 0, -1), 0.5), (3.5, (2, 2, -2), -2.8)])


def perturbed(airframe, **physical):
    return replace(airframe, physical=replace(airframe.physical, **physical))


def first_violation(result, loop):
    """The first trace time at which the monitor's verdict of ``loop`` was VIOLATED."""
    for t, reports in zip(result.trace.report_t_s, result.trace.reports):
        if reports[loop].status is Status.VIOLATED:
            return t
    return None


def close(a, b):
    if a is None or b is None:
        return a is b
    return a == b or math.isclose(a, b, rel_tol=TOL, abs_tol=0.0) or (math.isnan(a) and math.isnan(b))


def assert_same_flights(airframe, flight, vehicles, effects=frozenset()):
    batch = fly_batch(airframe, flight, vehicles, effects)
    assert len(batch) == len(vehicles)
    for i, (vehicle, b) in enumerate(zip(vehicles, batch)):
        r = run_verification(airframe, flight, effects, seed=vehicle.seed, params=vehicle.params,
                             plant=vehicle.plant, report_every=1, wind=vehicle.wind,
                             digital=vehicle.digital)
        where = f"vehicle {i}"
        assert (b.stable, b.sim_time_s) == (r.stable, r.sim_time_s), where
        for single, batched in zip(r.reports, b.reports):
            assert batched.loop == single.loop and batched.status is single.status, (where, single)
            assert batched.k == single.k
            for name in ("a", "a_windowed", "margin", "bound", "input_energy"):
                assert close(getattr(batched, name), getattr(single, name)), (where, single.loop, name)
            assert b.first_violation_s[single.loop] == first_violation(r, single.loop), where
        for name, value in r.tracking().items():
            assert close(b.tracking[name], value), (where, name)
    return batch


def random_vehicles(airframe, n, seed=0):
    """Plants with mass, inertia, tau and Kt perturbed, controllers with other gains."""
    rng = np.random.default_rng(seed)
    c, p = airframe.control, airframe.physical
    vehicles = []
    for i in range(n):
        params = ParamStore(airframe)
        params.set("POS_K_ZETA", c.k_zeta * rng.uniform(0.5, 2.0))
        params.set("POS_K_VI", c.k_vI * rng.uniform(0.5, 2.0))
        params.set("ATT_K_YW", c.k_yw * rng.uniform(0.7, 1.3))
        params.set("ATT_K_ETA", c.k_eta * rng.uniform(0.7, 1.3))
        plant = perturbed(airframe, m_kg=p.m_kg * rng.uniform(0.8, 1.2),
                          I_b_kg_m2=tuple(v * rng.uniform(0.8, 1.2) for v in p.I_b_kg_m2),
                          tau_s=p.tau_s * rng.uniform(0.5, 1.5), Kt_m=p.Kt_m * rng.uniform(0.8, 1.2))
        wind = Wind(mean_ned_m_s=tuple(rng.uniform(-3, 3, 3)))
        vehicles.append(BatchVehicle(params, plant, seed=100 + i, wind=wind))
    return vehicles


@pytest.mark.parametrize("name", ["starmac", "hummingbird"])
def test_perturbed_plants_and_gains_fly_as_run_verification_flies_them(name):
    """11 vehicles: more than one block of the vectorised physics, the last one padded."""
    airframe = load_airframe(name)
    assert_same_flights(airframe, SHORT, random_vehicles(airframe, 11))


def test_the_nominal_vehicle_reproduces_the_verify_flight():
    airframe = load_airframe("hummingbird")
    (b,) = assert_same_flights(airframe, SHORT, [BatchVehicle(ParamStore(airframe), airframe)])
    assert b.stable and all(r.status is Status.SATISFIED for r in b.reports)


def test_ground_contact_touch_down_rest_and_lift_off():
    """A heavier STARMAC sags (m_plant - m) g / (k_vI k_zeta) below its setpoint: from 1 m
    up, 30 % heavier touches down, then lifts off when the setpoint climbs to 4 m."""
    starmac = load_airframe("starmac")
    flight = steps_flight(12.0, [(0.0, (0, 0, -1), 0.0), (7.0, (0, 0, -4), 0.0)])
    factors = (1.0, 1.3, 1.6, 2.0)
    vehicles = [BatchVehicle(ParamStore(starmac), perturbed(starmac, m_kg=starmac.physical.m_kg * f))
                for f in factors]
    assert_same_flights(starmac, flight, vehicles)
    heavy = run_verification(starmac, flight, plant=vehicles[1].plant)
    down = np.array(heavy.trace.zeta_ned_m)[:, 2]
    assert (down == 0.0).any() and down[-1] < -0.2         # it landed, and flew again


def test_diverging_vehicles_stop_where_run_verification_stops():
    hummingbird = load_airframe("hummingbird")
    vehicles = []
    for k_yw in (54.0, 1000.0, 5000.0):          # k_yw Ts far beyond the inner loop's limit
        params = ParamStore(hummingbird)
        params.set("ATT_K_YW", k_yw)
        vehicles.append(BatchVehicle(params, hummingbird))
    batch = assert_same_flights(hummingbird, SHORT, vehicles)
    assert [b.stable for b in batch] == [True, False, False]
    assert batch[1].sim_time_s < SHORT.duration_s


@pytest.mark.parametrize("effects", ["noise,quantization,jitter,delay", "flapping,drag,wind",
                                     "flapping,drag,wind,noise,quantization,jitter,delay"])
def test_effects_draw_the_simulators_random_streams(effects):
    """Without flapping and drag the vectorised physics runs; with them each period is the
    simulator's own; the noise, jitter and gusts are the simulator's streams for each seed."""
    for name in ("starmac", "hummingbird"):
        airframe = load_airframe(name)
        assert_same_flights(airframe, SHORT, random_vehicles(airframe, 3, seed=5), parse_effects(effects))


def test_a_vehicle_does_not_depend_on_its_batch():
    hummingbird = load_airframe("hummingbird")
    vehicles = random_vehicles(hummingbird, 9, seed=2)
    together = fly_batch(hummingbird, SHORT, vehicles, parse_effects("noise,jitter"))
    alone = fly_batch(hummingbird, SHORT, vehicles[4:5], parse_effects("noise,jitter"))
    assert alone[0] == together[4]


def test_each_vehicle_has_its_own_digital_effects():
    """Noise, quantization and jitter magnitudes per vehicle (the delay is the batch's)."""
    from sim import DigitalEffects
    starmac = load_airframe("starmac")
    vehicles = [BatchVehicle(ParamStore(starmac), starmac, seed=i,
                             digital=DigitalEffects(noise_position_m=0.002 * (i + 1), quantization_bits=8 + 2 * i,
                                                    jitter_max_fraction=0.05 * i))
                for i in range(4)]
    batch = assert_same_flights(starmac, SHORT, vehicles, parse_effects("noise,quantization,jitter,delay"))
    assert len({b.tracking["rms_m"] for b in batch}) == 4
