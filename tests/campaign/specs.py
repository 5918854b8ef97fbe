"""Small campaign specs for the tests: a 4 s CSV flight, tens of flights."""

from __future__ import annotations

import textwrap
from pathlib import Path

FLIGHT_CSV = """t,north,east,down,yaw
0,0,0,-1,0
0.5,1.5,0,-1,30
2.5,1.5,1,-2,-60
4,0,0,-1,0
"""

SMALL = """
name = "small"
airframe = "hummingbird"
flights = ["steps.csv"]
samples = 8
seed = 11
batch = 5

[parameters.k_zeta]
grid = [1.2, 2.4]

[parameters.m_kg]
uniform = [-0.2, 0.2]
relative = true

[parameters.I_b_kg_m2]
uniform = [-0.2, 0.2]
relative = true

[parameters.tau_s]
normal = [0.0, 0.25]
relative = true

[parameters.Kt_m]
uniform = [0.02, 0.03]

[parameters.k_vI]
uniform = [0.6, 1.6]
"""
"""2 grid points x 8 samples = 16 flights in 4 batches, mass, inertia, tau, Kt and two gains."""


def write(directory: Path, spec: str = SMALL, name: str = "small.toml") -> Path:
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "steps.csv").write_text(FLIGHT_CSV)
    path = directory / name
    path.write_text(textwrap.dedent(spec))
    return path
