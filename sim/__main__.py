"""``python -m sim``: the simulator process, PX4's HIL contract over UDP in lockstep.

See ``docs/hil-link.md`` for the protocol. Bad arguments exit with status 2 and
one line on stderr, a port that cannot be bound with status 1; SIGINT / SIGTERM
exit 0. ``--count N`` simulates N vehicles in this one process, each with its own
socket (``--hil-port`` + k, or an ephemeral one each), world and autopilot
(``sim.fleet``).
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import ipaddress
import math
import signal
import sys
from time import monotonic

from airframes import AirframeError, load_airframe
from mavkit.failures import parse_failure
from mavkit.sim_params import parse_assignment

from .effects import EFFECTS, parse_effects
from .failures import SensorFailures
from .hil_link import HilLink, run_lockstep
from .hil_messages import STATE_MESSAGES, HilEncoder, Home
from .pacing import Pacer
from .sensors import SensorParams, Sensors
from .simulator import Simulator
from .world import World

SENSOR_MODELS = ("realistic", "ideal", "measured")
RECORD_COLUMNS = "t,north,east,down,vn,ve,vd,roll,pitch,yaw,p,q,r,landed"
RECORD_FLUSH_S = 1.0


class _UsageError(Exception):
    """Bad input: reported in one line, exit status 2."""


class _Stopped(Exception):
    """SIGINT or SIGTERM."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise _UsageError(message)


def _floats(text: str, n: int, what: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != n or not all(map(math.isfinite, values)):
        raise argparse.ArgumentTypeError(f"expected {what} ({n} finite numbers separated by "
                                         f"commas), got {text!r}")
    return values


def _ned(text: str):
    north, east, down = _floats(text, 3, "N,E,D in m")
    if down > 0.0:
        raise argparse.ArgumentTypeError(f"D must be <= 0 (the ground is at D = 0), got {text!r}")
    return north, east, down


def _home(text: str) -> Home:
    lat, lon, alt = _floats(text, 3, "LAT,LON,ALT in deg, deg, m AMSL")
    if not (-90.0 < lat < 90.0 and -180.0 <= lon <= 180.0):
        raise argparse.ArgumentTypeError(f"latitude must be in (-90, 90) and longitude in "
                                         f"[-180, 180], got {text!r}")
    return Home(lat, lon, alt)


def _number(text: str, check, what: str, kind=float):
    try:
        value = kind(text)
    except ValueError:
        value = None
    if value is None or not check(value):
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
    return value


def _host(text: str) -> str:
    try:
        return str(ipaddress.ip_address(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an IP address, got {text!r}") from None


def _speed(text: str) -> float:
    if text.strip().lower() == "max":
        return math.inf
    return _number(text, lambda v: math.isfinite(v) and v > 0, "a positive factor or 'max'")


def _checked(parse):
    """An argparse type from a parser raising ValueError with a one-line reason."""
    def convert(text: str):
        try:
            return parse(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    return convert


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m sim", description="Quadrotor simulator speaking PX4's HIL "
                "contract (HIL_SENSOR, ODOMETRY / HIL_STATE_QUATERNION, HIL_GPS -> "
                "HIL_ACTUATOR_CONTROLS) over UDP in lockstep; see docs/hil-link.md.")
    p.add_argument("--airframe", required=True, help="starmac, hummingbird or a TOML file")
    p.add_argument("--hil-host", default="127.0.0.1", help="address to bind (default %(default)s)")
    p.add_argument("--autopilot-host", action="append", default=[], type=_host, metavar="ADDR",
                   help="an address besides the loopback the autopilot may send from (repeatable); "
                        "datagrams from any other address are ignored")
    p.add_argument("--hil-port", type=lambda t: _number(t, lambda v: 0 <= v <= 65535,
                                                        "a port 0..65535", int),
                   default=4560, help="UDP port to bind, 0 = ephemeral (default %(default)s)")
    p.add_argument("--speed", type=_speed, default=1.0,
                   help="sim time <= N x wall time, or 'max' (default 1)")
    p.add_argument("--effects", type=_checked(parse_effects), default=frozenset(),
                   help=f"all, none or a list of {','.join(EFFECTS)} (default none)")
    p.add_argument("--seed", type=lambda t: _number(t, lambda v: v >= 0, "an integer >= 0", int),
                   default=0, help="seed of the wind, noise and jitter streams (default 0)")
    p.add_argument("--physics-rate", type=lambda t: _number(
        t, lambda v: math.isfinite(v) and v > 0, "a positive rate in Hz"),
                   default=1000.0, metavar="HZ", help="RK4 rate (default %(default)g)")
    p.add_argument("--start-ned", type=_ned, default=(0.0, 0.0, 0.0), metavar="N,E,D",
                   help="initial NED position in m, D <= 0 (default 0,0,0: landed)")
    p.add_argument("--start-yaw", type=lambda t: _number(t, math.isfinite, "degrees"),
                   default=0.0, metavar="DEG", help="initial yaw (default 0)")
    p.add_argument("--start-hovering", action="store_true",
                   help="start airborne with every rotor at m g / 4")
    p.add_argument("--state-message", choices=STATE_MESSAGES, default="odometry",
                   help="vehicle state message (default %(default)s)")
    p.add_argument("--home", type=_home, action="append", default=[], metavar="LAT,LON,ALT",
                   help="geodetic NED origin, deg, deg, m AMSL (default %s); with --count once "
                        "for all or once per vehicle" % ",".join(map(str, Home())))
    p.add_argument("--sensors", choices=SENSOR_MODELS, default="realistic",
                   help="HIL_SENSOR and HIL_GPS from the sensor models of sim/sensors.py with "
                        "their noise, bias, rates and latency (realistic), the same models "
                        "exact (ideal), or encoded from the simulator's measurement with the "
                        "--effects (measured) (default %(default)s)")
    p.add_argument("--record", action="append", default=[], metavar="PATH.csv",
                   help="CSV of the true state after each step (with --count once per vehicle)")
    p.add_argument("--count", type=lambda t: _number(t, lambda v: 1 <= v <= 255, "a count 1..255", int),
                   default=1, metavar="N", help="simulate N vehicles in this process, on --hil-port "
                   "+ 0..N-1 (0: an ephemeral port each; default 1)")
    p.add_argument("--busy-poll-us", type=lambda t: _number(
        t, lambda v: 0 <= v <= 1_000_000, "microseconds 0..1000000", int), default=0, metavar="US",
                   help="poll for the autopilot's answer this long before blocking; for --speed "
                        "max with the autopilot on another core (default 0)")
    p.add_argument("--fail", type=_checked(parse_failure), action="append", default=[],
                   metavar="UNIT:INSTANCE:TYPE[@T]",
                   help="inject a failure at T s of simulation time (default 0), e.g. "
                        "motor:1:off@30, gps:0:off@12.5, battery:0:wrong@60 (repeatable; "
                        "see docs/hil-link.md, Failures)")
    p.add_argument("--param", type=_checked(parse_assignment), action="append", default=[],
                   metavar="NAME=VALUE",
                   help="a SIM_* parameter from the start, e.g. SIM_BAT_DRAIN=120 (repeatable)")
    return p


def _simulator(args, warm: bool = True) -> Simulator:
    """The simulator of the arguments, checked for a lockstep step of whole
    microseconds and whole physics steps."""
    try:
        airframe = load_airframe(args.airframe)
    except AirframeError as exc:
        raise _UsageError(f"--airframe: {exc}") from None
    Ts_us = airframe.control.Ts_s * 1e6
    if abs(Ts_us - round(Ts_us)) > 1e-6:
        raise _UsageError(f"control sample time {airframe.control.Ts_s!r} s is not a whole "
                          "number of microseconds")
    steps = airframe.control.Ts_s * args.physics_rate
    if round(steps) < 1 or abs(steps - round(steps)) > 1e-6:
        raise _UsageError(f"--physics-rate {args.physics_rate:g} Hz does not give a whole number "
                          f"of physics steps per control period ({airframe.control.Ts_s:g} s)")
    try:
        sim = Simulator(airframe, effects=args.effects, seed=args.seed,
                        physics_rate_hz=args.physics_rate, initial_position_ned_m=args.start_ned,
                        initial_yaw_rad=math.radians(args.start_yaw),
                        start_hovering=args.start_hovering)
    except ValueError as exc:
        raise _UsageError(str(exc)) from None
    if warm:
        _warm_up(airframe, args)
    return sim


def _warm_up(airframe, args) -> None:
    """Compile (or load from numba's cache) the physics kernel before the port is announced.

    In a fresh checkout the first compile takes several seconds; done during the first
    lockstep step, it would stall the link long enough for the autopilot to declare its
    sensors lost. A throwaway simulator takes one control period instead.
    """
    Simulator(airframe, effects=args.effects, physics_rate_hz=args.physics_rate).advance(
        [0.0] * 4, airframe.control.Ts_s)


class CsvRecorder:
    """``--record``: one row of the true state per step (columns :data:`RECORD_COLUMNS`,
    floats as ``repr``), flushed at least every :data:`RECORD_FLUSH_S` wall seconds
    while steps run, and at every re-send while the autopilot is silent."""

    def __init__(self, path: str):
        try:
            self._file = open(path, "w", encoding="ascii", newline="")
        except OSError as exc:
            raise _UsageError(f"--record: cannot open {path}: {exc.strerror}") from None
        self._file.write(RECORD_COLUMNS + "\n")
        self._flushed_s = monotonic()

    def record(self, time_usec: int, sim: Simulator) -> None:
        m = sim.truth()
        row = (time_usec / 1e6, *m.position_ned_m, *m.velocity_ned_m_s, *m.euler_rad,
               *m.body_rate_frd_rad_s)
        self._file.write(f"{','.join(map(repr, row))},{int(m.landed)}\n")
        if monotonic() - self._flushed_s >= RECORD_FLUSH_S:
            self.flush()

    def flush(self) -> None:
        self._file.flush()
        self._flushed_s = monotonic()

    def close(self) -> None:
        self._file.close()


def _sensors(args, sim: Simulator, home: Home, k: int = 0) -> Sensors | None:
    """The sensor models of ``--sensors`` (None: ``measured``) of the k-th vehicle, seeded from
    ``--seed`` + k (each vehicle its own receiver's errors; vehicle 0 as a lone vehicle)."""
    if args.sensors == "measured":
        return None
    params = SensorParams() if args.sensors == "realistic" else SensorParams.ideal()
    return Sensors(params, seed=args.seed + k, home=tuple(home),
                   imu_period_s=sim.airframe.control.Ts_s)


def _per_vehicle(values: list, count: int, option: str, default):
    """``values`` (one, or one per vehicle) spread over ``count`` vehicles."""
    if not values:
        return [default] * count
    if len(values) == 1:
        return values * count
    if len(values) != count:
        raise _UsageError(f"{option} given {len(values)} times for {count} vehicles (give it once, "
                          "or once per vehicle)")
    return values


def _serve(args) -> int:
    if args.count > 1 and len(args.record) == 1:
        raise _UsageError("--record names one file: give it once per vehicle with --count")
    homes = _per_vehicle(args.home, args.count, "--home", Home())
    records = _per_vehicle(args.record, args.count, "--record", None)
    if args.count > 1 and args.hil_port and args.hil_port + args.count - 1 > 65535:
        raise _UsageError(f"--hil-port {args.hil_port} + {args.count} vehicles goes beyond 65535")
    sims = [_simulator(args, warm=k == 0) for k in range(args.count)]
    counters = []
    # SIGUSR1: each vehicle's counters so far (a benchmark's window; docs/sitl.md, Fleet)
    signal.signal(signal.SIGUSR1, lambda *_: [line("counters") for line in counters])
    with contextlib.ExitStack() as resources:
        vehicles = []
        for k, (sim, home, record) in enumerate(zip(sims, homes, records)):
            recorder = None
            if record:
                recorder = CsvRecorder(record)
                resources.callback(recorder.close)
            port = args.hil_port + k if args.hil_port else 0
            try:
                link = HilLink(args.hil_host, port, busy_poll_s=args.busy_poll_us * 1e-6,
                               allowed_hosts=args.autopilot_host)
            except OSError as exc:
                print(f"sim: error: cannot bind udp {args.hil_host}:{port}: {exc}", file=sys.stderr)
                return 1
            resources.callback(link.close)
            if args.count > 1:
                link.log = _prefixed(link.log, f"vehicle {k}: ")
            pacer = None if math.isinf(args.speed) else Pacer(args.speed,
                                                               period_s=sim.airframe.control.Ts_s)
            counters.append(_counters_line(link, pacer))
            resources.callback(counters[-1], "stopped after")
            failures = SensorFailures(seed=args.seed, home_alt_m=home.alt_m)
            world = World(sim, HilEncoder(home, args.state_message, failures=failures),
                          args.fail, args.param, log=link.log, sensors=_sensors(args, sim, home, k),
                          truth=True)
            vehicles.append((world, link, pacer, recorder))
            host, bound = link.address
            print(f"sim: listening on udp {host}:{bound}", flush=True)
        gc.freeze()     # the start-up's objects: a full collection no longer walks them
        if args.count == 1:
            world, link, pacer, recorder = vehicles[0]
            run_lockstep(world, link, pacer, recorder)
        else:
            from .fleet import LockstepVehicle, run_fleet
            run_fleet([LockstepVehicle(*vehicle) for vehicle in vehicles])


def _prefixed(log, prefix: str):
    return lambda text: log(prefix + text)


def _counters_line(link, pacer):
    """A vehicle's steps, re-sends and late steps, as one line (its last line at the stop,
    and at each SIGUSR1; the benchmarks read them)."""
    def line(what: str):
        late = pacer.late if pacer is not None else 0
        link.log(f"{what} {link.steps} steps, {link.resends} re-sent, {late} late")
    return line


def _stop(signum, frame):
    raise _Stopped()


def main(argv=None) -> int:
    """Run the simulator; the exit status (0 after SIGINT / SIGTERM, 2 on bad input,
    1 if the port cannot be bound)."""
    signal.signal(signal.SIGINT, _stop)
    signal.signal(signal.SIGTERM, _stop)
    try:
        return _serve(_parser().parse_args(argv))
    except _UsageError as exc:
        print(f"sim: error: {exc}", file=sys.stderr)
        return 2
    except _Stopped:
        return 0


if __name__ == "__main__":
    sys.exit(main())
