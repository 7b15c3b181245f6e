// roughtraj view: draws a plan or a lattice written by roughtraj-view (the JSON in
// #roughtraj-data, `kind` "plan" or "lattice") with three.js. World frame as in roughtraj: x, y
// horizontal, z up, metres; attitude R = Rz(yaw)·Ry(pitch)·Rx(roll); a positive joint angle puts
// the front end of its link down.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const data = JSON.parse(document.getElementById('roughtraj-data').textContent);

const COLORS = {
  background: 0xdfe6ee,
  solution: 0x1f5fd6,
  flatSolution: 0x111111,
  flatOnTerrain: 0xff7f0e,
  violation: 0xe41a1c, // a sample that violates a hazard limit
  feasible: 0x1f5fd6,
  infeasible: 0xe41a1c,
  lifted: 0xffc20a, // a wheel off the ground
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

// ---------------------------------------------------------------- camera, rendering on demand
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

let frames = 0;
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
controls.addEventListener('change', requestRender);
window.addEventListener('resize', () => {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
  requestRender();
});
document.getElementById('reset').addEventListener('click', () => {
  controls.reset();
  requestRender();
});
document.getElementById('title').append(Object.assign(document.createElement('p'),
  { textContent: 'drag: orbit · right-drag: pan · wheel: zoom' }));

// ---------------------------------------------------------------- legend
const legend = document.getElementById('legend');
const hex = (colour) => '#' + new THREE.Color(colour).getHexString();
// A legend row: a line swatch (style '' or 'dashed'), or a colour ramp (`gradient`: CSS colours).
function legendRow(label, colour, style = '', gradient = null) {
  const row = document.createElement('div');
  const swatch = document.createElement('i');
  swatch.className = style;
  if (gradient) {
    swatch.className = 'ramp';
    swatch.style.backgroundImage = `linear-gradient(to right, ${gradient.join(', ')})`;
  } else {
    swatch.style.borderTopColor = hex(colour);
  }
  row.append(swatch, document.createTextNode(label));
  legend.append(row);
  return row;
}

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

function postureMarker(pose, colour) {
  const z = (pose.z ?? T.z_min) + 0.25;
  const direction = new THREE.Vector3(Math.cos(pose.yaw), Math.sin(pose.yaw), 0);
  const arrow = new THREE.ArrowHelper(direction, new THREE.Vector3(pose.x, pose.y, z), 0.6, colour, 0.2, 0.12);
  const stem = pathLines([[pose.x, pose.y, pose.z ?? T.z_min], [pose.x, pose.y, z]], colour);
  const group = new THREE.Group();
  group.add(arrow, stem);
  return group;
}

const api = data.kind === 'lattice' ? setupLattice(data.lattice) : setupPlan();
// For tests and the curious: what is drawn, read from the scene graph.
window.roughtrajView = { kind: data.kind ?? 'plan', frames: () => frames, ...api };
document.body.dataset.ready = 'true';

// ================================================================ a plan: the rover driving
function setupPlan() {
  const traj = data.trajectory;
  const H = data.hazards ?? null; // per-sample hazard columns (strings for ±∞ and NaN)
  const sampleCount = traj.t.length;
  const num = (v) => Number(v);
  const hz = H && {
    stability_margin: H.stability_margin.map(num),
    clearance: H.clearance.map(num),
    joint_margin: H.joint_margin.map(num),
    lifted_wheels: H.lifted_wheels.map(num),
    hazard_flags: H.hazard_flags,
    gaps: H.wheel_gaps.map((g) => g.map(num)),
  };

  // The 3D path, coloured per sample by its stability margin (amber low → blue high) and red
  // where a hazard limit is violated; one colour without hazards.
  const solutionPath = traj.x.map((x, i) => [x, traj.y[i], traj.z[i]]);
  let pathColours = null;
  let marginScale = null;
  if (hz) {
    const finite = hz.stability_margin.filter(Number.isFinite);
    const limit = H.limits.min_stability_margin_rad;
    let lo = Math.min(...finite, ...(limit != null ? [limit] : []));
    let hi = Math.max(...finite);
    if (!(hi > lo)) { lo = (finite[0] ?? 0) - 0.1; hi = lo + 0.2; }
    const RAMP_MARGIN = [new THREE.Color(0xf4a300), new THREE.Color(0x66bd63), new THREE.Color(COLORS.solution)];
    const rampAt = (u, out) => {
      const s = Math.min(1, Math.max(0, u)) * (RAMP_MARGIN.length - 1);
      const k = Math.min(RAMP_MARGIN.length - 2, Math.floor(s));
      return out.lerpColors(RAMP_MARGIN[k], RAMP_MARGIN[k + 1], s - k);
    };
    marginScale = { lo, hi, css: [0, 0.25, 0.5, 0.75, 1].map((u) => '#' + rampAt(u, new THREE.Color()).getHexString()) };
    const colours = new Float32Array(3 * sampleCount);
    const c = new THREE.Color();
    const violation = new THREE.Color(COLORS.violation);
    for (let i = 0; i < sampleCount; i++) {
      const m = hz.stability_margin[i];
      if (hz.hazard_flags[i] !== 0) c.copy(violation);
      else if (Number.isFinite(m)) rampAt((m - lo) / (hi - lo), c);
      else rampAt(m > 0 ? 1 : 0, c);
      colours.set([c.r, c.g, c.b], 3 * i);
    }
    const geometry = new THREE.BufferGeometry().setFromPoints(solutionPath.map((p) => new THREE.Vector3(...p)));
    geometry.setAttribute('color', new THREE.BufferAttribute(colours, 3));
    const line = new THREE.Line(geometry, new THREE.LineBasicMaterial({ vertexColors: true }));
    line.name = 'solution';
    scene.add(line);
    pathColours = () => {
      const a = line.geometry.getAttribute('color');
      const out = [];
      for (let i = 0; i < a.count; i++) out.push(new THREE.Color(a.getX(i), a.getY(i), a.getZ(i)).getHexString());
      return out;
    };
  } else {
    scene.add(pathLines(solutionPath, COLORS.solution));
  }
  if (data.flat_solution) scene.add(pathLines(data.flat_solution, COLORS.flatSolution, { dashed: true, lift: 0.02 }));
  if (data.flat_on_terrain) scene.add(pathLines(data.flat_on_terrain, COLORS.flatOnTerrain));
  scene.add(postureMarker(data.start, COLORS.start));
  scene.add(postureMarker(data.goal, COLORS.goal));

  const rover = buildRover(data.rover);
  scene.add(rover.body);
  const jointIndex = Object.fromEntries(traj.joint_names.map((name, k) => [name, k]));
  if (data.rover.kind === 'rocker_bogie') {
    for (const name of ['rocker_left', 'rocker_right', 'bogie_left', 'bogie_right']) {
      if (!(name in jointIndex)) console.error(`roughtraj view: the trajectory has no joint ${name}`);
    }
  }
  const gapIndex = H ? Object.fromEntries(H.wheel_names.map((name, k) => [name, k])) : {};

  function poseRover(i) {
    const b = rover.body;
    b.position.set(traj.x[i], traj.y[i], traj.z[i]);
    b.rotation.set(traj.roll[i], traj.pitch[i], traj.yaw[i], 'ZYX');
    const j = traj.joints[i];
    if (data.rover.kind === 'rocker_bogie') {
      rover.rockers.left.rotation.y = j[jointIndex.rocker_left];
      rover.rockers.right.rotation.y = j[jointIndex.rocker_right];
      rover.bogies.left.rotation.y = j[jointIndex.bogie_left];
      rover.bogies.right.rotation.y = j[jointIndex.bogie_right];
    }
    // Lifted wheels (gap above the lift tolerance) are drawn in the lifted colour.
    for (const [name, m] of Object.entries(rover.wheels)) {
      const k = gapIndex[name];
      const lifted = hz !== null && k !== undefined && hz.gaps[i][k] > H.lift_tolerance_m;
      m.material = lifted ? rover.materials.lifted : rover.materials.wheel;
    }
    b.updateMatrixWorld(true);
  }

  // Legend and status.
  if (marginScale) {
    legendRow(`3D path: stability margin ${marginScale.lo.toFixed(2)} → ${marginScale.hi.toFixed(2)} rad`, 0, '', marginScale.css);
    const violated = H.flag_bits.filter(([bit]) => hz.hazard_flags.some((f) => f & bit)).map(([, name]) => name);
    const limits = Object.entries(H.limits).filter(([, v]) => v != null).map(([k, v]) => `${k} ${v}`);
    // The red swatch only when something is red on the path.
    legendRow(violated.length ? `violates a limit: ${violated.join(', ')}` : `no limit violated${limits.length ? '' : ' (the vehicle has no limits)'}`,
      violated.length ? COLORS.violation : COLORS.background).id = 'legend-violations';
    legendRow('lifted wheel', COLORS.lifted);
  } else {
    legendRow('3D solution (reference point)', COLORS.solution);
  }
  if (data.flat_solution) legendRow('2D solution, as planned on flat ground', COLORS.flatSolution, 'dashed');
  if (data.flat_on_terrain) legendRow('2D solution driven on this terrain', COLORS.flatOnTerrain);
  legendRow('start', COLORS.start);
  legendRow('goal', COLORS.goal);
  if (T.contour_interval_m > 0) legendRow(`contours every ${T.contour_interval_m} m`, COLORS.contour);
  document.getElementById('status').textContent =
    `${data.rover.name}: ${sampleCount} samples over ${traj.t[sampleCount - 1].toFixed(3)} s · terrain ${width.toFixed(1)} × ${depth.toFixed(1)} m, ` +
    `${T.nx} × ${T.ny} points`;

  // Readout rows: [key, label, unit, digits, values per sample, extra text per value].
  const DEG = 180 / Math.PI;
  const degrees = (v) => (Number.isFinite(v) ? `${(v * DEG).toFixed(2)}°` : '');
  const flagNames = (f) => (H ? H.flag_bits.filter(([bit]) => f & bit).map(([, name]) => name).join(', ') : '');
  const readoutRows = [
    ['t', 't', 's', 3, traj.t, null],
    ['x', 'x', 'm', 4, traj.x, null],
    ['y', 'y', 'm', 4, traj.y, null],
    ['z', 'z', 'm', 4, traj.z, null],
    ['roll', 'roll', 'rad', 4, traj.roll, degrees],
    ['pitch', 'pitch', 'rad', 4, traj.pitch, degrees],
    ['yaw', 'yaw', 'rad', 4, traj.yaw, degrees],
    ['v', 'v', 'm/s', 3, traj.v, null],
    ['omega', 'ω', 'rad/s', 3, traj.omega, null],
    ...traj.joint_names.map((name, k) => [name, name.replace('_', ' '), 'rad', 4, traj.joints.map((j) => j[k]), degrees]),
    ...(hz ? [
      ['stability_margin', 'stability margin', 'rad', 4, hz.stability_margin, degrees],
      ['clearance', 'clearance', 'm', 4, hz.clearance, null],
      ['joint_margin', 'joint margin', 'rad', 4, hz.joint_margin, degrees],
      ['lifted_wheels', 'lifted wheels', '', 0, hz.lifted_wheels, null],
      ['hazard_flags', 'hazard flags', '', 0, hz.hazard_flags, flagNames],
    ] : []),
  ];
  const readoutBody = document.getElementById('readout-rows');
  const readoutCells = readoutRows.map(([key, label, unit]) => {
    const tr = document.createElement('tr');
    const value = document.createElement('td');
    value.className = 'value';
    value.dataset.key = key;
    const extra = document.createElement('td');
    extra.className = 'unit';
    tr.append(Object.assign(document.createElement('td'), { textContent: label }), value,
      Object.assign(document.createElement('td'), { className: 'unit', textContent: unit }), extra);
    readoutBody.append(tr);
    return { value, extra, tr };
  });
  const show_ = (v, digits) => (Number.isFinite(v) ? v.toFixed(digits) : Number.isNaN(v) ? '—' : v > 0 ? '∞' : '−∞');

  function showReadout(i) {
    readoutRows.forEach(([key, , , digits, values, extra], k) => {
      const v = values[i];
      const cell = readoutCells[k];
      cell.value.textContent = show_(v, digits);
      cell.value.dataset.value = String(v); // the exact sample value (shortest round-trip form)
      cell.extra.textContent = extra ? extra(v) : '';
      if (key === 'hazard_flags') cell.tr.classList.toggle('violation', v !== 0);
    });
  }

  // ------------------------------------------------------------ time: slider, play, speed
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

  show(0);

  return {
    sampleCount,
    index: () => current,
    wheelCentres: () => Object.fromEntries(Object.entries(rover.wheels).map(([name, m]) => {
      const p = m.getWorldPosition(new THREE.Vector3());
      return [name, [p.x, p.y, p.z]];
    })),
    wheelAxles: () => Object.fromEntries(Object.entries(rover.wheels).map(([name, m]) => {
      const a = new THREE.Vector3(0, 1, 0).applyQuaternion(m.getWorldQuaternion(new THREE.Quaternion()));
      return [name, [a.x, a.y, a.z]];
    })),
    wheelRadii: rover.radii,
    // The wheels drawn in the lifted colour now.
    liftedWheels: () => Object.entries(rover.wheels).filter(([, m]) => m.material === rover.materials.lifted).map(([n]) => n).sort(),
    // The colour of the drawn 3D path at each sample (hex), or null without hazards.
    pathColours,
    violationColour: new THREE.Color(COLORS.violation).getHexString(),
  };
}

// ---------------------------------------------------------------- the rover
function link(from, to, radius, material) {
  const a = new THREE.Vector3(...from), b = new THREE.Vector3(...to);
  const length = a.distanceTo(b);
  const mesh = new THREE.Mesh(new THREE.CylinderGeometry(radius, radius, length, 8), material);
  mesh.position.copy(a).add(b).multiplyScalar(0.5);
  mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), b.clone().sub(a).normalize());
  return mesh;
}

// Built as the suspension model's chain: body → rocker (about its pivot's y axis) → bogie for a
// rocker-bogie; body → wheels for a rigid chassis. The body is the vehicle's collision boxes
// (front faces orange, to show the heading), or a schematic box between the wheels.
function buildRover(rd) {
  const materials = {
    link: new THREE.MeshLambertMaterial({ color: COLORS.link }),
    wheel: new THREE.MeshLambertMaterial({ color: COLORS.wheel }),
    lifted: new THREE.MeshLambertMaterial({ color: COLORS.lifted, emissive: COLORS.lifted, emissiveIntensity: 0.35 }),
    // The body see-through, so that the wheels under a wide chassis (and a lifted one) show.
    body: new THREE.MeshLambertMaterial({ color: COLORS.body, transparent: true, opacity: 0.7 }),
    nose: new THREE.MeshLambertMaterial({ color: COLORS.nose, transparent: true, opacity: 0.85 }),
  };
  const body = new THREE.Group();
  body.rotation.order = 'ZYX'; // R = Rz(yaw)·Ry(pitch)·Rx(roll)
  const wheels = {};
  const radii = {};
  const rockers = {};
  const bogies = {};
  const wheelWidth = rd.wheel_width_m;
  const wheelCentres = []; // body frame at zero joint angles
  const wheel = (name, at, r, parent, bodyAt) => {
    const m = new THREE.Mesh(new THREE.CylinderGeometry(r, r, wheelWidth, 28), materials.wheel); // axis along y: the axle
    m.position.set(...at);
    m.name = name;
    parent.add(m);
    wheels[name] = m;
    radii[name] = r;
    wheelCentres.push(bodyAt);
  };
  const add = (a, b) => a.map((v, k) => v + b[k]);
  let topZ = -Infinity; // the highest suspension point on the body (the schematic box sits on it)
  if (rd.kind === 'rocker_bogie') {
    const g = rd.geometry;
    const [rockerWheel, bogieFirst, bogieSecond] = rd.wheel_order;
    for (const [side, s] of [['left', g.left], ['right', g.right]]) {
      const prefix = side[0];
      const rocker = new THREE.Group();
      rocker.position.set(...s.rocker_pivot_m);
      body.add(rocker);
      rocker.add(link([0, 0, 0], s.front_wheel_m, 0.012, materials.link));
      rocker.add(link([0, 0, 0], s.bogie_pivot_m, 0.012, materials.link));
      wheel(prefix + rockerWheel, s.front_wheel_m, g.wheel_radius_m, rocker, add(s.rocker_pivot_m, s.front_wheel_m));
      const bogie = new THREE.Group();
      bogie.position.set(...s.bogie_pivot_m);
      rocker.add(bogie);
      bogie.add(link(s.rear_wheel_m, s.middle_wheel_m, 0.01, materials.link));
      const pivot = add(s.rocker_pivot_m, s.bogie_pivot_m);
      wheel(prefix + bogieFirst, s.middle_wheel_m, g.wheel_radius_m, bogie, add(pivot, s.middle_wheel_m));
      wheel(prefix + bogieSecond, s.rear_wheel_m, g.wheel_radius_m, bogie, add(pivot, s.rear_wheel_m));
      rockers[side] = rocker;
      bogies[side] = bogie;
      body.add(link([s.rocker_pivot_m[0], 0, s.rocker_pivot_m[2]], s.rocker_pivot_m, 0.01, materials.link)); // the rocker axle
      topZ = Math.max(topZ, s.rocker_pivot_m[2]);
    }
  } else {
    for (const w of rd.wheels) {
      wheel(w.name, w.centre_m, w.radius_m, body, w.centre_m);
      // A strut from the wheel to the body's centre line.
      body.add(link(w.centre_m, [w.centre_m[0], 0, w.centre_m[2]], 0.012, materials.link));
      topZ = Math.max(topZ, w.centre_m[2]);
    }
  }
  const box = (centre, size) => {
    const m = new THREE.Mesh(new THREE.BoxGeometry(...size),
      [materials.nose, materials.body, materials.body, materials.body, materials.body, materials.body]);
    m.position.set(...centre);
    body.add(m);
  };
  if (rd.body_boxes.length > 0) {
    for (const b of rd.body_boxes) box(b.centre_m, b.half_extents_m.map((h) => 2 * h));
  } else {
    const xs = wheelCentres.map((c) => c[0]), ys = wheelCentres.map((c) => Math.abs(c[1]));
    const front = Math.max(...xs), rear = Math.min(...xs);
    const halfWidth = Math.max(0.02, Math.min(...ys) - wheelWidth);
    const height = 0.08;
    box([0.5 * (front + rear), 0, topZ + 0.25 * height], [0.8 * (front - rear), 2 * halfWidth, height]);
  }
  return { body, rockers, bogies, wheels, radii, materials };
}

// ================================================================ a lattice: its primitives
function setupLattice(L) {
  for (const id of ['play', 'time', 'speed-control', 'readout']) document.getElementById(id).hidden = true;
  const headingControl = document.getElementById('heading-control');
  headingControl.hidden = false;
  const select = document.getElementById('heading');
  const N = L.heading_angles.length;
  const DEG = 180 / Math.PI;
  select.append(new Option(`all ${N} headings`, 'all'));
  L.heading_angles.forEach((a, k) => select.append(new Option(`${k}: ${(a * DEG).toFixed(1)}°`, String(k))));

  // Flat lattice: one hue per start heading; terrain set: feasible blue, infeasible red.
  const colourOf = (p) => (L.terrain_aware
    ? (p.feasible ? COLORS.feasible : COLORS.infeasible)
    : new THREE.Color().setHSL(p.start_heading / N, 0.75, 0.42).getHex());
  const lift = L.terrain_aware ? 0 : 0.01; // flat primitives lie on the ground: lift them clear of it
  const lines = [];
  const group = new THREE.Group();
  for (const p of L.primitives) {
    if (p.points.length < 2) continue;
    const geometry = new THREE.BufferGeometry().setFromPoints(p.points.map((q) => new THREE.Vector3(q[0], q[1], q[2] + lift)));
    const line = new THREE.Line(geometry, new THREE.LineBasicMaterial({ color: colourOf(p) }));
    line.userData = { startHeading: p.start_heading, feasible: p.feasible };
    group.add(line);
    lines.push(line);
  }
  scene.add(group);

  function select_(value) {
    for (const line of lines) line.visible = value === 'all' || line.userData.startHeading === Number(value);
    requestRender();
  }
  select.addEventListener('change', () => select_(select.value));

  const feasible = L.primitives.filter((p) => p.feasible === true).length;
  if (L.terrain_aware) {
    legendRow(`feasible (${feasible})`, COLORS.feasible);
    legendRow(`not feasible (${L.primitives.length - feasible})`, COLORS.infeasible);
  } else {
    legendRow('primitive (colour: start heading)', 0, '',
      [0, 0.25, 0.5, 0.75].map((u) => '#' + new THREE.Color().setHSL(u, 0.75, 0.42).getHexString()));
  }
  if (T.contour_interval_m > 0) legendRow(`contours every ${T.contour_interval_m} m`, COLORS.contour);
  document.getElementById('status').textContent =
    `${L.primitives.length} primitives, ${N} headings${L.terrain_aware ? ` · solved on the terrain: ${feasible} feasible` : ' · flat ground'}` +
    ` · terrain ${width.toFixed(1)} × ${depth.toFixed(1)} m`;
  select_('all');

  return {
    primitiveCount: L.primitives.length,
    // What is drawn now: counts of the visible primitives, by feasibility and colour.
    drawn: () => {
      const visible = lines.filter((l) => l.visible);
      const colour = (c) => visible.filter((l) => l.material.color.getHex() === c).length;
      return {
        total: visible.length,
        feasible: visible.filter((l) => l.userData.feasible === true).length,
        infeasible: visible.filter((l) => l.userData.feasible === false).length,
        feasibleColour: colour(COLORS.feasible),
        infeasibleColour: colour(COLORS.infeasible),
        headings: [...new Set(visible.map((l) => l.userData.startHeading))].sort((a, b) => a - b),
      };
    },
  };
}
