"""Yaw-about-z ICP of an object-frame template onto a target cloud (Open3D point-to-plane).

The template is posed at yaw candidates, registered with ``open3d.pipelines.registration`` (a
coarse pass at a wide correspondence distance, then up to ``max_iterations`` at the fitting
distance), and the result is projected to an upright pose: yaw about +z from the rotation, x/y from
the translation, z on the given floor. Fitness is then re-measured for that projected pose: the
fraction of template points with a target point within ``fit_distance_m`` (METHOD.md's inlier
fraction).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import open3d as o3d
import trimesh
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class Target:
    """A target cloud prepared once for many registrations."""

    cloud: o3d.geometry.PointCloud
    tree: cKDTree
    points: np.ndarray  # (N,3) room frame metres, downsampled
    voxel_m: float


@dataclass(frozen=True)
class UprightPose:
    """An upright pose with its fitness (template inlier fraction) and coverage (target inlier fraction)."""

    yaw_deg: float
    position: tuple[float, float, float]
    fitness: float
    coverage: float = 0.0

    @property
    def score(self) -> float:
        """Harmonic mean of fitness and coverage: used to choose among candidates and templates."""
        total = self.fitness + self.coverage
        return 0.0 if total == 0 else 2 * self.fitness * self.coverage / total


def prepare_target(points: np.ndarray, voxel_m: float, normal_radius_m: float) -> Target:
    """Voxel-downsample to ``voxel_m`` and estimate normals within ``normal_radius_m``."""
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points, dtype=np.float64)))
    cloud = cloud.voxel_down_sample(voxel_m)
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=normal_radius_m, max_nn=30))
    down = np.asarray(cloud.points)
    return Target(cloud, cKDTree(down), down, voxel_m)


def sample_template(mesh: trimesh.Trimesh, spacing_m: float, max_points: int = 2500, seed: int = 0,
                    drop_downward: bool = True) -> np.ndarray:
    """Surface points of an object-frame mesh, roughly ``spacing_m`` apart (at most ``max_points``).

    Faces turned downwards (normal z < -0.5: under seats and slabs) are left out when
    ``drop_downward``: a camera at standing height never sees them, and template points there would
    pull the fit towards the thin part's visible face by its thickness."""
    count = int(min(max_points, max(200, mesh.area / spacing_m ** 2)))
    points, faces = trimesh.sample.sample_surface(mesh, count, seed=seed)
    if drop_downward:
        points = points[mesh.face_normals[faces][:, 2] >= -0.5]
    return np.asarray(points, dtype=np.float64)


def upright_matrix(yaw_deg: float, position: tuple[float, float, float]) -> np.ndarray:
    yaw = math.radians(yaw_deg)
    matrix = np.eye(4)
    matrix[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
    matrix[:3, 3] = position
    return matrix


def fitness_of(template_points: np.ndarray, matrix: np.ndarray, target: Target, fit_distance_m: float) -> float:
    """Fraction of posed template points with a target point within ``fit_distance_m``."""
    posed = template_points @ matrix[:3, :3].T + matrix[:3, 3]
    distances, _ = target.tree.query(posed, distance_upper_bound=fit_distance_m)
    return float(np.mean(np.isfinite(distances)))


@functools.lru_cache(maxsize=1)
def _estimation():
    return o3d.pipelines.registration.TransformationEstimationPointToPlane()


def coverage_of(template_points: np.ndarray, matrix: np.ndarray, target: Target, fit_distance_m: float) -> float:
    """Fraction of target points with a posed template point within ``fit_distance_m`` (the reverse of fitness)."""
    posed = template_points @ matrix[:3, :3].T + matrix[:3, 3]
    distances, _ = cKDTree(posed).query(target.points, distance_upper_bound=fit_distance_m)
    return float(np.mean(np.isfinite(distances)))


def register_upright(template_points: np.ndarray, target: Target, yaw_deg: float, floor_z: float,
                     fit_distance_m: float, coarse_distance_m: float, max_iterations: int,
                     start_xy: tuple[float, float] | None = None, refine: bool = True,
                     coarse_target: Target | None = None, coarse_points: np.ndarray | None = None,
                     template_anchor_xy: tuple[float, float] | None = None) -> UprightPose:
    """ICP from ``yaw_deg`` with the template's ``template_anchor_xy`` (object frame; default: its point
    centroid) on ``start_xy`` (default: the target centroid).

    The coarse pass (at ``coarse_distance_m``, at most 30 iterations) may run on a sparser
    ``coarse_target`` / ``coarse_points``; ``refine=False`` stops after it."""
    if start_xy is None:
        start_xy = tuple(target.points[:, :2].mean(axis=0))
    template_centre = (template_points[:, :2].mean(axis=0) if template_anchor_xy is None
                       else np.asarray(template_anchor_xy, dtype=np.float64))
    rotation = upright_matrix(yaw_deg, (0.0, 0.0, 0.0))[:2, :2]
    offset = np.asarray(start_xy) - rotation @ template_centre
    init = upright_matrix(yaw_deg, (offset[0], offset[1], floor_z))
    source = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(template_points))
    coarse_source = source if coarse_points is None else o3d.geometry.PointCloud(
        o3d.utility.Vector3dVector(coarse_points))
    registration = o3d.pipelines.registration
    coarse = registration.registration_icp(
        coarse_source, (coarse_target or target).cloud, coarse_distance_m, init, _estimation(),
        registration.ICPConvergenceCriteria(max_iteration=min(30, max_iterations)))
    matrix = np.asarray(coarse.transformation)
    if refine:
        fine = registration.registration_icp(
            source, target.cloud, fit_distance_m, coarse.transformation, _estimation(),
            registration.ICPConvergenceCriteria(relative_fitness=1e-6, relative_rmse=1e-6,
                                                max_iteration=max_iterations))
        matrix = np.asarray(fine.transformation)
    yaw = math.degrees(math.atan2(matrix[1, 0], matrix[0, 0]))
    position = (float(matrix[0, 3]), float(matrix[1, 3]), float(floor_z))
    upright = upright_matrix(yaw, position)
    return UprightPose(yaw % 360.0, position, fitness_of(template_points, upright, target, fit_distance_m),
                       coverage_of(template_points, upright, target, fit_distance_m))


def angle_difference_deg(a: float, b: float, period: float = 360.0) -> float:
    """Smallest absolute difference of two angles (degrees) modulo ``period``."""
    difference = (a - b) % period
    return min(difference, period - difference)
