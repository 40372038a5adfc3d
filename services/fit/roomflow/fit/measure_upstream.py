"""Fit on REAL upstream stage outputs of a synth capture, scored by roomflow.evaluate against the truth:
`roomflow run` with services/fit/accuracy_chain.yaml (oracle poses, oracle dense cloud with noise and
floaters, oracle masks with default corruption -> lift -> instance -> fit), `--config demo` (the
demo's CPU chain: COLMAP poses, SGBM stereo cloud, oracle masks) or any other run config file.

    .venv/bin/python -m roomflow.fit.measure_upstream PRESET [--frames N] [--width PX] [--work DIR]
                                                      [--config RUN_CONFIG|demo] [--backend STAGE=NAME]
    .venv/bin/python -m roomflow.fit.measure_upstream --random N [--kind K] [--first-seed S] [...]

``--random N`` runs random rooms S..S+N-1 (roomflow.synth.random_rooms; frames spaced by their walk)
and prints one line of figures per room (a failing room prints its one-line error and the batch goes
on), then the median and the worst of every figure.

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


# NOTE (issue 12): run_random was lost from the working tree in an edit that moved this script onto
# the CLI; this is a reconstruction from the module docstring. Its author: replace it with yours.
def _room_figures(report: dict) -> dict[str, float]:
    """The per-room figures of an EvaluationReport JSON: per category recall and centre median, shell error."""
    figures: dict[str, float] = {}
    for name, score in report["categories"].items():
        figures[f"{name}_recall"] = score.get("recall") if score.get("recall") is not None else float("nan")
        median = (score.get("centre_error_cm") or {}).get("median")
        figures[f"{name}_centre_cm"] = median if median is not None else float("nan")
    figures["shell_max_error_pct"] = report["shell"]["max_abs_error_pct"]
    return figures


def run_random(count: int, kind: str, first_seed: int, width: int, work: Path, config: str,
               backends: list[str] | None = None, metres_per_frame: float | None = None) -> None:
    """Random rooms first_seed..first_seed+count-1: one line of figures per room (a failing room prints
    its one-line error and the batch goes on), then the median and the worst of every figure."""
    import math

    kinds = ["classroom", "chairs", "tiered"] if kind == "mixed" else [kind]
    rows: list[dict[str, float]] = []
    for offset in range(count):
        seed, room_kind = first_seed + offset, kinds[offset % len(kinds)]
        capture = work / f"capture-random-{room_kind}-{seed}-{width}"
        out = work / f"run-random-{room_kind}-{seed}-{width}-{Path(config).stem}"
        try:
            if not (capture / "capture.json").exists():
                spacing = ["--metres-per-frame", str(metres_per_frame)] if metres_per_frame else []
                _roomflow("synth", "--random", str(seed), "--kind", room_kind, "--width", str(width), "--no-video",
                          *spacing, "--out", str(capture))
            _roomflow("run", str(capture), "--out", str(out), "--config", config, "--until", "fit",
                      *[arg for b in backends or [] for arg in ("--backend", b)])
            _roomflow("evaluate", "--truth", str(capture / "truth" / "scene.json"), "--pred", str(out / "scene.json"),
                      "--json", str(out / "evaluation.json"))
        except RoomflowError as error:
            print(f"{room_kind} {seed}: {error.message}", flush=True)
            continue
        figures = _room_figures(json.loads((out / "evaluation.json").read_text()))
        rows.append(figures)
        print(f"{room_kind} {seed}: " + ", ".join(f"{k} {v:.2f}" for k, v in figures.items()), flush=True)
    for name in sorted({k for row in rows for k in row}):
        values = sorted(row[name] for row in rows if name in row and not math.isnan(row[name]))
        if values:
            worst = values[0] if name.endswith("recall") else values[-1]
            print(f"{name}: median {values[len(values) // 2]:.2f}, worst {worst:.2f} ({len(values)} rooms)")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m roomflow.fit.measure_upstream", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("preset", nargs="*")
    parser.add_argument("--random", type=int, default=None, metavar="N", help="measure N random rooms instead")
    parser.add_argument("--kind", default="mixed", choices=["classroom", "chairs", "tiered", "mixed"],
                        help="kind of random room (mixed: the three in turn)")
    parser.add_argument("--first-seed", type=int, default=0, help="seed of the first random room")
    parser.add_argument("--metres-per-frame", type=float, default=None,
                        help="random rooms: frame spacing along the walk, m (default the generator's 0.8)")
    parser.add_argument("--frames", type=int, default=24)
    parser.add_argument("--width", type=int, default=1536)
    parser.add_argument("--work", type=Path, default=Path("/tmp/roomflow-fit-upstream"))
    parser.add_argument("--config", default=str(ACCURACY_CHAIN), help="run config file, or demo")
    parser.add_argument("--backend", action="append", default=[], metavar="STAGE=NAME",
                        help="override a backend, e.g. sfm=oracle (poses from truth)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    if args.random is not None:
        run_random(args.random, args.kind, args.first_seed, args.width, args.work, args.config, args.backend,
                   args.metres_per_frame)
        return
    if not args.preset:
        parser.error("name a preset or pass --random N")
    for preset in args.preset:
        print(measure(preset, args.frames, args.width, args.work, args.config, args.backend), flush=True)


if __name__ == "__main__":
    main()
