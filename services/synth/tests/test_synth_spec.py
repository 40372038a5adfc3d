"""Room specs: presets have the documented contents; impossible specs fail before rendering."""

import json
from collections import Counter

import pytest
import yaml

from roomflow.core.errors import InputError
from roomflow.synth.layout import build_room, rectangles_overlap, footprint
from roomflow.synth.spec import load_spec, parse_spec, preset_spec


def _base(**changes):
    spec = {"name": "t", "size": [4.0, 4.0, 2.8],
            "objects": [{"category": "table", "procedural": {"top_length": 1.0, "top_width": 0.6, "height": 0.75},
                         "position": [2.0, 2.0]}],
            "markers_per_wall": 1}
    spec.update(changes)
    return spec


@pytest.mark.parametrize("name,chairs,tables,markers", [
    ("tiny", 4, 1, 4), ("classroom-mixed", 32, 17, 16), ("classroom-chairs", 47, 3, 16)])
def test_presets_have_the_documented_contents(name, chairs, tables, markers):
    room = build_room(preset_spec(name), seed=1)
    counts = Counter(o.category for o in room.scene.objects)
    assert counts == {"chair": chairs, "table": tables}
    assert len(room.markers) == markers and len({m.id for m in room.markers}) == markers
    for patch in room.scene.patches:
        assert patch.size == ((0.6, 0.6) if patch.kind == "supply" else (0.6, 0.3))
    assert [c.name for c in room.scene.configurations][:3] == ["empty", "chairs", "chairs+tables"]
    assert all(m.position[2] == pytest.approx(1.1) for m in room.scene.monitors)


def test_classroom_mixed_vents_and_chair_variation():
    room = build_room(preset_spec("classroom-mixed"), seed=0)
    scene = room.scene
    assert len(scene.supply_patches) == 4 and len(scene.exhaust_patches) == 2
    (ax, ay), (bx, by) = (p.centre for p in scene.exhaust_patches)
    lx, ly, _ = scene.shell.size
    assert ax < lx / 4 and ay < ly / 4 and bx > 3 * lx / 4 and by > 3 * ly / 4  # opposite corners
    yaws = [o.pose.yaw_deg for o in scene.objects if o.category == "chair"]
    spread = max(yaws) - min(yaws)
    assert 3.0 < spread < 60.0  # not all perfectly aligned, still facing the front
    assert len([o for o in scene.occupants if o.posture == "seated"]) == 22
    quads = [footprint(o.pose.position[:2], o.pose.yaw_deg, o.size[:2]) for o in scene.objects]
    assert not any(rectangles_overlap(a, b) for i, a in enumerate(quads) for b in quads[i + 1:])


def test_auditorium_has_200_seats_on_8_tiers_standing_on_their_step():
    room = build_room(preset_spec("auditorium-tiered"), seed=0)
    shell = room.scene.shell
    chairs = [o for o in room.scene.objects if o.category == "chair"]
    assert len(chairs) >= 200 and len(shell.tiers) >= 8
    heights = Counter(round(c.pose.position[2], 3) for c in chairs)
    assert len(heights) >= 8
    for chair in chairs:
        x, y, z = chair.pose.position
        assert z == pytest.approx(shell.floor_height_at(x, y))


def test_seed_is_deterministic_and_changes_jitter():
    a, b, c = (build_room(preset_spec("tiny"), seed=s).scene for s in (5, 5, 6))
    assert a == b and a != c


def test_spec_files_load_from_yaml_and_json(tmp_path):
    (tmp_path / "r.yaml").write_text(yaml.safe_dump(_base()))
    (tmp_path / "r.json").write_text(json.dumps(_base()))
    assert load_spec(tmp_path / "r.yaml") == load_spec(tmp_path / "r.json")
    (tmp_path / "bad.yaml").write_text("name: [unclosed")
    with pytest.raises(InputError, match="cannot parse"):
        load_spec(tmp_path / "bad.yaml")


@pytest.mark.parametrize("changes,message", [
    ({"objects": [{"category": "table", "procedural": {"top_length": 1.0, "top_width": 0.6, "height": 0.75},
                   "position": [3.8, 2.0]}]}, "leaves the room"),
    ({"objects": [{"category": "chair", "template_id": "chair-four-leg", "position": [1.0, 1.0]},
                  {"category": "chair", "template_id": "chair-four-leg", "position": [1.2, 1.1]}]}, "overlaps chair_001"),
    ({"objects": [{"category": "table", "procedural": {"top_length": 0.0, "top_width": 0.6, "height": 0.75},
                   "position": [2.0, 2.0]}]}, "top_length"),
    ({"size": [4.0, 0.0, 2.8]}, "size"),
    ({"markers": [{"id": 3, "wall": "x0", "s": 3.95, "z": 1.5}]}, "markers\\[0\\].*along wall x0"),
    ({"markers": [{"id": 3, "wall": "y1", "s": 1.0, "z": 2.75}]}, "markers\\[0\\].*spans z"),
    ({"objects": [{"category": "chair", "template_id": "chair-nope", "position": [1.0, 1.0]}]}, "unknown asset template"),
])
def test_impossible_specs_fail_with_a_clear_error(changes, message):
    with pytest.raises(InputError, match=message):
        build_room(parse_spec(_base(**changes)), seed=0)
