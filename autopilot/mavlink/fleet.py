"""Several vehicles' autopilots in one process (``python -m autopilot --count N``).

Each :class:`~autopilot.mavlink.node.AutopilotNode` keeps everything a vehicle has on its
own: its system id, its ground-station and API sockets, its own lockstep socket to its
own simulator, its telemetry, log and protocols. What they share is the interpreter
(numpy, scipy and the dialect module are loaded once: most of a process's memory) and
one ``select`` over every socket, so a lockstep step of one vehicle is served as soon as
its datagram arrives, whoever else is waiting. The wall-clock housekeeping (sensor
time-out, transfer time-outs, signing reports, log flush) runs for a vehicle after each
of its datagrams and for all of them every :data:`HOUSEKEEPING_S`.

Busy polling is a single vehicle's ``--speed max`` device (one core per process) and is
not used here: a fleet is for ``--speed 1``.
"""

from __future__ import annotations

import select
import time

from .node import AutopilotNode

__all__ = ["NodeFleet", "HOUSEKEEPING_S"]

HOUSEKEEPING_S = 0.05
"""Wall time between two housekeeping rounds of every vehicle (one alone runs it after
each of its steps; at 50-100 Hz per vehicle that is this often anyway)."""

SELECT_TIMEOUT_S = 0.05


class NodeFleet:
    """The nodes' loop: :meth:`run` serves them until ``running`` is cleared."""

    def __init__(self, nodes: list[AutopilotNode]):
        self.nodes = nodes
        self.running = True
        self._sockets = {}
        for node in nodes:
            self._sockets[node.hil.sock] = (node, None)
            for link in node.links:
                self._sockets[link.sock] = (node, link)

    def run(self) -> None:
        sockets = list(self._sockets)
        for node in self.nodes:
            node.hil.heartbeat()
        last_round = time.monotonic()
        try:
            while self.running:
                ready, _, _ = select.select(sockets, [], [], SELECT_TIMEOUT_S)
                served: dict[int, AutopilotNode] = {}
                for sock in ready:
                    node, link = self._sockets[sock]
                    if link is None:
                        node._on_hil()
                    else:
                        node._on_gcs(link)
                    served[id(node)] = node
                now = time.monotonic()
                if now - last_round >= HOUSEKEEPING_S:
                    last_round = now
                    served = {id(node): node for node in self.nodes}
                for node in served.values():
                    node._housekeeping()
                    for link in node.links:
                        link.flush()
        finally:
            for node in self.nodes:
                node.close()
