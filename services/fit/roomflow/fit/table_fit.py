"""Table placement (METHOD.md step 10): PCA yaw and size of the top, procedural slab + 4 legs, yaw by ICP.

1. The top: the highest dense horizontal level of the points (5 mm z histogram), the table height
   is its median z above the floor; only points within ``top_band_m`` of it describe the top (a
   chair's backrest rising past the top edge is not part of it).
2. Yaw from PCA of the top points' xy (long axis = object x; or the minimum-area rectangle's axis
   when that encloses the top tighter: PCA tilts on unevenly seen tops), then refined by point-to-plane ICP of
   the procedural table about z (Open3D, projected to yaw); fitness < ``tau_fit`` flags low_confidence.
3. Length and width: robust extents (``edge_quantile`` on each side) of the top points in the
   refined frame; the centre is the middle of those extents.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roomflow.core.contracts.scene import ProceduralTable
from roomflow.fit.chair_fit import Placement
from roomflow.fit.fragments import Fragment, oriented_footprint
from roomflow.fit.registration import prepare_target, register_upright, sample_template
from roomflow.fit.templates import table_mesh


@dataclass(frozen=True)
class TableFitSettings:
    voxel_m: float = 0.01
    fit_distance_m: float = 0.03
    normal_radius_m: float = 0.05
    coarse_distance_m: float = 0.06
    max_iterations: int = 500
    tau_fit: float = 0.3
    edge_quantile: float = 0.002
    top_band_m: float = 0.015  # half-thickness of the band of top-surface points, m


def top_height(points: np.ndarray, floor_z: float) -> float:
    """z (room frame, m) of the highest horizontal level holding >= 30% of the densest 5 mm bin."""
    z = points[:, 2]
    counts, edges = np.histogram(z, bins=np.arange(z.min(), z.max() + 0.01, 0.005))
    level = np.flatnonzero(counts >= 0.3 * counts.max())[-1]
    centre = 0.5 * (edges[level] + edges[level + 1])
    near = np.abs(z - centre) < 0.01
    return float(np.median(z[near]))


def _extents(xy: np.ndarray, yaw_deg: float, quantile: float) -> tuple[np.ndarray, float, float]:
    """(centre xy, length along yaw, width across) of points by robust quantiles."""
    yaw = math.radians(yaw_deg)
    axis_x, axis_y = np.array([math.cos(yaw), math.sin(yaw)]), np.array([-math.sin(yaw), math.cos(yaw)])
    u, v = xy @ axis_x, xy @ axis_y
    (u0, u1), (v0, v1) = np.quantile(u, [quantile, 1 - quantile]), np.quantile(v, [quantile, 1 - quantile])
    centre = axis_x * (u0 + u1) / 2 + axis_y * (v0 + v1) / 2
    return centre, float(u1 - u0), float(v1 - v0)


def pca_yaw(xy: np.ndarray) -> float:
    """Direction of the largest principal axis of xy points, degrees in [0, 180)."""
    centred = xy - xy.mean(axis=0)
    _, vectors = np.linalg.eigh(np.cov(centred.T))
    major = vectors[:, -1]
    return math.degrees(math.atan2(major[1], major[0])) % 180.0


def fit_table(fragment: Fragment, floor_z: float, settings: TableFitSettings = TableFitSettings()) -> Placement:
    """Procedural table parameters and upright pose for one table's points."""
    points = fragment.points
    top_z = top_height(points, floor_z)
    top = points[np.abs(points[:, 2] - top_z) <= settings.top_band_m]  # the top surface only, not a backrest
    # PCA is biased by uneven sampling (part of a top hidden): keep it or the minimum-area rectangle's
    # axis, whichever encloses the top in the smaller robust rectangle
    footprint = oriented_footprint(top[:, :2])
    candidates = [pca_yaw(top[:, :2]), math.degrees(math.atan2(footprint.long_axis[1], footprint.long_axis[0])) % 180]
    boxes = [(_extents(top[:, :2], yaw, settings.edge_quantile), yaw) for yaw in candidates]
    (centre0, length0, width0), yaw0 = min(boxes, key=lambda box: box[0][1] * box[0][2])
    height = max(top_z - floor_z, 0.05)
    guess = ProceduralTable(top_length=max(length0, 0.2), top_width=max(width0, 0.2), height=height,
                            leg_inset=0.03 if min(length0, width0) > 0.25 else 0.0)
    template_points = sample_template(table_mesh(guess), settings.voxel_m)
    target = prepare_target(points, settings.voxel_m, settings.normal_radius_m)
    # template centroid is its footprint centre: start it on the top's centre
    refined = register_upright(template_points, target, yaw0, floor_z, settings.fit_distance_m,
                               settings.coarse_distance_m, settings.max_iterations,
                               start_xy=(float(centre0[0]), float(centre0[1])))
    yaw = refined.yaw_deg % 180.0
    if min(abs(yaw - yaw0), 180 - abs(yaw - yaw0)) > 15.0:  # ICP wandered off: keep PCA
        yaw = yaw0
    centre, length, width = _extents(top[:, :2], yaw, settings.edge_quantile)
    if width > length:
        length, width, yaw = width, length, (yaw + 90.0) % 180.0
    table = ProceduralTable(top_length=length, top_width=width, height=height,
                            leg_inset=0.03 if width > 0.25 else 0.0)
    flags = list(fragment.flags)
    if refined.fitness < settings.tau_fit:
        flags.append("low_confidence")
    return Placement("table", (float(centre[0]), float(centre[1]), float(floor_z)), yaw, (length, width, height),
                     refined.fitness, procedural=table, flags=sorted(set(flags)),
                     instance_ids=list(fragment.instance_ids))
