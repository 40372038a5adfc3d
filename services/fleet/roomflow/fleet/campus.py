"""campus.yaml (the rooms of a fleet) and the fleet record kept in JetStream KV (roomflow_fleets).

    fleet: north-campus
    config: run.yaml              # optional RunConfig (backends, params, mesh preset), relative to this file
    configurations: [empty, chairs+tables]
    rooms:
      - id: A101
        building: A
        occupancy: 24             # design occupancy Pz, persons
        floor_area_m2: 60         # optional: else the scene's floor (Lx x Ly)
        capture: captures/a101.mp4   # or scene: scenes/a101.json (runs mesh -> solve -> metrics only)
        configurations: [empty]   # optional, overrides the fleet's

Every room becomes one run whose id hashes its steps and inputs: submitting the same file
again finds every run and queues nothing.
"""

from __future__ import annotations

import re
import time
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, model_validator

from roomflow.core.contracts.loading import load_model, parse_model
from roomflow.core.errors import InputError

_KEY = re.compile(r"[^A-Za-z0-9_=-]")


class RoomEntry(BaseModel):
    model_config = ConfigDict(extra="forbid")

    id: str = Field(min_length=1)
    building: str = ""
    occupancy: int = Field(ge=1, description="design occupancy Pz, persons")
    floor_area_m2: float | None = Field(default=None, gt=0, description="Az, m^2; default: the scene's Lx x Ly")
    capture: str | None = Field(default=None, description="360 video, frames folder or synth capture")
    scene: str | None = Field(default=None, description="scene.json (runs mesh -> solve -> metrics only)")
    configurations: list[str] | None = None

    @model_validator(mode="after")
    def _one_source(self) -> "RoomEntry":
        if (self.capture is None) == (self.scene is None):
            raise ValueError(f"room {self.id!r} needs exactly one of capture or scene")
        return self


class Campus(BaseModel):
    model_config = ConfigDict(extra="forbid")

    fleet: str = Field(min_length=1)
    config: str | None = Field(default=None, description="run config file (JSON or YAML), relative to campus.yaml")
    configurations: list[str] | None = None
    rooms: list[RoomEntry] = Field(min_length=1)

    @model_validator(mode="after")
    def _unique(self) -> "Campus":
        ids = [room.id for room in self.rooms]
        if duplicates := sorted({i for i in ids if ids.count(i) > 1}):
            raise ValueError(f"room ids must be unique: {duplicates} appear more than once")
        return self


class FleetRoom(BaseModel):
    id: str
    building: str = ""
    occupancy: int
    floor_area_m2: float | None = None
    source: str
    run_id: str


class FleetState(BaseModel):
    """roomflow_fleets/<fleet key>: the rooms of the last submission and their run ids."""

    fleet: str
    rooms: list[FleetRoom]
    submitted_at: float = Field(default_factory=time.time)


def fleet_key(name: str) -> str:
    return _KEY.sub("_", name)


def load_campus(path: Path) -> Campus:
    path = Path(path)
    if not path.exists():
        raise InputError(f"campus file {path} does not exist", hint="pass the campus.yaml path")
    if path.suffix.lower() in {".yaml", ".yml"}:
        import yaml

        try:
            data = yaml.safe_load(path.read_text()) or {}
        except yaml.YAMLError as error:
            raise InputError(f"{path} is not valid YAML: {str(error).splitlines()[0]}") from None
        return parse_model(Campus, data, str(path))
    return load_model(Campus, path)


def resolve(campus_file: Path, relative: str) -> Path:
    """A path in campus.yaml, relative to the file's folder; InputError if it does not exist."""
    path = Path(relative)
    path = path if path.is_absolute() else Path(campus_file).parent / path
    if not path.exists():
        raise InputError(f"{campus_file}: {relative} does not exist", hint="paths are relative to the campus file")
    return path
