"""Benchmark of the demo pipeline: per-stage wall times and capture-to-STL time against the paper.

The paper reports 2-5 hours per room from capture to STL on a consumer workstation with a GPU
(SfM 1.5 h, NeRF 11-31 min, SAM 3 5-20 min, lifting 5-20 min, healing < 10 min, placement
2-30 min). Here: 2 CPU cores, a synthetic capture (fewer, smaller frames), CPU stereo instead of
NeRF and the oracle segmenter instead of SAM 3, so the ratio compares different hardware and
inputs; it says how long a user waits, not which method is faster.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

CAPTURE_TO_STL = ["ingest", "sfm", "nerf", "segment", "lift", "instance", "fit"]
PAPER_SECONDS = (2 * 3600.0, 5 * 3600.0)


def main(quick: bool = False) -> None:
    from roomflow.workflow.demo import DEMO_CAPTURE, demo_config, render_capture
    from roomflow.workflow.run import run_capture

    preset, frames, width = ("tiny", 10, 1024) if quick else (DEMO_CAPTURE["preset"], DEMO_CAPTURE["frames"],
                                                             DEMO_CAPTURE["width"])
    with tempfile.TemporaryDirectory(prefix="roomflow-bench-") as folder:
        out = Path(folder)
        started = time.monotonic()
        capture = render_capture(out, preset, frames, width, DEMO_CAPTURE["seed"])
        render_s = time.monotonic() - started
        _, summary = run_capture(capture, out, demo_config())
    print(f"\ndemo pipeline on {preset} ({frames} frames, {width} px equirect), this machine:")
    print(f"  {'render (synth)':<24}{render_s:8.1f} s")
    for stage in summary.stages:
        print(f"  {stage.step:<24}{stage.wall_seconds:8.1f} s  {stage.backend or ''}")
    to_stl = sum(s.wall_seconds for s in summary.stages if s.stage in CAPTURE_TO_STL)
    print(f"capture to STL (ingest..fit): {to_stl:.0f} s = {PAPER_SECONDS[0] / to_stl:.0f}x to "
          f"{PAPER_SECONDS[1] / to_stl:.0f}x less than the paper's 2-5 h per room "
          "(different hardware and inputs: 2 CPU cores, synthetic capture, stereo + oracle segmenter)")
    print(f"whole run incl. CFD: {summary.total_seconds:.0f} s")


if __name__ == "__main__":
    from roomflow.core.bench import bench_parser

    main(quick=bench_parser(__spec__.name, __doc__).parse_args().quick)
