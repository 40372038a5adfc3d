"""Runs: what a whole pipeline run is, shared by every application that starts or reads one.

The run config (``config``), the step plan built from it (``plan``), a capture put into the store
(``capture``), the run's summary and report (``summary``, ``report``, ``pictures``), and the
orchestrator's documents and bus clients (``state``, ``client``): ``roomflow run`` (workflow),
the orchestrator, the fleet and the editor use these, never each other.
"""
