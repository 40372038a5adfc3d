"""Room shell from the levelled dense cloud (room frame, metres): walls, floor, ceiling, tiers.

Each boundary is the outermost dense plane along its axis: a 1 cm histogram of the coordinate (for
walls only of points between floor and ceiling), the first / last bin holding at least
``plane_fraction`` of the densest bin, refined to the median of the points within 2 cm. Floaters and
furniture are sparse against a whole wall, so they neither move a boundary nor need removing.

Tiers: the cloud is cut in ``band_m`` bands across the candidate axis (y, then x); the floor of a
band is its lowest dense z level (5 mm bins, >= ``plane_fraction`` of the band's densest bin). Runs
of bands whose floors agree within ``step_tolerance_m`` become steps; steps above ``min_rise_m``
are Tier records (RoomShell kind 'tiered').
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import median_filter

from roomflow.core.contracts.scene import RoomShell, Tier
from roomflow.core.errors import InputError
from roomflow.core.geometry.levels import outer_levels

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ShellSettings:
    plane_fraction: float = 0.2
    band_m: float = 0.05
    step_tolerance_m: float = 0.04
    min_rise_m: float = 0.08
    min_step_m: float = 0.3
    max_points: int = 3_000_000
    min_platform_m: float = 1.0  # a lone raised step must be at least this deep to count, m
    upper_band_m: float = 1.9  # walls-only band starts this far above the floor, m
    min_wall_points: int = 30


@dataclass(frozen=True)
class ShellFit:
    shell: RoomShell
    bounds: tuple[tuple[float, float], tuple[float, float], tuple[float, float]]  # (min, max) per axis, m


def band_floors(points: np.ndarray, axis: int, low: float, high: float, floor_z: float, ceiling_z: float,
                settings: ShellSettings) -> tuple[np.ndarray, np.ndarray]:
    """(band start coordinates, floor z per band, NaN where a band has no clear floor)."""
    starts = np.arange(low, high, settings.band_m)
    below = points[points[:, 2] < floor_z + 0.75 * (ceiling_z - floor_z)]
    index = np.floor((below[:, axis] - low) / settings.band_m).astype(int)
    floors = np.full(len(starts), np.nan)
    z_edges = np.arange(floor_z - 0.05, ceiling_z, 0.005)
    order = np.argsort(index)
    index, below = index[order], below[order]
    bounds = np.searchsorted(index, np.arange(len(starts) + 1))
    for band in range(len(starts)):
        z = below[bounds[band]:bounds[band + 1], 2]
        if len(z) < 20:
            continue
        counts, _ = np.histogram(z, bins=z_edges)
        level = int(np.flatnonzero(counts >= settings.plane_fraction * counts.max())[0])
        centre = 0.5 * (z_edges[level] + z_edges[level + 1])
        floors[band] = float(np.median(z[np.abs(z - centre) < 0.01]))
    return starts, floors


def find_tiers(points: np.ndarray, bounds, floor_z: float, ceiling_z: float,
               settings: ShellSettings) -> list[Tier]:
    """Raised floor steps along y (or x when y shows none), relative to ``floor_z``."""
    for axis, name in ((1, "y"), (0, "x")):
        low, high = bounds[axis]
        starts, floors = band_floors(points, axis, low, high, floor_z, ceiling_z, settings)
        valid = np.isfinite(floors)
        if valid.sum() < 3:
            continue
        filled = np.interp(np.arange(len(floors)), np.flatnonzero(valid), floors[valid])
        smooth = median_filter(filled, size=5, mode="nearest") - floor_z
        tiers: list[Tier] = []
        run_start = 0
        for band in range(1, len(smooth) + 1):
            if band == len(smooth) or abs(smooth[band] - np.median(smooth[run_start:band])) > settings.step_tolerance_m:
                height = float(np.median(smooth[run_start:band]))
                start = starts[run_start] - low
                end = (starts[band] - low) if band < len(smooth) else high - low
                if height >= settings.min_rise_m and end - start >= settings.min_step_m:
                    tiers.append(Tier(axis=name, start=max(0.0, float(start)), end=float(min(end, high - low)),
                                      floor_z=round(height, 4)))
                run_start = band
        tiers = stair_run(tiers, high - low, settings)
        if tiers:
            return _refine_edges(points, axis, low, floor_z, tiers)
    return []


def stair_run(tiers: list[Tier], extent: float, settings: ShellSettings) -> list[Tier]:
    """The steps that form a real stepped floor: contiguous, rising towards one wall and reaching it.

    A row of chair seats or tables whose floor is hidden looks like an isolated raised band with
    floor on both sides; real tiers climb step by step to a wall. Keep the run of contiguous,
    monotonic steps that touches a wall if it has >= 2 steps or one step (a platform) at least
    ``min_platform_m`` deep; otherwise there are no tiers."""
    gap = 2 * settings.band_m + 1e-6

    def run_towards(ordered: list[Tier], rising: bool, touches) -> list[Tier]:
        if not ordered or not touches(ordered[-1]):
            return []
        run = [ordered[-1]]
        for tier in reversed(ordered[:-1]):
            previous = run[-1]
            contiguous = abs(previous.start - tier.end) <= gap if rising else abs(tier.start - previous.end) <= gap
            if not contiguous or tier.floor_z > previous.floor_z + settings.step_tolerance_m:
                break
            run.append(tier)
        return run[::-1] if rising else run

    towards_high = run_towards(tiers, True, lambda t: extent - t.end <= gap)
    towards_low = run_towards(tiers[::-1], False, lambda t: t.start <= gap)
    best = max((towards_high, towards_low), key=len)
    if len(best) >= 2 or (len(best) == 1 and best[0].end - best[0].start >= settings.min_platform_m):
        return sorted(best, key=lambda t: t.start)
    return []


def _refine_edges(points: np.ndarray, axis: int, low: float, floor_z: float, tiers: list[Tier]) -> list[Tier]:
    """Move each step's start to where its floor points begin (1% quantile within 15 cm of the band edge)."""
    refined = []
    for index, tier in enumerate(tiers):
        coordinate = points[:, axis] - low
        on_step = (np.abs(points[:, 2] - floor_z - tier.floor_z) < 0.015) & (np.abs(coordinate - tier.start) < 0.15)
        start = float(np.quantile(coordinate[on_step], 0.01)) if on_step.sum() >= 20 else tier.start
        refined.append(tier.model_copy(update={"start": max(0.0, round(start, 4))}))
    for index in range(len(refined) - 1):
        if abs(refined[index].end - tiers[index + 1].start) < 1e-9:
            refined[index] = refined[index].model_copy(update={"end": refined[index + 1].start})
    return [Tier(axis=t.axis, start=t.start, end=t.end, floor_z=t.floor_z) for t in refined]


def floor_heights(shell: RoomShell, xy: np.ndarray) -> np.ndarray:
    """Floor z (m) under each (x, y) row of ``xy``: vectorised RoomShell.floor_height_at."""
    heights = np.zeros(len(xy))
    for tier in shell.tiers:
        coordinate = xy[:, 0] if tier.axis == "x" else xy[:, 1]
        inside = (coordinate >= tier.start) & (coordinate < tier.end)
        heights[inside] = np.maximum(heights[inside], tier.floor_z)
    return heights


def widen_to_upper_walls(inner: np.ndarray, x_bounds: tuple[float, float], y_bounds: tuple[float, float],
                         floor_z: float, ceiling_z: float, settings: ShellSettings) -> tuple[tuple[float, float], ...]:
    """Walls seen by few points (a stereo cloud barely sees walls it moved towards) are lost beside the
    dense furniture in a histogram of all heights. Above the furniture (floor + upper_band_m .. ceiling),
    away from the other axis' walls, only these walls remain: where their outer levels lie further out,
    with at least ``min_wall_points`` points, they win. Walls only ever move outwards here."""
    upper = inner[inner[:, 2] > floor_z + settings.upper_band_m]
    bounds = [x_bounds, y_bounds]
    for axis in (0, 1):
        other_low, other_high = bounds[1 - axis]
        away = upper[(upper[:, 1 - axis] > other_low + 0.15) & (upper[:, 1 - axis] < other_high - 0.15)]
        if len(away) < settings.min_wall_points:
            continue
        low, high = outer_levels(away[:, axis], settings.plane_fraction)
        bounds[axis] = (min(bounds[axis][0], low), max(bounds[axis][1], high))
    return bounds[0], bounds[1]


def fit_shell(xyz: np.ndarray, settings: ShellSettings = ShellSettings(), seed: int = 0) -> ShellFit:
    """Room shell of a levelled cloud in the room frame (metres)."""
    xyz = np.asarray(xyz, dtype=np.float64)
    finite = np.all(np.isfinite(xyz), axis=1)
    if finite.sum() < 1000:
        raise InputError(f"fit: the room cloud has {int(finite.sum())} finite points, too few for walls and floor",
                         hint="pass the whole levelled dense cloud of the room as input 'cloud'")
    xyz = xyz[finite]
    if len(xyz) > settings.max_points:
        xyz = xyz[np.random.default_rng(seed).choice(len(xyz), settings.max_points, replace=False)]
    floor_z, ceiling_z = outer_levels(xyz[:, 2], settings.plane_fraction)
    inner = xyz[(xyz[:, 2] > floor_z + 0.1) & (xyz[:, 2] < ceiling_z - 0.1)]
    x_bounds = outer_levels(inner[:, 0], settings.plane_fraction)
    y_bounds = outer_levels(inner[:, 1], settings.plane_fraction)
    x_bounds, y_bounds = widen_to_upper_walls(inner, x_bounds, y_bounds, floor_z, ceiling_z, settings)
    bounds = (x_bounds, y_bounds, (floor_z, ceiling_z))
    inside = xyz[(xyz[:, 0] > x_bounds[0] + 0.03) & (xyz[:, 0] < x_bounds[1] - 0.03)
                 & (xyz[:, 1] > y_bounds[0] + 0.03) & (xyz[:, 1] < y_bounds[1] - 0.03)]
    tiers = find_tiers(inside, bounds, floor_z, ceiling_z, settings)
    size = tuple(round(v, 4) for v in (x_bounds[1] - x_bounds[0], y_bounds[1] - y_bounds[0], ceiling_z - floor_z))
    tiers = [Tier(axis=t.axis, start=round(t.start, 4), floor_z=t.floor_z,
                  end=min(round(t.end, 4), size[0] if t.axis == "x" else size[1])) for t in tiers]
    if any(abs(v) > 0.05 for v in (x_bounds[0], y_bounds[0], floor_z)):
        log.warning("fit: the cloud's minimum corner is at (%.3f, %.3f, %.3f) m, not the room-frame origin",
                    x_bounds[0], y_bounds[0], floor_z)
    shell = RoomShell(kind="tiered" if tiers else "box", size=size, tiers=tiers)
    return ShellFit(shell, bounds)
