"""Levelling: the rotation and offset taking SfM coordinates to the room frame (before scaling).

Room frame (roomflow.core.contracts.scene): z up from the floor plane, x/y along the dominant walls
(Manhattan), floor at z = 0, origin at the room's minimum corner. Planes are fitted to the sparse
points with Open3D RANSAC (segment_plane), repeatedly; the up prior is the panoramas' mean "up"
(-y of the panorama frame), which holds for an upright 360 camera.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from roomflow.core.contracts.cameras import CameraSet

log = logging.getLogger("roomflow.sfm.levelling")


@dataclass
class Plane:
    normal: np.ndarray  # unit (3,)
    offset: float  # n . x = offset
    inliers: int
    spread: float = 0.0  # smaller in-plane 5-95 percentile extent of the inliers, sfm units


@dataclass
class Levelling:
    """room-like frame (unscaled) = rotation @ x_sfm - offset_rotated; see :meth:`apply`."""

    rotation: np.ndarray  # (3,3) rows = room x, y, z axes in sfm coordinates
    floor: float  # floor height along z, sfm units
    ceiling: float | None  # ceiling height along z, sfm units (None when not found)
    x_min: float
    y_min: float
    notes: dict = field(default_factory=dict)
    threshold: float = 0.0  # plane inlier distance, sfm units

    @property
    def height(self) -> float | None:
        return None if self.ceiling is None else self.ceiling - self.floor

    def room_from_sfm(self, scale: float) -> np.ndarray:
        """4x4 similarity taking sfm coordinates to room metres given the metric scale (m per sfm unit)."""
        transform = np.eye(4)
        transform[:3, :3] = scale * self.rotation
        transform[:3, 3] = -scale * np.array([self.x_min, self.y_min, self.floor])
        return transform


def up_prior(cameras: CameraSet) -> np.ndarray:
    """Mean 'up' (-y of the panorama frame) of the views, in the camera set's world frame."""
    ups = []
    for view in cameras.views:
        if view.rotation_from_panorama is None:
            continue
        world_from_pano = view.R.T @ np.asarray(view.rotation_from_panorama)
        ups.append(-world_from_pano[:, 1])
    if not ups:
        return np.array([0.0, 0.0, 1.0])
    up = np.mean(ups, axis=0)
    return up / np.linalg.norm(up)


def fit_planes(points: np.ndarray, threshold: float, max_planes: int = 12, min_points: int = 30,
               seed: int = 0) -> list[Plane]:
    """Repeated RANSAC plane extraction (Open3D segment_plane) on the remaining points."""
    import open3d as o3d

    o3d.utility.random.seed(seed)
    remaining = np.asarray(points, dtype=np.float64)
    planes = []
    for _ in range(max_planes):
        if len(remaining) < max(min_points, 3):
            break
        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(remaining))
        model, inliers = cloud.segment_plane(distance_threshold=threshold, ransac_n=3, num_iterations=2000)
        if len(inliers) < min_points:
            break
        normal = np.asarray(model[:3])
        norm = np.linalg.norm(normal)
        planes.append(Plane(normal / norm, -model[3] / norm, len(inliers), _in_plane_spread(remaining[inliers])))
        mask = np.ones(len(remaining), bool)
        mask[inliers] = False
        remaining = remaining[mask]
    return planes


def _in_plane_spread(points: np.ndarray) -> float:
    """The smaller of the two in-plane 5-95 percentile extents of a plane's inliers."""
    centred = points - points.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    extents = np.percentile(centred @ vt[:2].T, 95, axis=0) - np.percentile(centred @ vt[:2].T, 5, axis=0)
    return float(extents.min())


def level(points: np.ndarray, cameras: CameraSet, threshold_share: float = 0.004,
          angle_tolerance_deg: float = 15.0, seed: int = 0, floor_spread_share: float = 0.3) -> Levelling:
    """Find floor, ceiling and wall directions of the sparse points (sfm frame).

    The floor is the lowest horizontal plane below the cameras whose inliers spread over at least
    ``floor_spread_share`` of the points' horizontal extent, however few they are: a room full of chairs
    shows SfM more of its seats than of its floor, and a seat plane holding 5x the floor's points is
    still not the floor (classroom-chairs: the room frame sat 0.46 m up, on the seats); or the lowest
    plane holding 20 % of the best-supported one's inliers when that is lower (a lecture hall's front
    floor, narrower than the tiers behind it)."""
    points = np.asarray(points, dtype=np.float64)
    centres = np.array([view.centre for view in cameras.views])
    span = float(np.linalg.norm(np.percentile(points, 98, axis=0) - np.percentile(points, 2, axis=0)))
    threshold = threshold_share * span
    planes = fit_planes(points, threshold, seed=seed)
    up = up_prior(cameras)
    cos_tol, sin_tol = np.cos(np.deg2rad(angle_tolerance_deg)), np.sin(np.deg2rad(angle_tolerance_deg))
    camera_height = float(np.median(centres @ up))
    horizontal = [p if p.normal @ up > 0 else Plane(-p.normal, -p.offset, p.inliers)
                  for p in planes if abs(p.normal @ up) > cos_tol]
    below = [p for p in horizontal if p.offset < camera_height]
    above = [p for p in horizontal if p.offset > camera_height]
    notes: dict = {"planes": len(planes), "threshold_sfm": threshold}
    horizontal_extent = _horizontal_extent(points, up)
    candidates = [p for p in below if p.spread >= floor_spread_share * horizontal_extent]
    supported = _extreme(below, lowest=True)
    candidates += [supported] if supported is not None else []
    floor_plane = min(candidates, key=lambda p: p.offset) if candidates else None
    ceiling_plane = _extreme(above, lowest=False)
    if floor_plane is not None:
        up = floor_plane.normal
        if ceiling_plane is not None:
            up = floor_plane.normal * floor_plane.inliers + ceiling_plane.normal * ceiling_plane.inliers
            up /= np.linalg.norm(up)
    else:
        notes["floor"] = "no floor plane: 2nd percentile of the points"
    vertical = [p for p in planes if abs(p.normal @ up) < sin_tol]
    x_axis = _manhattan_x(vertical, up, cameras, points)
    y_axis = np.cross(up, x_axis)
    rotation = np.stack([x_axis, y_axis, up])
    rotated = points @ rotation.T
    floor = _level_of(floor_plane, up, rotated[:, 2], 2)
    ceiling = _level_of(ceiling_plane, up, rotated[:, 2], None)
    x_min = _wall_min(vertical, x_axis, rotated[:, 0])
    y_min = _wall_min(vertical, y_axis, rotated[:, 1])
    notes.update(vertical_planes=len(vertical), horizontal_planes=len(horizontal))
    return Levelling(rotation, floor, ceiling, x_min, y_min, notes, threshold)


def match_height(levelling: Levelling, points: np.ndarray, height: float, stray_share: float = 0.01,
                 min_end_points: int = 10) -> bool:
    """Move floor and ceiling onto the ``height``-long span (sfm units, e.g. a measured room height over
    the marker scale) that holds the most points, when the found floor and ceiling leave out more than
    ``stray_share`` of the points, that span takes in at least ``min_end_points`` more of them, and both
    its ends hold at least ``min_end_points`` points within the plane threshold. Returns whether it moved.
    (The caller asks only when the markers and the given height disagree: the found pair is in doubt, so
    the span need not halve the stray points; SfM's own outliers, about 1 %, stay stray either way.)

    A floor SfM barely saw (classroom-chairs through the demo chain: 30 floor points under 47 chairs)
    is not among the planes, and the lowest wide plane is the seats; the span of the given height then
    still ends on the ceiling and takes the legs and floor points in. A given height the points do not
    bear out (no span of it with points at both ends) moves nothing."""
    points = np.asarray(points, np.float64)
    heights = np.sort((points @ levelling.rotation.T)[:, 2])
    tolerance = 3 * levelling.threshold
    found_top = np.inf if levelling.ceiling is None else levelling.ceiling
    stray_found = int(np.sum(heights < levelling.floor - tolerance) + np.sum(heights > found_top + tolerance))
    floor, stray_span = _best_span(heights, height, tolerance, levelling.threshold, min_end_points)
    levelling.notes.update(height_match_stray_found=stray_found, height_match_stray_span=stray_span)
    if stray_found <= stray_share * len(heights) or stray_span > stray_found - min_end_points or floor is None:
        return False
    if levelling.ceiling is not None and _up_from_ceiling(levelling, points):
        heights = np.sort((points @ levelling.rotation.T)[:, 2])
        refound = _best_span(heights, height, tolerance, levelling.threshold, min_end_points)[0]
        floor = floor if refound is None else refound
    levelling.floor = _settle(heights, floor, levelling.threshold)
    levelling.ceiling = _settle(heights, floor + height, levelling.threshold)
    levelling.notes["floor"] = "moved to the span of the given room height"
    return True


def _best_span(heights: np.ndarray, height: float, tolerance: float, threshold: float, min_end_points: int
               ) -> tuple[float | None, int]:
    """(floor of the ``height``-long span holding the most of the sorted ``heights`` with at least
    ``min_end_points`` points at both ends, or None; how many points that span leaves out)."""
    floors = np.concatenate([heights, heights - height])  # spans starting or ending on a point
    inside = (np.searchsorted(heights, floors + height + tolerance, side="right")
              - np.searchsorted(heights, floors - tolerance, side="left"))
    best = inside.max()
    plateau = np.unique(floors[inside >= best - max(1, 0.002 * len(heights))])
    ends = np.column_stack([_near(heights, plateau, threshold), _near(heights, plateau + height, threshold)])
    both_ends = ends.min(axis=1) >= min_end_points
    stray_span = len(heights) - int(best)
    if not both_ends.any():
        return None, stray_span
    return float(plateau[both_ends][int(np.argmax(ends[both_ends].sum(axis=1)))]), stray_span


def _up_from_ceiling(levelling: Levelling, points: np.ndarray, min_points: int = 50) -> bool:
    """Re-level on the ceiling alone when the found 'floor' was not the floor: up was the inlier-weighted
    mean of that plane's normal and the ceiling's, and seats at slightly different heights tilt it
    (classroom-chairs: 0.75 deg). The ceiling's points (within the plane threshold of its level) give
    the new up by least squares; x stays as close to the old x as the new up allows, and the room corner
    at the old floor stays where it was. Returns whether the frame changed."""
    rotated = points @ levelling.rotation.T
    near = points[np.abs(rotated[:, 2] - levelling.ceiling) < levelling.threshold]
    if len(near) < min_points:
        return False
    centred = near - near.mean(axis=0)
    normal = np.linalg.svd(centred, full_matrices=False)[2][2]
    old_x, old_up = levelling.rotation[0], levelling.rotation[2]
    up = normal if normal @ old_up > 0 else -normal
    tilt_deg = float(np.degrees(np.arccos(min(1.0, float(up @ old_up)))))
    if tilt_deg > 5.0:  # not a tilt of the same frame: keep it
        return False
    x_axis = old_x - (old_x @ up) * up
    x_axis /= np.linalg.norm(x_axis)
    rotation = np.stack([x_axis, np.cross(up, x_axis), up])
    corner = levelling.rotation.T @ np.array([levelling.x_min, levelling.y_min, levelling.floor])
    levelling.x_min, levelling.y_min, _ = rotation @ corner
    levelling.notes["up"] = f"re-levelled on the ceiling: tilted {tilt_deg:.2f} deg from the found frame"
    levelling.rotation = rotation
    return True


def _near(heights: np.ndarray, levels: np.ndarray, threshold: float) -> np.ndarray:
    """How many of the sorted ``heights`` lie within ``threshold`` of each level."""
    return np.searchsorted(heights, levels + threshold) - np.searchsorted(heights, levels - threshold)


def _settle(heights: np.ndarray, level: float, threshold: float, min_points: int = 10) -> float:
    """The median of the points within ``threshold`` of ``level`` when there are enough, else ``level``."""
    near = heights[np.abs(heights - level) < threshold]
    return float(np.median(near)) if len(near) >= min_points else level


def _horizontal_basis(up: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors spanning the plane across ``up``."""
    basis_a = np.cross(up, [1.0, 0, 0] if abs(up[0]) < 0.9 else [0, 1.0, 0])
    basis_a /= np.linalg.norm(basis_a)
    return basis_a, np.cross(up, basis_a)


def _horizontal_extent(points: np.ndarray, up: np.ndarray) -> float:
    """The smaller 5-95 percentile extent of the points across ``up`` (sfm units)."""
    across = points @ np.stack(_horizontal_basis(up)).T
    return float((np.percentile(across, 95, axis=0) - np.percentile(across, 5, axis=0)).min())


def _extreme(planes: list[Plane], lowest: bool, share: float = 0.2) -> Plane | None:
    """The lowest (or highest) plane holding at least ``share`` of the best-supported one's inliers."""
    if not planes:
        return None
    best = max(p.inliers for p in planes)
    strong = [p for p in planes if p.inliers >= share * best]
    return min(strong, key=lambda p: p.offset) if lowest else max(strong, key=lambda p: p.offset)


def _level_of(plane: Plane | None, up: np.ndarray, heights: np.ndarray, fallback_percentile: float | None):
    if plane is not None:
        return float(plane.offset * (plane.normal @ up))
    return None if fallback_percentile is None else float(np.percentile(heights, fallback_percentile))


def _manhattan_x(vertical: list[Plane], up: np.ndarray, cameras: CameraSet, points: np.ndarray) -> np.ndarray:
    """Dominant wall direction (4-fold circular mean of the vertical normals), the one nearest the
    first panorama's forward direction."""
    basis_a, basis_b = _horizontal_basis(up)
    if vertical:
        normals = np.array([p.normal for p in vertical])
        weights = np.array([p.inliers for p in vertical], dtype=float)
    else:  # no wall plane: point normals
        import open3d as o3d

        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
        cloud.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(20))
        normals = np.asarray(cloud.normals)
        normals = normals[np.abs(normals @ up) < 0.3]
        weights = np.ones(len(normals))
    angles = np.arctan2(normals @ basis_b, normals @ basis_a)
    dominant = 0.25 * np.arctan2((weights * np.sin(4 * angles)).sum(), (weights * np.cos(4 * angles)).sum())
    view = cameras.views[0]
    if view.rotation_from_panorama is not None:
        forward = (view.R.T @ np.asarray(view.rotation_from_panorama))[:, 2]  # panorama z in the world
    else:
        forward = view.R[2]
    candidates = [np.cos(dominant + k * np.pi / 2) * basis_a + np.sin(dominant + k * np.pi / 2) * basis_b
                  for k in range(4)]
    return max(candidates, key=lambda axis: axis @ forward)


def _wall_min(vertical: list[Plane], axis: np.ndarray, coordinates: np.ndarray, share: float = 0.1) -> float:
    """Offset along ``axis`` of the lowest wall plane facing it, else the 1st percentile of the points."""
    facing = [(p.offset * np.sign(p.normal @ axis), p.inliers) for p in vertical if abs(p.normal @ axis) > 0.95]
    if facing:
        best = max(count for _, count in facing)
        return float(min(offset for offset, count in facing if count >= share * best))
    return float(np.percentile(coordinates, 1))
