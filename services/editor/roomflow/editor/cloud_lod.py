"""The point cloud the page draws: a level of detail of the run's dense cloud, as one binary body.

Wire format (``GET /api/cloud``, media type application/octet-stream, little-endian):
``N * 3`` float32 positions (x, y, z, room frame, metres) followed by ``N * 3`` uint8 colours
(r, g, b): 15 bytes per point, N in the ``X-Point-Count`` header (``X-Total-Points``: the full
cloud; ``X-Cloud-Stride``: the level chosen). The server picks the level: every k-th point of the
file with k = ceil(total / max_points), so at most ``max_points`` (2 M by default) are sent.
"""

from __future__ import annotations

import functools
import math
import threading
from pathlib import Path

import numpy as np

from roomflow.core.formats.cloud import open_cloud

DEFAULT_MAX_POINTS = 2_000_000
#: the page never asks for more than this (the browser draws 15 bytes x this at most)
HARD_MAX_POINTS = 8_000_000
BYTES_PER_POINT = 15


class CloudLevels:
    """Decimated levels of one cloud file, computed on first use and kept (a few per server)."""

    def __init__(self, path: Path | None) -> None:
        self.path = Path(path) if path is not None else None
        self._lock = threading.Lock()
        self._total = len(open_cloud(self.path)) if self.path is not None else 0

    @property
    def total(self) -> int:
        return self._total

    def stride(self, max_points: int) -> int:
        return max(1, math.ceil(self._total / max(1, max_points)))

    def level(self, max_points: int = DEFAULT_MAX_POINTS) -> tuple[bytes, int, int]:
        """(body, point count, stride) for at most ``max_points`` points."""
        stride = self.stride(min(max_points, HARD_MAX_POINTS))
        with self._lock:
            body, count = self._level(stride)
        return body, count, stride

    @functools.lru_cache(maxsize=3)
    def _level(self, stride: int) -> tuple[bytes, int]:
        if self.path is None:
            return b"", 0
        records = np.asarray(open_cloud(self.path)[::stride])
        positions = np.empty((len(records), 3), dtype="<f4")
        colours = np.empty((len(records), 3), dtype=np.uint8)
        for axis, name in enumerate("xyz"):
            positions[:, axis] = records[name]
        for axis, name in enumerate("rgb"):
            colours[:, axis] = records[name]
        return positions.tobytes() + colours.tobytes(), len(records)
