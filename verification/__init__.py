"""Verification flights: ``autopilot.core`` flown against ``sim`` in one process, no MAVLink.

- :mod:`verification.run`: :func:`~verification.run.run_verification` (one flight, lockstep
  by construction, optionally a perturbed plant under the nominal controller), its result
  types, and :func:`~verification.run.vehicle_state` (a simulator signal vector as the
  controller's :class:`~autopilot.core.VehicleState`).
- :mod:`verification.schema`: the result's JSON document and the loop and status names.
- :mod:`verification.plotting`: the paper-style figures from plain arrays (also used for
  flight logs); :mod:`verification.plots`: a result's figures.

``sectorpilot verify`` (:mod:`gcs_tools.verify_cmd`) is the command line on top. The package
imports nothing itself, so that the figures and the schema load without the controller and
the simulator.
"""
