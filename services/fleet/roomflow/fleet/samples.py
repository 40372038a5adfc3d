"""Small sample campuses: tiny rooms with different sizes, layouts and supply vents (for demos and tests).

Room ``i`` is the synth ``tiny`` preset grown by 0.25 m x 0.15 m per step, with one supply vent,
or two in every third room, so rooms differ in volume, furniture placement and outdoor air.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import yaml


SAMPLE_ROOM = Path(__file__).with_name("sample_room.yaml")


def sample_spec(index: int) -> dict:
    """The synth RoomSpec (a mapping, validated by the synth stage) of sample room ``index``."""
    spec = yaml.safe_load(SAMPLE_ROOM.read_text())
    lx, ly, h = spec["size"]
    size = [round(lx + 0.25 * index, 2), round(ly + 0.15 * index, 2), h]
    vents = [{"kind": "supply", "centre": [0.9, 0.9]}, {"kind": "exhaust", "centre": [size[0] - 0.6, size[1] - 0.5]}]
    if index % 3 == 2:
        vents.append({"kind": "supply", "centre": [size[0] - 0.9, 0.9]})
    return {**spec, "name": f"tiny-{index}", "size": size, "vents": vents}


def write_sample_scenes(folder: Path, count: int) -> list[Path]:
    """scene-<i>.json (true scenes of the sample rooms, no rendering: the synth stage with 0 frames)."""
    from roomflow.core.local_run import run_stage_locally

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for index in range(count):
        run = run_stage_locally("synth", {}, {"spec": sample_spec(index), "seed": index, "frames": 0, "video": False},
                                folder / ".synth" / str(index))
        path = folder / f"scene-{index}.json"
        shutil.copyfile(run.outputs["capture"] / "truth" / "scene.json", path)
        path.chmod(0o644)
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
