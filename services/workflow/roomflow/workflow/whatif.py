"""`roomflow whatif --scene SCENE --out DIR`: mesh, solve and compare configurations of one scene.

For a scene you already have (fitted, edited, or a synth truth scene): every named configuration
(or those given) is meshed and solved, then the metrics stage writes the what-if table, plots and
an HTML report. Cached like every run: editing one configuration re-runs only its mesh and solve.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def register_whatif(commands) -> None:
    parser = commands.add_parser("whatif", help="mesh + solve + compare the configurations of a scene.json")
    parser.add_argument("--scene", required=True, help="scene.json")
    parser.add_argument("--out", required=True, help="output folder (store, metrics.json, report.html)")
    parser.add_argument("--configuration", action="append", dest="configurations", metavar="NAME",
                        help="configuration to simulate (repeatable; default: all in the scene)")
    parser.add_argument("--preset", default="coarse", help="mesh preset: coarse | default")
    parser.add_argument("--iterations", type=int, default=1000, help="SIMPLE iterations (fixed budget)")
    parser.add_argument("--thermal", action="store_true",
                        help="buoyant solve with the occupants' heat for every configuration (castellated meshes); "
                             "without it, configurations with `thermal: true` in scene.json are still solved buoyant")
    parser.set_defaults(func=cmd_whatif)


def cmd_whatif(args: argparse.Namespace) -> int:
    from roomflow.core.contracts.loading import load_model
    from roomflow.core.contracts.scene import Scene
    from roomflow.core.runs.plan import cfd_steps, with_thermal
    from roomflow.core.runner import PipelineSpec, run_pipeline
    from roomflow.core.store.folder import FolderStore

    scene = load_model(Scene, args.scene)
    names = args.configurations or [c.name for c in scene.configurations]
    if not names:
        from roomflow.core.errors import InputError

        raise InputError(f"{args.scene}: the scene has no configurations to simulate",
                         hint="add one in the editor (roomflow edit) or name one with --configuration")
    for name in names:
        scene.configuration(name)  # a clear error for an unknown name, before any meshing
    out = Path(args.out)
    store = FolderStore(out / "store")
    steps = cfd_steps("@scene", names, {"preset": args.preset},
                      with_thermal({"iterations": args.iterations}, args.thermal))
    manifest = run_pipeline(PipelineSpec(steps=steps), store, given={"scene": store.put_file(Path(args.scene))},
                            manifest_path=out / "manifest.json",
                            on_step=lambda step, result: print(
                                f"  {step.id:<28}{'cached' if result.cached else f'{result.wall_seconds:7.1f} s'}",
                                flush=True))
    store.materialize(manifest.output("metrics", "metrics"), out / "metrics.json")
    store.materialize(manifest.output("metrics", "report"), out / "report.html")
    metrics = json.loads((out / "metrics.json").read_text())
    print(f"\n{'configuration':<16}{'physics':<11}{'monitor':<16}{'t50 s':>8}{'t80 s':>8}{'t90 s':>8}{'AUC s':>8}"
          f"{'ACH':>7}")
    for row in metrics["what_if"]:
        t50 = "-" if row["t50_s"] is None else f"{row['t50_s']:.1f}"
        t80 = "-" if row["t80_s"] is None else f"{row['t80_s']:.1f}"
        t90 = "-" if row["t90_s"] is None else f"{row['t90_s']:.1f}"
        print(f"{row['configuration']:<16}{row.get('physics', 'isothermal'):<11}{row['monitor_id']:<16}{t50:>8}{t80:>8}{t90:>8}"
              f"{row['auc_s']:>8.1f}{row['air_changes_per_hour']:>7.2f}")
    print(f"report: {out / 'report.html'}")
    return 0
