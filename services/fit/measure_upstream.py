"""Fit on REAL upstream stage outputs of a synth capture: oracle dense cloud (truth depth + floaters +
noise) -> oracle segment -> lift -> instance -> fit, scored by roomflow.evaluate against the truth.

    .venv/bin/python -m roomflow.fit.measure_upstream [preset] [frames] [workdir]

Uses roomflow.lift.evaluate_capture for the segment/lift/instance chain (its default corruption:
5% floaters, 3 mm noise). Slow (renders the capture): a measurement, not a test.
"""

from __future__ import annotations

import logging
import sys
import time
from pathlib import Path

from roomflow.contracts.scene import Scene


def measure(preset: str = "tiny", frames: int = 12, work: Path = Path("/tmp/fit-upstream")) -> str:
    from roomflow.evaluate.scoring import evaluate_scenes
    from roomflow.lift.boxscene import stage_context
    from roomflow.lift.evaluate_capture import evaluate
    from roomflow.synth.generate import SynthParams, synthesize

    from roomflow.fit.pipeline import FitParams
    from roomflow.fit.stage import fit

    capture = work / "capture"
    if not (capture / "capture.json").exists():
        synthesize(SynthParams(preset=preset, frames=frames, width=512, video=False), capture)
    lift_report = evaluate(capture, work / "chain", size_px=160, stride=2, categories=("chair", "table", "vent"))
    instances = work / "chain" / "instance" / "outputs" / "instances"
    cloud = work / "chain" / "cloud.npy"  # the oracle dense cloud the chain lifted from (whole room)
    started = time.perf_counter()
    outputs = fit(stage_context("fit", {"instances": instances, "cloud": cloud}, work / "fit"), FitParams())
    elapsed = time.perf_counter() - started
    truth = Scene.model_validate_json((capture / "truth" / "scene.json").read_text())
    pred = Scene.model_validate_json(outputs["scene"].read_text())
    report = evaluate_scenes(truth, pred)
    return (f"upstream {preset} ({frames} frames): lift/instance {lift_report['categories']}\n"
            f"fit {elapsed:.1f} s\n{report.table()}")


if __name__ == "__main__":
    logging.basicConfig(level=logging.WARNING)
    args = sys.argv[1:]
    print(measure(args[0] if args else "tiny", int(args[1]) if len(args) > 1 else 12,
                  Path(args[2]) if len(args) > 2 else Path("/tmp/fit-upstream")))
