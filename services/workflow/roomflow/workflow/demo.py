"""`roomflow demo` (what `make demo` runs): a synthetic classroom 360 video -> ventilation report.

Renders the `classroom-mixed` preset (fewer frames and a smaller equirect than the benchmark
preset, see DEMO_CAPTURE) with ground truth, then runs the whole pipeline on it with the CPU
backends (sfm colmap, nerf stereo) and the oracle segmenter (no segmentation weights can be
downloaded here), meshes the empty shell and the furnished room at the coarse preset, solves
both, and writes OUT/report.html. A second `make demo` is served from the stage cache.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from roomflow.core.runs.config import NAMED_CONFIGS, RunConfig, load_run_config

#: the synthetic capture of the demo: preset, 360 frames, equirect width (px). 3072 px (a 360 camera
#: records 5760): SfM still cuts 480 px views from it, the dense step 720 px ones (demo.yaml); at
#: 1536 px a 480 px view is already at the frame's own resolution and larger ones add nothing
DEMO_CAPTURE = {"preset": "classroom-mixed", "frames": 24, "width": 3072, "seed": 0}


def demo_config() -> RunConfig:
    """Backends and sizes that keep the demo within minutes on 2 cores (demo.yaml, `--config demo`)."""
    return load_run_config(NAMED_CONFIGS["demo"])


def register(commands) -> None:
    parser = commands.add_parser("demo", help="synthetic classroom 360 video -> the whole pipeline -> report.html")
    parser.add_argument("--out", default="demo-out", help="output folder (default demo-out)")
    parser.add_argument("--frames", type=int, default=DEMO_CAPTURE["frames"], help="360 frames to render")
    parser.add_argument("--width", type=int, default=DEMO_CAPTURE["width"], help="equirect width, px")
    parser.add_argument("--preset", default=DEMO_CAPTURE["preset"], help="synth preset")
    parser.set_defaults(func=run_demo)


def render_capture(out: Path, preset: str, frames: int, width: int, seed: int) -> Path:
    """Render (or reuse, via the stage cache) the synthetic capture; returns its folder."""
    from roomflow.core.contracts.job import StageJob
    from roomflow.core.errors import RoomflowError
    from roomflow.core.execute import execute_job
    from roomflow.core.store.folder import FolderStore

    store = FolderStore(out / "store")
    job = StageJob(job_id="demo-synth", run_id="demo", stage="synth",
                   params={"preset": preset, "frames": frames, "width": width, "seed": seed, "video": True})
    result = execute_job(job, store, work_root=out / ".work")
    if not result.ok:
        raise RoomflowError(f"rendering the demo capture failed: {result.error}")
    folder, marker = out / "capture", out / "capture.sha256"
    sha256 = result.outputs["capture"].sha256
    if not (folder / "capture.json").exists() or not marker.exists() or marker.read_text() != sha256:
        import shutil

        shutil.rmtree(folder, ignore_errors=True)
        store.materialize(result.outputs["capture"], folder)
        marker.write_text(sha256)
    return folder


def run_demo(args: argparse.Namespace) -> int:
    from roomflow.workflow.run import print_summary, run_capture

    out = Path(args.out)
    started = time.monotonic()
    print(f"roomflow demo: rendering the synthetic '{args.preset}' capture ({args.frames} frames, "
          f"{args.width}x{args.width // 2} equirect + MP4) ...", flush=True)
    capture = render_capture(out, args.preset, args.frames, args.width, DEMO_CAPTURE["seed"])
    print(f"  capture ready in {time.monotonic() - started:.0f} s: {capture}", flush=True)
    _, summary = run_capture(capture, out, demo_config())
    print_summary(summary)
    print(f"demo finished in {time.monotonic() - started:.0f} s")
    print(f"check and edit the scene in the browser: roomflow edit {out}")
    return 0
