"""Stage registry and the context a stage function runs in.

A stage is ``func(ctx: StageContext, params: ParamsModel) -> dict[str, Path]``: it reads its
inputs from ``ctx.inputs`` (local paths, read-only), writes outputs under ``ctx.work_dir`` and
returns output name -> path (a file, or a directory stored as a TREE artifact). It never sees
the bus or the store: the runner and the worker harness move bytes in and out.

Register with the :func:`stage` decorator in ``services/<stage>/stage.py``; the registry imports
those modules lazily by name (:data:`STAGE_MODULES`).
"""

from __future__ import annotations

import importlib
import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import BaseModel

from roomflow.core.errors import NotFoundError
from roomflow.core.progress import Progress

#: stage name -> module that registers it (imported on first use).
STAGE_MODULES: dict[str, str] = {
    "synth": "roomflow.synth.stage",
    "evaluate": "roomflow.evaluate.stage",
    "ingest": "roomflow.ingest.stage",
    "sfm": "roomflow.sfm.stage",
    "nerf": "roomflow.nerf.stage",
    "segment": "roomflow.segment.stage",
    "lift": "roomflow.lift.stage",
    "instance": "roomflow.instance.stage",
    "fit": "roomflow.fit.stage",
    "mesh": "roomflow.mesh.stage",
    "solve": "roomflow.solve.stage",
    "metrics": "roomflow.metrics.stage",
    "samplecloud": "roomflow.core.builtin_stages",
    "cloudstats": "roomflow.core.builtin_stages",
    "voxeldown": "roomflow.core.builtin_stages",
}

StageOutputs = dict[str, Path | tuple[Path, str]]


@dataclass
class StageContext:
    """Everything a stage function may touch."""

    stage: str
    inputs: dict[str, Path]
    work_dir: Path
    progress: Progress
    log: logging.Logger
    figures: dict[str, Any] = field(default_factory=dict)

    def output_path(self, name: str) -> Path:
        """A fresh path under the work dir for an output file or folder called ``name``."""
        path = self.work_dir / "outputs" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        return path

    def has_input(self, name: str) -> bool:
        return name in self.inputs


@dataclass(frozen=True)
class StageSpec:
    """A registered stage: its function, parameter model, declared inputs and outputs."""

    name: str
    version: str
    func: Callable[[StageContext, Any], StageOutputs]
    params_model: type[BaseModel]
    inputs: dict[str, str]  # name -> description; 'results*' accepts results:<anything>
    outputs: dict[str, str]
    optional_inputs: frozenset[str] = frozenset()
    resources: str = "cpu"  # cpu | gpu | mpi: which node pool the worker is deployed to
    description: str = ""

    @property
    def required_inputs(self) -> set[str]:
        """Declared inputs that must be given (a name ending in '*' is a variadic family: optional)."""
        return {n for n in self.inputs if not n.endswith("*")} - set(self.optional_inputs)

    def accepts_input(self, name: str) -> bool:
        """True for a declared name, or 'results:empty' when 'results*' is declared (variadic inputs)."""
        return name in self.inputs or any(
            declared.endswith("*") and name.startswith(declared[:-1]) for declared in self.inputs)


_REGISTRY: dict[str, StageSpec] = {}


def stage(name: str, *, version: str, params: type[BaseModel], inputs: dict[str, str],
          outputs: dict[str, str], optional_inputs: tuple[str, ...] = (), resources: str = "cpu"):
    """Register ``func`` as stage ``name``. Bump ``version`` when its results would change."""

    def register(func: Callable[[StageContext, Any], StageOutputs]):
        _REGISTRY[name] = StageSpec(
            name=name, version=version, func=func, params_model=params, inputs=dict(inputs),
            outputs=dict(outputs), optional_inputs=frozenset(optional_inputs), resources=resources,
            description=(func.__doc__ or "").strip().split("\n")[0],
        )
        return func

    return register


def get_stage(name: str) -> StageSpec:
    """The registered stage ``name`` (importing its module on first use)."""
    if name not in _REGISTRY and name in STAGE_MODULES:
        importlib.import_module(STAGE_MODULES[name])
    if name not in _REGISTRY:
        raise NotFoundError(f"no stage named {name!r}", hint="`roomflow stages` lists the registered stages")
    return _REGISTRY[name]


def all_stages(skip_unavailable: bool = True) -> list[StageSpec]:
    """Every stage whose module imports on this machine."""
    for name, module in STAGE_MODULES.items():
        if name in _REGISTRY:
            continue
        try:
            importlib.import_module(module)
        except ModuleNotFoundError:
            if not skip_unavailable:
                raise
    return [_REGISTRY[name] for name in STAGE_MODULES if name in _REGISTRY]
