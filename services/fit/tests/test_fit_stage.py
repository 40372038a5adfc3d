"""The registered fit stage end to end on sampled synth truth scenes, scored by roomflow.evaluate."""

import json
from pathlib import Path

import numpy as np
import pytest

from roomflow.core.contracts.scene import Pose, RoomShell, Scene, SceneObject, Tier, VentPatch
from roomflow.core.errors import InputError
from roomflow.evaluate.scoring import evaluate_scenes
from roomflow.fit.fit_scene import FitParams
from roomflow.fit.synthetic import Corruption, instances_from_scene, room_cloud
from roomflow.core.formats.cloud import make_cloud, save_cloud
from roomflow.core.stages import get_stage
from roomflow.testing.stages import stage_context


def _run(tmp_path: Path, truth: Scene, corruption: Corruption, **params):
    instances = instances_from_scene(truth, corruption, seed=11).write(tmp_path / "instances", corruption.spacing_m)
    cloud = tmp_path / "cloud.npy"
    save_cloud(cloud, make_cloud(room_cloud(truth.shell, spacing_m=0.04, floaters=3000, seed=4).astype(np.float32)))
    ctx = stage_context("fit", {"instances": instances, "cloud": cloud}, tmp_path / "work")
    outputs = get_stage("fit").func(ctx, FitParams(**params))
    return outputs, Scene.model_validate_json(outputs["scene"].read_text())


def test_tiny_preset_meets_the_targets(tmp_path):
    from roomflow.synth.layout import build_room
    from roomflow.synth.spec import preset_spec

    truth = build_room(preset_spec("tiny")).scene
    outputs, scene = _run(tmp_path, truth, Corruption(leg_cut_fraction=0.5, floaters_per_object=3), write_stl=True)
    report = evaluate_scenes(truth, scene)
    chair, table = report.categories["chair"], report.categories["table"]
    assert chair.count_error == 0 and table.count_error == 0
    assert chair.centre_error_cm.median <= 3 and chair.centre_error_cm.p95 <= 8
    assert max(m.yaw_error_deg for m in chair.matches) <= 10
    assert table.size_error_cm.max <= 3
    assert report.shell.max_abs_error_pct <= 1
    for kind in ("supply", "exhaust"):
        assert report.patches[kind].count_error == 0 and report.patches[kind].centre_error_cm.max <= 10
    assert [c.name for c in scene.configurations] == ["empty", "chairs", "chairs+tables", "furnished"]
    assert len(scene.monitors) == 1 and scene.monitors[0].position[2] == pytest.approx(1.1)
    summary = json.loads(outputs["summary"].read_text())
    assert summary["counts"]["chair"] == 4 and summary["counts"]["table"] == 1
    stls = sorted(p.name for p in outputs["stl"].iterdir())
    assert "furniture.stl" in stls and len(stls) == len(scene.objects) + 1


def test_small_tiered_room_counts_each_split_chair_once(tmp_path):
    tiers = [Tier(axis="y", start=2.0, end=3.0, floor_z=0.3), Tier(axis="y", start=3.0, end=4.5, floor_z=0.6)]
    shell = RoomShell(kind="tiered", size=(4.0, 4.5, 3.5), tiers=tiers)
    objects = [SceneObject(id=f"c{r}{k}", category="chair", template_id="chair-sled",
                           pose=Pose(position=(1.3 + 1.2 * k, y, z), yaw_deg=-90.0 + 3 * k), size=(0.5, 0.5, 0.9))
               for r, (y, z) in enumerate(((1.2, 0.0), (2.5, 0.3), (3.6, 0.6))) for k in range(2)]
    truth = Scene(shell=shell, objects=objects,
                  patches=[VentPatch(id="s", kind="supply", centre=(2.0, 2.0), size=(0.6, 0.6))])
    outputs, scene = _run(tmp_path, truth, Corruption(split_seat_back_fraction=0.5))
    steps = json.loads(outputs["summary"].read_text())["steps"]["chair"]
    assert steps["instances_in"] > 6  # the input really had split chairs (6 chairs)
    assert steps["after_healing"] - steps["duplicates_merged"] < steps["instances_in"]  # healing or tiers joined
    report = evaluate_scenes(truth, scene)
    assert scene.shell.kind == "tiered" and len(scene.shell.tiers) == 2
    assert report.categories["chair"].count_error == 0
    assert report.categories["chair"].centre_error_cm.max <= 8
    assert [m.label for m in scene.monitors] == ["front", "middle", "back"]


def _write(folder: Path, category: str, points: np.ndarray, labels: np.ndarray) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    np.savez(folder / f"{category}.npz", points=points.astype(np.float32),
             colors=np.zeros((len(points), 3), np.uint8), labels=labels.astype(np.int32))
    (folder / "instances.json").write_text(json.dumps({category: {"spacing_m": 0.01, "instances": []}}))
    return folder


def test_nothing_left_is_the_shell_alone_with_warnings(tmp_path):
    """Every point dropped and lift's warning passed on: fit writes the shell, no object, one line per loss."""
    folder = _write(tmp_path / "i", "chair", np.random.default_rng(0).uniform(0, 1, size=(10, 3)), np.full(10, -1))
    lift_line = "lift: category 'table' lifted to no points (3 masks, 0 points reached tau_mv=5)"
    (folder / "warnings.json").write_text(json.dumps([lift_line]))
    cloud = tmp_path / "cloud.npy"
    save_cloud(cloud, make_cloud(room_cloud(RoomShell(size=(3.0, 3.5, 2.5)), spacing_m=0.04).astype(np.float32)))
    ctx = stage_context("fit", {"instances": folder, "cloud": cloud}, tmp_path / "work")
    outputs = get_stage("fit").func(ctx, FitParams())
    scene = Scene.model_validate_json(outputs["scene"].read_text())
    assert scene.objects == [] and abs(scene.shell.size[0] - 3.0) < 0.05 and scene.monitors
    assert scene.warnings[0] == lift_line and len(scene.warnings) == 3
    assert "no chair (0 chair fragments" in scene.warnings[1] and "no table" in scene.warnings[2]
    assert ctx.figures["warnings"] == 3


@pytest.mark.parametrize("case, message", [
    ("nan", "NaN"), ("unknown", "no template or rule"), ("missing", "instances.json")])
def test_bad_inputs_raise_input_errors(tmp_path, case, message):
    points = np.random.default_rng(0).uniform(0, 1, size=(100, 3))
    if case == "nan":
        points[7] = np.nan
        folder = _write(tmp_path / "i", "chair", points, np.zeros(100))
    elif case == "unknown":
        folder = _write(tmp_path / "i", "sofa", points, np.zeros(100))
    else:
        folder = tmp_path / "nothing"
        folder.mkdir()
    cloud = tmp_path / "cloud.npy"
    save_cloud(cloud, make_cloud(room_cloud(RoomShell(size=(3.0, 3.0, 2.5)), spacing_m=0.1).astype(np.float32)))
    ctx = stage_context("fit", {"instances": folder, "cloud": cloud}, tmp_path / "work")
    with pytest.raises(InputError, match=message):
        get_stage("fit").func(ctx, FitParams())
    assert not (tmp_path / "work" / "outputs" / "scene.json").exists()


def test_tier_risers_are_stripped_like_walls():
    """A riser face seen through a chair mask (the random tiered rooms' +2 chairs on the risers)."""
    from roomflow.fit.fit_scene import _without_structure, on_risers
    from roomflow.fit.fragments import Fragment
    from roomflow.fit.sizing import NominalSize

    shell = RoomShell(kind="tiered", size=(6.0, 7.0, 3.5), tiers=[Tier(axis="y", start=3.0, end=4.0, floor_z=0.35),
                                                                  Tier(axis="y", start=4.0, end=7.0, floor_z=0.7)])
    rng = np.random.default_rng(0)
    riser = np.column_stack([rng.uniform(1, 3, 500), 4.0 + rng.normal(scale=0.005, size=500), rng.uniform(0.36, 0.69, 500)])
    seat = np.column_stack([rng.uniform(2.0, 2.4, 300), rng.uniform(3.4, 3.8, 300), np.full(300, 0.8)])
    hit = on_risers(np.vstack([riser, seat]), shell, 0.03)
    assert hit[:500].all() and not hit[500:].any()
    fragment = Fragment(np.vstack([riser, seat]), np.zeros((800, 3), np.uint8), [0])
    kept = _without_structure(fragment, shell, 0.015, 0.03, 0.02, NominalSize.from_extents((0.5, 0.5, 0.9)))
    assert sum(len(f) for f in kept) == 300


def test_a_fragment_whose_top_is_a_sliver_is_no_table():
    """A table leg with a few stray points around it (random-classroom-3 through the oracle chain: a
    0.05 x 0.00 m 'table'): its footprint passes the size classes, its top does not."""
    from roomflow.fit.fit_scene import fit_scene
    from roomflow.fit.fragments import Fragment
    from roomflow.fit.instances_io import CategoryInstances

    rng = np.random.default_rng(3)
    leg = np.column_stack([rng.uniform(2.0, 2.05, 1400), rng.uniform(2.0, 2.05, 1400), rng.uniform(0.06, 0.71, 1400)])
    ring = np.column_stack([rng.uniform(1.8, 2.25, 20), rng.uniform(1.8, 2.25, 20), np.full(20, 0.3)])
    points = np.vstack([leg, ring])
    sliver = Fragment(points, np.zeros((len(points), 3), np.uint8), [0])
    shell = RoomShell(size=(5.0, 5.0, 2.8))
    scene, report = fit_scene({"table": CategoryInstances("table", [sliver], 0.01)}, shell, FitParams())
    assert report.steps["table_thin_top_dropped"] == 1 and not scene.objects


def test_scene_floats_keep_twelve_significant_digits():
    """Last-bit noise (a bus worker's table width 0.5001360826689469 against 0.5001360826689472 in process)
    leaves the scene's bytes, hence the downstream cache keys, unchanged."""
    from roomflow.fit.stage import _significant

    a = _significant({"size": [0.5001360826689472, 1.4992466000884686], "n": 3, "flag": True, "id": "t"})
    b = _significant({"size": [0.5001360826689469, 1.4992466000884683], "n": 3, "flag": True, "id": "t"})
    assert a == b == {"size": [0.500136082669, 1.49924660009], "n": 3, "flag": True, "id": "t"}
