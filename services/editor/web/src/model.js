// Edits of the scene document (the JSON of roomflow.core.contracts.scene.Scene) and the undo history.
// Frames: room frame, metres, z up, floor z = 0 under the lowest tier; yaw_deg is CCW about +z seen
// from above. Every edit is a function on a plain scene object; EditState snapshots before it runs.

export const CHAIR_TEMPLATE = "chair-four-leg";
export const MONITOR_HEIGHT_M = 1.1;
const TABLE_DEFAULT = { kind: "table", top_length: 1.2, top_width: 0.6, height: 0.75, top_thickness: 0.03,
  leg_width: 0.05, leg_inset: 0.03 };

/** Floor height (m) under (x, y): the highest tier covering the point, else 0. */
export function floorHeightAt(shell, x, y) {
  let height = 0;
  for (const tier of shell.tiers || []) {
    const c = tier.axis === "x" ? x : y;
    if (tier.start <= c && c < tier.end) height = Math.max(height, tier.floor_z);
  }
  return height;
}

export function normaliseYaw(deg) {
  let yaw = ((deg % 360) + 360) % 360;
  if (yaw > 180) yaw -= 360;
  return Math.round(yaw * 1e6) / 1e6;
}

function round(value, digits = 4) {
  const f = 10 ** digits;
  return Math.round(value * f) / f;
}

export function uniqueId(prefix, taken) {
  const used = new Set(taken);
  for (let k = 1; ; k++) {
    const id = `${prefix}-${String(k).padStart(3, "0")}`;
    if (!used.has(id)) return id;
  }
}

function addFlag(item, flag) {
  item.flags = item.flags || [];
  if (!item.flags.includes(flag)) item.flags.push(flag);
}

/** The things the page can select: {kind, id}. */
export function findItem(scene, key) {
  if (!key) return null;
  const list = { object: scene.objects, occupant: scene.occupants, patch: scene.patches, monitor: scene.monitors }[key.kind];
  return (list || []).find((item) => item.id === key.id) || null;
}

export function itemPosition(scene, key) {
  const item = findItem(scene, key);
  if (!item) return null;
  if (key.kind === "object") return item.pose.position;
  if (key.kind === "occupant") {
    if (item.pose) return item.pose.position;
    const chair = scene.objects.find((o) => o.id === item.chair_id);
    return chair ? chair.pose.position : null;
  }
  if (key.kind === "patch") return [item.centre[0], item.centre[1], scene.shell.size[2]];
  return item.position;
}

function clampInside(scene, x, y) {
  const [lx, ly] = scene.shell.size;
  return [Math.min(Math.max(x, 0), lx), Math.min(Math.max(y, 0), ly)];
}

/** Move an item to (x, y); objects and people snap to the floor of the tier they stand on. */
export function moveItem(scene, key, x, y) {
  const item = findItem(scene, key);
  if (!item) return;
  [x, y] = clampInside(scene, x, y);
  if (key.kind === "object" || (key.kind === "occupant" && item.pose)) {
    item.pose.position = [round(x), round(y), round(floorHeightAt(scene.shell, x, y))];
    item.pose.matrix = null;
    addFlag(item, "edited");
  } else if (key.kind === "patch") {
    const [lx, ly] = scene.shell.size;
    const [w, d] = item.size;
    item.centre = [round(Math.min(Math.max(x, w / 2), lx - w / 2)), round(Math.min(Math.max(y, d / 2), ly - d / 2))];
  } else if (key.kind === "monitor") {
    const height = item.position[2] - floorHeightAt(scene.shell, item.position[0], item.position[1]);
    item.position = [round(x), round(y), round(floorHeightAt(scene.shell, x, y) + height)];
  }
}

export function snapToFloor(scene, key) {
  const item = findItem(scene, key);
  if (!item || !(key.kind === "object" || (key.kind === "occupant" && item.pose))) return;
  const [x, y] = item.pose.position;
  item.pose.position = [x, y, round(floorHeightAt(scene.shell, x, y))];
  addFlag(item, "edited");
}

export function rotateItem(scene, key, deltaDeg) {
  const item = findItem(scene, key);
  if (!item || !(key.kind === "object" || (key.kind === "occupant" && item.pose))) return;
  item.pose.yaw_deg = normaliseYaw((item.pose.yaw_deg || 0) + deltaDeg);
  item.pose.matrix = null;
  addFlag(item, "edited");
}

export function setYaw(scene, key, yawDeg) {
  const item = findItem(scene, key);
  if (!item || !item.pose) return;
  item.pose.yaw_deg = normaliseYaw(yawDeg);
  item.pose.matrix = null;
  addFlag(item, "edited");
}

function removeOccupants(scene, ids) {
  const gone = new Set(ids);
  scene.occupants = scene.occupants.filter((o) => !gone.has(o.id));
  for (const c of scene.configurations) c.occupant_ids = c.occupant_ids.filter((i) => !gone.has(i));
}

/** Delete an item everywhere (a phantom): from the scene and every configuration; its sitters go too. */
export function deleteItem(scene, key) {
  if (key.kind === "object") {
    scene.objects = scene.objects.filter((o) => o.id !== key.id);
    for (const c of scene.configurations) c.object_ids = c.object_ids.filter((i) => i !== key.id);
    removeOccupants(scene, scene.occupants.filter((o) => o.chair_id === key.id).map((o) => o.id));
  } else if (key.kind === "occupant") {
    removeOccupants(scene, [key.id]);
  } else if (key.kind === "patch") {
    scene.patches = scene.patches.filter((p) => p.id !== key.id);
  } else if (key.kind === "monitor") {
    scene.monitors = scene.monitors.filter((m) => m.id !== key.id);
  }
}

/** Configurations a new object of ``category`` joins: those holding one already, and the active one. */
function joinConfigurations(scene, category, active, objectId) {
  const byId = new Map(scene.objects.map((o) => [o.id, o]));
  for (const c of scene.configurations) {
    const holds = c.object_ids.some((i) => byId.get(i)?.category === category);
    if ((holds || c.name === active) && !c.object_ids.includes(objectId)) c.object_ids.push(objectId);
  }
}

export function duplicateItem(scene, key, active) {
  const item = findItem(scene, key);
  if (!item || key.kind !== "object") return null;
  const copy = JSON.parse(JSON.stringify(item));
  copy.id = uniqueId(`${item.id}-copy`, scene.objects.map((o) => o.id));
  const [x, y] = clampInside(scene, item.pose.position[0] + 0.6, item.pose.position[1]);
  copy.pose.position = [round(x), round(y), round(floorHeightAt(scene.shell, x, y))];
  copy.flags = ["added"];
  copy.fitness = null;
  copy.provenance = { source: "editor", instance_id: null, merged_instance_ids: [], note: `duplicate of ${item.id}` };
  scene.objects.push(copy);
  for (const c of scene.configurations) {
    if (c.object_ids.includes(item.id) || c.name === active) c.object_ids.push(copy.id);
  }
  return { kind: "object", id: copy.id };
}

/** Add a library item at floor point (x, y): chair, table, vent, monitor or person (standing). */
export function addItem(scene, what, x, y, active, templates) {
  [x, y] = clampInside(scene, x, y);
  const z = round(floorHeightAt(scene.shell, x, y));
  const provenance = { source: "editor", instance_id: null, merged_instance_ids: [], note: "added in the editor" };
  if (what === "chair") {
    const id = uniqueId("chair-added", scene.objects.map((o) => o.id));
    const size = templates?.[CHAIR_TEMPLATE]?.size || [0.45, 0.45, 0.85];
    scene.objects.push({ id, category: "chair", template_id: CHAIR_TEMPLATE, procedural: null,
      pose: { position: [round(x), round(y), z], yaw_deg: 0, matrix: null }, size: [...size], fitness: null,
      flags: ["added"], provenance });
    joinConfigurations(scene, "chair", active, id);
    return { kind: "object", id };
  }
  if (what === "table") {
    const id = uniqueId("table-added", scene.objects.map((o) => o.id));
    const procedural = { ...TABLE_DEFAULT };
    scene.objects.push({ id, category: "table", template_id: null, procedural,
      pose: { position: [round(x), round(y), z], yaw_deg: 0, matrix: null },
      size: [procedural.top_length, procedural.top_width, procedural.height], fitness: null, flags: ["added"], provenance });
    joinConfigurations(scene, "table", active, id);
    return { kind: "object", id };
  }
  if (what === "vent" || what === "exhaust") {
    const [lx, ly] = scene.shell.size;
    const w = Math.min(0.6, lx), d = Math.min(0.6, ly);
    const kind = what === "vent" ? "supply" : "exhaust";
    const id = uniqueId(kind, scene.patches.map((p) => p.id));
    scene.patches.push({ id, kind, centre: [round(Math.min(Math.max(x, w / 2), lx - w / 2)),
      round(Math.min(Math.max(y, d / 2), ly - d / 2))], size: [w, d], surface: "ceiling",
      velocity: [0, 0, kind === "supply" ? -0.5 : 0], k: 0.015, epsilon: 0.004, concentration: 0, provenance: "manual" });
    return { kind: "patch", id };
  }
  if (what === "monitor") {
    const id = uniqueId("monitor", scene.monitors.map((m) => m.id));
    scene.monitors.push({ id, position: [round(x), round(y), round(z + MONITOR_HEIGHT_M)], label: "added in the editor" });
    return { kind: "monitor", id };
  }
  if (what === "person") {
    const id = uniqueId("standing", scene.occupants.map((o) => o.id));
    scene.occupants.push({ id, posture: "standing", chair_id: null,
      pose: { position: [round(x), round(y), z], yaw_deg: 0, matrix: null }, template_id: null, flags: ["added"] });
    const config = scene.configurations.find((c) => c.name === active);
    if (config) config.occupant_ids.push(id);
    return { kind: "occupant", id };
  }
  return null;
}

/** Set a table's size: procedural parameters (a template table becomes procedural) and its bounding box. */
export function setTableSize(scene, id, length, width, height) {
  const obj = scene.objects.find((o) => o.id === id);
  if (!obj || obj.category !== "table") return;
  const procedural = { ...TABLE_DEFAULT, ...(obj.procedural || {}), top_length: round(length), top_width: round(width),
    height: round(height) };
  obj.procedural = procedural;
  obj.size = [procedural.top_length, procedural.top_width, procedural.height];
  addFlag(obj, "edited");
}

/** Resize a ceiling vent (width along x, depth along y, m), kept on the ceiling. */
export function setPatchSize(scene, id, width, depth) {
  const patch = scene.patches.find((p) => p.id === id);
  if (!patch || !(width > 0 && depth > 0)) return;
  const [lx, ly] = scene.shell.size;
  const w = Math.min(width, lx), d = Math.min(depth, ly);
  patch.size = [round(w), round(d)];
  patch.centre = [round(Math.min(Math.max(patch.centre[0], w / 2), lx - w / 2)),
    round(Math.min(Math.max(patch.centre[1], d / 2), ly - d / 2))];
}

/** The vent's design flow, L/s: its flow_lps, else |velocity_z| x nominal area (as the CFD imposes it). */
export function patchFlowLps(patch) {
  if (patch.flow_lps !== null && patch.flow_lps !== undefined) return patch.flow_lps;
  const vz = patch.velocity ? Math.abs(patch.velocity[2]) : 0;
  return round(vz * patch.size[0] * patch.size[1] * 1000);
}

/** Set a vent's design flow in L/s (> 0); the solver imposes it whatever faces the mesh cuts. */
export function setPatchFlow(scene, id, lps) {
  const patch = scene.patches.find((p) => p.id === id);
  if (!patch || !(lps > 0) || !Number.isFinite(lps)) return;
  patch.flow_lps = round(lps);
}

/** A configuration's flow regime: true buoyant (occupants' heat), false isothermal, null as the run says. */
export function setThermal(scene, name, thermal) {
  const config = scene.configurations.find((c) => c.name === name);
  if (config) config.thermal = thermal;
}

export function acceptItem(scene, key) {
  const item = findItem(scene, key);
  if (!item || key.kind !== "object") return;
  item.flags = (item.flags || []).filter((f) => f !== "low_confidence");
  addFlag(item, "reviewed");
}

export function toggleMembership(scene, key, active) {
  const config = scene.configurations.find((c) => c.name === active);
  if (!config) return;
  const list = key.kind === "object" ? "object_ids" : key.kind === "occupant" ? "occupant_ids" : null;
  if (!list) return;
  const at = config[list].indexOf(key.id);
  if (at >= 0) config[list].splice(at, 1); else config[list].push(key.id);
}

// -- configurations --------------------------------------------------------------------------
export const CONFIG_NAME = /^[A-Za-z0-9_.+-]+$/;

export function newConfiguration(scene, name) {
  scene.configurations.push({ name, object_ids: scene.objects.map((o) => o.id),
    occupant_ids: scene.occupants.map((o) => o.id), description: "created in the editor from the current scene" });
}

export function duplicateConfiguration(scene, from, name) {
  const source = scene.configurations.find((c) => c.name === from);
  if (!source) return;
  scene.configurations.push({ ...JSON.parse(JSON.stringify(source)), name, description: `copy of ${from}` });
  const occupancy = scene.metadata?.occupancy?.[from];
  if (occupancy) scene.metadata.occupancy[name] = { ...occupancy };
}

export function renameConfiguration(scene, from, name) {
  const config = scene.configurations.find((c) => c.name === from);
  if (!config) return;
  config.name = name;
  const occupancy = scene.metadata?.occupancy;
  if (occupancy && occupancy[from]) { occupancy[name] = occupancy[from]; delete occupancy[from]; }
}

export function deleteConfiguration(scene, name) {
  scene.configurations = scene.configurations.filter((c) => c.name !== name);
  if (scene.metadata?.occupancy) delete scene.metadata.occupancy[name];
}

/** Snapshot undo/redo around edits of one scene. */
export class EditState {
  constructor(scene, revision) {
    this.scene = scene;
    this.revision = revision;
    this.savedJson = JSON.stringify(scene);
    this.undoStack = [];
    this.redoStack = [];
    this.listeners = [];
  }

  get dirty() { return JSON.stringify(this.scene) !== this.savedJson; }

  onChange(listener) { this.listeners.push(listener); }

  emit(label) { for (const listener of this.listeners) listener(label); }

  /** Run ``edit(scene)`` as one undoable step (nothing is recorded when it changed nothing). */
  apply(label, edit) {
    const before = JSON.stringify(this.scene);
    const result = edit(this.scene);
    if (JSON.stringify(this.scene) === before) return result;
    this.undoStack.push({ label, scene: before });
    if (this.undoStack.length > 200) this.undoStack.shift();
    this.redoStack = [];
    this.emit(label);
    return result;
  }

  undo() {
    const step = this.undoStack.pop();
    if (!step) return null;
    this.redoStack.push({ label: step.label, scene: JSON.stringify(this.scene) });
    this.scene = JSON.parse(step.scene);
    this.emit(`undo ${step.label}`);
    return step.label;
  }

  redo() {
    const step = this.redoStack.pop();
    if (!step) return null;
    this.undoStack.push({ label: step.label, scene: JSON.stringify(this.scene) });
    this.scene = JSON.parse(step.scene);
    this.emit(`redo ${step.label}`);
    return step.label;
  }

  /** A scene from the server (load, reload, saved): the undo history stays, so undo crosses a reload. */
  reset(scene, revision, label = "loaded") {
    if (this.scene && JSON.stringify(this.scene) !== JSON.stringify(scene)) {
      this.undoStack.push({ label, scene: JSON.stringify(this.scene) });
    }
    this.scene = scene;
    this.revision = revision;
    this.savedJson = JSON.stringify(scene);
    this.emit(label);
  }

  markSaved(revision) {
    this.revision = revision;
    this.savedJson = JSON.stringify(this.scene);
    this.emit("saved");
  }
}
