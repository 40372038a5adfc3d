"""Dense views larger than SfM's: re-cut each posed view from its equirect frame at another size.

SfM registers small views fast; the dense step wants more pixels. A view keeps its pose (world to
camera rotation and translation) and its panorama-to-camera rotation; only its size and intrinsics
change, scaled by ``size / width`` (CameraView pixel centres are at +0.5, so scaling fx, fy, cx, cy
is exact). The cutter is roomflow.core.geometry.equirect.pinhole_maps, the one sfm's views come from.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np

from roomflow.core.contracts.cameras import CameraSet, CameraView
from roomflow.core.contracts.frames import load_frames_manifest
from roomflow.core.errors import InputError
from roomflow.core.geometry.equirect import pinhole_maps


def scaled_view(view: CameraView, size_px: int) -> CameraView:
    """The view at ``size_px`` x ``size_px`` (square views only), same pose, intrinsics scaled."""
    if view.width != view.height:
        raise InputError(f"view {view.name} is {view.width}x{view.height}: only square rig views can be re-cut",
                         hint="leave nerf view_size_px unset")
    scale = size_px / view.width
    return view.model_copy(update={"width": size_px, "height": size_px, "fx": view.fx * scale,
                                   "fy": view.fy * scale, "cx": view.cx * scale, "cy": view.cy * scale})


def native_size_px(cameras: CameraSet, equirect_width: int) -> int:
    """The largest square view size whose focal length (px per radian at the centre) does not exceed the
    equirect's own, ``equirect_width`` / 2 pi: larger views only interpolate pixels the frame does not have."""
    view = cameras.views[0]
    return int(view.width * (equirect_width / (2 * np.pi)) / view.fx)


def recut_views(cameras: CameraSet, frames_dir: Path, size_px: int, out_dir: Path, quality: int = 95,
                track: Callable = lambda items, **_: items) -> CameraSet:
    """Cut every view of ``cameras`` at ``size_px`` from the ingest frames in ``frames_dir`` into
    ``out_dir/<view image>``; returns the camera set of the new views (same frame and poses)."""
    manifest = load_frames_manifest(frames_dir)
    frame_paths = {f.index: Path(frames_dir) / f.image for f in manifest.frames}
    missing = sorted({v.frame_index for v in cameras.views if v.frame_index not in frame_paths}, key=str)
    if missing or any(v.rotation_from_panorama is None for v in cameras.views):
        raise InputError(f"nerf: cannot re-cut views at {size_px} px: frames {missing[:5]} are not in {frames_dir} "
                         "or a view has no rotation_from_panorama",
                         hint="pass the ingest frames the cameras were posed from, or leave view_size_px unset")
    out_dir.mkdir(parents=True, exist_ok=True)
    by_frame: dict[int, list[CameraView]] = {}
    for view in cameras.views:
        by_frame.setdefault(view.frame_index, []).append(view)
    views = []
    maps: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
    for frame_index in track(sorted(by_frame), desc="dense views"):
        image = cv2.imread(str(frame_paths[frame_index]), cv2.IMREAD_COLOR)
        if image is None:
            raise InputError(f"cannot read frame image {frame_paths[frame_index]}", hint="re-run ingest")
        for view in by_frame[frame_index]:
            new = scaled_view(view, size_px)
            rotation = np.asarray(view.rotation_from_panorama)
            key = (image.shape[:2], rotation.round(9).tobytes(), new.fx, new.cx, new.cy)
            if key not in maps:
                maps[key] = pinhole_maps(rotation, new.K, size_px, size_px, image.shape[1], image.shape[0])
            cut = cv2.remap(image, *maps[key], cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)
            target = out_dir / new.image
            target.parent.mkdir(parents=True, exist_ok=True)
            cv2.imwrite(str(target), cut, [cv2.IMWRITE_JPEG_QUALITY, quality])
            views.append(new)
    return cameras.model_copy(update={"views": views})
