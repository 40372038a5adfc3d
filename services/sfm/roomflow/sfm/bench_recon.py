"""Benchmark: wall time of ingest, sfm and nerf (stereo) on a synthetic capture, with the accuracy figures.

    .venv/bin/python -m roomflow.sfm.bench_recon [--capture DIR] [--preset classroom-mixed] [--view-px 800]
    .venv/bin/python -m roomflow.sfm.bench_recon --quick      # tiny, 8 frames, 400 px views (a smoke run)

Without --capture it renders the preset first (roomflow synth; classroom-mixed takes ~30 min on 2 busy cores). Prints one line per stage (seconds)
and the quality figures the issue's targets refer to; --json writes them all to a file.
"""

from __future__ import annotations

import argparse
import json
import logging
import tempfile
import time
from pathlib import Path

from roomflow.core.progress import Progress
from roomflow.core.stages import StageContext, get_stage


def _run(name: str, inputs: dict, work: Path, **params) -> tuple[dict, float]:
    spec = get_stage(name)
    ctx = StageContext(stage=name, inputs=inputs, work_dir=work, progress=Progress(name, show_bar=False),
                       log=logging.getLogger(f"bench.{name}"))
    start = time.perf_counter()
    outputs = spec.func(ctx, spec.params_model(**params))
    return outputs, time.perf_counter() - start


def bench_recon(capture: Path | None = None, preset: str = "classroom-mixed", view_px: int = 800,
                max_features: int = 4096, overlap: int = 3, work: Path | None = None,
                synth_frames: int | None = None, synth_width: int = 2048, pairing: str = "auto") -> dict:
    """Run ingest -> sfm (colmap) -> nerf (stereo) and return timings (s) and figures."""
    work = Path(work or tempfile.mkdtemp(prefix="bench_recon_"))
    timings: dict[str, float] = {}
    if capture is None:
        from roomflow.core.local_run import run_stage_locally

        start = time.perf_counter()
        capture = run_stage_locally("synth", {}, {"preset": preset, "video": False, "frames": synth_frames,
                                                  "width": synth_width}, work / "synth").outputs["capture"]
        timings["synth"] = time.perf_counter() - start
    frames, timings["ingest"] = _run("ingest", {"capture": capture}, work / "ingest")
    sfm, timings["sfm"] = _run("sfm", {"frames": frames["frames"], "capture": capture}, work / "sfm",
                               rig={"size_px": view_px},
                               colmap={"max_features": max_features, "pairing": pairing,
                                       **({} if pairing == "prematch" else
                                          {"sequential_overlap": overlap, "quadratic_overlap": False})})
    nerf, timings["nerf"] = _run("nerf", {"cameras": sfm["cameras"], "views": sfm["views"], "sparse": sfm["sparse"],
                                          "capture": capture}, work / "nerf", stereo={"neighbours": 2})
    sfm_report = json.loads(Path(sfm["report"]).read_text())
    nerf_report = json.loads(Path(nerf["report"]).read_text())
    truth = sfm_report.get("truth", {})
    figures = {
        "registered": f"{sfm_report['registered_views']}/{sfm_report['total_views']}",
        "registered_share": sfm_report["registered_share"],
        "sfm_views_per_minute": sfm_report["registered_views"] / timings["sfm"] * 60,
        "mean_reprojection_px": sfm_report["mean_reprojection_px"],
        "centre_error_median_m": truth.get("centre_error_median_m"),
        "centre_error_max_m": truth.get("centre_error_max_m"),
        "scale_error_applied": truth.get("scale_error"),
        "markers_scale_error": sfm_report["scale"].get("markers_scale_error"),
        "height_scale_error": sfm_report["scale"].get("height_scale_error"),
        "scale_disagreement": sfm_report["scale"].get("scale_disagreement"),
        "markers_used": len(sfm_report["scale"].get("markers", [])),
        "stereo_pairs": nerf_report["stereo"],
        "cloud_points": nerf_report["points"],
        "cloud_truth_raw": nerf_report.get("truth", {}).get("raw"),
        "cloud_truth_fitted": nerf_report.get("truth", {}).get("fitted"),
    }
    return {"capture": str(capture), "view_px": view_px, "timings_s": timings, "figures": figures}


def main(quick: bool = False, argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--capture", type=Path, default=None)
    parser.add_argument("--preset", default="classroom-mixed")
    parser.add_argument("--view-px", type=int, default=800)
    parser.add_argument("--max-features", type=int, default=4096)
    parser.add_argument("--overlap", type=int, default=3, help="frames matched with each (--pairing same_view|sequential)")
    parser.add_argument("--pairing", default="auto", choices=("auto", "prematch", "same_view", "sequential"))
    parser.add_argument("--work", type=Path, default=None)
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--quick", action="store_true", help="tiny preset, 8 frames, 400 px views")
    args = parser.parse_args(argv or [])
    logging.basicConfig(level=logging.WARNING)
    if quick or args.quick:
        result = bench_recon(args.capture, "tiny", 400, args.max_features, args.overlap, args.work,
                             synth_frames=8, synth_width=1024, pairing=args.pairing)
    else:
        result = bench_recon(args.capture, args.preset, args.view_px, args.max_features, args.overlap, args.work,
                             pairing=args.pairing)
    for stage_name, seconds in result["timings_s"].items():
        print(f"{stage_name:8s} {seconds:8.1f} s")
    print(json.dumps(result["figures"], indent=1))
    if args.json:
        args.json.write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    import sys

    raise SystemExit(main(argv=sys.argv[1:]))
