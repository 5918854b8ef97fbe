"""The telemetry clock (docs/sitl.md, Telemetry clock): streams in simulation time, or capped in
wall time too, counted against a wall clock the test steps by hand."""

from __future__ import annotations

import pytest

from autopilot.mavlink.telemetry import AUTO_WALL_ABOVE, Scheduler

STEP_US = 10_000                    # a 100 Hz control loop
RATE_HZ = 10.0


class Clock:
    def __init__(self):
        self.s = 0.0

    def __call__(self) -> float:
        return self.s


def run(clock_name: str, speed: float, sim_s: float, log_capped: bool = True):
    """(frames for the links, frames for the .tlog only, the scheduler) of one 10 Hz stream over
    ``sim_s`` of simulation time running at ``speed`` times the wall clock."""
    wall = Clock()
    s = Scheduler(clock_name, wall_s=wall, log_capped=log_capped)
    s.add("ATTITUDE", RATE_HZ, lambda: ["ATTITUDE"])
    sent = logged = 0
    for k in range(round(sim_s * 1e6 / STEP_US)):
        wall.s = k * STEP_US * 1e-6 / speed
        send, log = s.due_split(k * STEP_US)
        sent, logged = sent + len(send), logged + len(log)
    return sent, logged, s


def test_sim_clock_streams_at_the_rate_in_simulation_time_whatever_the_speed():
    for speed in (1.0, 100.0):
        assert run("sim", speed, 10.0)[:2] == (100, 0)


@pytest.mark.parametrize("speed", [2.0, 10.0, 100.0, 1000.0])
def test_wall_clock_bounds_the_frames_per_wall_second_by_the_rate_and_logs_the_rest(speed):
    sim_s = 10.0 * speed                              # 10 s of wall time
    sent, logged, _ = run("wall", speed, sim_s)
    assert sent <= RATE_HZ * 10.0 + 1                 # at most the rate, per wall second
    assert sent >= RATE_HZ * 10.0 - 1                 # and the rate, when the simulation is faster
    assert sent + logged == RATE_HZ * sim_s           # the .tlog keeps the simulation-time rate


def test_wall_clock_changes_nothing_at_real_time_or_slower():
    assert run("wall", 1.0, 10.0)[:2] == (100, 0)
    assert run("wall", 0.5, 10.0)[:2] == (100, 0)


def test_wall_clock_at_real_time_with_jitter_holds_no_frame_back():
    import random
    rng = random.Random(1)
    wall = Clock()
    s = Scheduler("wall", wall_s=wall)
    s.add("ATTITUDE", RATE_HZ, lambda: ["ATTITUDE"])
    sent = 0
    for k in range(1000):                             # 10 s, the wall clock +-30 ms off
        wall.s = k * STEP_US * 1e-6 + rng.uniform(-0.03, 0.03)
        sent += len(s.due_split(k * STEP_US)[0])
    assert sent == 100


def test_without_a_log_the_capped_frames_are_not_even_built():
    built = []
    wall = Clock()
    s = Scheduler("wall", wall_s=wall, log_capped=False)
    s.add("ATTITUDE", RATE_HZ, lambda: built.append(1) or ["ATTITUDE"])
    for k in range(1000):                             # 10 s of simulation in 0.1 s of wall time
        wall.s = k * 1e-4
        s.due_split(k * STEP_US)
    assert len(built) == 2


def test_auto_caps_above_20x_real_time_and_not_at_the_speeds_clients_keep_up_with():
    assert run("auto", 10.0, 100.0)[:2] == (1000, 0)            # --speed 10: PX4's rates
    sent, logged, s = run("auto", 100.0, 1000.0)                 # --speed max: capped after 1 s
    assert s.capped and sent + logged == 10_000
    assert sent < RATE_HZ * (1.0 * 100.0) + RATE_HZ * 10.0 + 2   # the first window uncapped
    assert AUTO_WALL_ABOVE == 20.0
