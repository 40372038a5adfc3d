"""Pydantic v2 contracts shared by every stage, the runner and the bus (see docs/formats.md)."""

from roomflow.core.contracts.artifact import ArtifactRef, MediaType
from roomflow.core.contracts.cameras import CameraSet, CameraView
from roomflow.core.contracts.job import StageJob, StageResult
from roomflow.core.contracts.loading import dump_model, load_model, parse_model
from roomflow.core.contracts.scene import (
    Configuration,
    MonitorPoint,
    Occupant,
    Pose,
    ProceduralTable,
    Provenance,
    RoomShell,
    Scene,
    SceneObject,
    Tier,
    VentPatch,
)

__all__ = [
    "ArtifactRef", "MediaType", "CameraSet", "CameraView", "StageJob", "StageResult",
    "dump_model", "load_model", "parse_model", "Configuration", "MonitorPoint", "Occupant",
    "Pose", "ProceduralTable", "Provenance", "RoomShell", "Scene", "SceneObject", "Tier",
    "VentPatch",
]
