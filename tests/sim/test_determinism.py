"""Reproducibility: bit-identical runs, reset, and the numba / plain-Python kernels."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from sim import Simulator

REPO = Path(__file__).resolve().parents[2]

SCENARIO = """
import json, math
from sim import Simulator
sim = Simulator("hummingbird", effects="all", seed=7, start_hovering=True,
                initial_position_ned_m=(0.0, 0.0, -3.0))
for k in range(60):
    a = 0.1 * math.sin(0.3 * k)
    sim.advance((1.2 * (1 + a), 1.2 * (1 - a), 1.2, 1.25), 0.01)
print(json.dumps({"x": sim.state.pack().tolist(), "m": list(sim.measure().position_ned_m)}))
"""


def _run(seed, sim=None):
    sim = sim or Simulator("starmac", effects="all", seed=seed, start_hovering=True,
                           initial_position_ned_m=(0.0, 0.0, -3.0))
    trace = []
    for k in range(100):
        a = 0.1 * math.sin(0.3 * k)
        sim.advance((4.5 * (1 + a), 4.5 * (1 - a), 4.5, 4.6), 0.02)
        trace.append((sim.state.pack(), sim.measure(), sim.wind_ned_m_s))
    return trace, sim


def _same(a, b):
    return all(np.array_equal(x1, x2) and m1 == m2 and w1 == w2
               for (x1, m1, w1), (x2, m2, w2) in zip(a, b))


def test_same_seed_gives_bit_identical_trajectories_with_all_effects():
    (a, _), (b, _), (c, _) = _run(7), _run(7), _run(8)
    assert _same(a, b)
    assert not np.array_equal(a[-1][0], c[-1][0])


def test_reset_reproduces_a_fresh_simulator():
    a, sim = _run(7)
    sim.reset()
    b, _ = _run(7, sim)
    assert _same(a, b)


def test_numba_and_plain_python_kernels_agree():
    """The pure-Python fallback (SECTORPILOT_NO_NUMBA=1) integrates the same model."""
    env = {**os.environ, "SECTORPILOT_NO_NUMBA": "1"}
    out = subprocess.run([sys.executable, "-c", SCENARIO], cwd=REPO, env=env, check=True,
                         capture_output=True, text=True).stdout
    fallback = json.loads(out)
    here = {}
    exec(SCENARIO.replace("print(", "here['out'] = ("), {"here": here})
    compiled = json.loads(here["out"])
    assert np.allclose(fallback["x"], compiled["x"], rtol=1e-9, atol=1e-12)
    assert np.allclose(fallback["m"], compiled["m"], atol=1e-9)


def test_sim_never_imports_autopilot():
    code = "import sys, sim; sys.exit(any(m.split('.')[0] == 'autopilot' for m in sys.modules))"
    assert subprocess.run([sys.executable, "-c", code], cwd=REPO).returncode == 0
