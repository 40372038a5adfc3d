"""RunConfig: what `roomflow run` executes, with which backends and parameters.

Loadable from JSON or YAML (``--config FILE``); ``--backend STAGE=NAME`` overrides one backend.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from roomflow.core.errors import InputError

#: the pipeline's stages in order (the runner derives the real order from the data flow)
PIPELINE_STAGES = ["ingest", "sfm", "nerf", "segment", "lift", "instance", "fit", "mesh", "solve", "metrics"]
#: stages with a `backend` param, and the backend used when nothing is said
DEFAULT_BACKENDS = {"sfm": "colmap", "nerf": "stereo", "segment": "oracle"}


class RunConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")

    backends: dict[str, str] = Field(default_factory=lambda: dict(DEFAULT_BACKENDS),
                                     description="stage -> backend (sfm: colmap|oracle, nerf: stereo|nerfstudio|oracle, segment: sam3|onnx|oracle)")
    params: dict[str, dict[str, Any]] = Field(default_factory=dict, description="stage -> params (merged over defaults)")
    configurations: list[str] = Field(default_factory=lambda: ["empty", "chairs+tables"],
                                      description="scene configurations to simulate")
    until: str | None = Field(default=None, description="stop after this stage")
    mesh_preset: str = Field(default="coarse", description="mesh preset: coarse | default")

    def stage_params(self, stage: str) -> dict[str, Any]:
        params = dict(self.params.get(stage, {}))
        if stage in self.backends:
            params.setdefault("backend", self.backends[stage])
        return params


def load_run_config(path: Path | None, backend_overrides: list[str] | None = None, until: str | None = None) -> RunConfig:
    """Read a config file (JSON/YAML) and apply --backend STAGE=NAME and --until."""
    data: dict[str, Any] = {}
    if path is not None:
        path = Path(path)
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
        if stage_name not in DEFAULT_BACKENDS:
            raise InputError(f"--backend {item!r}: stage {stage_name!r} has no backends",
                             hint=f"stages with backends: {', '.join(DEFAULT_BACKENDS)}")
        config.backends[stage_name] = backend
    if until is not None:
        if until not in PIPELINE_STAGES:
            raise InputError(f"--until {until!r} is not a pipeline stage", hint=f"one of {', '.join(PIPELINE_STAGES)}")
        config.until = until
    return config
