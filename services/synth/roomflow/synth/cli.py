"""``roomflow synth``: render a synthetic 360 capture with ground truth."""

from __future__ import annotations

import argparse


def register(commands) -> None:
    parser = commands.add_parser("synth", help="render a synthetic 360 capture with ground truth")
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--preset", default=None,
                        help="tiny | classroom-mixed | classroom-chairs | auditorium-tiered (default tiny)")
    source.add_argument("--spec", default=None, help="a room spec file (.json / .yaml)")
    source.add_argument("--random", type=int, default=None, metavar="SEED",
                        help="a random room (roomflow.synth.random_rooms), drawn from SEED")
    parser.add_argument("--kind", default="classroom", choices=["classroom", "chairs", "tiered"],
                        help="kind of --random room (default classroom)")
    parser.add_argument("--metres-per-frame", type=float, default=None,
                        help="space the frames this far apart along the walk, m (instead of --frames)")
    parser.add_argument("--out", required=True, help="output capture folder (must not exist or be empty)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--frames", type=int, default=None, help="number of 360 frames (default: the preset's)")
    parser.add_argument("--width", type=int, default=2048, help="equirect width in pixels (height = width/2)")
    parser.add_argument("--no-video", action="store_true", help="skip video.mp4")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from collections import Counter
    from pathlib import Path

    from roomflow.core.progress import Progress
    from roomflow.synth.generate import SynthParams, synthesize

    params = SynthParams(preset=None if args.spec else (args.preset or "tiny"), seed=args.seed, frames=args.frames,
                         width=args.width, video=not args.no_video, random=args.random, kind=args.kind,
                         metres_per_frame=args.metres_per_frame)
    out = Path(args.out)
    manifest, timings = synthesize(params, out, progress=Progress("synth"), spec_file=args.spec)
    from roomflow.core.contracts.scene import Scene

    scene = Scene.model_validate_json((out / "truth" / "scene.json").read_text())
    counts = Counter(o.category for o in scene.objects)
    print(f"capture: {out} ({len(manifest.frames)} frames {manifest.width}x{manifest.height}, "
          f"{timings['per_frame_s']:.2f} s/frame, {timings['total_s']:.1f} s total)")
    print(f"objects: {dict(counts)}, occupants {len(scene.occupants)}, patches {len(scene.patches)}, "
          f"markers {len(manifest.markers)}, tiers {len(scene.shell.tiers)}")
    return 0
