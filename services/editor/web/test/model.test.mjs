// Unit tests of the page's edit model (node --test; run by services/editor/tests/test_web_model.py).
import assert from "node:assert/strict";
import test from "node:test";
import * as M from "../src/model.js";

function tieredScene() {
  return {
    shell: { kind: "tiered", size: [6, 8, 3], tiers: [{ axis: "y", start: 5, end: 8, floor_z: 0.4 }] },
    patches: [], monitors: [{ id: "m", position: [3, 1, 1.1], label: "" }],
    objects: [
      { id: "c1", category: "chair", template_id: "chair-four-leg", procedural: null,
        pose: { position: [1, 1, 0], yaw_deg: 170, matrix: null }, size: [0.45, 0.45, 0.85], flags: [] },
      { id: "t1", category: "table", template_id: "table-rect", procedural: null,
        pose: { position: [2, 2, 0], yaw_deg: 0, matrix: null }, size: [1.2, 0.6, 0.75], flags: [] },
    ],
    occupants: [{ id: "p1", posture: "seated", chair_id: "c1", pose: null, flags: [] }],
    configurations: [{ name: "chairs", object_ids: ["c1"], occupant_ids: ["p1"] },
      { name: "all", object_ids: ["c1", "t1"], occupant_ids: ["p1"] }, { name: "empty", object_ids: [], occupant_ids: [] }],
    metadata: {},
  };
}

test("a moved object snaps to the floor of the tier under it", () => {
  const scene = tieredScene();
  M.moveItem(scene, { kind: "object", id: "c1" }, 2, 6);
  assert.deepEqual(scene.objects[0].pose.position, [2, 6, 0.4]);
  assert.ok(scene.objects[0].flags.includes("edited"));
  M.moveItem(scene, { kind: "object", id: "c1" }, 2, 4.99);
  assert.equal(scene.objects[0].pose.position[2], 0);
  M.moveItem(scene, { kind: "object", id: "c1" }, -3, 99); // kept inside the room
  assert.deepEqual(scene.objects[0].pose.position, [0, 8, 0]);
});

test("rotation is counter-clockwise and wraps to (-180, 180]", () => {
  const scene = tieredScene();
  M.rotateItem(scene, { kind: "object", id: "c1" }, 90);
  assert.equal(scene.objects[0].pose.yaw_deg, -100);
  M.rotateItem(scene, { kind: "object", id: "c1" }, -80);
  assert.equal(scene.objects[0].pose.yaw_deg, 180);
});

test("deleting a chair removes it and its sitter from every configuration", () => {
  const scene = tieredScene();
  M.deleteItem(scene, { kind: "object", id: "c1" });
  assert.deepEqual(scene.objects.map((o) => o.id), ["t1"]);
  assert.deepEqual(scene.occupants, []);
  for (const c of scene.configurations) assert.ok(!c.object_ids.includes("c1") && !c.occupant_ids.includes("p1"));
});

test("a new chair joins the configurations that hold chairs, and the active one", () => {
  const scene = tieredScene();
  const key = M.addItem(scene, "chair", 4, 7, "empty", {});
  assert.equal(scene.objects.at(-1).pose.position[2], 0.4);
  assert.deepEqual(scene.configurations.filter((c) => c.object_ids.includes(key.id)).map((c) => c.name),
    ["chairs", "all", "empty"]);
  const person = M.addItem(scene, "person", 1, 6, "chairs", {});
  assert.deepEqual(scene.occupants.at(-1).pose.position, [1, 6, 0.4]);
  assert.deepEqual(scene.configurations.filter((c) => c.occupant_ids.includes(person.id)).map((c) => c.name), ["chairs"]);
});

test("a template table gets procedural parameters when resized", () => {
  const scene = tieredScene();
  M.setTableSize(scene, "t1", 1.6, 0.8, 0.72);
  assert.deepEqual(scene.objects[1].size, [1.6, 0.8, 0.72]);
  assert.equal(scene.objects[1].procedural.top_length, 1.6);
});

test("undo and redo restore whole scenes; an edit that changes nothing is not recorded", () => {
  const state = new M.EditState(tieredScene(), 1);
  state.apply("move", (s) => M.moveItem(s, { kind: "object", id: "c1" }, 3, 3));
  state.apply("nothing", () => {});
  assert.equal(state.undoStack.length, 1);
  assert.ok(state.dirty);
  state.undo();
  assert.deepEqual(state.scene.objects[0].pose.position, [1, 1, 0]);
  assert.ok(!state.dirty);
  state.redo();
  assert.deepEqual(state.scene.objects[0].pose.position, [3, 3, 0]);
  state.markSaved(2);
  assert.ok(!state.dirty && state.revision === 2);
});

test("a vent's flow is its flow_lps, else velocity x area; setting it keeps it positive", () => {
  const scene = tieredScene();
  scene.patches.push({ id: "s1", kind: "supply", centre: [1, 1], size: [0.6, 0.5], velocity: [0, 0, -0.5], flow_lps: null });
  assert.equal(M.patchFlowLps(scene.patches[0]), 150);
  M.setPatchFlow(scene, "s1", 120);
  assert.equal(scene.patches[0].flow_lps, 120);
  assert.equal(M.patchFlowLps(scene.patches[0]), 120);
  M.setPatchFlow(scene, "s1", -5);
  M.setPatchFlow(scene, "s1", Number.NaN);
  assert.equal(scene.patches[0].flow_lps, 120);
});

test("a configuration's thermal flag is set and cleared", () => {
  const scene = tieredScene();
  M.setThermal(scene, "chairs", true);
  assert.equal(scene.configurations[0].thermal, true);
  M.setThermal(scene, "chairs", null);
  assert.equal(scene.configurations[0].thermal, null);
});
