// roughtraj view: draws a plan written by roughtraj-view (the JSON in #roughtraj-data) with
// three.js. World frame as in roughtraj: x, y horizontal, z up, metres; attitude
// R = Rz(yaw)·Ry(pitch)·Rx(roll); a positive joint angle puts the front end of its link down.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const data = JSON.parse(document.getElementById('roughtraj-data').textContent);
const traj = data.trajectory;
const sampleCount = traj.t.length;

const COLORS = {
  background: 0xdfe6ee,
  solution: 0x1f5fd6,
  flatSolution: 0x111111,
  flatOnTerrain: 0xd62728,
  start: 0x1a9850,
  goal: 0x7b3294,
  contour: 0x3b2f24,
  body: 0xd9d4c7,
  nose: 0xf28e2b,
  link: 0x5d6670,
  wheel: 0x2b2b2b,
};

// ---------------------------------------------------------------- renderer, camera, controls
const container = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({ antialias: true });
renderer.setPixelRatio(window.devicePixelRatio);
renderer.setSize(window.innerWidth, window.innerHeight);
container.appendChild(renderer.domElement);

const scene = new THREE.Scene();
scene.background = new THREE.Color(COLORS.background);
scene.add(new THREE.HemisphereLight(0xffffff, 0x5a5040, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 2.2);
sun.position.set(-0.4, -0.7, 1.0); // light from the south-west, high: slopes facing it are bright
scene.add(sun);

// ---------------------------------------------------------------- terrain
const T = data.terrain;
const heights = decodeHeights(T);

function decodeHeights(t) {
  const bytes = atob(t.heights_u16le_base64);
  const z = new Float32Array(t.nx * t.ny);
  for (let i = 0; i < z.length; i++) {
    const k = bytes.charCodeAt(2 * i) | (bytes.charCodeAt(2 * i + 1) << 8);
    z[i] = k === t.no_data ? NaN : t.z_min + k * t.z_step;
  }
  return z;
}

// Height colour map (low → high): blue-grey, green, sand, clay, near white.
const RAMP = [
  [0.0, new THREE.Color(0x3e5c76)],
  [0.25, new THREE.Color(0x6d9460)],
  [0.55, new THREE.Color(0xcdb886)],
  [0.8, new THREE.Color(0xa8673f)],
  [1.0, new THREE.Color(0xf1ece4)],
];
function heightColour(u, out) {
  for (let k = 1; k < RAMP.length; k++) {
    if (u <= RAMP[k][0] || k === RAMP.length - 1) {
      const [u0, c0] = RAMP[k - 1];
      const [u1, c1] = RAMP[k];
      return out.lerpColors(c0, c1, Math.min(1, Math.max(0, (u - u0) / (u1 - u0))));
    }
  }
  return out;
}

function terrainMesh() {
  const n = T.nx * T.ny;
  const position = new Float32Array(3 * n);
  const colour = new Float32Array(3 * n);
  const range = T.z_max - T.z_min;
  const c = new THREE.Color();
  for (let j = 0; j < T.ny; j++) {
    for (let i = 0; i < T.nx; i++) {
      const p = j * T.nx + i;
      const z = Number.isNaN(heights[p]) ? T.z_min : heights[p];
      position.set([T.x0 + i * T.dx, T.y0 + j * T.dy, z], 3 * p);
      heightColour(range > 0 ? (z - T.z_min) / range : 0.5, c);
      colour.set([c.r, c.g, c.b], 3 * p);
    }
  }
  const index = [];
  for (let j = 0; j + 1 < T.ny; j++) {
    for (let i = 0; i + 1 < T.nx; i++) {
      const a = j * T.nx + i, b = a + 1, d = a + T.nx, e = d + 1;
      if ([a, b, d, e].some((p) => Number.isNaN(heights[p]))) continue; // no data: a hole
      index.push(a, b, e, a, e, d); // counter-clockwise seen from above: normals point up
    }
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(position, 3));
  geometry.setAttribute('color', new THREE.BufferAttribute(colour, 3));
  geometry.setIndex(index);
  geometry.computeVertexNormals();
  const material = new THREE.MeshLambertMaterial({
    vertexColors: true,
    side: THREE.DoubleSide,
    polygonOffset: true, // keeps contour lines and paths in front of the surface they lie on
    polygonOffsetFactor: 1,
    polygonOffsetUnits: 1,
  });
  return new THREE.Mesh(geometry, material);
}

// Contour lines by marching squares: in each cell, the level crosses every edge whose ends lie
// on opposite sides of it; the crossings (two, or four at a saddle) are joined in pairs.
function contourLines(interval) {
  const points = [];
  const corner = [0, 0, 0, 0];
  const cx = [0, 1, 1, 0], cy = [0, 0, 1, 1];
  for (let j = 0; j + 1 < T.ny; j++) {
    for (let i = 0; i + 1 < T.nx; i++) {
      const a = j * T.nx + i;
      corner[0] = heights[a]; corner[1] = heights[a + 1];
      corner[2] = heights[a + T.nx + 1]; corner[3] = heights[a + T.nx];
      if (corner.some(Number.isNaN)) continue;
      const lo = Math.min(...corner), hi = Math.max(...corner);
      for (let k = Math.ceil(lo / interval); k * interval <= hi; k++) {
        const level = k * interval;
        const crossings = [];
        for (let e = 0; e < 4; e++) {
          const f = (e + 1) % 4, za = corner[e], zb = corner[f];
          if ((za < level) === (zb < level)) continue;
          const s = (level - za) / (zb - za);
          crossings.push(
            T.x0 + (i + cx[e] + s * (cx[f] - cx[e])) * T.dx,
            T.y0 + (j + cy[e] + s * (cy[f] - cy[e])) * T.dy,
            level,
          );
        }
        for (let q = 0; q + 5 < crossings.length; q += 6) points.push(...crossings.slice(q, q + 6));
      }
    }
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.Float32BufferAttribute(points, 3));
  const material = new THREE.LineBasicMaterial({ color: COLORS.contour, transparent: true, opacity: 0.55 });
  return new THREE.LineSegments(geometry, material);
}

scene.add(terrainMesh());
if (T.contour_interval_m > 0) scene.add(contourLines(T.contour_interval_m));

// ---------------------------------------------------------------- paths and postures
// A path is a list of [x, y, z] or null (a break); `lift` raises it above the surface, m.
function pathLines(path, colour, { dashed = false, lift = 0 } = {}) {
  const group = new THREE.Group();
  let run = [];
  const flush = () => {
    if (run.length >= 2) {
      const geometry = new THREE.BufferGeometry().setFromPoints(run);
      const material = dashed
        ? new THREE.LineDashedMaterial({ color: colour, dashSize: 0.12, gapSize: 0.08 })
        : new THREE.LineBasicMaterial({ color: colour });
      const line = new THREE.Line(geometry, material);
      if (dashed) line.computeLineDistances();
      group.add(line);
    }
    run = [];
  };
  for (const p of path) {
    if (p === null) flush();
    else run.push(new THREE.Vector3(p[0], p[1], p[2] + lift));
  }
  flush();
  return group;
}

const solutionPath = traj.x.map((x, i) => [x, traj.y[i], traj.z[i]]);
scene.add(pathLines(solutionPath, COLORS.solution));
if (data.flat_solution) scene.add(pathLines(data.flat_solution, COLORS.flatSolution, { dashed: true, lift: 0.02 }));
if (data.flat_on_terrain) scene.add(pathLines(data.flat_on_terrain, COLORS.flatOnTerrain));

function postureMarker(pose, colour) {
  const z = (pose.z ?? T.z_min) + 0.25;
  const direction = new THREE.Vector3(Math.cos(pose.yaw), Math.sin(pose.yaw), 0);
  const arrow = new THREE.ArrowHelper(direction, new THREE.Vector3(pose.x, pose.y, z), 0.6, colour, 0.2, 0.12);
  const stem = pathLines([[pose.x, pose.y, pose.z ?? T.z_min], [pose.x, pose.y, z]], colour);
  const group = new THREE.Group();
  group.add(arrow, stem);
  return group;
}
scene.add(postureMarker(data.start, COLORS.start));
scene.add(postureMarker(data.goal, COLORS.goal));

// ---------------------------------------------------------------- the rover
// Built as the suspension model's chain: body → rocker (about its pivot's y axis) → bogie.
function link(from, to, radius, material) {
  const a = new THREE.Vector3(...from), b = new THREE.Vector3(...to);
  const length = a.distanceTo(b);
  const mesh = new THREE.Mesh(new THREE.CylinderGeometry(radius, radius, length, 8), material);
  mesh.position.copy(a).add(b).multiplyScalar(0.5);
  mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), b.clone().sub(a).normalize());
  return mesh;
}

function buildRover(g) {
  const r = g.wheel_radius_m;
  const wheelWidth = 0.9 * r;
  const mat = {
    link: new THREE.MeshLambertMaterial({ color: COLORS.link }),
    wheel: new THREE.MeshLambertMaterial({ color: COLORS.wheel }),
    body: new THREE.MeshLambertMaterial({ color: COLORS.body }),
    nose: new THREE.MeshLambertMaterial({ color: COLORS.nose }),
  };
  const body = new THREE.Group();
  body.rotation.order = 'ZYX'; // R = Rz(yaw)·Ry(pitch)·Rx(roll)
  const wheels = {};
  const rockers = {};
  const bogies = {};
  const wheelGeometry = new THREE.CylinderGeometry(r, r, wheelWidth, 28); // axis along y: the axle
  const wheel = (name, at, parent) => {
    const m = new THREE.Mesh(wheelGeometry, mat.wheel);
    m.position.set(...at);
    m.name = name;
    parent.add(m);
    wheels[name] = m;
  };
  let front = -Infinity, rear = Infinity;
  for (const [side, s] of [['left', g.left], ['right', g.right]]) {
    const prefix = side[0];
    const rocker = new THREE.Group();
    rocker.position.set(...s.rocker_pivot_m);
    body.add(rocker);
    rocker.add(link([0, 0, 0], s.front_wheel_m, 0.012, mat.link));
    rocker.add(link([0, 0, 0], s.bogie_pivot_m, 0.012, mat.link));
    wheel(prefix + 'f', s.front_wheel_m, rocker);
    const bogie = new THREE.Group();
    bogie.position.set(...s.bogie_pivot_m);
    rocker.add(bogie);
    bogie.add(link(s.rear_wheel_m, s.middle_wheel_m, 0.01, mat.link));
    wheel(prefix + 'm', s.middle_wheel_m, bogie);
    wheel(prefix + 'r', s.rear_wheel_m, bogie);
    rockers[side] = rocker;
    bogies[side] = bogie;
    front = Math.max(front, s.rocker_pivot_m[0] + s.front_wheel_m[0]);
    rear = Math.min(rear, s.rocker_pivot_m[0] + s.bogie_pivot_m[0] + s.rear_wheel_m[0]);
  }
  // The body: a schematic box between the wheels (the model has no body dimensions), its
  // front face orange to show the heading.
  const halfWidth = Math.min(Math.abs(g.left.rocker_pivot_m[1]), Math.abs(g.right.rocker_pivot_m[1])) - wheelWidth;
  const length = 0.8 * (front - rear);
  const height = 0.08;
  const box = new THREE.Mesh(new THREE.BoxGeometry(length, 2 * halfWidth, height),
    [mat.nose, mat.body, mat.body, mat.body, mat.body, mat.body]);
  const pivotZ = 0.5 * (g.left.rocker_pivot_m[2] + g.right.rocker_pivot_m[2]);
  box.position.set(0.5 * (front + rear), 0, pivotZ + 0.25 * height);
  body.add(box);
  for (const side of ['left', 'right']) {
    const p = side === 'left' ? g.left.rocker_pivot_m : g.right.rocker_pivot_m;
    body.add(link([p[0], 0, p[2]], p, 0.01, mat.link)); // the rocker axle through the body
  }
  return { body, rockers, bogies, wheels };
}

const rover = buildRover(data.rover.geometry);
scene.add(rover.body);
const jointIndex = Object.fromEntries(traj.joint_names.map((name, k) => [name, k]));
for (const name of ['rocker_left', 'rocker_right', 'bogie_left', 'bogie_right']) {
  if (!(name in jointIndex)) console.error(`roughtraj view: the trajectory has no joint ${name}`);
}

function poseRover(i) {
  const b = rover.body;
  b.position.set(traj.x[i], traj.y[i], traj.z[i]);
  b.rotation.set(traj.roll[i], traj.pitch[i], traj.yaw[i], 'ZYX');
  const j = traj.joints[i];
  rover.rockers.left.rotation.y = j[jointIndex.rocker_left];
  rover.rockers.right.rotation.y = j[jointIndex.rocker_right];
  rover.bogies.left.rotation.y = j[jointIndex.bogie_left];
  rover.bogies.right.rotation.y = j[jointIndex.bogie_right];
  b.updateMatrixWorld(true);
}

// ---------------------------------------------------------------- camera
const camera = new THREE.PerspectiveCamera(40, window.innerWidth / window.innerHeight, 0.01, 1000);
camera.up.set(0, 0, 1);
const width = (T.nx - 1) * T.dx, depth = (T.ny - 1) * T.dy;
const centre = new THREE.Vector3(T.x0 + width / 2, T.y0 + depth / 2, (T.z_min + T.z_max) / 2);
const span = Math.hypot(width, depth, T.z_max - T.z_min);
camera.position.copy(centre).add(new THREE.Vector3(-0.35, -0.75, 0.62).multiplyScalar(0.85 * span));
camera.near = span / 500;
camera.far = span * 20;
camera.updateProjectionMatrix();
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.copy(centre);
controls.update();
controls.saveState();

// ---------------------------------------------------------------- panels
const legend = document.getElementById('legend');
const legendItems = [
  ['3D solution (reference point)', COLORS.solution, ''],
  data.flat_solution && ['2D solution, as planned on flat ground', COLORS.flatSolution, 'dashed'],
  data.flat_on_terrain && ['2D solution driven on this terrain', COLORS.flatOnTerrain, ''],
  ['start', COLORS.start, ''],
  ['goal', COLORS.goal, ''],
  T.contour_interval_m > 0 && [`contours every ${T.contour_interval_m} m`, COLORS.contour, ''],
].filter(Boolean);
for (const [label, colour, style] of legendItems) {
  const row = document.createElement('div');
  const swatch = document.createElement('i');
  swatch.className = style;
  swatch.style.borderTopColor = '#' + new THREE.Color(colour).getHexString();
  row.append(swatch, document.createTextNode(label));
  legend.append(row);
}
document.getElementById('status').textContent =
  `${sampleCount} samples over ${traj.t[sampleCount - 1].toFixed(3)} s · terrain ${width.toFixed(1)} × ${depth.toFixed(1)} m, ` +
  `${T.nx} × ${T.ny} points`;
document.getElementById('title').append(Object.assign(document.createElement('p'),
  { textContent: 'drag: orbit · right-drag: pan · wheel: zoom' }));

// Readout rows: [key, label, unit, digits, values per sample, show degrees].
const DEG = 180 / Math.PI;
const readoutRows = [
  ['t', 't', 's', 3, traj.t, false],
  ['x', 'x', 'm', 4, traj.x, false],
  ['y', 'y', 'm', 4, traj.y, false],
  ['z', 'z', 'm', 4, traj.z, false],
  ['roll', 'roll', 'rad', 4, traj.roll, true],
  ['pitch', 'pitch', 'rad', 4, traj.pitch, true],
  ['yaw', 'yaw', 'rad', 4, traj.yaw, true],
  ['v', 'v', 'm/s', 3, traj.v, false],
  ['omega', 'ω', 'rad/s', 3, traj.omega, false],
  ...traj.joint_names.map((name, k) => [name, name.replace('_', ' '), 'rad', 4, traj.joints.map((j) => j[k]), true]),
];
const readoutBody = document.getElementById('readout-rows');
const readoutCells = readoutRows.map(([key, label, unit, , , degrees]) => {
  const tr = document.createElement('tr');
  const value = document.createElement('td');
  value.className = 'value';
  value.dataset.key = key;
  const extra = document.createElement('td');
  extra.className = 'unit';
  tr.append(Object.assign(document.createElement('td'), { textContent: label }), value,
    Object.assign(document.createElement('td'), { className: 'unit', textContent: unit }), extra);
  readoutBody.append(tr);
  return { value, extra, degrees };
});

function showReadout(i) {
  readoutRows.forEach(([, , , digits, values], k) => {
    const v = values[i];
    const cell = readoutCells[k];
    cell.value.textContent = v.toFixed(digits);
    cell.value.dataset.value = String(v); // the exact sample value (shortest round-trip form)
    cell.extra.textContent = cell.degrees ? `${(v * DEG).toFixed(2)}°` : '';
  });
}

// ---------------------------------------------------------------- time: slider, play, speed
const slider = document.getElementById('time');
const playButton = document.getElementById('play');
const speedSelect = document.getElementById('speed');
slider.max = String(sampleCount - 1);
let current = 0;
let playing = false;
let playTime = 0; // s of trajectory time
let lastFrame = null;

function show(i) {
  current = Math.min(sampleCount - 1, Math.max(0, i));
  slider.value = String(current);
  poseRover(current);
  showReadout(current);
  requestRender();
}

// The last sample at or before trajectory time t.
function sampleAt(t) {
  let lo = 0, hi = sampleCount - 1;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (traj.t[mid] <= t) lo = mid;
    else hi = mid - 1;
  }
  return lo;
}

let chain = 0; // one animation chain at a time: a new play ends the previous chain
function setPlaying(on) {
  playing = on;
  chain += 1;
  playButton.textContent = on ? '❚❚ pause' : '▶ play';
  playButton.setAttribute('aria-label', on ? 'pause' : 'play');
  lastFrame = null;
  if (on) {
    if (current >= sampleCount - 1) show(0);
    playTime = traj.t[current];
    const mine = chain;
    requestAnimationFrame(() => step(mine));
  }
}

function step(mine) {
  if (!playing || mine !== chain) return;
  const now = performance.now(); // wall clock, ms
  if (lastFrame !== null) playTime += ((now - lastFrame) / 1000) * Number(speedSelect.value);
  lastFrame = now;
  const i = sampleAt(playTime);
  if (i !== current) show(i);
  if (i >= sampleCount - 1) setPlaying(false);
  else requestAnimationFrame(() => step(mine));
}

slider.addEventListener('input', () => {
  show(Number(slider.value));
  playTime = traj.t[current];
});
playButton.addEventListener('click', () => setPlaying(!playing));
document.getElementById('reset').addEventListener('click', () => {
  controls.reset();
  requestRender();
});

// ---------------------------------------------------------------- rendering on demand
let renderQueued = false;
function requestRender() {
  if (renderQueued) return;
  renderQueued = true;
  requestAnimationFrame(() => {
    renderQueued = false;
    renderer.render(scene, camera);
    frames += 1;
  });
}
let frames = 0;
controls.addEventListener('change', requestRender);
window.addEventListener('resize', () => {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
  requestRender();
});

show(0);

// For tests and the curious: what is drawn, read from the scene graph.
window.roughtrajView = {
  sampleCount,
  index: () => current,
  frames: () => frames,
  wheelCentres: () => Object.fromEntries(Object.entries(rover.wheels).map(([name, m]) => {
    const p = m.getWorldPosition(new THREE.Vector3());
    return [name, [p.x, p.y, p.z]];
  })),
  wheelAxles: () => Object.fromEntries(Object.entries(rover.wheels).map(([name, m]) => {
    const a = new THREE.Vector3(0, 1, 0).applyQuaternion(m.getWorldQuaternion(new THREE.Quaternion()));
    return [name, [a.x, a.y, a.z]];
  })),
  wheelRadius: data.rover.geometry.wheel_radius_m,
};
document.body.dataset.ready = 'true';
