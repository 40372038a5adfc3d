"""Run one stage by name on local files, through the same path as every run (execute_job).

For benches, measurement scripts and chain tests that compose stages: they name a stage and
hand it files, never import another stage's code. Inputs are stored in a folder store under
``work`` (cached like any run), outputs are materialised under ``work/<stage>-outputs/``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from roomflow.core.contracts.artifact import ArtifactRef
from roomflow.core.contracts.job import StageJob, StageResult
from roomflow.core.errors import RoomflowError
from roomflow.core.execute import execute_job
from roomflow.core.store.base import ArtifactStore
from roomflow.core.store.folder import FolderStore


@dataclass
class LocalRun:
    """A finished stage: local output paths (file or folder), its figures and the full result."""

    outputs: dict[str, Path]
    refs: dict[str, ArtifactRef]
    figures: dict[str, Any]
    result: StageResult


def run_stage_locally(stage: str, inputs: dict[str, Path | ArtifactRef], params: dict[str, Any] | None,
                      work: Path, store: ArtifactStore | None = None, use_cache: bool = True,
                      materialize: bool = True) -> LocalRun:
    """Run stage ``stage`` on ``inputs`` (paths, or refs already in ``store``); RoomflowError if it fails."""
    work = Path(work)
    store = store or FolderStore(work / "store")
    refs: dict[str, ArtifactRef] = {}
    for name, value in inputs.items():
        if isinstance(value, ArtifactRef):
            refs[name] = value
        else:
            path = Path(value)
            refs[name] = store.put_tree(path, name=path.name) if path.is_dir() else store.put_file(path)
    job = StageJob(job_id=f"local-{stage}", run_id="local", stage=stage, inputs=refs, params=params or {})
    result = execute_job(job, store, work_root=work / "jobs", show_bar=False, use_cache=use_cache)
    if not result.ok:
        raise RoomflowError(f"stage {stage} failed: {result.error}")
    outputs: dict[str, Path] = {}
    if materialize:
        out = work / f"{stage}-outputs"
        for name, ref in result.outputs.items():
            target = out / (name if ref.is_tree else f"{name}{Path(ref.name or '').suffix}")
            if not target.exists():
                store.materialize(ref, target)
            outputs[name] = target
    return LocalRun(outputs=outputs, refs=dict(result.outputs), figures=dict(result.figures), result=result)
