"""frames.json: the sampled 360 frames the ingest stage keeps (the `frames` folder artifact).

Layout::

    frames.json          FramesManifest (this model)
    frames/frame_000120.jpg   equirect RGB frames (2:1, panorama frame of roomflow.core.geometry.equirect)

``index`` is the frame's SOURCE index: capture.json frames[].index for a capture folder, the
video frame number for a video, the position in name order for a plain folder of images.
"""

from __future__ import annotations

from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field

FRAMES_MANIFEST_NAME = "frames.json"


class KeptFrame(BaseModel):
    model_config = ConfigDict(extra="forbid")

    index: int = Field(ge=0, description="source frame index (capture.json index / video frame number)")
    image: str = Field(description="path relative to the frames folder, e.g. frames/frame_000120.jpg")
    sharpness: float = Field(ge=0, description="variance of the Laplacian of the grey frame (1024 px wide)")
    time_s: float | None = Field(default=None, description="time in the video, seconds")


class FramesManifest(BaseModel):
    model_config = ConfigDict(extra="forbid")

    source: str = Field(description="capture | video | images")
    width: int = Field(gt=0, description="equirect width, px")
    height: int = Field(gt=0, description="equirect height, px")
    source_frames: int = Field(ge=0, description="frames available in the source")
    frames: list[KeptFrame]


def load_frames_manifest(folder: Path) -> FramesManifest:
    """Read frames.json of a frames folder (InputError when missing or invalid)."""
    from roomflow.core.errors import InputError

    path = Path(folder) / FRAMES_MANIFEST_NAME
    if not path.is_file():
        raise InputError(f"{folder}: no {FRAMES_MANIFEST_NAME}", hint="give the `frames` output of the ingest stage")
    try:
        return FramesManifest.model_validate_json(path.read_text())
    except ValueError as error:
        raise InputError(f"{path}: invalid frames manifest: {error}") from None
