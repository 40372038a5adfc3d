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

from pydantic import BaseModel, ConfigDict, Field

CAPTURE_MANIFEST_NAME = "capture.json"


class FrameRecord(BaseModel):
    model_config = ConfigDict(extra="forbid")

    index: int = Field(ge=0)
    image: str = Field(description="path of the equirect image, e.g. frames/frame_0000.jpg")
    time_s: float | None = Field(default=None, description="time in the video, seconds")
    centre: tuple[float, float, float] | None = Field(default=None, description="truth: panorama centre, room frame, m")
    world_from_pano: list[list[float]] | None = Field(default=None, description="truth: 3x3 rotation")
    depth: str | None = Field(default=None, description="truth: path of the depth .npy")
    labels: str | None = Field(default=None, description="truth: path of the labels .npz")


class MarkerRecord(BaseModel):
    """An ArUco marker on a wall (truth), corners in OpenCV order (top-left, top-right, bottom-right, bottom-left)."""

    model_config = ConfigDict(extra="forbid")

    id: int
    size_m: float = Field(gt=0, description="printed edge length, metres")
    corners: list[tuple[float, float, float]] = Field(description="4 corners in the room frame, metres")


class CaptureManifest(BaseModel):
    model_config = ConfigDict(extra="forbid")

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
