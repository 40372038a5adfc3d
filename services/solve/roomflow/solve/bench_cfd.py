"""CFD benchmark: cells, seconds per SIMPLE iteration and per scalar step, serial and with 2 ranks,
and our own overhead (case writing, log parsing, results) as a share of the solvers' time.

Run: ``.venv/bin/python -m roomflow.solve.bench_cfd`` (prints one JSON line per run and a summary).
The tiny furnished room (roomflow.testing.scenes) is meshed by the mesh stage through
roomflow.core.local_run; mesh seconds are that stage run's wall time (meshing and storing the case).
"""

from __future__ import annotations

import json
import logging
import shutil
import tempfile
import time
from pathlib import Path

from roomflow.core.local_run import LocalRun, run_stage_locally
from roomflow.solve.solve_case import SolveParams, load_timings, solve_case
from roomflow.testing.scenes import tiny_room_scene


def mesh_tiny_room(root: Path, base_cell_m: float) -> tuple[LocalRun, float]:
    """The tiny room's ``occupants`` configuration meshed by the mesh stage (coarse preset); (run, wall s)."""
    root.mkdir(parents=True, exist_ok=True)
    (root / "scene.json").write_text(tiny_room_scene().model_dump_json())
    started = time.perf_counter()
    meshed = run_stage_locally("mesh", {"scene": root / "scene.json"},
                               {"configuration": "occupants", "preset": "coarse", "base_cell_m": base_cell_m},
                               root / "mesh", use_cache=False)
    return meshed, time.perf_counter() - started


def bench_cfd(base_cell_m: float = 0.1, iterations: int = 200, scalar_steps: int = 100,
              ranks: tuple[int, ...] = (1, 2)) -> list[dict]:
    """Mesh the tiny furnished room once, then solve it with each rank count; one dict per run."""
    root = Path(tempfile.mkdtemp(prefix="bench_cfd_"))
    try:
        meshed, mesh_seconds = mesh_tiny_room(root, base_cell_m)
        case = meshed.outputs["case"]
        runs = []
        for count in ranks:
            params = SolveParams(iterations=iterations, scalar_dt_s=1.0, scalar_end_time_s=float(scalar_steps),
                                 ranks=count)
            info = solve_case(case, params, root / f"work{count}", root / f"results{count}",
                              timings_path=root / f"timings{count}.json")
            timing = load_timings(root / f"timings{count}.json")
            walls = timing.wall_seconds
            ours = walls["case_write"] + walls["log_parse"] + walls["results"]
            solver = walls["simple"] + walls["scalar"]
            runs.append({
                "ranks": count, "cells": info["cells"], "mesh_seconds": round(mesh_seconds, 2),
                "simple_iterations": iterations, "seconds_per_simple_iteration": timing.seconds_per_simple_iteration,
                "us_per_cell_per_iteration": 1e6 * timing.seconds_per_simple_iteration / info["cells"],
                "cpu_us_per_cell_per_iteration": 1e6 * timing.cpu_seconds_per_simple_iteration / info["cells"],
                "scalar_steps": scalar_steps, "seconds_per_scalar_step": timing.seconds_per_scalar_step,
                "cpu_seconds_per_scalar_step": timing.cpu_seconds_per_scalar_step,
                "simple_wall_s": walls["simple"], "scalar_wall_s": walls["scalar"],
                "overhead_s": round(ours, 4), "overhead_share_of_solver": ours / solver,
                "overhead_parts_s": {k: walls[k] for k in ("case_write", "log_parse", "results")},
            })
            print(json.dumps(runs[-1]), flush=True)
        if len(runs) > 1:
            base = runs[0]
            for run in runs[1:]:
                print(f"ranks {run['ranks']}: SIMPLE speed-up x{base['seconds_per_simple_iteration'] / run['seconds_per_simple_iteration']:.2f},"
                      f" scalar speed-up x{base['seconds_per_scalar_step'] / run['seconds_per_scalar_step']:.2f}")
        return runs
    finally:
        shutil.rmtree(root, ignore_errors=True)


def scalar_share(base_cell_m: float = 0.125, iterations: int = 300) -> list[dict]:
    """The scalar phase's share of the solve: today's fixed step (V/Q / 200, the baseline) against the
    adaptive step, on the same mesh in the same run; one dict per variant."""
    root = Path(tempfile.mkdtemp(prefix="bench_cfd_share_"))
    try:
        meshed, mesh_seconds = mesh_tiny_room(root, base_cell_m)
        case = meshed.outputs["case"]
        rows = []
        for label, cap in (("fixed V/Q/200 (baseline)", None), ("adaptive", SolveParams().scalar_max_dt_time_constants)):
            params = SolveParams(iterations=iterations, scalar_max_dt_time_constants=cap)
            info = solve_case(case, params, root / f"work_{cap}", root / f"results_{cap}",
                              timings_path=root / f"timings_{cap}.json")
            timing = load_timings(root / f"timings_{cap}.json")
            walls = timing.wall_seconds
            rows.append({"variant": label, "cells": info["cells"], "iterations": info["simple_iterations"],
                         "scalar_steps": info["scalar_step_count"], "simple_s": walls["simple"],
                         "scalar_s": walls["scalar"], "scalar_share": walls["scalar"] / (walls["simple"] + walls["scalar"]),
                         "us_per_cell_iteration": 1e6 * timing.seconds_per_simple_iteration / info["cells"]})
        cells = meshed.figures["cells"]
        print(f"mesh: {cells} cells in {mesh_seconds:.1f} s = {cells / mesh_seconds:.0f} cells/s")
        for row in rows:
            print(f"{row['variant']}: {row['cells']} cells, SIMPLE {row['iterations']} it {row['simple_s']:.1f} s "
                  f"({row['us_per_cell_iteration']:.1f} us/cell/iteration), scalar {row['scalar_steps']} steps "
                  f"{row['scalar_s']:.1f} s = {100 * row['scalar_share']:.0f}% of the solve "
                  f"(baseline {100 * rows[0]['scalar_share']:.0f}%)")
        return rows
    finally:
        shutil.rmtree(root, ignore_errors=True)


def main(quick: bool = False) -> list[dict]:
    """`make bench` entry: the scalar share (baseline beside adaptive) and, unless ``quick``, the
    serial against 2-rank solver speed."""
    rows = scalar_share()
    if not quick:
        rows += bench_cfd()
    return rows


if __name__ == "__main__":
    from roomflow.core.bench import bench_parser

    parser = bench_parser(__spec__.name, __doc__)
    parser.add_argument("base_cell_m", nargs="?", type=float, default=0.1, help="mesh base cell, m (default 0.1)")
    parser.add_argument("iterations", nargs="?", type=int, default=200, help="SIMPLE iterations (default 200)")
    args = parser.parse_args()
    if not 0.02 <= args.base_cell_m <= 0.5 or args.iterations < 1:
        parser.error("base_cell_m must lie in 0.02-0.5 m and iterations be at least 1")
    logging.basicConfig(level=logging.WARNING)
    main(quick=True) if args.quick else bench_cfd(args.base_cell_m, args.iterations)
