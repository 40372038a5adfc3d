"""The asset library: watertight furniture and mannequin meshes (synth, fit, mesh, editor).

Every mesh is a single watertight trimesh in metres, z up, in its OBJECT FRAME (see
roomflow.core.contracts.scene): origin at the centre of the footprint on the floor, +x = the object's
front (the direction a seated person faces); chair backrests are on the -x side.

``mannequin-seated`` sits on a chair: its object frame coincides with the chair's (same pose), so
it is NOT centred on its own footprint. Templates are built from boxes, cylinders and spheres and
fused with a boolean union (manifold3d), so CFD meshing sees one closed surface per object.

Scaling rule: :func:`object_mesh` scales a template by ``obj.size / nominal size`` per axis (about
the object origin) when the two differ, so ``SceneObject.size`` is authoritative; procedural
tables are built from their parameters.
"""

from __future__ import annotations

import functools
import math
from typing import Literal

import numpy as np
import trimesh
from pydantic import BaseModel, Field

from roomflow.core.contracts.scene import Occupant, ProceduralTable, Scene, SceneObject

Vec3 = tuple[float, float, float]

#: template ids of the library (tables are also available procedurally from ProceduralTable).
TEMPLATE_IDS: tuple[str, ...] = (
    "chair-four-leg", "chair-sled", "table-rect", "table-square", "mannequin-seated", "mannequin-standing",
)

#: default parameters of the two table templates (rectangular classroom desk; square table).
TABLE_TEMPLATES: dict[str, ProceduralTable] = {
    "table-rect": ProceduralTable(top_length=1.20, top_width=0.60, height=0.75),
    "table-square": ProceduralTable(top_length=0.80, top_width=0.80, height=0.75),
}


class TemplateInfo(BaseModel):
    """What fitting and evaluation need to know about a template."""

    id: str
    category: Literal["chair", "table", "person"]
    size: Vec3 = Field(description="nominal bounding-box extents (x, y, z) in the object frame, metres")
    yaw_symmetry_deg: float = Field(description="yaw period of the shape's symmetry, degrees: "
                                                "360 chairs/people, 180 rectangular tables, 90 square ones")
    description: str = ""


def _box(lo: Vec3, hi: Vec3) -> trimesh.Trimesh:
    lo_a, hi_a = np.asarray(lo, float), np.asarray(hi, float)
    return trimesh.creation.box(extents=hi_a - lo_a, transform=trimesh.transformations.translation_matrix((lo_a + hi_a) / 2))


def _cylinder_z(centre_xy: tuple[float, float], radius: float, z0: float, z1: float, sections: int = 16) -> trimesh.Trimesh:
    transform = trimesh.transformations.translation_matrix((centre_xy[0], centre_xy[1], (z0 + z1) / 2))
    return trimesh.creation.cylinder(radius=radius, height=z1 - z0, sections=sections, transform=transform)


def _sphere(centre: Vec3, radius: float) -> trimesh.Trimesh:
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=radius)
    sphere.apply_translation(centre)
    return sphere


def _union(parts: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    """Boolean union of closed parts into one watertight mesh."""
    mesh = trimesh.boolean.union(parts, engine="manifold")
    mesh.merge_vertices()
    mesh.fix_normals()
    if not mesh.is_watertight:  # pragma: no cover - manifold output is closed by construction
        raise RuntimeError("asset union is not watertight")
    return mesh


def _chair_four_leg() -> trimesh.Trimesh:
    """Four legs, a 0.45 x 0.45 m seat with its top at 0.45 m, a backrest on -x up to 0.85 m."""
    half, leg, inset = 0.225, 0.03, 0.015
    parts = [_box((-half, -half, 0.42), (half, half, 0.45))]
    for sy in (-1, 1):
        y0 = sy * (half - inset) - (leg if sy > 0 else 0)
        front_x0 = half - inset - leg
        parts.append(_box((front_x0, y0, 0.0), (front_x0 + leg, y0 + leg, 0.43)))
        back_x0 = -half + inset
        parts.append(_box((back_x0, y0, 0.0), (back_x0 + leg, y0 + leg, 0.85)))  # back legs rise into the backrest
    parts.append(_box((-half + 0.01, -half + inset, 0.60), (-half + 0.035, half - inset, 0.85)))
    return _union(parts)


def _chair_sled() -> trimesh.Trimesh:
    """Auditorium / sled-base seat: floor runners, uprights, a padded 0.5 x 0.5 m seat, back to 0.9 m."""
    half = 0.25
    parts = [_box((-half, -half, 0.38), (half, half, 0.46))]  # padded seat
    for sy in (-1, 1):
        y = sy * 0.22
        parts.append(_box((-0.23, y - 0.015, 0.0), (0.23, y + 0.015, 0.03)))  # runner on the floor
        for x in (-0.16, 0.16):
            parts.append(_cylinder_z((x, y), 0.015, 0.02, 0.39))
        parts.append(_box((-half + 0.01, y - 0.015, 0.40), (-half + 0.05, y + 0.015, 0.90)))  # back post
    parts.append(_box((-half, -half, 0.46), (-half + 0.06, half, 0.90)))  # back panel
    return _union(parts)


def procedural_table_mesh(params: ProceduralTable) -> trimesh.Trimesh:
    """A table (object frame): slab of top_length (x) x top_width (y), top at ``height``, four box legs."""
    hx, hy, h = params.top_length / 2, params.top_width / 2, params.height
    slab_bottom = h - params.top_thickness
    parts = [_box((-hx, -hy, slab_bottom), (hx, hy, h))]
    w, inset = params.leg_width, params.leg_inset
    if 2 * (w + inset) > min(params.top_length, params.top_width):
        from roomflow.core.errors import InputError

        raise InputError(f"table legs ({w} m wide, {inset} m inset) do not fit under a "
                         f"{params.top_length} x {params.top_width} m top", hint="reduce leg_width / leg_inset")
    for sx in (-1, 1):
        for sy in (-1, 1):
            x0 = hx - inset - w if sx > 0 else -hx + inset
            y0 = hy - inset - w if sy > 0 else -hy + inset
            parts.append(_box((x0, y0, 0.0), (x0 + w, y0 + w, slab_bottom + 0.005)))
    return _union(parts)


def _mannequin_seated() -> trimesh.Trimesh:
    """A seated person in the chair frame: pelvis on a 0.45 m seat, facing +x, head top ~1.30 m."""
    parts = [
        _box((-0.17, -0.18, 0.46), (0.05, 0.18, 0.60)),  # pelvis
        _box((-0.16, -0.19, 0.58), (0.03, 0.19, 1.04)),  # torso
        _cylinder_z((-0.06, 0.0), 0.055, 1.02, 1.12),  # neck
        _sphere((-0.05, 0.0, 1.195), 0.105),  # head, top at 1.30
    ]
    for sy in (-1, 1):
        y_in, y_out = sorted((sy * 0.015, sy * 0.17))
        parts.append(_box((-0.05, y_in, 0.47), (0.42, y_out, 0.62)))  # thigh
        parts.append(_box((0.32, y_in + 0.01, 0.06), (0.44, y_out - 0.01, 0.55)))  # shin
        parts.append(_box((0.30, y_in + 0.01, 0.0), (0.56, y_out - 0.01, 0.08)))  # foot
        a_in, a_out = sorted((sy * 0.185, sy * 0.26))
        parts.append(_box((-0.12, a_in, 0.68), (0.0, a_out, 1.02)))  # upper arm
        parts.append(_box((-0.10, a_in, 0.62), (0.26, a_out, 0.72)))  # forearm on the lap
    return _union(parts)


def _mannequin_standing() -> trimesh.Trimesh:
    """A standing person, footprint centred on the origin, facing +x, head top ~1.75 m."""
    parts = [
        _box((-0.11, -0.18, 0.80), (0.11, 0.18, 1.00)),  # pelvis
        _box((-0.11, -0.20, 0.98), (0.10, 0.20, 1.48)),  # torso
        _cylinder_z((0.0, 0.0), 0.055, 1.46, 1.56),  # neck
        _sphere((0.01, 0.0, 1.645), 0.105),  # head, top at 1.75
    ]
    for sy in (-1, 1):
        y_in, y_out = sorted((sy * 0.02, sy * 0.17))
        parts.append(_box((-0.08, y_in, 0.06), (0.08, y_out, 0.84)))  # leg
        parts.append(_box((-0.09, y_in, 0.0), (0.17, y_out, 0.07)))  # foot
        a_in, a_out = sorted((sy * 0.195, sy * 0.27))
        parts.append(_box((-0.06, a_in, 0.78), (0.06, a_out, 1.46)))  # arm
    return _union(parts)


_INFO: dict[str, TemplateInfo] = {
    "chair-four-leg": TemplateInfo(id="chair-four-leg", category="chair", size=(0.45, 0.45, 0.85), yaw_symmetry_deg=360,
                                   description="four-leg chair, seat 0.45 x 0.45 m at 0.45 m, backrest on -x"),
    "chair-sled": TemplateInfo(id="chair-sled", category="chair", size=(0.50, 0.50, 0.90), yaw_symmetry_deg=360,
                               description="auditorium / sled-base seat, 0.5 x 0.5 m, 0.9 m high"),
    "table-rect": TemplateInfo(id="table-rect", category="table", size=(1.20, 0.60, 0.75), yaw_symmetry_deg=180,
                               description="rectangular table 1.2 x 0.6 m, 0.75 m high"),
    "table-square": TemplateInfo(id="table-square", category="table", size=(0.80, 0.80, 0.75), yaw_symmetry_deg=90,
                                 description="square table 0.8 x 0.8 m, 0.75 m high"),
    "mannequin-seated": TemplateInfo(id="mannequin-seated", category="person", size=(0.73, 0.52, 1.30),
                                     yaw_symmetry_deg=360, description="seated person in its chair's frame"),
    "mannequin-standing": TemplateInfo(id="mannequin-standing", category="person", size=(0.28, 0.54, 1.75),
                                       yaw_symmetry_deg=360, description="standing person, 1.75 m"),
}

_BUILDERS = {
    "chair-four-leg": _chair_four_leg,
    "chair-sled": _chair_sled,
    "table-rect": lambda: procedural_table_mesh(TABLE_TEMPLATES["table-rect"]),
    "table-square": lambda: procedural_table_mesh(TABLE_TEMPLATES["table-square"]),
    "mannequin-seated": _mannequin_seated,
    "mannequin-standing": _mannequin_standing,
}


def _unknown(template_id: str):
    from roomflow.core.errors import InputError

    return InputError(f"unknown asset template {template_id!r}", hint=f"use one of {', '.join(TEMPLATE_IDS)}")


@functools.lru_cache(maxsize=None)
def _cached_template(template_id: str) -> trimesh.Trimesh:
    return _BUILDERS[template_id]()


def template_mesh(template_id: str) -> trimesh.Trimesh:
    """A fresh copy of a template's mesh in its object frame."""
    if template_id not in _BUILDERS:
        raise _unknown(template_id)
    return _cached_template(template_id).copy()


def template_info(template_id: str) -> TemplateInfo:
    """Category, nominal size and yaw symmetry of a template."""
    if template_id not in _INFO:
        raise _unknown(template_id)
    return _INFO[template_id].model_copy()


def procedural_table_info(params: ProceduralTable) -> TemplateInfo:
    """TemplateInfo of a procedural table (90-degree symmetry when the top is square)."""
    square = math.isclose(params.top_length, params.top_width, rel_tol=1e-3)
    return TemplateInfo(id="procedural-table", category="table",
                        size=(params.top_length, params.top_width, params.height),
                        yaw_symmetry_deg=90 if square else 180, description="procedural table")


def yaw_symmetry_deg(obj: SceneObject) -> float:
    """Yaw symmetry period of an object (template, procedural table, or 360 if unknown)."""
    if obj.procedural is not None:
        return procedural_table_info(obj.procedural).yaw_symmetry_deg
    if obj.template_id in _INFO:
        return _INFO[obj.template_id].yaw_symmetry_deg
    return 360.0


def object_mesh(obj: SceneObject) -> trimesh.Trimesh:
    """The object's mesh posed in the room frame (templates scaled to ``obj.size`` when it differs)."""
    if obj.procedural is not None:
        mesh = procedural_table_mesh(obj.procedural)
    else:
        mesh = template_mesh(obj.template_id)  # type: ignore[arg-type]
        nominal = np.asarray(_INFO[obj.template_id].size)
        scale = np.asarray(obj.size) / nominal
        if not np.allclose(scale, 1.0, atol=1e-6):
            mesh.apply_transform(np.diag([*scale, 1.0]))
    mesh.apply_transform(obj.pose.to_matrix())
    return mesh


def occupant_mesh(occupant: Occupant, scene: Scene) -> trimesh.Trimesh:
    """An occupant posed in the room frame: seated ones take their chair's pose unless they carry one."""
    template_id = occupant.template_id or ("mannequin-seated" if occupant.posture == "seated" else "mannequin-standing")
    mesh = template_mesh(template_id)
    if occupant.pose is not None:
        transform = occupant.pose.to_matrix()
    else:
        transform = scene.object(occupant.chair_id).pose.to_matrix()  # type: ignore[arg-type]
    mesh.apply_transform(transform)
    return mesh


def scene_meshes(scene: Scene, configuration: str | None = None) -> dict[str, trimesh.Trimesh]:
    """Room-frame meshes of a configuration's objects and occupants (all of them when None), by id."""
    if configuration is None:
        objects, occupants = scene.objects, scene.occupants
    else:
        objects, occupants = scene.objects_in(configuration), scene.occupants_in(configuration)
    meshes = {obj.id: object_mesh(obj) for obj in objects}
    meshes.update({occupant.id: occupant_mesh(occupant, scene) for occupant in occupants})
    return meshes


def sample_surface_points(mesh: trimesh.Trimesh, spacing_m: float,
                          rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Random points on the surface with about one point per spacing_m^2: ((N,3) points, (N,3) normals)."""
    areas = mesh.area_faces
    count = max(1, int(round(areas.sum() / spacing_m**2)))
    faces = rng.choice(len(areas), size=count, p=areas / areas.sum())
    a, b = rng.random(count), rng.random(count)
    flip = a + b > 1
    a[flip], b[flip] = 1 - a[flip], 1 - b[flip]
    tri = mesh.triangles[faces]
    points = tri[:, 0] + a[:, None] * (tri[:, 1] - tri[:, 0]) + b[:, None] * (tri[:, 2] - tri[:, 0])
    return points, mesh.face_normals[faces]
