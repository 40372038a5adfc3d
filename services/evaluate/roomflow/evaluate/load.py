"""Read the scene documents the evaluator compares."""

from __future__ import annotations

from pathlib import Path

from roomflow.core.contracts.loading import parse_model
from roomflow.core.contracts.scene import Scene
from roomflow.core.errors import InputError


def load_scene(path: str | Path, role: str) -> Scene:
    """A Scene from a scene.json (``role`` names it in errors: 'truth' / 'pred')."""
    import json

    path = Path(path)
    if path.is_dir():
        for candidate in (path / "scene.json", path / "truth" / "scene.json"):
            if candidate.is_file():
                path = candidate
                break
    if not path.is_file():
        raise InputError(f"{role} scene {path} does not exist", hint=f"give the {role} scene.json path")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise InputError(f"{role} scene {path} is not JSON: {error}", hint="give a scene.json file") from None
    return parse_model(Scene, data, source=f"{role} scene {path}")
