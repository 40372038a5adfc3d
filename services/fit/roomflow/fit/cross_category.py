"""Fragments that are an object of another category seen through a mask (room frame, metres).

A chair fragment mostly lying on a confidently fitted table's surface (top slab or legs: a table leg
or top labelled chair) is that table, and is dropped before ICP. A chair tucked under a table is
not: its seat lies below the top and its backrest outside the top's rectangle. The other way round,
a table placement whose points mostly lie on a confidently fitted chair's template surface (a seat
and backrest labelled table: a "table" 45 cm high) is that chair, dropped after the chairs are
fitted (``chair_surface_tree``); a real table with a chair tucked under it keeps its top and legs
away from the chair.

(A backrest-only chair's facing is NOT taken from the table beside it: in a classroom grid the
backrest lies nearer to the table behind it than to its own.)
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from roomflow.core.contracts.scene import Pose
from roomflow.fit.chair_fit import Placement


def table_surface_tree(tables: list[Placement], spacing_m: float = 0.01) -> cKDTree | None:
    """KD-tree of points every ~``spacing_m`` on the confident tables' procedural meshes, or None."""
    from roomflow.core.assets import procedural_table_mesh

    return _surface_tree([t for t in tables if t.procedural is not None],
                         lambda table: procedural_table_mesh(table.procedural), spacing_m)


def chair_surface_tree(chairs: list[Placement], spacing_m: float = 0.01) -> cKDTree | None:
    """KD-tree of points every ~``spacing_m`` on the fitted chairs' template meshes (not the
    low-confidence ones), or None."""
    from roomflow.fit.templates import template_mesh

    return _surface_tree([c for c in chairs if c.template_id is not None],
                         lambda chair: template_mesh(chair.template_id).copy(), spacing_m)


def _surface_tree(placements: list[Placement], mesh_of, spacing_m: float) -> cKDTree | None:
    """KD-tree of surface samples of each confident placement's mesh (``mesh_of``: its mesh in the object
    frame, a copy it may move), posed in the room; None when no placement is confident."""
    from roomflow.core.assets import sample_surface_points

    rng = np.random.default_rng(0)
    samples = []
    for placement in placements:
        if "low_confidence" in placement.flags:
            continue
        mesh = mesh_of(placement)
        mesh.apply_transform(Pose(position=placement.position, yaw_deg=placement.yaw_deg).to_matrix())
        samples.append(sample_surface_points(mesh, spacing_m, rng)[0])
    return cKDTree(np.concatenate(samples)) if samples else None


def share_on_tables(points: np.ndarray, tree: cKDTree | None, distance_m: float) -> float:
    """Fraction of ``points`` within ``distance_m`` of a table surface (0 without tables)."""
    if tree is None or not len(points):
        return 0.0
    distances, _ = tree.query(points, distance_upper_bound=distance_m)
    return float(np.mean(np.isfinite(distances)))
