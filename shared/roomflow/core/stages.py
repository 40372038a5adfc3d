"""Stage registry and the context a stage function runs in.

A stage is ``func(ctx: StageContext, params: ParamsModel) -> dict[str, Path]``: it reads its
inputs from ``ctx.inputs`` (local paths, read-only), writes outputs under ``ctx.work_dir`` and
returns output name -> path (a file, or a directory stored as a TREE artifact). It never sees
the bus or the store: the runner and the worker harness move bytes in and out.

Register with the :func:`stage` decorator in a module that a distribution names as an entry
point of group ``roomflow.stages`` (``NAME = "package.module"``); the registry imports that module
on first use. The core names no stage: the builtin ones are entry points like any other. A
stage whose distribution extra (named like the stage) is not installed is listed as unavailable
with the install command (:func:`unavailable_stages`).
"""

from __future__ import annotations

import functools
import importlib
import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

from pydantic import BaseModel

from roomflow.core.errors import BackendUnavailable, NotFoundError
from roomflow.core.params import lax_models, suggestion
from roomflow.core.progress import Progress

#: entry-point group naming each stage's registering module
ENTRY_POINT_GROUP = "roomflow.stages"


@functools.cache
def stage_entry_points() -> dict[str, metadata.EntryPoint]:
    """stage name -> its entry point, from every installed distribution (read once)."""
    return {point.name: point for point in metadata.entry_points(group=ENTRY_POINT_GROUP)}


@dataclass(frozen=True)
class Unavailable:
    """A stage that cannot load here: the packages missing and how to install them."""

    name: str
    missing: tuple[str, ...]
    install: str | None  # e.g. pip install 'roomflow[sfm]'

    @property
    def reason(self) -> str:
        verb = "is" if len(self.missing) == 1 else "are"
        text = f"{', '.join(self.missing)} {verb} not installed"
        return f"{text}; install with: {self.install}" if self.install else text


def _missing_requirements(point: metadata.EntryPoint) -> Unavailable | None:
    """The packages of the stage's extra (its distribution's Requires-Dist) that are not installed."""
    from packaging.requirements import Requirement

    dist = point.dist
    if dist is None:
        return None
    own = dist.metadata["Name"]
    missing = []
    for line in dist.requires or []:
        requirement = Requirement(line)
        marker = requirement.marker
        if marker is None or requirement.name == own:
            continue
        if not marker.evaluate({"extra": point.name}) or marker.evaluate({"extra": ""}):
            continue  # not a requirement of this stage's extra
        try:
            metadata.distribution(requirement.name)
        except metadata.PackageNotFoundError:
            missing.append(requirement.name)
    if not missing:
        return None
    return Unavailable(point.name, tuple(missing), f"pip install '{own}[{point.name}]'")


def unavailability(name: str) -> Unavailable | None:
    """Why stage ``name`` cannot load on this machine, or None when it can (or is unknown)."""
    point = stage_entry_points().get(name)
    if point is None or name in _REGISTRY:
        return None
    lacking = _missing_requirements(point)
    if lacking is not None:
        return lacking
    try:
        importlib.import_module(point.module)
    except ModuleNotFoundError as error:
        if error.name and error.name.split(".")[0] != "roomflow":
            return Unavailable(name, (error.name.split(".")[0],), None)
        raise
    return None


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
    """Register ``func`` as stage ``name``. Bump ``version`` when its results would change.

    ``params`` must refuse unknown keys, nested models included (derive them from
    :class:`roomflow.core.params.StageParams`): a TypeError otherwise.
    """
    lax = lax_models(params)
    if lax:
        raise TypeError(f"stage {name}: params model(s) {', '.join(lax)} accept unknown keys; "
                        "derive them from roomflow.core.params.StageParams")

    def register(func: Callable[[StageContext, Any], StageOutputs]):
        _REGISTRY[name] = StageSpec(
            name=name, version=version, func=func, params_model=params, inputs=dict(inputs),
            outputs=dict(outputs), optional_inputs=frozenset(optional_inputs), resources=resources,
            description=(func.__doc__ or "").strip().split("\n")[0],
        )
        return func

    return register


def stage_names() -> list[str]:
    """Every stage known here: the entry points, then stages registered directly (tests)."""
    names = list(stage_entry_points())
    return names + [name for name in _REGISTRY if name not in names]


def get_stage(name: str) -> StageSpec:
    """The registered stage ``name`` (importing its module on first use).

    NotFoundError (with the closest name) for an unknown stage; BackendUnavailable, naming the
    missing packages and the install command, for a stage whose dependencies are not installed.
    """
    if name not in _REGISTRY:
        lacking = unavailability(name)
        if lacking is not None:
            raise BackendUnavailable(f"stage {name} is unavailable: {lacking.reason.split('; ')[0]}",
                                     hint=lacking.install or f"install {', '.join(lacking.missing)}")
    if name not in _REGISTRY:
        point = stage_entry_points().get(name)
        if point is not None:
            raise NotFoundError(f"entry point {name} = {point.value!r} registers no stage {name!r}",
                                hint=f"decorate the stage function with @stage({name!r}, ...)")
        raise NotFoundError(f"no stage named {name!r}{suggestion(name, stage_names())}",
                            hint="`roomflow stages` lists the registered stages")
    return _REGISTRY[name]


def all_stages() -> list[StageSpec]:
    """Every stage that loads on this machine (see :func:`unavailable_stages` for the others)."""
    names = [name for name in stage_names() if name in _REGISTRY or unavailability(name) is None]
    return [_REGISTRY[name] for name in names if name in _REGISTRY]


def unavailable_stages() -> list[Unavailable]:
    """The installed stages whose dependencies are missing here."""
    return [lacking for name in stage_names() if (lacking := unavailability(name)) is not None]
