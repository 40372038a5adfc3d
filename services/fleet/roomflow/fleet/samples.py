"""Small sample campuses: tiny rooms with different sizes, layouts and supply vents (for demos and tests).

Room ``i`` is the synth ``tiny`` preset grown by 0.25 m x 0.15 m per step, with one supply vent,
or two in every third room, so rooms differ in volume, furniture placement and outdoor air.
"""

from __future__ import annotations

from pathlib import Path

import yaml


def sample_spec(index: int):
    from roomflow.synth.spec import VentSpec, preset_spec

    spec = preset_spec("tiny")
    lx, ly, h = spec.size
    size = (round(lx + 0.25 * index, 2), round(ly + 0.15 * index, 2), h)
    vents = [VentSpec(kind="supply", centre=(0.9, 0.9)), VentSpec(kind="exhaust", centre=(size[0] - 0.6, size[1] - 0.5))]
    if index % 3 == 2:
        vents.append(VentSpec(kind="supply", centre=(size[0] - 0.9, 0.9)))
    return spec.model_copy(update={"name": f"tiny-{index}", "size": size, "vents": vents})


def write_sample_scenes(folder: Path, count: int) -> list[Path]:
    """scene-<i>.json (true scenes of the sample rooms, no rendering) in ``folder``."""
    from roomflow.synth.layout import build_room

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for index in range(count):
        scene = build_room(sample_spec(index), seed=index).scene
        path = folder / f"scene-{index}.json"
        path.write_text(scene.model_dump_json(indent=1))
        paths.append(path)
    return paths


def write_campus(path: Path, fleet: str, sources: list[Path], kind: str = "scene",
                 configurations: list[str] | None = None, config: Path | None = None) -> Path:
    """A campus.yaml naming each source as room R<i> (building A/B alternating, 8-30 occupants)."""
    rooms = [{"id": f"R{100 + index}", "building": "AB"[index % 2], "occupancy": 8 + (index * 7) % 23,
              kind: str(source)} for index, source in enumerate(sources)]
    document = {"fleet": fleet, "configurations": configurations or ["empty", "chairs+tables"], "rooms": rooms}
    if config is not None:
        document["config"] = str(config)
    path = Path(path)
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    return path
