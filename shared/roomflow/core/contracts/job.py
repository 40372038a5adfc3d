"""StageJob / StageResult: what travels on the bus and what the runner records."""

from __future__ import annotations

from datetime import datetime, timezone
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, field_validator

from roomflow.core.contracts.artifact import ArtifactRef
from roomflow.core.contracts.numbers import require_finite
from roomflow.core.contracts.paths import name_problem


def utc_now() -> datetime:
    return datetime.now(timezone.utc)


class StageJob(BaseModel):
    """A request to run one stage on given input artifacts with given parameters."""

    model_config = ConfigDict(extra="forbid")

    job_id: str = Field(min_length=1, description="Unique per request; results are matched on it")
    run_id: str = Field(min_length=1, description="The pipeline run this job belongs to")
    stage: str = Field(min_length=1, description="Registered stage name, e.g. 'lift'")
    inputs: dict[str, ArtifactRef] = Field(default_factory=dict, description="Input name -> artifact")
    params: dict[str, Any] = Field(default_factory=dict, description="Stage params (validated by the stage's model)")
    created_at: datetime = Field(default_factory=utc_now)

    @field_validator("inputs")
    @classmethod
    def _input_names(cls, value: dict[str, ArtifactRef]) -> dict[str, ArtifactRef]:
        """Input names become folder names in the worker's work dir: one safe name each."""
        for name in value:
            if (problem := name_problem(name)) is not None:
                raise ValueError(f"input name {name!r} {problem}")
        return value

    @field_validator("params")
    @classmethod
    def _finite_params(cls, value: dict[str, Any]) -> dict[str, Any]:
        return require_finite(value)


class StageResult(BaseModel):
    """The outcome of one StageJob: outputs on success, a person-readable error otherwise."""

    model_config = ConfigDict(extra="forbid")

    job_id: str
    run_id: str
    stage: str
    stage_version: str = ""
    cache_key: str = ""
    ok: bool
    outputs: dict[str, ArtifactRef] = Field(default_factory=dict)
    error: str | None = None
    error_kind: str | None = Field(default=None, description="input | transient | internal")
    cached: bool = Field(default=False, description="True when outputs came from the cache")
    wall_seconds: float = 0.0
    original_wall_seconds: float | None = Field(
        default=None, description="a cached result: the seconds the stage took when it ran (wall_seconds is 0 then)")
    figures: dict[str, Any] = Field(default_factory=dict, description="Quality/timing figures the stage reported")
    worker: str | None = None
    finished_at: datetime = Field(default_factory=utc_now)
