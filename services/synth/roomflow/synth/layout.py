"""Scene generator: a RoomSpec + seed -> the true Scene, its wall markers and openings.

Chairs get yaw variation and position noise (drawn again when a draw would collide); every
impossible spec (an object outside the room or straddling a tier edge, overlapping objects, a
zero size, a marker or opening off its wall) raises InputError before anything is rendered.
"""

from __future__ import annotations

import logging
import math

import numpy as np
from pydantic import BaseModel, Field, ValidationError

from roomflow.core import assets
from roomflow.core.contracts.capture import MarkerRecord
from roomflow.core.contracts.scene import (
    MonitorPoint, Occupant, Pose, ProceduralTable, Provenance, RoomShell, Scene, SceneObject, Tier, VentPatch,
)
from roomflow.core.errors import InputError
from roomflow.core.occupancy import choose_chairs
from roomflow.synth.spec import (
    EXHAUST_SIZE_M, SUPPLY_SIZE_M, ChairRowsLayout, MarkerSpec, RoomSpec, TableRowsLayout, TierSeatsLayout,
)

log = logging.getLogger(__name__)

FACING_YAW_DEG = {"+x": 0.0, "+y": 90.0, "-x": 180.0, "-y": -90.0}
OVERLAP_TOLERANCE_M = 0.005
MONITOR_HEIGHT_M = 1.1


class WallOpening(BaseModel):
    """A door or window patch on a wall (truth), corners TL, TR, BR, BL seen from inside, room frame."""

    kind: str
    wall: str
    corners: list[tuple[float, float, float]]


class SynthRoom(BaseModel):
    """The generated truth: the Scene plus what only the renderer needs."""

    scene: Scene
    markers: list[MarkerRecord] = Field(default_factory=list)
    openings: list[WallOpening] = Field(default_factory=list)
    render_occupants: bool = False


def wall_frame(wall: str, lx: float, ly: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(left end (x, y), unit right vector, unit inward normal, length) of a wall seen from inside."""
    frames = {
        "x0": ((0.0, 0.0), (0.0, 1.0), (1.0, 0.0), ly),
        "x1": ((lx, ly), (0.0, -1.0), (-1.0, 0.0), ly),
        "y0": ((lx, 0.0), (-1.0, 0.0), (0.0, 1.0), lx),
        "y1": ((0.0, ly), (1.0, 0.0), (0.0, -1.0), lx),
    }
    left, right, normal, length = frames[wall]
    return np.array(left), np.array(right), np.array(normal), length


def wall_rect_corners(wall: str, s: float, z_centre: float, width: float, height: float,
                      lx: float, ly: float) -> list[tuple[float, float, float]]:
    """Corners (TL, TR, BR, BL, seen from inside) of a width x height rectangle centred at (s, z) on a wall."""
    left, right, _, _ = wall_frame(wall, lx, ly)
    centre = left + right * s
    corners = []
    for ds, dz in ((-0.5, 0.5), (0.5, 0.5), (0.5, -0.5), (-0.5, -0.5)):
        xy = centre + right * ds * width
        corners.append((float(xy[0]), float(xy[1]), float(z_centre + dz * height)))
    return corners


def footprint(position: tuple[float, float], yaw_deg: float, size_xy: tuple[float, float]) -> np.ndarray:
    """(4, 2) corners of an object's footprint rectangle in the room frame."""
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    half = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * np.asarray(size_xy) / 2
    return half @ np.array([[c, s], [-s, c]]) + np.asarray(position)


def rectangles_overlap(a: np.ndarray, b: np.ndarray, tolerance: float = OVERLAP_TOLERANCE_M) -> bool:
    """Separating-axis test of two convex quads; True when they interpenetrate by more than tolerance."""
    for quad in (a, b):
        for i in range(2):
            edge = quad[i + 1] - quad[i]
            axis = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)
            pa, pb = a @ axis, b @ axis
            if min(pa.max(), pb.max()) - max(pa.min(), pb.min()) <= tolerance:
                return False
    return True


def _footprint_size(obj_template: str | None, procedural: ProceduralTable | None) -> tuple[float, float]:
    if procedural is not None:
        return procedural.top_length, procedural.top_width
    info = assets.template_info(obj_template)  # InputError for unknown ids
    return info.size[0], info.size[1]


class _Placer:
    """Accumulates object placements and checks each against the room and the others."""

    def __init__(self, spec: RoomSpec, shell: RoomShell, rng: np.random.Generator) -> None:
        self.spec, self.shell, self.rng = spec, shell, rng
        self.objects: list[SceneObject] = []
        self.footprints: list[np.ndarray] = []

    def problem(self, quad: np.ndarray, height: float, skip: int | None = None) -> str | None:
        lx, ly, h = self.shell.size
        if quad[:, 0].min() < -1e-6 or quad[:, 0].max() > lx + 1e-6 or quad[:, 1].min() < -1e-6 or quad[:, 1].max() > ly + 1e-6:
            return f"its footprint {np.round(quad.min(0), 3).tolist()}..{np.round(quad.max(0), 3).tolist()} m leaves the room 0..{lx} x 0..{ly} m"
        floors = {round(self.shell.floor_height_at(*np.clip(p, 1e-6, None)), 6) for p in quad}
        if len(floors) > 1:
            return f"it straddles a tier edge (floor heights {sorted(floors)} m under its footprint)"
        if floors.pop() + height > h:
            return f"it is taller than the room ({height} m above its floor, ceiling at {h} m)"
        for index, other in enumerate(self.footprints):
            if index != skip and rectangles_overlap(quad, other):
                return f"it overlaps {self.objects[index].id}"
        return None

    def add(self, object_id: str, category: str, position: tuple[float, float], yaw_deg: float,
            template_id: str | None = None, procedural: ProceduralTable | None = None, jitter: bool = False) -> SceneObject:
        size_xy = _footprint_size(template_id, procedural)
        height = procedural.height if procedural is not None else assets.template_info(template_id).size[2]
        chosen = (position, yaw_deg)
        if jitter and (self.spec.position_jitter_m > 0 or self.spec.yaw_jitter_deg > 0):
            for _ in range(30):
                dx, dy = self.rng.normal(scale=self.spec.position_jitter_m, size=2)
                dyaw = float(self.rng.normal(scale=self.spec.yaw_jitter_deg))
                candidate = ((position[0] + dx, position[1] + dy), yaw_deg + dyaw)
                if self.problem(footprint(candidate[0], candidate[1], size_xy), height) is None:
                    chosen = candidate
                    break
        (x, y), yaw = chosen
        quad = footprint((x, y), yaw, size_xy)
        problem = self.problem(quad, height)
        if problem is not None:
            raise InputError(f"spec {self.spec.name!r}: object {object_id} ({category}) at ({x:.3f}, {y:.3f}) m: {problem}",
                             hint="move or shrink the object / layout region so every object fits without overlap")
        z = self.shell.floor_height_at(x, y)
        size = (*size_xy, height)
        try:
            obj = SceneObject(id=object_id, category=category, template_id=template_id, procedural=procedural,
                              pose=Pose(position=(float(x), float(y), float(z)), yaw_deg=float((yaw + 180) % 360 - 180)),
                              size=size, provenance=Provenance(source="synth"))
        except ValidationError as error:
            raise InputError(f"spec {self.spec.name!r}: object {object_id}: {error.errors()[0]['msg']}",
                             hint="every size must be a positive number of metres") from None
        self.objects.append(obj)
        self.footprints.append(quad)
        return obj


def _spread(lo: float, hi: float, count: int) -> np.ndarray:
    return np.array([(lo + hi) / 2]) if count == 1 else np.linspace(lo, hi, count)


def _facing_vector(facing: str) -> np.ndarray:
    yaw = math.radians(FACING_YAW_DEG[facing])
    return np.array([math.cos(yaw), math.sin(yaw)])


def _table_rows(layout: TableRowsLayout, placer: _Placer, counters: dict[str, int]) -> None:
    facing = _facing_vector(layout.facing)
    along = np.array([-facing[1], facing[0]])  # the table's long axis
    table_yaw = math.degrees(math.atan2(along[1], along[0]))
    chair_depth = assets.template_info(layout.chair_template).size[0]
    region = layout.region
    horizontal = abs(facing[1]) > 0.5
    xs = _spread(region.x0, region.x1, layout.tables_per_row if horizontal else layout.rows)
    ys = _spread(region.y0, region.y1, layout.rows if horizontal else layout.tables_per_row)
    for x in xs:
        for y in ys:
            counters["table"] += 1
            placer.add(f"table_{counters['table']:03d}", "table", (float(x), float(y)), table_yaw, procedural=layout.table)
            back = np.array([x, y]) - facing * (layout.table.top_width / 2 + layout.chair_gap_m + chair_depth / 2)
            for k in range(layout.chairs_per_table):
                offset = ((k + 0.5) / layout.chairs_per_table - 0.5) * layout.table.top_length
                position = back + along * offset
                counters["chair"] += 1
                placer.add(f"chair_{counters['chair']:03d}", "chair", (float(position[0]), float(position[1])),
                           FACING_YAW_DEG[layout.facing], template_id=layout.chair_template, jitter=True)


def _chair_rows(layout: ChairRowsLayout, placer: _Placer, counters: dict[str, int]) -> None:
    region, placed = layout.region, 0
    ys = _spread(region.y0, region.y1, layout.rows)
    xs = _spread(region.x0, region.x1, layout.chairs_per_row)
    for y in ys:
        for x in xs:
            if layout.count is not None and placed >= layout.count:
                return
            counters["chair"] += 1
            placed += 1
            placer.add(f"chair_{counters['chair']:03d}", "chair", (float(x), float(y)), FACING_YAW_DEG[layout.facing],
                       template_id=layout.chair_template, jitter=True)


def tier_list(layout: TierSeatsLayout, room_length: float) -> list[Tier]:
    """The raised steps of a tier-seats layout (steps along y; the last one runs to the back wall)."""
    tiers = []
    for index in range(layout.tiers):
        start = layout.start_y + index * layout.depth_m
        end = room_length if index == layout.tiers - 1 else start + layout.depth_m
        tiers.append(Tier(axis="y", start=start, end=end, floor_z=(index + 1) * layout.rise_m))
    return tiers


def _tier_seats(layout: TierSeatsLayout, placer: _Placer, counters: dict[str, int]) -> None:
    lx = placer.shell.size[0]
    half = layout.seats_per_row // 2
    left = [lx / 2 - layout.aisle_m / 2 - layout.seat_pitch_m * (i + 0.5) for i in range(half)]
    right = [lx / 2 + layout.aisle_m / 2 + layout.seat_pitch_m * (i + 0.5) for i in range(layout.seats_per_row - half)]
    xs = sorted(left + right)
    for tier in placer.shell.tiers:
        y = tier.start + layout.seat_offset_m
        for x in xs:
            counters["chair"] += 1
            placer.add(f"chair_{counters['chair']:03d}", "chair", (float(x), float(y)), FACING_YAW_DEG[layout.facing],
                       template_id=layout.chair_template, jitter=True)


def _floor_along(shell: RoomShell, wall: str, s0: float, s1: float) -> float:
    """Highest floor under a stretch [s0, s1] of a wall, metres."""
    left, right, normal, _ = wall_frame(wall, shell.size[0], shell.size[1])
    heights = []
    for s in np.linspace(s0, s1, 9):
        x, y = left + right * s + normal * 1e-4
        heights.append(shell.floor_height_at(float(x), float(y)))
    return max(heights)


def _wall_rect_problem(shell: RoomShell, wall: str, s: float, z0: float, width: float, height: float) -> str | None:
    lx, ly, h = shell.size
    length = wall_frame(wall, lx, ly)[3]
    if s - width / 2 < -1e-6 or s + width / 2 > length + 1e-6:
        return f"spans {s - width / 2:.3f}..{s + width / 2:.3f} m along wall {wall}, which is 0..{length} m long"
    floor = _floor_along(shell, wall, max(0.0, s - width / 2), min(length, s + width / 2))
    if z0 < floor - 1e-6 or z0 + height > h + 1e-6:
        return f"spans z {z0:.3f}..{z0 + height:.3f} m, outside the wall's {floor:.3f}..{h} m"
    return None


def _intervals_overlap(a: tuple[float, float, float, float], b: tuple[float, float, float, float]) -> bool:
    """(s0, s1, z0, z1) rectangles on one wall overlap?"""
    return a[0] < b[1] and b[0] < a[1] and a[2] < b[3] and b[2] < a[3]


def _auto_markers(spec: RoomSpec, shell: RoomShell, taken: dict[str, list[tuple[float, float, float, float]]]) -> list[MarkerSpec]:
    """``markers_per_wall`` markers per wall, evenly spaced, shifted sideways off doors/windows."""
    lx, ly, _ = shell.size
    next_id = max([m.id for m in spec.markers], default=-1) + 1
    markers, size = [], spec.marker_size_m
    for wall in ("x0", "x1", "y0", "y1"):
        length = wall_frame(wall, lx, ly)[3]
        for k in range(spec.markers_per_wall):
            base = (k + 0.5) / spec.markers_per_wall * length
            for shift in [0.0, *[d * sign for d in np.arange(0.1, 1.5, 0.1) for sign in (1, -1)]]:
                s = base + shift
                if s - size < 0 or s + size > length:
                    continue
                z = _floor_along(shell, wall, s - size / 2, s + size / 2) + spec.marker_height_m + (0.15 if k % 2 else -0.1)
                box = (s - size, s + size, z - size, z + size)
                if not any(_intervals_overlap(box, other) for other in taken.get(wall, [])):
                    break
            markers.append(MarkerSpec(id=next_id, wall=wall, s=float(s), z=float(z), size_m=size))
            taken.setdefault(wall, []).append(box)
            next_id += 1
    return markers


def build_room(spec: RoomSpec, seed: int = 0) -> SynthRoom:
    """Generate the true scene of a spec (deterministic for a seed); InputError for impossible specs."""
    rng = np.random.default_rng(seed)
    lx, ly, h = spec.size
    if any(not math.isfinite(v) or v <= 0 for v in spec.size):
        raise InputError(f"spec {spec.name!r}: room size {spec.size} must be positive metres", hint="give (Lx, Ly, H) > 0")
    tier_layouts = [layout for layout in spec.layouts if isinstance(layout, TierSeatsLayout)]
    if len(tier_layouts) > 1:
        raise InputError(f"spec {spec.name!r}: more than one tier-seats layout", hint="describe all tiers in one layout")
    try:
        tiers = tier_list(tier_layouts[0], ly) if tier_layouts else []
        shell = RoomShell(kind="tiered" if tiers else "box", size=spec.size, tiers=tiers)
    except (ValidationError, ValueError) as error:
        raise InputError(f"spec {spec.name!r}: impossible room shell: {error}",
                         hint="tiers must fit inside the room length and stay below the ceiling") from None
    placer = _Placer(spec, shell, rng)
    counters = {"chair": 0, "table": 0}
    for item in spec.objects:
        counters[item.category] += 1
        placer.add(f"{item.category}_{counters[item.category]:03d}", item.category, item.position, item.yaw_deg,
                   template_id=item.template_id, procedural=item.procedural)
    for layout in spec.layouts:
        if isinstance(layout, TableRowsLayout):
            _table_rows(layout, placer, counters)
        elif isinstance(layout, ChairRowsLayout):
            _chair_rows(layout, placer, counters)
        else:
            _tier_seats(layout, placer, counters)

    patches: list[VentPatch] = []
    for vent in spec.vents:
        size = SUPPLY_SIZE_M if vent.kind == "supply" else (EXHAUST_SIZE_M[::-1] if vent.rotate else EXHAUST_SIZE_M)
        number = sum(p.kind == vent.kind for p in patches) + 1
        patch = VentPatch(id=f"{vent.kind}_{number:02d}", kind=vent.kind, centre=vent.centre, size=size, provenance="synth")
        (cx, cy), (w, d) = patch.centre, patch.size
        if cx - w / 2 < 0 or cx + w / 2 > lx or cy - d / 2 < 0 or cy + d / 2 > ly:
            raise InputError(f"spec {spec.name!r}: {patch.id} at {vent.centre} leaves the ceiling 0..{lx} x 0..{ly} m",
                             hint="move the vent inside the ceiling")
        for other in patches:
            if rectangles_overlap(footprint(patch.centre, 0, patch.size), footprint(other.centre, 0, other.size)):
                raise InputError(f"spec {spec.name!r}: {patch.id} overlaps {other.id}", hint="move one of the vents")
        patches.append(patch)

    taken: dict[str, list[tuple[float, float, float, float]]] = {}
    openings = []
    for index, opening in enumerate(spec.openings):
        problem = _wall_rect_problem(shell, opening.wall, opening.s, opening.z0, opening.width, opening.height)
        box = (opening.s - opening.width / 2, opening.s + opening.width / 2, opening.z0, opening.z0 + opening.height)
        if problem is None and any(_intervals_overlap(box, other) for other in taken.get(opening.wall, [])):
            problem = "overlaps another opening"
        if problem:
            raise InputError(f"spec {spec.name!r}: openings[{index}] ({opening.kind} on wall {opening.wall}) {problem}",
                             hint="keep doors and windows inside their wall")
        taken.setdefault(opening.wall, []).append(box)
        openings.append(WallOpening(kind=opening.kind, wall=opening.wall, corners=wall_rect_corners(
            opening.wall, opening.s, opening.z0 + opening.height / 2, opening.width, opening.height, lx, ly)))

    marker_specs = list(spec.markers)
    seen_ids: set[int] = set()
    for index, marker in enumerate(marker_specs):
        problem = _wall_rect_problem(shell, marker.wall, marker.s, marker.z - marker.size_m / 2, marker.size_m, marker.size_m)
        if problem is None and marker.id in seen_ids:
            problem = f"repeats marker id {marker.id}"
        box = (marker.s - marker.size_m / 2, marker.s + marker.size_m / 2, marker.z - marker.size_m / 2, marker.z + marker.size_m / 2)
        if problem is None and any(_intervals_overlap(box, other) for other in taken.get(marker.wall, [])):
            problem = "overlaps a door, window or another marker"
        if problem:
            raise InputError(f"spec {spec.name!r}: markers[{index}] (id {marker.id} on wall {marker.wall}) {problem}",
                             hint="markers must lie fully on their wall, off doors and windows")
        seen_ids.add(marker.id)
        taken.setdefault(marker.wall, []).append(box)
    marker_specs += _auto_markers(spec, shell, taken)
    if any(m.id >= 50 for m in marker_specs):
        raise InputError(f"spec {spec.name!r}: marker ids must be below 50 (DICT_4X4_50)", hint="use fewer markers")
    markers = [MarkerRecord(id=m.id, size_m=m.size_m, corners=wall_rect_corners(m.wall, m.s, m.z, m.size_m, m.size_m, lx, ly))
               for m in marker_specs]

    chairs = [o for o in placer.objects if o.category == "chair"]
    occupants = []
    if spec.occupants.seated > len(chairs):
        raise InputError(f"spec {spec.name!r}: {spec.occupants.seated} seated occupants but only {len(chairs)} chairs",
                         hint="lower occupants.seated")
    for k, chair_id in enumerate(choose_chairs([c.id for c in chairs], spec.occupants.seated, rng)):
        occupants.append(Occupant(id=f"person_{k + 1:03d}", posture="seated", chair_id=chair_id))
    standing_info = assets.template_info("mannequin-standing")
    for k, (x, y, yaw) in enumerate(spec.occupants.standing):
        quad = footprint((x, y), yaw, (0.45, standing_info.size[1]))
        problem = placer.problem(quad, standing_info.size[2])
        if problem:
            raise InputError(f"spec {spec.name!r}: standing occupant {k} at ({x}, {y}) m: {problem}",
                             hint="stand people in free floor space")
        occupants.append(Occupant(id=f"person_{len(occupants) + 1:03d}", posture="standing",
                                  pose=Pose(position=(x, y, shell.floor_height_at(x, y)), yaw_deg=yaw)))

    monitor_xy = spec.monitors if spec.monitors is not None else [(lx / 2, ly / 2)]
    monitors = [MonitorPoint(id=f"monitor_{k + 1}", label="occupied zone, 1.1 m",
                             position=(x, y, shell.floor_height_at(x, y) + MONITOR_HEIGHT_M)) for k, (x, y) in enumerate(monitor_xy)]
    try:
        scene = Scene(name=spec.name, shell=shell, patches=patches, objects=placer.objects, occupants=occupants,
                      monitors=monitors, metadata={"source": "synth", "spec": spec.name, "seed": seed, "scale": 1.0,
                                                   "openings": [o.model_dump(mode="json") for o in openings],
                                                   "markers": [m.model_dump(mode="json") for m in markers]})
    except ValidationError as error:
        raise InputError(f"spec {spec.name!r}: the generated scene is invalid: {error.errors()[0]['msg']}",
                         hint="check monitors, vents and objects lie inside the room") from None
    scene = _free_monitors(scene.with_default_configurations())
    return SynthRoom(scene=scene, markers=markers, openings=openings, render_occupants=spec.occupants.rendered)


def _free_monitors(scene: Scene) -> Scene:
    """Move a monitor that falls inside an occupant or object sideways until it is in free air."""
    meshes = list(assets.scene_meshes(scene).values())
    if not meshes:
        return scene
    monitors = []
    for monitor in scene.monitors:
        position = np.array(monitor.position)
        for step in range(12):
            if not any(m.contains([position])[0] for m in meshes):
                break
            position[0] += 0.3 * (1 if step % 2 == 0 else -1) * (step + 1)
        monitors.append(monitor.model_copy(update={"position": tuple(float(v) for v in position)}))
    return scene.model_copy(update={"monitors": monitors})
