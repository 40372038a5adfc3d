"""The lift stage: per-category 3D points from 2D masks (METHOD.md step 6, roomflow.lift.lifting).

Inputs ``cloud`` (roomflow.core.formats.cloud .npy), ``cameras`` (camera set JSON, same frame as the
cloud), ``masks`` (mask set folder). Outputs:
  ``lifted``: folder, ``<category>.npz`` with ``points`` float32 (N,3), ``colors`` uint8 (N,3),
              ``index`` int64 (N,) into the input cloud (ascending); plus ``lift.json`` (counts, params)
  ``votes``:  folder, ``<category>.npy`` uint16 vote count c_j per input point (input order)
Categories with ``surface='ceiling'`` (vents by default) are voted on a grid of the ceiling plane
instead (roomflow.lift.planar): their points are kept cells (index -1) and their votes are in
``votes/<category>_ceiling.npz`` (points, votes).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field

from roomflow.core.contracts.cameras import CameraSet
from roomflow.core.contracts.loading import load_model
from roomflow.core.errors import InputError
from roomflow.core.formats.cloud import open_cloud, rgb_of, xyz_of
from roomflow.core.formats.masks import read_index
from roomflow.core.params import StageParams
from roomflow.lift.lifting import CategoryRule, lift_categories
from roomflow.lift.planar import lift_on_ceiling
from roomflow.core.stages import StageContext, stage


class CategoryLiftParams(StageParams):
    patch_px: int = Field(ge=1, description="S_patch: patch edge in pixels of a 1200 px wide view (scaled with the width)")
    sigma: float = Field(gt=0, description="depth band half-width in MADs")
    tau_mv: int = Field(ge=1, description="consensus: minimum number of views whose masks hold the point")
    min_vote_ratio: float = Field(default=0.0, ge=0, le=1, description=(
        "consensus also needs votes >= ratio x views whose image holds the point (0 = the published method)"))
    surface: Literal["cloud", "ceiling"] = Field(default="cloud", description=(
        "cloud: vote on the dense cloud's points (the paper); ceiling: vote on a grid of the ceiling plane "
        "(vents: see roomflow.lift.planar)"))


def _default_rules() -> dict[str, CategoryLiftParams]:
    """METHOD.md's S_patch, sigma, tau_mv for chairs and tables; vents like tables (flat, far, seen by fewer
    views: small tau_mv, wide band); persons like chairs (thin limbs, often occluded). min_vote_ratio
    (our addition, see roomflow.lift.lifting) measured on classroom-mixed: 0.45 chairs, 0.5 tables."""
    return {"chair": CategoryLiftParams(patch_px=32, sigma=0.75, tau_mv=10, min_vote_ratio=0.45),
            "table": CategoryLiftParams(patch_px=48, sigma=1.25, tau_mv=5, min_vote_ratio=0.5),
            "vent": CategoryLiftParams(patch_px=48, sigma=1.25, tau_mv=3, min_vote_ratio=0.5, surface="ceiling"),
            "person": CategoryLiftParams(patch_px=32, sigma=0.75, tau_mv=10, min_vote_ratio=0.45)}


class LiftParams(StageParams):
    categories: list[str] | None = Field(default=None, description="categories to lift (default: all in the mask set)")
    rules: dict[str, CategoryLiftParams] = Field(default_factory=_default_rules,
                                                 description="per-category S_patch, sigma, tau_mv")
    required: list[str] = Field(default_factory=lambda: ["chair", "table", "vent"], description=(
        "categories a room is expected to hold: one that lifts to no points is a warning in lift.json that "
        "reaches the scene (others are only logged); never an error"))
    mad_floor: float = Field(default=0.005, ge=0, description="MAD floor, cloud units (metres in the room frame)")
    reference_px: int = Field(default=1200, gt=0, description="view width the patch sizes refer to, px")
    block_points: int = Field(default=65_536, ge=1024, description="points per spatial block (frustum culling unit)")
    ceiling_cell_m: float = Field(default=0.02, gt=0, description="grid cell of ceiling-surface categories, m")


def empty_warning(category: str, index, tau_mv: int, consensus: int) -> str:
    """One line saying why a category lifted to no points (a warning on the scene, never an error)."""
    masks = sum(len(v.scores.get(category, [])) for v in index.views.values())
    cause = "no masks in any view" if masks == 0 else f"{masks} masks, {consensus} points reached tau_mv={tau_mv}"
    return (f"lift: category {category!r} lifted to no points ({cause}); the scene has no {category} "
            f"(denser frames, or a lower rules.{category}.tau_mv, may find them)")


@stage("lift", version="6", params=LiftParams,
       inputs={"cloud": "point cloud .npy", "cameras": "camera set JSON", "masks": "mask set folder"},
       outputs={"lifted": "folder: <category>.npz points/colors/index + lift.json",
                "votes": "folder: <category>.npy uint16 votes per input point"})
def lift(ctx: StageContext, params: LiftParams) -> dict[str, Path]:
    """Per-category points by multi-view mask votes and a per-patch depth band."""
    cloud = open_cloud(ctx.inputs["cloud"])
    if len(cloud) == 0:
        raise InputError("lift: the cloud is empty", hint="check the dense stage output")
    cameras = load_model(CameraSet, ctx.inputs["cameras"])
    masks_dir = Path(ctx.inputs["masks"])
    index = read_index(masks_dir)
    categories = params.categories or list(index.categories)
    for category in categories:
        if category not in index.categories:
            raise InputError(f"lift: category {category!r} is not in the mask set ({index.categories})",
                             hint="segment with that category, or drop it from params.categories")
        if category not in params.rules:
            raise InputError(f"lift: no rule (patch_px, sigma, tau_mv) for category {category!r}",
                             hint="add it to params.rules")
    on_ceiling = [c for c in categories if params.rules[c].surface == "ceiling"]
    rules = {c: CategoryRule(**params.rules[c].model_dump(exclude={"surface"})) for c in categories if c not in on_ceiling}
    result = lift_categories(cloud, cameras, masks_dir, index, rules, params.mad_floor, params.reference_px,
                             params.block_points, scratch=ctx.work_dir / "ordered_xyz.npy", progress=ctx.progress)
    (ctx.work_dir / "ordered_xyz.npy").unlink(missing_ok=True)
    ceiling = {}
    if on_ceiling:
        sample = xyz_of(np.asarray(cloud[np.random.default_rng(0).choice(len(cloud), min(len(cloud), 2_000_000), replace=False)]))
        for category in on_ceiling:
            rule = params.rules[category]
            ceiling[category] = lift_on_ceiling(sample, cameras, masks_dir, index, category, rule.tau_mv,
                                                rule.min_vote_ratio, params.ceiling_cell_m, progress=ctx.progress)
            result.kept[category] = np.zeros(0, dtype=np.int64)
            result.consensus[category] = int(len(ceiling[category].points))
            result.votes[category] = np.zeros(len(cloud), dtype=np.uint16)
    empty = [c for c in categories if not len(result.kept[c]) and not (c in ceiling and len(ceiling[c].points))]
    lines = {c: empty_warning(c, index, params.rules[c].tau_mv, result.consensus[c]) for c in empty}
    warnings = [line for c, line in lines.items() if c in params.required]
    for category, line in lines.items():
        (ctx.log.warning if category in params.required else ctx.log.info)("%s", line)
    lifted_dir, votes_dir = ctx.output_path("lifted"), ctx.output_path("votes")
    lifted_dir.mkdir(), votes_dir.mkdir()
    summary = {"categories": {}, "views": len(index.views), "empty": empty, "warnings": warnings}
    for category in categories:
        if category in ceiling:  # grid cells on the ceiling plane, not input points: index -1
            lifted = ceiling[category]
            np.savez(lifted_dir / f"{category}.npz", points=lifted.points,
                     colors=np.full((len(lifted.points), 3), 220, dtype=np.uint8),
                     index=np.full(len(lifted.points), -1, dtype=np.int64))
            np.savez(votes_dir / f"{category}_ceiling.npz", points=lifted.points, votes=lifted.votes)
            count = int(len(lifted.points))
            extra = {"ceiling_z_m": lifted.ceiling_z, "ceiling_cells": lifted.cells}
        else:
            chosen = result.kept[category]
            records = np.asarray(cloud[chosen])
            np.savez(lifted_dir / f"{category}.npz", points=xyz_of(records), colors=rgb_of(records), index=chosen)
            np.save(votes_dir / f"{category}.npy", result.votes[category])
            count, extra = int(len(chosen)), {}
        summary["categories"][category] = {"points": count, "consensus": result.consensus[category],
                                           **params.rules[category].model_dump(), **extra}
        ctx.figures[f"lifted_{category}"] = count
    (lifted_dir / "lift.json").write_text(json.dumps(summary, indent=1))
    ctx.figures.update(point_views=result.point_views, culled_fraction=round(result.blocks_culled, 4),
                       empty_categories=len(empty))
    return {"lifted": lifted_dir, "votes": votes_dir}
