"""Random rooms: a seed and a kind -> a RoomSpec drawn from wide ranges, built like the presets.

Kinds: ``classroom`` (rows of tables with 1-3 chairs each, facing any wall, plus loose tables and
chairs at any yaw), ``chairs`` (rows of chairs facing any wall, a few side tables, loose chairs),
``tiered`` (3-10 raised steps of random rise and depth with a row of seats each, a lectern table).
Every room gets a grid of supply diffusers, 1-3 exhausts, a door, markers on every wall and a
frame count from the length of its walk (``metres_per_frame``). The rows go through the presets'
own layout builder (roomflow.synth.layout.build_room); loose objects are placed by rejection with
``LOOSE_CLEARANCE_M`` of free floor around each. Deterministic for (seed, kind).

All lengths in metres, room frame (roomflow.synth.spec).
"""

from __future__ import annotations

import math

import numpy as np

from roomflow.core import assets
from roomflow.core.contracts.scene import RoomShell
from roomflow.core.errors import InputError
from roomflow.synth.layout import build_room, footprint, rectangles_overlap
from roomflow.synth.path import serpentine
from roomflow.synth.spec import (
    EXHAUST_SIZE_M, SUPPLY_SIZE_M, ChairRowsLayout, ObjectSpec, OpeningSpec, PathSpec, Region, RoomSpec,
    TableRowsLayout, TierSeatsLayout, VentSpec,
)

KINDS = ("classroom", "chairs", "tiered")
FACINGS = ("+x", "-x", "+y", "-y")
#: free floor kept around a loose object (and between it and the walls), metres
LOOSE_CLEARANCE_M = 0.15
#: default spacing of capture frames along the walk, metres (the presets' 40 frames: about 0.8 m)
METRES_PER_FRAME = 0.8
#: free strip kept along every wall for the camera walk's margin, metres
WALL_STRIP_M = 0.45


def frames_for(size: tuple[float, float, float], path: PathSpec, metres_per_frame: float) -> int:
    """Frames that space the walk of a room ``metres_per_frame`` apart (at least 6)."""
    vertices = serpentine(RoomShell(size=size), path)
    length = float(np.linalg.norm(np.diff(vertices, axis=0), axis=1).sum())
    return max(6, int(math.ceil(length / metres_per_frame)))


def _uniform(rng: np.random.Generator, lo: float, hi: float, digits: int = 2) -> float:
    return round(float(rng.uniform(lo, hi)), digits)


def _table(rng: np.random.Generator, lo: float = 0.7, hi: float = 2.0) -> dict:
    length = _uniform(rng, lo, hi)
    width = _uniform(rng, 0.5, min(0.9, length))
    return {"top_length": length, "top_width": width, "height": _uniform(rng, 0.70, 0.78)}


def _vents(rng: np.random.Generator, lx: float, ly: float) -> list[VentSpec]:
    """A grid of supplies (1-3 x 1-3, about one per 8 m^2) and 1-3 exhausts near walls and corners."""
    nx = int(np.clip(round(lx / 3.0), 1, 3))
    ny = int(np.clip(round(ly / 3.0), 1, 3))
    vents = [VentSpec(kind="supply", centre=(round(lx * (i + 0.5) / nx, 2), round(ly * (j + 0.5) / ny, 2)))
             for i in range(nx) for j in range(ny)]
    boxes = [footprint(v.centre, 0, SUPPLY_SIZE_M) for v in vents]
    exhausts = int(rng.integers(1, 4))
    for _ in range(200):
        if exhausts == 0:
            break
        rotate = bool(rng.integers(0, 2))
        w, d = EXHAUST_SIZE_M[::-1] if rotate else EXHAUST_SIZE_M
        x = float(rng.choice([w / 2 + 0.2, lx - w / 2 - 0.2, rng.uniform(w / 2 + 0.2, lx - w / 2 - 0.2)]))
        y = float(rng.choice([d / 2 + 0.2, ly - d / 2 - 0.2, rng.uniform(d / 2 + 0.2, ly - d / 2 - 0.2)]))
        box = footprint((x, y), 0, (w + 0.2, d + 0.2))
        if any(rectangles_overlap(box, other) for other in boxes):
            continue
        vents.append(VentSpec(kind="exhaust", centre=(round(x, 2), round(y, 2)), rotate=rotate))
        boxes.append(box)
        exhausts -= 1
    return vents


def _loose(rng: np.random.Generator, spec: RoomSpec, tables: int, chairs: int, y_max: float | None = None,
           wall_strip: float = WALL_STRIP_M, longest_table: float = 1.6) -> RoomSpec:
    """``spec`` plus up to ``tables`` loose tables and ``chairs`` loose chairs at any yaw (some at 45 deg),
    each on free floor: its footprint grown by LOOSE_CLEARANCE_M overlaps nothing already built."""
    lx, ly, _ = spec.size
    placed = [footprint(o.pose.position[:2], o.pose.yaw_deg, o.size[:2]) for o in build_room(spec, 0).scene.objects]
    objects = list(spec.objects)
    wanted = [("table", None)] * tables + [("chair", str(rng.choice(["chair-four-leg", "chair-sled"])))] * chairs
    for category, template in wanted:
        procedural = _table(rng, 0.7, longest_table) if category == "table" else None
        size = (procedural["top_length"], procedural["top_width"]) if procedural else assets.template_info(template).size[:2]
        for _ in range(300):
            yaw = float(rng.choice([45.0, -45.0, rng.uniform(-180, 180)]))
            reach = 0.5 * math.hypot(*size) + LOOSE_CLEARANCE_M + wall_strip
            top = (y_max if y_max is not None else ly) - reach
            if top <= reach or lx - reach <= reach:
                break
            x, y = float(rng.uniform(reach, lx - reach)), float(rng.uniform(reach, top))
            grown = footprint((x, y), yaw, (size[0] + 2 * LOOSE_CLEARANCE_M, size[1] + 2 * LOOSE_CLEARANCE_M))
            if not any(rectangles_overlap(grown, other) for other in placed):
                placed.append(footprint((x, y), yaw, size))
                objects.append(ObjectSpec(category=category, template_id=template, position=(round(x, 3), round(y, 3)),
                                          yaw_deg=round(yaw, 1), procedural=procedural))
                break
    return spec.model_copy(update={"objects": objects})


def _rows_region(rng: np.random.Generator, lx: float, ly: float, facing: str, depth_pitch: float,
                 side_pitch: float) -> tuple[Region, int, int]:
    """A floor rectangle for row centres with a free front strip on the side people look at, and the
    row / per-row counts that fit it at the given pitches (depth: along ``facing``, side: across)."""
    front = _uniform(rng, 1.2, 2.0)
    horizontal = facing in ("+y", "-y")
    across, depth = (lx, ly) if horizontal else (ly, lx)
    margin = WALL_STRIP_M + side_pitch / 2
    per_row = max(1, int((across - 2 * margin) // side_pitch) + 1)
    rows = max(1, int((depth - front - WALL_STRIP_M - depth_pitch) // depth_pitch) + 1)
    span_across = (per_row - 1) * side_pitch
    span_depth = (rows - 1) * depth_pitch
    a0 = (across - span_across) / 2
    d0 = WALL_STRIP_M + depth_pitch / 2 if facing in ("+x", "+y") else front + depth_pitch / 2
    if facing in ("+x", "+y"):  # people look towards the high wall: the free strip is there
        d0 = depth - front - depth_pitch / 2 - span_depth
    box = (a0, d0, a0 + span_across, d0 + span_depth)
    region = Region(x0=box[0], y0=box[1], x1=box[2], y1=box[3]) if horizontal else \
        Region(x0=box[1], y0=box[0], x1=box[3], y1=box[2])
    region = Region(**{k: round(v, 3) for k, v in region.model_dump().items()})
    return region, rows, per_row


def _base(name: str, size: tuple[float, float, float], rng: np.random.Generator, metres_per_frame: float,
          door_wall: str | None = None) -> dict:
    lx, ly, _ = size
    path = PathSpec(lane_spacing_m=1.2)
    wall = door_wall or str(rng.choice(["x0", "x1", "y0", "y1"]))
    length = ly if wall in ("x0", "x1") else lx
    return {"name": name, "size": size, "vents": _vents(rng, lx, ly),
            "openings": [OpeningSpec(kind="door", wall=wall, s=round(float(rng.uniform(0.8, length - 0.8)), 2),
                                     z0=0.0, width=0.9, height=2.05)],
            "markers_per_wall": 2 if max(lx, ly) < 9 else 3, "marker_size_m": 0.2, "path": path,
            "frames": frames_for(size, path, metres_per_frame)}


def _classroom(rng: np.random.Generator, name: str, metres_per_frame: float) -> RoomSpec:
    size = (_uniform(rng, 5.0, 9.0), _uniform(rng, 5.0, 9.5), _uniform(rng, 2.6, 3.6))
    facing = str(rng.choice(FACINGS))
    table = _table(rng)
    chair = str(rng.choice(["chair-four-leg", "chair-sled"]))
    chair_width = assets.template_info(chair).size[1]
    most = max(1, min(3, int(table["top_length"] // (chair_width + 0.08))))
    chairs = int(rng.integers(1, most + 1))
    depth_pitch = table["top_width"] + 0.07 + assets.template_info(chair).size[0] + _uniform(rng, 0.5, 0.9)
    side_pitch = table["top_length"] + _uniform(rng, 0.15, 0.6)
    region, rows, per_row = _rows_region(rng, size[0], size[1], facing, depth_pitch, side_pitch)
    rows, per_row = min(rows, int(rng.integers(2, 6))), min(per_row, int(rng.integers(2, 5)))
    region = _shrink(region, facing, rows, per_row, depth_pitch, side_pitch)
    layout = TableRowsLayout(region=region, rows=rows, tables_per_row=per_row, table=table, chairs_per_table=chairs,
                             chair_template=chair, facing=facing)
    spec = RoomSpec(layouts=[layout], **_base(name, size, rng, metres_per_frame))
    return _loose(rng, spec, tables=int(rng.integers(1, 3)), chairs=int(rng.integers(1, 4)))


def _shrink(region: Region, facing: str, rows: int, per_row: int, depth_pitch: float, side_pitch: float) -> Region:
    """The region re-centred on its middle for fewer rows / tables per row than fit."""
    horizontal = facing in ("+y", "-y")
    cx, cy = (region.x0 + region.x1) / 2, (region.y0 + region.y1) / 2
    span_x = (per_row - 1) * side_pitch if horizontal else (rows - 1) * depth_pitch
    span_y = (rows - 1) * depth_pitch if horizontal else (per_row - 1) * side_pitch
    return Region(x0=round(cx - span_x / 2, 3), y0=round(cy - span_y / 2, 3), x1=round(cx + span_x / 2, 3),
                  y1=round(cy + span_y / 2, 3))


def _chairs(rng: np.random.Generator, name: str, metres_per_frame: float) -> RoomSpec:
    size = (_uniform(rng, 5.0, 9.0), _uniform(rng, 5.0, 9.5), _uniform(rng, 2.6, 3.6))
    facing = str(rng.choice(FACINGS))
    chair = str(rng.choice(["chair-four-leg", "chair-sled"]))
    width = assets.template_info(chair).size[1]
    depth_pitch, side_pitch = _uniform(rng, 0.85, 1.2), _uniform(rng, width + 0.12, width + 0.4)
    region, rows, per_row = _rows_region(rng, size[0], size[1], facing, depth_pitch, side_pitch)
    rows, per_row = min(rows, int(rng.integers(3, 7))), min(per_row, int(rng.integers(4, 9)))
    region = _shrink(region, facing, rows, per_row, depth_pitch, side_pitch)
    count = int(rng.integers(max(1, rows * per_row - 3), rows * per_row + 1))
    if facing in ("+x", "-x"):  # the layout's rows run along x: people facing +-x sit in its columns
        rows, per_row = per_row, rows
    layout = ChairRowsLayout(region=region, rows=rows, chairs_per_row=per_row, count=count, chair_template=chair,
                             facing=facing)
    spec = RoomSpec(layouts=[layout], **_base(name, size, rng, metres_per_frame))
    return _loose(rng, spec, tables=int(rng.integers(1, 4)), chairs=int(rng.integers(1, 4)))


def _tiered(rng: np.random.Generator, name: str, metres_per_frame: float) -> RoomSpec:
    tiers = int(rng.integers(3, 11))
    rise, depth = _uniform(rng, 0.12, 0.4), _uniform(rng, 0.85, 1.2)
    start = _uniform(rng, 2.2, 3.2)
    lx = _uniform(rng, 6.0, 11.0)
    ly = round(start + tiers * depth + _uniform(rng, 0.3, 1.0), 2)
    height = round(max(_uniform(rng, 3.0, 4.5), tiers * rise + 2.3), 2)
    pitch, aisle = _uniform(rng, 0.55, 0.7), _uniform(rng, 0.0, 1.2)
    seats = max(2, int((lx - 2 * WALL_STRIP_M - aisle - 0.2) // pitch))
    seats = min(seats, int(rng.integers(max(2, seats - 6), seats + 1)))
    layout = TierSeatsLayout(tiers=tiers, start_y=start, depth_m=depth, rise_m=rise, seats_per_row=seats,
                             seat_pitch_m=pitch, aisle_m=aisle, seat_offset_m=round(min(0.45, depth - 0.3), 2),
                             chair_template="chair-sled", facing="-y")
    spec = RoomSpec(layouts=[layout], yaw_jitter_deg=3.0, position_jitter_m=0.015,
                    **_base(name, (lx, ly, height), rng, metres_per_frame, door_wall="y0"))
    return _loose(rng, spec, tables=int(rng.integers(1, 3)), chairs=0, y_max=start, wall_strip=0.2, longest_table=1.2)


BUILDERS = {"classroom": _classroom, "chairs": _chairs, "tiered": _tiered}


def random_spec(seed: int, kind: str = "classroom", metres_per_frame: float = METRES_PER_FRAME) -> RoomSpec:
    """The RoomSpec of random room ``seed`` of ``kind`` (deterministic); it builds without error."""
    if kind not in BUILDERS:
        raise InputError(f"unknown random room kind {kind!r}", hint=f"use one of {', '.join(KINDS)}")
    rng = np.random.default_rng([int(seed), KINDS.index(kind), 16])
    spec = BUILDERS[kind](rng, f"random-{kind}-{seed}", metres_per_frame)
    build_room(spec, seed)  # InputError here would be a bug in the ranges above
    return spec
