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
            f"missed {chair['missed'] if chair else []}, spurious {chair['spurious'] if chair else []}\n"
            f"{split_line(out / 'scene.json')}")


def split_line(scene_path: Path) -> str:
    """How the scene's objects from split fragments were cut: at gaps the points show, or by the pitch."""
    objects = json.loads(scene_path.read_text())["objects"]
    gaps = sum("split_gaps" in o["flags"] for o in objects)
    pitch = sum("split_pitch" in o["flags"] for o in objects)
    return f"objects from split fragments: {gaps} cut at gaps in the points, {pitch} by the nominal pitch"


#: figure -> (label, which end is the worst); counts are absolute errors, nan where nothing matched
FIGURES = {"chair_count_error": ("chair count error", "max"), "table_count_error": ("table count error", "max"),
           "chair_centre_median_cm": ("chair centre median cm", "max"),
           "chair_centre_p95_cm": ("chair centre p95 cm", "max"),
           "chair_yaw_within_10_pct": ("chairs within 10 deg %", "min"),
           "table_centre_median_cm": ("table centre median cm", "max"),
           "table_size_median_cm": ("table size median cm", "max"),
           "shell_error_pct": ("shell max error %", "max"), "warnings": ("scene warnings", "max")}
SHORT = {"chair_count_error": "dC", "table_count_error": "dT", "chair_centre_median_cm": "cmed",
         "chair_centre_p95_cm": "cp95", "chair_yaw_within_10_pct": "yaw10%", "table_centre_median_cm": "tmed",
         "table_size_median_cm": "tsize", "shell_error_pct": "shell%", "warnings": "warn"}


def room_figures(report: dict, warnings: int = 0) -> dict:
    """FIGURES of one room from its EvaluationReport JSON (roomflow evaluate --json), plus 'chairs' and
    'tables' as found/true."""
    nan = float("nan")
    chair, table = report["categories"].get("chair"), report["categories"].get("table")

    def stat(score, name, key):
        value = ((score or {}).get(name) or {}).get(key)
        return nan if value is None else float(value)

    matches = chair["matches"] if chair else []
    within = sum(m["yaw_error_deg"] <= 10 for m in matches) / len(matches) * 100 if matches else nan
    return {"chair_count_error": abs(chair["count_error"]) if chair else nan,
            "table_count_error": abs(table["count_error"]) if table else nan,
            "chair_centre_median_cm": stat(chair, "centre_error_cm", "median"),
            "chair_centre_p95_cm": stat(chair, "centre_error_cm", "p95"), "chair_yaw_within_10_pct": within,
            "table_centre_median_cm": stat(table, "centre_error_cm", "median"),
            "table_size_median_cm": stat(table, "size_error_cm", "median"),
            "shell_error_pct": float(report["shell"]["max_abs_error_pct"]), "warnings": float(warnings),
            "chairs": f"{chair['pred_count'] if chair else 0}/{chair['true_count'] if chair else 0}",
            "tables": f"{table['pred_count'] if table else 0}/{table['true_count'] if table else 0}"}


def room_line(name: str, figures: dict) -> str:
    numbers = "  ".join(f"{SHORT[key]}={figures[key]:.1f}" for key in FIGURES)
    return f"{name:<24} chairs {figures['chairs']:>7}  tables {figures['tables']:>6}  {numbers}"


def distribution(rows: list[dict]) -> str:
    """Median and worst of every figure over the rooms that ran (nan figures left out)."""
    import math
    import statistics

    lines = [f"{'figure':<26} {'median':>8} {'worst':>8}"]
    for key, (label, worst) in FIGURES.items():
        values = [r[key] for r in rows if not math.isnan(r[key])]
        if not values:
            lines.append(f"{label:<26} {'-':>8} {'-':>8}")
            continue
        lines.append(f"{label:<26} {statistics.median(values):>8.2f} {(max(values) if worst == 'max' else min(values)):>8.2f}")
    return "\n".join(lines)


def run_random(count: int, kind: str, first_seed: int, width: int, work: Path, config: str,
               backends: list[str] | None = None, metres_per_frame: float | None = None) -> list[dict]:
    """Random rooms first_seed..first_seed+count-1 (``kind``, or ``mixed``: the three kinds in turn) through
    the chain of ``config``: one line of figures per room (a failing room prints its one-line error and
    the batch goes on), then the median and the worst of every figure. Returns the rows."""
    kinds = ["classroom", "chairs", "tiered"] if kind == "mixed" else [kind]
    rows: list[dict] = []
    suffix = "".join(f"-{b.replace('=', '_')}" for b in backends or [])
    for offset in range(count):
        seed, room_kind = first_seed + offset, kinds[offset % len(kinds)]
        name = f"random-{room_kind}-{seed}"
        spacing = f"-{metres_per_frame}m" if metres_per_frame else ""
        capture = work / f"capture-{name}-{width}{spacing}"
        out = work / f"run-{name}-{width}{spacing}-{Path(config).stem}{suffix}"
        try:
            if not (capture / "capture.json").exists():
                extra = ["--metres-per-frame", str(metres_per_frame)] if metres_per_frame else []
                _roomflow("synth", "--random", str(seed), "--kind", room_kind, "--width", str(width), "--no-video",
                          *extra, "--out", str(capture))
            _roomflow("run", str(capture), "--out", str(out), "--config", config, "--until", "fit",
                      *[arg for b in backends or [] for arg in ("--backend", b)])
            _roomflow("evaluate", "--truth", str(capture / "truth" / "scene.json"), "--pred", str(out / "scene.json"),
                      "--json", str(out / "evaluation.json"))
            warnings = len(json.loads((out / "scene.json").read_text()).get("warnings", []))
            figures = room_figures(json.loads((out / "evaluation.json").read_text()), warnings)
        except (RoomflowError, OSError, ValueError, KeyError) as error:
            print(f"{name:<24} FAILED: {str(error).splitlines()[0] if str(error) else type(error).__name__}", flush=True)
            continue
        rows.append(figures)
        print(room_line(name, figures), flush=True)
    print(f"{len(rows)} of {count} rooms ran", flush=True)
    if rows:
        print(distribution(rows), flush=True)
    return rows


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
    parser.add_argument("--width", type=int, default=3072, help="equirect width, px (the demo capture's)")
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
