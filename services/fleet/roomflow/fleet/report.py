"""The campus report: campus.csv and campus.html, one row per room and configuration, worst first.

Per row: t50, t90 (volume average), room mean age of air, air changes per hour, air change
efficiency, and the outdoor air per person and per floor area against ASHRAE 62.1-2022's
classroom rate (:mod:`roomflow.fleet.ashrae`). Rows are ranked by the ratio of provided to
required outdoor air (lowest first), then by the longer mean age; each links to its room's
report (rooms/<room>/report.html, written by the same code as ``roomflow result``).
"""

from __future__ import annotations

import csv
import html
import json
import logging
from pathlib import Path

from pydantic import BaseModel

from roomflow.core.contracts.scene import Scene
from roomflow.core.store.base import ArtifactStore
from roomflow.fleet.ashrae import ASSUMPTIONS, assess
from roomflow.fleet.campus import FleetState
from roomflow.core.runs.client import metrics_of, write_result
from roomflow.core.runs.state import RunState

log = logging.getLogger("roomflow.fleet")


class CampusRow(BaseModel):
    rank: int = 0
    room: str
    building: str
    configuration: str
    run_id: str
    occupants: int
    floor_area_m2: float
    volume_m3: float
    supply_lps: float
    air_changes_per_hour: float
    t50_s: float | None
    t90_s: float | None
    mean_age_s: float | None
    air_change_efficiency: float | None
    oa_per_person_lps: float
    oa_per_area_lps_m2: float
    required_lps: float
    oa_ratio: float
    meets_62_1: bool
    report: str


COLUMNS = list(CampusRow.model_fields)


def scene_of(run: RunState, store: ArtifactStore) -> Scene | None:
    ref = run.given.get("scene")
    fit = run.steps.get("fit")
    if ref is None and fit is not None and fit.result is not None:
        ref = fit.result.outputs.get("scene")
    return Scene.model_validate_json(store.get_bytes(ref)) if ref is not None else None


def campus_rows(state: FleetState, runs: dict[str, RunState], store: ArtifactStore, out: Path) -> tuple[list[CampusRow], list[str]]:
    """Rows of every finished room (room reports written under out/rooms/); lines for the others."""
    rows, missing = [], []
    for room in state.rooms:
        run = runs[room.id]
        metrics = metrics_of(run, store) if run.status == "done" else None
        if metrics is None:
            missing.append(f"{room.id}: {run.status}" + (f" ({run.error})" if run.error else ""))
            continue
        folder = out / "rooms" / room.id
        write_result(run, store, folder)
        scene = scene_of(run, store)
        area = room.floor_area_m2 or (scene.shell.size[0] * scene.shell.size[1] if scene else 0.0)
        for name, figures in metrics["configurations"].items():
            air = assess(figures["supply_flow_m3s"], room.occupancy, area)
            average = figures["volume_average"]
            rows.append(CampusRow(
                room=room.id, building=room.building, configuration=name, run_id=run.run_id,
                occupants=room.occupancy, floor_area_m2=round(area, 2), volume_m3=round(figures["volume_m3"], 2),
                supply_lps=round(air.outdoor_air_lps, 1), air_changes_per_hour=round(figures["air_changes_per_hour"], 2),
                t50_s=average.get("t50_s"), t90_s=average.get("t90_s"), mean_age_s=figures.get("room_mean_age_s"),
                air_change_efficiency=figures.get("air_change_efficiency"),
                oa_per_person_lps=round(air.per_person_lps, 2), oa_per_area_lps_m2=round(air.per_area_lps_m2, 3),
                required_lps=round(air.required_lps, 1), oa_ratio=round(air.ratio, 3), meets_62_1=air.meets,
                report=f"rooms/{room.id}/report.html"))
    rows.sort(key=lambda row: (row.oa_ratio, -(row.mean_age_s or 0.0), row.room, row.configuration))
    for index, row in enumerate(rows, start=1):
        row.rank = index
    return rows, missing


def write_campus_report(state: FleetState, runs: dict[str, RunState], store: ArtifactStore, out: Path) -> list[CampusRow]:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows, missing = campus_rows(state, runs, store, out)
    with open(out / "campus.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow(row.model_dump())
    (out / "campus.html").write_text(render_html(state.fleet, rows, missing))
    (out / "campus.json").write_text(json.dumps({"fleet": state.fleet, "assumptions": ASSUMPTIONS,
                                                 "rows": [r.model_dump() for r in rows], "unfinished": missing},
                                                indent=1))
    return rows


def _cell(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "<b>no</b>"
    if isinstance(value, float):
        return f"{value:.3g}" if abs(value) < 10 else f"{value:.0f}"
    return html.escape(str(value))


HEADINGS = {"rank": "#", "room": "room", "building": "building", "configuration": "configuration",
            "occupants": "Pz", "floor_area_m2": "Az m²", "supply_lps": "outdoor air L/s",
            "oa_per_person_lps": "L/s per person", "oa_per_area_lps_m2": "L/s per m²", "required_lps": "Voz L/s",
            "oa_ratio": "provided / Voz", "meets_62_1": "meets 62.1", "air_changes_per_hour": "ACH",
            "t50_s": "t50 s", "t90_s": "t90 s", "mean_age_s": "mean age s", "air_change_efficiency": "ACE"}


def render_html(fleet: str, rows: list[CampusRow], missing: list[str]) -> str:
    head = "".join(f"<th>{html.escape(text)}</th>" for text in HEADINGS.values())
    body = []
    for row in rows:
        values = row.model_dump()
        cells = []
        for key in HEADINGS:
            text = _cell(values[key])
            if key == "room":
                text = f'<a href="{html.escape(row.report)}">{text}</a>'
            cells.append(f"<td>{text}</td>")
        body.append(f'<tr class="{"ok" if row.meets_62_1 else "short"}">{"".join(cells)}</tr>')
    unfinished = "".join(f"<li>{html.escape(line)}</li>" for line in missing)
    return f"""<!doctype html>
<html><head><meta charset="utf-8"><title>roomflow campus {html.escape(fleet)}</title>
<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}
td,th{{border:1px solid #ccc;padding:4px 8px;text-align:right}}td:nth-child(2),td:nth-child(3),td:nth-child(4){{text-align:left}}
tr.short{{background:#fde8e8}}tr.ok{{background:#eef8ee}}</style></head><body>
<h1>Campus ventilation: {html.escape(fleet)}</h1>
<p>{len(rows)} room configurations, worst first (lowest outdoor air against the rate, then the longest mean age of air).
t50 / t90: volume-average contaminant clearance times; ACE: air change efficiency (0.5 fully mixed).</p>
<p><b>Rate:</b> {html.escape(ASSUMPTIONS)}.</p>
<table><tr>{head}</tr>
{chr(10).join(body)}
</table>
{f"<h2>Not finished</h2><ul>{unfinished}</ul>" if missing else ""}
</body></html>
"""
