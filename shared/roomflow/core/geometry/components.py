"""Voxel connected components with 26-connectivity (METHOD.md step 7), fully vectorised.

Occupied voxel keys are sorted once; for each of the 13 "forward" neighbour offsets the
neighbour keys are looked up with np.searchsorted, giving the edge list of the voxel graph;
scipy.sparse.csgraph.connected_components labels it. O(V log V) time, O(V) memory (V occupied
voxels), no Python loop over points or voxels.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

FORWARD_OFFSETS = np.array([(dx, dy, dz) for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)
                            if (dx, dy, dz) > (0, 0, 0)])  # 13 of the 26 neighbours, one per pair


def median_spacing(points: np.ndarray, sample: int = 20_000, seed: int = 0) -> float:
    """Median nearest-neighbour distance of the points (a sample of them), same units as the points."""
    if len(points) < 2:
        return 0.0
    rng = np.random.default_rng(seed)
    chosen = points[rng.choice(len(points), size=min(sample, len(points)), replace=False)]
    distances, _ = cKDTree(points).query(chosen, k=2)
    return float(np.median(distances[:, 1]))


def voxel_components(points: np.ndarray, voxel: float) -> np.ndarray:
    """Component id per point (0..K-1) of the 26-connected occupied voxels of edge ``voxel``."""
    if len(points) == 0:
        return np.zeros(0, dtype=np.int64)
    cell = np.floor((points - points.min(axis=0)) / voxel).astype(np.int64) + 1  # +1: neighbours stay >= 0
    dims = cell.max(axis=0) + 2
    strides = np.array([dims[1] * dims[2], dims[2], 1], dtype=np.int64)
    keys, inverse = np.unique(cell @ strides, return_inverse=True)
    inverse = inverse.ravel()
    rows, cols = [], []
    for offset in FORWARD_OFFSETS @ strides:
        target = keys + offset
        position = np.searchsorted(keys, target)
        position[position == len(keys)] = 0
        hit = keys[position] == target
        rows.append(np.flatnonzero(hit)), cols.append(position[hit])
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(len(keys), len(keys)))
    _, voxel_label = connected_components(graph, directed=False)
    return voxel_label[inverse]


def relabel_by_size(labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Renumber non-negative labels 0..K-1 by decreasing point count; returns (labels, counts)."""
    valid = labels >= 0
    unique, inverse, counts = np.unique(labels[valid], return_inverse=True, return_counts=True)
    rank = np.empty(len(unique), dtype=np.int64)
    rank[np.argsort(-counts, kind="stable")] = np.arange(len(unique))
    out = np.full(len(labels), -1, dtype=np.int64)
    out[valid] = rank[inverse.ravel()]
    return out, np.sort(counts)[::-1]


def attach_fragments(points: np.ndarray, labels: np.ndarray, min_points: int, gap: float,
                     max_rounds: int = 5) -> tuple[np.ndarray, dict[int, list[int]]]:
    """Merge each component below ``min_points`` into the big component whose nearest point is within
    ``gap`` (repeated, so chains of fragments reach a big one). Returns labels and big id -> merged ids."""
    labels = labels.copy()
    merged: dict[int, list[int]] = {}
    for _ in range(max_rounds):
        counts = np.bincount(labels, minlength=labels.max() + 1)
        big = counts >= min_points
        small_points = np.flatnonzero(~big[labels])
        if not big.any() or not len(small_points):
            break
        big_points = np.flatnonzero(big[labels])
        distance, nearest = cKDTree(points[big_points]).query(points[small_points], distance_upper_bound=gap)
        close = np.isfinite(distance)
        if not close.any():
            break
        fragment, target = labels[small_points[close]], labels[big_points[nearest[close]]]
        # per fragment: the target of its closest point
        order = np.lexsort((distance[close], fragment))
        first = np.r_[True, fragment[order][1:] != fragment[order][:-1]]
        mapping = dict(zip(fragment[order][first].tolist(), target[order][first].tolist()))
        remap = np.arange(len(counts))
        for source, destination in mapping.items():
            remap[source] = destination
            merged.setdefault(destination, []).append(source)
        labels = remap[labels]
    return labels, merged
