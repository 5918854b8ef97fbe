"""A campaign's figures: stability maps over two parameters, margin histograms, tracking error.

Drawn from the campaign table (plain columns, :func:`verification.campaign.summary.column`)
with matplotlib's Agg backend; each function writes one PNG and returns a
:class:`verification.plotting.Figure` (the path and the data of the lines drawn; for the
maps, each panel's cell values).

Binning: a grid parameter's cells are its grid values; a drawn one is cut into ``BINS``
equal-width bins over the values drawn.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from verification.plotting import Figure, pyplot
from verification.schema import LOOP_NAMES, LOOP_TITLES

from .summary import column

BINS = 8
MARGIN_RANGE = (0.0, 2.0)       # the margin's colour scale: 1 is the Corollary 1 limit


def bins(values: np.ndarray, grid: list[float] | None) -> tuple[np.ndarray, list[str], list[float]]:
    """(cell index of each value, cell labels, cell centres)."""
    if grid:
        order = sorted(grid)
        index = np.array([int(np.argmin([abs(v - g) for g in order])) for v in values])
        return index, [f"{g:.3g}" for g in order], order
    lo, hi = float(np.nanmin(values)), float(np.nanmax(values))
    if hi <= lo:
        hi = lo + 1.0
    edges = np.linspace(lo, hi, BINS + 1)
    index = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, BINS - 1)
    centres = [(a + b) / 2 for a, b in zip(edges[:-1], edges[1:])]
    return index, [f"{c:.3g}" for c in centres], centres


def cells(ix: np.ndarray, iy: np.ndarray, nx: int, ny: int, values: np.ndarray, reduce) -> np.ndarray:
    """reduce(values in each cell), NaN where a cell is empty; shape (ny, nx)."""
    out = np.full((ny, nx), np.nan)
    for j in range(ny):
        for i in range(nx):
            mine = values[(ix == i) & (iy == j)]
            if mine.size:
                out[j, i] = reduce(mine)
    return out


def _label(name: str, units: dict[str, str]) -> str:
    unit = units.get(name, "")
    return f"{name} ({unit})" if unit else name


def stability_maps(path: Path, title: str, table, x: str, y: str, grids: dict[str, list[float]],
                   units: dict[str, str], margin: bool = False) -> Figure:
    """Per loop, over the cells of (x, y): the fraction of flights satisfying Corollary 1
    (``margin`` False), or the median margin -k a (True); two more panels: the fraction of
    flights that stayed stable, and that violated the position loop yet stayed stable."""
    plt = pyplot()
    ix, xlabels, _ = bins(column(table, x), grids.get(x))
    iy, ylabels, _ = bins(column(table, y), grids.get(y))
    nx, ny = len(xlabels), len(ylabels)
    stable = column(table, "stable").astype(bool)
    panels = []
    for loop in LOOP_NAMES:
        if margin:
            values = column(table, f"{loop}_margin")
            panels.append((LOOP_TITLES[loop], cells(ix, iy, nx, ny, values, _nanmedian)))
        else:
            ok = (column(table, f"{loop}_status") == "satisfied").astype(float)
            panels.append((LOOP_TITLES[loop], cells(ix, iy, nx, ny, ok, np.mean)))
    panels.append(("flights stable (not diverged)", cells(ix, iy, nx, ny, stable.astype(float), np.mean)))
    yet = ((column(table, "position_status") == "violated") & stable).astype(float)
    panels.append(("position violated, yet stable", cells(ix, iy, nx, ny, yet, np.mean)))
    fig, axes = plt.subplots(2, 3, figsize=(14, 8.5))
    result = Figure(Path(path))
    for k, (ax, (name, grid)) in enumerate(zip(axes.ravel(), panels)):
        if margin and k < 4:
            image = ax.imshow(grid, origin="lower", cmap="RdYlGn_r", vmin=MARGIN_RANGE[0],
                              vmax=MARGIN_RANGE[1], aspect="auto")
            what = "median margin -k a"
        else:
            cmap = "RdYlGn" if k < 5 else "Purples"
            image = ax.imshow(grid, origin="lower", cmap=cmap, vmin=0.0, vmax=1.0, aspect="auto")
            what = "fraction satisfied" if k < 4 else "fraction"
        fig.colorbar(image, ax=ax, label=what)
        if nx * ny <= 64:
            for j in range(ny):
                for i in range(nx):
                    if np.isfinite(grid[j, i]):
                        ax.text(i, j, f"{grid[j, i]:.2g}", ha="center", va="center", fontsize=7)
        ax.set_xticks(range(nx), xlabels, rotation=45, fontsize=7)
        ax.set_yticks(range(ny), ylabels, fontsize=7)
        ax.set_xlabel(_label(x, units))
        ax.set_ylabel(_label(y, units))
        ax.set_title(name, fontsize=10)
        result.lines[f"{name}/cells"] = (np.arange(grid.size, dtype=float), grid.ravel())
    kind = "median margin -k a (Corollary 1 holds below 1)" if margin else \
        "fraction of flights satisfying Corollary 1"
    fig.suptitle(f"{title}: {kind}")
    _save(fig, result, plt)
    return result


def _nanmedian(values: np.ndarray) -> float:
    finite = values[np.isfinite(values)]
    return float(np.median(finite)) if finite.size else np.nan


def margin_histograms(path: Path, title: str, table) -> Figure:
    """Each loop's margin -k a over the flights, against the Corollary 1 limit 1."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    result = Figure(Path(path))
    for ax, loop in zip(axes.ravel(), LOOP_NAMES):
        m = column(table, f"{loop}_margin")
        m = m[np.isfinite(m)]
        violated = int(np.sum(m >= 1.0))
        if m.size:
            counts, edges, _ = ax.hist(m, bins=40, color="tab:blue", alpha=0.8,
                                       label=f"{m.size} flights, {violated} at or above 1")
            result.lines[f"{LOOP_TITLES[loop]}/histogram"] = ((edges[:-1] + edges[1:]) / 2, counts)
        ax.axvline(1.0, color="red", linestyle="--", label="Corollary 1 limit")
        ax.set_title(LOOP_TITLES[loop], fontsize=10)
        ax.set_xlabel("margin -k a")
        ax.set_ylabel("flights")
        ax.grid(alpha=0.3)
        ax.legend(fontsize="x-small")
    fig.suptitle(f"{title}: margins (-k a < 1: Corollary 1 satisfied)")
    _save(fig, result, plt)
    return result


def tracking_figure(path: Path, title: str, table, parameter: str, units: dict[str, str]) -> Figure:
    """Tracking error RMS and max against a parameter, by the position loop's verdict."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    result = Figure(Path(path))
    x = column(table, parameter)
    status = column(table, "position_status")
    stable = column(table, "stable").astype(bool)
    groups = (("position satisfied", (status == "satisfied") & stable, "tab:green"),
              ("position violated, stable", (status == "violated") & stable, "tab:orange"),
              ("diverged", ~stable, "tab:red"))
    for ax, key in zip(axes, ("rms_m", "max_m")):
        e = column(table, f"tracking_{key}")
        for label, mask, colour in groups:
            if mask.any():
                ax.scatter(x[mask], e[mask], s=6, alpha=0.5, color=colour, label=f"{label} ({int(mask.sum())})")
                result.lines[f"{key}/{label}"] = (x[mask], e[mask])
        ax.set_xlabel(_label(parameter, units))
        ax.set_ylabel(f"tracking error {key[:-2]} |zeta_d - zeta| (m)")
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
        ax.legend(fontsize="x-small")
    fig.suptitle(f"{title}: tracking error against {parameter}")
    _save(fig, result, plt)
    return result


def _save(fig, result: Figure, plt) -> None:
    result.path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(result.path, dpi=100)
    plt.close(fig)
