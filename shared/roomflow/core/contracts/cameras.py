"""Camera set: the pinhole views every stage after sfm works with.

Axis convention (OpenCV / COLMAP): camera x right, y down, z forward (viewing direction).
``rotation`` R and ``translation`` t are WORLD-TO-CAMERA: X_cam = R @ X_world + t, so the camera
centre in the world is C = -R^T t. Pixel (u, v) of a camera point: u = fx*x/z + cx, v = fy*y/z + cy,
with the centre of the top-left pixel at (0.5, 0.5).

The world frame is named by ``CameraSet.frame``: "sfm" (COLMAP's arbitrary similarity frame) or
"room" (levelled, Manhattan-aligned, metric: see roomflow.core.contracts.scene).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from roomflow.core.contracts.paths import path_problem


class CameraView(BaseModel):
    """One pinhole view. Images are stored next to the camera set (a TREE artifact) by ``image``."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    name: str = Field(min_length=1, description="unique view name, e.g. 'frame0003_v5'")
    image: str = Field(description="image path relative to the images tree, e.g. 'frame0003_v5.jpg'")
    width: int = Field(gt=0)
    height: int = Field(gt=0)
    fx: float = Field(gt=0)
    fy: float = Field(gt=0)
    cx: float
    cy: float
    rotation: list[list[float]] = Field(description="3x3 world-to-camera rotation, row-major")
    translation: tuple[float, float, float] = Field(description="world-to-camera translation t")
    frame_index: int | None = Field(default=None, description="index of the source 360 frame")
    rotation_from_panorama: list[list[float]] | None = Field(
        default=None, description="3x3 camera-from-panorama rotation of this virtual view (rig)")

    @field_validator("image")
    @classmethod
    def _relative(cls, value: str) -> str:
        if (problem := path_problem(value)) is not None:
            raise ValueError(f"image path {problem}: give a path relative to the images tree")
        return value

    @field_validator("rotation", "rotation_from_panorama")
    @classmethod
    def _three_by_three(cls, value: list[list[float]] | None) -> list[list[float]] | None:
        if value is None:
            return value
        if len(value) != 3 or any(len(row) != 3 for row in value):
            raise ValueError("must be a 3x3 matrix")
        matrix = np.asarray(value, dtype=float)
        if not np.allclose(matrix @ matrix.T, np.eye(3), atol=1e-4):
            raise ValueError("must be a rotation (orthonormal rows)")
        return value

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])

    @property
    def R(self) -> np.ndarray:
        return np.asarray(self.rotation, dtype=float)

    @property
    def t(self) -> np.ndarray:
        return np.asarray(self.translation, dtype=float)

    @property
    def centre(self) -> np.ndarray:
        """Camera centre in the world frame."""
        return -self.R.T @ self.t

    def project(self, points_world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Project (N,3) world points -> ((N,2) pixel coords, (N,) depth along z; <=0 is behind)."""
        cam = points_world @ self.R.T + self.t
        depth = cam[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.stack([self.fx * cam[:, 0] / depth + self.cx, self.fy * cam[:, 1] / depth + self.cy], axis=1)
        return uv, depth


class CameraSet(BaseModel):
    """All views of a capture in one frame."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    frame: Literal["sfm", "room"] = "room"
    views: list[CameraView]
    room_from_sfm: list[list[float]] | None = Field(
        default=None, description="4x4 similarity (scale*R | t) taking sfm coordinates to room metres")
    stats: dict[str, float | int | str] = Field(default_factory=dict, description="registration stats")

    @field_validator("views")
    @classmethod
    def _unique(cls, views: list[CameraView]) -> list[CameraView]:
        names = [v.name for v in views]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"duplicate view names: {duplicates[:5]}")
        if not views:
            raise ValueError("a camera set needs at least one view")
        return views

    def view(self, name: str) -> CameraView:
        for view in self.views:
            if view.name == name:
                return view
        raise KeyError(name)
