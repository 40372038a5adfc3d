"""Finite numbers in free-form JSON (params, metadata): JSON has no NaN or infinity, so they never round-trip."""

from __future__ import annotations

import math
from typing import Any


def non_finite_at(value: Any, where: str = "") -> str | None:
    """The path of the first NaN or infinite float inside a JSON-like value, or None."""
    if isinstance(value, float) and not math.isfinite(value):
        return where or "(value)"
    if isinstance(value, dict):
        items = ((f"{where}.{key}" if where else str(key), child) for key, child in value.items())
    elif isinstance(value, (list, tuple)):
        items = ((f"{where}[{index}]", child) for index, child in enumerate(value))
    else:
        return None
    for path, child in items:
        if (found := non_finite_at(child, path)) is not None:
            return found
    return None


def require_finite(value: Any) -> Any:
    """A pydantic validator body: ValueError naming the NaN/infinite entry."""
    if (where := non_finite_at(value)) is not None:
        raise ValueError(f"{where} must be a finite number (JSON has no NaN or infinity)")
    return value
