"""``roomflow demo``: the main job on generated data.

Until the whole capture-to-report pipeline is wired (services/report), this runs a small real
pipeline of what exists: sample a box-room cloud, voxel-downsample it, measure it, twice, to
show that the second run is served from the cache.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path


def register(commands) -> None:
    parser = commands.add_parser("demo", help="run the demo pipeline on generated data")
    parser.add_argument("--out", default="demo-out", help="output folder (store, manifest, results)")
    parser.set_defaults(func=run_demo)


def run_demo(args: argparse.Namespace) -> int:
    from roomflow.runner import PipelineSpec, Step, run_pipeline
    from roomflow.store import open_store

    out = Path(args.out)
    store = open_store(out / "store")
    spec = PipelineSpec(steps=[
        Step(id="samplecloud", stage="samplecloud", params={"points": 300_000}),
        Step(id="voxeldown", stage="voxeldown", inputs={"cloud": "samplecloud.cloud"}, params={"voxel_m": 0.05}),
        Step(id="cloudstats", stage="cloudstats", inputs={"cloud": "voxeldown.cloud"}),
    ])
    for attempt in ("first run", "second run (cache)"):
        started = time.monotonic()
        manifest = run_pipeline(spec, store, manifest_path=out / "manifest.json")
        cached = sum(record.result.cached for record in manifest.steps)
        print(f"{attempt}: {len(manifest.steps)} stages, {cached} from cache, {time.monotonic() - started:.2f} s")
    stats_ref = manifest.output("cloudstats", "stats")
    stats = json.loads(store.get_bytes(stats_ref))
    (out / "stats.json").write_text(json.dumps(stats, indent=1))
    print(f"cloud: {stats['points']} points after 5 cm voxels, bbox {stats['bbox_min']} .. {stats['bbox_max']} m")
    print(f"manifest: {out / 'manifest.json'}; artifacts in {store.url}")
    return 0
