"""PX4 SITL's multi-vehicle ports, and the check that no two vehicles' ports meet.

Instance ``I`` (PX4's ``px4_instance``) is system id ``1 + I``; its simulator listens on
UDP ``4560 + I``; it sends its ground-station traffic from ``18570 + I`` to ``14550`` (the
same port for every instance: one QGroundControl link sees every vehicle, told apart by
system id) and its API traffic from ``14580 + I`` to ``14540 + I`` (one MAVSDK connection
per vehicle, as PX4's ``px4-rc.mavlink``). Both processes and the launcher take their
defaults from here.

With these bases the API port ``14540 + I`` reaches the ground-station port at ``I = 10``,
so instances ``0..MAX_INSTANCE`` (at most ten vehicles) are accepted on the default ports;
a fleet given its own API base (``--api-port``) may be larger, as long as
:func:`check_fleet` finds no two ports equal.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["SIM_PORT", "GCS_PORT", "GCS_LOCAL_PORT", "API_PORT", "API_LOCAL_PORT", "MAX_INSTANCE",
           "VehiclePorts", "vehicle_ports", "check_fleet"]

SIM_PORT = 4560             # + I: the simulator (HIL) link
GCS_PORT = 14550            # every instance: where QGroundControl / MAVProxy / pymavlink listen
GCS_LOCAL_PORT = 18570      # + I: the vehicle's ground-station socket
API_PORT = 14540            # + I: where MAVSDK listens
API_LOCAL_PORT = 14580      # + I: the vehicle's API socket

MAX_INSTANCE = 9
"""The last instance on the default ports: instance 10's API port would be 14550."""

MAX_SYSID = 255


@dataclass(frozen=True)
class VehiclePorts:
    """One vehicle's ports (0: the system picks a local port)."""
    instance: int
    hil: int
    gcs_remote: int
    gcs_local: int
    api_remote: int
    api_local: int

    @property
    def sysid(self) -> int:
        return 1 + self.instance

    def named(self) -> dict[str, int]:
        return {"simulator port": self.hil, "ground-station local port": self.gcs_local,
                "API port": self.api_remote, "API local port": self.api_local}


def _pick(explicit: int | None, base: int, instance: int, offset: int) -> int:
    """The default ``base + instance``; an explicit port is the fleet's first vehicle's and
    goes up by one per vehicle (``offset``), except 0 (any free port) which stays 0."""
    if explicit is None:
        return base + instance
    return explicit + offset if explicit else 0


def vehicle_ports(instance: int, offset: int = 0, *, hil: int | None = None, gcs_remote: int | None = None,
                  gcs_local: int | None = None, api_remote: int | None = None,
                  api_local: int | None = None) -> VehiclePorts:
    """The ports of ``instance``, the ``offset``-th vehicle of a fleet: PX4's defaults, or the
    explicit bases given (the ground-station remote port is shared, never offset)."""
    return VehiclePorts(
        instance=instance,
        hil=_pick(hil, SIM_PORT, instance, offset),
        gcs_remote=GCS_PORT if gcs_remote is None else gcs_remote,
        gcs_local=_pick(gcs_local, GCS_LOCAL_PORT, instance, offset),
        api_remote=_pick(api_remote, API_PORT, instance, offset),
        api_local=_pick(api_local, API_LOCAL_PORT, instance, offset))


def check_fleet(first_instance: int, count: int, **explicit: int | None) -> list[VehiclePorts]:
    """The ports of instances ``first_instance .. first_instance + count - 1`` (keywords as
    :func:`vehicle_ports`); ValueError (one line) if an instance is out of range or any two
    ports of the fleet are equal (the shared ground-station port apart)."""
    if count < 1:
        raise ValueError(f"the vehicle count must be at least 1, got {count}")
    last = first_instance + count - 1
    if first_instance < 0 or last > MAX_SYSID - 1:
        raise ValueError(f"instances must be in 0..{MAX_SYSID - 1} (system id 1 + I), "
                         f"got {first_instance}..{last}")
    if explicit.get("api_remote") is None and last > MAX_INSTANCE:
        raise ValueError(f"instance {last} is beyond {MAX_INSTANCE}: on PX4's default ports instance "
                         f"{MAX_INSTANCE + 1}'s API port {API_PORT + MAX_INSTANCE + 1} is the ground-station "
                         f"port {GCS_PORT} (at most {MAX_INSTANCE + 1} vehicles; give --api-port BASE for "
                         "a larger fleet)")
    fleet = [vehicle_ports(first_instance + k, k, **explicit) for k in range(count)]
    owner: dict[int, str] = {fleet[0].gcs_remote: "the ground-station port"}
    for v in fleet:
        for what, port in v.named().items():
            if port == 0:
                continue
            if not 1 <= port <= 65535:
                raise ValueError(f"instance {v.instance}'s {what} {port} is not in 1..65535")
            mine = f"instance {v.instance}'s {what}"
            if port in owner:
                raise ValueError(f"{mine} {port} is also {owner[port]}")
            owner[port] = mine
    return fleet
