"""The editor page in real headless Chromium (Debian's, SwiftShader WebGL), driven like a person would.

The sequence of issue 14: select a chair by clicking where it is drawn, drag it 0.5 m, rotate it
90 degrees by key, delete another chair, set occupancy to 50 %, place a standing person, undo and
redo, save; then scene.json must differ from the original by exactly those edits, and a second
page saving from the old revision must be told that another tab saved.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from roomflow.core.contracts.scene import Scene
from roomflow.core.occupancy import apply_occupancy

pytestmark = pytest.mark.integration

MOVED, DELETED = "chair-003", "chair-006"
PERSON_AT = (0.5, 3.8)


def hook(page, expression: str):
    return page.evaluate(f"window.__roomflowEditor.{expression}")


def click_item(page, object_id: str, kind: str = "object") -> None:
    position = page.evaluate("([id, kind]) => window.__roomflowEditor.screenPosition(id, kind)", [object_id, kind])
    page.mouse.click(position["x"], position["y"])


def drag_on_floor(page, object_id: str, dx: float, dy: float) -> None:
    """Press on the object where it is drawn and move the mouse so the floor point under it moves (dx, dy) m."""
    start = page.evaluate("(id) => window.__roomflowEditor.screenPosition(id)", object_id)
    floor = page.evaluate("([x, y]) => window.__roomflowEditor.screenToFloor(x, y, 0)", [start["x"], start["y"]])
    end = page.evaluate("([x, y]) => window.__roomflowEditor.floorToScreen(x, y, 0)", [floor["x"] + dx, floor["y"] + dy])
    page.mouse.move(start["x"], start["y"])
    page.mouse.down()
    page.mouse.move(end["x"], end["y"], steps=8)
    page.mouse.up()


@pytest.mark.slow  # two pages in a software-rendered browser: ~40 s on 2 busy cores
def test_qa_and_what_if_edits_then_save(served, chromium, open_editor, scene_dir: Path) -> None:
    original = Scene.model_validate_json((scene_dir / "scene.json").read_bytes())
    page = open_editor(chromium, served.url)
    stale_page = open_editor(chromium, served.url)  # a second tab, still at revision 1 when the first saves

    # the list shows every object, low-confidence first, with counts per category
    listed = page.locator("#object-list li").evaluate_all("items => items.map(i => i.dataset.id)")
    assert sorted(listed) == sorted(o.id for o in original.objects)
    assert listed[0] == "chair-002"  # the one flagged low_confidence
    assert page.locator('#counts [data-category="chair"]').inner_text() == "chair 8"
    assert hook(page, "activeConfiguration") == "furnished"
    assert "person: no instances" in page.locator("#warnings").inner_text()  # what fitting could not deliver

    click_item(page, MOVED)
    assert hook(page, "selected") == {"kind": "object", "id": MOVED}
    drag_on_floor(page, MOVED, 0.5, 0.0)
    page.keyboard.press("r")  # +90 degrees, counter-clockwise seen from above
    click_item(page, DELETED)
    assert hook(page, "selected") == {"kind": "object", "id": DELETED}
    page.keyboard.press("Delete")
    assert DELETED not in hook(page, "objectIds()")

    page.locator("#occupancy").fill("50")
    page.wait_for_function("document.getElementById('occupancy-info').textContent.includes('4 seated on 7 chairs')")

    page.locator('button[data-add="person"]').click()
    target = page.evaluate("([x, y]) => window.__roomflowEditor.floorToScreen(x, y, 0)", list(PERSON_AT))
    page.mouse.click(target["x"], target["y"])
    page.wait_for_function("document.getElementById('occupancy-info').textContent.includes('1 standing')")
    page.keyboard.press("Control+z")
    page.wait_for_function("document.getElementById('occupancy-info').textContent.includes('0 standing')")
    page.keyboard.press("Control+Shift+z")
    page.wait_for_function("document.getElementById('occupancy-info').textContent.includes('1 standing')")

    page.locator("#save").click()
    page.wait_for_function("window.__roomflowEditor.revision === 2 && !window.__roomflowEditor.dirty")
    assert page.errors == []

    saved = Scene.model_validate_json((scene_dir / "scene.json").read_bytes())
    assert sorted(p.name for p in (scene_dir / "scene.history").iterdir()) == ["r000001.json", "r000002.json"]
    before = {o.id: o for o in original.objects}
    after = {o.id: o for o in saved.objects}
    assert set(after) == set(before) - {DELETED}
    for object_id, obj in after.items():
        old = before[object_id]
        if object_id == MOVED:
            dx, dy = (obj.pose.position[k] - old.pose.position[k] for k in range(2))
            assert abs(dx - 0.5) < 0.01 and abs(dy) < 0.01, (dx, dy)
            assert obj.pose.position[2] == pytest.approx(0.0)
            turned = (obj.pose.yaw_deg - old.pose.yaw_deg) % 360
            assert abs(turned - 90) < 1.0, obj.pose.yaw_deg
            assert "edited" in obj.flags
            assert obj.model_dump(exclude={"pose", "flags"}) == old.model_dump(exclude={"pose", "flags"})
        else:
            assert obj == old, object_id
    assert all(DELETED not in c.object_ids for c in saved.configurations)
    without_deleted = [c.model_copy(update={"object_ids": [i for i in c.object_ids if i != DELETED]})
                       for c in original.configurations]
    assert [c.model_dump(exclude={"occupant_ids"}) for c in saved.configurations] == \
        [c.model_dump(exclude={"occupant_ids"}) for c in without_deleted]
    # occupancy: the core placement on the configuration's chairs after the delete (seed 0), nothing else
    expected = apply_occupancy(original.model_copy(update={
        "objects": [o for o in original.objects if o.id != DELETED], "configurations": without_deleted}),
        "furnished", 0.5, seed=0)
    seated = {o.chair_id for o in saved.occupants_in("furnished") if o.posture == "seated"}
    assert seated == {o.chair_id for o in expected.occupants_in("furnished")}
    standing = [o for o in saved.occupants if o.posture == "standing"]
    assert len(standing) == 1 and standing[0].id in saved.configuration("furnished").occupant_ids
    assert standing[0].pose.position[0] == pytest.approx(PERSON_AT[0], abs=0.01)
    assert standing[0].pose.position[1] == pytest.approx(PERSON_AT[1], abs=0.01)
    assert all(not c.occupant_ids for c in saved.configurations if c.name != "furnished")

    # the other tab saves from revision 1: 409, and the page says so and offers reload / overwrite
    click_item(stale_page, "chair-001")
    stale_page.keyboard.press("r")
    stale_page.locator("#save").click()
    banner = stale_page.locator("#banner")
    banner.wait_for(state="visible")
    assert "Another tab saved" in banner.inner_text()
    assert banner.get_by_role("button", name="Reload").is_visible()
    assert banner.get_by_role("button", name="Overwrite").is_visible()
    assert json.loads((scene_dir / "scene.json").read_text()) == saved.model_dump(mode="json")  # nothing written
    banner.get_by_role("button", name="Reload").click()
    stale_page.wait_for_function("window.__roomflowEditor.revision === 2")
    assert hook(stale_page, "objectIds()").count(DELETED) == 0


def test_library_add_table_size_duplicate_and_help(served, chromium, open_editor, scene_dir: Path) -> None:
    page = open_editor(chromium, served.url)
    page.keyboard.press("2")  # add a table at the next floor click
    target = page.evaluate("() => window.__roomflowEditor.floorToScreen(3.4, 3.7, 0)")
    page.mouse.click(target["x"], target["y"])
    selected = hook(page, "selected")
    assert selected["id"].startswith("table-added")
    page.locator("#table-length").fill("1.6")
    page.locator("#table-length").dispatch_event("change")
    page.keyboard.press("Control+d")
    assert hook(page, "selected")["id"].startswith(selected["id"] + "-copy")
    page.keyboard.press("h")
    assert page.locator("#help").is_visible() and "Ctrl+Shift+Z" in page.locator("#help").inner_text()
    page.keyboard.press("Escape")
    for action, name in (("new", "what-if"), ("duplicate", "what-if-2"), ("rename", "half-full")):
        page.locator("#config-name").fill(name)
        page.locator(f"#config-{action}").click()
        assert hook(page, "activeConfiguration") == name
    page.locator('#configurations li[data-name="chairs"] .name').click()  # switch
    assert hook(page, "activeConfiguration") == "chairs"
    page.locator("#config-delete").click()
    click_item(page, "supply-1", "patch")  # a vent: resize it
    assert hook(page, "selected") == {"kind": "patch", "id": "supply-1"}
    page.locator("#vent-width").fill("0.9")
    page.locator("#vent-width").dispatch_event("change")
    page.locator("#vent-flow").fill("210")  # the design flow, L/s, as on the drawings
    page.locator("#vent-flow").dispatch_event("change")
    page.locator('[data-thermal="half-full"]').check()  # this configuration solved with the occupants' heat
    page.keyboard.press("Control+s")
    page.wait_for_function("window.__roomflowEditor.revision === 2")
    saved = Scene.model_validate_json((scene_dir / "scene.json").read_bytes())
    vent = next(p for p in saved.patches if p.id == "supply-1")
    assert vent.size == pytest.approx((0.9, 0.6)) and vent.flow_lps == pytest.approx(210)
    assert saved.configuration("half-full").thermal is True and saved.configuration("what-if").thermal is None
    names = [c.name for c in saved.configurations]
    assert names == ["empty", "chairs+tables", "furnished", "what-if", "half-full"]
    assert saved.configuration("what-if").object_ids == [o.id for o in saved.objects]
    assert saved.configuration("half-full").object_ids == saved.configuration("what-if").object_ids
    table = saved.object(selected["id"])
    assert table.procedural.top_length == pytest.approx(1.6) and table.size[0] == pytest.approx(1.6)
    assert table.pose.position[:2] == pytest.approx((3.4, 3.7), abs=0.01)
    assert selected["id"] in saved.configuration("chairs+tables").object_ids  # joins the layouts with tables
    assert selected["id"] not in saved.configuration("empty").object_ids
    assert saved.object(selected["id"] + "-copy-001").procedural.top_length == pytest.approx(1.6)

    # undo across sessions: revision 1 comes back from the history as an edit, and undo takes it back
    page.wait_for_function("document.querySelectorAll('#history option').length === 2")
    page.locator("#history").select_option("1")
    page.locator("#history-load").click()
    page.wait_for_function("(id) => !window.__roomflowEditor.objectIds().includes(id)", arg=selected["id"])
    assert hook(page, "dirty")
    page.keyboard.press("Control+z")
    assert selected["id"] in hook(page, "objectIds()") and not hook(page, "dirty")

    # another tab saves revision 3 (through the API); this page's save is refused, then Overwrite wins
    import httpx

    with httpx.Client(base_url=f"http://127.0.0.1:{served.port}", headers={"Authorization": f"Bearer {served.token}"}) as api:
        body = api.get("/api/scene").json()
        body["scene"]["name"] = "saved by another tab"
        assert api.put("/api/scene", json=body).json()["revision"] == 3
    click_item(page, "chair-001")
    page.keyboard.press("r")
    page.keyboard.press("Control+s")
    page.locator("#banner").wait_for(state="visible")
    assert "Another tab saved: the scene is at revision 3" in page.locator("#banner").inner_text()
    page.locator("#banner").get_by_role("button", name="Overwrite").click()
    page.wait_for_function("window.__roomflowEditor.revision === 4 && !window.__roomflowEditor.dirty")
    overwritten = Scene.model_validate_json((scene_dir / "scene.json").read_bytes())
    assert overwritten.name != "saved by another tab"
    assert overwritten.object("chair-001").pose.yaw_deg == pytest.approx(180.0)
