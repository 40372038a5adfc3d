// The editor page: loads the scene, templates and cloud from the editor API (token from the URL
// fragment, sent as a Bearer header), wires the viewport, panels and keyboard to the edit model.
import { Viewport } from "./view.js";
import * as M from "./model.js";
import { drawDecay, PALETTE } from "./plot.js";

performance.mark("roomflow:module-start");
const token = new URLSearchParams(location.hash.slice(1)).get("token") || "";
const $ = (id) => document.getElementById(id);
const el = (tag, attrs = {}, ...children) => {
  const node = document.createElement(tag);
  for (const [name, value] of Object.entries(attrs)) {
    if (name.startsWith("on")) node.addEventListener(name.slice(2), value);
    else if (name === "class") node.className = value;
    else if (value !== undefined && value !== null && value !== false) node.setAttribute(name, value === true ? "" : value);
  }
  for (const child of children.flat()) if (child !== null && child !== undefined) node.append(child);
  return node;
};
const fmt = (value, digits = 1) => (value === null || value === undefined ? "–" : Number(value).toFixed(digits));
const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

async function api(method, path, body) {
  const headers = { Authorization: `Bearer ${token}` };
  if (body !== undefined) headers["Content-Type"] = "application/json";
  return fetch(path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
}

// the requests start before anything else runs (WebGL start-up in a software renderer takes a while)
// the cloud comes in two levels of detail: a coarse one drawn at once, then the full one (<= 2 M points)
const PREVIEW_POINTS = 250_000;
const early = token ? { preview: api("GET", `/api/cloud?max_points=${PREVIEW_POINTS}`), scene: api("GET", "/api/scene"),
  assets: api("GET", "/api/assets") } : null;

const app = {
  state: null, active: null, selected: null, adding: null, drag: null, templates: {},
  results: {}, jobs: {}, firstFrameMs: null, cloudFrameMs: null, fullCloudFrameMs: null, cloudPoints: 0, cloudPending: false,
  ready: false,
};

const viewport = new Viewport($("canvas"), () => {
  if (app.firstFrameMs === null && app.state) {
    viewport.finish();
    app.firstFrameMs = performance.now();
    performance.mark("roomflow:first-frame");
  }
  if (app.cloudPending) {
    viewport.finish();
    app.cloudPending = false;
    if (app.cloudFrameMs === null) {
      app.cloudFrameMs = performance.now();
      performance.mark("roomflow:cloud-frame");
    }
    app.fullCloudFrameMs = performance.now();
  }
});

performance.mark("roomflow:viewport-ready");

// -- banner and status -----------------------------------------------------------------------
function banner(text, actions = [], error = false) {
  const box = $("banner");
  box.replaceChildren(el("span", {}, text), ...actions.map(([label, run]) => el("button", { onclick: () => { box.hidden = true; run(); } }, label)),
    el("button", { onclick: () => { box.hidden = true; }, title: "dismiss" }, "×"));
  box.classList.toggle("error", error);
  box.hidden = false;
}

function status(text) { $("status").textContent = text; }

// -- drawing ------------------------------------------------------------------------------------
function scene() { return app.state.scene; }

/** The configuration shown first: the one with the most objects and people (the last of equals). */
function richestConfiguration(s) {
  let best = null;
  for (const c of s.configurations) {
    if (!best || c.object_ids.length + c.occupant_ids.length >= best.object_ids.length + best.occupant_ids.length) best = c;
  }
  return best ? best.name : null;
}

function refresh() {
  const s = scene();
  if (app.selected && !M.findItem(s, app.selected)) app.selected = null;
  if (app.active && !s.configurations.some((c) => c.name === app.active)) app.active = s.configurations[0]?.name || null;
  if (!app.active && s.configurations.length) app.active = s.configurations[0].name;
  viewport.drawItems(s, app.active, app.selected);
  renderWarnings();
  renderObjectList();
  renderSelection();
  renderConfigurations();
  renderOccupancy();
  renderToolbar();
}

const CATEGORY_COLOUR = { chair: "#4f7fd1", table: "#a0794f", person: "#e0a882" };

function renderWarnings() {
  const warnings = scene().warnings || [];
  $("warnings").hidden = !warnings.length;
  $("warnings").replaceChildren(el("h2", {}, "Reconstruction warnings"), el("ul", {}, ...warnings.map((w) => el("li", {}, w))));
}

function renderObjectList() {
  const s = scene();
  const low = (o) => (o.flags || []).includes("low_confidence");
  const objects = [...s.objects].sort((a, b) => (low(b) - low(a)) || a.category.localeCompare(b.category) || a.id.localeCompare(b.id));
  const counts = {};
  for (const o of s.objects) counts[o.category] = (counts[o.category] || 0) + 1;
  const config = s.configurations.find((c) => c.name === app.active);
  const people = config ? config.occupant_ids.length : s.occupants.length;
  const chips = [...Object.entries(counts).sort().map(([category, n]) => [category, n]),
    ["supply", s.patches.filter((p) => p.kind === "supply").length], ["exhaust", s.patches.filter((p) => p.kind === "exhaust").length],
    ["monitor", s.monitors.length], ["people", people]];
  const lowCount = s.objects.filter(low).length;
  $("counts").replaceChildren(...chips.map(([name, n]) => el("span", { class: "count", "data-category": name }, `${name} ${n}`)),
    lowCount ? el("span", { class: "count badge", "data-category": "low_confidence" }, `low confidence ${lowCount}`) : null);
  $("object-total").textContent = `(${s.objects.length})`;
  $("object-list").replaceChildren(...objects.map((o) => el("li", {
    class: `${low(o) ? "low" : ""} ${app.selected?.kind === "object" && app.selected.id === o.id ? "selected" : ""}`,
    "data-id": o.id, onclick: () => select({ kind: "object", id: o.id }),
  }, el("span", { class: "swatch", style: `background:${low(o) ? "#ff8a1f" : CATEGORY_COLOUR[o.category] || "#8c8c8c"}` }),
  el("span", {}, o.id), low(o) ? el("span", { class: "badge" }, "low") : null,
  el("span", { class: "fit" }, o.fitness === null || o.fitness === undefined ? o.category : `${o.category} ${o.fitness.toFixed(2)}`))));
}

function numberInput(value, step, onchange, attrs = {}) {
  return el("input", { type: "number", step, value: Number(value).toFixed(3).replace(/\.?0+$/, ""), ...attrs,
    onchange: (event) => { const v = parseFloat(event.target.value); if (Number.isFinite(v)) onchange(v); } });
}

function renderSelection() {
  const box = $("selection");
  const s = scene();
  const key = app.selected;
  const item = M.findItem(s, key);
  if (!item) { box.replaceChildren(el("p", { class: "muted" }, "Click an object to select it; H lists the shortcuts.")); return; }
  const rows = [["id", item.id]];
  const position = M.itemPosition(s, key);
  const edit = (label, fn) => app.state.apply(label, fn);
  if (key.kind === "object") {
    rows.push(["category", item.category], ["geometry", item.procedural ? "procedural table" : item.template_id]);
    rows.push(["fitness", item.fitness === null || item.fitness === undefined ? "–" : item.fitness.toFixed(3)]);
    rows.push(["flags", (item.flags || []).join(", ") || "–"]);
  } else if (key.kind === "occupant") {
    rows.push(["posture", item.posture], ["on", item.chair_id || "the floor"]);
  } else if (key.kind === "patch") {
    rows.push(["kind", el("select", { onchange: (e) => edit("vent kind", (sc) => { M.findItem(sc, key).kind = e.target.value; }) },
      ...["supply", "exhaust"].map((k) => el("option", { value: k, selected: k === item.kind }, k)))]);
  }
  const movable = key.kind !== "occupant" || item.pose;
  if (position && movable) {
    rows.push(["x, y (m)", el("span", {}, numberInput(position[0], 0.01, (v) => edit("move", (sc) => M.moveItem(sc, key, v, position[1]))),
      " ", numberInput(position[1], 0.01, (v) => edit("move", (sc) => M.moveItem(sc, key, position[0], v))))]);
    rows.push(["z (m)", Number(position[2]).toFixed(3)]);
  }
  if (item.pose && movable) {
    rows.push(["yaw (°)", numberInput(item.pose.yaw_deg || 0, 1, (v) => edit("rotate", (sc) => M.setYaw(sc, key, v)), { id: "yaw-input" })]);
  }
  if (key.kind === "object" && item.category === "table") {
    const p = item.procedural || { top_length: item.size[0], top_width: item.size[1], height: item.size[2] };
    const size = (field) => (v) => edit("table size", (sc) => {
      const t = sc.objects.find((o) => o.id === item.id);
      const q = t.procedural || { top_length: t.size[0], top_width: t.size[1], height: t.size[2] };
      const next = { ...q, [field]: v };
      M.setTableSize(sc, item.id, next.top_length, next.top_width, next.height);
    });
    rows.push(["top (m)", el("span", {}, numberInput(p.top_length, 0.01, size("top_length"), { id: "table-length", min: 0.1 }), " × ",
      numberInput(p.top_width, 0.01, size("top_width"), { id: "table-width", min: 0.1 }))]);
    rows.push(["height (m)", numberInput(p.height, 0.01, size("height"), { id: "table-height", min: 0.1 })]);
  } else if (key.kind === "object") {
    rows.push(["size (m)", item.size.map((v) => v.toFixed(2)).join(" × ")]);
  } else if (key.kind === "patch") {
    rows.push(["size (m)", el("span", {},
      numberInput(item.size[0], 0.05, (v) => edit("vent size", (sc) => M.setPatchSize(sc, item.id, v, item.size[1])), { id: "vent-width", min: 0.05 }),
      " × ", numberInput(item.size[1], 0.05, (v) => edit("vent size", (sc) => M.setPatchSize(sc, item.id, item.size[0], v)), { id: "vent-depth", min: 0.05 }))]);
    rows.push(["flow (L/s)", numberInput(M.patchFlowLps(item), 1, (v) => edit("vent flow", (sc) => M.setPatchFlow(sc, item.id, v)),
      { id: "vent-flow", min: 1 })]);
  }
  const config = s.configurations.find((c) => c.name === app.active);
  if (config && (key.kind === "object" || key.kind === "occupant")) {
    const list = key.kind === "object" ? config.object_ids : config.occupant_ids;
    rows.push([`in ${config.name}`, el("input", { type: "checkbox", checked: list.includes(item.id),
      onchange: () => edit("configuration membership", (sc) => M.toggleMembership(sc, key, app.active)) })]);
  }
  const buttons = [el("button", { onclick: () => removeSelected() }, "Delete")];
  if (key.kind === "object") buttons.push(el("button", { onclick: () => duplicateSelected() }, "Duplicate"));
  if (key.kind === "object" && (item.flags || []).includes("low_confidence")) {
    buttons.push(el("button", { onclick: () => edit("accept", (sc) => M.acceptItem(sc, key)) }, "Accept"));
  }
  if (key.kind === "object") buttons.push(el("button", { onclick: () => edit("snap to floor", (sc) => M.snapToFloor(sc, key)) }, "Snap to floor"));
  box.replaceChildren(el("table", {}, ...rows.map(([name, value]) => el("tr", {}, el("td", {}, name), el("td", {}, value)))),
    el("div", { class: "row" }, ...buttons));
}

function renderConfigurations() {
  const s = scene();
  $("configurations").replaceChildren(...s.configurations.map((c) => {
    const job = app.jobs[c.name];
    const running = job && (job.state === "queued" || job.state === "running");
    return el("li", { class: c.name === app.active ? "active" : "", "data-name": c.name },
      el("input", { type: "radio", name: "active-config", checked: c.name === app.active, onchange: () => switchTo(c.name) }),
      el("span", { class: "name", onclick: () => switchTo(c.name) }, c.name),
      el("span", { class: "info" }, `${c.object_ids.length} obj · ${c.occupant_ids.length} people`),
      el("label", { class: "info", title: "solve this configuration with the occupants' heat (buoyant flow)" },
        el("input", { type: "checkbox", "data-thermal": c.name, checked: c.thermal === true,
          onchange: (event) => app.state.apply(`thermal ${c.name}`, (sc) => M.setThermal(sc, c.name, event.target.checked ? true : null)) }), " thermal"),
      running ? el("progress", { max: 1, value: job.progress, title: job.message }) : null,
      job && job.state === "failed" ? el("span", { class: "badge", title: job.error }, "failed") : null,
      el("button", { class: "sim", disabled: running, onclick: () => simulate(c.name), "data-simulate": c.name },
        running ? `${Math.round(100 * job.progress)} %` : "Simulate"));
  }));
  if (!s.configurations.length) $("configurations").replaceChildren(el("li", { class: "muted" }, "No configurations: type a name and press New."));
}

function chairsIn(s, name) {
  const config = s.configurations.find((c) => c.name === name);
  if (!config) return [];
  const ids = new Set(config.object_ids);
  return s.objects.filter((o) => o.category === "chair" && ids.has(o.id));
}

function renderOccupancy() {
  const s = scene();
  const config = s.configurations.find((c) => c.name === app.active);
  const slider = $("occupancy");
  slider.disabled = !config;
  if (!config) { $("occupancy-info").textContent = ""; return; }
  const chairs = chairsIn(s, app.active);
  const seated = s.occupants.filter((o) => o.posture === "seated" && config.occupant_ids.includes(o.id)).length;
  const standing = s.occupants.filter((o) => o.posture === "standing" && config.occupant_ids.includes(o.id)).length;
  const recorded = s.metadata?.occupancy?.[app.active];
  if (document.activeElement !== slider) {
    slider.value = String(Math.round(100 * (recorded ? recorded.share : chairs.length ? seated / chairs.length : 0)));
    if (recorded && document.activeElement !== $("seed")) $("seed").value = String(recorded.seed);
  }
  $("occupancy-value").textContent = `${slider.value} %`;
  $("occupancy-info").textContent = `${app.active}: ${seated} seated on ${chairs.length} chairs, ${standing} standing`;
}

function renderToolbar() {
  const dirty = app.state.dirty;
  $("save").classList.toggle("dirty", dirty);
  $("save").textContent = dirty ? "Save*" : "Save";
  $("revision").textContent = `revision ${app.state.revision}`;
  $("undo").disabled = !app.state.undoStack.length;
  $("redo").disabled = !app.state.redoStack.length;
  $("scene-name").textContent = scene().name || "";
  for (const button of document.querySelectorAll("button.add")) button.classList.toggle("active", button.dataset.add === app.adding);
  $("mode-hint").hidden = !app.adding;
  $("mode-hint").textContent = app.adding ? `Click on the floor to place a ${app.adding === "vent" ? "supply vent (on the ceiling above)" : app.adding === "person" ? "standing person" : app.adding}; Esc cancels` : "";
}

function renderResults() {
  const rows = Object.entries(app.results);
  $("results").tBodies[0].replaceChildren(...rows.map(([name, r]) => el("tr", { "data-configuration": name },
    el("td", {}, name), el("td", {}, fmt(r.row.t50_s)), el("td", {}, fmt(r.row.t90_s)), el("td", {}, fmt(r.row.mean_age_s)),
    el("td", {}, fmt(r.row.air_changes_per_hour, 2)), el("td", {}, fmt(r.row.air_change_efficiency, 2)))));
  drawDecay($("decay"), rows.map(([name, r], k) => ({ name, colour: PALETTE[k % PALETTE.length], ...r.curve })));
}

// -- actions ------------------------------------------------------------------------------------
function select(key) {
  app.selected = key;
  refresh();
}

function switchTo(name) {
  app.active = name;
  refresh();
}

function removeSelected() {
  if (!app.selected) return;
  const key = app.selected;
  app.state.apply(`delete ${key.id}`, (s) => M.deleteItem(s, key));
  app.selected = null;
  refresh();
}

function duplicateSelected() {
  if (!app.selected) return;
  const key = app.state.apply("duplicate", (s) => M.duplicateItem(s, app.selected, app.active));
  if (key) select(key);
}

function rotateSelected(delta) {
  if (!app.selected) return;
  app.state.apply(`rotate ${delta}°`, (s) => M.rotateItem(s, app.selected, delta));
}

function nudgeSelected(dx, dy) {
  if (!app.selected) return;
  const position = M.itemPosition(scene(), app.selected);
  if (position) app.state.apply("nudge", (s) => M.moveItem(s, app.selected, position[0] + dx, position[1] + dy));
}

function startAdding(what) {
  app.adding = app.adding === what ? null : what;
  renderToolbar();
}

async function save(baseRevision) {
  const revision = baseRevision ?? app.state.revision;
  status("saving…");
  const response = await api("PUT", "/api/scene", { revision, scene: scene() });
  const body = await response.json().catch(() => ({}));
  if (response.status === 409) {
    status("not saved");
    banner(`Another tab saved: the scene is at revision ${body.current_revision}, your edits started from revision ${app.state.revision}.`,
      [["Reload", reload], ["Overwrite", () => save(body.current_revision)]]);
    return;
  }
  if (!response.ok) {
    status("not saved");
    banner(`Not saved: ${body.detail || response.statusText}`, [], true);
    return;
  }
  app.state.markSaved(body.revision);
  status(`saved revision ${body.revision}`);
  loadHistory();
}

async function reload() {
  const response = await api("GET", "/api/scene");
  const body = await response.json();
  app.state.reset(body.scene, body.revision, "reload");
  status(`reloaded revision ${body.revision}`);
  loadHistory();
}

async function loadHistory() {
  const response = await api("GET", "/api/history");
  if (!response.ok) return;
  const { revisions } = await response.json();
  $("history").replaceChildren(...revisions.slice().reverse().map((r) => el("option", { value: r.revision },
    `r${r.revision} · ${r.saved_at.slice(0, 19).replace("T", " ")} · ${r.objects} obj`)));
}

async function loadRevision() {
  const revision = $("history").value;
  if (!revision) return;
  const response = await api("GET", `/api/history/${revision}`);
  if (!response.ok) return;
  const body = await response.json();
  app.state.apply(`load revision ${revision}`, (s) => { for (const name of Object.keys(body.scene)) s[name] = body.scene[name]; });
  status(`revision ${revision} loaded (undo to go back; Save to keep it)`);
}

let occupancyRequest = 0;
async function applyOccupancy() {
  if (!app.active) return;
  const share = Number($("occupancy").value) / 100;
  const seed = Math.max(0, Math.floor(Number($("seed").value) || 0));
  const ticket = ++occupancyRequest;
  const response = await api("POST", "/api/occupancy", { configuration: app.active, share, seed, scene: scene() });
  const body = await response.json();
  if (ticket !== occupancyRequest) return;
  if (!response.ok) { banner(`Occupancy: ${body.detail}`, [], true); return; }
  app.state.apply(`occupancy ${Math.round(share * 100)} %`, (s) => { for (const name of Object.keys(body.scene)) s[name] = body.scene[name]; });
  status(`${body.seated.length} of ${body.chairs} chairs seated in ${app.active}`);
}

async function simulate(name) {
  const response = await api("POST", "/api/simulate", { configuration: name, scene: scene() });
  let job = await response.json();
  if (!response.ok) { banner(`Simulate ${name}: ${job.detail}`, [], true); return; }
  app.jobs[name] = job;
  renderConfigurations();
  while (job.state === "queued" || job.state === "running") {
    await sleep(500);
    const poll = await api("GET", `/api/jobs/${job.id}`);
    job = await poll.json();
    app.jobs[name] = job;
    renderConfigurations();
    status(`${name}: ${job.message}`);
  }
  if (job.state === "done") {
    app.results[name] = { row: job.row, curve: job.curve };
    renderResults();
    status(`${name} simulated${job.cached ? " (from the cache)" : ""}`);
  } else {
    banner(`Simulate ${name} failed: ${job.error}`, [], true);
  }
  renderConfigurations();
}

/** On opening: the rows and curves of the configurations `roomflow run` (or an earlier Simulate) already
 * solved, answered from the stage cache (cached_only: nothing is meshed or solved for this). */
async function showCachedResults(names) {
  let shown = 0;
  for (const name of names) {
    const response = await api("POST", "/api/simulate", { configuration: name, cached_only: true });
    if (!response.ok) continue;
    let job = await response.json();
    while (job.state === "queued" || job.state === "running") {
      await sleep(300);
      job = await (await api("GET", `/api/jobs/${job.id}`)).json();
    }
    if (job.state === "done" && !app.results[name]) {
      app.results[name] = { row: job.row, curve: job.curve };
      shown += 1;
      renderResults();
    }
  }
  if (shown) status(`results of ${shown} configuration${shown > 1 ? "s" : ""} the run solved, from the cache`);
}

function configurationAction(kind) {
  const name = $("config-name").value.trim();
  const s = scene();
  const needsName = kind !== "delete";
  if (needsName && !M.CONFIG_NAME.test(name)) { banner("A configuration name is letters, digits and _ . + - only.", [], true); return; }
  if (needsName && s.configurations.some((c) => c.name === name)) { banner(`There is a configuration ${name} already.`, [], true); return; }
  if (kind !== "new" && !app.active) return;
  const active = app.active;
  if (kind === "new") app.state.apply(`new configuration ${name}`, (sc) => M.newConfiguration(sc, name));
  if (kind === "duplicate") app.state.apply(`duplicate ${active}`, (sc) => M.duplicateConfiguration(sc, active, name));
  if (kind === "rename") {
    app.state.apply(`rename ${active}`, (sc) => M.renameConfiguration(sc, active, name));
    if (app.results[active]) { app.results[name] = app.results[active]; delete app.results[active]; renderResults(); }
  }
  if (kind === "delete") app.state.apply(`delete ${active}`, (sc) => M.deleteConfiguration(sc, active));
  if (kind !== "delete") app.active = name;
  $("config-name").value = "";
  refresh();
}

// -- pointer ------------------------------------------------------------------------------------
const canvas = $("canvas");
const CLICK_PX = 4;

function floorHeightOf(key) {
  const s = scene();
  const position = M.itemPosition(s, key);
  if (key.kind === "patch") return s.shell.size[2];
  return position ? position[2] : 0;
}

$("viewport").addEventListener("pointerdown", (event) => {
  if (event.button !== 0 || !app.state) return;
  const s = scene();
  if (app.adding) {
    const point = viewport.floorUnder(s.shell, event.clientX, event.clientY);
    event.stopPropagation();
    if (point) {
      const what = app.adding;
      const key = app.state.apply(`add ${what}`, (sc) => M.addItem(sc, what, point.x, point.y, app.active, app.templates));
      app.adding = null;
      if (key) select(key);
    }
    return;
  }
  const hit = viewport.pick(event.clientX, event.clientY);
  const start = { x: event.clientX, y: event.clientY };
  if (hit && hit.handle === "rotate" && app.selected) {
    const position = M.itemPosition(s, app.selected);
    const p0 = viewport.floorPoint(event.clientX, event.clientY, position[2]);
    const item = M.findItem(s, app.selected);
    app.drag = { mode: "rotate", key: app.selected, start, centre: position, angle0: Math.atan2(p0.y - position[1], p0.x - position[0]),
      yaw0: item.pose.yaw_deg || 0, pose: JSON.parse(JSON.stringify(item.pose)) };
  } else if (hit && hit.key) {
    if (!app.selected || app.selected.kind !== hit.key.kind || app.selected.id !== hit.key.id) select(hit.key);
    const height = floorHeightOf(hit.key);
    const p0 = viewport.floorPoint(event.clientX, event.clientY, height);
    const position = M.itemPosition(scene(), hit.key);
    const item = M.findItem(scene(), hit.key);
    const movable = hit.key.kind !== "occupant" || item.pose;
    app.drag = p0 && movable ? { mode: "move", key: hit.key, start, height, p0, origin: position,
      pose: { position: [...position], yaw_deg: item.pose?.yaw_deg || 0, matrix: null } } : { mode: "click", start };
  } else {
    app.drag = { mode: "empty", start };
    return; // let the orbit controls have it
  }
  viewport.controls.enabled = false;
  canvas.setPointerCapture(event.pointerId);
  event.stopPropagation();
}, { capture: true });

canvas.addEventListener("pointermove", (event) => {
  const drag = app.drag;
  if (!drag || (drag.mode !== "move" && drag.mode !== "rotate")) return;
  if (Math.hypot(event.clientX - drag.start.x, event.clientY - drag.start.y) >= CLICK_PX) drag.moved = true;
  if (!drag.moved) return;
  if (drag.mode === "move") {
    const p = viewport.floorPoint(event.clientX, event.clientY, drag.height);
    if (!p) return;
    const x = drag.origin[0] + (p.x - drag.p0.x), y = drag.origin[1] + (p.y - drag.p0.y);
    drag.target = [x, y];
    const z = drag.key.kind === "patch" || drag.key.kind === "monitor" ? drag.origin[2] : M.floorHeightAt(scene().shell, x, y);
    viewport.previewPose(drag.key, { ...drag.pose, position: [x, y, z] });
  } else {
    const p = viewport.floorPoint(event.clientX, event.clientY, drag.centre[2]);
    if (!p) return;
    let yaw = drag.yaw0 + ((Math.atan2(p.y - drag.centre[1], p.x - drag.centre[0]) - drag.angle0) * 180) / Math.PI;
    if (event.shiftKey) yaw = Math.round(yaw / 15) * 15;
    drag.yaw = yaw;
    viewport.previewPose(drag.key, { ...drag.pose, yaw_deg: yaw });
  }
});

function endDrag(event) {
  const drag = app.drag;
  app.drag = null;
  viewport.controls.enabled = true;
  if (!drag) return;
  if (drag.mode === "empty") {
    if (Math.hypot(event.clientX - drag.start.x, event.clientY - drag.start.y) < CLICK_PX && app.selected) select(null);
    return;
  }
  if (drag.mode === "move" && drag.moved && drag.target) {
    app.state.apply(`move ${drag.key.id}`, (s) => M.moveItem(s, drag.key, drag.target[0], drag.target[1]));
  } else if (drag.mode === "rotate" && drag.moved && drag.yaw !== undefined) {
    app.state.apply(`rotate ${drag.key.id}`, (s) => M.setYaw(s, drag.key, drag.yaw));
  } else {
    refresh();
  }
}
canvas.addEventListener("pointerup", endDrag);
canvas.addEventListener("pointercancel", endDrag);
canvas.addEventListener("contextmenu", (event) => event.preventDefault());

// -- keyboard -----------------------------------------------------------------------------------
document.addEventListener("keydown", (event) => {
  if (!app.state) return;
  const typing = ["INPUT", "SELECT", "TEXTAREA"].includes(event.target.tagName) && event.target.type !== "range" && event.target.type !== "checkbox" && event.target.type !== "radio";
  const ctrl = event.ctrlKey || event.metaKey;
  if (event.key === "Escape") { app.adding = null; $("help").hidden = true; if (!typing) select(null); renderToolbar(); return; }
  if (ctrl && event.code === "KeyS") { event.preventDefault(); save(); return; }
  if (typing) return;
  if (ctrl && event.code === "KeyZ") { event.preventDefault(); if (event.shiftKey) app.state.redo(); else app.state.undo(); return; }
  if (ctrl && event.code === "KeyY") { event.preventDefault(); app.state.redo(); return; }
  if (ctrl && event.code === "KeyD") { event.preventDefault(); duplicateSelected(); return; }
  if (ctrl || event.altKey) return;
  const step = event.shiftKey ? 0.1 : 0.01;
  const actions = {
    KeyR: () => rotateSelected(event.shiftKey ? -90 : 90),
    KeyQ: () => rotateSelected(5),
    KeyE: () => rotateSelected(-5),
    Delete: removeSelected,
    Backspace: removeSelected,
    ArrowLeft: () => nudgeSelected(-step, 0), ArrowRight: () => nudgeSelected(step, 0),
    ArrowUp: () => nudgeSelected(0, step), ArrowDown: () => nudgeSelected(0, -step),
    KeyF: () => app.selected && app.state.apply("snap to floor", (s) => M.snapToFloor(s, app.selected)),
    KeyX: () => app.selected && app.state.apply("configuration membership", (s) => M.toggleMembership(s, app.selected, app.active)),
    KeyA: () => app.selected && app.state.apply("accept", (s) => M.acceptItem(s, app.selected)),
    KeyH: () => { $("help").hidden = !$("help").hidden; },
    Slash: () => { $("help").hidden = !$("help").hidden; },
    Digit1: () => startAdding("chair"), Digit2: () => startAdding("table"), Digit3: () => startAdding("vent"),
    Digit4: () => startAdding("monitor"), Digit5: () => startAdding("person"),
  };
  const action = actions[event.code];
  if (action) { event.preventDefault(); action(); }
});

// -- wiring ---------------------------------------------------------------------------------------
$("save").addEventListener("click", () => save());
$("undo").addEventListener("click", () => app.state.undo());
$("redo").addEventListener("click", () => app.state.redo());
for (const button of document.querySelectorAll("button.add")) button.addEventListener("click", () => startAdding(button.dataset.add));
$("help-button").addEventListener("click", () => { $("help").hidden = !$("help").hidden; });
$("help-close").addEventListener("click", () => { $("help").hidden = true; });
$("show-cloud").addEventListener("change", (event) => viewport.setCloudVisible(event.target.checked));
$("show-ceiling").addEventListener("change", (event) => viewport.setCeilingVisible(event.target.checked));
$("point-size").addEventListener("input", (event) => viewport.setPointSize(Number(event.target.value)));
$("config-new").addEventListener("click", () => configurationAction("new"));
$("config-duplicate").addEventListener("click", () => configurationAction("duplicate"));
$("config-rename").addEventListener("click", () => configurationAction("rename"));
$("config-delete").addEventListener("click", () => configurationAction("delete"));
$("occupancy").addEventListener("input", () => { $("occupancy-value").textContent = `${$("occupancy").value} %`; });
$("occupancy").addEventListener("change", applyOccupancy);
$("seed").addEventListener("change", applyOccupancy);
$("history-load").addEventListener("click", loadRevision);
window.addEventListener("beforeunload", (event) => { if (app.state?.dirty) { event.preventDefault(); event.returnValue = ""; } });

// -- the read-only test hook ------------------------------------------------------------------------
window.__roomflowEditor = Object.freeze({
  get ready() { return app.ready; },
  get firstFrameMs() { return app.firstFrameMs; },
  get cloudFrameMs() { return app.cloudFrameMs; },
  get fullCloudFrameMs() { return app.fullCloudFrameMs; },
  get cloudPoints() { return app.cloudPoints; },
  get revision() { return app.state ? app.state.revision : null; },
  get dirty() { return app.state ? app.state.dirty : false; },
  get selected() { return app.selected ? { ...app.selected } : null; },
  get activeConfiguration() { return app.active; },
  get frames() { return viewport.frames; },
  objectIds() { return app.state ? app.state.scene.objects.map((o) => o.id) : []; },
  /** Client (CSS px) position of an item's centre as drawn: kind object | occupant | patch | monitor. */
  screenPosition(id, kind = "object") { return viewport.itemScreenPosition(kind, id); },
  floorToScreen(x, y, z = 0) { return viewport.toScreen(x, y, z); },
  screenToFloor(clientX, clientY, z = 0) { const p = viewport.floorPoint(clientX, clientY, z); return p ? { x: p.x, y: p.y, z: p.z } : null; },
});

// -- start ------------------------------------------------------------------------------------------
async function start() {
  if (!token) { banner("This page needs its token: open the URL that `roomflow edit` printed (…/#token=…).", [], true); return; }
  const [sceneResponse, assetsResponse] = await Promise.all([early.scene, early.assets]);
  if (sceneResponse.status === 401) { banner("The token was refused: open the URL that `roomflow edit` printed for this server.", [], true); return; }
  const { scene: loaded, revision } = await sceneResponse.json();
  const { templates } = await assetsResponse.json();
  performance.mark("roomflow:scene-received");
  viewport.setTemplates(templates);
  app.templates = Object.fromEntries(templates.map((t) => [t.id, t]));
  app.state = new M.EditState(loaded, revision);
  app.state.onChange(() => refresh());
  app.active = richestConfiguration(loaded);
  viewport.drawShell(loaded);
  viewport.frameRoom(loaded.shell);
  refresh();
  performance.mark("roomflow:scene-built");
  renderResults();
  loadHistory();
  showCachedResults(loaded.configurations.map((c) => c.name));
  const preview = await showCloud(early.preview);
  if (preview && preview.total > preview.count) await showCloud(api("GET", "/api/cloud"));
  app.ready = true;
}

/** Draw one level of the cloud: {count, total}, or null when there is none. */
async function showCloud(request) {
  const response = await request;
  if (!response.ok) return null;
  const count = Number(response.headers.get("x-point-count") || 0);
  const total = Number(response.headers.get("x-total-points") || count);
  const buffer = await response.arrayBuffer();
  performance.mark(`roomflow:cloud-received-${count}`);
  app.cloudPoints = count;
  if (count > 1_000_000) $("point-size").value = "1"; // dense clouds: 1 px points draw faster and read as surfaces
  viewport.setCloud(buffer, count, Number($("point-size").value), app.state.scene.shell.size[2]);
  viewport.setCeilingVisible($("show-ceiling").checked);
  app.cloudPending = count > 0;
  status(count ? `cloud: ${count.toLocaleString("en")} of ${total.toLocaleString("en")} points` : "no cloud");
  return { count, total };
}

start().catch((error) => banner(`The editor failed to start: ${error.message}`, [], true));
