"""The meshed-case contract: ``roomflow_case.json`` at the root of a meshed OpenFOAM case.

Written by the mesh stage, read by solve and metrics. Frame: the room frame (metres, z up,
floor at z = 0).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, Field

from roomflow.core.errors import InputError

CASE_INFO_NAME = "roomflow_case.json"


class PatchInfo(BaseModel):
    """A ventilation patch of the meshed case, with its boundary values (METHOD.md step 16)."""

    id: str = Field(description="patch name in the mesh (the scene patch id)")
    kind: Literal["supply", "exhaust"]
    group: Literal["inlet", "outlet"]
    centre: tuple[float, float]
    size: tuple[float, float]
    area_m2: float = Field(description="nominal rectangle area, m^2")
    mesh_faces: int = Field(description="ceiling faces cut into the patch")
    velocity: tuple[float, float, float] = Field(description="supply velocity, m/s (exhausts: zeroGradient)")
    design_flow_m3s: float | None = Field(
        default=None, gt=0, description="design volumetric flow, m^3/s: imposed at supplies (flowRateInletVelocity); "
                                        "exhausts: the scene's flow_lps if given, else None (p = 0 balances the supply)")
    k: float
    epsilon: float
    concentration: float


class OccupantInfo(BaseModel):
    """An occupant of the meshed configuration: its posture and the bounding box of its body
    (room frame, m), where the thermal solve puts its sensible heat."""

    id: str
    posture: Literal["seated", "standing"]
    lower: tuple[float, float, float]
    upper: tuple[float, float, float]


class CaseInfo(BaseModel):
    """``roomflow_case.json`` at the root of a meshed case: what the solve stage needs."""

    configuration: str
    room_size: tuple[float, float, float] = Field(description="(Lx, Ly, H), metres")
    volume_m3: float = Field(description="meshed air volume (sum of cell volumes), m^3")
    cells: int
    base_cell_m: float
    patches: list[PatchInfo]
    monitors: dict[str, tuple[float, float, float]]
    wall_patches: list[str]
    occupants: list[OccupantInfo] = Field(default_factory=list)
    snapped: bool = Field(default=True, description="cells snapped to furniture/people surfaces (False: castellated)")
    thermal: bool = Field(default=False, description="the scene flags this configuration thermal: the solve stage "
                                                     "runs the buoyant solve on it (as with thermal.enabled)")


def load_case_info(case_dir: Path) -> CaseInfo:
    """The CaseInfo of a meshed case folder (InputError if it is not one)."""
    path = Path(case_dir) / CASE_INFO_NAME
    if not path.exists():
        raise InputError(f"{case_dir} is not a meshed case (no {CASE_INFO_NAME})", hint="run the mesh stage first")
    return CaseInfo.model_validate(json.loads(path.read_text()))
