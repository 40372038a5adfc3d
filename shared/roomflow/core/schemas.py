"""JSON Schemas of the wire and file contracts, written to proto/ (kept in sync by a test)."""

from __future__ import annotations

import json
from pathlib import Path

from pydantic import BaseModel

from roomflow.core.contracts import ArtifactRef, CameraSet, Scene, StageJob, StageResult
from roomflow.core.formats.masks import MaskIndex
from roomflow.core.runner import PipelineSpec, RunManifest

SCHEMA_MODELS: dict[str, type[BaseModel]] = {
    "artifact_ref": ArtifactRef,
    "stage_job": StageJob,
    "stage_result": StageResult,
    "scene": Scene,
    "camera_set": CameraSet,
    "mask_index": MaskIndex,
    "pipeline_spec": PipelineSpec,
    "run_manifest": RunManifest,
}


def schema_documents() -> dict[str, str]:
    """File name -> JSON text of every schema (stable formatting)."""
    documents = {}
    for name, model in SCHEMA_MODELS.items():
        schema = model.model_json_schema()
        schema["$id"] = f"https://roomflow.dev/proto/{name}.schema.json"
        documents[f"{name}.schema.json"] = json.dumps(schema, indent=2, sort_keys=True) + "\n"
    return documents


def write_schemas(folder: Path) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for file_name, text in schema_documents().items():
        path = folder / file_name
        path.write_text(text)
        written.append(path)
    return written
