"""Apply a 4x4 similarity (scale*R | t) to camera sets and points."""

from __future__ import annotations

import numpy as np

from roomflow.core.contracts.cameras import CameraSet


def decompose(transform: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """(scale, rotation, translation) of a similarity transform."""
    transform = np.asarray(transform, float)
    scale = float(np.cbrt(np.linalg.det(transform[:3, :3])))
    return scale, transform[:3, :3] / scale, transform[:3, 3]


def transform_points(points: np.ndarray, transform: np.ndarray) -> np.ndarray:
    scale, rotation, translation = decompose(transform)
    return scale * np.asarray(points, float) @ rotation.T + translation


def transform_cameras(cameras: CameraSet, transform: np.ndarray, frame: str = "room") -> CameraSet:
    """Cameras in the frame X' = s R X + t: R_cw' = R_cw R^T, t' = s t_cw - R_cw' t (units scale by s)."""
    scale, rotation, translation = decompose(transform)
    views = []
    for view in cameras.views:
        new_rotation = view.R @ rotation.T
        new_translation = scale * view.t - new_rotation @ translation
        views.append(view.model_copy(update={"rotation": new_rotation.tolist(),
                                             "translation": tuple(new_translation.tolist())}))
    return CameraSet(frame=frame, views=views, room_from_sfm=np.asarray(transform).tolist(), stats=cameras.stats)
