"""Well-mixed check: in a small room stirred by a strong supply jet the volume-average decay
follows exp(-t Q / V), so its t50 is close to ln 2 x V / Q (Q: supply flow, V: meshed air volume)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from roomflow.core.contracts.scene import MonitorPoint, RoomShell, Scene, VentPatch


def stirred_room_scene(size_m: float = 1.2, jet_speed: float = 2.0) -> Scene:
    """An empty cube room, one central 0.2 x 0.2 m ceiling supply blowing down at ``jet_speed`` m/s
    (the jet hits the floor and stirs the room), one exhaust in a ceiling corner."""
    return Scene(
        name="stirred-cube", shell=RoomShell(size=(size_m, size_m, size_m)),
        patches=[VentPatch(id="supply", kind="supply", centre=(size_m / 2, size_m / 2), size=(0.2, 0.2),
                           velocity=(0.0, 0.0, -jet_speed), k=0.015 * (jet_speed / 0.5) ** 2,
                           epsilon=0.004 * (jet_speed / 0.5) ** 3),
                 VentPatch(id="exhaust", kind="exhaust", centre=(0.15, 0.15), size=(0.2, 0.2))],
        monitors=[MonitorPoint(id="m", position=(0.3 * size_m, 0.7 * size_m, 0.5 * size_m))],
    ).with_default_configurations()


def first_crossing_time(times: np.ndarray, values: np.ndarray, level: float) -> float:
    """First time ``values`` falls to ``level``, linearly interpolated (nan if never)."""
    below = np.flatnonzero(values <= level)
    if not len(below):
        return float("nan")
    index = below[0]
    if index == 0:
        return float(times[0])
    t0, t1, v0, v1 = times[index - 1], times[index], values[index - 1], values[index]
    return float(t0 + (v0 - level) * (t1 - t0) / (v0 - v1))


def well_mixed_figures(results_dir: Path) -> dict[str, float]:
    """Volume-average t50 from a results folder against ln 2 x V / Q."""
    info = json.loads((Path(results_dir) / "case_info.json").read_text())
    with open(Path(results_dir) / "volume_average.csv") as handle:
        rows = np.array(list(csv.reader(handle))[1:], dtype=float)
    t50 = first_crossing_time(rows[:, 0], rows[:, 1], 0.5)
    ideal = math.log(2) * info["volume_m3"] / info["supply_flow_m3s"]
    return {"t50_volume_average_s": t50, "ln2_V_over_Q_s": ideal, "relative_difference": t50 / ideal - 1}


def run_well_mixed_check(root: Path, base_cell_m: float = 0.1, iterations: int = 150) -> dict[str, float]:
    """Mesh and solve the stirred cube under ``root``; the figures of :func:`well_mixed_figures`."""
    from roomflow.core.local_run import run_stage_locally
    from roomflow.solve.solve_case import SolveParams, solve_case

    root.mkdir(parents=True, exist_ok=True)
    scene_path = root / "scene.json"
    scene_path.write_text(stirred_room_scene().model_dump_json(indent=1))
    meshed = run_stage_locally("mesh", {"scene": scene_path},
                               {"configuration": "empty", "preset": "coarse", "base_cell_m": base_cell_m}, root / "mesh")
    solve_case(meshed.outputs["case"], SolveParams(iterations=iterations, end_time_constants=1.5, steps_per_time_constant=60),
               root / "work", root / "results")
    return {"cells": meshed.figures["cells"], **well_mixed_figures(root / "results")}


if __name__ == "__main__":
    import sys
    import tempfile

    with tempfile.TemporaryDirectory(prefix="wellmixed_") as folder:
        arguments = sys.argv[1:]
        figures = run_well_mixed_check(Path(folder), *(float(arguments[0]),) if arguments else (),
                                       **({"iterations": int(arguments[1])} if len(arguments) > 1 else {}))
        print(json.dumps(figures))
