"""Point groups of one category (an instance, a fragment, a healed object) and their extents.

Points are in the room frame (metres, z up). ``footprint`` is the minimum-area rectangle of the
points' xy projection (OpenCV), so the extents do not depend on the object's yaw.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import cv2
import numpy as np


@dataclass(frozen=True)
class Footprint:
    """Oriented xy rectangle: centre (m), extents long >= short (m), ``long_axis`` unit xy vector."""

    centre: tuple[float, float]
    long: float
    short: float
    long_axis: tuple[float, float]


@dataclass
class Fragment:
    """A group of points taken as (part of) one object, with the instance ids it was built from."""

    points: np.ndarray  # (N,3) float64, room frame metres
    colors: np.ndarray  # (N,3) uint8
    instance_ids: list[int] = field(default_factory=list)
    flags: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.points = np.asarray(self.points, dtype=np.float64)
        self.colors = np.asarray(self.colors, dtype=np.uint8)

    def __len__(self) -> int:
        return len(self.points)

    @functools.cached_property
    def bbox(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned (min, max) corners, metres."""
        return self.points.min(axis=0), self.points.max(axis=0)

    @functools.cached_property
    def footprint(self) -> Footprint:
        return oriented_footprint(self.points[:, :2])

    @property
    def z_range(self) -> tuple[float, float]:
        low, high = self.bbox
        return float(low[2]), float(high[2])

    @property
    def height(self) -> float:
        low, high = self.z_range
        return high - low


def oriented_footprint(xy: np.ndarray) -> Footprint:
    """Minimum-area rectangle of xy points (metres)."""
    xy32 = np.ascontiguousarray(xy, dtype=np.float32)
    if len(xy32) < 3:
        centre = xy32.mean(axis=0) if len(xy32) else np.zeros(2, np.float32)
        return Footprint((float(centre[0]), float(centre[1])), 0.0, 0.0, (1.0, 0.0))
    hull = cv2.convexHull(xy32)
    (cx, cy), (width, height), angle = cv2.minAreaRect(hull)
    theta = np.radians(angle)
    axis_w = (float(np.cos(theta)), float(np.sin(theta)))
    if width >= height:
        return Footprint((cx, cy), float(width), float(height), axis_w)
    return Footprint((cx, cy), float(height), float(width), (-axis_w[1], axis_w[0]))


def merge(fragments: list[Fragment], extra_points: np.ndarray | None = None,
          extra_colors: np.ndarray | None = None, flag: str | None = None) -> Fragment:
    """One fragment from several (plus optional bridge points)."""
    points = [f.points for f in fragments]
    colors = [f.colors for f in fragments]
    if extra_points is not None and len(extra_points):
        points.append(extra_points)
        colors.append(extra_colors)
    ids = sorted({i for f in fragments for i in f.instance_ids})
    flags = sorted({fl for f in fragments for fl in f.flags} | ({flag} if flag else set()))
    return Fragment(np.concatenate(points), np.concatenate(colors), ids, flags)
