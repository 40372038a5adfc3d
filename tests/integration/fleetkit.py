"""Processes of a local roomflow fleet for the integration tests: worker pools, orchestrators, the CLI.

Everything binds 127.0.0.1 on ports the test picks and is stopped by PID (servers.Process).
"""

from __future__ import annotations

import os
import subprocess
import time
import urllib.request
from pathlib import Path

from prometheus_client.parser import text_string_to_metric_families

import servers

STUB_PRELOAD = "roomflow.testing.stubs"


def start_pool(name: str, stages: str, nats_url: str, store_url: str, root: Path, stub: bool = False,
               env: dict | None = None, ack_wait_s: float = 4.0, heartbeat_s: float = 0.5,
               max_deliver: int = 6, wait: bool = True, preload: tuple[str, ...] = (),
               backoff_s: float = 0.5) -> servers.Process:
    """``python -m roomflow.core.bus.pool STAGES`` (stubbed heavy stages with stub=True)."""
    port = servers.free_port()
    argv = [str(servers.BIN / "python"), "-m", "roomflow.core.bus.pool", stages, "--nats", nats_url,
            "--store", store_url, "--ack-wait", str(ack_wait_s), "--heartbeat", str(heartbeat_s),
            "--max-deliver", str(max_deliver), "--work-dir", str(root / f"work-{name}"),
            "--metrics-port", str(port), "--backoff", str(backoff_s)]
    for module in ((STUB_PRELOAD,) if stub else ()) + tuple(preload):
        argv += ["--preload", module]
    process = servers.spawn(name, argv, root, {**servers.s3_env(), **(env or {})})
    process.extra.update(metrics_port=port, argv=argv, env={**servers.s3_env(), **(env or {})})
    if wait:
        wait_serving(process, stages.count(",") + 1)
    return process


def wait_serving(process: servers.Process, stages: int, timeout_s: float = 60.0) -> None:
    servers.wait_until(lambda: process.log().count("serving stage") >= stages or not process.alive(), timeout_s,
                       process.name)
    if not process.alive():
        raise RuntimeError(f"{process.name} exited: {process.log()[-3000:]}")


def restart(process: servers.Process, root: Path) -> servers.Process:
    """The same command again (as a supervisor would), appending to a fresh log."""
    base = process.extra.setdefault("base_name", process.name)
    process.extra["restarts"] = process.extra.get("restarts", 0) + 1
    again = servers.spawn(f"{base}-{process.extra['restarts']}", process.popen.args, root, process.extra.get("env"))
    again.extra.update(process.extra)
    return again


def start_orchestrator(name: str, nats_url: str, store_url: str, root: Path, reconcile_s: float = 0.5) -> servers.Process:
    port = servers.free_port()
    argv = [str(servers.BIN / "roomflow"), "orchestrator", "--nats", nats_url, "--store", store_url,
            "--metrics-port", str(port), "--reconcile", str(reconcile_s)]
    process = servers.spawn(name, argv, root, servers.s3_env())
    process.extra.update(metrics_port=port, env=servers.s3_env())
    servers.wait_until(lambda: "serving" in process.log() or not process.alive(), 30, name)
    if not process.alive():
        raise RuntimeError(f"{name} exited: {process.log()[-3000:]}")
    return process


def roomflow(*args: str, timeout_s: float = 300.0) -> subprocess.CompletedProcess:
    """The roomflow CLI as a subprocess (S3 credentials in its environment)."""
    return subprocess.run([str(servers.BIN / "roomflow"), *args], capture_output=True, text=True, timeout=timeout_s,
                          env={**os.environ, **servers.s3_env()})


def counter_totals(process: servers.Process, names: tuple[str, ...]) -> dict[str, int] | None:
    """Each named Prometheus counter summed over its labels, read from the process's /metrics on
    127.0.0.1:<metrics_port>; None when it does not answer (counters live as long as the process)."""
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{process.extra['metrics_port']}/metrics", timeout=2) as reply:
            text = reply.read().decode()
    except OSError:
        return None
    totals = dict.fromkeys(names, 0)
    for family in text_string_to_metric_families(text):
        if family.name in totals:
            totals[family.name] += int(sum(s.value for s in family.samples if s.name == f"{family.name}_total"))
    return totals


def harvest(process: servers.Process, names: tuple[str, ...], tally: dict[str, int], wait_s: float = 0.0) -> bool:
    """Add a process's counters to tally (call it right before killing or stopping the process);
    False (and tally['unread'] + 1) when it did not answer within wait_s seconds (a process restarted
    moments ago may not have opened its /metrics port yet)."""
    deadline = time.monotonic() + wait_s
    totals = counter_totals(process, names)
    while totals is None and time.monotonic() < deadline and process.alive():
        time.sleep(0.2)
        totals = counter_totals(process, names)
    if totals is None:
        tally["unread"] = tally.get("unread", 0) + 1
        return False
    for name, value in totals.items():
        tally[name] = tally.get(name, 0) + value
    return True


def restart_nats(process: servers.Process, root: Path) -> servers.Process:
    """Stop nats-server and start it again on the same port and JetStream folder."""
    process.stop()
    again = servers.spawn(f"nats-server-{os.urandom(2).hex()}", process.popen.args, root)
    port = int(process.extra["url"].rsplit(":", 1)[1])
    servers.wait_until(lambda: servers.port_open(port), 15, "nats-server restart")
    again.extra.update(process.extra)
    return again


def stub_executions(log: Path) -> dict[str, int]:
    """'<stage> <params+inputs sha256>' -> how often a stub started executing it."""
    return stub_log(log)[0]


def stub_log(log: Path) -> tuple[dict[str, int], dict[str, int], dict[str, list[str]]]:
    """Per '<stage> <sha256>': starts, starts cut short (no end from the same pid), and the pids that ran it."""
    starts: dict[str, int] = {}
    pids: dict[str, list[str]] = {}
    open_: dict[tuple[str, str], int] = {}
    lines = log.read_text().splitlines() if log.exists() else []
    for line in lines:
        parts = line.split()
        if len(parts) != 4:
            continue
        event, stage, digest, pid = parts
        key = f"{stage} {digest}"
        if event == "start":
            starts[key] = starts.get(key, 0) + 1
            pids.setdefault(key, []).append(pid)
            open_[(key, pid)] = open_.get((key, pid), 0) + 1
        elif event == "end":
            open_[(key, pid)] -= 1
    killed: dict[str, int] = {}
    for (key, _), count in open_.items():
        if count:
            killed[key] = killed.get(key, 0) + count
    return starts, killed, pids
