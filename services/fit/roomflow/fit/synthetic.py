"""Synthetic instance clouds with known truth, for tests and benchmarks of the fit stage.

Points are sampled on posed object meshes (``trimesh.sample``) and corrupted like a dense
reconstruction seen from a 360 camera: Gaussian noise, faces turned away from the camera or facing
down (under seats) removed, cut-off legs (fragments a few mm away from the body), floaters, and
optionally a chair split into seat and back parts (the tier duplicate).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh

from roomflow.core.contracts.scene import RoomShell, Scene, SceneObject


@dataclass
class Corruption:
    """How to damage the clean samples (metres)."""

    spacing_m: float = 0.008
    noise_m: float = 0.003
    cameras: tuple[tuple[float, float], ...] = ((0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75))
    camera_height_m: float = 1.5  # cameras at these fractions of (Lx, Ly), this height above the floor
    drop_downward: bool = True
    leg_cut_fraction: float = 0.0  # chairs whose lowest leg part is detached as a fragment
    leg_cut_gap_m: float = 0.005
    floaters_per_object: int = 0  # tiny separate instances (5 points) scattered ~0.4 m around each object
    split_seat_back_fraction: float = 0.0


def object_mesh(obj: SceneObject) -> trimesh.Trimesh:
    """Room-frame mesh of a scene object (asset library)."""
    from roomflow.core import assets

    return assets.object_mesh(obj)


def sample_visible(mesh: trimesh.Trimesh, corruption: Corruption, cameras: np.ndarray,
                   rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(points, normals) sampled on faces turned towards at least one of ``cameras`` (K,3), with noise."""
    count = max(50, int(mesh.area / corruption.spacing_m ** 2))
    points, faces = trimesh.sample.sample_surface(mesh, count, seed=int(rng.integers(1 << 31)))
    normals = mesh.face_normals[faces]
    keep = np.zeros(len(points), bool)
    for camera in cameras:
        keep |= np.einsum("ij,ij->i", normals, camera - points) > 0
    if corruption.drop_downward:
        keep &= normals[:, 2] > -0.5
    points, normals = points[keep], normals[keep]
    return points + rng.normal(scale=corruption.noise_m, size=points.shape), normals


@dataclass
class SyntheticInstances:
    """Per-category point sets with instance labels, plus the truth scene."""

    truth: Scene
    points: dict[str, list[np.ndarray]] = field(default_factory=dict)

    def write(self, folder: Path, spacing_m: float) -> Path:
        """Write the instance stage's format: ``<category>.npz`` + ``instances.json``."""
        folder.mkdir(parents=True, exist_ok=True)
        summary = {}
        for category, groups in self.points.items():
            points = np.concatenate(groups).astype(np.float32) if groups else np.empty((0, 3), np.float32)
            labels = np.concatenate([np.full(len(g), i, np.int32) for i, g in enumerate(groups)]) if groups \
                else np.empty(0, np.int32)
            colors = np.full((len(points), 3), 128, np.uint8)
            np.savez(folder / f"{category}.npz", points=points, colors=colors, labels=labels)
            summary[category] = {"voxel_size_m": spacing_m, "spacing_m": spacing_m, "instances": [
                {"id": i, "points": int(len(g)), "bbox_min": g.min(axis=0).tolist(), "bbox_max": g.max(axis=0).tolist()}
                for i, g in enumerate(groups)]}
        (folder / "instances.json").write_text(json.dumps(summary, indent=1))
        return folder


def _split_chair(points: np.ndarray, floor_z: float, gap_m: float) -> list[np.ndarray]:
    """Seat (+legs) and backrest as two parts, with a gap cut out between them."""
    heights = points[:, 2] - floor_z
    seat_top = 0.5
    return [points[heights < seat_top - gap_m / 2], points[heights >= seat_top + gap_m / 2]]


def instances_from_scene(truth: Scene, corruption: Corruption = Corruption(), seed: int = 0) -> SyntheticInstances:
    """Sample every object and vent of ``truth`` into per-category instance clouds."""
    rng = np.random.default_rng(seed)
    lx, ly, h = truth.shell.size
    cameras = np.array([(fx * lx, fy * ly, corruption.camera_height_m) for fx, fy in corruption.cameras])
    result = SyntheticInstances(truth, {"chair": [], "table": [], "vent": []})
    for obj in truth.objects:
        points, _ = sample_visible(object_mesh(obj), corruption, cameras, rng)
        floor_z = truth.shell.floor_height_at(*obj.pose.position[:2])
        parts = [points]
        if obj.category == "chair" and rng.random() < corruption.split_seat_back_fraction:
            parts = _split_chair(points, floor_z, 0.06)
        elif obj.category == "chair" and rng.random() < corruption.leg_cut_fraction:
            low = points[:, 2] - floor_z < 0.12  # leg ends, detached by removing a thin slab above them
            cut = points[low]
            slab = (points[:, 2] - floor_z >= 0.12) & (points[:, 2] - floor_z < 0.12 + corruption.leg_cut_gap_m)
            body = points[~low & ~slab]
            parts = [body] + _legs(cut)
        for part in parts:
            result.points.setdefault(obj.category, []).append(part)
        centre = points.mean(axis=0)
        for _ in range(corruption.floaters_per_object):  # each floater: its own tiny component (5 points, ~1 cm)
            blob = centre + rng.normal(scale=0.4, size=3) + rng.normal(scale=0.005, size=(5, 3))
            result.points.setdefault(obj.category, []).append(blob)
    for patch in truth.patches:
        n = max(30, int(patch.area / corruption.spacing_m ** 2))
        xy = rng.uniform(-0.5, 0.5, size=(n, 2)) * patch.size + patch.centre
        z = np.full((n, 1), h) + rng.normal(scale=corruption.noise_m, size=(n, 1))
        result.points["vent"].append(np.hstack([xy + rng.normal(scale=corruption.noise_m, size=xy.shape), z]))
    return result


def _legs(points: np.ndarray) -> list[np.ndarray]:
    """Split the cut-off bottom of a chair into one fragment per leg (xy clusters)."""
    if len(points) < 4:
        return [points] if len(points) else []
    from scipy.cluster.vq import kmeans2

    _, labels = kmeans2(points[:, :2], 4, minit="++", seed=1)
    return [points[labels == k] for k in range(4) if (labels == k).any()]


def room_cloud(shell: RoomShell, spacing_m: float = 0.05, noise_m: float = 0.003, floaters: int = 0,
               seed: int = 0) -> np.ndarray:
    """(N,3) points on walls, ceiling and (stepped) floor of a shell, plus uniform floaters inside."""
    rng = np.random.default_rng(seed)
    lx, ly, h = shell.size
    parts = []
    gx, gy = np.meshgrid(np.arange(0, lx, spacing_m), np.arange(0, ly, spacing_m), indexing="ij")
    floor = np.array([shell.floor_height_at(x, y) for x, y in zip(gx.ravel(), gy.ravel())])
    parts.append(np.stack([gx.ravel(), gy.ravel(), floor], axis=1))
    parts.append(np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, h)], axis=1))
    for fixed, extent, axis in ((0.0, ly, 0), (lx, ly, 0), (0.0, lx, 1), (ly, lx, 1)):
        a, z = np.meshgrid(np.arange(0, extent, spacing_m), np.arange(0, h, spacing_m), indexing="ij")
        wall = np.zeros((a.size, 3))
        wall[:, axis] = fixed
        wall[:, 1 - axis] = a.ravel()
        wall[:, 2] = z.ravel()
        parts.append(wall)
    for tier in shell.tiers:  # risers, from the floor in front of the step up to the step
        below = shell.floor_height_at(lx / 2, tier.start - 1e-6) if tier.axis == "y" else 0.0
        x, z = np.meshgrid(np.arange(0, lx, spacing_m), np.arange(below, tier.floor_z, spacing_m), indexing="ij")
        parts.append(np.stack([x.ravel(), np.full(x.size, tier.start), z.ravel()], axis=1))
    cloud = np.concatenate(parts)
    cloud += rng.normal(scale=noise_m, size=cloud.shape)
    if floaters:
        cloud = np.concatenate([cloud, rng.uniform((0, 0, 0), (lx, ly, h), size=(floaters, 3))])
    return cloud
