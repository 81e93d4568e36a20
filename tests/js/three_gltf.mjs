// Loads glTF files with three.js's GLTFLoader in headless Chromium and
// records the pose it plays: for each file, the world position of every
// named node at every time asked, with the file's animation played by an
// AnimationMixer. tests/gltf_clients.rs writes the spec and reads the result.
//
//   node tests/js/three_gltf.mjs SPEC.json OUT.json
//
// SPEC.json: [{ "glb": path, "names": [node names], "times": [seconds],
//              "animation": index (optional; else the file must have one),
//              "space": node name (optional; positions in that node's space, else the world's) }]
//            A name "#N" is node N of the file (for nodes without names).
// OUT.json:  [{ "glb", "three": revision, "positions": [[[x, y, z] per name] per time] }]
//
// The page and three.js are served to the browser from memory by request
// interception (no server, no network): three from tests/js/node_modules.

import { readFileSync, writeFileSync } from 'node:fs';
import { dirname, join, normalize } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = dirname(fileURLToPath(import.meta.url));
const threeRoot = join(here, 'node_modules', 'three');
const [specPath, outPath] = process.argv.slice(2);
const spec = JSON.parse(readFileSync(specPath, 'utf8'));
const origin = 'http://gwo-keys.test';

const page_html = `<!doctype html><html><head><script type="importmap">
{ "imports": { "three": "/three/build/three.module.js", "three/addons/": "/three/examples/jsm/" } }
</script></head><body><script type="module">
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
window.poses = async (url, names, times, animation, space) => {
  const gltf = await new GLTFLoader().loadAsync(url);
  const scene = gltf.scene;
  const byIndex = new Map();
  scene.traverse((o) => {
    const a = gltf.parser.associations.get(o);
    if (a && a.nodes !== undefined && !byIndex.has(a.nodes)) byIndex.set(a.nodes, o);
  });
  const find = (n) => n.startsWith('#')
    ? byIndex.get(Number(n.slice(1)))
    : scene.getObjectByName(n) ?? scene.getObjectByName(THREE.PropertyBinding.sanitizeNodeName(n));
  const nodes = names.map((n) => {
    const node = find(n);
    if (!node) throw new Error('no node named ' + n);
    return node;
  });
  const mixer = new THREE.AnimationMixer(scene);
  if (animation == null && gltf.animations.length !== 1) throw new Error(gltf.animations.length + ' animations');
  const clip = gltf.animations[animation ?? 0];
  if (!clip) throw new Error('no animation ' + animation);
  const action = mixer.clipAction(clip);
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;
  action.play();
  const v = new THREE.Vector3();
  const frame = space == null ? null : find(space);
  if (space != null && !frame) throw new Error('no node named ' + space);
  const inverse = new THREE.Matrix4();
  const positions = times.map((t) => {
    mixer.setTime(t);
    scene.updateMatrixWorld(true);
    if (frame) inverse.copy(frame.matrixWorld).invert();
    return nodes.map((n) => {
      n.getWorldPosition(v);
      if (frame) v.applyMatrix4(inverse);
      return v.toArray();
    });
  });
  return { three: THREE.REVISION, positions };
};
window.ready = true;
</script></body></html>`;

const browser = await chromium.launch({
  executablePath: process.env.GWO_CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-background-networking'],
});
try {
  const context = await browser.newContext();
  const files = new Map(spec.map((s, i) => [`/clip${i}.glb`, s.glb]));
  await context.route('**/*', (route) => {
    const url = new URL(route.request().url());
    if (url.origin !== origin) return route.abort();
    if (url.pathname === '/') return route.fulfill({ body: page_html, contentType: 'text/html' });
    if (files.has(url.pathname)) {
      return route.fulfill({ body: readFileSync(files.get(url.pathname)), contentType: 'model/gltf-binary' });
    }
    if (url.pathname.startsWith('/three/')) {
      const file = normalize(join(threeRoot, url.pathname.slice('/three/'.length)));
      if (!file.startsWith(threeRoot)) return route.abort();
      return route.fulfill({ body: readFileSync(file), contentType: 'text/javascript' });
    }
    return route.fulfill({ status: 404, body: 'not found' });
  });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(origin + '/');
  await page.waitForFunction(() => window.ready === true, null, { timeout: 30000 });
  const results = [];
  for (const [i, s] of spec.entries()) {
    const r = await page.evaluate(
      ([url, names, times, animation, space]) => window.poses(url, names, times, animation, space),
      [`/clip${i}.glb`, s.names, s.times, s.animation ?? null, s.space ?? null],
    );
    results.push({ glb: s.glb, ...r });
    console.log(`three_gltf: ${s.glb}: ${s.names.length} nodes at ${s.times.length} times (three r${r.three})`);
  }
  if (errors.length) throw new Error('page errors: ' + errors.join('; '));
  writeFileSync(outPath, JSON.stringify(results));
} finally {
  await browser.close();
}
