"""sectorpilot simulator: quadrotor dynamics. Never imports ``autopilot``.

The plant of Kottenstette & Porter (eqs. 8-12, 14, 17) with switchable
aerodynamic effects (blade flapping, rotor and body drag, wind), ground contact,
a fixed-step RK4 and switchable digital effects (noise, delay, quantization,
jitter). See ``docs/aerodynamics.md`` for the aerodynamic model.

>>> from sim import Simulator, parse_effects
>>> sim = Simulator("starmac", effects=parse_effects("flapping,drag"), start_hovering=True,
...                 initial_position_ned_m=(0.0, 0.0, -2.0))
>>> sim.advance([4.48] * 4, 0.02)
>>> m = sim.measure()
"""

from .digital import DigitalEffects
from .dynamics import derivative
from .effects import AERO_EFFECTS, DIGITAL_EFFECTS, EFFECTS, parse_effects
from .measurement import Imu, Measurement
from .simulator import Simulator
from .state import State
from .wind import Wind

__all__ = ["Simulator", "Measurement", "Imu", "State", "DigitalEffects", "Wind", "derivative",
           "parse_effects", "EFFECTS", "AERO_EFFECTS", "DIGITAL_EFFECTS"]
