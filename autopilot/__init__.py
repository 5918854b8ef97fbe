"""sectorpilot autopilot: the paper's nested PD controller (``autopilot.core``),
its parameter table (``autopilot.params``) and, later, the MAVLink vehicle."""
