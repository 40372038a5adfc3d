"""Benchmark: metrics stage cost per configuration against the size of the results (prints timings).

Run: .venv/bin/python -m roomflow.metrics.bench_metrics
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from roomflow.metrics.compute import configuration_metrics
from roomflow.metrics.plots import plot_run
from roomflow.metrics.results_folder import load_results
from roomflow.metrics.synthetic_results import write_results_folder


def bench_metrics(steps: tuple[int, ...] = (1_000, 10_000, 50_000), monitors: int = 10) -> list[dict]:
    """Read + compute + plot seconds for results of ``steps`` scalar steps and ``monitors`` probes."""
    rows = []
    with tempfile.TemporaryDirectory() as root:
        for count in steps:
            folder = write_results_folder(Path(root) / f"r{count}", dt_s=1.0, end_time_s=float(count),
                                          monitor_time_constants_s={f"m{i}": 200.0 + 20 * i for i in range(monitors)})
            started = time.perf_counter()
            results = load_results(folder, "results:empty")
            loaded = time.perf_counter()
            figures = configuration_metrics(results)
            computed = time.perf_counter()
            plot_run(results, figures, Path(root) / f"plots{count}")
            plotted = time.perf_counter()
            rows.append({"steps": count, "monitors": monitors, "read_s": loaded - started,
                         "compute_s": computed - loaded, "plot_s": plotted - computed})
    base = rows[0]["compute_s"]
    for row in rows:
        print(f"metrics: {row['steps']:6d} steps x {row['monitors']} monitors: read {row['read_s']:.3f} s, "
              f"compute {row['compute_s']:.4f} s ({row['compute_s'] / base:.1f}x the {rows[0]['steps']}-step run), "
              f"plots {row['plot_s']:.2f} s")
    return rows


def main(quick: bool = False) -> list[dict]:
    """`make bench` entry: the metrics cost at growing result sizes (``quick``: the two smallest)."""
    return bench_metrics((1_000, 10_000) if quick else (1_000, 10_000, 50_000))


if __name__ == "__main__":
    from roomflow.core.bench import bench_parser

    main(quick=bench_parser(__spec__.name, __doc__).parse_args().quick)
