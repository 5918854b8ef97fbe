"""The navigator: flight modes and what each one asks of the controller.

Pure, like ``autopilot.core``: no sockets and no clock. It turns commands
(take off, land, return, hold, reposition, missions, offboard setpoints) into
the position or velocity setpoint of each control step, which then goes
through the paper's setpoint conditioning like any other.
"""
