"""`roomflow run CAPTURE --out DIR [--until STAGE] [--backend STAGE=NAME ...] [--config FILE]`."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(commands) -> None:
    parser = commands.add_parser("run", help="run the whole pipeline on a capture and write report.html",
                                 description="CAPTURE is a 360 video (MP4), a folder of equirect frames, or a "
                                             "`roomflow synth` output folder (its truth is then evaluated).")
    parser.add_argument("capture", help="360 video, frames folder, or synth capture folder")
    parser.add_argument("--out", required=True, help="output folder (store, report.html, report.json, scene.json)")
    parser.add_argument("--until", help="stop after this stage (ingest sfm nerf segment lift instance fit mesh solve metrics)")
    parser.add_argument("--backend", action="append", metavar="STAGE=NAME",
                        help="pick a backend, e.g. nerf=oracle, segment=oracle, sfm=oracle")
    parser.add_argument("--config", help="run config (JSON or YAML: backends, params per stage, configurations)")
    parser.add_argument("--configuration", action="append", dest="configurations", metavar="NAME",
                        help="scene configuration to simulate (repeatable; default: empty and chairs+tables)")
    parser.add_argument("--thermal", action="store_true",
                        help="buoyant solve with the occupants' heat for every configuration (castellated meshes)")
    parser.add_argument("--bus", metavar="NATS_URL",
                        help="run every stage on the workers behind this NATS server (needs --store)")
    parser.add_argument("--store", metavar="URL",
                        help="artifact store shared with the workers (s3+http://HOST:PORT/BUCKET or a folder)")
    parser.set_defaults(func=cmd_run)
    from roomflow.workflow.whatif import register_whatif

    register_whatif(commands)


def cmd_run(args: argparse.Namespace) -> int:
    from roomflow.core.runs.config import load_run_config
    from roomflow.workflow.run import print_summary, run_capture

    config = load_run_config(Path(args.config) if args.config else None, args.backend, args.until)
    if args.configurations:
        config.configurations = args.configurations
    if args.thermal:
        config.thermal = True
    if args.bus and not args.store:
        from roomflow.core.errors import InputError

        raise InputError("--bus needs --store: the workers read and write artifacts there",
                         hint="add --store s3+http://HOST:PORT/BUCKET (the store the workers were started with)")
    store = executor = None
    if args.store:
        from roomflow.core.store import open_store

        store = open_store(args.store)
    if args.bus:
        from roomflow.core.bus.client import BusExecutor

        executor = BusExecutor(args.bus)
    try:
        _, summary = run_capture(Path(args.capture), Path(args.out), config, executor=executor, store=store)
    finally:
        if executor is not None:
            executor.close()
    print_summary(summary)
    return 0
