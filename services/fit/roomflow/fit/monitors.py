"""Default monitor points in the occupied zone (1.1 m seated breathing height above the local floor).

A box room (classroom) gets one at the room centre; a tiered room (hall) three, front / middle /
back along the tier axis (1/6, 1/2, 5/6 of the room length, on the centre line). A point inside a
piece of furniture (its footprint grown by ``clearance_m``) moves to the nearest free spot on a
``step_m`` grid. They are ordinary MonitorPoints in scene.json, so the user can move them.
"""

from __future__ import annotations

import numpy as np

from roomflow.core.contracts.scene import MonitorPoint, RoomShell
from roomflow.fit.chair_fit import Placement
from roomflow.fit.overlap import rectangle


def _inside_any(xy: np.ndarray, rectangles: list[np.ndarray]) -> bool:
    for corners in rectangles:
        edges = np.roll(corners, -1, axis=0) - corners
        relative = xy - corners
        if np.all(edges[:, 0] * relative[:, 1] - edges[:, 1] * relative[:, 0] >= 0):
            return True
    return False


def free_spot(xy: tuple[float, float], placements: list[Placement], shell: RoomShell,
              clearance_m: float = 0.1, step_m: float = 0.1, margin_m: float = 0.3) -> tuple[float, float]:
    """The nearest point to ``xy`` (metres) outside every footprint and ``margin_m`` from the walls."""
    rectangles = [rectangle(p.position[:2], (p.size[0] + 2 * clearance_m, p.size[1] + 2 * clearance_m), p.yaw_deg)
                  for p in placements]
    lx, ly, _ = shell.size
    xs = np.arange(margin_m, lx - margin_m + 1e-9, step_m)
    ys = np.arange(margin_m, ly - margin_m + 1e-9, step_m)
    grid = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
    candidates = np.vstack([np.asarray(xy)[None], grid])
    order = np.argsort(np.linalg.norm(candidates - np.asarray(xy), axis=1), kind="stable")
    for index in order:
        if not _inside_any(candidates[index], rectangles):
            return float(candidates[index][0]), float(candidates[index][1])
    return float(xy[0]), float(xy[1])


def default_monitors(shell: RoomShell, placements: list[Placement], height_m: float = 1.1) -> list[MonitorPoint]:
    """Monitor points for a classroom (1) or a tiered hall (front / middle / back)."""
    lx, ly, _ = shell.size
    if shell.kind == "tiered" and shell.tiers:
        axis = shell.tiers[0].axis
        spots = []
        for label, fraction in (("front", 1 / 6), ("middle", 0.5), ("back", 5 / 6)):
            spots.append((label, (lx / 2, fraction * ly) if axis == "y" else (fraction * lx, ly / 2)))
    else:
        spots = [("centre", (lx / 2, ly / 2))]
    monitors = []
    for label, xy in spots:
        x, y = free_spot(xy, placements, shell)
        z = shell.floor_height_at(x, y) + height_m
        monitors.append(MonitorPoint(id=f"monitor-{label}", position=(x, y, z), label=label))
    return monitors
