"""Each stage image installs the core plus exactly its own stage's extra (docker/*.Dockerfile, offline).

An image's roomflow installs are read from its RUN lines (`pip install .`, `".[sfm]"`,
`"/opt/roomflow[sfm]"`), added to those of the image it builds FROM (the ARG default names it),
and compared with pyproject.toml's extras: the worker of stage S gets {S} when S has an extra, no
extra otherwise (base and foam install the core alone), never `all` or `dev`.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]
DOCKER = ROOT / "docker"
EXTRAS = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"])
#: `pip install .`, `".[nerf]"` or `"/opt/roomflow[sfm]"` (the sources the base images copy)
INSTALL = re.compile(r"""pip install (?:-\S+ )*["']?(?:\.|/opt/roomflow)(?:\[([a-z0-9_,-]+)\])?["']?(?=\s|$)""")


def dockerfiles() -> dict[str, str]:
    return {path.name.removesuffix(".Dockerfile"): path.read_text() for path in DOCKER.glob("*.Dockerfile")}


def installs(text: str) -> list[set[str]]:
    """The extras of each roomflow install in a Dockerfile, one set per `pip install` of the project."""
    joined = re.sub(r"\\\n", " ", text)
    return [set(filter(None, (match.group(1) or "").split(","))) for match in INSTALL.finditer(joined)]


def parent(text: str) -> str | None:
    """The roomflow image a Dockerfile builds FROM (through its ARG default), None for an outside image."""
    first = re.search(r"^FROM (\S+)", text, re.M).group(1)
    arg = re.fullmatch(r"\$\{(\w+)\}", first)
    if arg:
        first = re.search(rf"^ARG {arg.group(1)}=(\S+)", text, re.M).group(1)
    found = re.fullmatch(r"roomflow/([a-z0-9-]+):\S+", first)
    return found.group(1) if found else None


def effective_extras(image: str, files: dict[str, str]) -> set[str]:
    own = set().union(*installs(files[image]))
    above = parent(files[image])
    return own | (effective_extras(above, files) if above else set())


def test_base_images_install_the_core_alone():
    files = dockerfiles()
    for image in ("base", "foam"):
        assert parent(files[image]) is None and installs(files[image]) == [set()], image


def test_every_stage_image_installs_exactly_its_stage_extra():
    files = dockerfiles()
    for image, text in files.items():
        stages = re.findall(r'^CMD \["worker", "([a-z0-9]+)"', text, flags=re.M)
        if not stages:
            continue
        stage = stages[0]
        assert image == stage, f"{image}.Dockerfile serves {stage}"
        assert effective_extras(image, files) == ({stage} & EXTRAS), (image, installs(text))
        if parent(text) is not None:  # built on a core image: at most one install, of the stage's extra
            assert installs(text) in ([], [{stage}]), image


def test_every_compose_worker_runs_an_image_with_its_stage_extra_only():
    files = dockerfiles()
    compose = yaml.safe_load((DOCKER / "docker-compose.yml").read_text())
    workers = {name: s for name, s in compose["services"].items() if s.get("command", [None])[0] == "worker"}
    assert workers
    for name, service in workers.items():
        stage = service["command"][1]
        image = Path(service["build"]["dockerfile"]).name.removesuffix(".Dockerfile")
        assert effective_extras(image, files) == ({stage} & EXTRAS), f"{name} runs {image}"
        for arg, value in service["build"].get("args", {}).items():
            assert re.search(rf"^ARG {arg}={re.escape(value)}$", files[image], re.M), f"{name}: {arg}={value}"


def test_every_stage_with_an_extra_has_its_own_image():
    files = dockerfiles()
    for stage in EXTRAS - {"all", "dev", "workflow", "editor"}:
        assert stage in files, f"no docker/{stage}.Dockerfile for the {stage} extra"
