"""What every segment backend returns, and how detections become a mask set (roomflow.core.formats.masks)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from roomflow.core.contracts.cameras import CameraView
from roomflow.core.formats.masks import ViewMasks, write_view_masks


@dataclass
class Detection:
    """One instance mask of one category in one view: boolean (H, W) and a confidence in 0..1."""

    category: str
    mask: np.ndarray
    score: float


class Segmenter(Protocol):
    """A backend: instance masks of the given categories in one view (image may be None for oracle)."""

    def segment(self, view: CameraView, image: np.ndarray | None, categories: list[str]) -> list[Detection]: ...


def write_detections(directory: Path, view: CameraView, detections: list[Detection], categories: list[str],
                     tau_conf: float) -> ViewMasks:
    """Keep detections with score >= tau_conf and write the view's label images.

    Per category, masks are painted in ascending score order so the higher-scoring mask owns an
    overlapped pixel; label k is the k-th kept mask (its score is ``scores[category][k-1]``).
    A kept mask fully covered by higher-scoring ones keeps its label number but owns no pixel.
    """
    labels_by_category: dict[str, np.ndarray] = {}
    scores: dict[str, list[float]] = {}
    for category in categories:
        kept = [d for d in detections if d.category == category and d.score >= tau_conf]
        if not kept:
            continue
        kept.sort(key=lambda d: d.score)
        label_image = np.zeros((view.height, view.width), dtype=np.uint16)
        for number, detection in enumerate(kept, start=1):
            if detection.mask.shape != label_image.shape:
                raise ValueError(f"mask of {category} in {view.name} is {detection.mask.shape}, "
                                 f"view is {label_image.shape}")
            label_image[detection.mask] = number
        labels_by_category[category] = label_image
        scores[category] = [round(float(d.score), 4) for d in kept]
    write_view_masks(directory, view.name, labels_by_category)
    return ViewMasks(width=view.width, height=view.height, scores=scores)
