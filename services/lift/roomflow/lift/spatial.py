"""Spatial ordering of a cloud into compact blocks, so whole blocks can be frustum-culled per view."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roomflow.core.formats.cloud import iter_chunks, xyz_of

GRID_BITS = 5  # 32 cells per axis (Morton order over a 32^3 grid of the bounding box)


def _spread_bits(values: np.ndarray) -> np.ndarray:
    """Insert two zero bits between the low 10 bits of each value (3-D Morton interleave)."""
    x = values.astype(np.uint32) & 0x3FF
    x = (x | (x << 16)) & 0x030000FF
    x = (x | (x << 8)) & 0x0300F00F
    x = (x | (x << 4)) & 0x030C30C3
    x = (x | (x << 2)) & 0x09249249
    return x


@dataclass
class OrderedCloud:
    """The cloud's coordinates in Morton order of a coarse grid, cut into blocks of <= block_points.

    ``order[k]`` is the input index of the k-th ordered point; ``xyz`` is (N,3) float32 in that
    order (a memory map under the work dir for big clouds); block b covers ordered points
    ``starts[b]:starts[b+1]`` and its bounding box is ``lows[b]``..``highs[b]``.
    """

    order: np.ndarray
    xyz: np.ndarray
    starts: np.ndarray
    lows: np.ndarray
    highs: np.ndarray

    @property
    def blocks(self) -> int:
        return len(self.starts) - 1


def order_cloud(cloud: np.ndarray, block_points: int, scratch: Path | None = None,
                chunk_points: int = 2_000_000) -> OrderedCloud:
    """Order the cloud spatially (one read for the box, one for the keys, one gather).

    Memory: 2 B/point of cell keys + 8 B/point of ordering (kept as int32/int64 ``order``) +
    the ordered xyz (12 B/point; on disk under ``scratch`` when given).
    """
    count = len(cloud)
    low, high = np.full(3, np.inf), np.full(3, -np.inf)
    for _, records in iter_chunks(cloud, chunk_points):
        xyz = xyz_of(records)
        low, high = np.fmin(low, np.nanmin(xyz, axis=0)), np.fmax(high, np.nanmax(xyz, axis=0))  # NaN points never project
    cells = 1 << GRID_BITS
    size = np.maximum(high - low, 1e-9) / cells
    keys = np.empty(count, dtype=np.uint16)
    for start, records in iter_chunks(cloud, chunk_points):
        cell = np.clip(np.nan_to_num((xyz_of(records) - low) / size), 0, cells - 1).astype(np.int64)
        keys[start:start + len(records)] = (_spread_bits(cell[:, 0]) | (_spread_bits(cell[:, 1]) << 1)
                                            | (_spread_bits(cell[:, 2]) << 2))
    order = np.argsort(keys, kind="stable")
    order = order.astype(np.int32) if count < 2 ** 31 else order
    sorted_keys = keys[order]
    del keys
    if scratch is not None:
        xyz_sorted = np.lib.format.open_memmap(scratch, mode="w+", dtype=np.float32, shape=(3, count))
    else:
        xyz_sorted = np.empty((3, count), dtype=np.float32)
    for start in range(0, count, chunk_points):
        wanted = order[start:start + chunk_points]
        by_position = np.argsort(wanted)  # read the (memory-mapped) source in increasing order
        rank = np.empty_like(by_position)
        rank[by_position] = np.arange(len(wanted))
        xyz_sorted[:, start:start + len(wanted)] = xyz_of(np.asarray(cloud[wanted[by_position]]))[rank].T
    # block boundaries: at cell changes, each block at most block_points
    cell_starts = np.flatnonzero(np.r_[True, sorted_keys[1:] != sorted_keys[:-1]])
    starts = [0]
    for boundary in np.r_[cell_starts[1:], count]:
        while boundary - starts[-1] > block_points:
            starts.append(starts[-1] + block_points)
        if boundary - starts[-1] >= block_points // 2 or boundary == count:
            starts.append(int(boundary))
    starts = np.unique(np.asarray(starts, dtype=np.int64))
    lows = np.empty((len(starts) - 1, 3), np.float32)
    highs = np.empty((len(starts) - 1, 3), np.float32)
    for b in range(len(starts) - 1):
        block = xyz_sorted[:, starts[b]:starts[b + 1]]
        lows[b], highs[b] = np.nanmin(block, axis=1), np.nanmax(block, axis=1)
    return OrderedCloud(order=order, xyz=xyz_sorted, starts=starts, lows=lows, highs=highs)
