"""docker/: the compose file and the Dockerfiles name registered stages and fit together (offline)."""

from __future__ import annotations

import re
from pathlib import Path
from urllib.parse import urlsplit

import pytest
import yaml

from roomflow.core.stages import get_stage, stage_entry_points

DOCKER = Path(__file__).resolve().parents[2] / "docker"
ROOT = DOCKER.parent
SERVICE_IMAGES = ["base", "foam", "sfm", "nerf", "segment", "lift", "instance", "fit", "mesh", "solve", "metrics", "synth"]
BUILTIN = {"samplecloud", "voxeldown", "cloudstats"}


@pytest.fixture(scope="module")
def compose() -> dict:
    return yaml.safe_load((DOCKER / "docker-compose.yml").read_text())


def _workers(compose: dict) -> dict[str, dict]:
    return {name: service for name, service in compose["services"].items()
            if service.get("command", [None])[0] == "worker"}


def _option(command: list[str], flag: str) -> str:
    return command[command.index(flag) + 1]


STAGE_MODULES = {name: point.module for name, point in stage_entry_points().items()}


def _stage_importable(stage: str) -> bool:
    return stage in STAGE_MODULES


def test_every_worker_command_names_a_registered_stage(compose):
    workers = _workers(compose)
    assert workers, "no worker services"
    for name, service in workers.items():
        stage = service["command"][1]
        assert stage in STAGE_MODULES, f"{name}: {stage!r} is not a registered stage"
        assert name == f"{stage}-worker"
        if _stage_importable(stage):
            assert get_stage(stage).name == stage


def test_every_pipeline_stage_has_a_worker_and_builtins_are_stubbed(compose):
    workers = _workers(compose)
    served = {service["command"][1]: service for service in workers.values()}
    for stage in STAGE_MODULES:
        if stage in BUILTIN:
            assert served[stage]["profiles"] == ["stubbed"], stage
        elif _stage_importable(stage):
            assert stage in served and served[stage]["profiles"] == ["pipeline"], f"no worker for {stage}"


def test_workers_reach_the_bus_and_store_services_and_have_credentials(compose):
    services = compose["services"]
    assert "-js" in services["nats"]["command"], "NATS must run with JetStream"
    for name, service in _workers(compose).items():
        command = service["command"]
        nats_host = urlsplit(_option(command, "--nats")).hostname
        store = urlsplit(_option(command, "--store"))
        assert nats_host in services and store.scheme == "s3+http" and store.hostname in services, name
        assert store.path.strip("/") in services["minio-init"]["command"][0], "bucket created by minio-init"
        assert {"ROOMFLOW_S3_ACCESS_KEY", "ROOMFLOW_S3_SECRET_KEY"} <= set(service["environment"]), name
        heartbeat = float(_option(command, "--heartbeat")) if "--heartbeat" in command else 10.0
        ack_wait = float(_option(command, "--ack-wait")) if "--ack-wait" in command else 60.0
        assert heartbeat < ack_wait, name
        assert {"nats", "minio-init"} <= set(service["depends_on"]), name


def test_gpu_stages_reserve_a_gpu(compose):
    for name, service in _workers(compose).items():
        stage = service["command"][1]
        gpu = "deploy" in service and "reservations" in service["deploy"].get("resources", {})
        should = stage in {"nerf", "segment"} or (_stage_importable(stage) and get_stage(stage).resources == "gpu")
        assert gpu == should, f"{name}: GPU reservation {gpu}, expected {should}"


def test_each_worker_builds_from_its_dockerfile_whose_default_command_agrees(compose):
    for name, service in _workers(compose).items():
        stage = service["command"][1]
        dockerfile = ROOT / service["build"]["dockerfile"]
        assert dockerfile.is_file(), f"{name}: {dockerfile} missing"
        image = dockerfile.name.removesuffix(".Dockerfile")
        assert service["image"] == f"roomflow/{image}:latest"
        text = dockerfile.read_text()
        commands = re.findall(r'^CMD \["worker", "([a-z0-9]+)"', text, flags=re.M)
        assert commands in ([stage], []), f"{dockerfile.name} CMD serves {commands}, compose runs {stage}"
        for arg in service["build"].get("args", {}):
            assert f"ARG {arg}" in text, f"{dockerfile.name} has no ARG {arg}"


def test_one_dockerfile_per_service_on_the_right_base():
    for image in SERVICE_IMAGES:
        assert (DOCKER / f"{image}.Dockerfile").is_file(), image
    first_from = {image: re.search(r"^FROM (\S+)", (DOCKER / f"{image}.Dockerfile").read_text(), re.M).group(1)
                  for image in SERVICE_IMAGES}
    assert first_from["nerf"].startswith("nvidia/cuda:") and first_from["segment"].startswith("nvidia/cuda:")
    assert first_from["foam"].startswith("debian:bookworm")
    foam = (DOCKER / "foam.Dockerfile").read_text()
    assert "openfoam" in foam and "openmpi-bin" in foam
    for image in ["sfm", "lift", "instance", "fit", "metrics", "synth"]:
        assert first_from[image] == "${BASE_IMAGE}"
    assert first_from["mesh"] == first_from["solve"] == "${FOAM_IMAGE}"
