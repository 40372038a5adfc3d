// The 3D viewport: three.js drawing of the cloud, the shell, objects, people, vents and monitors;
// picking, floor-plane raycasts and screen projections. Room frame: metres, z up (camera.up = +z).
import * as THREE from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import { mergeGeometries } from "three/examples/jsm/utils/BufferGeometryUtils.js";
import { floorHeightAt, itemPosition } from "./model.js";

const COLOURS = { chair: 0x4f7fd1, table: 0xa0794f, person: 0xe0a882, other: 0x8c8c8c };
const LOW_CONFIDENCE = 0xff8a1f;
const SELECTED = 0xffe14d;
const SUPPLY = 0x2f8df5;
const EXHAUST = 0xe5484d;
const MONITOR = 0xc23bd6;

function boxGeometry(lo, hi) {
  const geometry = new THREE.BoxGeometry(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
  geometry.translate((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2);
  return geometry;
}

/** A procedural table (object frame): slab top_length x top_width with its top at height, four box legs. */
export function tableGeometry(p) {
  const hx = p.top_length / 2, hy = p.top_width / 2, h = p.height;
  const bottom = h - p.top_thickness;
  const parts = [boxGeometry([-hx, -hy, bottom], [hx, hy, h])];
  const w = p.leg_width, inset = p.leg_inset;
  for (const sx of [-1, 1]) for (const sy of [-1, 1]) {
    const x0 = sx > 0 ? hx - inset - w : -hx + inset;
    const y0 = sy > 0 ? hy - inset - w : -hy + inset;
    parts.push(boxGeometry([x0, y0, 0], [x0 + w, y0 + w, bottom + 0.005]));
  }
  return mergeGeometries(parts.map((g) => g.toNonIndexed()));
}

export class Viewport {
  constructor(canvas, onRender) {
    this.canvas = canvas;
    this.onRender = onRender;
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(1);
    this.renderer.setClearColor(0xdfe4ea);
    this.three = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(50, 1, 0.05, 1000);
    this.camera.up.set(0, 0, 1);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.mouseButtons = { LEFT: THREE.MOUSE.ROTATE, MIDDLE: THREE.MOUSE.DOLLY, RIGHT: THREE.MOUSE.PAN };
    this.controls.addEventListener("change", () => this.requestRender());
    this.three.add(new THREE.HemisphereLight(0xffffff, 0x8a8f99, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.4);
    sun.position.set(-3, -5, 9);
    this.three.add(sun);
    this.groups = {};
    for (const name of ["shell", "items", "cloud", "handles"]) {
      this.groups[name] = new THREE.Group();
      this.three.add(this.groups[name]);
    }
    this.templates = {};
    this.pickables = [];
    this.meshOf = new Map();
    this.raycaster = new THREE.Raycaster();
    this.pending = false;
    this.frames = 0;
    new ResizeObserver(() => this.resize()).observe(canvas.parentElement);
    this.resize();
  }

  resize() {
    const parent = this.canvas.parentElement;
    const width = Math.max(1, parent.clientWidth), height = Math.max(1, parent.clientHeight);
    this.renderer.setSize(width, height, false);
    this.canvas.style.width = `${width}px`;
    this.canvas.style.height = `${height}px`;
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
    this.requestRender();
  }

  requestRender() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => this.renderNow());
  }

  renderNow() {
    this.pending = false;
    this.renderer.render(this.three, this.camera);
    this.frames += 1;
    if (this.onRender) this.onRender(this.frames);
  }

  /** Make the GPU finish the last frame (for first-frame timing). */
  finish() {
    const gl = this.renderer.getContext();
    const pixel = new Uint8Array(4);
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
  }

  setTemplates(list) {
    for (const t of list) {
      const geometry = new THREE.BufferGeometry();
      geometry.setAttribute("position", new THREE.Float32BufferAttribute(t.positions, 3));
      geometry.setIndex(t.indices);
      geometry.computeVertexNormals();
      geometry.computeBoundingBox();
      this.templates[t.id] = { geometry, size: t.size, category: t.category };
    }
  }

  frameRoom(shell) {
    const [lx, ly, h] = shell.size;
    const span = Math.max(lx, ly);
    this.controls.target.set(lx / 2, ly / 2, 0.3);
    this.camera.position.set(lx / 2 - 0.15 * span, ly / 2 - 0.75 * span, h + 0.85 * span);
    this.camera.far = 20 * span + 50;
    this.camera.updateProjectionMatrix();
    this.controls.update();
  }

  // -- the shell ------------------------------------------------------------------------
  drawShell(scene) {
    const group = this.groups.shell;
    group.clear();
    const [lx, ly, h] = scene.shell.size;
    // few shader programs: every surface is Lambert (front faces), every line LineBasic (a software
    // renderer compiles each program on the first frame)
    const floor = new THREE.Mesh(new THREE.PlaneGeometry(lx, ly), new THREE.MeshLambertMaterial({ color: 0xc9ced6 }));
    floor.position.set(lx / 2, ly / 2, 0);
    floor.userData.floor = true;
    group.add(floor);
    for (const tier of scene.shell.tiers || []) {
      const lo = tier.axis === "x" ? [tier.start, 0, 0] : [0, tier.start, 0];
      const hi = tier.axis === "x" ? [tier.end, ly, tier.floor_z] : [lx, tier.end, tier.floor_z];
      const step = new THREE.Mesh(boxGeometry(lo, hi), new THREE.MeshLambertMaterial({ color: 0xb9bfc9 }));
      group.add(step);
    }
    const edges = new THREE.LineSegments(new THREE.EdgesGeometry(new THREE.BoxGeometry(lx, ly, h)),
      new THREE.LineBasicMaterial({ color: 0x4a5568 }));
    edges.position.set(lx / 2, ly / 2, h / 2);
    group.add(edges);
    const lines = [];
    for (let x = 1; x < lx; x += 1) lines.push(x, 0, 0.002, x, ly, 0.002);
    for (let y = 1; y < ly; y += 1) lines.push(0, y, 0.002, lx, y, 0.002);
    const grid = new THREE.BufferGeometry();
    grid.setAttribute("position", new THREE.Float32BufferAttribute(lines, 3));
    group.add(new THREE.LineSegments(grid, new THREE.LineBasicMaterial({ color: 0xa7afb9 })));
    this.requestRender();
  }

  // -- the cloud --------------------------------------------------------------------------
  setCloud(buffer, count, pointSize, ceilingHeight) {
    for (const old of this.groups.cloud.children) { old.geometry.dispose(); old.material.dispose(); }
    this.groups.cloud.clear();
    if (!count) return;
    const positions = new Float32Array(buffer, 0, count * 3);
    const colours = new Uint8Array(buffer, count * 12, count * 3);
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute("position", new THREE.BufferAttribute(positions, 3));
    geometry.setAttribute("color", new THREE.BufferAttribute(colours, 3, true));
    this.cloudMaterial = new THREE.PointsMaterial({ size: pointSize, sizeAttenuation: false, vertexColors: true });
    // the ceiling's points hide the room from above: cut them away unless asked for
    this.ceilingCut = new THREE.Plane(new THREE.Vector3(0, 0, -1), ceilingHeight - 0.15);
    const points = new THREE.Points(geometry, this.cloudMaterial);
    points.frustumCulled = false;
    this.groups.cloud.add(points);
    this.requestRender();
  }

  setCeilingVisible(visible) {
    if (!this.cloudMaterial) return;
    this.renderer.localClippingEnabled = !visible;
    this.cloudMaterial.clippingPlanes = visible ? [] : [this.ceilingCut];
    this.cloudMaterial.needsUpdate = true;
    this.requestRender();
  }

  setCloudVisible(visible) { this.groups.cloud.visible = visible; this.requestRender(); }

  setPointSize(size) { if (this.cloudMaterial) { this.cloudMaterial.size = size; this.requestRender(); } }

  // -- items ------------------------------------------------------------------------------
  objectGeometry(obj) {
    if (obj.procedural) return { geometry: tableGeometry(obj.procedural), scale: [1, 1, 1], own: true };
    const template = this.templates[obj.template_id];
    if (!template) return { geometry: boxGeometry([-obj.size[0] / 2, -obj.size[1] / 2, 0], [obj.size[0] / 2, obj.size[1] / 2, obj.size[2]]), scale: [1, 1, 1], own: true };
    return { geometry: template.geometry, scale: obj.size.map((s, k) => s / template.size[k]), own: false };
  }

  placeMesh(mesh, pose) {
    if (pose.matrix) {
      const m = new THREE.Matrix4();
      m.set(...pose.matrix.flat());
      mesh.matrixAutoUpdate = false;
      mesh.matrix.copy(m).multiply(new THREE.Matrix4().makeScale(...mesh.userData.scale));
      mesh.matrixWorldNeedsUpdate = true;
      return;
    }
    mesh.matrixAutoUpdate = true;
    mesh.position.set(...pose.position);
    mesh.rotation.set(0, 0, THREE.MathUtils.degToRad(pose.yaw_deg || 0));
    mesh.scale.set(...mesh.userData.scale);
  }

  /** Redraw every item of the scene; ``active`` = the configuration shown (others ghosted). */
  drawItems(scene, active, selected) {
    const group = this.groups.items;
    for (const child of group.children) {
      if (child.userData.ownGeometry) child.geometry.dispose();
      child.material.dispose();
    }
    group.clear();
    this.pickables = [];
    this.meshOf = new Map();
    const config = scene.configurations.find((c) => c.name === active);
    const inConfig = config ? new Set(config.object_ids) : null;
    const peopleIn = config ? new Set(config.occupant_ids) : null;
    const isSelected = (kind, id) => selected && selected.kind === kind && selected.id === id;
    for (const obj of scene.objects) {
      const { geometry, scale, own } = this.objectGeometry(obj);
      const low = (obj.flags || []).includes("low_confidence");
      const ghost = inConfig && !inConfig.has(obj.id);
      const colour = isSelected("object", obj.id) ? SELECTED : low ? LOW_CONFIDENCE : (COLOURS[obj.category] || COLOURS.other);
      const material = new THREE.MeshLambertMaterial({ color: colour, transparent: ghost, opacity: ghost ? 0.25 : 1,
        emissive: low || isSelected("object", obj.id) ? colour : 0x000000, emissiveIntensity: 0.25 });
      const mesh = new THREE.Mesh(geometry, material);
      mesh.userData = { key: { kind: "object", id: obj.id }, scale, ownGeometry: own };
      this.placeMesh(mesh, obj.pose);
      group.add(mesh);
      this.pickables.push(mesh);
      this.meshOf.set(`object:${obj.id}`, mesh);
    }
    const chairs = new Map(scene.objects.map((o) => [o.id, o]));
    for (const person of scene.occupants) {
      if (peopleIn && !peopleIn.has(person.id)) continue;
      const templateId = person.template_id || (person.posture === "seated" ? "mannequin-seated" : "mannequin-standing");
      const template = this.templates[templateId];
      const pose = person.pose || chairs.get(person.chair_id)?.pose;
      if (!template || !pose) continue;
      const colour = isSelected("occupant", person.id) ? SELECTED : COLOURS.person;
      const mesh = new THREE.Mesh(template.geometry, new THREE.MeshLambertMaterial({ color: colour }));
      mesh.userData = { key: { kind: "occupant", id: person.id }, scale: [1, 1, 1] };
      this.placeMesh(mesh, pose);
      group.add(mesh);
      this.pickables.push(mesh);
      this.meshOf.set(`occupant:${person.id}`, mesh);
    }
    const h = scene.shell.size[2];
    for (const patch of scene.patches) {
      const colour = isSelected("patch", patch.id) ? SELECTED : patch.kind === "supply" ? SUPPLY : EXHAUST;
      const mesh = new THREE.Mesh(new THREE.BoxGeometry(patch.size[0], patch.size[1], 0.02),
        new THREE.MeshLambertMaterial({ color: colour, emissive: colour, emissiveIntensity: 0.6 }));
      mesh.position.set(patch.centre[0], patch.centre[1], h - 0.01);
      mesh.userData = { key: { kind: "patch", id: patch.id }, scale: [1, 1, 1], ownGeometry: true };
      group.add(mesh);
      this.pickables.push(mesh);
      this.meshOf.set(`patch:${patch.id}`, mesh);
    }
    for (const monitor of scene.monitors) {
      const colour = isSelected("monitor", monitor.id) ? SELECTED : MONITOR;
      const mesh = new THREE.Mesh(new THREE.SphereGeometry(0.06, 16, 12), new THREE.MeshLambertMaterial({ color: colour,
        emissive: colour, emissiveIntensity: 0.4 }));
      mesh.position.set(...monitor.position);
      mesh.userData = { key: { kind: "monitor", id: monitor.id }, scale: [1, 1, 1], ownGeometry: true };
      group.add(mesh);
      this.pickables.push(mesh);
      this.meshOf.set(`monitor:${monitor.id}`, mesh);
    }
    this.drawHandle(scene, selected);
    this.requestRender();
  }

  /** The rotate ring around the selected object or standing person (drag it to turn about z). */
  drawHandle(scene, selected) {
    const group = this.groups.handles;
    group.clear();
    this.ring = null;
    if (!selected || !(selected.kind === "object" || selected.kind === "occupant")) return;
    const mesh = this.meshOf.get(`${selected.kind}:${selected.id}`);
    const position = itemPosition(scene, selected);
    if (!mesh || !position) return;
    if (selected.kind === "occupant" && !scene.occupants.find((o) => o.id === selected.id)?.pose) return;
    const box = new THREE.Box3().setFromObject(mesh);
    const radius = 0.55 * Math.hypot(box.max.x - box.min.x, box.max.y - box.min.y) + 0.08;
    const ring = new THREE.Mesh(new THREE.TorusGeometry(radius, 0.025, 8, 64),
      new THREE.MeshLambertMaterial({ color: SELECTED, emissive: SELECTED, emissiveIntensity: 0.6 }));
    ring.position.set(position[0], position[1], position[2] + 0.03);
    ring.userData = { handle: "rotate", radius };
    group.add(ring);
    this.ring = ring;
  }

  /** Move a drawn item without a full redraw (during a drag). */
  previewPose(key, pose) {
    const mesh = this.meshOf.get(`${key.kind}:${key.id}`);
    if (!mesh) return;
    if (key.kind === "patch") { mesh.position.x = pose.position[0]; mesh.position.y = pose.position[1]; }
    else if (key.kind === "monitor") mesh.position.set(...pose.position);
    else this.placeMesh(mesh, pose);
    if (this.ring && key.kind !== "patch" && key.kind !== "monitor") {
      this.ring.position.set(pose.position[0], pose.position[1], pose.position[2] + 0.03);
    }
    this.requestRender();
  }

  // -- picking and projections --------------------------------------------------------------
  ndc(clientX, clientY) {
    const rect = this.canvas.getBoundingClientRect();
    return new THREE.Vector2(((clientX - rect.left) / rect.width) * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
  }

  /** The nearest item or handle under a client point: {key} | {handle} | null. */
  pick(clientX, clientY) {
    this.raycaster.setFromCamera(this.ndc(clientX, clientY), this.camera);
    if (this.ring) {
      const hit = this.raycaster.intersectObject(this.ring, false);
      if (hit.length) return { handle: "rotate" };
    }
    const hits = this.raycaster.intersectObjects(this.pickables, false);
    return hits.length ? { key: hits[0].object.userData.key, point: hits[0].point } : null;
  }

  /** Where the ray under a client point meets the horizontal plane z = ``height`` (null when parallel/behind). */
  floorPoint(clientX, clientY, height = 0) {
    this.raycaster.setFromCamera(this.ndc(clientX, clientY), this.camera);
    const plane = new THREE.Plane(new THREE.Vector3(0, 0, 1), -height);
    const point = new THREE.Vector3();
    return this.raycaster.ray.intersectPlane(plane, point) ? point : null;
  }

  /** A floor point under the cursor that respects tiers: the tier's plane when the ray meets it there. */
  floorUnder(shell, clientX, clientY) {
    const levels = [...new Set([0, ...(shell.tiers || []).map((t) => t.floor_z)])].sort((a, b) => b - a);
    for (const level of levels) {
      const point = this.floorPoint(clientX, clientY, level);
      if (point && Math.abs(floorHeightAt(shell, point.x, point.y) - level) < 1e-6) return point;
    }
    return this.floorPoint(clientX, clientY, 0);
  }

  /** Client (CSS pixel) coordinates of a room-frame point. */
  toScreen(x, y, z) {
    const rect = this.canvas.getBoundingClientRect();
    const v = new THREE.Vector3(x, y, z).project(this.camera);
    return { x: rect.left + ((v.x + 1) / 2) * rect.width, y: rect.top + ((1 - v.y) / 2) * rect.height };
  }

  /** Client coordinates of the centre of an item as drawn (its bounding box centre). */
  itemScreenPosition(kind, id) {
    const mesh = this.meshOf.get(`${kind}:${id}`);
    if (!mesh) return null;
    mesh.updateMatrixWorld(true);
    const box = new THREE.Box3().setFromObject(mesh);
    const centre = box.getCenter(new THREE.Vector3());
    if (kind === "object" || kind === "occupant") centre.z = box.max.z - 0.6 * (box.max.z - box.min.z);
    return this.toScreen(centre.x, centre.y, centre.z);
  }
}
