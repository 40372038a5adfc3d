"""Benchmark: the Annex 20 coarse case, solver time per cell and iteration, and our own overhead
(writing the case, parsing the logs, sampling) as a fraction of the solver's time.

Run: .venv/bin/python -m roomflow.solve.bench_annex20 [coarse|medium|fine]
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from roomflow.solve.annex20 import run_annex20


def bench_annex20(mesh: str = "coarse") -> dict:
    with tempfile.TemporaryDirectory() as root:
        run = run_annex20(Path(root) / mesh, mesh, y_plus=False)
    solver = run.wall_seconds["simpleFoam"]
    overhead = run.wall_seconds["write_case"] + run.wall_seconds["log_parsing"]
    row = {"mesh": mesh, "cells": run.cells, "iterations": run.iterations, "simpleFoam_s": solver,
           "us_per_cell_iteration": 1e6 * solver / (run.cells * run.iterations),
           "overhead_fraction": overhead / solver}
    print(f"annex20 {mesh}: {run.cells} cells, {run.iterations} SIMPLE iterations, simpleFoam {solver:.1f} s "
          f"({row['us_per_cell_iteration']:.2f} us/cell/iteration, serial), own overhead "
          f"{100 * row['overhead_fraction']:.2f}% of the solver (case writing {run.wall_seconds['write_case']:.3f} s, "
          f"log parsing {run.wall_seconds['log_parsing']:.3f} s)")
    return row


def main(quick: bool = False) -> dict:
    """`make bench` entry: the coarse Annex 20 case."""
    return bench_annex20("coarse")


if __name__ == "__main__":
    from roomflow.core.bench import bench_parser

    parser = bench_parser(__spec__.name, __doc__)
    parser.add_argument("mesh", nargs="?", default="coarse", choices=("coarse", "medium", "fine"))
    args = parser.parse_args()
    main(quick=True) if args.quick else bench_annex20(args.mesh)
