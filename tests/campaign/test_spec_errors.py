"""A bad campaign spec exits 2 with one line naming what is wrong, before anything flies."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from gcs_tools.cli import main

from .specs import SMALL, write

SECTORPILOT = str(Path(sys.executable).with_name("sectorpilot"))


def run(tmp_path, spec, capsys):
    path = write(tmp_path, spec, "bad.toml")
    code = main(["campaign", str(path), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err.strip()
    return code, err


BAD = {
    "unknown parameter": (SMALL + "\n[parameters.k_foo]\ngrid = [1.0]\n", "parameters.k_foo: unknown parameter"),
    "negative mass, absolute": (SMALL.replace("[parameters.m_kg]\nuniform = [-0.2, 0.2]\nrelative = true",
                                              "[parameters.m_kg]\nuniform = [-0.1, 0.5]"),
                                "m_kg = -0.1 kg: must be positive"),
    "negative mass, relative": (SMALL.replace("uniform = [-0.2, 0.2]\nrelative = true\n\n[parameters.I_b",
                                              "uniform = [-1.5, 0.2]\nrelative = true\n\n[parameters.I_b"),
                                "parameters.m_kg: uniform -1.5 (relative) gives m_kg = -0.2445 kg: must be positive"),
    "negative mass drawn from a normal": (SMALL.replace("[parameters.m_kg]\nuniform = [-0.2, 0.2]",
                                                        "[parameters.m_kg]\nnormal = [0.0, 2.0]"),
                                          "parameters.m_kg: sample"),
    "empty range": (SMALL.replace("uniform = [0.02, 0.03]", "uniform = [0.03, 0.03]"),
                    "parameters.Kt_m: uniform: empty range [0.03, 0.03]"),
    "empty grid": (SMALL.replace("grid = [1.2, 2.4]", "grid = []"), "parameters.k_zeta: grid: empty grid"),
    "zero standard deviation": (SMALL.replace("normal = [0.0, 0.25]", "normal = [0.0, 0.0]"),
                                "parameters.tau_s: normal: the standard deviation must be positive"),
    "gain outside its range": (SMALL.replace("grid = [1.2, 2.4]", "grid = [1.2, 0.0]"),
                               "parameters.k_zeta: grid 0 gives k_zeta: POS_K_ZETA: 0 is outside"),
    "two distributions": (SMALL.replace("grid = [1.2, 2.4]", "grid = [1.2, 2.4]\nuniform = [1, 2]"),
                          "parameters.k_zeta: give exactly one of uniform, normal, grid"),
    "unknown key": (SMALL + "\nsampels = 3\n", "unknown key 'sampels'"),
    "unknown airframe": (SMALL.replace('airframe = "hummingbird"', 'airframe = "nosuch"'),
                         "nosuch: no such airframe file"),
    "unknown effect": (SMALL.replace('batch = 5', 'batch = 5\neffects = "flapping,fog"'), "unknown effect 'fog'"),
    "missing flight file": (SMALL.replace('"steps.csv"', '"nosuch.csv"'), "no such flight file"),
    "no samples": (SMALL.replace("samples = 8", "samples = 0"), "samples must be an integer >= 1"),
    "wind without aerodynamics": (SMALL + "\n[parameters.wind_n_m_s]\nuniform = [0.0, 3.0]\n",
                                  "parameters.wind_n_m_s: the wind acts only through the flapping and drag"),
    "integer parameter drawn": (SMALL.replace('batch = 5', 'batch = 5\neffects = "quantization"')
                                + "\n[parameters.quantization_bits]\nuniform = [8, 16]\n",
                                "parameters.quantization_bits: takes integer values"),
    "not TOML": ("airframe = \n", "not valid TOML"),
}


@pytest.mark.parametrize("case", BAD)
def test_a_bad_spec_exits_2_with_one_line_naming_the_problem(case, tmp_path, capsys):
    spec, expected = BAD[case]
    code, err = run(tmp_path, spec, capsys)
    assert code == 2, err
    assert len(err.splitlines()) == 1, err
    assert err.startswith("sectorpilot campaign: error: ") and expected in err, err
    assert not (tmp_path / "out").exists()          # refused before anything was written


def test_the_console_script_exits_2_without_a_traceback(tmp_path):
    path = write(tmp_path, SMALL.replace("samples = 8", "samples = -1"), "bad.toml")
    proc = subprocess.run([SECTORPILOT, "campaign", str(path)], capture_output=True, text=True,
                          cwd=tmp_path, timeout=120, env={**os.environ, "MPLBACKEND": "Agg"})
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == ["sectorpilot campaign: error: " + str(path) +
                                               ": samples must be an integer >= 1, got -1"]


def test_workers_and_scheduler_together_are_refused(tmp_path, capsys):
    path = write(tmp_path)
    code = main(["campaign", str(path), "--scheduler", "tcp://127.0.0.1:1", "--workers", "2"])
    assert code == 2 and "--workers sizes the local cluster" in capsys.readouterr().err


def test_an_unreachable_scheduler_is_one_line(tmp_path, capsys):
    path = write(tmp_path)
    code = main(["campaign", str(path), "--out", str(tmp_path / "out"), "--scheduler", "tcp://127.0.0.1:9",
                 "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "cannot connect to the Dask scheduler" in err, err
