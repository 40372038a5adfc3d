"""Per-view instance masks with scores, compact: one compressed ``.npz`` per view + one index.

A mask set is a directory (stored as a TREE artifact)::

    index.json            MaskIndex: per view, per category, the score of each instance label
    <view name>.npz       one uint16 label image (H x W) per category, key = category name;
                          0 = background, k = the k-th instance of that category in this view

Where two masks of one category overlap, the higher-scoring one owns the pixel. Lifting only
needs "is this pixel inside any kept mask of the category", the index keeps the scores.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from roomflow.core.errors import InputError

MASK_INDEX_NAME = "index.json"


class ViewMasks(BaseModel):
    model_config = ConfigDict(extra="forbid")

    width: int = Field(gt=0)
    height: int = Field(gt=0)
    scores: dict[str, list[float]] = Field(default_factory=dict,
                                           description="category -> score of label 1, 2, ... in this view")


class MaskIndex(BaseModel):
    model_config = ConfigDict(extra="forbid")

    categories: list[str]
    backend: str = Field(description="segment backend that made the masks: sam3 | onnx | oracle")
    score_threshold: float = 0.5
    views: dict[str, ViewMasks] = Field(description="view name (as in the camera set) -> its masks")


def write_view_masks(directory: Path, view_name: str, labels_by_category: dict[str, np.ndarray]) -> Path:
    """Write one view's label images (uint16) compressed; returns the file path."""
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{view_name}.npz"
    arrays = {category: np.asarray(labels, dtype=np.uint16) for category, labels in labels_by_category.items()}
    temporary = directory / f".{view_name}.tmp.npz"
    np.savez_compressed(temporary, **arrays)
    temporary.replace(path)
    return path


def write_index(directory: Path, index: MaskIndex) -> Path:
    path = directory / MASK_INDEX_NAME
    path.write_text(index.model_dump_json(indent=1))
    return path


def read_index(directory: Path) -> MaskIndex:
    from roomflow.core.contracts.loading import load_model

    return load_model(MaskIndex, Path(directory) / MASK_INDEX_NAME)


def read_view_labels(directory: Path, view_name: str, category: str) -> np.ndarray:
    """uint16 (H, W) label image of one category in one view (zeros if the category has none)."""
    path = Path(directory) / f"{view_name}.npz"
    if not path.exists():
        raise InputError(f"mask set {directory} has no masks for view {view_name!r}",
                         hint="segment the same camera set the lift stage is given")
    with np.load(path) as archive:
        if category in archive:
            return archive[category]
        index = json.loads((Path(directory) / MASK_INDEX_NAME).read_text())
        view = index["views"][view_name]
        return np.zeros((view["height"], view["width"]), dtype=np.uint16)
