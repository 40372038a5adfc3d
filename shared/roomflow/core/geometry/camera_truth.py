"""Accuracy against synthetic truth: similarity (Umeyama) fit of camera centres, scale error."""

from __future__ import annotations

import numpy as np

from roomflow.core.contracts.cameras import CameraSet
from roomflow.core.contracts.capture import CaptureManifest


def umeyama(source: np.ndarray, target: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Similarity (s, R, t) minimising |target - (s R source + t)|^2 over (N,3) point pairs (Umeyama 1991)."""
    source, target = np.asarray(source, float), np.asarray(target, float)
    mean_s, mean_t = source.mean(axis=0), target.mean(axis=0)
    a, b = source - mean_s, target - mean_t
    covariance = b.T @ a / len(source)
    u, d, vt = np.linalg.svd(covariance)
    sign = np.eye(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        sign[2, 2] = -1
    rotation = u @ sign @ vt
    variance = (a ** 2).sum() / len(source)
    scale = float(np.trace(np.diag(d) @ sign) / variance) if variance > 0 else 1.0
    return scale, rotation, mean_t - scale * rotation @ mean_s


def frame_centres(cameras: CameraSet) -> dict[int, np.ndarray]:
    """frame index -> mean centre of its views (the panorama centre)."""
    by_frame: dict[int, list[np.ndarray]] = {}
    for view in cameras.views:
        if view.frame_index is not None:
            by_frame.setdefault(view.frame_index, []).append(view.centre)
    return {index: np.mean(centres, axis=0) for index, centres in by_frame.items()}


def truth_centres(manifest: CaptureManifest) -> dict[int, np.ndarray]:
    return {f.index: np.asarray(f.centre, float) for f in manifest.frames if f.centre is not None}


def fit_to_truth(cameras: CameraSet, manifest: CaptureManifest) -> dict | None:
    """Camera-centre accuracy of a room-frame camera set against the capture's truth.

    Returns the similarity (truth_from_estimate 4x4), centre errors after it (m), the raw centre
    errors in the room frame (no fit: tests levelling/origin/scale), and the scale error of the
    metric frame (fit scale - 1). None without >= 3 frames with truth."""
    estimated, truth = frame_centres(cameras), truth_centres(manifest)
    common = sorted(set(estimated) & set(truth))
    if len(common) < 3:
        return None
    source = np.array([estimated[i] for i in common])
    target = np.array([truth[i] for i in common])
    scale, rotation, translation = umeyama(source, target)
    errors = np.linalg.norm(target - (scale * source @ rotation.T + translation), axis=1)
    raw = np.linalg.norm(target - source, axis=1)
    transform = np.eye(4)
    transform[:3, :3], transform[:3, 3] = scale * rotation, translation
    angle = float(np.degrees(np.arccos(np.clip((np.trace(rotation) - 1) / 2, -1, 1))))
    return {"frames_compared": len(common), "centre_error_mean_m": float(errors.mean()),
            "centre_error_median_m": float(np.median(errors)), "centre_error_max_m": float(errors.max()),
            "centre_error_raw_median_m": float(np.median(raw)), "fit_scale": scale,
            "scale_error": abs(scale - 1.0), "fit_rotation_deg": angle,
            "fit_translation_m": float(np.linalg.norm(translation)), "truth_from_estimate": transform.tolist()}
