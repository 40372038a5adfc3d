"""Only real stepped floors count as tiers: contiguous, rising to a wall."""

from __future__ import annotations

from roomflow.core.contracts.scene import Tier
from roomflow.fit.shell import ShellSettings, stair_run

SETTINGS = ShellSettings()


def test_isolated_seat_band_and_short_wall_ledge_are_not_tiers() -> None:
    seats = Tier(axis="y", start=5.35, end=5.55, floor_z=0.49)  # a chair row whose floor is hidden
    ledge = Tier(axis="y", start=6.70, end=7.18, floor_z=0.79)  # tables by the wall, 0.48 m deep
    assert stair_run([seats, ledge], 7.18, SETTINGS) == []


def test_staircase_to_the_back_wall_is_kept() -> None:
    steps = [Tier(axis="y", start=4.0 + i, end=5.0 + i, floor_z=0.3 * (i + 1)) for i in range(4)]
    assert stair_run(steps, 8.0, SETTINGS) == steps
    assert stair_run([Tier(axis="y", start=0.0, end=1.5, floor_z=0.3)], 8.0, SETTINGS)  # a platform at the front
