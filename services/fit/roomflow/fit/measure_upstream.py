"""Fit on REAL upstream stage outputs of a synth capture, scored by roomflow.evaluate against the truth:
`roomflow run` with services/fit/accuracy_chain.yaml (oracle poses, oracle dense cloud with noise and
floaters, oracle masks with default corruption -> lift -> instance -> fit), `--config demo` (the
demo's CPU chain: COLMAP poses, SGBM stereo cloud, oracle masks) or any other run config file.

    .venv/bin/python -m roomflow.fit.measure_upstream PRESET [--frames N] [--width PX] [--work DIR]
                                                      [--config RUN_CONFIG|demo] [--backend STAGE=NAME]

Renders the capture once (kept in WORK/capture-PRESET-N-PX) and re-runs only stages whose code or
inputs changed (the stage cache). A measurement, not a test: minutes per preset on 2 cores.
"""

from __future__ import annotations

import argparse
import json
import logging
import subprocess
import sys
from pathlib import Path

from roomflow.core.errors import RoomflowError

ACCURACY_CHAIN = Path(__file__).with_name("accuracy_chain.yaml")
ROOMFLOW = [sys.executable, "-m", "roomflow.core.cli"]


def _roomflow(*args: str) -> str:
    """Run a roomflow command (the stages' public entry points); its stdout, or RoomflowError."""
    done = subprocess.run([*ROOMFLOW, *args], capture_output=True, text=True)
    if done.returncode != 0:
        raise RoomflowError(f"roomflow {args[0]} failed: {(done.stderr or done.stdout).strip().splitlines()[-1:]}")
    return done.stdout


def measure(preset: str, frames: int, width: int, work: Path, config: str = str(ACCURACY_CHAIN),
            backends: list[str] | None = None) -> str:
    """Render (once), run the chain up to fit, and return the evaluation table with fit's timings.

    ``config`` is a run config file or a named one (``demo``); composed through the CLI: ``roomflow
    synth``, ``roomflow run --until fit``, ``roomflow evaluate``.
    """
    capture = work / f"capture-{preset}-{frames}-{width}"
    if not (capture / "capture.json").exists():
        _roomflow("synth", "--preset", preset, "--frames", str(frames), "--width", str(width), "--no-video",
                  "--out", str(capture))
    suffix = "".join(f"-{b.replace('=', '_')}" for b in backends or [])
    out = work / f"run-{preset}-{frames}-{width}-{Path(config).stem}{suffix}"
    _roomflow("run", str(capture), "--out", str(out), "--config", config, "--until", "fit",
              *[arg for b in backends or [] for arg in ("--backend", b)])
    table = _roomflow("evaluate", "--truth", str(capture / "truth" / "scene.json"), "--pred", str(out / "scene.json"),
                      "--json", str(out / "evaluation.json"))
    report = json.loads((out / "evaluation.json").read_text())
    chair = report["categories"].get("chair")
    within = (sum(m["yaw_error_deg"] <= 10 for m in chair["matches"]) / len(chair["matches"]) * 100
              if chair and chair["matches"] else float("nan"))
    stages = json.loads((out / "report.json").read_text())["summary"]["stages"]
    fit = next((s for s in stages if s["stage"] == "fit"), None)
    fit_time = "cached" if fit is None or fit["cached"] else f"{fit['wall_seconds']:.1f} s"
    table = "\n".join(line for line in table.splitlines() if not line.startswith("report: "))
    return (f"{preset} ({frames} frames, {width} px, {Path(config).name}{' ' + ' '.join(backends) if backends else ''}): fit stage {fit_time}\n"
            f"{table}\nchairs within 10 deg of true yaw: {within:.1f} %; "
            f"missed {chair['missed'] if chair else []}, spurious {chair['spurious'] if chair else []}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m roomflow.fit.measure_upstream", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("preset", nargs="+")
    parser.add_argument("--frames", type=int, default=24)
    parser.add_argument("--width", type=int, default=1536)
    parser.add_argument("--work", type=Path, default=Path("/tmp/roomflow-fit-upstream"))
    parser.add_argument("--config", default=str(ACCURACY_CHAIN), help="run config file, or demo")
    parser.add_argument("--backend", action="append", default=[], metavar="STAGE=NAME",
                        help="override a backend, e.g. sfm=oracle (poses from truth)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    for preset in args.preset:
        print(measure(preset, args.frames, args.width, args.work, args.config, args.backend), flush=True)


if __name__ == "__main__":
    main()
