"""``roomflow orchestrator --nats URL --store URL``: one replica of the orchestrator service.

Run as many replicas as you like: they share the submission and result consumers and every
state change is compare-and-set on JetStream KV. SIGTERM/SIGINT stops after the current pass.
"""

from __future__ import annotations

import asyncio
import logging
import signal

from roomflow.core.bus.state import StateBus
from roomflow.orchestrator.engine import Orchestrator, OrchestratorConfig

log = logging.getLogger("roomflow.orchestrator")


async def serve(config: OrchestratorConfig) -> None:
    from roomflow.core.store import open_store

    store = open_store(config.store_url) if config.store_url else None
    bus = await StateBus.open(config.nats_url)
    orchestrator = Orchestrator(bus, config, store=store)
    loop = asyncio.get_running_loop()
    for signum in (signal.SIGTERM, signal.SIGINT):
        try:
            loop.add_signal_handler(signum, orchestrator.stopping.set)
        except (NotImplementedError, RuntimeError):
            pass
    orchestrator.metrics.serve(config.metrics_port, config.metrics_host)
    log.info("orchestrator %s serving %s (store %s)", config.replica, config.nats_url, config.store_url or "-")
    try:
        await orchestrator.run()
    finally:
        await bus.close()


def run_orchestrator(config: OrchestratorConfig) -> int:
    asyncio.run(serve(config))
    return 0
