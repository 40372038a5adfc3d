"""Stage parameters that refuse what they do not know.

Every stage's params model (and every model nested in one) derives from :class:`StageParams`,
which forbids unknown keys: a misspelt key fails before any work starts, with the stage and the
closest valid name, instead of silently running with the default (and dropping out of the cache
key). :func:`parse_params` is the one place params are validated (``roomflow stage``, the runner,
the bus worker, the run config).
"""

from __future__ import annotations

import difflib
import typing
from collections.abc import Iterator
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError

from roomflow.core.errors import InputError

ParamsT = TypeVar("ParamsT", bound=BaseModel)


class StageParams(BaseModel):
    """Base of every stage parameter model: unknown keys are an error, never ignored."""

    model_config = ConfigDict(extra="forbid")


def _models_in(annotation: Any) -> Iterator[type[BaseModel]]:
    """The pydantic model classes named anywhere in a type annotation (``list[X] | None`` -> X)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        yield annotation
    for argument in typing.get_args(annotation):
        yield from _models_in(argument)


def nested_models(model: type[BaseModel]) -> list[type[BaseModel]]:
    """``model`` and every model reachable through its fields, each once."""
    found: list[type[BaseModel]] = []
    pending = [model]
    while pending:
        current = pending.pop()
        if current in found:
            continue
        found.append(current)
        for field in current.model_fields.values():
            pending.extend(_models_in(field.annotation))
    return found


def lax_models(model: type[BaseModel]) -> list[str]:
    """Names of the models in ``model``'s tree that would accept unknown keys (empty: all strict)."""
    return [m.__name__ for m in nested_models(model) if m.model_config.get("extra") != "forbid"]


def _model_at(model: type[BaseModel], location: tuple[Any, ...]) -> type[BaseModel] | None:
    """The model that owns the last key of ``location`` (list indexes and dict keys are skipped)."""
    current: type[BaseModel] | None = model
    for part in location:
        if current is None:
            return None
        fields = {(f.alias or n): f for n, f in current.model_fields.items()}
        if isinstance(part, str) and part in fields:
            inner = list(_models_in(fields[part].annotation))
            current = inner[0] if inner else None
        # an int (list index) or a dict key: stay on the element model found at the container
    return current


def _field_names(model: type[BaseModel]) -> list[str]:
    return [field.alias or name for name, field in model.model_fields.items()]


def _path(location: tuple[Any, ...]) -> str:
    text = ""
    for part in location:
        text += f"[{part}]" if isinstance(part, int) else ("." if text else "") + str(part)
    return text


def suggestion(word: str, choices: list[str]) -> str:
    """`` (did you mean X?)`` for the closest of ``choices``, or '' when none is close."""
    close = difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
    return f" (did you mean {close[0]}?)" if close else ""


def describe_params_error(error: ValidationError, stage: str, model: type[BaseModel], prefix: str = "") -> str:
    """One clause per problem, joined by '; ': ``KEY: unknown parameter of STAGE (did you mean K?)``."""
    clauses = []
    for item in error.errors():
        location = tuple(item["loc"])
        where = prefix + (_path(location) or "(params)")
        if item["type"] == "extra_forbidden":
            owner = _model_at(model, location[:-1])
            choices = _field_names(owner) if owner is not None else []
            clauses.append(f"{where}: unknown parameter of {stage}{suggestion(str(location[-1]), choices)}")
        else:
            value = item.get("input")
            got = "" if isinstance(value, (dict, list)) else f" (got {value!r})"
            clauses.append(f"{where}: {item['msg']}{got}")
    return "; ".join(clauses)


def parse_params(stage: str, model: type[ParamsT], data: Any, prefix: str = "") -> ParamsT:
    """Validate ``data`` as stage ``stage``'s params; InputError naming each bad key (and the fix)."""
    try:
        return model.model_validate(data if data is not None else {})
    except ValidationError as error:
        raise InputError(describe_params_error(error, stage, model, prefix),
                         hint=f"`roomflow stages` lists the parameters of {stage}") from None
