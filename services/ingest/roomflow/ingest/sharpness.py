"""Frame sharpness and the choice of frames to keep."""

from __future__ import annotations

import cv2
import numpy as np

SHARPNESS_WIDTH = 1024  # frames are scored at this width so scores compare across resolutions


def sharpness(image: np.ndarray) -> float:
    """Variance of the Laplacian of the grey image resized to SHARPNESS_WIDTH px wide (higher = sharper)."""
    grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    if grey.shape[1] != SHARPNESS_WIDTH:
        scale = SHARPNESS_WIDTH / grey.shape[1]
        grey = cv2.resize(grey, (SHARPNESS_WIDTH, max(1, round(grey.shape[0] * scale))), interpolation=cv2.INTER_AREA)
    return float(cv2.Laplacian(grey, cv2.CV_64F).var())


def sample_windows(count: int, step: int, window: int) -> list[list[int]]:
    """Candidate positions (0..count-1) for each kept frame: a window of ``window`` positions centred on
    every ``step``-th position (windows never overlap)."""
    if count <= 0:
        return []
    window = max(1, min(window, step))
    half = window // 2
    windows = []
    for centre in range(0, count, step):
        lo, hi = max(0, centre - half), min(count, centre - half + window)
        windows.append(list(range(lo, hi)))
    return windows


def pick_sharpest(scores: dict[int, float], windows: list[list[int]], min_relative: float) -> list[int]:
    """The sharpest position of each window, dropping those below ``min_relative`` x the median pick."""
    picks = [max(window, key=lambda position: scores[position]) for window in windows if window]
    if not picks:
        return []
    median = float(np.median([scores[p] for p in picks]))
    return [p for p in picks if scores[p] >= min_relative * median]
