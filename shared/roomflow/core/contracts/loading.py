"""Load and dump contracts with errors that name the field and the problem."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from roomflow.core.errors import InputError

ModelT = TypeVar("ModelT", bound=BaseModel)


def _field_path(location: tuple[Any, ...]) -> str:
    text = ""
    for part in location:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            text += ("." if text else "") + str(part)
    return text or "(document)"


def describe_validation_error(error: ValidationError, source: str) -> str:
    """One readable line per problem: ``<source>: <field.path>: <message> (got <value>)``."""
    lines = []
    for item in error.errors():
        value = item.get("input")
        got = "" if isinstance(value, (dict, list)) else f" (got {value!r})"
        lines.append(f"{source}: {_field_path(item['loc'])}: {item['msg']}{got}")
    return "\n".join(lines)


def parse_model(model: type[ModelT], data: Any, source: str) -> ModelT:
    """Validate a Python value as ``model``; raise InputError naming each bad field."""
    try:
        return model.model_validate(data)
    except ValidationError as error:
        raise InputError(
            describe_validation_error(error, source),
            hint=f"correct the named field(s) in {source}",
        ) from None


def load_model(model: type[ModelT], path: Path | str) -> ModelT:
    """Read a JSON file and validate it as ``model``."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: file not found", hint="check the path")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise InputError(
            f"{path}: not valid JSON at line {error.lineno} column {error.colno}: {error.msg}",
            hint="fix the JSON syntax",
        ) from None
    return parse_model(model, data, str(path))


def dump_model(model: BaseModel, path: Path | str) -> Path:
    """Write a model as indented JSON, atomically (temp file + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(path.name + ".tmp")
    temporary.write_text(model.model_dump_json(indent=2))
    temporary.replace(path)
    return path
