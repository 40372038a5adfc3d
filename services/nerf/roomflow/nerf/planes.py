"""Local plane projection of a dense cloud: each point moves onto the plane fitted to its cell.

Stereo depth errors are correlated over a view (a pair's disparity bias, its pose), so the fused
surfaces of a wall or a table top are layers a centimetre or two apart that a 1 cm voxel vote keeps
as they are. Rooms are mostly planar at a decimetre: here the cloud is cut into cubes of
``cell_m`` (two grids, the second shifted by half a cell, so no seam is left unsmoothed), a plane
is fitted to each cube's points by their covariance, and a point moves along that plane's normal
onto it, the two grids' results averaged. A cube counts as planar only when its points are thin
(normal standard deviation <= ``max_thickness_m`` / 2), flat rather than blob-shaped (second
eigenvalue >= ``min_flatness`` x the smallest) and spread in two directions (not a chair leg or a
rod). A point farther from its cube's plane than ``max_shift_m`` or ``max_sigmas`` times the cube's
spread along the normal (a floor point in a wall cube, a leg under a seat) stays where it is.
Frame and units: those of the input (room frame, metres).
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from roomflow.core.params import StageParams


class PlaneProjectionParams(StageParams):
    """Cube size and the tests a cube's points pass before they move onto its plane."""

    enabled: bool = Field(default=True, description="project stereo/multiview clouds onto local planes")
    cell_m: float = Field(default=0.15, gt=0, description="edge of the cubes a plane is fitted in, m")
    max_thickness_m: float = Field(default=0.06, gt=0, description=(
        "a cube is planar when its points' spread along the normal (2 sigma) is at most this, m"))
    max_shift_m: float = Field(default=0.05, gt=0, description="points farther than this from the plane stay, m")
    max_sigmas: float = Field(default=3.0, gt=0, description=(
        "... or farther than this many standard deviations of the cube's points along its normal"))
    min_points: int = Field(default=20, ge=4, description="points a cube needs for a plane")
    min_flatness: float = Field(default=4.0, ge=1, description=(
        "second covariance eigenvalue / smallest at least this (flat, not a blob)"))
    min_spread: float = Field(default=0.2, gt=0, le=1, description=(
        "in-plane spread (sigma of the second axis) at least this share of cell_m (not a rod)"))


def _cell_planes(xyz: np.ndarray, inverse: np.ndarray, cubes: int, weight: np.ndarray, params: PlaneProjectionParams
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per cube, from the points of weight 1: mean, unit normal, spread along it (sigma, m), planar flag."""
    counts = np.bincount(inverse, weight, cubes)
    safe = np.maximum(counts, 1.0)
    mean = np.stack([np.bincount(inverse, weight * xyz[:, a], cubes) for a in range(3)], axis=1) / safe[:, None]
    offset = xyz - mean[inverse]
    covariance = np.empty((cubes, 3, 3))
    for a in range(3):
        for b in range(a, 3):
            covariance[:, a, b] = covariance[:, b, a] = np.bincount(
                inverse, weight * offset[:, a] * offset[:, b], cubes) / safe
    eigenvalues, eigenvectors = np.linalg.eigh(covariance)  # ascending
    smallest, second = np.maximum(eigenvalues[:, 0], 0.0), eigenvalues[:, 1]
    planar = ((counts >= params.min_points) & (2 * np.sqrt(smallest) <= params.max_thickness_m)
              & (second >= params.min_flatness * smallest)
              & (np.sqrt(np.maximum(second, 0.0)) >= params.min_spread * params.cell_m))
    return mean, eigenvectors[:, :, 0], np.sqrt(smallest), planar


def _distance_and_limit(xyz, inverse, mean, normal, sigma, params) -> tuple[np.ndarray, np.ndarray]:
    """Each point's signed distance to its cube's plane and how far it may move, m."""
    along = np.einsum("ij,ij->i", xyz - mean[inverse], normal[inverse])
    return along, np.minimum(params.max_shift_m, params.max_sigmas * sigma)[inverse]


def project_onto_local_planes(xyz: np.ndarray, params: PlaneProjectionParams) -> tuple[np.ndarray, float]:
    """The points (N, 3) moved onto their cubes' planes (float32) and the share of points moved."""
    points = np.asarray(xyz, np.float64)
    if not params.enabled or len(points) < params.min_points:
        return np.asarray(xyz, np.float32), 0.0
    moved_sum, moved_count = np.zeros_like(points), np.zeros(len(points))
    origin = points.min(axis=0)
    for shift in (0.0, params.cell_m / 2):
        index = np.floor((points - origin + shift) / params.cell_m).astype(np.int64)
        keys = (index[:, 0] << 42) | (index[:, 1] << 21) | index[:, 2]
        _, inverse = np.unique(keys, return_inverse=True)
        cubes = int(inverse.max()) + 1
        # fit, then refit on the first fit's inliers: another surface's few points in a cube do not tilt its plane
        weight = np.ones(len(points))
        for _ in range(2):
            mean, normal, sigma, planar = _cell_planes(points, inverse, cubes, weight, params)
            along, limit = _distance_and_limit(points, inverse, mean, normal, sigma, params)
            weight = (np.abs(along) <= limit).astype(np.float64)
        moves = planar[inverse] & (weight > 0)
        moved_sum[moves] += points[moves] - along[moves, None] * normal[inverse][moves]
        moved_count[moves] += 1
    result = points.copy()
    moved = moved_count > 0
    result[moved] = moved_sum[moved] / moved_count[moved, None]
    return result.astype(np.float32), float(moved.mean())
