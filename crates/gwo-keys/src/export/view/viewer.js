// The gwo-keys viewer: the clip's skeleton playing in 3D with the motion
// rebuilt from its keys drawn as a ghost over it, a timeline of the
// per-frame joint error with the keys marked, and a strip of the key
// poses. Loaded as a module after the page's boot script has set up
// `three` (an import map) and inflated the payload into GWO_PAYLOAD.
//
// Everything a test needs is on window.gwoKeys; when the first frame is
// drawn, document.documentElement.dataset.gwoKeysReady is the key count.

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

/** A skeleton drawn as line segments (bones) and small boxes (joints). */
function figure(color, opacity) {
  const positions = new Float32Array(bones.length * 6);
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  const material = new THREE.LineBasicMaterial({ color, transparent: opacity < 1, opacity });
  const lines = new THREE.LineSegments(geometry, material);
  const dots = new THREE.InstancedMesh(
    new THREE.BoxGeometry(0.025, 0.025, 0.025),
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

// Frame the whole motion: the bounding box of the root's path and the first pose.
const box = new THREE.Box3();
for (let n = 0; n < frames; n += Math.max(1, Math.floor(frames / 60))) {
  const points = pose(original, n);
  for (const i of drawnPoints) box.expandByPoint(points[i].clone().multiplyScalar(scale));
}
const centre = box.getCenter(new THREE.Vector3());
const size = box.getSize(new THREE.Vector3());
const reach = Math.max(size.x, size.y, size.z, 0.5);
/**
 * A floor grid of 50 cm squares, `cells` on a side, each line drawn in
 * one-square pieces. (Chromium's software renderer drops a whole line that
 * passes behind the camera, which a grid the camera stands over does; short
 * pieces lose only the few squares behind it.)
 */
function floorGrid(cells) {
  const half = (cells * 0.5) / 2;
  const points = [];
  for (let i = 0; i <= cells; i++) {
    const u = -half + i * 0.5;
    for (let k = 0; k < cells; k++) {
      const [a, b] = [-half + k * 0.5, -half + (k + 1) * 0.5];
      points.push(u, 0, a, u, 0, b, a, 0, u, b, 0, u);
    }
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.Float32BufferAttribute(points, 3));
  return new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ color: 0xd2d6de }));
}
const floor = floorGrid(2 * Math.ceil(reach * 2));
floor.position.set(centre.x, box.min.y, centre.z);
scene.add(floor);
// From the front-right and a little above, far enough to see the whole
// box; or, for a clip that travels far, close to the body and following it.
const look = new THREE.Vector3(0.5, 0.3, 0.81).normalize();
const distanceFor = (extent) => (0.5 * extent) / Math.sin((camera.fov * Math.PI) / 360);
const body = Math.max(header.height_m, 0.5);
const travels = Math.max(size.x, size.z) > 2.5 * body;
if (travels) {
  const start = pose(original, 0)[figureRoot].clone().multiplyScalar(scale);
  camera.position.copy(start).addScaledVector(look, distanceFor(1.25 * body));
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
const margin = { left: 44, right: 10, top: 8, bottom: 18 };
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
  tl.font = '11px sans-serif';
  tl.fillStyle = '#555';
  tl.textAlign = 'right';
  for (let i = 0; i <= 4; i++) {
    const v = (top * i) / 4;
    tl.fillText(v.toFixed(1), margin.left - 4, yOf(v) + 4);
  }
  tl.textAlign = 'center';
  const step = frameStep();
  for (let n = 0; n < frames; n += step) tl.fillText(String(n), xOf(n), height - 5);
  tl.textAlign = 'right';
  tl.fillText('frame', width - margin.right, height - 5);
  tl.save();
  tl.translate(10, margin.top + plot / 2);
  tl.rotate(-Math.PI / 2);
  tl.textAlign = 'center';
  tl.fillText('joint error, cm', 0, 0);
  tl.restore();
  tl.strokeStyle = '#e6a03c';
  for (const k of keys) {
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
for (const k of keys) {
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
  setFrame(current);
});
resize();
sizeTimeline();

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
  const isKey = keys.includes(current);
  frameLabel.textContent = `frame ${current} · ${(current * header.frame_time).toFixed(2)} s · error ${errorCm[current].toFixed(2)} cm${isKey ? ' · key' : ''}`;
  for (const el of strip.querySelectorAll('.key')) el.classList.toggle('on', Number(el.dataset.frame) === current);
  drawTimeline(current);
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
  clock = current * header.frame_time;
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
document.getElementById('worst').addEventListener('click', () => setFrame(worst));
document.getElementById('worst').textContent = `worst frame ${worst} (${header.position_max.distance_cm.toFixed(1)} cm, ${header.position_max.joint})`;
controls.addEventListener('change', render);

function tick(now) {
  if (playing) {
    if (last !== null) {
      clock += ((now - last) / 1000) * Number(speed.value);
      const n = Math.floor(clock / header.frame_time) % frames;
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

setFrame(0);
requestAnimationFrame(() => {
  render();
  document.documentElement.dataset.gwoKeysReady = String(keys.length);
  requestAnimationFrame(tick);
});
