"""The pydantic models of the editor's JSON API (request and response bodies; see docs/editor.md)."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from roomflow.core.contracts.scene import Scene


class _Body(BaseModel):
    model_config = ConfigDict(extra="forbid")


class SceneRevision(_Body):
    """``GET /api/scene`` and the body of ``PUT /api/scene``: a scene at a revision."""

    revision: int = Field(ge=0, description="revision the scene was loaded at (PUT: the one the edit started from)")
    scene: Scene


class Saved(_Body):
    """``PUT /api/scene`` answer: the new revision."""

    revision: int
    saved_at: str = Field(description="UTC ISO time")


class Stale(_Body):
    """409 answer: another tab (or session) saved since this revision."""

    detail: str
    current_revision: int


class FieldProblem(_Body):
    path: str = Field(description="field path in the scene, e.g. objects[2].size ('(document)' for the whole)")
    message: str


class Invalid(_Body):
    """422 answer: the Scene model rejected the body."""

    detail: str
    errors: list[FieldProblem]


class Problem(_Body):
    """Any other error answer (401, 403, 404, 413, 400)."""

    detail: str


class HistoryEntry(_Body):
    revision: int
    saved_at: str
    objects: int
    occupants: int


class History(_Body):
    revisions: list[HistoryEntry]


class AssetMesh(_Body):
    """A template as a drawable triangle mesh in its object frame (metres, z up, +x front)."""

    id: str
    category: str
    size: tuple[float, float, float] = Field(description="nominal bounding-box extents, metres")
    positions: list[float] = Field(description="flat x, y, z per vertex, metres")
    indices: list[int] = Field(description="three vertex indices per triangle")


class Assets(_Body):
    templates: list[AssetMesh]


class OccupancyRequest(_Body):
    """``POST /api/occupancy``: seat people on ``share`` of a configuration's chairs."""

    configuration: str
    share: float = Field(ge=0, le=1, description="fraction of the configuration's chairs, 0..1")
    seed: int = Field(default=0, ge=0)
    scene: Scene | None = Field(default=None, description="the page's unsaved scene (default: the saved one)")


class OccupancyResult(_Body):
    scene: Scene
    seated: list[str] = Field(description="ids of the configuration's seated occupants")
    chairs: int


class SimulateRequest(_Body):
    """``POST /api/simulate``: mesh -> solve -> metrics of one configuration."""

    configuration: str
    scene: Scene | None = Field(default=None, description="the page's scene (default: the saved one)")
    cached_only: bool = Field(default=False, description=(
        "answer from the stage cache only: when the configuration's mesh or solve is not cached the job fails "
        "at once with 'not cached' instead of meshing and solving (the page asks this on opening, to show "
        "the results `roomflow run` or an earlier Simulate computed)"))


class DecayCurve(_Body):
    time_s: list[float]
    c_star: list[float] = Field(description="volume-average C* = C / C0")


class ResultRow(_Body):
    """The figures the page shows per configuration (volume average of the room)."""

    configuration: str
    t50_s: float | None
    t90_s: float | None
    mean_age_s: float | None
    air_changes_per_hour: float
    air_change_efficiency: float | None
    cells: int | None = None


class Job(_Body):
    """``GET /api/jobs/{id}``: a simulation job's state, progress, and its result when done."""

    id: str
    configuration: str
    state: Literal["queued", "running", "done", "failed"]
    progress: float = Field(ge=0, le=1)
    message: str = ""
    cached: bool = Field(default=False, description="every step came from the stage cache")
    row: ResultRow | None = None
    curve: DecayCurve | None = None
    error: str | None = None
