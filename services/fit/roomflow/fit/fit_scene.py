"""The fit pipeline: instances + room cloud -> Scene (METHOD.md steps 8-11 and 13, and past them).

Order per furniture category: drop points on the floor under them and on the walls (structure in a
mask), re-split what they joined -> heal (link fragments, merge small ones, pair small ones; tables:
also pieces within a larger part's footprint, heal_within_larger) -> merge
tier duplicates -> size classes (drop undersized, split oversized) -> drop flat pieces whose top stays
near the floor (floor patches in a mask) -> rejoin pieces of one object the size classes left apart
(roomflow.fit.healing.rejoin_pieces) -> fit (tables first, procedural, then tables completed from
top strips in line with a row of fitted ones (table_rows); then chairs: front/back from their points
or their row (facing), templates by ICP, dropping chair fragments that lie on a fitted table; recovered
chairs kept when in line with a row of found ones) -> overlap pass on real IoU. Vents become
ceiling patches, people occupants, and the shell and monitor points come from the room cloud. Every
step's counts and time go to the summary.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from pydantic import Field

from roomflow.core.contracts.scene import (MonitorPoint, Occupant, Pose, Provenance, RoomShell, Scene, SceneObject)
from roomflow.core.errors import InputError
from roomflow.core.params import StageParams
from roomflow.fit.chair_fit import (ChairFitSettings, Placement, facing_prior, fit_chair, neighbour_facing,
                                   shows_backrest)
from roomflow.fit.cross_category import chair_surface_tree, share_on_tables, table_surface_tree
from roomflow.fit.duplicates import merge_tier_duplicates
from roomflow.fit.facing import Facing, FacingSettings, decide_facings
from roomflow.fit.fragments import Fragment
from roomflow.fit.healing import fits_one_object, heal, rejoin_pieces
from roomflow.fit.instances_io import CategoryInstances
from roomflow.fit.monitors import default_monitors
from roomflow.fit.overlap import drop_overlaps
from roomflow.fit.sizing import NominalSize, size_filter
from roomflow.fit.shell import floor_heights
from roomflow.fit.table_fit import TableFitSettings, fit_table, top_height
from roomflow.fit.table_rows import tables_from_rows
from roomflow.fit.templates import template_info
from roomflow.fit.vents import VentSettings, fit_vents

log = logging.getLogger(__name__)

KNOWN_CATEGORIES = ("chair", "table", "vent", "person")


class FitParams(StageParams):
    """Fit stage parameters (metres, degrees). METHOD.md's room-height-1 values scaled to a 2.9 m room."""

    chair_templates: list[str] = Field(default=["chair-four-leg", "chair-sled"],
                                       description="asset templates tried for every chair; best fitness wins")
    table_nominal_size: tuple[float, float, float] = Field(default=(1.2, 0.6, 0.75),
                                                           description="expected table extents x, y, z, m")
    person_nominal_size: tuple[float, float, float] = Field(default=(0.5, 0.4, 1.3), description="m")
    delta_gap_chair_m: float = Field(default=0.023, gt=0, description="healing gap for chairs, m")
    delta_gap_table_m: float = Field(default=0.029, gt=0, description="healing gap for tables, m")
    bridge_spacing_m: float | None = Field(default=None, gt=0,
                                           description="bridge point spacing r, m (default: the instances' spacing)")
    merge_radius_m: float = Field(default=0.10, ge=0, description="small fragments join an object this close, m")
    merge_radius_table_m: float = Field(default=0.25, ge=0, description=(
        "the same for tables, m: a sparse top (stereo on a plain surface) comes as strips up to ~20 cm "
        "apart; a neighbouring table never joins (the union must still fit one table)"))
    undersized_ratio: float = Field(default=0.5, gt=0, lt=1, description="below this x nominal: false positive")
    oversize_ratio: float = Field(default=1.5, gt=1, description=">= this x nominal along an axis: split")
    min_points: int = Field(default=30, ge=1, description="fewer points: false positive")
    split_rule: dict[str, Literal["gaps", "kmeans", "top-gaps"]] = Field(
        default={"chair": "gaps", "table": "top-gaps"}, description=(
            "per category, how an oversized fragment is split: gaps where the point density along the row "
            "shows the gaps between objects (roomflow.fit.rows; kmeans where it is flat), kmeans into "
            "nominal-pitch segments, or top-gaps only where the top has a gap (tables come 0.7-2 m long; "
            "two tables end to end leave a gap); each segment is flagged split_gaps or split_pitch"))
    heal_within_larger: list[str] = Field(default=["table"], description=(
        "categories whose healing also joins a union larger than one nominal object when it stays within "
        "its largest part's footprint (+ the healing gap; roomflow.fit.healing.plausible_group): tables "
        "come 0.7-2 m long and the size classes keep a gapless top whole (top-gaps), so the legs under a "
        "top longer or wider than 1.25 x nominal rejoin it; left apart, two legs and a few edge points "
        "passed the size classes as a table of their own"))
    thin_ratio: dict[str, float] = Field(default={"chair": 0.0, "table": 0.3},
                                         description="per category: footprint short side under this x nominal is "
                                                     "no object (0 for chairs: a lone backrest above a table is one)")
    strip_floor_m: dict[str, float] = Field(default={"table": 0.05, "chair": 0.015},
                                            description="per category: drop points this close above the floor "
                                                        "(floor seen through a mask), m")
    strip_wall_m: float = Field(default=0.03, ge=0, description="furniture points this close to a wall are "
                                                                "structure seen through a mask, dropped, m")
    min_top_ratio: dict[str, float] = Field(default={"chair": 0.4, "table": 0.5},
                                            description="per category: an object's top must reach this x nominal "
                                                        "height above its floor (else a floor patch, dropped)")
    tables_from_rows: bool = Field(default=True, description=(
        "table-top strips the size classes dropped, flat at the top height of a row of fitted tables and in "
        "line with it, become that row's table (flagged from_row, low_confidence): roomflow.fit.table_rows"))
    row_facing: bool = Field(default=True, description=(
        "decide a chair's front/back from its row where its own points leave it open (a backrest seen "
        "without its seat): roomflow.fit.facing; off: the chair's own prior, else its neighbours' yaws"))
    row_confirms_min: int = Field(default=2, ge=0, description=(
        "a chair from recovered points whose fit is not confident is kept (flagged in_row, low_confidence) "
        "when its row holds at least this many other chairs the instance stage found; 0: dropped as before"))
    rejoin_pieces: list[str] = Field(default=["chair"], description=(
        "categories where, after the size classes, a piece that is not object-sized joins the closest "
        "fragment within the merge radius when the two fit one object without their stray points "
        "(roomflow.fit.healing.rejoin_pieces): a seat cut off a fused row or split from its backrest is "
        "no chair of its own (tables: two small tables side by side would fit one nominal table)"))
    rejoin_trim: float = Field(default=0.02, ge=0, lt=0.5, description=(
        "share of points at each end of every axis that rejoin_pieces leaves out of the extents (stray points)"))
    merge_tier_duplicates: bool = Field(default=True, description="merge stacked seat/back parts (tiers)")
    duplicate_max_gap_m: float = Field(default=0.25, gt=0, description="m")
    max_iterations: int = Field(default=500, ge=1, description="K_icp, ICP iterations per start")
    voxel_m: float = Field(default=0.01, gt=0, description="ICP target voxel, m (>= point spacing)")
    fit_distance_m: float | None = Field(default=None, gt=0,
                                         description="ICP correspondence / inlier distance, m (default 3 x voxel)")
    tau_fit_chair: float = Field(default=0.05, ge=0, le=1, description="chairs below this fitness: low_confidence")
    tau_fit_table: float = Field(default=0.3, ge=0, le=1, description="tables below this fitness: low_confidence")
    on_table_distance_m: float = Field(default=0.03, gt=0, description="a chair point this close to a fitted "
                                                                       "table's surface lies on the table, m")
    on_table_share: float = Field(default=0.5, gt=0, le=1, description="chair fragments with this share of "
                                                                       "points on a table are the table: dropped")
    iou_threshold: float = Field(default=0.3, gt=0, le=1, description="overlap pass: real 3-D IoU")
    iou_threshold_by_category: dict[str, float] = Field(default={"chair": 0.1}, description=(
        "overlap pass, per category (else iou_threshold): chairs do not interpenetrate. Measured: real neighbouring "
        "chairs <= 0.067 (classroom-chairs, demo chain; <= 0.03 in the other rooms), duplicates 0.11-0.29"))
    exhaust_aspect_ratio: float = Field(default=1.5, gt=1,
                                        description="vent long/short side >= this: exhaust, else supply")
    monitor_height_m: float = Field(default=1.1, gt=0, description="monitor height above the local floor, m")
    keep_unconfirmed: list[str] = Field(default=["table"], description=(
        "categories whose objects from recovered points are kept (flagged low_confidence, for review) "
        "when their fit is not confident: a table-sized fragment at table height is a table even when "
        "its sparse top fits poorly; elsewhere such objects are dropped"))
    recover_dropped: bool = Field(default=True, description="re-use points the instance stage dropped (label -1) "
                                                           "as fragments for healing and size classes")
    ignore_categories: list[str] = Field(default_factory=list, description="instance categories to skip")
    write_stl: bool = Field(default=False, description="also write one STL per object + furniture.stl")


@dataclass
class FitReport:
    """Counts and timings of a fit run (goes into summary.json)."""

    steps: dict[str, dict] = field(default_factory=dict)
    timings_s: dict[str, float] = field(default_factory=dict)


def _floor_for(fragment: Fragment, shell: RoomShell) -> float:
    """Floor level (m) an object stands on: of the floor levels under its points (a tier only where it
    spans them), the highest one below its lowest points (+5 cm)."""
    levels = np.unique(floor_heights(shell, fragment.points[:, :2]))
    low = float(np.quantile(fragment.points[:, 2], 0.01))
    candidates = levels[levels <= low + 0.05]
    return float(candidates.max()) if len(candidates) else float(levels.min())


def on_risers(points: np.ndarray, shell: RoomShell, clearance_m: float) -> np.ndarray:
    """Boolean per point: within ``clearance_m`` of a tier's riser (the vertical face at its start, from
    the floor below up to its floor), i.e. structure seen through a furniture mask, like a wall."""
    hit = np.zeros(len(points), bool)
    for tier in shell.tiers:
        along = points[:, 0 if tier.axis == "x" else 1]
        below = shell.floor_height_at(*((tier.start - 0.05, 0.0) if tier.axis == "x" else (0.0, tier.start - 0.05)))
        hit |= ((np.abs(along - tier.start) < clearance_m) & (points[:, 2] < tier.floor_z + clearance_m)
                & (points[:, 2] > below - clearance_m))
    return hit


def _without_structure(fragment: Fragment, shell: RoomShell, floor_clearance_m: float, wall_clearance_m: float,
                       voxel_m: float, nominal: NominalSize) -> list[Fragment]:
    """The fragment without points on the floor (within ``floor_clearance_m`` above the floor under them)
    or walls and tier risers (within ``wall_clearance_m``); a fragment larger than one object is then cut into its
    26-connected voxel components (roomflow.core.geometry.components), so objects joined only through
    floor or wall bleed part (one-object fragments stay whole: their thin parts may not touch)."""
    points = fragment.points
    lx, ly, _ = shell.size
    keep = points[:, 2] >= floor_heights(shell, points[:, :2]) + floor_clearance_m
    if wall_clearance_m:
        keep &= ((points[:, 0] > wall_clearance_m) & (points[:, 0] < lx - wall_clearance_m)
                 & (points[:, 1] > wall_clearance_m) & (points[:, 1] < ly - wall_clearance_m))
        keep &= ~on_risers(points, shell, wall_clearance_m)
    if keep.all():
        return [fragment]
    if not keep.any():
        return []
    from roomflow.core.geometry.components import voxel_components

    points, colors = points[keep], fragment.colors[keep]
    stripped = Fragment(points, colors, list(fragment.instance_ids), list(fragment.flags))
    if fits_one_object(stripped, nominal, 1.25):
        return [stripped]
    labels = voxel_components(points, voxel_m)
    return [Fragment(points[labels == k], colors[labels == k], list(fragment.instance_ids), list(fragment.flags))
            for k in range(int(labels.max()) + 1)]


def _top_above_floor(fragment: Fragment, shell: RoomShell, category: str) -> float:
    """Height (m) of the object's top above its floor: a table's dense top level, else the 98th percentile."""
    floor_z = _floor_for(fragment, shell)
    if category == "table":
        return top_height(fragment.points, floor_z) - floor_z
    return float(np.quantile(fragment.points[:, 2], 0.98)) - floor_z


def _prepare(instances: CategoryInstances, nominal: NominalSize, gap: float, merge_radius: float,
             params: FitParams, shell: RoomShell, report: FitReport, duplicates: bool,
             dropped_out: list[Fragment] | None = None) -> list[Fragment]:
    """Structure stripped, healed, tier duplicates merged, sized: the fragments to fit (the undersized
    ones go to ``dropped_out`` when given)."""
    spacing = params.bridge_spacing_m or instances.spacing_m or 0.005
    started = time.perf_counter()
    fragments = instances.fragments
    strip = params.strip_floor_m.get(instances.category, 0.0)
    if strip or params.strip_wall_m:
        voxel = 2.5 * (instances.spacing_m or 0.008)
        fragments = [part for f in fragments
                     for part in _without_structure(f, shell, strip, params.strip_wall_m, voxel, nominal)]
    healed = heal(fragments, nominal, gap, spacing, merge_radius,
                  within_larger=instances.category in params.heal_within_larger)
    healed_at = time.perf_counter()
    merged_pairs = 0
    if duplicates and params.merge_tier_duplicates:
        healed, merged_pairs = merge_tier_duplicates(healed, nominal, lambda x, y: shell.floor_height_at(x, y),
                                                     params.duplicate_max_gap_m)
    kept, dropped = size_filter(healed, nominal, params.undersized_ratio, params.oversize_ratio, params.min_points,
                                thin_ratio=params.thin_ratio.get(instances.category, 0.3),
                                split_rule=params.split_rule.get(instances.category, "kmeans"))
    if dropped_out is not None:
        dropped_out.extend(dropped)
    ratio = params.min_top_ratio.get(instances.category, 0.0)
    standing = [f for f in kept if _top_above_floor(f, shell, instances.category) >= ratio * nominal.height]
    flat = len(kept) - len(standing)
    kept = standing
    pieces = len(kept)
    if instances.category in params.rejoin_pieces:
        kept = rejoin_pieces(kept, nominal, merge_radius, trim=params.rejoin_trim)
    report.timings_s[f"{instances.category}_healing"] = healed_at - started
    report.timings_s[f"{instances.category}_sizing"] = time.perf_counter() - healed_at
    report.steps[instances.category] = {
        "instances_in": len(instances.fragments), "after_healing": len(healed) + merged_pairs,
        "duplicates_merged": merged_pairs, "undersized_dropped": len(dropped), "flat_dropped": flat,
        "split_segments": sum("split" in f.flags for f in kept),
        "split_at_gaps": sum("split_gaps" in f.flags for f in kept),
        "split_by_pitch": sum("split_pitch" in f.flags for f in kept), "rejoined": pieces - len(kept),
        "objects": len(kept)}
    return kept


def fit_scene(instances: dict[str, CategoryInstances], shell: RoomShell, params: FitParams,
              progress=None, name: str = "") -> tuple[Scene, FitReport]:
    """The Scene (with default configurations) and a report, from loaded instances and a fitted shell."""
    report = FitReport()
    unknown = sorted(set(instances) - set(KNOWN_CATEGORIES) - set(params.ignore_categories))
    if unknown:
        raise InputError(f"fit: no template or rule for instance categories {unknown}",
                         hint=f"fit knows {', '.join(KNOWN_CATEGORIES)}; add the others to ignore_categories")
    infos = [template_info(t) for t in params.chair_templates]
    if not infos:
        raise InputError("fit: chair_templates is empty", hint="name at least one chair template")
    chair_nominal = NominalSize.from_extents(tuple(np.max([i.nominal_size for i in infos], axis=0)))
    placements: list[Placement] = []
    fit_distance = params.fit_distance_m or 3 * params.voxel_m
    chair_settings = ChairFitSettings(voxel_m=params.voxel_m, fit_distance_m=fit_distance,
                                      normal_radius_m=5 * params.voxel_m, max_iterations=params.max_iterations,
                                      tau_fit=params.tau_fit_chair)
    table_settings = TableFitSettings(voxel_m=params.voxel_m, fit_distance_m=fit_distance,
                                      normal_radius_m=5 * params.voxel_m, max_iterations=params.max_iterations,
                                      tau_fit=params.tau_fit_table)
    chair_fragments = _prepare(instances["chair"], chair_nominal, params.delta_gap_chair_m, params.merge_radius_m,
                               params, shell, report, duplicates=True) if "chair" in instances else []
    strips: list[Fragment] = []
    tables = _prepare(instances["table"], NominalSize.from_extents(params.table_nominal_size),
                      params.delta_gap_table_m, params.merge_radius_table_m, params, shell, report,
                      duplicates=False, dropped_out=strips) if "table" in instances else []
    started = time.perf_counter()
    table_items = progress.track(tables, desc="fitting tables") if progress is not None else tables
    fitted_tables = [fit_table(fragment, _floor_for(fragment, shell), table_settings) for fragment in table_items]
    # sized on the top: a fragment whose top is a sliver (a leg, an edge seen through a mask) is no table
    smallest_top = params.thin_ratio.get("table", 0.3) * min(params.table_nominal_size[:2])
    placements += [p for p in fitted_tables if min(p.size[:2]) >= smallest_top]
    report.steps["table_thin_top_dropped"] = len(fitted_tables) - len(placements)
    if params.tables_from_rows:
        # strips of a top (dropped above) in line with a row of fitted tables: that row's table
        strips += [f for f, p in zip(tables, fitted_tables) if min(p.size[:2]) < smallest_top]
        fitted = [(p, f.points) for f, p in zip(tables, fitted_tables) if min(p.size[:2]) >= smallest_top]
        completed = tables_from_rows([p for p, _ in fitted], strips, lambda f: _floor_for(f, shell),
                                     table_points=[points for _, points in fitted])
        placements += completed
        report.steps["table_from_row"] = len(completed)
    surfaces = table_surface_tree(placements)
    chairs = [f for f in chair_fragments  # not a table leg or top seen through a chair mask
              if share_on_tables(f.points, surfaces, params.on_table_distance_m) < params.on_table_share]
    report.steps["chair_on_table_dropped"] = len(chair_fragments) - len(chairs)
    floors = [_floor_for(fragment, shell) for fragment in chairs]
    # front/back from each chair's points where they show it, else from its row (roomflow.fit.facing)
    facing_settings = FacingSettings(backrest_band=chair_settings.backrest_band,
                                     backrest_min_ratio=chair_settings.backrest_min_ratio)
    facings = (decide_facings(chairs, floors, chair_nominal.short, facing_settings, height_m=chair_nominal.height)
               if params.row_facing else [Facing(None, "open")] * len(chairs))
    report.steps["chair_facing"] = {source: sum(f.source == source for f in facings)
                                    for source in ("own", "row", "room", "open")}
    # a chair whose facing stays open keeps the facing its own points give (facing_prior), when they
    # show its backrest (a seat alone says nothing of it)
    priors = [(facing.yaw_deg, facing.source) if facing.yaw_deg is not None
              else _own(facing_prior(f.points, z, chair_nominal, chair_settings.backrest_band,
                                     chair_settings.prior_min_offset))
              if shows_backrest(f.points, z, chair_nominal.height, chair_settings.backrest_min_ratio) else None
              for f, z, facing in zip(chairs, floors, facings)]
    in_row = in_confirmed_row(chairs, facings, params.row_confirms_min, chair_nominal.long)
    # chairs with a facing first: the open ones borrow the yaws those fitted to (rows face one way)
    items = sorted(zip(chairs, floors, priors, in_row), key=lambda item: item[2] is None)
    items = progress.track(items, desc="fitting chairs") if progress is not None else items
    clear: list[tuple[tuple[float, float], float]] = []
    chair_started = time.perf_counter()
    for fragment, floor_z, prior, row_member in items:
        decided = prior if isinstance(prior, tuple) else None
        fallback = neighbour_facing(fragment.footprint.centre, clear) if prior is None else None
        placement = fit_chair(fragment, params.chair_templates, chair_nominal, floor_z, chair_settings, fallback,
                              decided=decided)
        if row_member and "recovered" in placement.flags:
            placement.flags = sorted({*placement.flags, "in_row"})
        if prior is not None and "low_confidence" not in placement.flags:
            clear.append((fragment.footprint.centre, placement.yaw_deg))
        placements.append(placement)
    chair_time = time.perf_counter() - chair_started
    # a table whose points mostly lie on a fitted chair is that chair seen through a table mask
    chair_tree = chair_surface_tree([p for p in placements if p.category == "chair"])
    table_points = {id(p): f.points for f, p in zip(tables, fitted_tables)}
    on_chairs = [p for p in placements if p.category == "table" and id(p) in table_points
                 and share_on_tables(table_points[id(p)], chair_tree, params.on_table_distance_m) >= params.on_table_share]
    dropped = {id(p) for p in on_chairs}
    placements = [p for p in placements if id(p) not in dropped]
    report.steps["table_on_chair_dropped"] = len(on_chairs)
    report.timings_s["fitting"] = time.perf_counter() - started
    report.timings_s["per_chair"] = chair_time / len(chairs) if chairs else 0.0
    unconfirmed = [p for p in placements if _unconfirmed(p, params)]
    placements = [p for p in placements if not _unconfirmed(p, params)]
    report.steps["recovered_unconfirmed_dropped"] = len(unconfirmed)
    kept, overlapping = drop_overlaps(placements, params.iou_threshold, params.iou_threshold_by_category)
    report.steps["overlap"] = {"dropped": len(overlapping)}
    objects = _objects(kept, shell)
    patches = []
    if "vent" in instances:
        started = time.perf_counter()
        patches, dropped = fit_vents(instances["vent"].fragments, shell.size[2], shell.size[:2],
                                     VentSettings(exhaust_aspect_ratio=params.exhaust_aspect_ratio))
        report.steps["vent"] = {"instances_in": len(instances["vent"].fragments), "patches": len(patches),
                                "dropped": dropped}
        report.timings_s["vents"] = time.perf_counter() - started
    occupants = _occupants(instances.get("person"), objects, params, report)
    monitors: list[MonitorPoint] = default_monitors(shell, kept, params.monitor_height_m)
    scene = Scene(name=name, shell=shell, patches=patches, objects=objects, occupants=occupants, monitors=monitors,
                  metadata={"fit": {"chair_templates": params.chair_templates}})
    return scene.with_default_configurations(), report


def _own(prior: float | None) -> tuple[float, str] | None:
    return None if prior is None else (prior, "own")


def _unconfirmed(placement: Placement, params: FitParams) -> bool:
    """An object built from recovered points whose fit is not confident, in a category not kept for review,
    and (chairs) not standing in a row of chairs from the instance stage (flag ``in_row``)."""
    return ("recovered" in placement.flags and "low_confidence" in placement.flags
            and "in_row" not in placement.flags and placement.category not in params.keep_unconfirmed)


def in_confirmed_row(chairs: list[Fragment], facings: list[Facing], min_confirmed: int,
                     chair_width_m: float) -> list[bool]:
    """Per chair: its row (roomflow.fit.facing) faces one way and holds at least ``min_confirmed`` OTHER
    chairs that the instance stage found (not 'recovered'), and no chair of the row (found, or a larger
    recovered one already taken) lies within half ``chair_width_m`` of it along the row: a recovered
    backrest in line with them is a chair of that row, not a stray piece or a part of another chair
    (``min_confirmed`` 0: never)."""
    result = [False] * len(chairs)
    if min_confirmed <= 0:
        return result
    taken: dict[int, list[np.ndarray]] = {}
    for fragment, facing in zip(chairs, facings):
        if facing.row is not None and "recovered" not in fragment.flags:
            taken.setdefault(facing.row, []).append(np.asarray(fragment.footprint.centre))
    found = {row: len(centres) for row, centres in taken.items()}
    for index in sorted(range(len(chairs)), key=lambda i: -len(chairs[i])):
        fragment, facing = chairs[index], facings[index]
        if ("recovered" not in fragment.flags or facing.yaw_deg is None
                or found.get(facing.row, 0) < min_confirmed):
            continue
        yaw = math.radians(facing.yaw_deg)
        along = np.array([-math.sin(yaw), math.cos(yaw)])
        centre = np.asarray(fragment.footprint.centre)
        if min(abs(float((c - centre) @ along)) for c in taken[facing.row]) >= 0.5 * chair_width_m:
            result[index] = True
            taken[facing.row].append(centre)
    return result


def _objects(placements: list[Placement], shell: RoomShell) -> list[SceneObject]:
    lx, ly, _ = shell.size
    objects = []
    counters: dict[str, int] = {}
    for placement in sorted(placements, key=lambda p: (p.category, p.position[1], p.position[0])):
        index = counters.get(placement.category, 0)
        counters[placement.category] = index + 1
        x = min(max(placement.position[0], 0.0), lx)
        y = min(max(placement.position[1], 0.0), ly)
        ids = placement.instance_ids
        objects.append(SceneObject(
            id=f"{placement.category}-{index:03d}", category=placement.category, template_id=placement.template_id,
            procedural=placement.procedural, pose=Pose(position=(x, y, placement.position[2]),
                                                        yaw_deg=round(placement.yaw_deg % 360.0, 3)),
            size=placement.size, fitness=min(1.0, max(0.0, placement.fitness)), flags=placement.flags,
            provenance=Provenance(source="fit", instance_id=ids[0] if ids else None, merged_instance_ids=ids[1:])))
    return objects


def _occupants(people: CategoryInstances | None, objects: list[SceneObject], params: FitParams,
               report: FitReport) -> list[Occupant]:
    """People: seated on the nearest chair within 0.4 m, else standing at their footprint centre."""
    if people is None or not people.fragments:
        return []
    nominal = NominalSize.from_extents(params.person_nominal_size)
    healed = heal(people.fragments, nominal, params.delta_gap_chair_m, 0.01, params.merge_radius_m)
    kept, dropped = size_filter(healed, nominal, params.undersized_ratio, 3.0, params.min_points)
    chairs = [o for o in objects if o.category == "chair"]
    taken: set[str] = set()
    occupants = []
    for index, fragment in enumerate(kept):
        cx, cy = fragment.footprint.centre
        nearest = min(chairs, key=lambda c: math.dist(c.pose.position[:2], (cx, cy)), default=None)
        if nearest is not None and nearest.id not in taken and math.dist(nearest.pose.position[:2], (cx, cy)) < 0.4:
            taken.add(nearest.id)
            occupants.append(Occupant(id=f"person-{index:03d}", posture="seated", chair_id=nearest.id))
        else:
            floor_z = float(np.quantile(fragment.points[:, 2], 0.01))
            occupants.append(Occupant(id=f"person-{index:03d}", posture="standing",
                                      pose=Pose(position=(cx, cy, max(floor_z, 0.0)), yaw_deg=0.0)))
    report.steps["person"] = {"instances_in": len(people.fragments), "occupants": len(occupants),
                              "undersized_dropped": len(dropped)}
    return occupants
