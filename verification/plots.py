"""A verification flight's figures: like the paper's Figs. 7-9, and the sector coefficients over time.

The drawing is in :mod:`verification.plotting` (plain arrays), shared with
``sectorpilot plot`` and ``sectorpilot report`` for flight logs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .plotting import (SectorSeries, estimation_figure, sector_figure, tracking_error_figure,
                       trajectory_figure)
from .run import VerificationResult
from .schema import LOOP_NAMES


def write_plots(result: VerificationResult, out_dir: Path) -> list[Path]:
    """Write setpoints.png, tracking_error.png and sector.png (and, on the estimator,
    estimation.png: estimate vs truth); return their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    tr = result.trace
    t = np.array(tr.t_s)
    title = f"{result.airframe.name}, flight '{result.flight.name}'"
    zd, z = np.array(tr.zeta_d_ned_m), np.array(tr.zeta_ned_m)
    paths = [
        trajectory_figure(out_dir / "setpoints.png", title, t, z, zd, tr.psi_rad, tr.psi_d_rad,
                          zeta_s_ned_m=np.array(tr.zeta_s_ned_m)).path,
        tracking_error_figure(out_dir / "tracking_error.png", title, t, zd - z).path,
        write_sector_plot(np.array(tr.report_t_s), tr.reports, title, out_dir / "sector.png"),
    ]
    e = result.estimation
    if e is not None:
        dp, dv, de = e.errors(z)
        paths.append(estimation_figure(out_dir / "estimation.png", f"{title}, on the estimator", t, z,
                                       np.array(e.zeta_hat_ned_m), dp, dv, de).path)
    return paths


def sector_series(t_s: np.ndarray, reports) -> dict[str, SectorSeries]:
    """Monitor reports (one tuple of SectorReport per sample, in Loop order) as per-loop arrays."""
    def nan(v):
        return np.nan if v is None else v
    series = {}
    for loop, name in enumerate(LOOP_NAMES):
        a = np.array([nan(r[loop].a) for r in reports], dtype=float)
        aw = np.array([nan(r[loop].a_windowed) for r in reports], dtype=float)
        k = reports[-1][loop].k if reports else np.nan
        series[name] = SectorSeries(np.asarray(t_s, float), a, aw, k)
    return series


def write_sector_plot(t_s: np.ndarray, reports, title: str, path: Path) -> Path:
    """Each loop's a(T) against the Corollary 1 limit a = -1/k (satisfied above it)."""
    return sector_figure(path, title, sector_series(t_s, reports)).path
