"""``roomflow evaluate``: score a predicted scene.json against the truth."""

from __future__ import annotations

import argparse


def register(commands) -> None:
    parser = commands.add_parser("evaluate", help="accuracy of a predicted scene against the true one")
    parser.add_argument("--truth", required=True, help="true scene.json (or a synth capture folder)")
    parser.add_argument("--pred", required=True, help="predicted scene.json")
    parser.add_argument("--json", default=None, help="also write the EvaluationReport JSON here")
    parser.add_argument("--gate", type=float, default=0.5, help="largest object centre distance of a match, m")
    parser.add_argument("--patch-gate", type=float, default=0.5, help="largest vent centre distance of a match, m")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from roomflow.evaluate.load import load_scene
    from roomflow.evaluate.scoring import EvaluateParams, evaluate_scenes

    report = evaluate_scenes(load_scene(args.truth, "truth"), load_scene(args.pred, "pred"),
                             EvaluateParams(gate_m=args.gate, patch_gate_m=args.patch_gate))
    print(report.table())
    if args.json:
        Path(args.json).write_text(report.model_dump_json(indent=1))
        print(f"report: {args.json}")
    return 0
