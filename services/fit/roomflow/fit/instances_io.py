"""Reading the instance stage's output folder: ``<category>.npz`` + ``instances.json``.

``<category>.npz``: ``points`` float32 (N,3) room frame metres, ``colors`` uint8 (N,3), ``labels``
int32 (N,) instance id per point, -1 = dropped. ``instances.json``: {category: {voxel_size_m,
spacing_m, instances: [{id, points, bbox_min, bbox_max}]}}.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roomflow.core.errors import InputError
from roomflow.fit.fragments import Fragment


@dataclass
class CategoryInstances:
    category: str
    fragments: list[Fragment]
    spacing_m: float | None


def recover_dropped(points: np.ndarray, colors: np.ndarray, voxel_m: float, first_id: int,
                    min_points: int) -> list[Fragment]:
    """Fragments from the points the instance stage dropped (label -1): their 26-connected voxel
    components (roomflow.core.geometry.components) of at least ``min_points`` points, flagged 'recovered'.

    The instance stage's default drops components under N_min before fit sees them: a sparse chair
    (tucked under a table, seen by few views) or a cut-off leg would be lost. Fit's own healing and
    size classes decide what they are."""
    from roomflow.core.geometry.components import voxel_components

    if len(points) == 0:
        return []
    labels = voxel_components(points, voxel_m)
    order = np.argsort(labels, kind="stable")
    bounds = np.searchsorted(labels[order], np.arange(labels.max() + 2))
    fragments = []
    for component in range(labels.max() + 1):
        members = order[bounds[component]:bounds[component + 1]]
        if len(members) >= min_points:
            fragments.append(Fragment(points[members], colors[members].astype(np.uint8),
                                      [first_id + len(fragments)], ["recovered"]))
    return fragments


def load_instances(folder: Path, recover: bool = True, recover_min_points: int = 30) -> dict[str, CategoryInstances]:
    """Every category's instances as fragments (one per instance id), plus (``recover``) the
    components of the points the instance stage dropped (a category may have none: the scene is then
    the shell without it). InputError on bad input."""
    folder = Path(folder)
    index_path = folder / "instances.json"
    if not index_path.is_file():
        raise InputError(f"fit: {folder} has no instances.json", hint="pass the instance stage's 'instances' folder")
    try:
        index = json.loads(index_path.read_text())
    except json.JSONDecodeError as error:
        raise InputError(f"fit: {index_path} is not valid JSON ({error})", hint="re-run the instance stage") from None
    result: dict[str, CategoryInstances] = {}
    for category, info in index.items():
        path = folder / f"{category}.npz"
        if not path.is_file():
            raise InputError(f"fit: instances.json lists {category!r} but {path.name} is missing",
                             hint="re-run the instance stage")
        with np.load(path) as data:
            missing = {"points", "labels"} - set(data.files)
            if missing:
                raise InputError(f"fit: {path.name} lacks {sorted(missing)}", hint="write points, colors, labels")
            points, labels = np.asarray(data["points"], np.float64), np.asarray(data["labels"])
            colors = np.asarray(data["colors"]) if "colors" in data.files else np.full((len(points), 3), 128, np.uint8)
        if points.ndim != 2 or points.shape[1:] != (3,) or len(labels) != len(points) or len(colors) != len(points):
            raise InputError(f"fit: {path.name}: points {points.shape}, labels {labels.shape}, colors {colors.shape} "
                             "do not agree", hint="points must be (N,3) with one label and colour per point")
        bad = ~np.all(np.isfinite(points), axis=1)
        if bad.any():
            raise InputError(f"fit: {path.name} has {int(bad.sum())} NaN/inf points (first at index "
                             f"{int(np.flatnonzero(bad)[0])})", hint="drop non-finite points in the instance stage")
        fragments = []
        for instance_id in np.unique(labels[labels >= 0]):
            chosen = labels == instance_id
            fragments.append(Fragment(points[chosen], colors[chosen].astype(np.uint8), [int(instance_id)]))
        spacing = info.get("spacing_m") if isinstance(info, dict) else None
        dropped = labels < 0
        if recover and dropped.any():
            voxel = (info.get("voxel_size_m") if isinstance(info, dict) else None) or 2.5 * (spacing or 0.008)
            first = int(labels.max()) + 1 if (~dropped).any() else 0
            fragments += recover_dropped(points[dropped], colors[dropped], float(voxel), first, recover_min_points)
        result[category] = CategoryInstances(category, fragments, float(spacing) if spacing else None)
    return result


def upstream_warnings(folder: Path) -> list[str]:
    """The warning lines the instance stage passed on (``warnings.json``: lift's empty categories), [] if none."""
    path = Path(folder) / "warnings.json"
    try:
        lines = json.loads(path.read_text()) if path.is_file() else []
    except (OSError, json.JSONDecodeError):
        return [f"fit: {path.name} in the instance folder is not readable JSON"]
    return [str(line) for line in lines] if isinstance(lines, list) else []
