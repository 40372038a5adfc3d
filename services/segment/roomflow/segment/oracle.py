"""Oracle segment backend: instance masks from a synthetic capture's truth labels, realistically corrupted.

For each view, the frame's equirect ``instance`` / ``category`` maps (truth/labels/*.npz) are
sampled with nearest interpolation through the view's camera-from-panorama rotation and K
(roomflow.core.geometry.equirect.equirect_to_pinhole), then the corruption model emulates a good real
segmenter: missed instances, boundaries moved by a few pixels, false-positive blobs and scores.
All randomness comes from one seeded generator per view (seed, view name), so results do not
depend on the order views are processed in.
"""

from __future__ import annotations

import zlib
from pathlib import Path

import cv2
import numpy as np
from pydantic import Field

from roomflow.core.contracts.capture import load_capture
from roomflow.core.contracts.cameras import CameraView
from roomflow.core.errors import InputError
from roomflow.core.geometry.equirect import equirect_to_pinhole
from roomflow.core.params import StageParams
from roomflow.segment.detections import Detection


class CorruptionParams(StageParams):
    """Errors of the emulated segmenter; the defaults resemble a good real one (SAM 3 class)."""

    miss_rate: float = Field(default=0.10, ge=0, le=1, description="probability an instance mask is missed in a view")
    boundary_px: int = Field(default=3, ge=0, le=50,
                             description="each mask is eroded or dilated by a uniform 0..boundary_px pixels (at 1200 px)")
    false_blobs_per_view: float = Field(default=0.3, ge=0,
                                        description="mean number of false-positive blobs per view and category (Poisson)")
    blob_radius_frac: tuple[float, float] = Field(default=(0.02, 0.06),
                                                  description="blob radius range, fraction of the image width")
    low_score_rate: float = Field(default=0.05, ge=0, le=1,
                                  description="probability a true mask gets a score below tau_conf (U(0.1, 0.5))")
    score_range: tuple[float, float] = Field(default=(0.5, 1.0), description="score range of confident masks")
    min_area_px: int = Field(default=16, ge=0, description="true masks smaller than this are not reported (px at 1200 px)")
    seed: int = 0


class OracleSegmenter:
    """Truth masks of a synthetic capture folder with the corruption model applied."""

    def __init__(self, capture_dir: Path, corruption: CorruptionParams) -> None:
        self.root = Path(capture_dir)
        self.manifest = load_capture(self.root, hint="pass the synthetic capture folder as the segment input 'capture'")
        self.frames = {frame.index: frame for frame in self.manifest.frames}
        self.corruption = corruption
        self._cached: tuple[int, np.ndarray, np.ndarray] | None = None

    def _frame_maps(self, frame_index: int) -> tuple[np.ndarray, np.ndarray]:
        if self._cached is not None and self._cached[0] == frame_index:
            return self._cached[1], self._cached[2]
        frame = self.frames.get(frame_index)
        if frame is None or frame.labels is None:
            raise InputError(f"oracle segmenter: capture has no truth labels for frame {frame_index}",
                             hint="the oracle backend needs a synthetic capture (roomflow synth)")
        with np.load(self.root / frame.labels) as archive:
            instance, category = archive["instance"], archive["category"]
        self._cached = (frame_index, instance, category)
        return instance, category

    def truth_view(self, view: CameraView) -> tuple[np.ndarray, np.ndarray]:
        """(H, W) int32 instance ids and uint8 category indices of the view, uncorrupted."""
        if view.frame_index is None or view.rotation_from_panorama is None:
            raise InputError(f"oracle segmenter: view {view.name} has no frame_index / rotation_from_panorama",
                             hint="use cameras from the rig (sfm backend 'oracle' or the rig's camera views)")
        instance, category = self._frame_maps(view.frame_index)
        rotation = np.asarray(view.rotation_from_panorama)
        # remap has no int32 nearest path: float32 holds ids exactly up to 2^24
        view_instance = equirect_to_pinhole(instance.astype(np.float32), rotation, view.K, view.width, view.height,
                                            nearest=True).astype(np.int32)
        view_category = equirect_to_pinhole(category, rotation, view.K, view.width, view.height, nearest=True)
        return view_instance, view_category

    def segment(self, view: CameraView, image: np.ndarray | None, categories: list[str]) -> list[Detection]:
        instance, category_map = self.truth_view(view)
        corruption = self.corruption
        rng = np.random.default_rng([corruption.seed, zlib.crc32(view.name.encode())])
        scale = view.width / 1200.0
        detections: list[Detection] = []
        for category in categories:
            if category not in self.manifest.categories:
                continue
            code = self.manifest.categories.index(category)
            for mask in _truth_masks(instance, category_map == code):
                if mask.sum() < corruption.min_area_px * scale ** 2 or rng.random() < corruption.miss_rate:
                    continue
                mask = _move_boundary(mask, rng, corruption.boundary_px * scale)
                low = rng.random() < corruption.low_score_rate
                score = rng.uniform(0.1, 0.5) if low else rng.uniform(*corruption.score_range)
                if mask.any():
                    detections.append(Detection(category, mask, float(score)))
            for _ in range(rng.poisson(corruption.false_blobs_per_view)):
                detections.append(Detection(category, _blob(view, rng, corruption), float(rng.uniform(0.1, 0.9))))
        return detections


def _truth_masks(instance: np.ndarray, in_category: np.ndarray) -> list[np.ndarray]:
    """One boolean mask per true instance of a category in a view.

    Objects carry instance ids; ceiling vents are scene patches, not objects, so their pixels have
    instance 0: each 8-connected region of such pixels is taken as one vent instance.
    """
    masks = [instance == object_id for object_id in np.unique(instance[in_category & (instance > 0)])]
    unlabelled = (in_category & (instance == 0)).astype(np.uint8)
    if unlabelled.any():
        count, regions = cv2.connectedComponents(unlabelled, connectivity=8)
        masks += [regions == region for region in range(1, count)]
    return masks


def _move_boundary(mask: np.ndarray, rng: np.random.Generator, max_px: float) -> np.ndarray:
    """Erode or dilate by a random whole number of pixels in [-max_px, max_px]."""
    step = int(round(rng.uniform(-max_px, max_px)))
    if step == 0:
        return mask
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * abs(step) + 1, 2 * abs(step) + 1))
    operation = cv2.dilate if step > 0 else cv2.erode
    return operation(mask.astype(np.uint8), kernel).astype(bool)


def _blob(view: CameraView, rng: np.random.Generator, corruption: CorruptionParams) -> np.ndarray:
    """A filled random ellipse somewhere in the view."""
    canvas = np.zeros((view.height, view.width), dtype=np.uint8)
    low, high = corruption.blob_radius_frac
    axes = tuple(int(max(1, rng.uniform(low, high) * view.width)) for _ in range(2))
    centre = (int(rng.integers(0, view.width)), int(rng.integers(0, view.height)))
    cv2.ellipse(canvas, centre, axes, float(rng.uniform(0, 180)), 0, 360, 1, -1)
    return canvas.astype(bool)
