"""Template meshes and nominal sizes for fitting, from the asset library (``roomflow.core.assets``).

Every mesh is in the object frame of :mod:`roomflow.core.contracts.scene`: metres, z up, origin at the
centre of the footprint on the floor, +x the front (a chair's backrest is on its -x side).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import trimesh

from roomflow.core import assets
from roomflow.core.contracts.scene import ProceduralTable


@dataclass(frozen=True)
class TemplateInfo:
    """Nominal extents (x, y, z) in metres of a template and its yaw symmetry in degrees (360 = none)."""

    template_id: str
    nominal_size: tuple[float, float, float]
    yaw_symmetry_deg: float = 360.0


@functools.lru_cache(maxsize=32)
def _template(template_id: str) -> trimesh.Trimesh:
    return assets.template_mesh(template_id)


def template_mesh(template_id: str) -> trimesh.Trimesh:
    """The template's mesh in its object frame (metres); roomflow InputError for an unknown id."""
    return _template(template_id)


def template_info(template_id: str) -> TemplateInfo:
    """Nominal size and yaw symmetry of a template."""
    info = assets.template_info(template_id)
    return TemplateInfo(template_id, tuple(float(v) for v in info.size), float(info.yaw_symmetry_deg))


def table_mesh(table: ProceduralTable) -> trimesh.Trimesh:
    """Slab plus four legs of a procedural table, object frame (metres)."""
    return assets.procedural_table_mesh(table)


def posed(mesh: trimesh.Trimesh, position: tuple[float, float, float], yaw_deg: float) -> trimesh.Trimesh:
    """A copy of an object-frame mesh placed in the room frame."""
    transform = trimesh.transformations.rotation_matrix(np.radians(yaw_deg), (0, 0, 1))
    transform[:3, 3] = position
    copy = mesh.copy()
    copy.apply_transform(transform)
    return copy
