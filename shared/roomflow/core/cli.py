"""The ``roomflow`` command line. Every error is one clear line and a non-zero exit.

Core commands live here; stage packages add their own (``synth``, ``evaluate``, ``validate``...)
as entry points of group ``roomflow.commands`` (``NAME = "module:register"``): ``register(subparsers)``
adds a parser and sets ``func`` (keep those modules light: import heavy libraries inside the
function). A command module whose dependencies are missing here is left out.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from importlib.metadata import entry_points
from pathlib import Path

from roomflow.core.errors import RoomflowError

#: entry-point group of the CLI subcommands that distributions add
COMMAND_GROUP = "roomflow.commands"
log = logging.getLogger("roomflow.core.cli")


def _parse_assignments(items: list[str] | None, what: str) -> dict[str, str]:
    result = {}
    for item in items or []:
        if "=" not in item:
            raise RoomflowError(f"{what} {item!r} is not NAME=VALUE", hint="write it as NAME=VALUE")
        name, value = item.split("=", 1)
        result[name.strip()] = value
    return result


def _param_value(text: str):
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def cmd_stages(args: argparse.Namespace) -> int:
    from roomflow.core.stages import all_stages, unavailable_stages

    stages, unavailable = all_stages(), unavailable_stages()
    if args.json:
        print(json.dumps([{"name": s.name, "version": s.version, "resources": s.resources,
                           "inputs": s.inputs, "outputs": s.outputs,
                           "params": s.params_model.model_json_schema()} for s in stages]
                         + [{"name": u.name, "unavailable": u.reason, "install": u.install} for u in unavailable],
                         indent=1))
        return 0
    for spec in stages:
        print(f"{spec.name}  (v{spec.version}, {spec.resources})  {spec.description}")
        optional = spec.optional_inputs
        for name, text in spec.inputs.items():
            print(f"    in   {name}{' (optional)' if name in optional else ''}: {text}")
        for name, text in spec.outputs.items():
            print(f"    out  {name}: {text}")
        for name, field in spec.params_model.model_fields.items():
            default = field.get_default(call_default_factory=True)
            note = f"  # {field.description}" if field.description else ""
            print(f"    param {name} = {default!r}{note}")
    for lacking in unavailable:
        print(f"{lacking.name}  (unavailable: {lacking.reason})")
    return 0


def _read_params_file(text: str) -> dict:
    """The JSON object of a --params-file; one line naming the file for a missing or malformed one."""
    path = Path(text)
    try:
        document = json.loads(path.read_text())
    except OSError as error:
        raise RoomflowError(f"--params-file {path}: {error.strerror or error}", hint="check the path") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise RoomflowError(f"--params-file {path}: not JSON ({error})",
                            hint='write a JSON object, e.g. {"voxel_m": 0.05}') from None
    if not isinstance(document, dict):
        raise RoomflowError(f"--params-file {path}: holds a {type(document).__name__}, not a JSON object",
                            hint='write a JSON object, e.g. {"voxel_m": 0.05}')
    return document


def cmd_stage(args: argparse.Namespace) -> int:
    """Run one stage on local files: inputs are stored, outputs materialised under --out."""
    from roomflow.core.contracts.job import StageJob
    from roomflow.core.execute import execute_job
    from roomflow.core.params import parse_params
    from roomflow.core.stages import get_stage
    from roomflow.core.store import open_store

    spec = get_stage(args.stage)  # unknown or unavailable stage: one line, before any work
    params = {k: _param_value(v) for k, v in _parse_assignments(args.param, "--param").items()}
    if args.params_file:
        params = {**_read_params_file(args.params_file), **params}
    parse_params(spec.name, spec.params_model, params)  # a misspelt key fails before inputs are stored
    store = open_store(args.store)
    inputs = {}
    for name, value in _parse_assignments(args.input, "--in").items():
        path = Path(value)
        if not path.exists():
            raise RoomflowError(f"input {name}: {path} does not exist", hint="check the path")
        inputs[name] = store.put_tree(path, name=path.name) if path.is_dir() else store.put_file(path)
    job = StageJob(job_id=f"cli-{args.stage}", run_id="cli", stage=args.stage, inputs=inputs, params=params)
    labels = {name: str(Path(value)) for name, value in _parse_assignments(args.input, "--in").items()}
    result = execute_job(job, store, show_bar=None, input_labels=labels)  # errors name the user's paths
    if not result.ok:
        raise RoomflowError(f"stage {args.stage} failed: {result.error}")
    out = Path(args.out)
    for name, ref in result.outputs.items():
        target = out / (ref.name if ref.is_tree else f"{name}{Path(ref.name or '').suffix}")
        store.materialize(ref, target)
        print(f"{name}: {target}")
    print(f"done in {result.wall_seconds:.1f} s{' (cached)' if result.cached else ''}")
    return 0


def cmd_pipeline(args: argparse.Namespace) -> int:
    from roomflow.core.contracts.loading import load_model
    from roomflow.core.runner import PipelineSpec, run_pipeline
    from roomflow.core.store import open_store

    store = open_store(args.store)
    spec = load_model(PipelineSpec, args.spec)
    given = {}
    for name, value in _parse_assignments(args.given, "--given").items():
        path = Path(value)
        if not path.exists():
            raise RoomflowError(f"given artifact {name}: {path} does not exist")
        given[name] = store.put_tree(path) if path.is_dir() else store.put_file(path)
    manifest_path = Path(args.manifest) if args.manifest else None
    manifest = run_pipeline(spec, store, given=given, manifest_path=manifest_path,
                            on_step=lambda step, result: print(
                                f"{step.id:<12} {'cached' if result.cached else f'{result.wall_seconds:6.1f} s'}"))
    print(f"run {manifest.run_id}: {len(manifest.steps)} steps, manifest in {manifest_path or store.url + '/records/runs'}")
    return 0


def cmd_worker(args: argparse.Namespace) -> int:
    from roomflow.core.bus.worker import run_worker

    return run_worker(stage=args.stage, nats_url=args.nats, store_url=args.store,
                      metrics_port=args.metrics_port, ack_wait_s=args.ack_wait, max_deliver=args.max_deliver,
                      heartbeat_s=args.heartbeat, work_root=args.work_dir, metrics_host=args.metrics_host,
                      connect_wait_s=args.connect_wait, max_jobs=args.max_jobs)


def cmd_schemas(args: argparse.Namespace) -> int:
    from roomflow.core.schemas import write_schemas

    for path in write_schemas(Path(args.out)):
        print(path)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="roomflow", description=(
        "360-degree video of a room -> editable simulation-ready geometry -> OpenFOAM ventilation metrics"))
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    commands.required = True

    stages = commands.add_parser("stages", help="list the registered stages with their params and defaults")
    stages.add_argument("--json", action="store_true", help="machine-readable, with JSON Schemas of the params")
    stages.set_defaults(func=cmd_stages)

    one = commands.add_parser("stage", help="run one stage on local files")
    one.add_argument("stage", help="stage name (see `roomflow stages`)")
    one.add_argument("--in", dest="input", action="append", metavar="NAME=PATH", help="an input (file or folder)")
    one.add_argument("--param", action="append", metavar="NAME=VALUE", help="a parameter (JSON value or text)")
    one.add_argument("--params-file", help="JSON file of parameters")
    one.add_argument("--store", default=".roomflow-store", help="artifact store (folder or s3+http://HOST:PORT/BUCKET)")
    one.add_argument("--out", default=".", help="folder for the outputs")
    one.set_defaults(func=cmd_stage)

    pipeline = commands.add_parser("pipeline", help="run a pipeline spec (JSON list of steps) in-process")
    pipeline.add_argument("spec", help="pipeline JSON (roomflow.core.runner.PipelineSpec)")
    pipeline.add_argument("--given", action="append", metavar="NAME=PATH", help="an artifact the spec reads as @NAME")
    pipeline.add_argument("--store", default=".roomflow-store")
    pipeline.add_argument("--manifest", help="also write the run manifest here")
    pipeline.set_defaults(func=cmd_pipeline)

    worker = commands.add_parser("worker", help="serve one stage from the NATS JetStream work queue")
    worker.add_argument("stage")
    worker.add_argument("--nats", default="nats://127.0.0.1:4222", help="NATS server URL")
    worker.add_argument("--store", required=True, help="artifact store URL shared by all workers")
    worker.add_argument("--metrics-port", type=int, default=0, help="Prometheus port (0 = off)")
    worker.add_argument("--metrics-host", default="127.0.0.1",
                        help="address for the metrics server (default 127.0.0.1; 0.0.0.0 inside a pod for scraping)")
    worker.add_argument("--ack-wait", type=float, default=60.0, help="seconds before an unacked job is redelivered")
    worker.add_argument("--heartbeat", type=float, default=10.0, help="seconds between in-progress acks")
    worker.add_argument("--max-deliver", type=int, default=5, help="deliveries before a job is dead-lettered")
    worker.add_argument("--max-jobs", type=int, default=0, help="exit after this many jobs (0 = never; 1 for a KEDA ScaledJob)")
    worker.add_argument("--work-dir", default=None, help="scratch folder for jobs")
    worker.add_argument("--connect-wait", type=float, default=60.0,
                        help="seconds to wait for NATS at start before giving up (credentials: ROOMFLOW_NATS_USER "
                             "and ROOMFLOW_NATS_PASSWORD, never on the command line)")
    worker.set_defaults(func=cmd_worker)

    schemas = commands.add_parser("schemas", help="write the JSON Schemas of the wire contracts")
    schemas.add_argument("--out", default="proto", help="folder (default proto/)")
    schemas.set_defaults(func=cmd_schemas)

    for point in entry_points(group=COMMAND_GROUP):
        try:
            register = point.load()
        except ModuleNotFoundError as error:
            if not error.name or error.name.split(".")[0] == "roomflow":
                raise
            log.debug("command %s left out: %s is not installed", point.name, error.name)
            continue
        register(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    quiet = logging.INFO if args.command in {"worker", "orchestrator"} else logging.WARNING  # workers log each job
    logging.basicConfig(level=logging.DEBUG if args.verbose else quiet,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    try:
        return int(args.func(args) or 0)
    except RoomflowError as error:
        print(f"roomflow {args.command}: error: {error.message}", file=sys.stderr)
        if error.hint:
            print(f"  fix: {error.hint}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("roomflow: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
