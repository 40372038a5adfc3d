"""RunConfig: what `roomflow run` executes, with which backends and parameters.

Loadable from JSON or YAML (``--config FILE``); ``--backend STAGE=NAME`` overrides one backend.
Every stage's params (and backend) are validated against that stage's own params model at load,
so a misspelt key fails before any work with the closest valid name. The config carries no
defaults of its own: a stage's default backend is its params model's default.
"""

from __future__ import annotations

import typing
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from roomflow.core.errors import InputError
from roomflow.core.params import parse_params, suggestion
from roomflow.core.stages import get_stage, stage_names

#: run configs named by a word instead of a path (``--config demo``)
NAMED_CONFIGS = {"demo": Path(__file__).with_name("demo.yaml")}
#: the pipeline's stages in order (the runner derives the real order from the data flow)
PIPELINE_STAGES = ["ingest", "sfm", "nerf", "segment", "lift", "instance", "fit", "mesh", "solve", "metrics"]


class RunConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")

    backends: dict[str, str] = Field(default_factory=dict,
                                     description="stage -> backend (the stage's own default when not named; "
                                                 "`roomflow stages` lists each stage's backend choices)")
    params: dict[str, dict[str, Any]] = Field(default_factory=dict, description="stage -> params (merged over defaults)")
    configurations: list[str] = Field(default_factory=lambda: ["empty", "chairs+tables"],
                                      description="scene configurations to simulate")
    until: str | None = Field(default=None, description="stop after this stage")
    mesh_preset: str = Field(default="coarse", description="mesh preset: coarse | default")
    thermal: bool = Field(default=False, description=(
        "buoyant solve with occupant heat for every configuration (solve param thermal.enabled, mesh snap off); "
        "without it a configuration the scene flags `thermal: true` is still solved buoyant"))
    mesh_convergence: list[str] = Field(default_factory=list, description=(
        "mesh_convergence.json files of `roomflow validate mesh --preset P --configuration NAME` (P = mesh_preset): "
        "their room-average t50 GCI shows in each configuration's headline (else 'none computed')"))

    def stage_params(self, stage: str) -> dict[str, Any]:
        params = dict(self.params.get(stage, {}))
        if stage in self.backends:
            params.setdefault("backend", self.backends[stage])
        return params

    def resolved_backends(self) -> dict[str, str]:
        """stage -> the backend each pipeline stage with backends runs (named here or its default)."""
        found = {}
        for name in PIPELINE_STAGES:
            field = get_stage(name).params_model.model_fields.get("backend")
            if field is not None:
                found[name] = self.backends.get(name, field.default)
        return found


def backend_choices(stage: str) -> list[str]:
    """The backends a stage offers (its params' ``backend`` Literal); [] when it has none."""
    field = get_stage(stage).params_model.model_fields.get("backend")
    return [] if field is None else [str(choice) for choice in typing.get_args(field.annotation)]


def _known_stage(name: str, where: str) -> None:
    if name not in stage_names():
        raise InputError(f"{where}: unknown stage{suggestion(name, stage_names())}",
                         hint="`roomflow stages` lists the stages")


def validate_run_config(config: RunConfig) -> RunConfig:
    """Check every stage name, backend and params key against the stages' own models (InputError)."""
    for name, backend in config.backends.items():
        _known_stage(name, f"backends.{name}")
        choices = backend_choices(name)
        if not choices:
            raise InputError(f"backends.{name}: stage {name} has no backends",
                             hint="remove it from backends")
        if backend not in choices:
            raise InputError(f"backends.{name}: {backend!r} is not a backend of {name}{suggestion(backend, choices)}",
                             hint=f"one of {', '.join(choices)}")
    for name in config.params:
        _known_stage(name, f"params.{name}")
    for name in set(config.params) | set(config.backends):
        spec = get_stage(name)
        parse_params(name, spec.params_model, config.stage_params(name), prefix=f"params.{name}.")
    return config


def load_run_config(path: Path | None, backend_overrides: list[str] | None = None, until: str | None = None) -> RunConfig:
    """Read a config file (JSON/YAML) and apply --backend STAGE=NAME and --until."""
    data: dict[str, Any] = {}
    if path is not None:
        path = NAMED_CONFIGS.get(str(path), Path(path)) if not Path(path).exists() else Path(path)
        if not path.exists():
            raise InputError(f"config file {path} does not exist", hint="check the --config path")
        text = path.read_text()
        if path.suffix in {".yaml", ".yml"}:
            import yaml

            data = yaml.safe_load(text) or {}
        else:
            import json

            data = json.loads(text)
    from roomflow.core.contracts.loading import parse_model

    return with_overrides(parse_model(RunConfig, data, str(path) if path else "run config"), backend_overrides, until)


def with_overrides(config: RunConfig, backend_overrides: list[str] | None = None, until: str | None = None) -> RunConfig:
    """``config`` with --backend STAGE=NAME items and --until applied (InputError on a bad one)."""
    config = config.model_copy(deep=True)
    for item in backend_overrides or []:
        if "=" not in item:
            raise InputError(f"--backend {item!r} is not STAGE=NAME", hint="e.g. --backend nerf=oracle")
        stage_name, backend = item.split("=", 1)
        with_backends = [name for name in PIPELINE_STAGES if backend_choices(name)]
        if stage_name not in with_backends:
            raise InputError(f"--backend {item}: stage {stage_name!r} has no backends{suggestion(stage_name, with_backends)}",
                             hint=f"stages with backends: {', '.join(with_backends)}")
        choices = backend_choices(stage_name)
        if backend not in choices:
            raise InputError(f"--backend {item}: {backend!r} is not a backend of {stage_name}{suggestion(backend, choices)}",
                             hint=f"one of {', '.join(choices)}")
        config.backends[stage_name] = backend
    if until is not None:
        if until not in PIPELINE_STAGES:
            raise InputError(f"--until {until!r} is not a pipeline stage{suggestion(until, PIPELINE_STAGES)}",
                             hint=f"one of {', '.join(PIPELINE_STAGES)}")
        config.until = until
    return validate_run_config(config)
