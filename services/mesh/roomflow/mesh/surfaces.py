"""Surfaces for snappyHexMesh from a scene: cleaned per-object meshes, tier blocks, air-point search.

Everything here is in the room frame (metres, z up, floor z = 0, origin at the minimum corner).
"""

from __future__ import annotations

import logging
import re
from pathlib import Path

import numpy as np
import trimesh

from roomflow.core.contracts.scene import Scene
from roomflow.core.errors import InputError

log = logging.getLogger("roomflow.mesh.surfaces")

#: scene category -> STL / patch name in the case
CATEGORY_PATCH = {"chair": "chairs", "table": "tables", "person": "occupants"}


def clean_mesh(mesh: trimesh.Trimesh, object_id: str) -> trimesh.Trimesh:
    """A welded, cleaned copy of ``mesh`` with consistent outward normals.

    Merges coincident vertices, drops degenerate and duplicate faces and unreferenced vertices,
    fixes winding and normals; raises InputError naming ``object_id`` if it is not watertight."""
    cleaned = mesh.copy()
    cleaned.merge_vertices()
    cleaned.update_faces(cleaned.nondegenerate_faces())
    cleaned.update_faces(cleaned.unique_faces())
    cleaned.remove_unreferenced_vertices()
    trimesh.repair.fix_normals(cleaned)
    if len(cleaned.faces) == 0:
        raise InputError(f"object {object_id!r}: its mesh has no faces",
                         hint="check the object's template or size in scene.json")
    if not cleaned.is_watertight:
        broken = int(len(trimesh.grouping.group_rows(cleaned.edges_sorted, require_count=1)))
        raise InputError(f"object {object_id!r}: its mesh is not watertight ({broken} open edges)",
                         hint="repair the object's mesh (close holes) or replace its template in the editor")
    if cleaned.volume < 0:
        cleaned.invert()
    return cleaned


def tier_blocks(scene: Scene, overhang_m: float) -> trimesh.Trimesh | None:
    """The raised floor steps of a tiered shell as one closed surface (boxes from below the floor to
    each step's floor_z), extended ``overhang_m`` past the room walls so snappy cuts them cleanly."""
    lx, ly, _ = scene.shell.size
    boxes = []
    for tier in scene.shell.tiers:
        if tier.floor_z <= 0:
            continue
        if tier.axis == "y":
            lo = (-overhang_m, tier.start, -overhang_m)
            hi = (lx + overhang_m, tier.end, tier.floor_z)
        else:
            lo = (tier.start, -overhang_m, -overhang_m)
            hi = (tier.end, ly + overhang_m, tier.floor_z)
        boxes.append(trimesh.creation.box(bounds=np.array([lo, hi])))
    if not boxes:
        return None
    merged = trimesh.util.concatenate(boxes) if len(boxes) > 1 else boxes[0]
    merged.merge_vertices()
    return merged


def patch_name(text: str) -> str:
    """A valid OpenFOAM word from a scene id (letters, digits, _ . - kept; others become _)."""
    word = re.sub(r"[^A-Za-z0-9_.-]", "_", text)
    return word if word[:1].isalpha() else f"p_{word}"


def group_surfaces(meshes: dict[str, trimesh.Trimesh], categories: dict[str, str]) -> dict[str, trimesh.Trimesh]:
    """Cleaned object meshes concatenated per patch name (chairs, tables, occupants, other)."""
    grouped: dict[str, list[trimesh.Trimesh]] = {}
    for object_id, mesh in meshes.items():
        name = CATEGORY_PATCH.get(categories.get(object_id, "other"), "objects")
        grouped.setdefault(name, []).append(mesh)
    return {name: trimesh.util.concatenate(parts) if len(parts) > 1 else parts[0]
            for name, parts in grouped.items()}


def write_stl(mesh: trimesh.Trimesh, path: Path, solid_name: str) -> Path:
    """Write an ASCII STL with one named solid (snappy names the region after it)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    text = trimesh.exchange.stl.export_stl_ascii(mesh)
    path.write_text(re.sub(r"^solid.*$", f"solid {solid_name}", text, count=1, flags=re.M)
                    .rstrip().rsplit("\n", 1)[0] + f"\nendsolid {solid_name}\n")
    return path


def inside_any(points: np.ndarray, meshes: list[trimesh.Trimesh]) -> np.ndarray:
    """Boolean per point: inside at least one closed mesh."""
    inside = np.zeros(len(points), dtype=bool)
    for mesh in meshes:
        lo, hi = mesh.bounds
        near = np.all((points >= lo) & (points <= hi), axis=1) & ~inside
        if near.any():
            inside[np.flatnonzero(near)] = mesh.contains(points[near])
    return inside


def check_monitors(scene: Scene, meshes: dict[str, trimesh.Trimesh]) -> None:
    """InputError if a monitor point lies inside an object or occupant of the configuration."""
    for monitor in scene.monitors:
        point = np.asarray([monitor.position], dtype=float)
        for object_id, mesh in meshes.items():
            if inside_any(point, [mesh])[0]:
                raise InputError(f"monitor {monitor.id!r} at {monitor.position} is inside object {object_id!r}",
                                 hint="move the monitor into the air (scene.json monitors) or move the object")


def find_air_point(scene: Scene, solids: list[trimesh.Trimesh], cell_m: float) -> tuple[float, float, float]:
    """A point in the room air for snappy's locationInMesh: inside the shell, above the tiers,
    outside every solid, at least one cell from any solid and off the base-grid faces."""
    lx, ly, h = scene.shell.size
    rng = np.random.default_rng(7)
    # candidates: a jittered lattice, highest first (the air under the ceiling is rarely furnished)
    xs = np.linspace(0.15, 0.85, 7) * lx
    ys = np.linspace(0.15, 0.85, 7) * ly
    zs = np.linspace(0.9, 0.3, 5) * h
    grid = np.array([(x, y, z) for z in zs for x in xs for y in ys])
    grid += rng.uniform(0.1, 0.4, size=grid.shape) * cell_m * 0.37
    floors = np.array([scene.shell.floor_height_at(x, y) for x, y in grid[:, :2]])
    grid = grid[grid[:, 2] > floors + cell_m]
    if len(grid) and solids:
        grid = grid[~inside_any(grid, solids)]
        if len(grid):
            clearance = np.full(len(grid), np.inf)
            for solid in solids:
                _, distance, _ = trimesh.proximity.closest_point(solid, grid)
                clearance = np.minimum(clearance, distance)
            grid = grid[clearance > cell_m]
    if not len(grid):
        raise InputError("no point of free air found for locationInMesh (the room looks full of solids)",
                         hint="check object sizes and positions in scene.json")
    return tuple(float(c) for c in grid[0])
