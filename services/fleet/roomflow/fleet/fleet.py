"""Fleet operations: submit every room of a campus file, follow them, report the campus.

All state is in JetStream KV (roomflow_fleets for the fleet, roomflow_runs for each run);
artifacts in the store. Writing the fleet record is compare-and-set, like every run change.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from roomflow.core.bus.state import FLEETS_BUCKET, Conflict, StateBus
from roomflow.core.errors import NotFoundError
from roomflow.core.store.base import ArtifactStore
from roomflow.fleet.campus import Campus, FleetRoom, FleetState, fleet_key, load_campus, resolve
from roomflow.core.runs.client import build_submission, read_run, submit_async
from roomflow.core.runs.state import RunState, Submission
from roomflow.core.runs.config import RunConfig, load_run_config


@dataclass
class SubmitOutcome:
    room: str
    run_id: str
    queued: bool


def room_submissions(campus_file: Path, store: ArtifactStore) -> tuple[Campus, list[tuple[FleetRoom, Submission]]]:
    """Upload each room's capture or scene and build its submission (nothing published yet)."""
    campus = load_campus(campus_file)
    base = load_run_config(resolve(campus_file, campus.config) if campus.config else None)
    pairs = []
    for room in campus.rooms:
        config: RunConfig = base.model_copy(deep=True)
        if room.configurations or campus.configurations:
            config.configurations = list(room.configurations or campus.configurations or [])
        source = resolve(campus_file, room.capture or room.scene or "")
        labels = {"fleet": campus.fleet, "room": room.id, "building": room.building}
        submission = build_submission(source, store, config, labels)
        pairs.append((FleetRoom(id=room.id, building=room.building, occupancy=room.occupancy,
                                floor_area_m2=room.floor_area_m2, source=str(source), run_id=submission.run_id),
                      submission))
    return campus, pairs


async def submit_fleet(bus: StateBus, campus: Campus, pairs: list[tuple[FleetRoom, Submission]]) -> list[SubmitOutcome]:
    """Submit each room (a run that exists and has not failed is not submitted again); record the fleet."""
    outcomes = []
    for room, submission in pairs:
        run_id, queued = await submit_async(bus, submission)
        outcomes.append(SubmitOutcome(room.id, run_id, queued))
    state = FleetState(fleet=campus.fleet, rooms=[room for room, _ in pairs])
    key = fleet_key(campus.fleet)
    for _ in range(20):
        entry = await bus.get(FLEETS_BUCKET, key)
        try:
            if entry is None:
                await bus.create(FLEETS_BUCKET, key, state.model_dump_json().encode())
            else:
                previous = FleetState.model_validate_json(entry.value)
                if [r.model_dump() for r in previous.rooms] == [r.model_dump() for r in state.rooms]:
                    break  # unchanged: keep the first submission time
                await bus.update(FLEETS_BUCKET, key, state.model_dump_json().encode(), entry.revision)
            break
        except Conflict:
            continue
    return outcomes


async def read_fleet(bus: StateBus, fleet: str) -> tuple[FleetState, dict[str, RunState]]:
    entry = await bus.get(FLEETS_BUCKET, fleet_key(fleet))
    if entry is None:
        raise NotFoundError(f"no fleet {fleet!r} in {FLEETS_BUCKET}", hint="submit it with `roomflow fleet submit`")
    state = FleetState.model_validate_json(entry.value)
    runs = {room.id: await read_run(bus, room.run_id) for room in state.rooms}
    return state, runs


def status_lines(state: FleetState, runs: dict[str, RunState]) -> list[str]:
    counts: dict[str, int] = {}
    lines = [f"  {'room':<14} {'building':<10} {'run':<17} {'state':<8} progress"]
    for room in state.rooms:
        run = runs[room.id]
        counts[run.status] = counts.get(run.status, 0) + 1
        lines.append(f"  {room.id:<14} {room.building:<10} {run.run_id:<17} {run.status:<8} "
                     f"{100 * run.progress():3.0f}%" + (f"  {run.error}" if run.error else ""))
    summary = ", ".join(f"{count} {status}" for status, count in sorted(counts.items()))
    return [f"fleet {state.fleet}: {len(state.rooms)} rooms ({summary})", *lines]
