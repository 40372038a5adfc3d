"""The sfm `oracle` backend: the TRUE cameras of a synthetic capture (no COLMAP)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from roomflow.core.contracts.cameras import CameraSet
from roomflow.core.contracts.capture import CaptureManifest
from roomflow.core.errors import InputError
from roomflow.core.geometry.equirect import equirect_rays
from roomflow.core.geometry.rig import RigParams, truth_camera_set


def oracle_cameras(capture: CaptureManifest, capture_dir: Path, frame_indices: list[int], rig: RigParams,
                   sparse_points: int, seed: int = 0) -> tuple[CameraSet, np.ndarray, np.ndarray]:
    """Truth camera set of the kept frames + points sampled from the truth depth maps (room frame)."""
    records = {f.index: f for f in capture.frames}
    missing = [i for i in frame_indices if i not in records or records[i].centre is None]
    if missing:
        raise InputError(f"the capture has no truth pose for frames {missing[:5]}",
                         hint="backend 'oracle' works on synthetic captures only")
    poses = [(i, np.asarray(records[i].world_from_pano), np.asarray(records[i].centre)) for i in frame_indices]
    cameras = truth_camera_set(poses, rig)
    rng = np.random.default_rng(seed)
    points, colors = [], []
    per_frame = max(1, sparse_points // len(frame_indices))
    for index in frame_indices:
        record = records[index]
        if record.depth is None:
            continue
        depth = np.load(capture_dir / record.depth)
        image = cv2.imread(str(capture_dir / record.image), cv2.IMREAD_COLOR)
        flat = np.flatnonzero(depth.ravel() > 0)
        chosen = rng.choice(flat, size=min(per_frame, len(flat)), replace=False)
        rays = equirect_rays(depth.shape[1], depth.shape[0]).reshape(-1, 3)[chosen]
        world = np.asarray(record.centre) + depth.ravel()[chosen, None] * rays @ np.asarray(record.world_from_pano).T
        points.append(world)
        colors.append(image.reshape(-1, 3)[chosen, ::-1] if image is not None and image.shape[:2] == depth.shape
                      else np.full((len(chosen), 3), 128, np.uint8))
    if not points:
        return cameras, np.zeros((0, 3)), np.zeros((0, 3), np.uint8)
    return cameras, np.concatenate(points), np.concatenate(colors).astype(np.uint8)
