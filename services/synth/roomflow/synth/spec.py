"""Room specs for synthetic captures: pydantic models, loadable from JSON or YAML (no code per room).

All lengths in metres, room frame (roomflow.core.contracts.scene): x across the width, y along the
length, z up, origin at the room's minimum corner.

Walls are named by the plane they lie on: ``x0`` (x = 0), ``x1`` (x = Lx), ``y0`` (y = 0), ``y1``
(y = Ly). A position on a wall is ``s`` (metres from the wall's left end, as seen from inside the
room facing the wall) and ``z`` (metres above z = 0).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from roomflow.core.contracts.scene import ProceduralTable
from roomflow.core.errors import InputError

Wall = Literal["x0", "x1", "y0", "y1"]
Facing = Literal["+x", "-x", "+y", "-y"]

#: ceiling patch shapes: the fit stage tells supply from exhaust by aspect ratio
SUPPLY_SIZE_M = (0.60, 0.60)
EXHAUST_SIZE_M = (0.60, 0.30)


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)  # every float a finite number


class Region(_Spec):
    """An axis-aligned floor rectangle, metres."""

    x0: float
    y0: float
    x1: float
    y1: float

    @model_validator(mode="after")
    def _ordered(self) -> "Region":
        if self.x0 > self.x1 or self.y0 > self.y1:
            raise ValueError(f"region is inverted (x0 {self.x0} > x1 {self.x1} or y0 {self.y0} > y1 {self.y1}): "
                             "give x0 <= x1 and y0 <= y1")
        return self


class TableRowsLayout(_Spec):
    """Rows of tables (long axis along x), each with chairs on the side away from ``facing``."""

    kind: Literal["table-rows"] = "table-rows"
    region: Region = Field(description="floor rectangle the table centres spread over, metres")
    rows: int = Field(ge=1)
    tables_per_row: int = Field(ge=1)
    table: ProceduralTable = Field(default_factory=lambda: ProceduralTable(top_length=1.1, top_width=0.5, height=0.74))
    chairs_per_table: int = Field(default=2, ge=0, le=4)
    chair_template: str = "chair-four-leg"
    chair_gap_m: float = Field(default=0.07, ge=0, description="chair front edge to table edge, metres")
    facing: Facing = Field(default="-y", description="direction the seated people look")


class ChairRowsLayout(_Spec):
    """Rows of chairs on a regular grid (chair-dominant rooms)."""

    kind: Literal["chair-rows"] = "chair-rows"
    region: Region
    rows: int = Field(ge=1)
    chairs_per_row: int = Field(ge=1)
    count: int | None = Field(default=None, ge=1, description="stop after this many chairs (fills row by row)")
    chair_template: str = "chair-sled"
    facing: Facing = "-y"


class TierSeatsLayout(_Spec):
    """One row of seats per floor tier (auditorium); tiers are generated along y from ``start_y``."""

    kind: Literal["tier-seats"] = "tier-seats"
    tiers: int = Field(ge=1)
    start_y: float = Field(description="where the first raised step begins, metres")
    depth_m: float = Field(gt=0, description="depth of each step along y, metres")
    rise_m: float = Field(gt=0, description="height of each step, metres")
    seats_per_row: int = Field(ge=1)
    seat_pitch_m: float = Field(default=0.55, gt=0, description="seat centre spacing along x, metres")
    aisle_m: float = Field(default=1.0, ge=0, description="central aisle width, metres (0 = none)")
    seat_offset_m: float = Field(default=0.40, description="seat centre behind the step's front edge, metres")
    chair_template: str = "chair-sled"
    facing: Facing = "-y"


Layout = Annotated[Union[TableRowsLayout, ChairRowsLayout, TierSeatsLayout], Field(discriminator="kind")]


class ObjectSpec(_Spec):
    """One explicitly placed object (a teacher's desk, a side table)."""

    category: Literal["chair", "table"]
    template_id: str | None = None
    procedural: ProceduralTable | None = None
    position: tuple[float, float] = Field(description="(x, y) footprint centre, metres")
    yaw_deg: float = 0.0


class VentSpec(_Spec):
    """A ceiling vent: supply 0.60 x 0.60 m square, exhaust 0.60 x 0.30 m rectangle (fixed convention)."""

    kind: Literal["supply", "exhaust"]
    centre: tuple[float, float] = Field(description="(x, y) on the ceiling, metres")
    rotate: bool = Field(default=False, description="exhaust only: long side along y instead of x")


class OpeningSpec(_Spec):
    """A door or window drawn on a wall (a texture patch, not a hole)."""

    kind: Literal["door", "window"]
    wall: Wall
    s: float = Field(description="centre along the wall from its left end, metres")
    z0: float = Field(ge=0, description="bottom edge height, metres")
    width: float = Field(gt=0)
    height: float = Field(gt=0)


class MarkerSpec(_Spec):
    """An ArUco marker of known printed size on a wall (centre at (s, z))."""

    id: int = Field(ge=0)
    wall: Wall
    s: float
    z: float
    size_m: float = Field(default=0.20, gt=0, description="printed edge length of the black square, metres")


class OccupantSpec(_Spec):
    seated: int = Field(default=0, ge=0, description="seated occupants on randomly chosen chairs")
    standing: list[tuple[float, float, float]] = Field(default_factory=list, description="(x, y, yaw_deg) of standing people")
    rendered: bool = Field(default=False, description="draw them in the frames (the paper added mannequins in the editor)")


class PathSpec(_Spec):
    """The camera walk: back and forth across the width (x), sliding along the length (y)."""

    height_m: float = Field(default=1.4, gt=0, description="camera height above the local floor, metres")
    margin_m: float = Field(default=0.6, ge=0, description="distance kept from the walls, metres")
    lane_spacing_m: float = Field(default=1.2, gt=0, description="distance between passes along y, metres")
    jitter_m: float = Field(default=0.03, ge=0, description="position jitter (std), metres")
    jitter_deg: float = Field(default=2.0, ge=0, description="roll/pitch jitter (std), degrees")
    yaw_jitter_deg: float = Field(default=6.0, ge=0, description="heading jitter (std), degrees")
    clearance_m: float = Field(default=0.25, gt=0, description="minimum distance from camera to any surface, metres")


class RoomSpec(_Spec):
    """Everything needed to generate a synthetic room and its capture."""

    name: str
    size: tuple[float, float, float] = Field(description="(Lx, Ly, H) metres")
    layouts: list[Layout] = Field(default_factory=list)
    objects: list[ObjectSpec] = Field(default_factory=list)
    vents: list[VentSpec] = Field(default_factory=list)
    openings: list[OpeningSpec] = Field(default_factory=list)
    markers: list[MarkerSpec] = Field(default_factory=list)
    markers_per_wall: int = Field(default=0, ge=0, description="auto-place this many markers per wall (ids continue after explicit ones)")
    marker_size_m: float = Field(default=0.20, gt=0, description="printed size of auto-placed markers, metres")
    marker_height_m: float = Field(default=1.5, gt=0, description="auto markers: centre height above the local floor, metres")
    occupants: OccupantSpec = Field(default_factory=OccupantSpec)
    yaw_jitter_deg: float = Field(default=7.0, ge=0, description="chair yaw variation (std), degrees")
    position_jitter_m: float = Field(default=0.03, ge=0, description="chair position noise (std), metres")
    monitors: list[tuple[float, float]] | None = Field(default=None, description="(x, y) of monitors at 1.1 m above the floor; default: room centre")
    path: PathSpec = Field(default_factory=PathSpec)
    frames: int = Field(default=40, ge=1, description="default number of frames")

    @model_validator(mode="after")
    def _inside(self) -> "RoomSpec":
        """The room has a positive size; every region, object and vent lies on its floor/ceiling."""
        if any(value <= 0 for value in self.size):
            raise ValueError(f"size {self.size}: every room dimension must be positive metres")
        lx, ly, _ = self.size
        places = [(f"layouts[{i}].region", (layout.region.x0, layout.region.y0, layout.region.x1, layout.region.y1))
                  for i, layout in enumerate(self.layouts) if hasattr(layout, "region")]
        places += [(f"objects[{i}].position", (*item.position, *item.position)) for i, item in enumerate(self.objects)]
        places += [(f"vents[{i}].centre", (*item.centre, *item.centre)) for i, item in enumerate(self.vents)]
        for where, (x0, y0, x1, y1) in places:
            if x0 < 0 or y0 < 0 or x1 > lx or y1 > ly:
                raise ValueError(f"{where} ({x0}, {y0})..({x1}, {y1}) is outside the room 0..{lx} x 0..{ly} m")
        return self


def parse_spec(data: dict, source: str = "spec") -> RoomSpec:
    """A RoomSpec from a dict, with an InputError naming each bad field."""
    try:
        return RoomSpec.model_validate(data)
    except ValidationError as error:
        problems = "; ".join(f"{'.'.join(str(p) for p in e['loc'])}: {e['msg']}" for e in error.errors()[:8])
        raise InputError(f"{source}: invalid room spec: {problems}", hint="fix those fields (units are metres)") from None


def load_spec(path: str | Path) -> RoomSpec:
    """Load a RoomSpec from a .json or .yaml/.yml file."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"room spec {path} does not exist", hint="give a .json or .yaml spec file")
    text = path.read_text()
    try:
        if path.suffix.lower() in (".yaml", ".yml"):
            import yaml

            data = yaml.safe_load(text)
        else:
            data = json.loads(text)
    except Exception as error:  # yaml.YAMLError / json.JSONDecodeError
        raise InputError(f"cannot parse room spec {path}: {error}", hint="check the file's JSON/YAML syntax") from None
    if not isinstance(data, dict):
        raise InputError(f"room spec {path} is not a mapping", hint="the top level must be an object with name, size, ...")
    return parse_spec(data, source=str(path))


PRESET_DIR = Path(__file__).parent
PRESET_NAMES = ("tiny", "classroom-mixed", "classroom-chairs", "auditorium-tiered")


def preset_spec(name: str) -> RoomSpec:
    """A built-in preset (stored as preset_<name>.yaml next to this module)."""
    if name not in PRESET_NAMES:
        raise InputError(f"unknown synth preset {name!r}", hint=f"use one of {', '.join(PRESET_NAMES)} or --spec FILE")
    return load_spec(PRESET_DIR / f"preset_{name.replace('-', '_')}.yaml")
