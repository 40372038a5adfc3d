"""`roomflow orchestrator`, `roomflow submit`, `roomflow status`, `roomflow result`."""

from __future__ import annotations

import argparse
import os
import socket
from pathlib import Path

DEFAULT_NATS = os.environ.get("ROOMFLOW_NATS", "nats://127.0.0.1:4222")


def register(commands) -> None:
    service = commands.add_parser("orchestrator", help="serve run submissions: schedule stage jobs on the workers")
    service.add_argument("--nats", default=DEFAULT_NATS, help="NATS server URL (JetStream)")
    service.add_argument("--store", default=os.environ.get("ROOMFLOW_STORE", ""),
                         help="artifact store the workers share (run manifests are written there)")
    service.add_argument("--metrics-port", type=int, default=0, help="Prometheus port (0 = off)")
    service.add_argument("--metrics-host", default="127.0.0.1", help="address of the metrics server")
    service.add_argument("--reconcile", type=float, default=2.0, help="seconds between reconcile passes")
    service.add_argument("--max-attempts", type=int, default=3, help="publications of a step before it fails its run")
    service.set_defaults(func=cmd_orchestrator)

    submit = commands.add_parser("submit", help="upload a capture or scene.json and submit it as a run")
    submit.add_argument("source", help="360 video, frames folder, synth capture folder, or an edited scene.json")
    submit.add_argument("--nats", default=DEFAULT_NATS)
    submit.add_argument("--store", default=os.environ.get("ROOMFLOW_STORE"), required="ROOMFLOW_STORE" not in os.environ,
                        help="artifact store URL shared with the workers")
    submit.add_argument("--config", help="run config (JSON or YAML), as for `roomflow run`")
    submit.add_argument("--backend", action="append", metavar="STAGE=NAME")
    submit.add_argument("--until", help="stop after this stage")
    submit.add_argument("--configuration", action="append", dest="configurations", metavar="NAME")
    submit.add_argument("--label", action="append", metavar="NAME=VALUE", help="a label kept with the run")
    submit.set_defaults(func=cmd_submit)

    status = commands.add_parser("status", help="per-step state, attempts, worker and time of a run")
    status.add_argument("run", help="run id (printed by `roomflow submit`)")
    status.add_argument("--nats", default=DEFAULT_NATS)
    status.add_argument("--json", action="store_true", help="the run's state document")
    status.set_defaults(func=cmd_status)

    result = commands.add_parser("result", help="write a finished run's report.html, scene.json, metrics.json")
    result.add_argument("run")
    result.add_argument("--out", required=True)
    result.add_argument("--nats", default=DEFAULT_NATS)
    result.add_argument("--store", default=os.environ.get("ROOMFLOW_STORE"), required="ROOMFLOW_STORE" not in os.environ)
    result.set_defaults(func=cmd_result)


def cmd_orchestrator(args: argparse.Namespace) -> int:
    from roomflow.orchestrator.engine import OrchestratorConfig
    from roomflow.orchestrator.service import run_orchestrator

    return run_orchestrator(OrchestratorConfig(
        nats_url=args.nats, store_url=args.store, metrics_port=args.metrics_port, metrics_host=args.metrics_host,
        reconcile_s=args.reconcile, max_attempts=args.max_attempts, replica=f"{socket.gethostname()}:{os.getpid()}"))


def cmd_submit(args: argparse.Namespace) -> int:
    from roomflow.core.errors import InputError
    from roomflow.core.store import open_store
    from roomflow.core.runs.client import build_submission, submit_async, with_bus
    from roomflow.core.runs.config import load_run_config

    config = load_run_config(Path(args.config) if args.config else None, args.backend, args.until)
    if args.configurations:
        config.configurations = args.configurations
    labels = {}
    for item in args.label or []:
        if "=" not in item:
            raise InputError(f"--label {item!r} is not NAME=VALUE", hint="e.g. --label room=A101")
        name, value = item.split("=", 1)
        labels[name] = value
    submission = build_submission(Path(args.source), open_store(args.store), config, labels)
    run_id, queued = with_bus(args.nats, lambda bus: submit_async(bus, submission))
    print(run_id)
    if not queued:
        print(f"  (run {run_id} exists already: nothing queued; `roomflow status {run_id}`)", flush=True)
    return 0


def cmd_status(args: argparse.Namespace) -> int:
    from roomflow.core.runs.client import read_run, status_lines, with_bus

    run = with_bus(args.nats, lambda bus: read_run(bus, args.run))
    print(run.model_dump_json(indent=1) if args.json else "\n".join(status_lines(run)))
    return 0 if run.status != "failed" else 1


def cmd_result(args: argparse.Namespace) -> int:
    from roomflow.core.store import open_store
    from roomflow.core.runs.client import read_run, with_bus, write_result

    run = with_bus(args.nats, lambda bus: read_run(bus, args.run))
    for path in write_result(run, open_store(args.store), Path(args.out)):
        print(path)
    return 0 if run.status == "done" else 1
