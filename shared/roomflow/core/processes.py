"""Stopping the child processes roomflow itself started (demos, benches): by PID, never by name."""

from __future__ import annotations

import os
import signal
import subprocess


def stop_process(process: subprocess.Popen, grace_s: float = 15.0) -> None:
    """SIGTERM ``process`` if it still runs, wait up to ``grace_s`` seconds, then SIGKILL it; reaped either way."""
    if process.poll() is None:
        os.kill(process.pid, signal.SIGTERM)
    try:
        process.wait(timeout=grace_s)
    except subprocess.TimeoutExpired:
        os.kill(process.pid, signal.SIGKILL)
        process.wait()
