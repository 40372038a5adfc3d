"""The scene document (scene.json): the single source of truth from fitting to meshing.

Frame ("room frame"): metric metres, z up, floor at z = 0 (the lowest floor level of a tiered
room), walls aligned with x and y, origin at the room's minimum corner, so a box room spans
[0, Lx] x [0, Ly] x [0, H].

Object frame: origin at the centre of the object's footprint on the floor it stands on, z up,
+x is the object's front (for a chair: the direction a seated person faces). ``yaw_deg`` rotates
the object frame into the room frame, counter-clockwise seen from above, about +z.
"""

from __future__ import annotations

import math
from enum import StrEnum
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

SCENE_SCHEMA_VERSION = 1
#: how far (metres) an object or occupant may reach past the shell (fitting noise), in x, y and z
PLACEMENT_TOLERANCE_M = 0.1

Vec3 = tuple[float, float, float]
Vec2 = tuple[float, float]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True, allow_inf_nan=False)  # every float finite


class Category(StrEnum):
    """Object categories used across segmentation, fitting and the editor."""

    CHAIR = "chair"
    TABLE = "table"
    VENT = "vent"
    PERSON = "person"
    OTHER = "other"


class Pose(_Strict):
    """Placement of an object frame in the room frame.

    ``position`` is the object origin (footprint centre on its floor) in metres. Either ``yaw_deg``
    alone (upright objects) or a full 4x4 room-from-object ``matrix`` (row-major); when the matrix is
    given it wins and ``yaw_deg`` is informative only.
    """

    position: Vec3 = Field(description="Object origin in the room frame, metres")
    yaw_deg: float = Field(default=0.0, description="CCW rotation about +z from object +x to room, degrees")
    matrix: list[list[float]] | None = Field(default=None, description="Optional 4x4 room-from-object transform")

    @field_validator("position")
    @classmethod
    def _finite(cls, value: Vec3) -> Vec3:
        if not all(math.isfinite(c) for c in value):
            raise ValueError("position must be finite numbers")
        return value

    @field_validator("matrix")
    @classmethod
    def _four_by_four(cls, value: list[list[float]] | None) -> list[list[float]] | None:
        if value is not None and (len(value) != 4 or any(len(row) != 4 for row in value)):
            raise ValueError("matrix must be 4x4")
        return value

    def to_matrix(self) -> np.ndarray:
        """4x4 room-from-object transform."""
        if self.matrix is not None:
            return np.asarray(self.matrix, dtype=float)
        yaw = math.radians(self.yaw_deg)
        transform = np.eye(4)
        transform[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
        transform[:3, 3] = self.position
        return transform


class Tier(_Strict):
    """One step of a stepped floor: floor height ``floor_z`` for ``start <= coordinate < end`` along ``axis``."""

    axis: Literal["x", "y"] = "y"
    start: float = Field(description="metres, along axis")
    end: float = Field(description="metres, along axis")
    floor_z: float = Field(ge=0.0, description="floor height of this step, metres")

    @model_validator(mode="after")
    def _ordered(self) -> "Tier":
        if self.end <= self.start:
            raise ValueError(f"tier end ({self.end}) must be greater than start ({self.start})")
        return self


class RoomShell(_Strict):
    """The room's enclosure: a box [0,Lx]x[0,Ly]x[0,H], optionally with a floor stepped in tiers."""

    kind: Literal["box", "tiered"] = "box"
    size: Vec3 = Field(description="(Lx, Ly, H) in metres; H is the ceiling height above z = 0")
    tiers: list[Tier] = Field(default_factory=list, description="Raised floor steps (kind 'tiered')")

    @field_validator("size")
    @classmethod
    def _positive(cls, value: Vec3) -> Vec3:
        if any(not math.isfinite(c) or c <= 0 for c in value):
            raise ValueError("every room dimension must be a positive number of metres")
        return value

    @model_validator(mode="after")
    def _tiers_fit(self) -> "RoomShell":
        if self.kind == "box" and self.tiers:
            raise ValueError("a 'box' shell has no tiers: set kind to 'tiered' or remove them")
        for index, tier in enumerate(self.tiers):
            extent = self.size[0] if tier.axis == "x" else self.size[1]
            if tier.start < -1e-9 or tier.end > extent + 1e-9:
                raise ValueError(f"tiers[{index}] spans {tier.start}..{tier.end} m, outside 0..{extent} m")
            if tier.floor_z >= self.size[2]:
                raise ValueError(f"tiers[{index}] floor_z {tier.floor_z} m is at or above the ceiling")
        return self

    def floor_height_at(self, x: float, y: float) -> float:
        """Floor z (metres) under the point (x, y)."""
        height = 0.0
        for tier in self.tiers:
            coordinate = x if tier.axis == "x" else y
            if tier.start <= coordinate < tier.end:
                height = max(height, tier.floor_z)
        return height

    @property
    def volume(self) -> float:
        """Air volume of the empty shell, m^3 (tiers subtract their raised floor)."""
        lx, ly, h = self.size
        volume = lx * ly * h
        for tier in self.tiers:
            across = ly if tier.axis == "x" else lx
            volume -= (tier.end - tier.start) * across * tier.floor_z
        return volume


class VentPatch(_Strict):
    """A supply or exhaust rectangle on the ceiling (z = H), edges along x and y."""

    id: str = Field(min_length=1)
    kind: Literal["supply", "exhaust"]
    centre: Vec2 = Field(description="(x, y) of the rectangle centre on the ceiling, metres")
    size: Vec2 = Field(description="(width along x, depth along y), metres")
    surface: Literal["ceiling"] = "ceiling"
    velocity: Vec3 = Field(default=(0.0, 0.0, -0.5), description="supply velocity, m/s (room frame)")
    flow_lps: float | None = Field(
        default=None, gt=0, description="design volumetric flow, L/s (as on HVAC drawings); the solver imposes it "
                                        "whatever faces the mesh cuts; default: -velocity_z x nominal area")
    k: float = Field(default=0.015, gt=0, description="supply turbulent kinetic energy, m^2/s^2")
    epsilon: float = Field(default=0.004, gt=0, description="supply dissipation rate, m^2/s^3")
    concentration: float = Field(default=0.0, ge=0, description="supply scalar C")
    provenance: str = Field(default="", description="how it was placed: detected / manual / synth")

    @field_validator("size")
    @classmethod
    def _positive(cls, value: Vec2) -> Vec2:
        if any(c <= 0 for c in value):
            raise ValueError("patch width and depth must be positive metres")
        return value

    @property
    def area(self) -> float:
        return self.size[0] * self.size[1]

    @property
    def design_flow_m3s(self) -> float:
        """The design volumetric flow, m^3/s: ``flow_lps`` / 1000, else -velocity_z x nominal area."""
        if self.flow_lps is not None:
            return self.flow_lps / 1000.0
        return abs(self.velocity[2]) * self.area


class ProceduralTable(_Strict):
    """A table built as a box slab plus four box legs (object frame, metres)."""

    kind: Literal["table"] = "table"
    top_length: float = Field(gt=0, description="slab length along object x")
    top_width: float = Field(gt=0, description="slab width along object y")
    height: float = Field(gt=0, description="floor to top of the slab")
    top_thickness: float = Field(default=0.03, gt=0)
    leg_width: float = Field(default=0.05, gt=0)
    leg_inset: float = Field(default=0.03, ge=0, description="leg outer face to slab edge")


class Provenance(_Strict):
    """Where an object came from."""

    source: Literal["fit", "synth", "editor", "manual"] = "fit"
    instance_id: int | None = Field(default=None, description="instance label from the instance stage")
    merged_instance_ids: list[int] = Field(default_factory=list, description="extra instances merged in (healing, duplicates)")
    note: str = ""


class SceneObject(_Strict):
    """One editable object: a template from the asset library or procedural parameters, posed."""

    id: str = Field(min_length=1)
    category: str = Field(min_length=1, description="chair, table, ... (see Category)")
    template_id: str | None = Field(default=None, description="asset library id, e.g. 'chair-four-leg'")
    procedural: ProceduralTable | None = None
    pose: Pose
    size: Vec3 = Field(description="bounding box extents in the object frame (x, y, z), metres")
    fitness: float | None = Field(default=None, ge=0, le=1, description="ICP inlier fraction, 0..1")
    flags: list[str] = Field(default_factory=list, description="low_confidence, edited, added, split, duplicate_merged")
    provenance: Provenance = Field(default_factory=Provenance)

    @field_validator("size")
    @classmethod
    def _positive(cls, value: Vec3) -> Vec3:
        if any(not math.isfinite(c) or c <= 0 for c in value):
            raise ValueError("object size must be positive metres on every axis")
        return value

    @model_validator(mode="after")
    def _has_geometry(self) -> "SceneObject":
        if self.template_id is None and self.procedural is None:
            raise ValueError("an object needs a template_id or procedural parameters")
        return self


class Occupant(_Strict):
    """A mannequin: seated on a chair (pose taken from the chair) or standing at a pose."""

    id: str = Field(min_length=1)
    posture: Literal["seated", "standing"]
    chair_id: str | None = Field(default=None, description="the chair a seated occupant sits on")
    pose: Pose | None = Field(default=None, description="required when standing; optional override when seated")
    template_id: str | None = Field(default=None, description="defaults to mannequin-seated / mannequin-standing")
    flags: list[str] = Field(default_factory=list)

    @model_validator(mode="after")
    def _placed(self) -> "Occupant":
        if self.posture == "seated" and self.chair_id is None and self.pose is None:
            raise ValueError("a seated occupant needs a chair_id (or a pose)")
        if self.posture == "standing" and self.pose is None:
            raise ValueError("a standing occupant needs a pose")
        return self


class MonitorPoint(_Strict):
    """A probe location for clearance metrics, room frame, metres."""

    id: str = Field(min_length=1)
    position: Vec3
    label: str = ""


class Configuration(_Strict):
    """A named what-if layout: which objects and occupants take part in the CFD."""

    name: str = Field(min_length=1, pattern=r"^[A-Za-z0-9_.+-]+$")
    object_ids: list[str] = Field(default_factory=list)
    occupant_ids: list[str] = Field(default_factory=list)
    description: str = ""
    thermal: bool | None = Field(default=None, description=(
        "solve this configuration buoyant (occupant heat, cooler supply air; meshed castellated) when true, "
        "isothermal when false; unset: as the run says (`--thermal` / solve param thermal.enabled)"))


class Scene(_Strict):
    """The scene document. See the module docstring for frames and units."""

    schema_version: int = SCENE_SCHEMA_VERSION
    units: Literal["m"] = "m"
    frame: str = "room: metres, z up, floor z=0, walls along x/y, origin at the room's minimum corner"
    name: str = ""
    shell: RoomShell
    patches: list[VentPatch] = Field(default_factory=list)
    objects: list[SceneObject] = Field(default_factory=list)
    occupants: list[Occupant] = Field(default_factory=list)
    monitors: list[MonitorPoint] = Field(default_factory=list)
    configurations: list[Configuration] = Field(default_factory=list)
    metadata: dict[str, Any] = Field(default_factory=dict, description="capture id, scale factor, stage versions")

    @field_validator("metadata")
    @classmethod
    def _finite_metadata(cls, value: dict[str, Any]) -> dict[str, Any]:
        from roomflow.core.contracts.numbers import require_finite

        return require_finite(value)
    warnings: list[str] = Field(default_factory=list, description=(
        "what the reconstruction could not deliver, one line each (e.g. a category that lifted to no points), "
        "for the editor to show"))

    @model_validator(mode="after")
    def _consistent(self) -> "Scene":
        problems: list[str] = []
        id_lists = {
            "objects": [o.id for o in self.objects], "occupants": [o.id for o in self.occupants],
            "patches": [p.id for p in self.patches], "monitors": [m.id for m in self.monitors],
            "configurations": [c.name for c in self.configurations],
        }
        for label, ids in id_lists.items():
            seen: set[str] = set()
            for index, item_id in enumerate(ids):
                if item_id in seen:
                    problems.append(f"{label}[{index}]: duplicate id {item_id!r}")
                seen.add(item_id)
        lx, ly, h = self.shell.size
        for index, patch in enumerate(self.patches):
            (cx, cy), (w, d) = patch.centre, patch.size
            if cx - w / 2 < -1e-6 or cx + w / 2 > lx + 1e-6 or cy - d / 2 < -1e-6 or cy + d / 2 > ly + 1e-6:
                problems.append(f"patches[{index}] ({patch.id}): rectangle leaves the ceiling 0..{lx} x 0..{ly} m")
        for index, monitor in enumerate(self.monitors):
            x, y, z = monitor.position
            if not (0 < x < lx and 0 < y < ly and self.shell.floor_height_at(x, y) < z < h):
                problems.append(f"monitors[{index}] ({monitor.id}): {monitor.position} is not inside the room air")
        object_ids = {o.id for o in self.objects}
        chair_ids = {o.id for o in self.objects if o.category == Category.CHAIR}
        tol = PLACEMENT_TOLERANCE_M
        for index, obj in enumerate(self.objects):
            x, y, z = obj.pose.position
            if not (-1e-6 <= x <= lx + 1e-6 and -1e-6 <= y <= ly + 1e-6):
                problems.append(f"objects[{index}] ({obj.id}): position {obj.pose.position} is outside the room")
            elif not -tol <= z <= h - obj.size[2] + tol:
                problems.append(f"objects[{index}] ({obj.id}): stands at z = {z} m with height {obj.size[2]} m, "
                                f"outside the room's 0..{h} m")
            if max(obj.size[:2]) > math.hypot(lx, ly) + tol or obj.size[2] > h + tol:
                problems.append(f"objects[{index}] ({obj.id}): size {obj.size} m does not fit in the room {lx} x {ly} "
                                f"x {h} m")
        occupant_ids = {o.id for o in self.occupants}
        for index, occupant in enumerate(self.occupants):
            if occupant.chair_id is not None and occupant.chair_id not in chair_ids:
                problems.append(f"occupants[{index}] ({occupant.id}): chair_id {occupant.chair_id!r} is not a chair in objects")
            if occupant.pose is not None:
                x, y, z = occupant.pose.position
                if not (-tol <= x <= lx + tol and -tol <= y <= ly + tol and -tol <= z < h):
                    problems.append(f"occupants[{index}] ({occupant.id}): position {occupant.pose.position} is "
                                    "outside the room")
        for index, config in enumerate(self.configurations):
            for missing in sorted(set(config.object_ids) - object_ids):
                problems.append(f"configurations[{index}] ({config.name}): unknown object id {missing!r}")
            for missing in sorted(set(config.occupant_ids) - occupant_ids):
                problems.append(f"configurations[{index}] ({config.name}): unknown occupant id {missing!r}")
        if problems:
            raise ValueError("; ".join(problems))
        return self

    # -- helpers -------------------------------------------------------------------------
    def objects_in(self, configuration: str) -> list[SceneObject]:
        """The objects a named configuration includes."""
        chosen = set(self.configuration(configuration).object_ids)
        return [o for o in self.objects if o.id in chosen]

    def occupants_in(self, configuration: str) -> list[Occupant]:
        chosen = set(self.configuration(configuration).occupant_ids)
        return [o for o in self.occupants if o.id in chosen]

    def configuration(self, name: str) -> Configuration:
        for config in self.configurations:
            if config.name == name:
                return config
        from roomflow.core.errors import InputError

        known = ", ".join(c.name for c in self.configurations) or "none"
        raise InputError(f"scene has no configuration {name!r} (known: {known})",
                         hint="pick a listed configuration or add it to scene.json")

    def object(self, object_id: str) -> SceneObject:
        for obj in self.objects:
            if obj.id == object_id:
                return obj
        raise KeyError(object_id)

    def with_default_configurations(self) -> "Scene":
        """A copy with the paper's configurations: empty, chairs, chairs+tables, occupants (all)."""
        chairs = [o.id for o in self.objects if o.category == Category.CHAIR]
        tables = [o.id for o in self.objects if o.category == Category.TABLE]
        everything = [o.id for o in self.objects]
        configs = [
            Configuration(name="empty", description="the room shell only"),
            Configuration(name="chairs", object_ids=chairs, description="shell + chairs"),
            Configuration(name="chairs+tables", object_ids=chairs + tables, description="shell + chairs + tables"),
        ]
        if self.occupants:
            configs.append(Configuration(name="occupants", object_ids=everything,
                                         occupant_ids=[o.id for o in self.occupants],
                                         description="all furniture + occupants"))
        else:
            configs.append(Configuration(name="furnished", object_ids=everything, description="all objects"))
        return self.model_copy(update={"configurations": configs})

    @property
    def supply_patches(self) -> list[VentPatch]:
        return [p for p in self.patches if p.kind == "supply"]

    @property
    def exhaust_patches(self) -> list[VentPatch]:
        return [p for p in self.patches if p.kind == "exhaust"]
