"""PNG figures of a run: decay curves C*(t) with t50 marked, and mid-plane velocity magnitude slices."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from roomflow.metrics.compute import with_initial_sample
from roomflow.core.contracts.metrics import ConfigurationMetrics
from roomflow.metrics.results_folder import SolveResults, Table


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_decay_curves(results: SolveResults, figures: ConfigurationMetrics, path: Path) -> Path:
    """C*(t) at every monitor and for the volume average, t50 marked, the well-mixed decay for scale."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=110)
    times = results.probes.column("time_s")
    for monitor in figures.monitors:
        t, c = with_initial_sample(times, results.probes.column(monitor.monitor_id))
        t50 = "t50 -" if monitor.t50_s is None else f"t50 {monitor.t50_s:.1f} s"
        name = monitor.monitor_id + (f" ({monitor.label})" if monitor.label else "")
        line, = ax.plot(t, c / c[0], label=f"{name}: {t50}")
        if monitor.t50_s is not None:
            ax.plot([monitor.t50_s], [0.5], "o", color=line.get_color())
            ax.axvline(monitor.t50_s, color=line.get_color(), lw=0.6, ls="--")
    t, c = with_initial_sample(results.volume_average.column("time_s"), results.volume_average.column("C_mean"))
    mean_t50 = figures.volume_average.t50_s
    ax.plot(t, c / c[0], "k--", lw=1.2,
            label="volume average: " + ("t50 -" if mean_t50 is None else f"t50 {mean_t50:.1f} s"))
    ax.plot(t, np.exp(-t / figures.nominal_time_constant_s), ":", color="grey", lw=1,
            label=f"well mixed, tau_n = {figures.nominal_time_constant_s:.0f} s")
    ax.axhline(0.5, color="grey", lw=0.5)
    ax.set(xlabel="time since release t (s)", ylabel="C* = C / C0", ylim=(0, 1.05),
           title=f"{figures.configuration}: decay, {figures.air_changes_per_hour:.2f} ACH")
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _masked_triangulation(a: np.ndarray, b: np.ndarray, stretch: float = 3.0):
    """Delaunay triangles of the slice's cell centres, without those bridging solids (any edge
    longer than ``stretch`` x the median edge: furniture and people leave holes in the slice)."""
    from matplotlib.tri import Triangulation

    triangulation = Triangulation(a, b)
    corners = np.stack([a[triangulation.triangles], b[triangulation.triangles]], axis=-1)
    edges = np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=-1).max(axis=1)
    triangulation.set_mask(edges > stretch * np.median(edges))
    return triangulation


def slice_values(table: Table, field: str = "speed") -> np.ndarray:
    """|U| (m/s) at the slice's points, or the named column (``age_s``: local mean age of air, s)."""
    if field == "speed":
        return np.linalg.norm(np.stack([table.column(a) for a in ("Ux", "Uy", "Uz")], axis=1), axis=1)
    return table.column(field)


def shared_slice_ranges(loaded: dict[str, SolveResults]) -> dict[tuple[str, str], tuple[float, float]]:
    """(plane, field) -> (low, high) over every configuration's slice, so the configurations' pictures of
    one field share one colour scale and can be compared side by side (fields: speed, age_s)."""
    ranges: dict[tuple[str, str], tuple[float, float]] = {}
    for results in loaded.values():
        for plane, table in results.slices.items():
            for field in ("speed", "age_s"):
                if field != "speed" and field not in table.columns:
                    continue
                values = slice_values(table, field)
                values = values[np.isfinite(values)]
                if not len(values):
                    continue
                low, high = ranges.get((plane, field), (np.inf, -np.inf))
                ranges[(plane, field)] = (min(low, float(values.min())), max(high, float(values.max())))
    return ranges


def plot_velocity_slice(table: Table, title: str, path: Path, field: str = "speed",
                        value_range: tuple[float, float] | None = None) -> Path:
    """|U| (m/s), or with ``field="age_s"`` the local mean age of air (s), on a planar slice; the
    plane's normal is the coordinate with the least spread. ``value_range``: the colour scale's ends
    (shared by the configurations of a report), else this slice's own."""
    plt = _pyplot()
    xyz = np.stack([table.column(a) for a in ("x", "y", "z")], axis=1)
    speed = slice_values(table, field)
    label, cmap = ("|U| (m/s)", "viridis") if field == "speed" else ("local mean age of air (s)", "magma_r")
    levels = 20
    if value_range is not None and value_range[1] > value_range[0]:
        from matplotlib.ticker import MaxNLocator

        levels = MaxNLocator(nbins=20).tick_values(*value_range)  # round steps covering the shared range
    normal = int(np.argmin(np.ptp(xyz, axis=0)))
    first, second = [axis for axis in range(3) if axis != normal]
    names = "xyz"
    fig, ax = plt.subplots(figsize=(6.5, 4.8), dpi=110)
    try:
        artist = ax.tricontourf(_masked_triangulation(xyz[:, first], xyz[:, second]), speed, levels=levels,
                                cmap=cmap)
    except (ValueError, RuntimeError):  # too few or collinear points for a triangulation
        ends = {} if np.isscalar(levels) else {"vmin": levels[0], "vmax": levels[-1]}
        artist = ax.scatter(xyz[:, first], xyz[:, second], c=speed, s=6, cmap=cmap, **ends)
    fig.colorbar(artist, ax=ax, label=label)
    ax.set(xlabel=f"{names[first]} (m)", ylabel=f"{names[second]} (m)", aspect="equal",
           title=f"{title} ({names[normal]} = {np.median(xyz[:, normal]):.2f} m)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_run(results: SolveResults, figures: ConfigurationMetrics, folder: Path,
             ranges: dict[tuple[str, str], tuple[float, float]] | None = None) -> list[Path]:
    """All figures of one configuration into ``folder``: decay_<name>.png, slice_<plane>_<name>.png,
    age_<plane>_<name>.png; ``ranges`` (shared_slice_ranges) gives the slices' colour scales."""
    folder.mkdir(parents=True, exist_ok=True)
    name = figures.configuration
    ranges = ranges or {}
    made = [plot_decay_curves(results, figures, folder / f"decay_{name}.png")]
    for plane, table in results.slices.items():
        made.append(plot_velocity_slice(table, f"{name}: {plane} mid-plane |U|", folder / f"slice_{plane}_{name}.png",
                                        value_range=ranges.get((plane, "speed"))))
        if "age_s" in table.columns:
            made.append(plot_velocity_slice(table, f"{name}: {plane} mean age of air", folder / f"age_{plane}_{name}.png",
                                            field="age_s", value_range=ranges.get((plane, "age_s"))))
    return made
