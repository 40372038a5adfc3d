"""ArtifactRef: a name for stored bytes (content addressed) and the media types we use."""

from __future__ import annotations

import re
from enum import StrEnum

from pydantic import BaseModel, ConfigDict, Field, field_validator

from roomflow.core.contracts.paths import name_problem

SHA256_PATTERN = re.compile(r"^[0-9a-f]{64}$")


class MediaType(StrEnum):
    """Media types of roomflow artifacts (docs/formats.md describes each)."""

    JSON = "application/json"
    SCENE = "application/vnd.roomflow.scene+json"
    CAMERAS = "application/vnd.roomflow.cameras+json"
    CLOUD = "application/vnd.roomflow.cloud+npy"  # structured float32 xyz + uint8 rgb
    NPY = "application/x-npy"
    TREE = "application/vnd.roomflow.tree+json"  # a directory: manifest of member refs
    MP4 = "video/mp4"
    PNG = "image/png"
    JPEG = "image/jpeg"
    STL = "model/stl"
    PLY = "application/x-ply"
    HTML = "text/html"
    CSV = "text/csv"
    TEXT = "text/plain"
    TAR = "application/x-tar"
    BINARY = "application/octet-stream"


class ArtifactRef(BaseModel):
    """Names stored bytes. ``uri`` is ``<store-scheme>://.../<sha256>``; equal bytes -> equal sha256.

    A directory is stored as a TREE artifact: a JSON manifest mapping relative paths to the
    ArtifactRefs of its files (like a git tree), itself content addressed.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    uri: str = Field(description="Where the bytes live, e.g. file:///data/objects/ab/abcd... or s3://bucket/objects/ab/abcd...")
    sha256: str = Field(description="Hex SHA-256 of the bytes (of the manifest for a tree)")
    size: int = Field(ge=0, description="Size in bytes (total of members for a tree)")
    media_type: str = Field(default=MediaType.BINARY, description="IANA-style media type, see MediaType")
    name: str | None = Field(default=None, description="Original file name, for people and for materialising")

    @field_validator("sha256")
    @classmethod
    def _check_sha(cls, value: str) -> str:
        if not SHA256_PATTERN.match(value):
            raise ValueError("must be 64 lowercase hex characters (a SHA-256 digest)")
        return value

    @field_validator("name")
    @classmethod
    def _check_name(cls, value: str | None) -> str | None:
        """The name becomes a file name when materialised: one safe name, never a path."""
        if value is not None and (problem := name_problem(value)) is not None:
            raise ValueError(f"file name {problem}")
        return value

    @property
    def is_tree(self) -> bool:
        return self.media_type == MediaType.TREE
