"""Lifting a category that lies on the ceiling (vents) by casting its masks onto the ceiling plane.

Beyond the paper. A dense cloud sees a flat, white ceiling poorly (stereo especially), so mask
votes on cloud points leave vents empty. Vents lie in a known plane: the ceiling z = H of the
levelled cloud. A regular grid of ceiling cells (``cell_m``) is projected into every view; a cell
is kept when at least ``tau_mv`` views' masks cover it and those are at least ``min_vote_ratio``
of the views whose image holds it. The kept cells are the category's lifted points (z just under
the ceiling), with index -1 (they are not points of the input cloud).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roomflow.core.contracts.cameras import CameraSet
from roomflow.core.formats.masks import MaskIndex
from roomflow.core.geometry.levels import outer_levels
from roomflow.lift.lifting import view_bits
from roomflow.lift.projection import ViewProjector
from roomflow.core.progress import Progress


@dataclass(frozen=True)
class CeilingLift:
    points: np.ndarray  # (N, 3) float32 cell centres just under the ceiling, room frame, m
    votes: np.ndarray  # (N,) uint16 votes of the kept cells
    ceiling_z: float  # m
    cells: int  # cells tested


def ceiling_grid(xyz: np.ndarray, cell_m: float) -> tuple[np.ndarray, float]:
    """(M, 3) cell centres over the cloud's x/y extent at the ceiling height, and that height (m)."""
    _, ceiling_z = outer_levels(xyz[:, 2])
    # generous: a sparse cloud may not reach the corners where exhausts sit; cells outside get no votes
    low = np.quantile(xyz[:, :2], 0.001, axis=0) - 0.3
    high = np.quantile(xyz[:, :2], 0.999, axis=0) + 0.3
    xs = np.arange(low[0] + cell_m / 2, high[0], cell_m)
    ys = np.arange(low[1] + cell_m / 2, high[1], cell_m)
    grid_x, grid_y = np.meshgrid(xs, ys, indexing="ij")
    cells = np.stack([grid_x.ravel(), grid_y.ravel(), np.full(grid_x.size, ceiling_z)], axis=1)
    return cells.astype(np.float32), ceiling_z


def lift_on_ceiling(xyz_sample: np.ndarray, cameras: CameraSet, masks_dir: Path, index: MaskIndex, category: str,
                    tau_mv: int, min_vote_ratio: float, cell_m: float = 0.02, under_m: float = 0.005,
                    progress: Progress | None = None) -> CeilingLift:
    """Vote ceiling cells through every view's ``category`` masks (see the module docstring)."""
    cells, ceiling_z = ceiling_grid(xyz_sample, cell_m)
    coordinates = np.ascontiguousarray(cells.T)
    votes = np.zeros(len(cells), dtype=np.uint16)
    visible = np.zeros(len(cells), dtype=np.uint16)
    views = [view for view in cameras.views if view.name in index.views]
    iterator = progress.track(views, desc=f"{category} on the ceiling") if progress else views
    for view in iterator:
        flat, _, _ = ViewProjector.of(view).pixels(coordinates)
        seen = flat >= 0
        visible += seen
        if not index.views[view.name].scores.get(category):
            continue
        bits = view_bits(masks_dir, index, view.name, [category])
        votes += (bits[flat] & 1).astype(np.uint16)  # flat = -1 outside: bits[-1] is 0
    keep = (votes >= tau_mv) & (votes >= min_vote_ratio * np.maximum(visible, 1))
    points = cells[keep].copy()
    points[:, 2] -= under_m
    return CeilingLift(points=points, votes=votes[keep], ceiling_z=ceiling_z, cells=len(cells))
