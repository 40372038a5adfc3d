"""The distributed shape: stage workers and clients over NATS JetStream (only this package imports nats).

- :mod:`roomflow.core.bus.subjects`: streams, subjects and consumer names
- :mod:`roomflow.core.bus.worker`: the generic worker harness (``roomflow worker STAGE``)
- :mod:`roomflow.core.bus.client`: ``BusExecutor`` for run_pipeline, ``submit_job`` / ``wait_result``
- :mod:`roomflow.core.bus.metrics`: the worker's Prometheus metrics
"""
