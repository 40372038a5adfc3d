"""Room shell (box and tiered), vent rectangles and kinds, default monitor points."""

import numpy as np
import pytest

from roomflow.core.contracts.scene import RoomShell, Tier
from roomflow.fit.chair_fit import Placement
from roomflow.fit.fragments import Fragment
from roomflow.fit.monitors import default_monitors
from roomflow.fit.shell import fit_shell
from roomflow.fit.synthetic import room_cloud
from roomflow.fit.vents import fit_vents, vent_kind


def test_box_shell_within_one_percent_despite_floaters():
    truth = RoomShell(size=(5.71, 7.22, 2.9))
    fitted = fit_shell(room_cloud(truth, spacing_m=0.05, floaters=20_000, seed=1)).shell
    assert fitted.kind == "box"
    np.testing.assert_allclose(fitted.size, truth.size, rtol=0.01)


def test_tiered_shell_finds_every_step():
    tiers = [Tier(axis="y", start=2.0 + 0.9 * k, end=2.9 + 0.9 * k if k < 3 else 6.0, floor_z=0.25 * (k + 1))
             for k in range(4)]
    truth = RoomShell(kind="tiered", size=(6.0, 6.0, 3.5), tiers=tiers)
    fitted = fit_shell(room_cloud(truth, spacing_m=0.04, floaters=5000, seed=2)).shell
    assert fitted.kind == "tiered" and len(fitted.tiers) == 4
    for found, true in zip(fitted.tiers, tiers):
        assert found.floor_z == pytest.approx(true.floor_z, abs=0.01)
        assert found.start == pytest.approx(true.start, abs=0.05)
    np.testing.assert_allclose(fitted.size, truth.size, rtol=0.01)


def _vent(centre, size, seed):
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-0.5, 0.5, size=(3000, 2)) * size + centre
    return Fragment(np.column_stack([xy, np.full(len(xy), 2.9)]), np.zeros((len(xy), 3), np.uint8), [seed])


def test_vents_become_rectangles_with_the_documented_kind_rule():
    fragments = [_vent((1.0, 1.0), (0.6, 0.6), 0), _vent((3.0, 2.0), (0.3, 0.6), 1), _vent((4.0, 5.0), (0.6, 0.3), 2)]
    patches, dropped = fit_vents(fragments, ceiling_z=2.9, room_xy=(5.0, 6.0))
    assert dropped == 0
    kinds = {round(p.centre[0]): p.kind for p in patches}
    assert kinds == {1: "supply", 3: "exhaust", 4: "exhaust"}
    for patch, (centre, size) in zip(sorted(patches, key=lambda p: p.centre[0]),
                                     [((1, 1), (0.6, 0.6)), ((3, 2), (0.3, 0.6)), ((4, 5), (0.6, 0.3))]):
        np.testing.assert_allclose(patch.centre, centre, atol=0.02)
        np.testing.assert_allclose(patch.size, size, atol=0.02)
    assert vent_kind((0.6, 0.6), 1.5) == "supply" and vent_kind((0.6, 0.6), 1.0 + 1e-9) == "supply"
    assert vent_kind((0.6, 0.39), 1.5) == "exhaust" and vent_kind((0.6, 0.41), 1.5) == "supply"


def test_monitors_avoid_furniture_and_follow_tiers():
    box = RoomShell(size=(6.0, 7.0, 2.9))
    table = Placement("table", (3.0, 3.5, 0.0), 0.0, (1.2, 0.6, 0.75), 0.9)
    [monitor] = default_monitors(box, [table])
    x, y, z = monitor.position
    assert z == pytest.approx(1.1)
    assert not (2.4 - 0.1 < x < 3.6 + 0.1 and 3.2 - 0.1 < y < 3.8 + 0.1)
    assert abs(y - 3.5) < 0.5  # moved only as far as needed
    tiered = RoomShell(kind="tiered", size=(10.0, 9.0, 4.0), tiers=[Tier(axis="y", start=4.0, end=9.0, floor_z=0.5)])
    monitors = default_monitors(tiered, [])
    assert [m.label for m in monitors] == ["front", "middle", "back"]
    assert monitors[0].position[2] == pytest.approx(1.1) and monitors[2].position[2] == pytest.approx(1.6)
