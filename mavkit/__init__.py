"""MAVLink pieces shared by the simulator and the autopilot.

Like ``airframes``, this package sits beside ``sim`` and ``autopilot`` so that
both can import it without importing each other; it depends only on the
standard library and pymavlink.

``mavkit.geo``     the flat-earth NED <-> geodetic conversion and PX4 SITL's
                   default home.
"""
