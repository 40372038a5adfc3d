"""Parse a checkMesh log into a mesh report."""

from __future__ import annotations

import re

from pydantic import BaseModel, Field


class MeshReport(BaseModel):
    """What checkMesh says about a mesh (volume in m^3, angles in degrees)."""

    ok: bool
    cells: int
    points: int
    faces: int
    hexahedra: int = 0
    polyhedra: int = 0
    max_non_orthogonality_deg: float
    average_non_orthogonality_deg: float
    max_skewness: float
    max_aspect_ratio: float
    total_volume_m3: float
    regions: int = 1
    patch_faces: dict[str, int] = Field(default_factory=dict)
    failed_checks: list[str] = Field(default_factory=list)
    seconds: dict[str, float] = Field(default_factory=dict, description="wall seconds per meshing step")


def _number(pattern: str, text: str, default: float | None = None) -> float:
    match = re.search(pattern, text)
    if match is None:
        if default is None:
            raise ValueError(f"checkMesh log has no {pattern!r}")
        return default
    return float(match.group(1).rstrip(",."))


def parse_check_mesh(text: str) -> MeshReport:
    """A MeshReport from checkMesh's log text (the latest mesh it checked)."""
    patch_faces = {}
    table = re.search(r"Patch\s+Faces\s+Points\s+Surface topology\s*\n(.*?)\n\s*\n", text, re.S)
    if table:
        for row in table.group(1).splitlines():
            parts = row.split()
            if len(parts) >= 3 and parts[1].isdigit():
                patch_faces[parts[0]] = int(parts[1])
    failed = [line.strip().lstrip("*").strip() for line in text.splitlines() if line.strip().startswith("***")]
    ok = bool(re.search(r"^\s*Mesh OK\.", text, re.M)) and not re.search(r"Failed \d+ mesh checks", text)
    return MeshReport(
        ok=ok,
        cells=int(_number(r"\n\s+cells:\s+(\d+)", text)),
        points=int(_number(r"\n\s+points:\s+(\d+)", text)),
        faces=int(_number(r"\n\s+faces:\s+(\d+)", text)),
        hexahedra=int(_number(r"hexahedra:\s+(\d+)", text, 0)),
        polyhedra=int(_number(r"polyhedra:\s+(\d+)", text, 0)),
        max_non_orthogonality_deg=_number(r"non-orthogonality Max:\s+(\S+)", text, 0.0),
        average_non_orthogonality_deg=_number(r"non-orthogonality Max:\s+\S+\s+average:\s+(\S+)", text, 0.0),
        max_skewness=_number(r"Max skewness = (\S+)", text),
        max_aspect_ratio=_number(r"Max aspect ratio = (\S+)", text),
        total_volume_m3=_number(r"Total volume = ([\deE.+-]+[\deE+-])", text),
        regions=int(_number(r"Number of regions: (\d+)", text, 1)),
        patch_faces=patch_faces,
        failed_checks=failed,
    )
