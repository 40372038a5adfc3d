"""Prometheus metrics of an orchestrator replica, served on 127.0.0.1:<port> (``/metrics``)."""

from __future__ import annotations

from prometheus_client import CollectorRegistry, Counter, Gauge, Histogram, start_http_server

from roomflow.core.bus.metrics import DURATION_BUCKETS_S


class OrchestratorMetrics:
    """Own registry (no global state): runs in flight, queue depth per stage, stage latency."""

    def __init__(self) -> None:
        self.registry = CollectorRegistry()
        r = self.registry
        self.in_flight = Gauge("roomflow_runs_in_flight", "Runs submitted and not finished (all replicas)",
                               registry=r)
        self.queue_depth = Gauge("roomflow_queue_depth", "Jobs waiting or running per stage", ["stage"], registry=r)
        self.latency = Histogram("roomflow_stage_latency_seconds", "Queued to result, per stage, seconds",
                                 ["stage"], buckets=DURATION_BUCKETS_S, registry=r)
        self.submitted = Counter("roomflow_runs_submitted", "New runs accepted by this replica", registry=r)
        self.finished = Counter("roomflow_runs_finished", "Runs this replica saw finish", ["status"], registry=r)
        self.scheduled = Counter("roomflow_steps_scheduled", "Steps this replica queued and published",
                                 ["stage"], registry=r)
        self.conflicts = Counter("roomflow_state_conflicts", "Compare-and-set writes that lost to another writer",
                                 registry=r)
        self.duplicates = Counter("roomflow_jobs_duplicate_suppressed",
                                  "Job publications JetStream dropped as duplicates", registry=r)
        self.republished = Counter("roomflow_jobs_republished", "Queued jobs published again by reconcile",
                                   registry=r)

    def serve(self, port: int, host: str = "127.0.0.1") -> None:
        if port:
            start_http_server(port, addr=host, registry=self.registry)

    def total(self, name: str) -> float:
        """Sum of a metric's samples (all labels), e.g. total('roomflow_steps_scheduled')."""
        return sum(sample.value for metric in self.registry.collect() for sample in metric.samples
                   if sample.name in {name, f"{name}_total"})
