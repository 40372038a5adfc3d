"""`roomflow synth --spec` and `roomflow evaluate` end to end through the CLI entry point."""

import json

import yaml

from roomflow.core.cli import main
from roomflow.synth.spec import preset_spec


def test_synth_spec_file_then_evaluate_truth_against_itself(tmp_path, capsys):
    spec = preset_spec("tiny").model_dump(mode="json")
    spec["name"] = "my-room"
    (tmp_path / "room.yaml").write_text(yaml.safe_dump(spec))
    out = tmp_path / "cap"
    assert main(["synth", "--spec", str(tmp_path / "room.yaml"), "--out", str(out), "--frames", "1",
                 "--width", "64", "--no-video"]) == 0
    manifest = json.loads((out / "capture.json").read_text())
    assert manifest["preset"] == "my-room" and manifest["width"] == 64 and not (out / "video.mp4").exists()
    assert main(["evaluate", "--truth", str(out), "--pred", str(out / "truth" / "scene.json"),
                 "--json", str(tmp_path / "ev.json")]) == 0
    printed = capsys.readouterr().out
    assert "perfect: yes" in printed and "chair" in printed
    assert json.loads((tmp_path / "ev.json").read_text())["categories"]["chair"]["recall"] == 1.0


def test_synth_refuses_a_bad_spec_before_rendering(tmp_path, capsys):
    spec = preset_spec("tiny").model_dump(mode="json")
    spec["markers"] = [{"id": 9, "wall": "x0", "s": 10.0, "z": 1.5}]
    (tmp_path / "bad.json").write_text(json.dumps(spec))
    assert main(["synth", "--spec", str(tmp_path / "bad.json"), "--out", str(tmp_path / "cap")]) == 2
    assert "markers[0]" in capsys.readouterr().err
    assert not (tmp_path / "cap").exists()
