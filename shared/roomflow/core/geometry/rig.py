"""The virtual camera rig: each 360 frame -> N overlapping pinhole views sharing its centre.

Default (METHOD.md step 2): 8 views of 1200 x 1200 px covering the sphere: two rings of four at
pitch -35 and +35 degrees (the upper ring offset by 45 degrees of yaw), 100-degree field of view.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from pydantic import Field

from roomflow.core.contracts.cameras import CameraSet, CameraView
from roomflow.core.errors import InputError
from roomflow.core.geometry.equirect import equirect_to_pinhole, pinhole_intrinsics, pinhole_maps, virtual_rotations
from roomflow.core.params import StageParams


class RigParams(StageParams):
    views_per_ring: int = Field(default=4, ge=1, le=16)
    ring_pitches_deg: tuple[float, ...] = Field(default=(-35.0, 35.0), description="pitch of each ring, + up")
    fov_deg: float = Field(default=100.0, gt=10, lt=170, description="full field of view of each square view")
    size_px: int = Field(default=1200, ge=32, le=4096, description="width = height of each view, pixels")

    def rotations(self) -> list[np.ndarray]:
        """camera-from-panorama rotation of each view, in view order."""
        return virtual_rotations(self.views_per_ring, self.ring_pitches_deg)

    def intrinsics(self) -> np.ndarray:
        return pinhole_intrinsics(self.size_px, self.fov_deg)


def view_name(frame_index: int, view_index: int) -> str:
    return f"frame{frame_index:04d}_v{view_index}"


def cut_frame(image: np.ndarray, rig: RigParams, nearest: bool = False) -> list[np.ndarray]:
    """The rig's pinhole images of one equirect image (nearest for label maps)."""
    K = rig.intrinsics()
    return [equirect_to_pinhole(image, R, K, rig.size_px, rig.size_px, nearest=nearest) for R in rig.rotations()]


def rig_camera_views(frame_index: int, world_from_pano: np.ndarray, centre: np.ndarray, rig: RigParams,
                     image_suffix: str = ".jpg") -> list[CameraView]:
    """CameraViews of one frame given the panorama pose (room frame): R_cw = R_cam_pano @ R_world_pano^T."""
    K = rig.intrinsics()
    views = []
    for view_index, cam_from_pano in enumerate(rig.rotations()):
        rotation = cam_from_pano @ np.asarray(world_from_pano).T
        translation = -rotation @ np.asarray(centre, dtype=float)
        name = view_name(frame_index, view_index)
        views.append(CameraView(name=name, image=name + image_suffix, width=rig.size_px, height=rig.size_px,
                                fx=K[0, 0], fy=K[1, 1], cx=K[0, 2], cy=K[1, 2], rotation=rotation.tolist(),
                                translation=tuple(translation), frame_index=frame_index,
                                rotation_from_panorama=cam_from_pano.tolist()))
    return views


def write_rig_views(frames: list[tuple[int, Path]], rig: RigParams, out_dir: Path, quality: int = 95,
                    track=lambda items, **_: items) -> list[tuple[int, int, Path]]:
    """Cut every equirect frame into the rig's views: ``out_dir/<view name>.jpg`` (JPEG ``quality``).

    The one rig view cutter (sfm writes its views with it). The remap tables are built once per
    equirect size. Returns (frame index, view index, path) per view, in frame then view order.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    K = rig.intrinsics()
    maps: tuple[tuple[int, ...], list[tuple[np.ndarray, np.ndarray]]] | None = None
    written = []
    for frame_index, path in track(frames, desc="cut views"):
        image = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if image is None:
            raise InputError(f"cannot read frame image {path}", hint="frames must be JPEG or PNG equirect images")
        if maps is None or maps[0] != image.shape[:2]:
            maps = (image.shape[:2], [pinhole_maps(R, K, rig.size_px, rig.size_px, image.shape[1], image.shape[0])
                                      for R in rig.rotations()])
        for view_index, (map_x, map_y) in enumerate(maps[1]):
            view = cv2.remap(image, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)
            target = out_dir / f"{view_name(frame_index, view_index)}.jpg"
            cv2.imwrite(str(target), view, [cv2.IMWRITE_JPEG_QUALITY, quality])
            written.append((frame_index, view_index, target))
    return written


def truth_camera_set(frame_poses: list[tuple[int, np.ndarray, np.ndarray]], rig: RigParams) -> CameraSet:
    """Camera set from true panorama poses [(frame index, world_from_pano 3x3, centre)] (oracle path)."""
    views = []
    for frame_index, world_from_pano, centre in frame_poses:
        views.extend(rig_camera_views(frame_index, world_from_pano, centre, rig))
    return CameraSet(frame="room", views=views, stats={"source": "truth"})
