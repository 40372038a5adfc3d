"""synth with frames=0: the true scene alone (benches compose it through the stage, no rendering)."""

from roomflow.core.contracts.capture import load_capture
from roomflow.core.contracts.scene import Scene
from roomflow.core.local_run import run_stage_locally
from roomflow.synth.layout import build_room
from roomflow.synth.spec import preset_spec


def test_zero_frames_write_the_true_scene_and_no_frame(tmp_path):
    run = run_stage_locally("synth", {}, {"preset": "classroom-chairs", "frames": 0}, tmp_path)
    capture = run.outputs["capture"]
    manifest = load_capture(capture)
    assert manifest.frames == [] and manifest.video is None and manifest.preset == "classroom-chairs"
    assert sorted(p.relative_to(capture).as_posix() for p in capture.rglob("*") if p.is_file()) == \
        ["capture.json", "truth/scene.json"]
    scene = Scene.model_validate_json((capture / "truth" / "scene.json").read_text())
    assert scene == build_room(preset_spec("classroom-chairs"), seed=0).scene
    assert run.figures["frames"] == 0 and run.figures["objects_chair"] == sum(o.category == "chair" for o in scene.objects)
