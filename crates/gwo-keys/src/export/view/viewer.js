// The gwo-keys viewer: the clip's skeleton playing in 3D with the motion
// rebuilt from its keys drawn as a ghost over it, a timeline of the
// per-frame joint error with the keys marked, and a strip of the key
// poses. Loaded as a module after the page's boot script has set up
// `three` (an import map) and inflated the payload into GWO_PAYLOAD.
//
// Everything a test needs is on window.gwoKeys; when the first frame is
// drawn, document.documentElement.dataset.gwoKeysReady is the key count.
// The page opens on the first frame the report measured (header
// first_frame), or on file frame N for a URL ending in #frame=N; the hash
// follows the frame shown, so the address bar is a link to it.

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

// ---- the payload (src/view/payload.rs): [u32 header length][header JSON]
// [pad] then three f32 blocks, each channel by channel in four byte planes ----
const buffer = window.GWO_PAYLOAD;
const headerLength = new DataView(buffer).getUint32(0, true);
const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buffer, 4, headerLength)));
const start = Math.ceil((4 + headerLength) / 4) * 4;
const { frames, channels } = header;
/** `count` f32 from the byte planes at `offset`. */
function block(offset, count) {
  const planes = new Uint8Array(buffer, offset, 4 * count);
  const bytes = new Uint8Array(4 * count);
  for (let b = 0; b < 4; b++) for (let i = 0; i < count; i++) bytes[4 * i + b] = planes[b * count + i];
  return new Float32Array(bytes.buffer);
}
/** Frame-by-frame rows from a channel-by-channel block. */
function rows(offset) {
  const byChannel = block(offset, frames * channels);
  const out = new Float32Array(frames * channels);
  for (let c = 0; c < channels; c++) for (let n = 0; n < frames; n++) out[n * channels + c] = byChannel[c * frames + n];
  return out;
}
/** The linear rebuild: every channel lerped between the spanning keys, as src/interpolate.rs. */
function lerped() {
  const out = original.slice();
  const span = header.spanning;
  for (let p = 0; p + 1 < span.length; p++) {
    const [i, j] = [span[p], span[p + 1]];
    for (let n = i + 1; n < j; n++) {
      const t = (n - i) / (j - i);
      for (let c = 0; c < channels; c++) {
        const x = original[i * channels + c];
        out[n * channels + c] = x + t * (original[j * channels + c] - x);
      }
    }
  }
  return out;
}
const original = rows(start);
const withRows = header.rebuilt === 'rows';
const rebuilt = withRows ? rows(start + 4 * frames * channels) : lerped();
const errorCm = block(start + (withRows ? 8 : 4) * frames * channels, frames);
const keys = header.keys;
const scale = header.metres_per_unit; // file units to metres, for the scene
// The frames the report measured (a --range, or the clip less a T-pose lead-in).
const firstFrame = header.first_frame ?? 0;
const lastFrame = header.last_frame ?? frames - 1;
// Per-channel reports: one key set per group of channels (else null).
const groups = header.groups ?? null;
// The key poses the strip shows (a bounded pick, see the page's caption).
const posesShown = header.key_poses ?? keys;

// ---- forward kinematics, as gwo-keys computes it (src/kinematics.rs) ----
const skeleton = header.skeleton;
const axis = { X: new THREE.Vector3(1, 0, 0), Y: new THREE.Vector3(0, 1, 0), Z: new THREE.Vector3(0, 0, 1) };
const pointCount = skeleton.length + skeleton.filter((j) => j.end).length;

/** World points (file units) of frame n of `rows`: joints, then End Sites. */
function pose(rows, n) {
  const row = rows.subarray(n * channels, (n + 1) * channels);
  const rot = [];
  const pos = [];
  const q = new THREE.Quaternion();
  const step = new THREE.Quaternion();
  for (let k = 0; k < skeleton.length; k++) {
    const joint = skeleton[k];
    const t = new THREE.Vector3(...joint.offset);
    q.identity();
    joint.channels.forEach((name, c) => {
      const v = row[joint.first + c];
      const a = name[0];
      if (name.endsWith('position')) {
        t.setComponent('XYZ'.indexOf(a), v);
      } else {
        q.multiply(step.setFromAxisAngle(axis[a], (v * Math.PI) / 180));
      }
    });
    if (joint.parent === null) {
      rot.push(q.clone());
      pos.push(t);
    } else {
      rot.push(rot[joint.parent].clone().multiply(q));
      pos.push(t.applyQuaternion(rot[joint.parent]).add(pos[joint.parent]));
    }
  }
  const points = pos.map((p) => p.clone());
  skeleton.forEach((joint, k) => {
    if (joint.end) points.push(new THREE.Vector3(...joint.end).applyQuaternion(rot[k]).add(pos[k]));
  });
  return points;
}

// Bones as point index pairs, the points drawn, and the one figures are
// centred on (src/figure.rs: a joint its own translation moves about hangs
// from nothing).
const bones = header.bones;
/** Point names as reports give them: joints, then `<joint> End Site`. */
const pointNames = skeleton.map((j) => j.name).concat(skeleton.filter((j) => j.end).map((j) => `${j.name} End Site`));
const drawnPoints = header.drawn.flatMap((d, i) => (d ? [i] : []));
const figureRoot = header.figure_root;

// ---- the scene ----
const view = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xf4f5f7);
const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 1000);
const controls = new OrbitControls(camera, renderer.domElement);

// The whole motion's bounding box (metres), sampled over the frames measured.
// Everything the scene sizes (camera, grid, joint boxes) follows it and the
// figure's height, not fixed lengths: a figure a few centimetres or a few
// hundred metres tall (units guessed wrong, or a scaled file) fills the
// view as one of human size does.
const box = new THREE.Box3();
const sampleStep = Math.max(1, Math.floor((lastFrame - firstFrame + 1) / 60));
for (let n = firstFrame; n <= lastFrame; n += sampleStep) {
  const points = pose(original, n);
  for (const i of drawnPoints) box.expandByPoint(points[i].clone().multiplyScalar(scale));
}
const centre = box.getCenter(new THREE.Vector3());
const size = box.getSize(new THREE.Vector3());
const body = header.height_m > 0 ? header.height_m : Math.max(size.y, 1e-6);
const reach = Math.max(size.x, size.y, size.z, 0.5 * body);
camera.near = 0.002 * body;
camera.far = 400 * (reach + body);

/** A skeleton drawn as line segments (bones) and small boxes (joints). */
function figure(color, opacity) {
  const positions = new Float32Array(bones.length * 6);
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  const material = new THREE.LineBasicMaterial({ color, transparent: opacity < 1, opacity });
  const lines = new THREE.LineSegments(geometry, material);
  const dots = new THREE.InstancedMesh(
    new THREE.BoxGeometry(0.015 * body, 0.015 * body, 0.015 * body),
    new THREE.MeshBasicMaterial({ color, transparent: opacity < 1, opacity }),
    pointCount,
  );
  scene.add(lines, dots);
  const m = new THREE.Matrix4();
  return {
    lines,
    dots,
    drawn: [],
    set(points) {
      bones.forEach(([a, b], i) => {
        positions.set([points[a].x * scale, points[a].y * scale, points[a].z * scale], 6 * i);
        positions.set([points[b].x * scale, points[b].y * scale, points[b].z * scale], 6 * i + 3);
      });
      geometry.attributes.position.needsUpdate = true;
      geometry.computeBoundingSphere();
      points.forEach((p, i) => {
        if (header.drawn[i]) dots.setMatrixAt(i, m.makeTranslation(p.x * scale, p.y * scale, p.z * scale));
        else dots.setMatrixAt(i, m.makeScale(0, 0, 0));
      });
      dots.instanceMatrix.needsUpdate = true;
      this.drawn = points.map((p) => [p.x, p.y, p.z]);
    },
  };
}
const solid = figure(0x28408c, 1);
const ghost = figure(0xe0572a, 0.55);

/**
 * A floor grid of `step`-metre squares, `cells` on a side, each line drawn in
 * one-square pieces. (Chromium's software renderer drops a whole line that
 * passes behind the camera, which a grid the camera stands over does; short
 * pieces lose only the few squares behind it.)
 */
function floorGrid(cells, step) {
  const half = (cells * step) / 2;
  const points = [];
  for (let i = 0; i <= cells; i++) {
    const u = -half + i * step;
    for (let k = 0; k < cells; k++) {
      const [a, b] = [-half + k * step, -half + (k + 1) * step];
      points.push(u, 0, a, u, 0, b, a, 0, u, b, 0, u);
    }
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.Float32BufferAttribute(points, 3));
  return new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ color: 0xd2d6de }));
}
// 50 cm squares for a figure of human size; ten times finer or coarser
// for one a tenth or ten times that size.
let gridStep = 0.5;
while (body / gridStep > 15) gridStep *= 10;
while (body / gridStep < 1.5) gridStep /= 10;
const floor = floorGrid(2 * Math.ceil(reach / gridStep), gridStep);
floor.position.set(centre.x, box.min.y, centre.z);
scene.add(floor);
const gridCm = gridStep * 100;
document.getElementById('grid').textContent =
  gridCm >= 100 ? `grid ${+(gridCm / 100).toPrecision(3)} m` : `grid ${+gridCm.toPrecision(3)} cm`;
// From the front-right and a little above, far enough to see the whole
// box; or, for a clip that travels far, close to the body and following it.
const look = new THREE.Vector3(0.5, 0.3, 0.81).normalize();
const distanceFor = (extent) => (0.5 * extent) / Math.sin((camera.fov * Math.PI) / 360);
const travels = Math.max(size.x, size.z) > 2.5 * body;
if (travels) {
  const start = pose(original, firstFrame)[figureRoot].clone().multiplyScalar(scale);
  camera.position.copy(start).addScaledVector(look, distanceFor(1.5 * body));
  controls.target.copy(start);
  document.getElementById('follow').checked = true;
} else {
  camera.position.copy(centre).addScaledVector(look, 0.8 * distanceFor(size.length()));
  controls.target.copy(centre);
}
controls.update();

function resize() {
  const w = view.clientWidth || 640;
  const h = view.clientHeight || 420;
  renderer.setSize(w, h, false);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
}

// ---- the timeline: error per frame (cm), keys, the worst frame, the cursor ----
const timeline = document.getElementById('timeline');
const tl = timeline.getContext('2d');
const worst = header.position_max.frame;
const top = Math.max(...errorCm, 1e-9) * 1.08;
// With lanes below, the timeline leaves room on the left for their joint
// names, so a frame is at the same x in both.
const margin = { left: groups ? 118 : 44, right: 10, top: 8, bottom: 18 };
// The timeline's size in CSS pixels; its backing store follows the screen's.
let width = 1200;
const height = 130;
function sizeTimeline() {
  const ratio = window.devicePixelRatio || 1;
  width = timeline.clientWidth || 1200;
  timeline.width = Math.round(width * ratio);
  timeline.height = Math.round(height * ratio);
  tl.setTransform(ratio, 0, 0, ratio, 0, 0);
}
const xOf = (n) => margin.left + ((width - margin.left - margin.right) * n) / Math.max(1, frames - 1);
/** Round frame steps for about eight labels: 1, 2, 5, 10, 20, 50, ... */
function frameStep() {
  const raw = frames / 8;
  const power = 10 ** Math.floor(Math.log10(Math.max(raw, 1)));
  return [1, 2, 5, 10].map((m) => m * power).find((s) => s >= raw) ?? power * 10;
}
function drawTimeline(current) {
  const plot = height - margin.top - margin.bottom;
  const yOf = (v) => margin.top + plot * (1 - v / top);
  tl.clearRect(0, 0, width, height);
  tl.fillStyle = '#fff';
  tl.fillRect(margin.left, margin.top, width - margin.left - margin.right, plot);
  // Frames the report did not measure (outside --range, a T-pose lead-in) are greyed.
  tl.fillStyle = '#e4e6eb';
  if (firstFrame > 0) tl.fillRect(margin.left, margin.top, xOf(firstFrame) - margin.left, plot);
  if (lastFrame < frames - 1) tl.fillRect(xOf(lastFrame), margin.top, width - margin.right - xOf(lastFrame), plot);
  tl.font = '11px sans-serif';
  tl.fillStyle = '#555';
  tl.textAlign = 'right';
  for (let i = 0; i <= 4; i++) {
    const v = (top * i) / 4;
    tl.fillText(v.toFixed(1), margin.left - 4, yOf(v) + 4);
  }
  tl.textAlign = 'center';
  const step = frameStep();
  // Frame numbers, but none running into the "frame" at the right end.
  const room = width - margin.right - tl.measureText('frame').width - 6;
  for (let n = 0; n < frames; n += step) {
    const label = String(n);
    if (xOf(n) + tl.measureText(label).width / 2 <= room) tl.fillText(label, xOf(n), height - 5);
  }
  tl.textAlign = 'right';
  tl.fillText('frame', width - margin.right, height - 5);
  tl.save();
  tl.translate(10, margin.top + plot / 2);
  tl.rotate(-Math.PI / 2);
  tl.textAlign = 'center';
  tl.fillText('joint error, cm', 0, 0);
  tl.restore();
  // Whole-pose keys as lines; per-channel keys are in the lanes below,
  // and here only the poses of the strip.
  tl.strokeStyle = '#e6a03c';
  for (const k of groups ? posesShown : keys) {
    tl.beginPath();
    tl.moveTo(xOf(k), margin.top);
    tl.lineTo(xOf(k), margin.top + plot);
    tl.stroke();
  }
  tl.strokeStyle = '#c0392b';
  tl.beginPath();
  for (let n = 0; n < frames; n++) {
    if (n === 0) tl.moveTo(xOf(n), yOf(errorCm[n]));
    else tl.lineTo(xOf(n), yOf(errorCm[n]));
  }
  tl.stroke();
  tl.fillStyle = '#c0392b';
  tl.beginPath();
  tl.moveTo(xOf(worst), margin.top);
  tl.lineTo(xOf(worst) - 5, margin.top - 6);
  tl.lineTo(xOf(worst) + 5, margin.top - 6);
  tl.fill();
  tl.strokeStyle = '#222';
  tl.beginPath();
  tl.moveTo(xOf(current), margin.top);
  tl.lineTo(xOf(current), margin.top + plot);
  tl.stroke();
}
timeline.addEventListener('click', (e) => {
  const r = timeline.getBoundingClientRect();
  const x = ((e.clientX - r.left) * width) / r.width;
  const n = Math.round(((x - margin.left) / (width - margin.left - margin.right)) * (frames - 1));
  setFrame(Math.min(frames - 1, Math.max(0, n)));
});

// ---- lanes (per-channel reports): each group's keys on the timeline's
// frame scale, one lane per group, joints' lanes banded together; a row on
// top shows how many groups have a key on each frame ----
const lanesCanvas = document.getElementById('lanes');
const laneHeight = groups ? Math.max(3, Math.min(12, Math.floor(420 / groups.length))) : 0;
const densityHeight = 22;
const lanesTop = densityHeight + 4;
const lanesHeight = groups ? lanesTop + laneHeight * groups.length + 2 : 0;
const keyedGroups = new Uint16Array(frames);
const laneOf = [];
if (groups) {
  for (const g of groups) for (const k of g.keys) if (k < frames) keyedGroups[k]++;
  let band = 0;
  groups.forEach((g, i) => {
    if (i > 0 && g.joint !== groups[i - 1].joint) band++;
    laneOf.push({ joint: g.joint, channels: g.channels, keys: g.keys, top: lanesTop + i * laneHeight, band });
  });
}
function sizeLanes() {
  if (!lanesCanvas) return;
  const ratio = window.devicePixelRatio || 1;
  lanesCanvas.style.height = `${lanesHeight}px`;
  lanesCanvas.width = Math.round((lanesCanvas.clientWidth || width) * ratio);
  lanesCanvas.height = Math.round(lanesHeight * ratio);
}
function drawLanes(current) {
  if (!lanesCanvas) return;
  const g = lanesCanvas.getContext('2d');
  const ratio = window.devicePixelRatio || 1;
  g.setTransform(ratio, 0, 0, ratio, 0, 0);
  g.clearRect(0, 0, width, lanesHeight);
  const [x0, x1] = [margin.left, width - margin.right];
  // The density row: a bar per frame, its height the square root of the
  // share of groups keyed there (so a few groups still show).
  g.fillStyle = '#fff';
  g.fillRect(x0, 2, x1 - x0, densityHeight);
  g.fillStyle = '#c0392b';
  for (let n = 0; n < frames; n++) {
    if (!keyedGroups[n]) continue;
    const h = Math.max(1, densityHeight * Math.sqrt(keyedGroups[n] / groups.length));
    g.fillRect(Math.floor(xOf(n)), 2 + densityHeight - h, 1, h);
  }
  g.font = '10px sans-serif';
  g.textAlign = 'right';
  g.fillStyle = '#555';
  g.fillText(`groups keyed (of ${groups.length})`, x0 - 4, 2 + densityHeight - 4);
  let labelled = -Infinity;
  for (const lane of laneOf) {
    g.fillStyle = lane.band % 2 ? '#eceef3' : '#fff';
    g.fillRect(x0, lane.top, x1 - x0, laneHeight);
    g.fillStyle = '#28408c';
    // Whole pixels, so a key is one crisp tick, never two half-tone ones.
    for (const k of lane.keys) g.fillRect(Math.floor(xOf(k)), lane.top, 1, Math.max(1, laneHeight - 1));
    // A joint's name at its first lane, when it does not run into the last name drawn.
    const firstOfJoint = lane === laneOf.find((l) => l.band === lane.band);
    if (firstOfJoint && lane.top - labelled >= 10) {
      g.fillStyle = '#3b4252';
      g.fillText(lane.joint, x0 - 4, lane.top + Math.min(9, laneHeight * 2));
      labelled = lane.top;
    }
  }
  g.strokeStyle = '#222';
  g.beginPath();
  g.moveTo(xOf(current), 0);
  g.lineTo(xOf(current), lanesHeight);
  g.stroke();
}
/** The lane (or the density row, as null) under a point of the lanes canvas, CSS pixels. */
function laneAt(y) {
  const i = Math.floor((y - lanesTop) / laneHeight);
  return i >= 0 && i < laneOf.length ? laneOf[i] : null;
}
function frameAtX(x) {
  const n = Math.round(((x - margin.left) / (width - margin.left - margin.right)) * (frames - 1));
  return Math.min(frames - 1, Math.max(0, n));
}
if (lanesCanvas) {
  lanesCanvas.addEventListener('click', (e) => {
    const r = lanesCanvas.getBoundingClientRect();
    setFrame(frameAtX(((e.clientX - r.left) * width) / r.width));
  });
  lanesCanvas.addEventListener('mousemove', (e) => {
    const r = lanesCanvas.getBoundingClientRect();
    const n = frameAtX(((e.clientX - r.left) * width) / r.width);
    const lane = laneAt(e.clientY - r.top);
    lanesCanvas.title = lane
      ? `${lane.joint} ${lane.channels}: ${lane.keys.length} keys${lane.keys.includes(n) ? ` · a key at frame ${n}` : ''}`
      : `frame ${n}: ${keyedGroups[n]} of ${groups.length} groups have a key`;
  });
}

// ---- the strip of key poses, seen as the 3D view first sees them ----
const strip = document.getElementById('strip');
const right = new THREE.Vector3(look.z, 0, -look.x).normalize();
function sketch(canvas, points) {
  const g = canvas.getContext('2d');
  const xs = points.map((p) => p.x * right.x + p.z * right.z);
  const ys = points.map((p) => p.y);
  const [dx, dy] = [drawnPoints.map((i) => xs[i]), drawnPoints.map((i) => ys[i])];
  const [x0, x1, y0, y1] = [Math.min(...dx), Math.max(...dx), Math.min(...dy), Math.max(...dy)];
  const s = (0.85 * canvas.height) / Math.max(y1 - y0, x1 - x0, 1e-9);
  const cx = (x0 + x1) / 2;
  g.strokeStyle = '#28408c';
  g.lineWidth = 1.5;
  for (const [a, b] of bones) {
    g.beginPath();
    g.moveTo(canvas.width / 2 + (xs[a] - cx) * s, canvas.height * 0.93 - (ys[a] - y0) * s);
    g.lineTo(canvas.width / 2 + (xs[b] - cx) * s, canvas.height * 0.93 - (ys[b] - y0) * s);
    g.stroke();
  }
}
for (const k of posesShown) {
  const cell = document.createElement('button');
  cell.className = 'key';
  cell.dataset.frame = k;
  cell.title = `key frame ${k} (${(k * header.frame_time).toFixed(2)} s)`;
  const c = document.createElement('canvas');
  c.width = 72;
  c.height = 90;
  sketch(c, pose(original, k));
  const label = document.createElement('span');
  label.textContent = k;
  cell.append(c, label);
  cell.addEventListener('click', () => setFrame(k));
  strip.appendChild(cell);
}

// ---- controls and playback ----
const scrubber = document.getElementById('scrubber');
const frameLabel = document.getElementById('frame');
const playButton = document.getElementById('play');
const speed = document.getElementById('speed');
const ghostToggle = document.getElementById('ghost');
const followToggle = document.getElementById('follow');
const followed = controls.target.clone();
scrubber.max = frames - 1;
let current = 0;
let playing = false;
let clock = 0;
let last = null;

function render() {
  renderer.render(scene, camera);
}
window.addEventListener('resize', () => {
  resize();
  sizeTimeline();
  sizeLanes();
  setFrame(current);
});
resize();
sizeTimeline();
sizeLanes();

// ---- the address: #frame=N is file frame N; the hash follows the frame
// shown (a quarter second after it settles, so scrubbing and playing do not
// flood the browser's history calls) ----
/** The frame a URL hash names, or null. */
function hashFrame() {
  const m = /^#frame=(\d+)$/.exec(window.location.hash);
  return m ? Math.min(frames - 1, Number(m[1])) : null;
}
let hashTimer = null;
function noteFrameInHash() {
  clearTimeout(hashTimer);
  hashTimer = setTimeout(() => {
    if (playing || hashFrame() === current) return;
    try {
      history.replaceState(null, '', `#frame=${current}`);
    } catch (e) {
      // Some file:// setups refuse history calls; the link beside the frame still works.
    }
  }, 250);
}
window.addEventListener('hashchange', () => {
  const n = hashFrame();
  if (n !== null && n !== current) setFrame(n);
});

/** Shows frame n: both figures, the scrubber, the timeline. */
function setFrame(n) {
  current = Math.min(frames - 1, Math.max(0, Math.round(n)));
  const points = pose(original, current);
  solid.set(points);
  if (followToggle.checked) {
    // Keep the figure's root where it was on screen: camera and target move with it.
    const at = points[figureRoot].clone().multiplyScalar(scale);
    const shift = at.clone().sub(followed);
    camera.position.add(shift);
    controls.target.add(shift);
    controls.update();
    followed.copy(at);
  }
  ghost.set(pose(rebuilt, current));
  scrubber.value = current;
  const keyNote = groups
    ? keyedGroups[current]
      ? ` · a key in ${keyedGroups[current]} of ${groups.length} groups`
      : ''
    : keys.includes(current)
      ? ' · key'
      : '';
  const outside = current < firstFrame || current > lastFrame ? ' · outside the frames measured' : '';
  frameLabel.textContent = `frame ${current} · ${(current * header.frame_time).toFixed(2)} s · error ${errorCm[current].toFixed(2)} cm${keyNote}${outside}`;
  const link = document.createElement('a');
  link.id = 'frame-link';
  link.href = `#frame=${current}`;
  link.textContent = 'link to this frame';
  frameLabel.append(link);
  for (const el of strip.querySelectorAll('.key')) el.classList.toggle('on', Number(el.dataset.frame) === current);
  drawTimeline(current);
  drawLanes(current);
  render();
  noteFrameInHash();
}

/** Where point `i` of the original (or the ghost) is drawn now: CSS pixels of the 3D view. */
function projected(i, which = 'original') {
  const [x, y, z] = (which === 'ghost' ? ghost : solid).drawn[i];
  const v = new THREE.Vector3(x * scale, y * scale, z * scale).project(camera);
  const r = renderer.domElement.getBoundingClientRect();
  return { x: ((v.x + 1) / 2) * r.width, y: ((1 - v.y) / 2) * r.height, width: r.width, height: r.height, depth: v.z };
}

/**
 * Moves the camera back along its line of sight, looking at the same
 * point, until every point of both figures is well inside the view (within
 * 88% of its half-width and half-height and in front of the camera). The
 * target stays, so following keeps the root where it was.
 */
function keepInView() {
  const points = [...solid.drawn, ...ghost.drawn].map(([x, y, z]) => new THREE.Vector3(x * scale, y * scale, z * scale));
  const away = camera.position.clone().sub(controls.target);
  for (let i = 0; i < 60; i++) {
    camera.updateMatrixWorld();
    const inside = points.every((p) => {
      const v = p.clone().project(camera);
      return Math.abs(v.x) <= 0.88 && Math.abs(v.y) <= 0.88 && v.z > -1 && v.z < 1;
    });
    if (inside) break;
    away.multiplyScalar(1.15);
    camera.position.copy(controls.target).add(away);
  }
  controls.update();
  render();
}
scrubber.addEventListener('input', () => {
  playing = false;
  playButton.textContent = 'Play';
  setFrame(Number(scrubber.value));
});
playButton.addEventListener('click', () => {
  playing = !playing;
  playButton.textContent = playing ? 'Pause' : 'Play';
  last = null;
  // From a frame outside those measured, play starts at the first.
  const from = current < firstFrame || current > lastFrame ? firstFrame : current;
  clock = from * header.frame_time;
  if (!playing) noteFrameInHash();
});
followToggle.addEventListener('change', () => {
  followed.copy(pose(original, current)[figureRoot]).multiplyScalar(scale);
  if (followToggle.checked) {
    // Start following from the figure's root, the camera as far as before.
    const shift = followed.clone().sub(controls.target);
    camera.position.add(shift);
    controls.target.add(shift);
    controls.update();
  }
  render();
});
ghostToggle.addEventListener('change', () => {
  ghost.lines.visible = ghostToggle.checked;
  ghost.dots.visible = ghostToggle.checked;
  render();
});
// The worst frame, with its worst joint (and both whole figures) in view.
document.getElementById('worst').addEventListener('click', () => {
  setFrame(worst);
  keepInView();
});
document.getElementById('worst').textContent = `worst frame ${worst} (${header.position_max.distance_cm.toFixed(1)} cm, ${header.position_max.joint})`;
controls.addEventListener('change', render);

function tick(now) {
  if (playing) {
    if (last !== null) {
      clock += ((now - last) / 1000) * Number(speed.value);
      // Playback loops over the frames measured.
      const span = lastFrame - firstFrame + 1;
      const n = firstFrame + (((Math.floor(clock / header.frame_time) - firstFrame) % span) + span) % span;
      if (n !== current) setFrame(n);
    }
    last = now;
  }
  requestAnimationFrame(tick);
}

/** Pixels of the 3D view that differ from the background. */
function paintedPixels() {
  const c = document.createElement('canvas');
  c.width = renderer.domElement.width;
  c.height = renderer.domElement.height;
  const g = c.getContext('2d');
  g.drawImage(renderer.domElement, 0, 0);
  const d = g.getImageData(0, 0, c.width, c.height).data;
  const hex = scene.background.getHex();
  const [r, gg, b] = [(hex >> 16) & 255, (hex >> 8) & 255, hex & 255];
  let count = 0;
  for (let i = 0; i < d.length; i += 4) {
    if (Math.abs(d[i] - r) + Math.abs(d[i + 1] - gg) + Math.abs(d[i + 2] - b) > 24) count++;
  }
  return count;
}

window.gwoKeys = {
  header,
  keys,
  frames,
  setFrame,
  get frame() {
    return current;
  },
  /** The joint positions drawn now, file units: the original and the ghost. */
  drawn: () => ({ original: solid.drawn, ghost: ghost.drawn }),
  paintedPixels,
  /** The first and last frames the report measured. */
  range: [firstFrame, lastFrame],
  /** The frames of the pose strip. */
  poses: posesShown,
  /** The point index of the report's worst joint (position_max.joint). */
  worstPoint: pointNames.indexOf(header.position_max.joint),
  projected,
  keepInView,
  /** The lanes drawn (per-channel reports): joint, channels, keys, top (CSS pixels), and the frame scale. */
  lanes: () => ({
    lanes: laneOf.map(({ joint, channels, keys, top }) => ({ joint, channels, keys, top })),
    height: laneHeight,
  }),
  laneX: (n) => xOf(n),
  /** Where the camera looks from and at, metres. */
  camera: () => ({ position: camera.position.toArray(), target: controls.target.toArray() }),
  /** Puts the camera at `position`, looking at `target` (metres). */
  look(position, target) {
    camera.position.fromArray(position);
    controls.target.fromArray(target);
    controls.update();
    render();
  },
  play: () => !playing && playButton.click(),
  pause: () => playing && playButton.click(),
};

setFrame(hashFrame() ?? firstFrame);
requestAnimationFrame(() => {
  render();
  document.documentElement.dataset.gwoKeysReady = String(keys.length);
  requestAnimationFrame(tick);
});
