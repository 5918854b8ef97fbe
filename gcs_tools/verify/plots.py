"""Figures like the paper's Figs. 7-9, and the sector coefficients over time."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from autopilot.core import Loop

from .output import LOOP_LABELS
from .run import VerificationResult

AXES = ("north", "east", "down")


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def write_plots(result: VerificationResult, out_dir: Path) -> list[Path]:
    """Write setpoints.png, tracking_error.png and sector.png; return their paths."""
    plt = _pyplot()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    tr = result.trace
    t = np.array(tr.t_s)
    title = f"{result.airframe.name}, flight '{result.flight.name}'"
    paths = []

    fig, axes = plt.subplots(4, 1, sharex=True, figsize=(8, 8))
    zs, zd, z = np.array(tr.zeta_s_ned_m), np.array(tr.zeta_d_ned_m), np.array(tr.zeta_ned_m)
    for i, name in enumerate(AXES):
        axes[i].plot(t, zs[:, i], ":", label="setpoint zeta_s")
        axes[i].plot(t, zd[:, i], "--", label="conditioned zeta_d")
        axes[i].plot(t, z[:, i], label="position zeta")
        axes[i].set_ylabel(f"{name} (m)")
    axes[3].plot(t, np.degrees(tr.psi_d_rad), "--", label="psi_d")
    axes[3].plot(t, np.degrees(tr.psi_rad), label="psi")
    axes[3].set_ylabel("yaw (deg)")
    axes[3].set_xlabel("time (s)")
    axes[0].legend(loc="upper right", fontsize="small")
    axes[3].legend(loc="upper right", fontsize="small")
    fig.suptitle(f"{title}: setpoint trajectory (cf. Fig. 7)")
    paths.append(_save(fig, out_dir / "setpoints.png", plt))

    fig, ax = plt.subplots(figsize=(8, 4))
    err = zd - z
    for i, name in enumerate(AXES):
        ax.plot(t, err[:, i], label=f"e_{name}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("zeta_d - zeta (m)")
    ax.legend(loc="upper right")
    ax.set_title(f"{title}: tracking error (cf. Figs. 8-9)")
    paths.append(_save(fig, out_dir / "tracking_error.png", plt))

    paths.append(write_sector_plot(np.array(tr.report_t_s), tr.reports, f"{title}: sector coefficients",
                                   out_dir / "sector.png"))
    return paths


def write_sector_plot(t_s: np.ndarray, reports, title: str, path: Path) -> Path:
    """Each loop's a(T) against the Corollary 1 limit a = -1/k (satisfied above it)."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    for loop, ax in zip(Loop, axes.ravel()):
        a = np.array([np.nan if r[loop].a is None else r[loop].a for r in reports])
        aw = np.array([np.nan if r[loop].a_windowed is None else r[loop].a_windowed for r in reports])
        k = reports[-1][loop].k if reports else np.nan
        ax.plot(t_s, a, label="a (eq. 18, cumulative)")
        ax.plot(t_s, aw, alpha=0.6, label="a windowed")
        ax.axhline(-1.0 / k, color="red", linestyle="--", label=f"limit -1/k = {-1.0 / k:.3g}")
        ax.set_title(LOOP_LABELS[loop])
        ax.set_ylabel("a")
        ax.set_xlabel("time (s)")
        finite = np.concatenate([a[np.isfinite(a)], [-1.0 / k]])
        lo, hi = finite.min(), finite.max()
        pad = 0.2 * (hi - lo) + 1e-3
        ax.set_ylim(lo - pad, hi + pad)
        ax.legend(fontsize="x-small", loc="lower right")
    fig.suptitle(title)
    return _save(fig, path, plt)


def _save(fig, path: Path, plt) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
