"""Overlap pass (METHOD.md step 11) on real IoU: oriented footprint x height, not over the smaller volume.

IoU = V(A n B) / (V(A) + V(B) - V(A n B)) with V = footprint area x z extent; the footprint
intersection is the exact clip of two convex polygons (Sutherland-Hodgman, shapely is not
installed). When two placements of one category exceed ``threshold``, the lower-fitness one goes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from roomflow.fit.chair_fit import Placement


def rectangle(centre: tuple[float, float], size: tuple[float, float], yaw_deg: float) -> np.ndarray:
    """(4,2) corners, counter-clockwise, of a rectangle of (length along yaw, width) metres."""
    yaw = math.radians(yaw_deg)
    rotation = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    half = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * np.asarray(size) / 2
    return half @ rotation.T + np.asarray(centre)


def polygon_area(polygon: np.ndarray) -> float:
    """Area of a simple polygon (shoelace), m^2."""
    if len(polygon) < 3:
        return 0.0
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def clip_convex(subject: np.ndarray, clip: np.ndarray) -> np.ndarray:
    """Intersection of two convex polygons (counter-clockwise corners), Sutherland-Hodgman."""
    output = [tuple(p) for p in subject]
    for i in range(len(clip)):
        a, b = clip[i], clip[(i + 1) % len(clip)]
        edge = b - a
        inside = lambda p: edge[0] * (p[1] - a[1]) - edge[1] * (p[0] - a[0]) >= 0  # noqa: E731
        polygon, output = output, []
        for j in range(len(polygon)):
            p, q = np.asarray(polygon[j]), np.asarray(polygon[(j + 1) % len(polygon)])
            if inside(q):
                if not inside(p):
                    output.append(_cross_point(p, q, a, b))
                output.append(tuple(q))
            elif inside(p):
                output.append(_cross_point(p, q, a, b))
        if not output:
            return np.empty((0, 2))
    return np.asarray(output)


def _cross_point(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    direction, edge = q - p, b - a
    denominator = direction[0] * edge[1] - direction[1] * edge[0]
    t = ((a[0] - p[0]) * edge[1] - (a[1] - p[1]) * edge[0]) / denominator
    point = p + t * direction
    return float(point[0]), float(point[1])


def footprint_of(placement: Placement) -> np.ndarray:
    return rectangle(placement.position[:2], placement.size[:2], placement.yaw_deg)


def iou_3d(a: Placement, b: Placement) -> float:
    """Intersection over union of two upright boxes (oriented footprints x z ranges)."""
    poly_a, poly_b = footprint_of(a), footprint_of(b)
    if np.linalg.norm(np.subtract(a.position[:2], b.position[:2])) > (np.hypot(*a.size[:2]) + np.hypot(*b.size[:2])) / 2:
        return 0.0
    z_a = (a.position[2], a.position[2] + a.size[2])
    z_b = (b.position[2], b.position[2] + b.size[2])
    dz = max(0.0, min(z_a[1], z_b[1]) - max(z_a[0], z_b[0]))
    intersection = polygon_area(clip_convex(poly_a, poly_b)) * dz
    union = polygon_area(poly_a) * a.size[2] + polygon_area(poly_b) * b.size[2] - intersection
    return intersection / union if union > 0 else 0.0


def drop_overlaps(placements: list[Placement], threshold: float = 0.3,
                  by_category: Mapping[str, float] | None = None) -> tuple[list[Placement], list[Placement]]:
    """(kept, dropped): within a category, of two placements with IoU > threshold (``by_category``'s
    value for their category where it names one) the lower fitness goes."""
    order = sorted(range(len(placements)), key=lambda i: -placements[i].fitness)
    kept: list[int] = []
    dropped: list[Placement] = []
    for index in order:
        candidate = placements[index]
        limit = (by_category or {}).get(candidate.category, threshold)
        if any(placements[k].category == candidate.category and iou_3d(placements[k], candidate) > limit
               for k in kept):
            dropped.append(candidate)
        else:
            kept.append(index)
    return [placements[i] for i in sorted(kept)], dropped
