"""RunSummary: per step what ran, cached or not, its seconds and figures (report.json's core)."""

from __future__ import annotations

from pathlib import Path

from pydantic import BaseModel, Field

from roomflow.core.runner import RunManifest, StageFailed
from roomflow.core.runs.config import RunConfig


class StageSummary(BaseModel):
    step: str
    stage: str
    backend: str | None = None
    ok: bool
    cached: bool
    wall_seconds: float
    original_seconds: float | None = Field(default=None, description="cached: the seconds the stage took when it ran")
    figures: dict = Field(default_factory=dict)
    error: str | None = None


class RunSummary(BaseModel):
    capture: str
    out: str
    run_id: str
    stages: list[StageSummary]
    total_seconds: float
    failed_step: str | None = None
    error: str | None = None


def summarise(manifest: RunManifest | None, spec, config: RunConfig, capture: Path, out: Path,
              total: float, failure: StageFailed | None) -> RunSummary:
    stages = []
    for record in (manifest.steps if manifest else []):
        result = record.result
        stages.append(StageSummary(step=record.step, stage=record.stage, backend=record.job.params.get("backend"),
                                   ok=result.ok, cached=result.cached, wall_seconds=result.wall_seconds,
                                   original_seconds=result.original_wall_seconds,
                                   figures=result.figures, error=result.error))
    failed = next((s.step for s in stages if not s.ok), None)
    return RunSummary(capture=str(capture), out=str(out), run_id=manifest.run_id if manifest else "",
                      stages=stages, total_seconds=total, failed_step=failed,
                      error=failure.message if failure else None)
