"""Voxel voting fusion of depth maps: a voxel is kept when enough distinct depth maps put a point in it.

Each depth map adds its points once per voxel (edge ``voxel_m``); a voxel survives with points from
at least ``min_maps`` maps, at the mean position and colour of its points. Floaters of a single
bad map never reach ``min_maps``. Memory follows the number of occupied voxels, not of points.
"""

from __future__ import annotations

import numpy as np

_OFFSET = 1 << 20  # voxel indices in [-2^20, 2^20): +-10 km at 1 cm


def voxel_keys(xyz: np.ndarray, voxel_m: float) -> np.ndarray:
    index = np.floor(xyz / voxel_m).astype(np.int64) + _OFFSET
    return (index[:, 0] << 42) | (index[:, 1] << 21) | index[:, 2]


class VoxelVotes:
    """Accumulates (sum xyz, sum rgb, points, maps) per voxel, reducing its buffer as it grows."""

    def __init__(self, voxel_m: float, reduce_every: int = 4_000_000) -> None:
        self.voxel_m = voxel_m
        self.reduce_every = reduce_every
        self._parts: list[tuple[np.ndarray, ...]] = []
        self._buffered = 0

    def add_map(self, xyz: np.ndarray, rgb: np.ndarray) -> None:
        """Points (N,3) metres and colours (N,3) uint8 of one depth map."""
        if len(xyz) == 0:
            return
        self._parts.append(self._reduce(voxel_keys(xyz, self.voxel_m), xyz.astype(np.float64),
                                        rgb.astype(np.float64), np.ones(len(xyz)), None))
        self._buffered += len(self._parts[-1][0])
        if self._buffered > self.reduce_every:
            self._collapse()

    @staticmethod
    def _reduce(keys, xyz, rgb, points, maps):
        unique, inverse = np.unique(keys, return_inverse=True)
        out_xyz = np.zeros((len(unique), 3))
        out_rgb = np.zeros((len(unique), 3))
        for axis in range(3):
            out_xyz[:, axis] = np.bincount(inverse, xyz[:, axis], len(unique))
            out_rgb[:, axis] = np.bincount(inverse, rgb[:, axis], len(unique))
        out_points = np.bincount(inverse, points, len(unique))
        out_maps = np.ones(len(unique)) if maps is None else np.bincount(inverse, maps, len(unique))
        return unique, out_xyz, out_rgb, out_points, out_maps

    def _collapse(self) -> None:
        if len(self._parts) > 1:
            merged = [np.concatenate([part[i] for part in self._parts]) for i in range(5)]
            self._parts = [self._reduce(*merged)]
        self._buffered = len(self._parts[0][0]) if self._parts else 0

    def result(self, min_maps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(xyz float32, rgb uint8, maps per voxel) of the voxels seen by >= min_maps maps."""
        self._collapse()
        if not self._parts:
            return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint8), np.zeros(0)
        _, xyz, rgb, points, maps = self._parts[0]
        keep = maps >= min_maps
        mean_xyz = (xyz[keep] / points[keep, None]).astype(np.float32)
        mean_rgb = np.clip(np.rint(rgb[keep] / points[keep, None]), 0, 255).astype(np.uint8)
        return mean_xyz, mean_rgb, maps[keep]
