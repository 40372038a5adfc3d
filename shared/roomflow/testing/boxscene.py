"""A small synthetic room of axis-aligned boxes with exact truth, for tests and benchmarks.

Objects are unions of axis-aligned boxes ("parts": a chair = seat + back + 4 legs) inside a box
room (room frame: metres, z up, floor at z = 0). The module ray-casts equirect truth maps
(instance ids, categories, distances) laid out like a synthetic capture
(roomflow.core.contracts.capture), samples surface points with their true instance, and renders
pinhole colour views (each category a flat colour) so every segment backend has input.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from roomflow.core.contracts.capture import CaptureManifest, FrameRecord
from roomflow.core.contracts.cameras import CameraSet
from roomflow.core.geometry.equirect import equirect_rays
from roomflow.core.geometry.rig import RigParams, truth_camera_set

#: BGR colour of each category in rendered views (structure is grey)
CATEGORY_COLOURS = {"chair": (40, 40, 220), "table": (40, 200, 40), "vent": (220, 40, 40), "person": (40, 200, 220)}
STRUCTURE_COLOUR = (150, 150, 150)
#: panorama (x right, y down, z forward) -> room: forward = +x, right = -y, down = -z
WORLD_FROM_PANO = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


@dataclass
class BoxObject:
    category: str
    parts: list[tuple[np.ndarray, np.ndarray]]  # (min corner, max corner), metres


@dataclass
class BoxScene:
    room: tuple[float, float, float]
    objects: list[BoxObject] = field(default_factory=list)

    def all_parts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(P,3) mins, (P,3) maxs, (P,) instance id (1-based) of every part."""
        mins, maxs, ids = [], [], []
        for index, obj in enumerate(self.objects):
            for low, high in obj.parts:
                mins.append(low), maxs.append(high), ids.append(index + 1)
        return np.array(mins, float).reshape(-1, 3), np.array(maxs, float).reshape(-1, 3), np.array(ids, int)

    def trace(self, origin: np.ndarray, rays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distance along each unit ray (M,3) from ``origin`` to the first hit, and its instance (0 = room)."""
        room_max = np.asarray(self.room, float)
        with np.errstate(divide="ignore", invalid="ignore"):
            inverse = 1.0 / rays
            exits = np.maximum((0.0 - origin) * inverse, (room_max - origin) * inverse)
        distance = np.nanmin(exits, axis=1)
        instance = np.zeros(len(rays), dtype=np.int32)
        mins, maxs, ids = self.all_parts()
        for low, high, object_id in zip(mins, maxs, ids):
            with np.errstate(divide="ignore", invalid="ignore"):
                t1, t2 = (low - origin) * inverse, (high - origin) * inverse
            near = np.nanmax(np.minimum(t1, t2), axis=1)
            far = np.nanmin(np.maximum(t1, t2), axis=1)
            hit = (far >= near) & (near > 1e-6) & (near < distance)
            distance[hit], instance[hit] = near[hit], object_id
        return distance, instance

    def sample_surfaces(self, spacing_m: float, rng: np.random.Generator,
                        room_spacing_m: float | None = None, room: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Points on every part face (area / spacing^2 each) and the room faces; (N,3), instance (N,)."""
        boxes = [(np.zeros(3), np.asarray(self.room, float), 0, room_spacing_m or 2 * spacing_m)] if room else []
        mins, maxs, ids = self.all_parts()
        boxes += [(low, high, object_id, spacing_m) for low, high, object_id in zip(mins, maxs, ids)]
        points, labels = [], []
        for low, high, object_id, step in boxes:
            extent = high - low
            for axis in range(3):
                a, b = [k for k in range(3) if k != axis]
                count = max(1, int(extent[a] * extent[b] / step ** 2))
                for side in (low[axis], high[axis]):
                    face = np.empty((count, 3))
                    face[:, a] = low[a] + rng.random(count) * extent[a]
                    face[:, b] = low[b] + rng.random(count) * extent[b]
                    face[:, axis] = side
                    points.append(face), labels.append(np.full(count, object_id))
        return np.concatenate(points), np.concatenate(labels)


def chair(x: float, y: float, seat: float = 0.42, width: float = 0.44) -> BoxObject:
    """Seat slab, back panel and four legs, footprint ``width`` square at (x, y)."""
    low, leg = np.array([x - width / 2, y - width / 2]), 0.04
    parts = [(np.r_[low, seat - 0.03], np.r_[low + width, seat]),
             (np.r_[low[0], low[1] + width - 0.03, seat], np.r_[low[0] + width, low[1] + width, seat + 0.4])]
    for dx in (0.0, width - leg):
        for dy in (0.0, width - leg):
            parts.append((np.r_[low[0] + dx, low[1] + dy, 0.0], np.r_[low[0] + dx + leg, low[1] + dy + leg, seat - 0.03]))
    return BoxObject("chair", parts)


def table(x: float, y: float, length: float = 1.2, depth: float = 0.6, height: float = 0.74) -> BoxObject:
    """Top slab and four legs, centred at (x, y)."""
    low, leg = np.array([x - length / 2, y - depth / 2]), 0.05
    parts = [(np.r_[low, height - 0.03], np.r_[low + [length, depth], height])]
    for dx in (0.0, length - leg):
        for dy in (0.0, depth - leg):
            parts.append((np.r_[low[0] + dx, low[1] + dy, 0.0], np.r_[low[0] + dx + leg, low[1] + dy + leg, height - 0.03]))
    return BoxObject("table", parts)


def classroom_scene() -> BoxScene:
    """4 x 5 x 2.8 m room: 2 tables, 4 chairs, a ceiling vent."""
    scene = BoxScene(room=(4.0, 5.0, 2.8))
    scene.objects += [table(1.4, 1.6), table(2.6, 3.4)]
    scene.objects += [chair(1.0, 0.9), chair(1.8, 0.9), chair(2.2, 4.1), chair(3.0, 4.1)]
    scene.objects.append(BoxObject("vent", [(np.array([1.7, 2.2, 2.78]), np.array([2.3, 2.8, 2.8]))]))
    return scene


def frame_centres(scene: BoxScene, count: int, height: float = 1.5) -> list[np.ndarray]:
    """Camera centres on a loop 0.8 m inside the walls."""
    lx, ly, _ = scene.room
    angles = np.linspace(0, 2 * np.pi, count, endpoint=False)
    return [np.array([lx / 2 + (lx / 2 - 0.8) * np.cos(a), ly / 2 + (ly / 2 - 0.8) * np.sin(a), height]) for a in angles]


def depth_points(scene: BoxScene, centres: list[np.ndarray], rng: np.random.Generator,
                 per_frame: int) -> tuple[np.ndarray, np.ndarray]:
    """Surface points seen from the frame centres: uniform random directions, first hit of each."""
    points, labels = [], []
    for centre in centres:
        rays = rng.normal(size=(per_frame, 3))
        rays /= np.linalg.norm(rays, axis=1, keepdims=True)
        distance, instance = scene.trace(centre, rays)
        points.append(centre + rays * distance[:, None]), labels.append(instance)
    return np.concatenate(points), np.concatenate(labels)


def write_capture(scene: BoxScene, root: Path, centres: list[np.ndarray], pano_width: int = 512) -> CaptureManifest:
    """A capture folder with equirect truth labels/depth and flat-colour frames."""
    categories = CaptureManifest.model_fields["categories"].default_factory()
    height = pano_width // 2
    rays_pano = equirect_rays(pano_width, height).reshape(-1, 3)
    rays_world = rays_pano @ WORLD_FROM_PANO.T
    for sub in ("frames", "truth/labels", "truth/depth"):
        (root / sub).mkdir(parents=True, exist_ok=True)
    palette = np.array([STRUCTURE_COLOUR] + [CATEGORY_COLOURS[o.category] for o in scene.objects], np.uint8)
    object_category = np.array([0] + [categories.index(o.category) for o in scene.objects], np.uint8)
    frames = []
    for index, centre in enumerate(centres):
        distance, instance = scene.trace(centre, rays_world)
        instance_map = instance.reshape(height, pano_width)
        category_map = object_category[instance_map]
        category_map[instance_map == 0] = categories.index("wall")
        name = f"frame_{index:04d}"
        np.savez_compressed(root / "truth/labels" / f"{name}.npz", instance=instance_map.astype(np.int32),
                            category=category_map)
        np.save(root / "truth/depth" / f"{name}.npy", distance.reshape(height, pano_width).astype(np.float32))
        cv2.imwrite(str(root / "frames" / f"{name}.png"), palette[instance_map])
        frames.append(FrameRecord(index=index, image=f"frames/{name}.png", centre=tuple(centre),
                                  world_from_pano=WORLD_FROM_PANO.tolist(), depth=f"truth/depth/{name}.npy",
                                  labels=f"truth/labels/{name}.npz"))
    manifest = CaptureManifest(width=pano_width, height=height, frames=frames, categories=categories,
                               truth_scene=None, video=None)
    (root / "capture.json").write_text(manifest.model_dump_json(indent=1))
    (root / "truth/objects.json").write_text(json.dumps([o.category for o in scene.objects]))
    return manifest


def camera_set(centres: list[np.ndarray], size_px: int = 96) -> CameraSet:
    """The default 8-view rig at each centre (true poses), views ``size_px`` square."""
    rig = RigParams(size_px=size_px)
    return truth_camera_set([(i, WORLD_FROM_PANO, c) for i, c in enumerate(centres)], rig)


def write_views(scene: BoxScene, cameras: CameraSet, directory: Path) -> None:
    """Flat-colour pinhole renders of every view (PNG, named by CameraView.image)."""
    directory.mkdir(parents=True, exist_ok=True)
    palette = np.array([STRUCTURE_COLOUR] + [CATEGORY_COLOURS[o.category] for o in scene.objects], np.uint8)
    for view in cameras.views:
        u, v = np.meshgrid(np.arange(view.width) + 0.5, np.arange(view.height) + 0.5)
        rays_cam = np.stack([(u - view.cx) / view.fx, (v - view.cy) / view.fy, np.ones_like(u)], -1).reshape(-1, 3)
        rays = rays_cam @ view.R  # R^T d for row vectors
        rays /= np.linalg.norm(rays, axis=1, keepdims=True)
        _, instance = scene.trace(view.centre, rays)
        cv2.imwrite(str(directory / view.image), palette[instance.reshape(view.height, view.width)])


@dataclass
class Case:
    """A complete small synthetic case on disk, with per-point truth."""

    root: Path
    scene: BoxScene
    capture: Path
    cameras: Path
    cloud: Path
    truth_instance: np.ndarray  # (N,) 0 room, k object k, -1 floater

    def truth_of(self, category: str) -> np.ndarray:
        ids = [k + 1 for k, o in enumerate(self.scene.objects) if o.category == category]
        return np.isin(self.truth_instance, ids)


def build_case(root: Path, frames: int = 12, pano_width: int = 256, size_px: int = 96, spacing_m: float = 0.012,
               floater_fraction: float = 0.02, noise_m: float = 0.002, seed: int = 0,
               scene: BoxScene | None = None, from_depth: bool = True, points_per_frame: int = 20_000) -> Case:
    """Scene, capture (truth maps), true cameras and a dense cloud with noise and floaters.

    ``from_depth``: the cloud is back-projected from random rays of each frame (visible surfaces
    only, like a dense cloud exported from rendered depth); otherwise every face is sampled."""
    from roomflow.core.formats.cloud import make_cloud, save_cloud

    root.mkdir(parents=True, exist_ok=True)
    scene = scene or classroom_scene()
    centres = frame_centres(scene, frames)
    write_capture(scene, root / "capture", centres, pano_width)
    cameras = camera_set(centres, size_px)
    (root / "cameras.json").write_text(cameras.model_dump_json())
    rng = np.random.default_rng(seed)
    if from_depth:
        xyz, instance = depth_points(scene, centres, rng, points_per_frame)
    else:
        xyz, instance = scene.sample_surfaces(spacing_m, rng)
    xyz += rng.normal(scale=noise_m, size=xyz.shape)
    floaters = rng.uniform((0, 0, 0), scene.room, size=(int(floater_fraction * len(xyz)), 3))
    xyz = np.concatenate([xyz, floaters])
    instance = np.concatenate([instance, np.full(len(floaters), -1)])
    palette = np.array([STRUCTURE_COLOUR] + [CATEGORY_COLOURS[o.category] for o in scene.objects], np.uint8)
    rgb = palette[np.maximum(instance, 0)][:, ::-1]
    save_cloud(root / "cloud.npy", make_cloud(xyz.astype(np.float32), rgb))
    return Case(root, scene, root / "capture", root / "cameras.json", root / "cloud.npy", instance)
