"""A fitted-looking classroom scene and its cloud, made on the spot (editor tests, the benchmark, docs).

:func:`sample_scene` lays out rows of procedural tables with chairs facing +y (one chair flagged
low-confidence, as fitting does when ICP is unsure), a supply and an exhaust vent, one monitor, and
the paper's configurations. :func:`sample_cloud` samples the room's surfaces and every object's
mesh (room frame, metres) with colours, like a dense reconstruction cropped to the room.
"""

from __future__ import annotations

import numpy as np

from roomflow.core import assets
from roomflow.core.contracts.scene import (MonitorPoint, Pose, ProceduralTable, Provenance, RoomShell, Scene,
                                           SceneObject, VentPatch)
from roomflow.core.formats.cloud import make_cloud

CHAIR_SIZE = (0.45, 0.45, 0.85)


def sample_scene(rows: int = 2, columns: int = 2, chairs_per_table: int = 2, spacing_m: float = 1.6) -> Scene:
    """rows x columns tables (1.2 x 0.6 m) with chairs in front of each; the room grows to fit."""
    lx = max(3.0, columns * spacing_m + 0.8)
    ly = max(3.0, rows * spacing_m + 1.0)
    objects: list[SceneObject] = []
    for row in range(rows):
        for column in range(columns):
            x, y = 0.4 + spacing_m * (column + 0.5), 1.0 + spacing_m * row + 0.3
            k = row * columns + column
            objects.append(SceneObject(
                id=f"table-{k + 1:03d}", category="table",
                procedural=ProceduralTable(top_length=1.2, top_width=0.6, height=0.75),
                pose=Pose(position=(x, y, 0.0), yaw_deg=0.0), size=(1.2, 0.6, 0.75), fitness=0.9,
                provenance=Provenance(source="fit", instance_id=100 + k)))
            for seat in range(chairs_per_table):
                offset = (seat - (chairs_per_table - 1) / 2) * 0.55
                index = k * chairs_per_table + seat
                low = index == 1
                objects.append(SceneObject(
                    id=f"chair-{index + 1:03d}", category="chair", template_id="chair-four-leg",
                    pose=Pose(position=(round(x + offset, 4), round(y - 0.55, 4), 0.0), yaw_deg=90.0),
                    size=CHAIR_SIZE, fitness=0.41 if low else 0.83, flags=["low_confidence"] if low else [],
                    provenance=Provenance(source="fit", instance_id=index)))
    scene = Scene(
        name=f"sample classroom {rows}x{columns}", shell=RoomShell(size=(round(lx, 3), round(ly, 3), 2.6)),
        patches=[VentPatch(id="supply-1", kind="supply", centre=(lx * 0.3, ly * 0.5), size=(0.6, 0.6)),
                 VentPatch(id="exhaust-1", kind="exhaust", centre=(lx - 0.4, ly - 0.4), size=(0.4, 0.4))],
        objects=objects,
        monitors=[MonitorPoint(id="monitor-1", position=(lx * 0.5, 0.5, 1.1), label="occupied zone, 1.1 m")],
        metadata={"source": "roomflow.editor.sample"})
    return scene.with_default_configurations()


def sample_cloud(scene: Scene, points: int, seed: int = 0) -> np.ndarray:
    """About ``points`` CLOUD_DTYPE records: the floor, walls and ceiling, and every object's surface."""
    rng = np.random.default_rng(seed)
    meshes = assets.scene_meshes(scene)
    area = sum(m.area for m in meshes.values())
    lx, ly, h = scene.shell.size
    room_area = 2 * (lx * ly + lx * h + ly * h)
    object_points = int(points * min(0.5, area / (area + room_area) * 3))
    xyz_parts, rgb_parts = [], []
    for mesh in meshes.values():
        count = max(10, int(object_points * mesh.area / max(area, 1e-9)))
        samples, _ = mesh.sample(count, return_index=True)
        xyz_parts.append(samples)
        rgb_parts.append(np.tile([70, 90, 150], (count, 1)))
    remaining = max(0, points - sum(len(p) for p in xyz_parts))
    faces = [(2, 0.0, lx * ly, (150, 140, 130)), (2, h, lx * ly, (235, 235, 230)), (1, 0.0, lx * h, (205, 200, 190)),
             (1, ly, lx * h, (205, 200, 190)), (0, 0.0, ly * h, (195, 200, 205)), (0, lx, ly * h, (195, 200, 205))]
    for axis, value, face_area, colour in faces:
        count = int(remaining * face_area / room_area)
        xyz = rng.random((count, 3)) * np.array([lx, ly, h])
        xyz[:, axis] = value
        xyz_parts.append(xyz)
        rgb_parts.append(np.clip(np.array(colour) + rng.normal(0, 4, (count, 3)), 0, 255))
    xyz = np.concatenate(xyz_parts).astype(np.float32)
    rgb = np.concatenate(rgb_parts).astype(np.uint8)
    order = rng.permutation(len(xyz))
    return make_cloud(xyz[order], rgb[order])
