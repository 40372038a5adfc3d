"""Random rooms: valid for many seeds of every kind, deterministic, and as varied as the issue asks."""

from __future__ import annotations

import json
import math
from collections import Counter

import numpy as np
import pytest

from roomflow.core.cli import main
from roomflow.core.errors import InputError
from roomflow.synth.layout import build_room
from roomflow.synth.random_rooms import KINDS, random_spec
from roomflow.synth.spec import ChairRowsLayout, TableRowsLayout, TierSeatsLayout

SEEDS = range(6)


@pytest.fixture(scope="module")
def rooms():
    return {(kind, seed): (random_spec(seed, kind), build_room(random_spec(seed, kind), seed))
            for kind in KINDS for seed in SEEDS}


def _off_axis(yaw: float) -> bool:
    return abs((yaw + 45) % 90 - 45) > 10


def test_every_seed_of_every_kind_builds_and_is_deterministic(rooms):
    for (kind, seed), (spec, room) in rooms.items():
        again = random_spec(seed, kind)
        assert again == spec, (kind, seed)
        assert build_room(again, seed).scene == room.scene
        counts = Counter(o.category for o in room.scene.objects)
        assert counts["chair"] >= 1 and counts["table"] >= 1, (kind, seed, counts)
        supplies = sum(p.kind == "supply" for p in room.scene.patches)
        assert supplies >= 1 and 1 <= len(room.scene.patches) - supplies <= 3, (kind, seed)
        assert room.markers and spec.frames >= 6
    assert random_spec(1, "classroom") != random_spec(2, "classroom")


def test_the_ranges_cover_sizes_facings_tables_tiers_and_odd_yaws(rooms):
    sizes = np.array([spec.size for spec, _ in rooms.values()])
    assert np.ptp(sizes[:, 0]) > 1.5 and np.ptp(sizes[:, 1]) > 1.5 and np.ptp(sizes[:, 2]) > 0.3
    layouts = [layout for spec, _ in rooms.values() for layout in spec.layouts]
    facings = {layout.facing for layout in layouts if isinstance(layout, (TableRowsLayout, ChairRowsLayout))}
    assert len(facings) >= 3, facings
    tables = [layout for layout in layouts if isinstance(layout, TableRowsLayout)]
    assert all(0.7 <= t.table.top_length <= 2.0 for t in tables)
    assert {t.chairs_per_table for t in tables} <= {1, 2, 3} and len({t.chairs_per_table for t in tables}) >= 2
    tiers = [layout for layout in layouts if isinstance(layout, TierSeatsLayout)]
    assert all(3 <= t.tiers <= 10 for t in tiers) and len({t.rise_m for t in tiers}) >= len(tiers) - 1
    loose = [o for spec, _ in rooms.values() for o in spec.objects]
    assert any(o.category == "chair" and _off_axis(o.yaw_deg) for o in loose)
    assert any(o.category == "table" and abs(abs(o.yaw_deg) - 45) < 1 for o in loose)


def test_loose_objects_keep_clear_of_everything(rooms):
    from roomflow.synth.layout import footprint, rectangles_overlap

    for (kind, seed), (spec, room) in rooms.items():
        quads = [(o, footprint(o.pose.position[:2], o.pose.yaw_deg, o.size[:2])) for o in room.scene.objects]
        for index, (obj, quad) in enumerate(quads[:len(spec.objects)]):
            grown = footprint(obj.pose.position[:2], obj.pose.yaw_deg, (obj.size[0] + 0.1, obj.size[1] + 0.1))
            assert not any(rectangles_overlap(grown, q) for j, (_, q) in enumerate(quads) if j != index), (kind, seed, obj.id)


def test_synth_random_on_the_command_line(tmp_path, capsys):
    out = tmp_path / "cap"
    assert main(["synth", "--random", "3", "--kind", "tiered", "--out", str(out), "--width", "64",
                 "--metres-per-frame", "4", "--no-video"]) == 0
    manifest = json.loads((out / "capture.json").read_text())
    spec = random_spec(3, "tiered")
    assert manifest["preset"] == spec.name and 6 <= len(manifest["frames"]) < spec.frames
    assert "tiers" in capsys.readouterr().out
    with pytest.raises(InputError, match="kind"):
        random_spec(1, "garden")
    assert math.isfinite(json.loads((out / "truth" / "scene.json").read_text())["shell"]["size"][0])
