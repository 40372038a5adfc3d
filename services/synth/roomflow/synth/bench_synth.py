"""Benchmark of the synth renderer: seconds per equirect frame per preset, and a full capture.

    .venv/bin/python -m roomflow.synth.bench_synth [--width 2048] [--frames 3] [--full-frames 40] [preset ...]

Per preset: scene generation time, renderer set-up time (meshes -> Open3D RaycastingScene,
texture synthesis), and the mean render time of ``--frames`` frames along the walk (ray casting +
shading, no file writing), as wall-clock seconds and as CPU seconds of this process (all
threads; less sensitive to other people's jobs on a shared machine). Then, unless ``--full-frames 0``, a whole ``classroom-mixed`` capture
(frames, depth, labels, video) is written to a temporary folder and timed end to end. Prints the
machine's load average too: on a shared machine the timings scale with it.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np

from roomflow.synth.capture import render_capture
from roomflow.synth.layout import build_room
from roomflow.synth.path import camera_path
from roomflow.synth.render import RoomRenderer
from roomflow.synth.spec import PRESET_NAMES, preset_spec


def bench_preset(name: str, width: int, frames: int, seed: int = 0) -> dict[str, float]:
    """Timings (s) of one preset: generate, set up, and mean seconds per rendered frame."""
    tick = time.perf_counter()
    spec = preset_spec(name)
    room = build_room(spec, seed=seed)
    generate_s = time.perf_counter() - tick
    tick = time.perf_counter()
    renderer = RoomRenderer(room, seed=seed)
    setup_s = time.perf_counter() - tick
    poses = camera_path(room.scene.shell, spec.path, max(frames, 1), np.random.default_rng(seed), renderer.distance)
    renderer.render(*poses[0], width)  # warm-up: ray table for this width
    tick, cpu = time.perf_counter(), time.process_time()
    for centre, rotation in poses[:frames]:
        renderer.render(centre, rotation, width)
    per_frame_s = (time.perf_counter() - tick) / frames
    cpu_per_frame_s = (time.process_time() - cpu) / frames
    counts = Counter(o.category for o in room.scene.objects)
    return {"generate_s": generate_s, "setup_s": setup_s, "per_frame_s": per_frame_s, "cpu_per_frame_s": cpu_per_frame_s,
            "chairs": counts.get("chair", 0), "tables": counts.get("table", 0),
            "occupants": len(room.scene.occupants), "supply": len(room.scene.supply_patches),
            "exhaust": len(room.scene.exhaust_patches), "markers": len(room.markers), "tiers": len(room.scene.shell.tiers),
            "triangles": renderer.triangle_count}


def bench_full_capture(preset: str, width: int, frames: int) -> dict[str, float]:
    """End-to-end capture (render + JPEG + depth + labels + video) into a temporary folder."""
    spec = preset_spec(preset)
    room = build_room(spec, seed=0)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "capture"
        _, timings = render_capture(room, spec, out, frames=frames, width=width, seed=0, preset=preset)
        size_mb = sum(f.stat().st_size for f in out.rglob("*") if f.is_file()) / 1e6
    return {**timings, "size_mb": size_mb}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("presets", nargs="*", default=list(PRESET_NAMES))
    parser.add_argument("--width", type=int, default=2048)
    parser.add_argument("--frames", type=int, default=3, help="frames timed per preset")
    parser.add_argument("--full-frames", type=int, default=40, help="classroom-mixed capture length (0 = skip)")
    args = parser.parse_args(argv)
    print(f"synth bench: equirect {args.width}x{args.width // 2}, {os.cpu_count()} CPUs, "
          f"load average {os.getloadavg()[0]:.1f} at start")
    for name in args.presets:
        result = bench_preset(name, args.width, args.frames)
        print(f"{name:<18} {result['per_frame_s']:6.2f} s/frame wall, {result['cpu_per_frame_s']:5.2f} CPU-s/frame  (generate {result['generate_s']:.2f} s, set-up "
              f"{result['setup_s']:.2f} s, {result['triangles']} triangles)  chairs {result['chairs']} tables "
              f"{result['tables']} occupants {result['occupants']} supply {result['supply']} exhaust {result['exhaust']} "
              f"markers {result['markers']} tiers {result['tiers']}")
    if args.full_frames:
        result = bench_full_capture("classroom-mixed", args.width, args.full_frames)
        print(f"classroom-mixed full capture: {args.full_frames} frames in {result['total_s']:.1f} s "
              f"({result['per_frame_s']:.2f} s/frame rendering, video {result.get('video_s', 0):.1f} s, "
              f"{result['size_mb']:.0f} MB on disk)")
    print(f"load average at end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
