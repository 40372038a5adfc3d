"""The `oracle` dense backend: the cloud from a synthetic capture's truth depth maps (room frame).

Optional Gaussian noise (along each ray) and NeRF-like floaters (points at a random fraction of the
ray length, i.e. in free space between the camera and the surface) for testing later stages.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np
from pydantic import Field

from roomflow.core.contracts.capture import CaptureManifest
from roomflow.core.errors import InputError
from roomflow.core.geometry.equirect import equirect_rays
from roomflow.core.params import StageParams


class OracleParams(StageParams):
    pixel_stride: int = Field(default=2, ge=1, description="use every Nth equirect pixel in u and v")
    noise_m: float = Field(default=0.0, ge=0, description="Gaussian noise along the ray, sigma, m")
    floater_share: float = Field(default=0.0, ge=0, le=0.5, description="share of points moved into free space")
    seed: int = 0


def oracle_chunks(manifest: CaptureManifest, capture_dir: Path, frame_indices: set[int] | None,
                  params: OracleParams) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Yield (xyz float32, rgb uint8) per frame with truth depth (frames in frame_indices, all if None)."""
    rng = np.random.default_rng(params.seed)
    records = [f for f in manifest.frames if f.depth and f.centre is not None
               and (frame_indices is None or f.index in frame_indices)]
    if not records:
        raise InputError("the capture has no truth depth maps for the frames",
                         hint="backend 'oracle' needs a synthetic capture (truth/depth)")
    rays = None
    for record in records:
        depth = np.load(Path(capture_dir) / record.depth)[::params.pixel_stride, ::params.pixel_stride]
        if rays is None or rays.shape[:2] != depth.shape:
            full = (depth.shape[1] * params.pixel_stride, depth.shape[0] * params.pixel_stride)
            rays = equirect_rays(*full)[::params.pixel_stride, ::params.pixel_stride]
        image = cv2.imread(str(Path(capture_dir) / record.image), cv2.IMREAD_COLOR)
        valid = depth > 0
        distance = depth[valid].astype(np.float64)
        if params.noise_m:
            distance = distance + rng.normal(scale=params.noise_m, size=distance.shape)
        if params.floater_share:
            floating = rng.random(distance.shape) < params.floater_share
            distance[floating] *= rng.uniform(0.1, 0.9, size=int(floating.sum()))
        world = np.asarray(record.centre) + distance[:, None] * (rays[valid] @ np.asarray(record.world_from_pano).T)
        if image is not None:
            colour = image[::params.pixel_stride, ::params.pixel_stride][valid][:, ::-1]
        else:
            colour = np.full((len(world), 3), 128, np.uint8)
        yield world.astype(np.float32), colour.astype(np.uint8)
