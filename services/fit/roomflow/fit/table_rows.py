"""Tables completed from their row: a table whose top the cloud holds only as strips (past METHOD.md step 9).

Stereo on a plain table top seen obliquely leaves strips a few cm wide and 10-80 cm long, up to tens
of cm apart; each strip alone is undersized or thinner than a table, so the size classes drop it and
the table goes missing. Classroom tables stand in rows, and rows in a grid. Here:

1. Rows: fitted tables with parallel long axes (within ``row_angle_deg``, modulo 180) whose centres lie
   on one line along that axis (within half the narrower table's width), at least ``min_row_tables``.
   The row's line is the one through their centres (steadier than the yaws fitted to sparse tops).
2. Candidate strips: of the table fragments the size classes dropped (or whose fitted top was a
   sliver), the points at the row's top height (+- ``top_band_m``) inside its band (across the row
   within half its widest table or the room's median width + ``band_margin_m``), at least ``min_top_points`` of them.
3. Along the row, strips join while the gap between them is under ``link_gap`` x the row's table
   length and the group stays within ``max_length`` x that length. A group spanning at least
   ``min_span`` x the length, whose table would overlap no fitted table of the row by more than
   ``max_overlap`` x the length, is a table of that row: the median length and width of the room's
   tables parallel to the row (a room's tables share a size; a row of sparse tops under-sizes them),
   the row's median height, its line's yaw;
   its centre across the row on the row's line; along the row at the column of a fitted table of a
   parallel row whose extent holds the group (+- ``column_tolerance_m``; the grid), else at the
   group's middle. It is flagged ``from_row`` and ``low_confidence`` (for review; its top was not seen
   whole), plus the strips' own flags (``recovered``).

Metres and degrees, room frame (yaw 0 = +x, counter-clockwise).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roomflow.core.contracts.scene import ProceduralTable
from roomflow.fit.chair_fit import Placement
from roomflow.fit.fragments import Fragment
from roomflow.fit.linkage import single_linkage
from roomflow.fit.registration import angle_difference_deg


@dataclass(frozen=True)
class TableRowSettings:
    row_angle_deg: float = 20.0
    min_row_tables: int = 2
    top_band_m: float = 0.03
    min_top_points: int = 30
    band_margin_m: float = 0.15
    link_gap: float = 0.75
    max_length: float = 1.25
    min_span: float = 0.5
    max_overlap: float = 0.1
    column_tolerance_m: float = 0.15


@dataclass
class _Row:
    members: list[Placement]
    yaw_deg: float  # [0, 180)
    origin: np.ndarray  # a point on the row's line, xy
    length: float
    width: float
    band: float  # half-width of the row's band, m (half its widest table)
    height: float  # top above the floor
    top_z: float  # room frame

    @property
    def along(self) -> np.ndarray:
        yaw = math.radians(self.yaw_deg)
        return np.array([math.cos(yaw), math.sin(yaw)])

    @property
    def across(self) -> np.ndarray:
        a = self.along
        return np.array([-a[1], a[0]])


def _parallel(a: float, b: float, limit: float) -> bool:
    return angle_difference_deg(a, b, period=180.0) <= limit


def _median_axis(yaws: list[float]) -> float:
    """Median of axis directions (deg, modulo 180), in [0, 180)."""
    reference = yaws[0] % 180.0
    return float(np.median([reference + ((y % 180.0 - reference + 90.0) % 180.0 - 90.0) for y in yaws])) % 180.0


def best_window(values: np.ndarray, size: float, step: float = 0.01) -> float:
    """Centre of the ``size``-wide window holding the most ``values`` (the middle of the best run of
    equally good windows), m."""
    centres = np.arange(values.min() - size / 2, values.max() + size / 2 + step, step)
    sorted_values = np.sort(values)
    counts = (np.searchsorted(sorted_values, centres + size / 2, side="right")
              - np.searchsorted(sorted_values, centres - size / 2, side="left"))
    best = np.flatnonzero(counts == counts.max())
    return float(centres[best].mean())


def table_rows(tables: list[Placement], settings: TableRowSettings = TableRowSettings()) -> list[_Row]:
    """Rows of fitted tables (single linkage of parallel tables in line across the room's direction for
    them), at least ``min_row_tables`` each; sized like the room's tables parallel to them."""
    # the room's direction and size for tables parallel to each (a room's tables share them; one
    # row of sparse tops alone under-sizes its tables and tilts its line)
    alike = [[t for t in tables if _parallel(t.yaw_deg, table.yaw_deg, settings.row_angle_deg)] for table in tables]
    direction = [_median_axis([t.yaw_deg for t in group]) for group in alike]
    widths = [float(np.median([t.size[1] for t in group])) for group in alike]

    def in_line(i: int, j: int) -> bool:
        a, b = tables[i], tables[j]
        if not _parallel(a.yaw_deg, b.yaw_deg, settings.row_angle_deg):
            return False
        yaw = math.radians(direction[i])
        across = np.array([-math.sin(yaw), math.cos(yaw)])
        return abs(float((np.asarray(b.position[:2]) - np.asarray(a.position[:2])) @ across)) <= 0.5 * widths[i]

    groups: dict[int, list[int]] = {}
    for i, label in enumerate(single_linkage(len(tables), in_line)):
        groups.setdefault(int(label), []).append(i)
    rows = []
    for members in groups.values():
        if len(members) < settings.min_row_tables:
            continue
        first = members[0]
        centres = np.array([tables[i].position[:2] for i in members])
        width = widths[first]
        rows.append(_Row([tables[i] for i in members], direction[first], np.median(centres, axis=0),
                         float(np.median([t.size[0] for t in alike[first]])), width,
                         0.5 * max(width, *(tables[i].size[1] for i in members)),
                         float(np.median([tables[i].size[2] for i in members])),
                         float(np.median([tables[i].position[2] + tables[i].size[2] for i in members]))))
    return rows


def _top_of(strip: Fragment, row: _Row, settings: TableRowSettings) -> Fragment | None:
    """The strip's points at the row's top height (+- ``top_band_m``) inside its band, or None when
    fewer than ``min_top_points``."""
    keep = np.abs(strip.points[:, 2] - row.top_z) <= settings.top_band_m
    offsets = np.abs((strip.points[:, :2] - row.origin) @ row.across)
    keep &= offsets <= row.band + settings.band_margin_m
    if keep.sum() < settings.min_top_points:
        return None
    return Fragment(strip.points[keep], strip.colors[keep], list(strip.instance_ids), list(strip.flags))


def _groups_along(strips: list[Fragment], row: _Row, settings: TableRowSettings) -> list[tuple[float, float, list[Fragment]]]:
    """(u start, u end, strips) per group of strips along the row (u: m along the row from its origin)."""
    spans = sorted(((float(u.min()), float(u.max()), s) for s in strips
                    for u in [(s.points[:, :2] - row.origin) @ row.along]), key=lambda item: item[0])
    groups: list[tuple[float, float, list[Fragment]]] = []
    for start, end, strip in spans:
        if groups:
            g_start, g_end, members = groups[-1]
            if (start - g_end <= settings.link_gap * row.length
                    and max(end, g_end) - g_start <= settings.max_length * row.length):
                groups[-1] = (g_start, max(end, g_end), members + [strip])
                continue
        groups.append((start, end, [strip]))
    return groups


def _columns(row: _Row, rows: list[_Row], settings: TableRowSettings) -> list[float]:
    """u (along ``row``) of the fitted tables of the other rows parallel to it: the grid's columns."""
    return [float((np.asarray(t.position[:2]) - row.origin) @ row.along) for other in rows if other is not row
            and _parallel(other.yaw_deg, row.yaw_deg, settings.row_angle_deg) for t in other.members]


def tables_from_rows(tables: list[Placement], strips: list[Fragment], floor_of,
                     settings: TableRowSettings = TableRowSettings(),
                     table_points: list[np.ndarray] | None = None) -> list[Placement]:
    """New table placements completed from ``strips`` in the rows of the fitted ``tables``.

    ``floor_of(fragment)`` gives the floor z (m) under a fragment; ``table_points`` (per fitted table,
    its points) place the row across: the table-wide window holding most of the row's top points."""
    rows = table_rows(tables, settings)
    if not rows or not strips:
        return []
    claimed: dict[int, list[Fragment]] = {}
    for strip in strips:
        tops = [(k, top) for k, row in enumerate(rows) for top in [_top_of(strip, row, settings)] if top is not None]
        if tops:
            k, top = min(tops, key=lambda item: abs(float((item[1].points[:, :2].mean(axis=0) - rows[item[0]].origin)
                                                          @ rows[item[0]].across)))
            claimed.setdefault(k, []).append(top)
    points_of = {id(t): p for t, p in zip(tables, table_points or [])}
    added: list[Placement] = []
    for k, members in claimed.items():
        row = rows[k]
        occupied = [float((np.asarray(t.position[:2]) - row.origin) @ row.along) for t in row.members]
        columns = _columns(row, rows, settings)
        tops = [p[np.abs(p[:, 2] - row.top_z) <= settings.top_band_m, :2] for t in row.members
                for p in [points_of.get(id(t))] if p is not None]
        across = np.concatenate([(xy - row.origin) @ row.across for xy in tops + [m.points[:, :2] for m in members]])
        v = best_window(across, row.width)
        for start, end, group in _groups_along(members, row, settings):
            if end - start < settings.min_span * row.length:
                continue
            tolerance = settings.column_tolerance_m
            holding = [c for c in columns if c - row.length / 2 - tolerance <= start
                       and end <= c + row.length / 2 + tolerance]
            along = np.concatenate([(m.points[:, :2] - row.origin) @ row.along for m in group])
            u = (min(holding, key=lambda c: abs(c - 0.5 * (start + end))) if holding
                 else best_window(along, row.length))
            if any(row.length - abs(u - other) > settings.max_overlap * row.length for other in occupied):
                continue
            occupied.append(u)
            centre = row.origin + u * row.along + v * row.across
            floor_z = float(np.median([floor_of(s) for s in group]))
            flags = sorted({flag for s in group for flag in s.flags} | {"from_row", "low_confidence"})
            table = ProceduralTable(top_length=row.length, top_width=row.width, height=row.height,
                                    leg_inset=0.03 if row.width > 0.25 else 0.0)
            added.append(Placement("table", (float(centre[0]), float(centre[1]), floor_z), row.yaw_deg,
                                   (row.length, row.width, row.height), 0.0, procedural=table, flags=flags,
                                   instance_ids=sorted({i for s in group for i in s.instance_ids})))
    return added
