"""Benchmarks and accuracy figures of the fit stage on sampled-point instances of synth truth scenes.

Input (stated with every figure): the synth preset's TRUE scene (the synth stage with frames=0: no
rendering), its objects' asset meshes sampled at 8 mm with 3 mm noise, faces turned away from four
cameras at 1.5 m or facing down removed, 30% of chairs with legs cut off 5 mm below the body
(one fragment per leg), 3 floaters per object (each a separate 5-point instance), (auditorium)
15% of chairs split into seat and back parts 6 cm apart; the room cloud is the shell sampled at 3 cm with 3 mm noise and 20k floaters. Scored by the
evaluate stage. Both stages run through roomflow.core.local_run (this module imports neither).

    .venv/bin/python -m roomflow.fit.bench_fit [preset ...]   (or: healing)

Objects are sampled one by one, so there is no occlusion BETWEEN objects (a chair under a table
is fully visible) and the instance split is the truth's: this measures fitting, not segmentation.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from roomflow.core.contracts.evaluation import EvaluationReport
from roomflow.core.contracts.scene import Scene
from roomflow.core.local_run import run_stage_locally
from roomflow.fit.fit_scene import FitParams, fit_scene
from roomflow.fit.instances_io import CategoryInstances
from roomflow.fit.fragments import Fragment
from roomflow.fit.shell import fit_shell
from roomflow.fit.synthetic import Corruption, instances_from_scene, room_cloud


def truth_scene(preset: str, work: Path) -> Scene:
    """The true scene of synth preset ``preset`` (seed 0), from the synth stage asked for no frames."""
    capture = run_stage_locally("synth", {}, {"preset": preset, "frames": 0}, work / "synth").outputs["capture"]
    return Scene.model_validate_json((capture / "truth" / "scene.json").read_text())


def evaluate(truth: Scene, scene: Scene, work: Path) -> EvaluationReport:
    """The evaluate stage's report of ``scene`` against ``truth``."""
    work.mkdir(parents=True, exist_ok=True)
    (work / "truth.json").write_text(truth.model_dump_json())
    (work / "pred.json").write_text(scene.model_dump_json())
    run = run_stage_locally("evaluate", {"truth": work / "truth.json", "pred": work / "pred.json"}, None, work)
    return EvaluationReport.model_validate_json(run.outputs["evaluation"].read_text())


def corrupted_inputs(truth: Scene, seed: int = 0, tier_split: float = 0.0):
    corruption = Corruption(leg_cut_fraction=0.3, floaters_per_object=3, split_seat_back_fraction=tier_split)
    sampled = instances_from_scene(truth, corruption, seed=seed)
    instances = {category: CategoryInstances(category, [Fragment(p, np.full((len(p), 3), 128, np.uint8), [i])
                                                        for i, p in enumerate(groups)], corruption.spacing_m)
                 for category, groups in sampled.points.items()}
    cloud = room_cloud(truth.shell, spacing_m=0.03, floaters=20_000, seed=seed)
    return instances, cloud


def run_preset(preset: str, seed: int = 0) -> dict:
    """Fit one preset and score it; returns the evaluation report and timings."""
    with tempfile.TemporaryDirectory(prefix="bench_fit_") as folder:
        return _run_preset(preset, seed, Path(folder))


def _run_preset(preset: str, seed: int, work: Path) -> dict:
    truth = truth_scene(preset, work)
    instances, cloud = corrupted_inputs(truth, seed, tier_split=0.15 if truth.shell.tiers else 0.0)
    started, cpu_started = time.perf_counter(), time.process_time()
    shell = fit_shell(cloud).shell
    scene, report = fit_scene(instances, shell, FitParams(), name=preset)
    elapsed, cpu = time.perf_counter() - started, time.process_time() - cpu_started
    evaluation = evaluate(truth, scene, work / "evaluate")
    yaw_errors = [m.yaw_error_deg for m in evaluation.categories["chair"].matches] \
        if "chair" in evaluation.categories and hasattr(evaluation.categories["chair"], "matches") else []
    return {"preset": preset, "evaluation": evaluation, "room_s": elapsed, "room_cpu_s": cpu, "per_chair_s": report.timings_s["per_chair"],
            "chairs": sum(o.category == "chair" for o in truth.objects), "yaw_errors": yaw_errors, "report": report}


def bench_healing(chairs: int = 100, points_per_chair: int = 50_000) -> None:
    """Healing time for ``chairs`` chairs of ~50k points with 3 cut-off leg fragments each (METHOD.md: 133 s)."""
    from roomflow.core import assets
    from roomflow.fit.healing import heal
    from roomflow.fit.sizing import NominalSize

    rng = np.random.default_rng(0)
    mesh = assets.template_mesh("chair-four-leg")
    base, _ = assets.sample_surface_points(mesh, np.sqrt(mesh.area / points_per_chair), rng)
    low = base[:, 2] < 0.1
    legs = base[low]
    from scipy.cluster.vq import kmeans2

    _, leg_labels = kmeans2(legs[:, :2], 4, minit="++", seed=1)
    body = base[~low & (base[:, 2] >= 0.105)]
    fragments = []
    for index in range(chairs):
        offset = np.array([0.8 * (index % 10), 0.9 * (index // 10), 0.0])
        fragments.append(Fragment(body + offset, np.zeros((len(body), 3), np.uint8), [len(fragments)]))
        for leg in range(3):  # three of the four legs cut off; the fourth stays in the body's component
            part = legs[leg_labels == leg] + offset
            fragments.append(Fragment(part, np.zeros((len(part), 3), np.uint8), [len(fragments)]))
    total = sum(len(f) for f in fragments)
    started, cpu_started = time.perf_counter(), time.process_time()
    healed = heal(fragments, NominalSize(0.45, 0.45, 0.85), 0.023, 0.005, 0.1)
    elapsed, cpu = time.perf_counter() - started, time.process_time() - cpu_started
    print(f"healing: {chairs} chairs, {len(fragments)} fragments, {total / 1e6:.1f} M points -> "
          f"{len(healed)} objects in {elapsed:.2f} s wall, {cpu:.2f} s CPU (reference: 133 s for 100 chairs)")


def bench_fit(presets: tuple[str, ...] = ("tiny", "classroom-chairs")) -> None:
    """Fit time per chair and per room (this machine, CPU), with the accuracy table."""
    for preset in presets:
        result = run_preset(preset)
        print(f"fit {preset}: {result['room_s']:.1f} s wall / {result['room_cpu_s']:.1f} s CPU per room, "
              f"{result['per_chair_s']:.3f} s wall per chair "
              f"({result['chairs']} chairs)")
        print(result["evaluation"].table())
        if result["yaw_errors"]:
            errors = np.asarray([e for e in result["yaw_errors"] if e is not None])
            print(f"chair yaw error deg: median {np.median(errors):.2f}, p95 {np.percentile(errors, 95):.2f}, "
                  f"max {errors.max():.2f}, within 10 deg {np.mean(errors <= 10) * 100:.1f} %")


def main(quick: bool = False) -> None:
    """`make bench` entry: healing speed, then per-chair / per-room fit time with accuracy."""
    bench_healing(20 if quick else 100)
    bench_fit(("tiny",) if quick else ("tiny", "classroom-chairs"))


if __name__ == "__main__":
    from roomflow.core.bench import bench_parser

    parser = bench_parser(__spec__.name, __doc__)
    parser.add_argument("presets", nargs="*", metavar="preset",
                        help="synth presets to fit (default: tiny classroom-chairs), or 'healing' alone")
    args = parser.parse_args()
    if args.presets == ["healing"]:
        bench_healing()
    elif not args.presets:
        main(quick=args.quick)
    else:
        from roomflow.core.errors import RoomflowError

        try:
            bench_fit(tuple(args.presets))
        except RoomflowError as error:  # e.g. an unknown preset: one line, not a traceback
            parser.error(error.message.split(" [work files")[0])
