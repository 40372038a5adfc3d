"""Scores of lifting and instance separation against a synthetic capture's truth.

Truth per cloud point ("nearest truth surface"): the point is looked up in every truth frame's
equirect depth and label maps (nearest pixel along the ray from the frame centre); where its
distance agrees with the rendered depth within ``tol_m + tol_rel * depth`` it lies on the
surface that frame saw, and takes that pixel's instance and category (the best-agreeing frame
wins). Points that agree with no frame (floaters, noise, surfaces no frame saw) get instance -1.
This needs no knowledge of how the dense stage made the cloud.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roomflow.core.contracts.capture import load_capture
from roomflow.core.geometry.equirect import ray_to_pixel


@dataclass
class PointTruth:
    instance: np.ndarray  # (N,) int32: 0 structure, k = object k, -1 on no truth surface
    category: np.ndarray  # (N,) int16 index into ``categories``; -1 with instance -1
    categories: list[str]

    def is_category(self, name: str) -> np.ndarray:
        return self.category == self.categories.index(name)


def point_truth(xyz: np.ndarray, capture_dir: Path, tol_m: float = 0.02, tol_rel: float = 0.01,
                chunk: int = 1_000_000) -> PointTruth:
    """Truth instance and category of each point (see the module docstring)."""
    root = Path(capture_dir)
    manifest = load_capture(root)
    count = len(xyz)
    instance = np.full(count, -1, dtype=np.int32)
    category = np.full(count, -1, dtype=np.int16)
    best = np.full(count, np.inf, dtype=np.float32)
    for frame in manifest.frames:
        if frame.depth is None or frame.labels is None or frame.centre is None:
            continue
        depth_map = np.load(root / frame.depth)
        with np.load(root / frame.labels) as archive:
            instance_map, category_map = archive["instance"], archive["category"]
        height, width = depth_map.shape
        pano_from_world = np.asarray(frame.world_from_pano).T
        for start in range(0, count, chunk):
            offset = np.asarray(xyz[start:start + chunk], dtype=np.float64) - np.asarray(frame.centre)
            distance = np.linalg.norm(offset, axis=1)
            uv = ray_to_pixel(offset @ pano_from_world.T, width, height)
            col = np.clip(uv[:, 0].astype(np.int64), 0, width - 1)
            row = np.clip(uv[:, 1].astype(np.int64), 0, height - 1)
            surface = depth_map[row, col]
            error = np.abs(distance - surface)
            better = (surface > 0) & (error <= tol_m + tol_rel * surface) & (error < best[start:start + chunk])
            index = np.flatnonzero(better) + start
            best[index] = error[better]
            instance[index] = instance_map[row[better], col[better]]
            category[index] = category_map[row[better], col[better]]
    return PointTruth(instance, category, list(manifest.categories))


def precision_recall(selected: np.ndarray, positive: np.ndarray) -> tuple[float, float]:
    """Point precision and recall of the selected indices against a boolean truth over all points."""
    true_positives = int(positive[selected].sum())
    precision = true_positives / max(1, len(selected))
    recall = true_positives / max(1, int(positive.sum()))
    return precision, recall


def covered_instances(labels: np.ndarray, truth_instance: np.ndarray) -> set[int]:
    """True instance ids that are the majority truth of at least one kept component (label >= 0)."""
    covered = set()
    for component in np.unique(labels[labels >= 0]):
        truth = truth_instance[labels == component]
        truth = truth[truth > 0]
        if len(truth):
            values, counts = np.unique(truth, return_counts=True)
            covered.add(int(values[np.argmax(counts)]))
    return covered
