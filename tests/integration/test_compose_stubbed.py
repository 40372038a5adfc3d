"""The registry-free images for real: compose profile `stubbed` up, a fleet submitted from the host, a worker killed.

Builds (cached) the small images with docker/build-light-images.sh, starts
docker/docker-compose.yml --profile stubbed with NATS (user/password from an env file this test
writes, the host client's from its environment) and S3 published on 127.0.0.1 ports this test
picks, checks NATS refuses a client without credentials, submits a four-room fleet from the host,
SIGKILLs a worker container mid-run (and starts it again if its restart policy did not), checks every room completes, and tears it all
down. Skipped, with the reason, where dockerd does not answer or docker-compose is missing.
"""

from __future__ import annotations

import asyncio
import os
import secrets
import shutil
import subprocess
import time
import uuid
from pathlib import Path

import pytest

import fleetkit
import servers
from roomflow.core.bus.state import RUNS_BUCKET, StateBus
from roomflow.core.errors import RoomflowError
from roomflow.fleet.samples import write_campus, write_sample_scenes
from roomflow.core.runs.state import RunState

pytestmark = [pytest.mark.integration, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[2]
DOCKER = shutil.which("docker", path="/usr/bin") or shutil.which("docker")
COMPOSE = shutil.which("docker-compose")


def docker_ready() -> str | None:
    """None when dockerd answers and docker-compose exists, else the reason to skip."""
    if DOCKER is None:
        return "no docker client (apt-get install docker.io)"
    if COMPOSE is None:
        return "no docker-compose (apt-get install docker-compose)"
    probe = subprocess.run([DOCKER, "info"], capture_output=True, text=True, timeout=30)
    if probe.returncode != 0:
        return f"dockerd does not answer ({probe.stderr.strip().splitlines()[-1] if probe.stderr.strip() else 'no reason'}):" \
               " start it as root (dockerd &)"
    return None


async def statuses(url: str, run_ids: list[str]) -> dict[str, RunState]:
    bus = await StateBus.open(url, wait_s=10)
    try:
        found = {}
        for run_id in run_ids:
            entry = await bus.get(RUNS_BUCKET, run_id)
            if entry is not None:
                found[run_id] = RunState.model_validate_json(entry.value)
        return found
    finally:
        await bus.close()


async def refused_without_credentials(url: str) -> str:
    """The error of a client that brings no NATS credentials ('' when the server let it in)."""
    try:
        bus = await StateBus.open(url, wait_s=10)
    except RoomflowError as error:
        return str(error)
    await bus.close()
    return ""


def test_stubbed_compose_stack_finishes_a_fleet_despite_a_killed_worker(tmp_path, monkeypatch) -> None:
    reason = docker_ready()
    if reason:
        pytest.skip(reason)
    build = subprocess.run([str(ROOT / "docker" / "build-light-images.sh")], capture_output=True, text=True,
                           timeout=1800, env={**os.environ, "DOCKER": DOCKER, "LOG_DIR": str(tmp_path)})
    if build.returncode != 0:
        pytest.skip(f"the images did not build here (no network to PyPI?): {build.stderr.strip()[-300:]}")
    print(build.stdout)
    project = f"rf{uuid.uuid4().hex[:8]}"
    password = secrets.token_urlsafe(16)  # the stack's NATS credentials: an env file, never a command line
    auth_file = tmp_path / "nats-auth.env"
    auth_file.write_text(f"ROOMFLOW_NATS_USER=campus\nROOMFLOW_NATS_PASSWORD={password}\n")
    nats_port, s3_port = servers.free_port(), servers.free_port()
    env = {**os.environ, "NATS_PORT": str(nats_port), "S3_PORT": str(s3_port), "S3_ACCESS_KEY": servers.ACCESS_KEY,
           "S3_SECRET_KEY": servers.SECRET_KEY, "DOCKER_HOST": os.environ.get("DOCKER_HOST", "unix:///var/run/docker.sock"),
           "ROOMFLOW_NATS_ENV_FILE": str(auth_file)}
    compose = [COMPOSE, "-p", project, "-f", str(ROOT / "docker" / "docker-compose.yml"), "--profile", "stubbed"]
    try:
        up = subprocess.run([*compose, "up", "-d"], capture_output=True, text=True, timeout=300, env=env)
        assert up.returncode == 0, up.stderr
        servers.wait_until(lambda: servers.port_open(nats_port) and servers.port_open(s3_port), 60, "compose ports")
        url, store = f"nats://127.0.0.1:{nats_port}", f"s3+http://127.0.0.1:{s3_port}/roomflow"
        for name in ("ROOMFLOW_NATS_USER", "ROOMFLOW_NATS_PASSWORD", "ROOMFLOW_NATS_TOKEN"):
            monkeypatch.delenv(name, raising=False)
        deadline = time.monotonic() + 60
        while True:  # 'cannot connect' while nats-server starts behind its published port
            refused = asyncio.run(refused_without_credentials(url))
            assert refused, "NATS let a client without credentials in"
            if "refused the credentials" in refused or time.monotonic() > deadline:
                break
            time.sleep(2)
        assert "refused the credentials" in refused, refused
        monkeypatch.setenv("ROOMFLOW_NATS_USER", "campus")  # the host client's (and this test's) credentials
        monkeypatch.setenv("ROOMFLOW_NATS_PASSWORD", password)
        scenes = write_sample_scenes(tmp_path / "scenes", 4)
        campus = write_campus(tmp_path / "campus.yaml", "compose", scenes)
        deadline = time.monotonic() + 60
        while True:  # the S3 server and NATS may need a moment behind their published ports
            submitted = fleetkit.roomflow("fleet", "submit", str(campus), "--nats", url, "--store", store)
            if submitted.returncode == 0 or time.monotonic() > deadline:
                break
            time.sleep(2)
        assert submitted.returncode == 0, submitted.stderr
        run_ids = [line.split()[1] for line in submitted.stdout.splitlines() if line.strip().startswith("R1")]
        time.sleep(2.0)
        container = f"{project}_stub-worker-1_1"
        subprocess.run([DOCKER, "kill", "--signal", "KILL", container], check=True, capture_output=True, timeout=30)
        time.sleep(3.0)
        running = subprocess.run([DOCKER, "inspect", "-f", "{{.State.Running}}", container], capture_output=True,
                                 text=True, timeout=30).stdout.strip()
        if running != "true":  # the supervisor's part: start it again
            subprocess.run([DOCKER, "start", container], check=True, capture_output=True, timeout=60)
        deadline = time.monotonic() + 240
        runs: dict[str, RunState] = {}
        while time.monotonic() < deadline:
            runs = asyncio.run(statuses(url, run_ids))
            if len(runs) == 4 and all(run.status != "running" for run in runs.values()):
                break
            time.sleep(1.0)
        assert {r: run.status for r, run in runs.items()} == {r: "done" for r in run_ids}, \
            subprocess.run([*compose, "logs", "--tail", "40"], capture_output=True, text=True, env=env).stdout[-4000:]
    finally:
        subprocess.run([*compose, "down", "-v", "--remove-orphans"], capture_output=True, timeout=300, env=env)
