"""``roomflow validate ...``: CFD validation commands (IEA Annex 20, turbulence-model sensitivity)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def cmd_annex20(args: argparse.Namespace) -> int:
    from roomflow.core.progress import Progress
    from roomflow.solve.annex20 import MESH_NAMES, Annex20Params
    from roomflow.solve.validate_annex20 import validate_annex20

    overrides = {"turbulence_model": args.turbulence_model, "inlet_turbulence_intensity": args.inlet_tu,
                 "inlet_length_scale_over_slot": args.inlet_length_scale, "max_iterations": args.max_iterations,
                 "geometry": args.geometry}
    params = Annex20Params(**{k: v for k, v in overrides.items() if v is not None})
    meshes = list(MESH_NAMES) if args.mesh == "all" else [args.mesh]
    summary = validate_annex20(Path(args.out), meshes, params, progress=Progress("annex20"))
    print(f"IEA Annex 20 ({params.geometry}), {params.turbulence_model}, Re {params.reynolds:.0f} -> {args.out}")
    stations = list(summary.meshes[0].rmse) if summary.meshes else []
    print(f"{'mesh':8} {'cells':>7} {'iters':>6} {'conv':>5} "
          + " ".join(f"{'RMSE ' + s:>11}" for s in stations) + f" {'y+max':>6} {'solve s':>8}")
    for mesh in summary.meshes:
        y_plus = "-" if mesh.max_wall_y_plus is None else f"{mesh.max_wall_y_plus:.1f}"
        print(f"{mesh.mesh:8} {mesh.cells:7d} {mesh.iterations:6d} {'yes' if mesh.converged else 'NO':>5} "
              + " ".join(f"{mesh.rmse[s]:11.4f}" for s in stations) + f" {y_plus:>6} {mesh.wall_seconds['simpleFoam']:8.1f}")
    print(f"target RMSE <= {summary.rmse_target} at {' and '.join(stations)} (x/H): "
          f"{'met' if summary.meets_target else 'NOT met'} on the finest mesh run")
    return 0


def cmd_turbulence(args: argparse.Namespace) -> int:
    from roomflow.solve.validate_turbulence import turbulence_sensitivity

    mesh_params = {"preset": args.preset}
    solve_params = json.loads(args.solve_params) if args.solve_params else {}
    if args.iterations is not None:
        solve_params["iterations"] = args.iterations
    summary = turbulence_sensitivity(Path(args.scene), Path(args.out), args.configuration, tuple(args.models),
                                     mesh_params, solve_params)
    print(f"turbulence-model sensitivity, {summary.configuration}, {summary.cells} cells -> {args.out}")
    for spread in summary.spreads:
        values = "  ".join(f"{m} {'-' if v is None else f'{v:.1f}'}" for m, v in spread.t50_s.items())
        relative = "-" if spread.t50_relative_spread is None else f"{100 * spread.t50_relative_spread:.1f}%"
        print(f"  t50 at {spread.monitor_id}: {values}  (spread {relative})")
    print(f"  mass balance {'closes' if summary.mass_balance_ok else 'FAILS'} in every run"
          if summary.mass_balance_ok else "  mass balance FAILS in at least one run: see report.html")
    return 0


def cmd_mesh(args: argparse.Namespace) -> int:
    from roomflow.solve.validate_mesh import mesh_convergence, summary_lines

    solve_params = json.loads(args.solve_params) if args.solve_params else {}
    summary = mesh_convergence(Path(args.scene), Path(args.out), args.configuration, args.preset, args.ratio,
                               args.base_cell, solve_params)
    print("\n".join(summary_lines(summary)))
    print(f"-> {Path(args.out) / 'mesh_convergence.json'}")
    return 0


def register(commands) -> None:
    from roomflow.core.foam import TURBULENCE_MODELS

    parser = commands.add_parser("validate", help="CFD validation: IEA Annex 20, turbulence-model sensitivity, mesh GCI")
    which = parser.add_subparsers(dest="validation", required=True)
    annex = which.add_parser("annex20", help="IEA Annex 20 2D room: refinement series against the measurement")
    annex.add_argument("--out", required=True, help="output folder (CSV profiles, plots, summary.json/html)")
    annex.add_argument("--mesh", choices=["coarse", "medium", "fine", "all"], default="all")
    annex.add_argument("--turbulence-model", choices=TURBULENCE_MODELS, default=None)
    annex.add_argument("--inlet-tu", type=float, default=None, help="inlet turbulence intensity (fraction)")
    annex.add_argument("--inlet-length-scale", type=float, default=None, help="inlet length scale / slot height")
    annex.add_argument("--max-iterations", type=int, default=None, help="SIMPLE iteration budget")
    annex.add_argument("--geometry", choices=["2d", "3d"], default=None,
                       help="2d: one cell thick (default); 3d: half the room's width W = H with a centre symmetry plane")
    annex.set_defaults(func=cmd_annex20)
    turb = which.add_parser("turbulence", help="t50 spread across kEpsilon, realizableKE, kOmegaSST for a scene")
    turb.add_argument("--scene", required=True, help="scene.json")
    turb.add_argument("--out", required=True, help="output folder")
    turb.add_argument("--configuration", default="empty")
    turb.add_argument("--preset", choices=["default", "coarse"], default="coarse", help="mesh preset")
    turb.add_argument("--models", nargs="+", choices=TURBULENCE_MODELS, default=list(TURBULENCE_MODELS))
    turb.add_argument("--iterations", type=int, default=None, help="SIMPLE iterations per model")
    turb.add_argument("--solve-params", default=None, help="extra solve params as JSON")
    turb.set_defaults(func=cmd_turbulence)
    mesh = which.add_parser("mesh", help="Roache GCI of t50, mean age and ACE on three refined meshes of a scene")
    mesh.add_argument("--scene", required=True, help="scene.json")
    mesh.add_argument("--out", required=True, help="output folder (mesh_convergence.json, metrics.json, report.html)")
    mesh.add_argument("--configuration", default="empty")
    mesh.add_argument("--preset", choices=["default", "coarse"], default="coarse", help="mesh preset (levels kept)")
    mesh.add_argument("--ratio", type=float, default=1.45, help="base-cell refinement ratio between meshes (>= 1.3)")
    mesh.add_argument("--base-cell", type=float, default=None, help="coarsest base cell, m (default: the preset's)")
    mesh.add_argument("--solve-params", default=None, help="extra solve params as JSON")
    mesh.set_defaults(func=cmd_mesh)
