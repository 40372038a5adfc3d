"""A capture folder: 360 frames (+ video) and, for synthetic captures, their ground truth.

Layout (stored as one TREE artifact, every path relative to the capture root)::

    capture.json              CaptureManifest (this model)
    video.mp4                 the 360 video (equirect frames at ``fps``), optional
    frames/frame_0000.jpg     equirectangular RGB frames, 2:1 (panorama frame: roomflow.core.geometry.equirect)
    truth/scene.json          synthetic only: the true Scene (room frame)
    truth/depth/frame_0000.npy   float32 (H, W): distance in metres along each pixel's ray (0 = no hit)
    truth/labels/frame_0000.npz  'instance' int32 (H, W): 0 = structure/background, k = objects[k-1]
                                 of truth/scene.json (occupants follow objects: k = len(objects)+j+1);
                                 'category' uint8 (H, W): index into CaptureManifest.categories

Frame poses (synthetic truth) give the panorama centre in the room frame and the 3x3
world-from-panorama rotation, so a ray d_pano of pixel (u, v) points along R_world_from_pano @ d_pano.
"""

from __future__ import annotations

import json
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from roomflow.core.contracts.loading import describe_validation_error
from roomflow.core.contracts.paths import path_problem
from roomflow.core.errors import InputError

CAPTURE_MANIFEST_NAME = "capture.json"
#: file suffixes of the 360 videos a capture may be (ingest reads them, `roomflow run` accepts them)
VIDEO_SUFFIXES = frozenset({".mp4", ".mov", ".mkv", ".avi", ".m4v", ".webm"})
#: file suffixes of equirect frame images
IMAGE_SUFFIXES = frozenset({".jpg", ".jpeg", ".png"})

#: every capture model: unknown keys refused, every float finite
_CONFIG = ConfigDict(extra="forbid", allow_inf_nan=False)


def _inside_capture(value: str | None) -> str | None:
    """A path of the capture's own files: relative and inside the capture folder."""
    if value is not None and (problem := path_problem(value)) is not None:
        raise ValueError(f"path {problem}: give a path relative to the capture folder")
    return value


class FrameRecord(BaseModel):
    model_config = _CONFIG

    index: int = Field(ge=0)
    image: str = Field(description="path of the equirect image, e.g. frames/frame_0000.jpg")
    time_s: float | None = Field(default=None, description="time in the video, seconds")
    centre: tuple[float, float, float] | None = Field(default=None, description="truth: panorama centre, room frame, m")
    world_from_pano: list[list[float]] | None = Field(default=None, description="truth: 3x3 rotation")
    depth: str | None = Field(default=None, description="truth: path of the depth .npy")
    labels: str | None = Field(default=None, description="truth: path of the labels .npz")

    _paths = field_validator("image", "depth", "labels")(_inside_capture)


class MarkerRecord(BaseModel):
    """An ArUco marker on a wall (truth), corners in OpenCV order (top-left, top-right, bottom-right, bottom-left)."""

    model_config = _CONFIG

    id: int
    size_m: float = Field(gt=0, description="printed edge length, metres")
    corners: list[tuple[float, float, float]] = Field(description="4 corners in the room frame, metres")


class CaptureManifest(BaseModel):
    model_config = _CONFIG

    kind: str = Field(default="synthetic", description="synthetic | video | frames")
    preset: str | None = None
    seed: int | None = None
    width: int = Field(gt=0, description="equirect width, px (= 2 x height)")
    height: int = Field(gt=0)
    fps: float = Field(default=30.0, gt=0)
    video: str | None = Field(default="video.mp4")
    frames: list[FrameRecord]
    categories: list[str] = Field(default_factory=lambda: ["background", "chair", "table", "vent", "person", "wall", "floor", "ceiling", "door", "window", "marker"])
    aruco_dictionary: str = Field(default="DICT_4X4_50", description="cv2.aruco dictionary name")
    markers: list[MarkerRecord] = Field(default_factory=list)
    truth_scene: str | None = Field(default="truth/scene.json")
    room_height_m: float | None = Field(default=None, description="measured room height given with the capture")

    _paths = field_validator("video", "truth_scene")(_inside_capture)


def load_capture(folder: Path | str | None, *, required: bool = True, hint: str | None = None) -> CaptureManifest | None:
    """The manifest of capture folder ``folder`` (or of a capture.json path).

    Raises a one-line InputError naming the file and the field (``DIR/capture.json: frames[3].time_s:
    ...``, ``no capture.json in DIR``, ``DIR/capture.json: not JSON at line N ...``). With
    ``required=False`` a missing folder or manifest gives None instead.
    """
    if folder is None:
        if required:
            raise InputError("no capture folder given", hint=hint or "pass the capture folder")
        return None
    folder = Path(folder)
    path = folder if folder.name == CAPTURE_MANIFEST_NAME and folder.is_file() else folder / CAPTURE_MANIFEST_NAME
    if not path.is_file():
        if not required:
            return None
        raise InputError(f"no {CAPTURE_MANIFEST_NAME} in {folder}",
                         hint=hint or "give a capture folder (a `roomflow synth` output or an ingest capture)")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise InputError(f"{path}: not JSON at line {error.lineno} column {error.colno}: {error.msg}",
                         hint="fix the JSON syntax") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: not JSON (not UTF-8 text)", hint="capture.json must be a JSON text file") from None
    try:
        return CaptureManifest.model_validate(data)
    except ValidationError as error:
        problems = describe_validation_error(error, str(path)).splitlines()
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise InputError(problems[0] + more, hint=f"correct the named field in {path}") from None
