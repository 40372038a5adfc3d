"""Campus files and the ASHRAE 62.1-2022 classroom outdoor-air check."""

from __future__ import annotations

import pytest

from roomflow.core.errors import InputError
from roomflow.fleet.ashrae import assess
from roomflow.fleet.campus import load_campus
from roomflow.fleet.report import CampusRow, render_html


def test_classroom_rate_per_person_and_area() -> None:
    # 25 pupils in 60 m2: Vbz = 5 x 25 + 0.6 x 60 = 161 L/s (Ez = 1)
    air = assess(0.161, occupants=25, floor_area_m2=60.0)
    assert air.required_lps == pytest.approx(161.0)
    assert air.ratio == pytest.approx(1.0) and air.meets
    assert air.per_person_lps == pytest.approx(6.44) and air.per_area_lps_m2 == pytest.approx(161 / 60)
    short = assess(0.100, occupants=25, floor_area_m2=60.0)
    assert not short.meets and short.ratio == pytest.approx(100 / 161)


def test_campus_file_errors_are_one_line(tmp_path) -> None:
    path = tmp_path / "campus.yaml"
    path.write_text("fleet: f\nrooms:\n  - {id: A, occupancy: 3, scene: a.json, capture: b.mp4}\n")
    with pytest.raises(InputError, match="exactly one of capture or scene"):
        load_campus(path)
    path.write_text("fleet: f\nrooms:\n  - {id: A, occupancy: 3, scene: a.json}\n  - {id: A, occupancy: 3, scene: b.json}\n")
    with pytest.raises(InputError, match="unique"):
        load_campus(path)
    path.write_text("fleet: f\nrooms:\n  - {id: A, ocupancy: 3, scene: a.json}\n")
    with pytest.raises(InputError, match="ocupancy"):
        load_campus(path)


def test_html_links_each_room_and_states_the_standard() -> None:
    row = CampusRow(room="A<1>", building="A", configuration="empty", run_id="r", occupants=3, floor_area_m2=9,
                    volume_m3=27, supply_lps=10, air_changes_per_hour=1.3, t50_s=100, t90_s=300, mean_age_s=150,
                    air_change_efficiency=0.5, oa_per_person_lps=3.3, oa_per_area_lps_m2=1.1, required_lps=20.4,
                    oa_ratio=0.49, meets_62_1=False, report="rooms/A<1>/report.html", rank=1)
    page = render_html("north", [row], ["B: running"])
    assert 'href="rooms/A&lt;1&gt;/report.html"' in page and "A&lt;1&gt;" in page
    assert "62.1-2022" in page and "Ez = 1" in page and "B: running" in page
