"""`roomflow fleet submit CAMPUS.yaml | status FLEET | report FLEET --out DIR`."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

DEFAULT_NATS = os.environ.get("ROOMFLOW_NATS", "nats://127.0.0.1:4222")


def register(commands) -> None:
    fleet = commands.add_parser("fleet", help="submit, follow and report a campus of rooms")
    actions = fleet.add_subparsers(dest="fleet_command", metavar="ACTION")
    actions.required = True

    def common(parser: argparse.ArgumentParser, store: bool) -> None:
        parser.add_argument("--nats", default=DEFAULT_NATS, help="NATS server URL (JetStream)")
        if store:
            parser.add_argument("--store", default=os.environ.get("ROOMFLOW_STORE"),
                                required="ROOMFLOW_STORE" not in os.environ, help="artifact store shared with the workers")

    submit = actions.add_parser("submit", help="submit every room of a campus file (unchanged rooms queue nothing)")
    submit.add_argument("campus", help="campus.yaml")
    common(submit, store=True)
    submit.add_argument("--wait", action="store_true", help="wait until every room is done or failed")
    submit.add_argument("--timeout", type=float, default=3600.0, help="seconds to --wait")
    submit.set_defaults(func=cmd_submit)

    status = actions.add_parser("status", help="per room: run, state, progress")
    status.add_argument("fleet", help="fleet name (the campus file's `fleet:`) or the campus file")
    common(status, store=False)
    status.set_defaults(func=cmd_status)

    report = actions.add_parser("report", help="campus.csv and campus.html, worst rooms first")
    report.add_argument("fleet", help="fleet name or the campus file")
    report.add_argument("--out", required=True)
    common(report, store=True)
    report.set_defaults(func=cmd_report)


def _fleet_name(text: str) -> str:
    path = Path(text)
    if path.suffix.lower() in {".yaml", ".yml", ".json"} and path.exists():
        from roomflow.fleet.campus import load_campus

        return load_campus(path).fleet
    return text


def cmd_submit(args: argparse.Namespace) -> int:
    from roomflow.core.store import open_store
    from roomflow.fleet.fleet import room_submissions, submit_fleet
    from roomflow.core.runs.client import wait_done, with_bus

    campus, pairs = room_submissions(Path(args.campus), open_store(args.store))
    outcomes = with_bus(args.nats, lambda bus: submit_fleet(bus, campus, pairs))
    for outcome in outcomes:
        print(f"  {outcome.room:<14} {outcome.run_id}  {'queued' if outcome.queued else 'unchanged'}")
    queued = sum(outcome.queued for outcome in outcomes)
    print(f"fleet {campus.fleet}: {queued} run(s) queued, {len(outcomes) - queued} unchanged", flush=True)
    if args.wait:
        runs = wait_done(args.nats, [outcome.run_id for outcome in outcomes], timeout_s=args.timeout)
        failed = [run_id for run_id, run in runs.items() if run.status != "done"]
        print(f"fleet {campus.fleet}: {len(runs) - len(failed)} done, {len(failed)} failed")
        return 1 if failed else 0
    return 0


def cmd_status(args: argparse.Namespace) -> int:
    from roomflow.fleet.fleet import read_fleet, status_lines
    from roomflow.core.runs.client import with_bus

    state, runs = with_bus(args.nats, lambda bus: read_fleet(bus, _fleet_name(args.fleet)))
    print("\n".join(status_lines(state, runs)))
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from roomflow.core.store import open_store
    from roomflow.fleet.fleet import read_fleet
    from roomflow.fleet.report import write_campus_report
    from roomflow.core.runs.client import with_bus

    state, runs = with_bus(args.nats, lambda bus: read_fleet(bus, _fleet_name(args.fleet)))
    out = Path(args.out)
    rows = write_campus_report(state, runs, open_store(args.store), out)
    print(f"{'#':>3} {'room':<12} {'configuration':<16} {'OA L/s':>7} {'L/s/p':>6} {'L/s/m2':>7} {'Voz':>6} "
          f"{'ratio':>6} {'ACH':>6} {'t50 s':>7} {'t90 s':>7} {'age s':>7} {'ACE':>5}")
    for row in rows:
        def f(value, digits=0):
            return "-" if value is None else f"{value:.{digits}f}"

        print(f"{row.rank:>3} {row.room:<12} {row.configuration:<16} {row.supply_lps:>7.1f} "
              f"{row.oa_per_person_lps:>6.2f} {row.oa_per_area_lps_m2:>7.3f} {row.required_lps:>6.1f} "
              f"{row.oa_ratio:>6.2f} {row.air_changes_per_hour:>6.2f} {f(row.t50_s):>7} {f(row.t90_s):>7} "
              f"{f(row.mean_age_s):>7} {f(row.air_change_efficiency, 2):>5}")
    print(f"campus report: {out / 'campus.html'}, {out / 'campus.csv'}")
    return 0
