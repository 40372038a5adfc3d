"""Equirectangular renderer (Open3D RaycastingScene, CPU): RGB, depth, instance and category per pixel.

Rays follow roomflow.core.geometry.equirect exactly: pixel (u, v) -> d_pano = pixel_to_ray(u, v), and
d_world = world_from_pano @ d_pano. Depth is the distance in metres along that unit ray.
Shading is view-independent Lambert from a few ceiling lights over procedural textures (so
features match between views); the outputs follow roomflow.core.contracts.capture.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import open3d as o3d
import trimesh

from roomflow.core import assets
from roomflow.core.geometry.equirect import equirect_rays
from roomflow.synth.layout import SynthRoom, wall_frame
from roomflow.synth.textures import NoiseTexture, aruco_bitmap, ceiling_tiles, exhaust_pattern, instance_tint, supply_pattern

log = logging.getLogger(__name__)

#: category names, index = the value in truth/labels/*.npz 'category' (= CaptureManifest.categories)
CATEGORIES = ["background", "chair", "table", "vent", "person", "wall", "floor", "ceiling", "door", "window", "marker"]
CATEGORY_INDEX = {name: index for index, name in enumerate(CATEGORIES)}

_MATERIALS = {"wall": 0, "floor": 1, "ceiling": 2, "object": 3}
_CONTRAST = {"wall": 0.30, "floor": 0.55, "ceiling": 0.18, "object": 0.55}
_WALL_COLOUR = np.array([0.80, 0.78, 0.72], np.float32)
_FLOOR_COLOUR = np.array([0.36, 0.33, 0.36], np.float32)
_CEILING_COLOUR = np.array([0.88, 0.88, 0.86], np.float32)
MARKER_QUIET_ZONE = 0.25
_GAMMA_LUT = np.round((np.arange(4096) / 4095.0) ** (1 / 2.2) * 255).astype(np.int16)  # linear 12 bit -> sRGB-ish 8 bit  # white margin around a marker, fraction of its size


@dataclass
class Rendering:
    """One equirect frame: rgb uint8 (H, W, 3) RGB order, depth float32 m (0 = no hit),
    instance int32 (0 = structure), category uint8 (index into CATEGORIES)."""

    rgb: np.ndarray
    depth: np.ndarray
    instance: np.ndarray
    category: np.ndarray


def _quad(corners: list[tuple[float, float, float]]) -> trimesh.Trimesh:
    return trimesh.Trimesh(vertices=np.asarray(corners, float), faces=[[0, 1, 2], [0, 2, 3]], process=False)


def structure_meshes(room: SynthRoom) -> list[tuple[str, str, trimesh.Trimesh]]:
    """(material, name, mesh) of the shell: floor, ceiling, four walls, raised tiers."""
    lx, ly, h = room.scene.shell.size
    parts = [
        ("floor", "floor", _quad([(0, 0, 0), (lx, 0, 0), (lx, ly, 0), (0, ly, 0)])),
        ("ceiling", "ceiling", _quad([(0, 0, h), (lx, 0, h), (lx, ly, h), (0, ly, h)])),
        ("wall", "x0", _quad([(0, 0, 0), (0, ly, 0), (0, ly, h), (0, 0, h)])),
        ("wall", "x1", _quad([(lx, 0, 0), (lx, ly, 0), (lx, ly, h), (lx, 0, h)])),
        ("wall", "y0", _quad([(0, 0, 0), (lx, 0, 0), (lx, 0, h), (0, 0, h)])),
        ("wall", "y1", _quad([(0, ly, 0), (lx, ly, 0), (lx, ly, h), (0, ly, h)])),
    ]
    inset = 1e-3  # keep tier sides off the wall planes (no coplanar faces)
    for index, tier in enumerate(room.scene.shell.tiers):
        if tier.axis == "y":
            lo, hi = (inset, tier.start, 0.0), (lx - inset, min(tier.end, ly - inset), tier.floor_z)
        else:
            lo, hi = (tier.start, inset, 0.0), (min(tier.end, lx - inset), ly - inset, tier.floor_z)
        box = trimesh.creation.box(extents=np.subtract(hi, lo),
                                   transform=trimesh.transformations.translation_matrix(np.add(lo, hi) / 2))
        parts.append(("floor", f"tier{index}", box))
    return parts


class RoomRenderer:
    """Holds the ray-casting scene and per-geometry material tables of one room."""

    def __init__(self, room: SynthRoom, seed: int = 0) -> None:
        self.room, self.seed = room, seed
        self.texture = NoiseTexture(seed)
        self.scene = o3d.t.geometry.RaycastingScene()
        self.instance, self.category, self.material, self.tint, self.offset, self.wall_name = [], [], [], [], [], []
        self._material_names: list[str] = []
        self.triangle_count = 0
        rng = np.random.default_rng([seed, 11])
        colours = {"wall": _WALL_COLOUR, "floor": _FLOOR_COLOUR, "ceiling": _CEILING_COLOUR}
        for material, name, mesh in structure_meshes(room):
            self._add(mesh, 0, CATEGORY_INDEX[material], material, colours[material], rng, wall=name if material == "wall" else "")
        scene = room.scene
        for k, obj in enumerate(scene.objects):
            category = obj.category if obj.category in CATEGORY_INDEX else "background"
            self._add(assets.object_mesh(obj), k + 1, CATEGORY_INDEX[category], "object",
                      instance_tint(k + 1, obj.category, seed), rng)
        if room.render_occupants:
            for j, occupant in enumerate(scene.occupants):
                instance = len(scene.objects) + j + 1
                self._add(assets.occupant_mesh(occupant, scene), instance, CATEGORY_INDEX["person"], "object",
                          instance_tint(instance, "person", seed), rng)
        self.instance_of = np.array(self.instance + [0], np.int32)  # last entry: no hit
        self.category_of = np.array(self.category + [0], np.uint8)
        self.material_of = np.array(self.material + [-1], np.int8)
        self.tint_of = np.array(self.tint + [np.zeros(3, np.float32)], np.float32)
        self.offset_of = np.array(self.offset + [np.zeros(2)], np.float32)
        self.contrast_of = np.array([_CONTRAST[m] for m in self._material_names] + [0.0], np.float32)
        lx, ly, h = scene.shell.size
        self.lights = np.array([(x, y, 0.92 * h) for x in (lx / 4, 3 * lx / 4) for y in (ly / 4, 3 * ly / 4)], np.float32)
        self._rays: dict[int, np.ndarray] = {}
        self.markers = [(m, aruco_bitmap(m.id)) for m in room.markers]

    def _add(self, mesh: trimesh.Trimesh, instance: int, category: int, material: str, tint: np.ndarray,
             rng: np.random.Generator, wall: str = "") -> None:
        vertices = o3d.core.Tensor(np.asarray(mesh.vertices, np.float32))
        triangles = o3d.core.Tensor(np.asarray(mesh.faces, np.uint32))
        geometry_id = self.scene.add_triangles(vertices, triangles)
        self.triangle_count += len(mesh.faces)
        assert geometry_id == len(self.instance)
        self._material_names.append(material)
        self.instance.append(instance)
        self.category.append(category)
        self.material.append(_MATERIALS[material])
        self.tint.append(np.asarray(tint, np.float32))
        self.offset.append(rng.random(2) * 10.0)
        self.wall_name.append(wall)

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Unsigned distance (m) from (N, 3) room points to the nearest rendered surface."""
        return self.scene.compute_distance(o3d.core.Tensor(np.asarray(points, np.float32))).numpy()

    def render(self, centre: np.ndarray, world_from_pano: np.ndarray, width: int, noise_seed: int = 0) -> Rendering:
        """Render one equirect frame of width x width/2 pixels from a panorama pose (room frame)."""
        height = width // 2
        if width not in self._rays:
            self._rays = {width: equirect_rays(width, height).reshape(-1, 3).astype(np.float32)}
        directions = self._rays[width] @ np.asarray(world_from_pano, np.float32).T
        origins = np.broadcast_to(np.asarray(centre, np.float32), directions.shape)
        rays = np.empty((len(directions), 6), np.float32)
        rays[:, :3], rays[:, 3:] = origins, directions
        hits = self.scene.cast_rays(o3d.core.Tensor(rays), nthreads=0)
        t_hit = hits["t_hit"].numpy()
        gid = hits["geometry_ids"].numpy().astype(np.int64)
        hit = np.isfinite(t_hit) & (gid < len(self.instance))
        gid = np.where(hit, gid, len(self.instance))
        depth = np.where(hit, t_hit, 0.0).astype(np.float32)
        normals = hits["primitive_normals"].numpy()
        points = origins + directions * depth[:, None]
        rgb, category = self._shade(points, normals, directions, gid, hit)
        rng = np.random.default_rng([self.seed, noise_seed, 3])
        levels = np.clip(rgb * 4095, 0, 4095).astype(np.uint16)
        sensor = rng.integers(-2, 3, size=rgb.shape, dtype=np.int16)  # a little sensor noise, +-2 levels
        srgb = np.clip(_GAMMA_LUT[levels] + sensor, 0, 255).astype(np.uint8)
        return Rendering(rgb=srgb.reshape(height, width, 3),
                         depth=depth.reshape(height, width), instance=self.instance_of[gid].reshape(height, width),
                         category=category.reshape(height, width))

    # -- appearance ----------------------------------------------------------------------------
    def _shade(self, points, normals, directions, gid, hit):
        facing = np.where((np.sum(normals * directions, axis=1) > 0)[:, None], -normals, normals)
        axis = np.argmax(np.abs(facing), axis=1)
        coord_a = np.where(axis == 0, points[:, 1], points[:, 0])
        coord_b = np.where(axis == 2, points[:, 1], points[:, 2])
        offset = self.offset_of[gid] + axis[:, None].astype(np.float32) * np.float32(3.7)
        a, b = coord_a + offset[:, 0], coord_b + offset[:, 1]
        detail = self.texture.lookup(a, b)
        broad = np.stack([self.texture.lookup(a * np.float32(0.11) + np.float32(1.3 * c), b * np.float32(0.11) + np.float32(2.9 * c))
                          for c in range(3)], axis=1)
        rgb = self.tint_of[gid] * (1 + self.contrast_of[gid] * detail)[:, None] * (1 + 0.12 * broad)
        category = self.category_of[gid].copy()

        material = self.material_of[gid]
        ceiling = np.flatnonzero(material == _MATERIALS["ceiling"])
        if len(ceiling):
            rgb[ceiling] *= (0.55 + 0.45 * ceiling_tiles(points[ceiling, 0], points[ceiling, 1]))[:, None]
            self._vents(points, rgb, category, ceiling)
        walls = np.flatnonzero(material == _MATERIALS["wall"])
        if len(walls):
            self._wall_patches(points, rgb, category, walls, gid, detail)
        shade = self._lambert(points, facing)
        rgb *= shade[:, None]
        rgb[~hit] = 0.0
        return rgb, category

    def _lambert(self, points: np.ndarray, facing: np.ndarray) -> np.ndarray:
        light = np.zeros(len(points), np.float32)
        for position in self.lights:
            to_light = position - points
            lengths = np.sqrt(np.einsum("ij,ij->i", to_light, to_light)) + np.float32(1e-6)
            light += np.maximum(np.einsum("ij,ij->i", facing, to_light) / lengths, np.float32(0))
        return np.float32(0.38) + np.float32(0.72 / len(self.lights)) * light

    def _vents(self, points, rgb, category, ceiling):
        x, y = points[ceiling, 0], points[ceiling, 1]
        for patch in self.room.scene.patches:
            (cx, cy), (w, d) = patch.centre, patch.size
            dx, dy = x - cx, y - cy
            inside = (np.abs(dx) <= w / 2) & (np.abs(dy) <= d / 2)
            if not inside.any():
                continue
            index = ceiling[inside]
            border = (np.abs(dx[inside]) > w / 2 - 0.02) | (np.abs(dy[inside]) > d / 2 - 0.02)
            if patch.kind == "supply":
                value = supply_pattern(dx[inside], dy[inside], min(w, d) / 2)
                colour = np.array([0.95, 0.95, 0.93], np.float32)
            else:
                short = dy[inside] if w >= d else dx[inside]
                value = exhaust_pattern(short + 1.0)
                colour = np.array([0.55, 0.57, 0.62], np.float32)
            value = np.where(border, 0.8, value)
            rgb[index] = colour * value[:, None]
            category[index] = CATEGORY_INDEX["vent"]

    def _wall_patches(self, points, rgb, category, walls, gid, detail):
        lx, ly, _ = self.room.scene.shell.size
        names = np.array(self.wall_name + [""])[gid[walls]]
        for wall in ("x0", "x1", "y0", "y1"):
            on_wall = walls[names == wall]
            if not len(on_wall):
                continue
            left, right, _, _ = wall_frame(wall, lx, ly)
            s = (points[on_wall, :2] - left) @ right
            z = points[on_wall, 2]
            for opening in self.room.openings:
                if opening.wall != wall:
                    continue
                s0, z1 = float((np.asarray(opening.corners[0][:2]) - left) @ right), opening.corners[0][2]
                s1, z0 = float((np.asarray(opening.corners[2][:2]) - left) @ right), opening.corners[2][2]
                inside = (s >= s0) & (s <= s1) & (z >= z0) & (z <= z1)
                if not inside.any():
                    continue
                index = on_wall[inside]
                si, zi = s[inside], z[inside]
                frame = np.minimum.reduce([si - s0, s1 - si, zi - z0, z1 - zi]) < 0.06
                if opening.kind == "door":
                    grain = 1 + 0.35 * detail[index]
                    colour = np.array([0.45, 0.28, 0.15], np.float32)[None] * grain[:, None]
                    colour[frame] = (0.25, 0.22, 0.2)
                    handle = (np.abs(si - (s1 - 0.1)) < 0.04) & (np.abs(zi - 1.0) < 0.04)
                    colour[handle] = (0.85, 0.8, 0.6)
                else:
                    mullion = (np.abs(si - (s0 + s1) / 2) < 0.025) | (np.abs(zi - (z0 + z1) / 2) < 0.025)
                    colour = np.array([0.62, 0.74, 0.9], np.float32)[None] * (1 + 0.15 * detail[index])[:, None]
                    colour[frame | mullion] = (0.92, 0.92, 0.9)
                rgb[index] = colour
                category[index] = CATEGORY_INDEX[opening.kind]
            for marker, bitmap in self.markers:
                tl, br = np.asarray(marker.corners[0]), np.asarray(marker.corners[2])
                if abs(float((tl[:2] - left) @ np.array([-right[1], right[0]]))) > 1e-6:
                    continue  # not on this wall
                s_tl, s_br = float((tl[:2] - left) @ right), float((br[:2] - left) @ right)
                size, margin = marker.size_m, marker.size_m * MARKER_QUIET_ZONE
                inside = (s >= s_tl - margin) & (s <= s_br + margin) & (z <= tl[2] + margin) & (z >= br[2] - margin)
                if not inside.any():
                    continue
                index = on_wall[inside]
                col = (s[inside] - s_tl) / size * bitmap.shape[1]
                row = (tl[2] - z[inside]) / size * bitmap.shape[0]
                in_square = (col >= 0) & (col < bitmap.shape[1]) & (row >= 0) & (row < bitmap.shape[0])
                value = np.ones(len(index), np.float32) * 0.97
                value[in_square] = bitmap[row[in_square].astype(int), col[in_square].astype(int)] * 0.92 + 0.04
                rgb[index] = value[:, None]
                category[index] = CATEGORY_INDEX["marker"]
