"""The evaluator scores the truth as perfect and a perturbed copy with exactly the injected errors."""

import json

import numpy as np
import pytest

from roomflow.core.contracts.scene import Pose, SceneObject
from roomflow.evaluate.scoring import EvaluateParams, evaluate_scenes, yaw_difference_deg
from roomflow.core.stages import get_stage
from roomflow.testing.stages import stage_context
from roomflow.synth.layout import build_room
from roomflow.synth.spec import preset_spec


@pytest.fixture(scope="module")
def truth():
    return build_room(preset_spec("classroom-mixed"), seed=2).scene


def _moved(obj, dx=0.0, dy=0.0, dyaw=0.0, size=None):
    x, y, z = obj.pose.position
    return obj.model_copy(update={"pose": Pose(position=(x + dx, y + dy, z), yaw_deg=obj.pose.yaw_deg + dyaw),
                                  "size": size or obj.size})


def test_truth_against_itself_is_perfect(truth):
    report = evaluate_scenes(truth, truth)
    assert report.perfect
    assert report.categories["chair"].recall == 1.0 and report.categories["table"].precision == 1.0
    assert report.patches["supply"].matched == 4 and report.patches["exhaust"].matched == 2
    assert json.loads(report.model_dump_json())["perfect"] is True


def test_perturbed_copy_reports_exactly_the_injected_errors(truth):
    chairs = [o for o in truth.objects if o.category == "chair"]
    tables = [o for o in truth.objects if o.category == "table"]
    pred_chairs = [_moved(chairs[0], dx=0.03, dy=0.04),  # 5 cm
                   _moved(chairs[1], dyaw=200.0),  # chairs: 360 symmetry -> 160 deg
                   *chairs[2:30]]  # chairs[30], chairs[31] missed
    spurious = SceneObject(id="ghost", category="chair", template_id="chair-four-leg",
                           pose=Pose(position=(5.5, 0.2, 0.0)), size=(0.45, 0.45, 0.85))
    pred_tables = [_moved(tables[1], dyaw=183.0),  # rectangular table: 180 symmetry -> 3 deg
                   _moved(tables[2], size=(tables[2].size[0] + 0.10, *tables[2].size[1:])),  # 10 cm
                   _moved(tables[3], dx=0.6),  # beyond the 0.5 m gate: spurious + missed
                   *tables[4:], tables[0]]
    patches = [p.model_copy(update={"centre": (p.centre[0] + 0.1, p.centre[1])}) if p.id == "supply_01" else p
               for p in truth.patches if p.id != "exhaust_02"]
    lx, ly, h = truth.shell.size
    shell = truth.shell.model_copy(update={"size": (lx * 1.01, ly, h * 0.98)})
    pred = truth.model_copy(update={"objects": pred_chairs + [spurious] + pred_tables, "patches": patches,
                                    "shell": shell, "configurations": []})
    report = evaluate_scenes(truth, pred, EvaluateParams(gate_m=0.5))
    assert not report.perfect
    chair = report.categories["chair"]
    assert (chair.true_count, chair.pred_count, chair.count_error, chair.matched) == (32, 31, -1, 30)
    assert chair.precision == pytest.approx(30 / 31) and chair.recall == pytest.approx(30 / 32)
    assert sorted(chair.missed) == sorted([chairs[30].id, chairs[31].id]) and chair.spurious == ["ghost"]
    by_id = {m.true_id: m for m in chair.matches}
    assert by_id[chairs[0].id].centre_error_cm == pytest.approx(5.0)
    assert by_id[chairs[1].id].yaw_error_deg == pytest.approx(160.0)
    assert chair.centre_error_cm.max == pytest.approx(5.0) and chair.centre_error_cm.median == pytest.approx(0.0)
    table = report.categories["table"]
    assert (table.true_count, table.pred_count, table.matched) == (17, 17, 16)
    assert table.missed == [tables[3].id] and table.spurious == [tables[3].id]
    by_id = {m.true_id: m for m in table.matches}
    assert by_id[tables[1].id].yaw_error_deg == pytest.approx(3.0)
    assert by_id[tables[2].id].size_error_cm == pytest.approx(10.0)
    assert table.yaw_error_deg.max == pytest.approx(3.0)
    np.testing.assert_allclose(report.shell.error_pct, (1.0, 0.0, -2.0), atol=1e-9)
    assert report.patches["supply"].centre_error_cm.max == pytest.approx(10.0)
    assert report.patches["exhaust"].count_error == -1 and report.patches["exhaust"].recall == 0.5
    assert "chair" in report.table() and "perfect: no" in report.table()


def test_yaw_difference_respects_symmetry():
    assert yaw_difference_deg(10, 350) == pytest.approx(20)
    assert yaw_difference_deg(95, 0, 90) == pytest.approx(5)
    assert yaw_difference_deg(-179, 179, 180) == pytest.approx(2)
    assert yaw_difference_deg(270, 0, 180) == pytest.approx(90)


def test_evaluate_stage_writes_the_report(tmp_path, truth):
    (tmp_path / "truth.json").write_text(truth.model_dump_json())
    (tmp_path / "pred.json").write_text(truth.model_dump_json())
    spec = get_stage("evaluate")
    ctx = stage_context("evaluate", {"truth": tmp_path / "truth.json", "pred": tmp_path / "pred.json"}, tmp_path / "w")
    outputs = spec.func(ctx, spec.params_model())
    assert json.loads(outputs["evaluation"].read_text())["perfect"] is True
    assert ctx.figures["chair_recall"] == 1.0


def test_bad_scene_file_is_an_input_error(tmp_path):
    from roomflow.core.errors import InputError
    from roomflow.evaluate.load import load_scene

    (tmp_path / "bad.json").write_text('{"shell": {"size": [1, -2, 3]}}')
    with pytest.raises(InputError, match="pred scene"):
        load_scene(tmp_path / "bad.json", "pred")
    with pytest.raises(InputError, match="does not exist"):
        load_scene(tmp_path / "none.json", "truth")
