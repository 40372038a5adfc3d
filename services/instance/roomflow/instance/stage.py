"""The instance stage: per-category connected components of the lifted points (METHOD.md step 7).

Input ``lifted`` (lift stage folder). Output ``instances`` folder:
  ``<category>.npz``: ``points`` float32 (N,3), ``colors`` uint8 (N,3), ``labels`` int32 (N,)
                     instance id (0..K-1 by decreasing size) or -1 for dropped points;
  ``instances.json``: per category {voxel_size_m, voxel_rule, spacing_m, params, dropped_points,
                     instances: [{id, points, bbox_min, bbox_max, merged_fragments, small}]};
  ``warnings.json``: a list of one-line warnings (lift's empty categories, passed on to fit's scene).

Order of filtering (METHOD.md trap: a leg cut off by occlusion must survive to healing):
``min_points_stage`` = "after-merge" (default) attaches components under N_min to a big component
within delta_gap, then drops what is still small; "keep" does the same but keeps the remaining
small components labelled (``small: true``) for the fit stage's healing; "before-merge" is the
paper's order (drop first, no merging).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field

from roomflow.core.errors import InputError
from roomflow.core.geometry.components import attach_fragments, median_spacing, relabel_by_size, voxel_components
from roomflow.core.params import StageParams
from roomflow.core.stages import StageContext, stage

#: instance folder file: the warning lines of lift and instance (a list of strings), for the scene
WARNINGS_NAME = "warnings.json"
DEFAULT_MIN_POINTS = {"chair": 2048, "table": 1024, "vent": 256, "person": 2048}
#: smallest visible surface of a real instance, m^2 (the density rule's N_min = area / spacing^2)
DEFAULT_MIN_AREA_M2 = {"chair": 0.08, "table": 0.15, "vent": 0.03, "person": 0.1}


class InstanceParams(StageParams):
    categories: list[str] | None = Field(default=None, description="categories to separate (default: all lifted)")
    voxel_rule: Literal["spacing", "level"] = Field(
        default="spacing", description="spacing: voxel = spacing_factor x median NN spacing; level: max bbox extent / 2^level")
    spacing_factor: float = Field(default=2.0, gt=0, description=(
        "voxel edge in median point spacings (2.0: on classroom-mixed 2.5 joined two chairs 1.9 cm apart)"))
    level: int = Field(default=11, ge=1, le=20, description="octree level L of the paper's rule")
    min_points: dict[str, int] = Field(default_factory=lambda: dict(DEFAULT_MIN_POINTS),
                                       description="N_min per category (points); others use default_min_points")
    default_min_points: int = Field(default=1024, ge=1)
    min_points_rule: Literal["fixed", "density"] = Field(default="density", description=(
        "fixed: N_min as given (the paper's values suit 70-98 M point clouds); density: N_min = "
        "min(N_min, min_area_m2 / spacing^2), so a sparser cloud keeps objects of the same size"))
    min_area_m2: dict[str, float] = Field(default_factory=lambda: dict(DEFAULT_MIN_AREA_M2), description=(
        "density rule: smallest visible surface of an instance, m^2; a component under N_min points also stays when "
        "points x its own spacing^2 covers this much (sparse parts of the cloud), after small fragments within "
        "delta_gap_m are joined"))
    min_points_stage: Literal["after-merge", "keep", "before-merge"] = "after-merge"
    delta_gap_m: float = Field(default=0.05, ge=0, description="fragments closer than this to a big component join it, m")


def separate(points: np.ndarray, params: InstanceParams, category: str) -> tuple[np.ndarray, dict]:
    """Instance label per point (-1 dropped) and the category's record for instances.json."""
    spacing = median_spacing(points)
    if params.voxel_rule == "level":
        voxel = float(np.max(points.max(axis=0) - points.min(axis=0))) / 2 ** params.level
    else:
        voxel = params.spacing_factor * spacing
    if voxel <= 0:
        raise InputError(f"instance: cannot size voxels for {category} (all points coincide)",
                         hint="check the lifted cloud")
    n_min = params.min_points.get(category, params.default_min_points)
    if params.min_points_rule == "density" and category in params.min_area_m2:
        n_min = max(1, min(n_min, int(params.min_area_m2[category] / spacing ** 2)))
    labels = voxel_components(points, voxel)
    components = int(labels.max()) + 1 if len(labels) else 0
    merged: dict[int, list[int]] = {}
    if params.min_points_stage != "before-merge":
        labels, merged = attach_fragments(points, labels, n_min, params.delta_gap_m)
    by_area = params.min_points_rule == "density" and category in params.min_area_m2
    if by_area and params.min_points_stage != "before-merge":
        labels = group_small_fragments(points, labels, n_min, params.delta_gap_m, merged)
    counts = np.bincount(labels, minlength=components)
    kept = counts >= n_min
    if by_area and (~kept & (counts > 0)).any():  # a sparsely seen object: few points, but a whole object's surface
        areas = surface_areas(points, labels, np.flatnonzero(~kept & (counts > 0)), params.delta_gap_m)
        kept |= np.pad(areas, (0, max(0, len(kept) - len(areas))))[:len(kept)] >= params.min_area_m2[category]
    small = ~kept[labels]
    if params.min_points_stage != "keep":
        labels = np.where(small, -1, labels)
    old_labels = labels
    labels, _ = relabel_by_size(labels)
    instances = []
    for instance_id in range(int(labels.max()) + 1 if (labels >= 0).any() else 0):
        member = np.flatnonzero(labels == instance_id)
        chosen = points[member]
        instances.append({"id": instance_id, "points": int(len(member)),
                          "bbox_min": chosen.min(axis=0).round(4).tolist(),
                          "bbox_max": chosen.max(axis=0).round(4).tolist(),
                          "merged_fragments": len(merged.get(int(old_labels[member[0]]), [])),
                          "small": bool(not kept[int(old_labels[member[0]])])})
    record = {"voxel_size_m": voxel, "voxel_rule": params.voxel_rule, "spacing_m": spacing, "n_min": n_min,
              "components_before_merge": components, "fragments_merged": sum(len(v) for v in merged.values()),
              "dropped_points": int((labels < 0).sum()), "params": params.model_dump(), "instances": instances}
    return labels.astype(np.int32), record


def group_small_fragments(points: np.ndarray, labels: np.ndarray, n_min: int, gap: float,
                          merged: dict[int, list[int]]) -> np.ndarray:
    """Join components under ``n_min`` points that lie within ``gap`` (m) of each other into one (the
    smallest id of each group; ``merged`` records the others): a chair seen from far in a sparse part of
    the cloud falls apart into fragments none of which is big, so attaching them to a big one keeps none."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    counts = np.bincount(labels)
    small = np.flatnonzero(counts[labels] < n_min)
    if len(small) < 2:
        return labels
    pairs = cKDTree(points[small]).query_pairs(gap, output_type="ndarray")
    a, b = labels[small[pairs[:, 0]]], labels[small[pairs[:, 1]]]
    across = a != b
    if not across.any():
        return labels
    ids, inverse = np.unique(np.concatenate([a[across], b[across]]), return_inverse=True)
    half = across.sum()
    graph = coo_matrix((np.ones(half), (inverse[:half], inverse[half:])), shape=(len(ids), len(ids)))
    _, group = connected_components(graph, directed=False)
    first = np.full(group.max() + 1, np.iinfo(np.int64).max)
    np.minimum.at(first, group, ids)
    remap = np.arange(len(counts))
    remap[ids] = first[group]
    for source, destination in zip(ids.tolist(), remap[ids].tolist()):
        if source != destination:
            merged.setdefault(destination, []).append(source)
    return remap[labels]


def surface_areas(points: np.ndarray, labels: np.ndarray, candidates: np.ndarray, gap: float) -> np.ndarray:
    """Surface each candidate component covers, m^2 (0 for the others): points x (median nearest-neighbour
    spacing, capped at ``gap``)^2. A point count alone shrinks where the cloud is sparser (a far tier); this
    does not, and an isolated point covers nothing."""
    from scipy.spatial import cKDTree

    areas = np.zeros(int(labels.max()) + 1 if len(labels) else 0)
    member = np.flatnonzero(np.isin(labels, candidates))
    if len(member) < 2:
        return areas
    distance = cKDTree(points[member]).query(points[member], k=2)[0][:, 1]
    distance = np.minimum(distance, gap)
    order = np.argsort(labels[member], kind="stable")
    ids, starts, counts = np.unique(labels[member][order], return_index=True, return_counts=True)
    distance = distance[order]  # grouped by component, once
    for label, first, count in zip(ids, starts, counts):
        spacing = float(np.median(distance[first:first + count])) if count > 1 else 0.0
        areas[label] = count * spacing ** 2
    return areas


@stage("instance", version="4", params=InstanceParams, inputs={"lifted": "lift stage folder of <category>.npz"},
       outputs={"instances": "folder: <category>.npz points/colors/labels + instances.json"})
def instance(ctx: StageContext, params: InstanceParams) -> dict[str, Path]:
    """Separate each category's lifted points into instances by 26-connected voxel components."""
    lifted = Path(ctx.inputs["lifted"])
    available = sorted(p.stem for p in lifted.glob("*.npz"))
    categories = params.categories or available
    missing = [c for c in categories if c not in available]
    if missing:
        raise InputError(f"instance: lifted folder has no {missing} (has {available})",
                         hint="lift those categories, or drop them from params.categories")
    out = ctx.output_path("instances")
    out.mkdir()
    document = {}
    for category in ctx.progress.track(categories, desc="categories"):
        with np.load(lifted / f"{category}.npz") as archive:
            points, colors = archive["points"], archive["colors"]
        if len(points) == 0:
            labels, record = np.zeros(0, np.int32), {"instances": [], "note": "no lifted points"}
            ctx.log.warning("instance: %s has no lifted points", category)
        else:
            labels, record = separate(points.astype(np.float64), params, category)
        np.savez(out / f"{category}.npz", points=points, colors=colors, labels=labels)
        document[category] = record
        ctx.figures[f"instances_{category}"] = len(record["instances"])
    (out / "instances.json").write_text(json.dumps(document, indent=1))
    (out / WARNINGS_NAME).write_text(json.dumps(_lift_warnings(lifted), indent=1))
    return {"instances": out}


def _lift_warnings(lifted: Path) -> list[str]:
    """The lift stage's warning lines (lift.json ``warnings``), [] when it has none."""
    try:
        return [str(w) for w in json.loads((lifted / "lift.json").read_text()).get("warnings", [])]
    except (OSError, ValueError, AttributeError):
        return []
