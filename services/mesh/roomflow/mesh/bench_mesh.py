"""Meshing benchmark: cells, checkMesh figures and seconds per step for the classroom-like scene.

Run: ``.venv/bin/python -m roomflow.mesh.bench_mesh [--quick] [coarse|default] [configuration ...]``
(default: coarse, all four configurations); prints one JSON line per configuration.
"""

from __future__ import annotations

import json
import logging
import shutil
import tempfile
import time
from pathlib import Path

from roomflow.mesh.build import PRESETS, build_case
from roomflow.testing.scenes import classroom_scene

CONFIGURATIONS = ("empty", "chairs", "chairs+tables", "occupants")


def bench_mesh(preset: str = "coarse", configurations: tuple[str, ...] = CONFIGURATIONS) -> list[dict]:
    """Mesh each configuration of :func:`classroom_scene` with ``preset``; one dict per configuration."""
    scene = classroom_scene()
    rows = []
    for configuration in configurations:
        root = Path(tempfile.mkdtemp(prefix="bench_mesh_"))
        try:
            started = time.perf_counter()
            _, report = build_case(scene, configuration, PRESETS[preset], root / "case")
            rows.append({"configuration": configuration, "preset": preset, "wall_s": round(time.perf_counter() - started, 1),
                         "cells": report.cells, "check_mesh_ok": report.ok,
                         "max_non_orthogonality_deg": report.max_non_orthogonality_deg,
                         "max_skewness": report.max_skewness, "volume_m3": report.total_volume_m3,
                         "step_seconds": report.seconds})
            print(json.dumps(rows[-1]), flush=True)
        finally:
            shutil.rmtree(root, ignore_errors=True)
    return rows


def main(quick: bool = False) -> list[dict]:
    """`make bench` entry: the coarse preset, every configuration (``quick``: empty and occupants);
    prints cells per second of meshing beside the empty room's, measured in the same run."""
    rows = bench_mesh("coarse", ("empty", "occupants") if quick else CONFIGURATIONS)
    base = rows[0]["cells"] / rows[0]["wall_s"]
    for row in rows:
        rate = row["cells"] / row["wall_s"]
        print(f"mesh {row['configuration']}: {row['cells']} cells in {row['wall_s']} s = {rate:.0f} cells/s "
              f"({rate / base:.2f}x the {rows[0]['configuration']} room's {base:.0f} cells/s)")
    return rows


if __name__ == "__main__":
    from roomflow.core.bench import bench_parser

    parser = bench_parser(__spec__.name, __doc__)
    parser.add_argument("preset", nargs="?", default="coarse", choices=sorted(PRESETS))
    parser.add_argument("configurations", nargs="*", default=list(CONFIGURATIONS), metavar="configuration",
                        help=f"of {', '.join(CONFIGURATIONS)} (default: all)")
    args = parser.parse_args()
    unknown = sorted(set(args.configurations) - set(CONFIGURATIONS))
    if unknown:
        parser.error(f"unknown configuration {unknown[0]!r}: use {', '.join(CONFIGURATIONS)}")
    logging.basicConfig(level=logging.WARNING)
    main(quick=True) if args.quick else bench_mesh(args.preset, tuple(args.configurations))
