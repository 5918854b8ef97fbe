"""MAVLink pieces shared by the simulator and the autopilot.

Like ``airframes``, this package sits beside ``sim`` and ``autopilot`` so that
both can import it without importing each other; it depends only on the
standard library and pymavlink, and on no dialect: the message classes (or a
CRC_EXTRA map) come in as arguments.

``mavkit.frames``  the one MAVLink 2 frame codec of the HIL link: CRC, frame
                   encoder, datagram splitter and decoder (docs/hil-link.md).
``mavkit.geo``     the flat-earth NED <-> geodetic conversion and PX4 SITL's
                   default home.
``mavkit.failures`` the (FAILURE_UNIT, FAILURE_TYPE) pairs the simulator models.
"""
