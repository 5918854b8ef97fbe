"""Paper-style figures from plain arrays (Figs. 7-9 and the sector coefficients over time).

Used by ``sectorpilot verify --plots`` (an in-process run, :mod:`verification.plots`) and
by ``sectorpilot plot`` / ``report`` (a flight log, :mod:`gcs_tools.flightlog`). Imports
neither the controller nor the simulator. Every function draws with matplotlib's Agg
backend, writes one PNG and returns a :class:`Figure`: its path and, read
back from the axes after drawing, the data of every line that was plotted, so a
caller (or a test) can check that the figure is not empty.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from .schema import LOOP_NAMES, LOOP_TITLES

AXES = ("north", "east", "down")

# units of the sector coefficient a = [y]/[x] per loop (docs/mavlink-dialect.md)
A_UNITS = {"angular_momentum": "s", "attitude": "rad s/(kg m^2)", "velocity": "m/(N s)",
           "position": "s"}


@dataclass
class Figure:
    path: Path
    lines: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    """``"panel/label"`` -> (x, y) as drawn."""

    def points(self) -> int:
        """Finite data points over all lines."""
        return int(sum(np.count_nonzero(np.isfinite(y)) for _, y in self.lines.values()))


@dataclass
class SectorSeries:
    """One loop's SECTOR_STABILITY_STATUS (or monitor reports) over time."""

    t_s: np.ndarray
    a: np.ndarray
    a_windowed: np.ndarray
    k: float


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def trajectory_figure(path: Path, title: str, t_s, zeta_ned_m, zeta_d_ned_m, psi_rad=None, psi_d_rad=None,
                      zeta_s_ned_m=None, t_d_s=None) -> Figure:
    """Position against the setpoint per axis, and the yaw (cf. Fig. 7).

    ``t_d_s`` is the time base of ``zeta_d`` / ``psi_d`` if it differs from ``t_s``.
    """
    plt = pyplot()
    t = np.asarray(t_s, float)
    td = t if t_d_s is None else np.asarray(t_d_s, float)
    z, zd = np.asarray(zeta_ned_m, float).reshape(-1, 3), np.asarray(zeta_d_ned_m, float).reshape(-1, 3)
    yaw = psi_rad is not None and psi_d_rad is not None
    fig, axes = plt.subplots(4 if yaw else 3, 1, sharex=True, figsize=(8, 8 if yaw else 6.5))
    for i, name in enumerate(AXES):
        if zeta_s_ned_m is not None:
            axes[i].plot(t, np.asarray(zeta_s_ned_m, float).reshape(-1, 3)[:, i], ":", label="setpoint zeta_s")
        axes[i].plot(td, zd[:, i], "--", label="conditioned setpoint zeta_d")
        axes[i].plot(t, z[:, i], label="position zeta")
        axes[i].set_ylabel(f"{name} (m)")
        axes[i].grid(alpha=0.3)
    if yaw:
        axes[3].plot(td, np.degrees(np.asarray(psi_d_rad, float)), "--", label="yaw setpoint psi_d")
        axes[3].plot(t, np.degrees(np.asarray(psi_rad, float)), label="yaw psi")
        axes[3].set_ylabel("yaw (deg)")
        axes[3].grid(alpha=0.3)
        axes[3].legend(loc="upper right", fontsize="small")
    axes[-1].set_xlabel("time (s)")
    axes[0].legend(loc="upper right", fontsize="small")
    fig.suptitle(f"{title}: trajectory and setpoint (cf. Fig. 7)")
    return _save(fig, path, plt, [*AXES, "yaw"])


def tracking_error_figure(path: Path, title: str, t_s, error_ned_m) -> Figure:
    """zeta_d - zeta per axis (cf. Figs. 8-9)."""
    plt = pyplot()
    t = np.asarray(t_s, float)
    err = np.asarray(error_ned_m, float).reshape(-1, 3)
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 6.5))
    for i, name in enumerate(AXES):
        axes[i].plot(t, err[:, i], label=f"e_{name}")
        axes[i].axhline(0.0, color="black", linewidth=0.5)
        axes[i].set_ylabel(f"e {name} (m)")
        axes[i].grid(alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"{title}: tracking error zeta_d - zeta (cf. Figs. 8-9)")
    return _save(fig, path, plt, list(AXES))


def sector_figure(path: Path, title: str, series: Mapping[str, SectorSeries]) -> Figure:
    """Each loop's a(T), cumulative and windowed, against the Corollary 1 limit a = -1/k.

    Corollary 1 holds above the limit (a > -1/k, i.e. margin -k a < 1).
    """
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    names = [n for n in LOOP_NAMES if n in series] + [n for n in series if n not in LOOP_NAMES]
    for name, ax in zip(names, axes.ravel()):
        s = series[name]
        t = np.asarray(s.t_s, float)
        a, aw = np.asarray(s.a, float), np.asarray(s.a_windowed, float)
        ax.plot(t, a, label="a (eq. 18, cumulative)")
        ax.plot(t, aw, alpha=0.6, label="a windowed")
        limit = -1.0 / s.k if s.k and np.isfinite(s.k) else np.nan
        if np.isfinite(limit):
            ax.plot(t[[0, -1]] if len(t) else [0, 1], [limit, limit], color="red", linestyle="--",
                    label=f"limit -1/k = {limit:.3g}")
        ax.set_title(LOOP_TITLES.get(name, name))
        ax.set_ylabel(f"a ({A_UNITS.get(name, '-')})")
        ax.set_xlabel("time (s)")
        ax.grid(alpha=0.3)
        finite = np.concatenate([a[np.isfinite(a)], [limit] if np.isfinite(limit) else []])
        if finite.size:
            lo, hi = finite.min(), finite.max()
            pad = 0.2 * (hi - lo) + 1e-3
            ax.set_ylim(lo - pad, hi + pad)
        ax.legend(fontsize="x-small", loc="best")
    for ax in axes.ravel()[len(names):]:
        ax.set_visible(False)
    fig.suptitle(f"{title}: sector coefficients vs the Corollary 1 limit")
    return _save(fig, path, plt, [LOOP_TITLES.get(n, n) for n in names])


def _save(fig, path: Path, plt, panels: Sequence[str]) -> Figure:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    result = Figure(path)
    for ax, panel in zip([a for a in fig.axes if a.get_visible()], panels):
        for line in ax.get_lines():
            label = line.get_label()
            if label.startswith("_"):       # reference lines (zero) carry no data
                continue
            result.lines[f"{panel}/{label}"] = (np.asarray(line.get_xdata(), float),
                                                np.asarray(line.get_ydata(), float))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return result


def estimation_figure(path: Path, title: str, t_s, true_ned_m, estimate_ned_m, position_error_ned_m,
                      velocity_error_ned_m_s, euler_error_rad) -> Figure:
    """Estimate against truth: the position per axis (both), then the error per state (estimate
    minus truth): position, velocity (m, m/s per NED axis) and attitude (deg, roll/pitch/yaw)."""
    from .schema import wrap_rad
    plt = pyplot()
    t = np.asarray(t_s, float)
    truth, est = np.asarray(true_ned_m, float).reshape(-1, 3), np.asarray(estimate_ned_m, float).reshape(-1, 3)
    fig, axes = plt.subplots(6, 1, sharex=True, figsize=(8, 11))
    for i, name in enumerate(AXES):
        axes[i].plot(t, truth[:, i], label="truth")
        axes[i].plot(t, est[:, i], "--", label="estimate")
        axes[i].set_ylabel(f"{name} (m)")
    errors = ((np.asarray(position_error_ned_m, float), AXES, "position error (m)", 1.0),
              (np.asarray(velocity_error_ned_m_s, float), AXES, "velocity error (m/s)", 1.0),
              (wrap_rad(euler_error_rad), ("roll", "pitch", "yaw"), "attitude error (deg)", 180.0 / np.pi))
    for ax, (e, names, label, scale) in zip(axes[3:], errors):
        for j, name in enumerate(names):
            ax.plot(t, e.reshape(-1, 3)[:, j] * scale, label=name)
        ax.set_ylabel(label)
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize="small")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"{title}: estimate vs truth")
    return _save(fig, path, plt, [*AXES, "position error", "velocity error", "attitude error"])
