"""Prometheus metrics of a worker, served on 127.0.0.1:<port> (``/metrics``)."""

from __future__ import annotations

from prometheus_client import CollectorRegistry, Counter, Gauge, Histogram, start_http_server

#: job duration buckets, seconds: from sub-second test stages up to multi-hour OpenFOAM runs
DURATION_BUCKETS_S = (0.1, 0.5, 1, 2, 5, 10, 30, 60, 120, 300, 600, 1800, 3600, 7200, 14400, 43200, 86400)


class WorkerMetrics:
    """Counters, histogram and gauge of one worker process (own registry: no global state)."""

    def __init__(self) -> None:
        self.registry = CollectorRegistry()
        labels = ["stage"]
        self.done = Counter("roomflow_jobs_done", "Jobs finished ok (cached included)", labels,
                            registry=self.registry)
        self.cached = Counter("roomflow_jobs_cached", "Jobs answered from the cache", labels,
                              registry=self.registry)
        self.failed = Counter("roomflow_jobs_failed", "Jobs that failed, by error kind", labels + ["kind"],
                              registry=self.registry)
        self.redelivered = Counter("roomflow_jobs_redelivered", "Job messages delivered more than once",
                                   labels, registry=self.registry)
        self.dead_lettered = Counter("roomflow_jobs_dead_lettered", "Jobs sent to the dead-letter stream",
                                     labels + ["reason"], registry=self.registry)
        self.retried = Counter("roomflow_jobs_retried", "Transient failures nak'ed for a later retry",
                               labels, registry=self.registry)
        self.duration = Histogram("roomflow_job_duration_seconds", "Wall time of executed jobs, seconds",
                                  labels, buckets=DURATION_BUCKETS_S, registry=self.registry)
        self.in_flight = Gauge("roomflow_jobs_in_flight", "Jobs running in this worker now", labels,
                               registry=self.registry)

    def serve(self, port: int, host: str = "127.0.0.1") -> None:
        """Start the /metrics HTTP server in a daemon thread (port 0: do nothing)."""
        if port:
            start_http_server(port, addr=host, registry=self.registry)
