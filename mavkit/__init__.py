"""MAVLink pieces shared by the simulator and the autopilot.

Like ``airframes``, this package sits beside ``sim`` and ``autopilot`` so that
both can import it without importing each other; it depends only on the
standard library and pymavlink. The frame codec depends on no dialect (the
message classes, or a CRC_EXTRA map, come in as arguments); the failure and
parameter tables use the enums of common.xml, which every dialect includes.

``mavkit.frames``      the one MAVLink 2 frame codec of the HIL link: CRC, frame
                       encoder, datagram splitter and decoder (docs/hil-link.md).
``mavkit.geo``         the flat-earth NED <-> geodetic conversion and PX4 SITL's
                       default home.
``mavkit.failures``    the FAILURE_UNIT x FAILURE_TYPE combinations the simulator
                       models, and the ``--fail UNIT:INSTANCE:TYPE@T`` form.
``mavkit.sim_params``  the simulator's SIM_* parameters (PX4's names, defaults,
                       ranges) and their wire encoding.
``mavkit.ports``       PX4 SITL's multi-vehicle ports of instance I, and the check
                       that no two vehicles' ports meet.
"""
