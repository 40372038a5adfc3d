"""Several stage workers in one process: one :class:`Worker` (own connection, own consumer) per stage.

The same harness as ``roomflow worker STAGE``, for machines that run many light stages side by
side (a laptop, a test, the fleet demo): each stage still has its own durable consumer and each
job runs in its own thread, so a slow stage never blocks another. Killing the process kills
all its stages' jobs, which JetStream redelivers like any other worker's.

    python -m roomflow.core.bus.pool ingest,lift,instance --nats URL --store URL [--ack-wait S]
"""

from __future__ import annotations

import argparse
import asyncio
import logging
import signal
import sys

from roomflow.core.bus.metrics import WorkerMetrics
from roomflow.core.bus.worker import Worker, WorkerConfig
from roomflow.core.errors import RoomflowError

log = logging.getLogger("roomflow.core.bus.pool")


async def serve_stages(configs: list[WorkerConfig], store=None, metrics_port: int = 0,
                       metrics_host: str = "127.0.0.1") -> None:
    """Run one Worker per config until SIGTERM/SIGINT; one metrics registry and port for all of them."""
    from roomflow.core.store import open_store

    metrics = WorkerMetrics()
    store = store or open_store(configs[0].store_url)
    workers = [Worker(config, store=store, metrics=metrics) for config in configs]
    loop = asyncio.get_running_loop()
    for signum in (signal.SIGTERM, signal.SIGINT):
        try:
            loop.add_signal_handler(signum, lambda: [worker.stop() for worker in workers])
        except (NotImplementedError, RuntimeError):  # not the main thread (tests)
            pass
    metrics.serve(metrics_port, host=metrics_host)
    await asyncio.gather(*(worker.run() for worker in workers))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m roomflow.core.bus.pool", description=__doc__.split("\n")[0])
    parser.add_argument("stages", help="comma-separated stage names")
    parser.add_argument("--nats", default="nats://127.0.0.1:4222")
    parser.add_argument("--store", required=True)
    parser.add_argument("--metrics-port", type=int, default=0)
    parser.add_argument("--ack-wait", type=float, default=60.0)
    parser.add_argument("--heartbeat", type=float, default=10.0)
    parser.add_argument("--max-deliver", type=int, default=5)
    parser.add_argument("--backoff", type=float, default=5.0, help="first nak delay after a transient failure, s")
    parser.add_argument("--work-dir", default=None)
    parser.add_argument("--preload", action="append", default=[],
                        help="import this module first (e.g. one registering stand-in stages)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    import importlib

    for module in args.preload:
        importlib.import_module(module)
    try:
        configs = [WorkerConfig(stage=stage, nats_url=args.nats, store_url=args.store, ack_wait_s=args.ack_wait,
                                heartbeat_s=args.heartbeat, max_deliver=args.max_deliver, work_root=args.work_dir,
                                backoff_s=args.backoff)
                   for stage in args.stages.split(",") if stage]
        if not configs:
            raise RoomflowError("no stage named", hint="pass e.g. ingest,lift,instance")
        asyncio.run(serve_stages(configs, metrics_port=args.metrics_port))
    except RoomflowError as error:
        print(f"roomflow pool: error: {error.message}", file=sys.stderr)
        if error.hint:
            print(f"  fix: {error.hint}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
