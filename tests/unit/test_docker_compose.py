"""docker/docker-compose.yml, the one compose file: profiles `stubbed` and `full` (offline, static).

`full` runs one worker per stage registered through the roomflow.stages entry points, each on the
image its docker/*.Dockerfile builds; `stubbed` is the registry-free stand-in stack that
tests/integration/test_compose_stubbed.py brings up. NATS authenticates its clients as deploy/k8s
does (user/password from the environment through nats.conf), every client takes the credentials
from an env file, no command line carries a password, and ports are published on 127.0.0.1 only.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path
from urllib.parse import urlsplit

import pytest
import yaml

from roomflow.core.stages import get_stage, stage_entry_points

DOCKER = Path(__file__).resolve().parents[2] / "docker"
ROOT = DOCKER.parent
COMPOSE_FILE = DOCKER / "docker-compose.yml"
SERVICE_IMAGES = ["base", "foam", "sfm", "nerf", "segment", "lift", "instance", "fit", "mesh", "solve", "metrics", "synth"]
INFRA = {"nats", "s3", "orchestrator"}
STUBBED = INFRA | {"stub-worker-1", "stub-worker-2"}
STAGES = sorted(stage_entry_points())
#: `${NAME:-default}` in a compose value
DEFAULTED = re.compile(r"\$\{(\w+):-([^}]*)\}")


@pytest.fixture(scope="module")
def compose() -> dict:
    return yaml.safe_load(COMPOSE_FILE.read_text())


def _default(value: str) -> str:
    """A compose value with every ${NAME:-default} replaced by its default (the variable unset)."""
    return DEFAULTED.sub(lambda match: match.group(2), value)


def _profile(compose: dict, profile: str) -> dict[str, dict]:
    return {name: s for name, s in compose["services"].items() if profile in s.get("profiles", [])}


def _option(command: list[str], flag: str) -> str:
    return command[command.index(flag) + 1]


def _nats_clients(compose: dict) -> dict[str, dict]:
    return {name: s for name, s in compose["services"].items() if "--nats" in s.get("command", [])}


def _env_files(service: dict) -> list[Path]:
    files = service.get("env_file", [])
    return [DOCKER / _default(path) for path in ([files] if isinstance(files, str) else files)]


def _env_file_values(path: Path) -> dict[str, str]:
    lines = [line.strip() for line in path.read_text().splitlines()]
    return dict(line.split("=", 1) for line in lines if line and not line.startswith("#"))


def test_every_service_is_in_a_profile_and_the_stubbed_profile_is_the_stand_in_stack(compose):
    for name, service in compose["services"].items():
        assert set(service.get("profiles", [])) & {"stubbed", "full"}, f"{name} is in no profile"
    assert set(_profile(compose, "stubbed")) == STUBBED
    assert INFRA <= set(_profile(compose, "full")) and not {"stub-worker-1", "stub-worker-2"} & set(
        _profile(compose, "full"))
    for name in ("stub-worker-1", "stub-worker-2"):  # the test SIGKILLs <project>_stub-worker-1_1
        stub = compose["services"][name]
        assert stub["image"] == "roomflow/stub:latest" and stub["restart"] == "unless-stopped", name
        stages = stub["command"][0].split(",")
        assert set(stages) == {"mesh", "solve", "metrics"} and set(stages) <= set(STAGES), stages
        preloads = [stub["command"][i + 1] for i, arg in enumerate(stub["command"]) if arg == "--preload"]
        assert preloads == ["roomflow.testing.stubs", "roomflow.testing.quick_metrics"], preloads
        for module in preloads:
            assert (ROOT / "shared" / Path(*module.split("."))).with_suffix(".py").is_file(), module


def test_the_stubbed_stack_and_the_bus_and_store_use_registry_free_images_only(compose):
    light = set(re.findall(r"^build (\w+) ", (DOCKER / "build-light-images.sh").read_text(), re.M))
    assert {"nats", "s3", "orchestrator", "stub"} <= light
    for name, service in compose["services"].items():
        if name in STUBBED:
            image = re.fullmatch(r"roomflow/([a-z0-9-]+):latest", service["image"])
            assert image and image.group(1) in light, f"{name}: {service['image']} is not built by `make images`"
    nats, s3 = compose["services"]["nats"], compose["services"]["s3"]
    assert "-js" in nats["command"], "NATS must run with JetStream"
    assert s3["environment"]["S3_BUCKET"] == "roomflow"


def test_every_registered_stage_has_a_worker_in_full(compose):
    full = _profile(compose, "full")
    for stage in STAGES:
        name = f"{stage}-worker"
        assert name in full, f"no worker for the registered stage {stage} in profile full"
        assert full[name]["command"][:2] == ["worker", stage], name
        assert full[name]["profiles"] == ["full"], name
        assert get_stage(stage).name == stage
    workers = {name for name, s in full.items() if s.get("command", [None])[0] == "worker"}
    assert workers == {f"{stage}-worker" for stage in STAGES}, "a worker of an unregistered stage"


def test_each_full_worker_builds_from_its_dockerfile_whose_default_command_agrees(compose):
    for stage in STAGES:
        service = compose["services"][f"{stage}-worker"]
        dockerfile = ROOT / service["build"]["dockerfile"]
        assert service["build"]["context"] == "..", stage
        assert dockerfile.is_file(), f"{stage}: {dockerfile} missing"
        image = dockerfile.name.removesuffix(".Dockerfile")
        assert service["image"] == f"roomflow/{image}:latest"
        text = dockerfile.read_text()
        commands = re.findall(r'^CMD \["worker", "([a-z0-9]+)"', text, flags=re.M)
        assert commands in ([stage], []), f"{dockerfile.name} CMD serves {commands}, compose runs {stage}"
        for arg in service["build"].get("args", {}):
            assert f"ARG {arg}" in text, f"{dockerfile.name} has no ARG {arg}"


def test_clients_reach_the_bus_and_store_services_with_s3_credentials(compose):
    services = compose["services"]
    clients = _nats_clients(compose)
    assert set(clients) == set(services) - {"nats", "s3"}, "every worker and the orchestrator talk to NATS"
    for name, service in clients.items():
        command = service["command"]
        nats_url, store = urlsplit(_option(command, "--nats")), urlsplit(_option(command, "--store"))
        assert nats_url.hostname == "nats" and store.scheme == "s3+http" and store.hostname == "s3", name
        assert store.path.strip("/") == services["s3"]["environment"]["S3_BUCKET"], name
        assert {"ROOMFLOW_S3_ACCESS_KEY", "ROOMFLOW_S3_SECRET_KEY"} <= set(service["environment"]), name
        assert {"nats", "s3"} <= set(service["depends_on"]), name
        heartbeat = float(_option(command, "--heartbeat")) if "--heartbeat" in command else 10.0
        ack_wait = float(_option(command, "--ack-wait")) if "--ack-wait" in command else 60.0
        assert heartbeat < ack_wait, name


def test_ports_are_published_on_127_0_0_1_only(compose):
    published = {}
    for name, service in compose["services"].items():
        for port in service.get("ports", []):
            assert isinstance(port, str) and port.startswith("127.0.0.1:"), f"{name} publishes {port!r}"
            published[name] = _default(port)
        assert service.get("network_mode") != "host", name
    assert published == {"nats": "127.0.0.1:4222:4222", "s3": "127.0.0.1:9000:9000"}


def test_nats_authenticates_from_an_env_file_as_in_k8s(compose):
    nats = compose["services"]["nats"]
    conf_path = _option(nats["command"], "-c")
    nats_dockerfile = (DOCKER / "nats.Dockerfile").read_text()
    assert f"COPY docker/nats.conf {conf_path}" in nats_dockerfile, "roomflow/nats must carry docker/nats.conf"
    conf = (DOCKER / "nats.conf").read_text()
    assert re.search(r"authorization\s*\{[^}]*user:\s*\$ROOMFLOW_NATS_USER[^}]*password:\s*\$ROOMFLOW_NATS_PASSWORD",
                     conf), "nats.conf must take user and password from the environment"
    k8s = (ROOT / "deploy" / "k8s" / "base" / "10-nats.yaml").read_text()
    assert "$ROOMFLOW_NATS_USER" in k8s and "$ROOMFLOW_NATS_PASSWORD" in k8s, "the same variables as deploy/k8s"
    server_files = _env_files(nats)
    assert server_files, "nats-server gets its credentials from an env file"
    for path in server_files:
        values = _env_file_values(path)
        assert values.get("ROOMFLOW_NATS_USER") and values.get("ROOMFLOW_NATS_PASSWORD"), path
    for name, service in _nats_clients(compose).items():
        assert _env_files(service) == server_files, f"{name}: NATS credentials from the server's env file"
        assert not {"ROOMFLOW_NATS_USER", "ROOMFLOW_NATS_PASSWORD", "ROOMFLOW_NATS_TOKEN"} & set(
            service.get("environment", {})), f"{name}: NATS credentials inline in the compose file"


def test_no_password_in_any_command(compose):
    passwords = {value for path in _env_files(compose["services"]["nats"])
                 for key, value in _env_file_values(path).items() if "PASSWORD" in key}
    passwords |= {_default(value) for service in compose["services"].values()
                  for key, value in service.get("environment", {}).items() if "SECRET" in key or "PASSWORD" in key}
    assert passwords
    for name, service in compose["services"].items():
        argv = [str(arg) for key in ("command", "entrypoint") for arg in (service.get(key) or [])]
        for arg in argv:
            assert not any(secret in arg for secret in passwords), f"{name}: a password in its command line"
            assert arg not in {"--pass", "--password", "--user", "--auth"}, f"{name}: credentials as arguments"
            assert not (arg.startswith("nats://") and urlsplit(arg).password), f"{name}: a password in {arg}"


def test_gpu_stages_reserve_a_gpu(compose):
    for stage in STAGES:
        service = compose["services"][f"{stage}-worker"]
        gpu = "deploy" in service and "reservations" in service["deploy"].get("resources", {})
        should = stage in {"nerf", "segment"} or get_stage(stage).resources == "gpu"
        assert gpu == should, f"{stage}-worker: GPU reservation {gpu}, expected {should}"


@pytest.mark.skipif(shutil.which("docker-compose") is None, reason="no docker-compose client")
@pytest.mark.parametrize("profile", ["stubbed", "full"])
def test_docker_compose_accepts_the_file(profile):
    """docker-compose's own schema check (no daemon needed)."""
    checked = subprocess.run(["docker-compose", "-p", "check", "-f", str(COMPOSE_FILE), "--profile", profile,
                              "config", "-q"], capture_output=True, text=True, timeout=60)
    assert checked.returncode == 0, checked.stderr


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
