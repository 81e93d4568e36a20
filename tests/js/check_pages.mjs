// Opens gwo-keys pages in a real browser and checks what a user would see.
//
//   node check_pages.mjs --browser chromium|firefox --shots DIR SPEC.json
//
// SPEC.json, written by tests/browser.rs:
//   { "pages":     [{ "html", "name", "count", "keys", "worst", "position_max", "height",
//                     "first", "poses", "whole", "groups", "hash_frame", "fill_like" }],
//     "galleries": [{ "index", "name", "clips": [names], "failed": [names] }] }
// with lengths in the clip's file units: "first" the frame the page must open
// on, "poses" the frames its pose strip must show, "whole" the frames where
// the ghost must be the original (every key, or for per-channel keys the
// frames every group keys), "groups" (per-channel) each group's keys, which
// the lanes must draw, "hash_frame" a frame to open with #frame=N, and
// "fill_like" the name of an earlier page whose figure this one's must fill
// the view's height as much as, within 10% (one clip in other units). Prints one JSON line per page with
// what it measured, then "ok" or the failures; exits 1 on any failure.
//
// Chromium is driven by playwright-core (WebGL on SwiftShader, headless);
// Firefox ESR by puppeteer-core over WebDriver BiDi, not headless, so run it
// under xvfb-run: headless Firefox has no WebGL here.

import { existsSync, mkdirSync, mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const args = process.argv.slice(2);
const option = (name, fallback) => {
  const i = args.indexOf(name);
  if (i < 0) return fallback;
  const [value] = args.splice(i, 2).slice(1);
  return value;
};
const browserName = option('--browser', 'chromium');
const shots = resolve(option('--shots', 'target/browser'));
const spec = JSON.parse(readFileSync(args[0], 'utf8'));
mkdirSync(shots, { recursive: true });

const failures = [];
const fail = (where, what) => failures.push(`${where}: ${what}`);
const READY_TIMEOUT = 60_000;

// ---- one driver interface over both libraries ----
async function launch() {
  if (browserName === 'chromium') {
    const { chromium } = await import('playwright-core');
    const profile = mkdtempSync(join(tmpdir(), 'gwo-chromium-'));
    const context = await chromium.launchPersistentContext(profile, {
      executablePath: process.env.GWO_CHROMIUM || '/usr/bin/chromium',
      headless: true,
      viewport: { width: 1280, height: 900 },
      offline: true,
      args: [
        '--no-sandbox',
        '--disable-gpu',
        '--disable-quic',
        '--no-first-run',
        '--disable-background-networking',
        '--disable-component-update',
        '--disable-sync',
      ],
    });
    return {
      newPage: async () => context.newPage(),
      close: async () => {
        await context.close();
        rmSync(profile, { recursive: true, force: true });
      },
      version: context.browser()?.version() ?? 'chromium',
    };
  }
  if (browserName === 'firefox') {
    const puppeteer = (await import('puppeteer-core')).default;
    const browser = await puppeteer.launch({
      browser: 'firefox',
      executablePath: process.env.GWO_FIREFOX || '/usr/bin/firefox-esr',
      protocol: 'webDriverBiDi',
      headless: false,
      defaultViewport: { width: 1280, height: 900 },
    });
    return {
      newPage: async () => browser.newPage(),
      close: async () => browser.close(),
      version: await browser.version(),
    };
  }
  throw new Error(`unknown --browser ${browserName}`);
}

/** Opens `file`, collecting console errors, and waits for the ready marker. */
async function open(browser, file, where, hash = '') {
  const page = await browser.newPage();
  const errors = [];
  page.on('console', (m) => {
    const type = typeof m.type === 'function' ? m.type() : m.type;
    if (type === 'error') errors.push(m.text());
  });
  page.on('pageerror', (e) => errors.push(String(e)));
  // A page works offline: it asks for nothing but itself, its shared
  // script, its thumbnails, and the Blob URLs it makes.
  page.on('request', (r) => {
    const url = r.url();
    if (!/^(file|blob|data):/.test(url)) errors.push(`asked the network for ${url}`);
  });
  const started = Date.now();
  await page.goto(pathToFileURL(file).href + hash);
  let ready = null;
  try {
    await page.waitForFunction(
      () => document.documentElement.dataset.gwoKeysReady || document.documentElement.dataset.gwoKeysError,
      undefined,
      { timeout: READY_TIMEOUT },
    );
    ready = await page.evaluate(() => ({
      ready: document.documentElement.dataset.gwoKeysReady ?? null,
      error: document.documentElement.dataset.gwoKeysError ?? null,
    }));
  } catch (e) {
    fail(where, `not ready after ${READY_TIMEOUT / 1000} s (${e.message.split('\n')[0]})`);
  }
  return { page, errors, ready, ms: Date.now() - started };
}

/** Waits two animation frames, so what was drawn has reached the screen. */
const settle = (page) =>
  page.evaluate(() => new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done))));

const distance = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
const largestGap = (drawn) => Math.max(0, ...drawn.original.map((p, i) => distance(p, drawn.ghost[i])));

async function checkViewer(browser, spec) {
  const where = `${browserName} ${spec.name}`;
  const { page, errors, ready, ms } = await open(browser, spec.html, where);
  const measured = { page: spec.name, browser: browserName, ready_ms: ms };
  if (!ready) return measured;
  if (ready.error) fail(where, `page error: ${ready.error}`);
  if (ready.ready !== String(spec.count)) fail(where, `ready marker ${ready.ready}, report count ${spec.count}`);

  const state = await page.evaluate(() => ({
    keys: window.gwoKeys.keys,
    frames: window.gwoKeys.frames,
    painted: window.gwoKeys.paintedPixels(),
    points: window.gwoKeys.drawn().original.length,
    frame: window.gwoKeys.frame,
    scrubber: Number(document.getElementById('scrubber').value),
    // How much of the view's height the figure (its points drawn) fills now.
    fill: (() => {
      const drawn = window.gwoKeys.header.drawn.flatMap((d, i) => (d ? [i] : []));
      const ys = drawn.map((i) => window.gwoKeys.projected(i).y);
      return (Math.max(...ys) - Math.min(...ys)) / window.gwoKeys.projected(0).height;
    })(),
    strip: {
      poses: document.getElementById('strip').dataset.keyPoses,
      cells: [...document.querySelectorAll('#strip .key')].map((e) => Number(e.dataset.frame)),
      rule: document.getElementById('strip').title,
    },
  }));
  measured.painted_pixels = state.painted;
  measured.fill = state.fill;
  if (JSON.stringify(state.keys) !== JSON.stringify(spec.keys)) fail(where, `keys ${state.keys} != report ${spec.keys}`);
  if (state.painted < 200) fail(where, `only ${state.painted} pixels drawn in the 3D view`);
  // It opens on the first frame the report measured.
  if (state.frame !== spec.first || state.scrubber !== spec.first)
    fail(where, `opened on frame ${state.frame} (scrubber ${state.scrubber}), the report's range starts at ${spec.first}`);
  if (!(state.fill > 0.25 && state.fill < 1)) fail(where, `the figure fills ${state.fill} of the view's height`);
  // The pose strip: the poses the library's rule picks, as many as it says.
  measured.key_poses = state.strip.poses;
  if (state.strip.poses !== String(spec.poses.length))
    fail(where, `data-key-poses is ${state.strip.poses}, the rule gives ${spec.poses.length}`);
  if (JSON.stringify(state.strip.cells) !== JSON.stringify(spec.poses))
    fail(where, `the strip shows ${state.strip.cells}, the rule gives ${spec.poses}`);
  if (!state.strip.rule.startsWith('Key poses shown: ')) fail(where, `the strip's title does not state its rule: ${state.strip.rule}`);

  // Per-channel: a lane per group, each drawing that group's keys.
  const lanes = await page.evaluate(() => {
    const canvas = document.getElementById('lanes');
    if (!canvas) return null;
    const { lanes, height } = window.gwoKeys.lanes();
    const ratio = canvas.width / canvas.clientWidth;
    const g = canvas.getContext('2d');
    const ink = (x, y) => {
      const [r, , b] = g.getImageData(Math.floor(x * ratio), Math.floor(y * ratio), 1, 1).data;
      return r < 120 && b > 100; // the keys' blue, not the lane's grey or white
    };
    // Every key is inked at its frame (but under the cursor, a dark line
    // over every lane); a frame with no key within two frames is not.
    const now = window.gwoKeys.frame;
    const underCursor = (n) => Math.abs(window.gwoKeys.laneX(n) - window.gwoKeys.laneX(now)) < 2;
    const checks = lanes.map((lane) => {
      const mid = lane.top + height / 2 - 0.5;
      const missing = lane.keys.filter((k) => !underCursor(k) && !ink(window.gwoKeys.laneX(k), mid));
      const gaps = [];
      for (let n = 2; n + 2 < window.gwoKeys.frames && gaps.length < 5; n++) {
        if (!underCursor(n) && !lane.keys.some((k) => Math.abs(k - n) <= 2)) gaps.push(n);
      }
      const inked = gaps.filter((n) => ink(window.gwoKeys.laneX(n), mid));
      return { missing: missing.length, inked: inked.length };
    });
    return { count: canvas.dataset.lanes, lanes, checks };
  });
  if (spec.groups) {
    if (!lanes) fail(where, 'no lanes for a per-channel report');
    else {
      measured.lanes = lanes.lanes.length;
      if (lanes.count !== String(spec.groups.length) || lanes.lanes.length !== spec.groups.length)
        fail(where, `${lanes.lanes.length} lanes (data-lanes ${lanes.count}), ${spec.groups.length} groups`);
      spec.groups.forEach((keys, i) => {
        if (JSON.stringify(lanes.lanes[i]?.keys) !== JSON.stringify(keys)) fail(where, `lane ${i} keys differ from its group's`);
      });
      const missing = lanes.checks.reduce((a, c) => a + c.missing, 0);
      const inked = lanes.checks.reduce((a, c) => a + c.inked, 0);
      if (missing > 0) fail(where, `${missing} keys not drawn in their lanes`);
      if (inked > 0) fail(where, `${inked} frames without a key drawn as keys`);
    }
  } else if (lanes) fail(where, 'lanes on a whole-pose report');

  // Where the ghost must be the original: every key (whole-pose), or
  // where every group has a key (per-channel).
  let atKeys = 0;
  for (const k of spec.whole) {
    const drawn = await page.evaluate((n) => {
      window.gwoKeys.setFrame(n);
      return window.gwoKeys.drawn();
    }, k);
    atKeys = Math.max(atKeys, largestGap(drawn));
  }
  measured.key_gap = atKeys / spec.height;
  if (!(atKeys <= 1e-6 * spec.height)) fail(where, `ghost and original differ by ${atKeys} at a key (height ${spec.height})`);

  // At the worst frame they differ by the report's position_max.
  const worstDrawn = await page.evaluate((n) => {
    window.gwoKeys.setFrame(n);
    return window.gwoKeys.drawn();
  }, spec.worst);
  const worstGap = largestGap(worstDrawn);
  measured.worst_gap = worstGap;
  measured.position_max = spec.position_max;
  if (!(Math.abs(worstGap - spec.position_max) <= 1e-5 * spec.height))
    fail(where, `at the worst frame ${spec.worst} the figures differ by ${worstGap}, the report says ${spec.position_max}`);

  // Clicking a key in the strip moves the scrubber there; so does the worst-frame button.
  const target = spec.poses[Math.floor(spec.poses.length / 2)];
  await page.click(`#strip .key[data-frame="${target}"]`);
  const afterKey = await page.evaluate(() => ({
    frame: window.gwoKeys.frame,
    scrubber: Number(document.getElementById('scrubber').value),
    on: [...document.querySelectorAll('#strip .key.on')].map((e) => Number(e.dataset.frame)),
  }));
  if (afterKey.frame !== target || afterKey.scrubber !== target)
    fail(where, `clicking key ${target} left the frame at ${afterKey.frame}, the scrubber at ${afterKey.scrubber}`);
  if (JSON.stringify(afterKey.on) !== JSON.stringify([target])) fail(where, `highlighted keys ${afterKey.on}`);
  // Following, with the camera zoomed in close, the worst-frame button
  // still shows the worst joint, of both figures, inside the view.
  await page.evaluate(() => {
    const follow = document.getElementById('follow');
    if (!follow.checked) follow.click();
    const { position, target } = window.gwoKeys.camera();
    window.gwoKeys.look(
      position.map((p, i) => target[i] + 0.12 * (p - target[i])),
      target,
    );
  });
  await page.click('#worst');
  const afterWorst = await page.evaluate(() => ({
    scrubber: Number(document.getElementById('scrubber').value),
    point: window.gwoKeys.worstPoint,
    original: window.gwoKeys.projected(window.gwoKeys.worstPoint),
    ghost: window.gwoKeys.projected(window.gwoKeys.worstPoint, 'ghost'),
  }));
  if (afterWorst.scrubber !== spec.worst) fail(where, `the worst-frame button moved the scrubber to ${afterWorst.scrubber}, not ${spec.worst}`);
  if (afterWorst.point < 0) fail(where, 'the worst joint is not a point of the figure');
  for (const which of ['original', 'ghost']) {
    const p = afterWorst[which];
    measured[`worst_${which}_at`] = [Math.round(p.x), Math.round(p.y)];
    if (!(p.x >= 0 && p.x <= p.width && p.y >= 0 && p.y <= p.height && p.depth < 1))
      fail(where, `after the worst-frame button the worst joint of the ${which} is at (${p.x}, ${p.y}), outside the ${p.width}x${p.height} view`);
  }
  await page.evaluate(() => document.getElementById('follow').checked && document.getElementById('follow').click());
  await settle(page);
  await page.screenshot({ path: join(shots, `${browserName}-${spec.name}-worst.png`) });

  // Play moves the frame on; pause stops it.
  await page.evaluate(() => window.gwoKeys.setFrame(0));
  await page.click('#play');
  await page.waitForFunction(() => window.gwoKeys.frame > 2, undefined, { timeout: 10_000 }).catch(() => {});
  await page.click('#play');
  const played = await page.evaluate(() => window.gwoKeys.frame);
  measured.played_to = played;
  if (!(played > 2)) fail(where, `playing for a while reached frame ${played}`);
  // Following, the camera looks at the figure's root on every frame.
  const wasFollowing = await page.evaluate(() => document.getElementById('follow').checked);
  measured.follows = wasFollowing;
  if (wasFollowing) await page.click('#follow');
  await page.click('#follow');
  let drift = 0;
  for (const n of [spec.poses[0], spec.worst, spec.poses[spec.poses.length - 1]]) {
    const at = await page.evaluate((n) => {
      window.gwoKeys.setFrame(n);
      const { header } = window.gwoKeys;
      const root = window.gwoKeys.drawn().original[header.figure_root].map((v) => v * header.metres_per_unit);
      return { root, target: window.gwoKeys.camera().target };
    }, n);
    drift = Math.max(drift, distance(at.root, at.target));
  }
  if (!(drift < 1e-6)) fail(where, `following, the camera's target is ${drift} m off the figure's root`);
  if (!wasFollowing) await page.click('#follow');
  await page.evaluate((n) => window.gwoKeys.setFrame(n), target);
  await settle(page);
  await page.screenshot({ path: join(shots, `${browserName}-${spec.name}-key.png`) });

  // The hash follows the frame shown, and a hash change moves the frame.
  const followed = await page.evaluate(async (n) => {
    window.gwoKeys.setFrame(n);
    await new Promise((done) => setTimeout(done, 600));
    const hash = window.location.hash;
    window.location.hash = `#frame=${Math.max(0, n - 1)}`;
    await new Promise((done) => setTimeout(done, 100));
    return { hash, frame: window.gwoKeys.frame, link: document.getElementById('frame-link')?.getAttribute('href') };
  }, spec.worst);
  if (followed.hash !== `#frame=${spec.worst}`) fail(where, `after frame ${spec.worst} the address ends in "${followed.hash}"`);
  if (followed.frame !== Math.max(0, spec.worst - 1)) fail(where, `#frame=${spec.worst - 1} set by hand shows frame ${followed.frame}`);
  if (followed.link !== `#frame=${Math.max(0, spec.worst - 1)}`) fail(where, `the frame's link is ${followed.link}`);

  for (const e of errors) fail(where, `console error: ${e}`);
  await page.close();

  // A link to a frame opens there.
  if (spec.hash_frame !== undefined) {
    const linked = await open(browser, spec.html, `${where}#frame=${spec.hash_frame}`, `#frame=${spec.hash_frame}`);
    if (linked.ready) {
      const at = await linked.page.evaluate(() => ({
        frame: window.gwoKeys.frame,
        scrubber: Number(document.getElementById('scrubber').value),
      }));
      measured.hash_opened = at.frame;
      if (at.frame !== spec.hash_frame || at.scrubber !== spec.hash_frame)
        fail(where, `#frame=${spec.hash_frame} opened on frame ${at.frame} (scrubber ${at.scrubber})`);
      for (const e of linked.errors) fail(where, `console error: ${e}`);
    }
    await linked.page.close();
  }
  return measured;
}

async function checkGallery(browser, spec) {
  const where = `${browserName} gallery ${spec.name}`;
  const { page, errors, ready, ms } = await open(browser, spec.index, where);
  const measured = { gallery: spec.name, browser: browserName, ready_ms: ms };
  if (!ready) return measured;
  if (ready.ready !== String(spec.clips.length)) fail(where, `ready marker ${ready.ready}, ${spec.clips.length} clips`);
  const listed = await page.evaluate(() => ({
    cards: [...document.querySelectorAll('#cards .card')].map((c) => ({
      name: c.dataset.name,
      keys: c.dataset.keys,
      href: c.querySelector('a').href,
      thumb: c.querySelector('img').src,
      lazy: c.querySelector('img').loading,
    })),
    failed: [...document.querySelectorAll('#failed li')].map((li) => li.textContent),
  }));
  const names = listed.cards.map((c) => c.name).sort();
  if (JSON.stringify(names) !== JSON.stringify([...spec.clips].sort()))
    fail(where, `cards ${names.join(', ')}; expected ${[...spec.clips].sort().join(', ')}`);
  for (const f of spec.failed)
    if (!listed.failed.some((t) => t.startsWith(`${f}: `))) fail(where, `failure of ${f} not listed (${listed.failed})`);
  if (listed.failed.length !== spec.failed.length) fail(where, `${listed.failed.length} failures listed, ${spec.failed.length} expected`);
  for (const c of listed.cards) {
    for (const url of [c.href, c.thumb]) {
      if (!url.startsWith('file:') || !existsSync(fileURLToPath(url))) fail(where, `${c.name} links to ${url}, which is not there`);
    }
    if (c.lazy !== 'lazy') fail(where, `${c.name}'s thumbnail is not lazy`);
  }
  // Filtering by name and sorting by a number.
  const probe = spec.clips[0];
  await page.click('#name');
  await page.keyboard.type(probe);
  const filtered = await page.evaluate(() => [...document.querySelectorAll('#cards .card')].map((c) => c.dataset.name));
  if (!filtered.includes(probe) || filtered.some((n) => !n.toLowerCase().includes(probe.toLowerCase())))
    fail(where, `filtering by "${probe}" shows ${filtered}`);
  await page.evaluate(() => {
    const name = document.getElementById('name');
    name.value = '';
    name.dispatchEvent(new Event('input'));
    const sort = document.getElementById('sort');
    sort.value = 'frames';
    sort.dispatchEvent(new Event('input'));
  });
  const frames = await page.evaluate(() =>
    [...document.querySelectorAll('#cards .card .num')].map((e) => parseInt(e.textContent, 10)),
  );
  if (frames.some((f, i) => i > 0 && f < frames[i - 1])) fail(where, `sorted by frames: ${frames}`);
  await page.screenshot({ path: join(shots, `${browserName}-gallery-${spec.name}.png`), fullPage: true });

  // Every card opens its clip's page, and that page comes up.
  for (const c of listed.cards) {
    const file = fileURLToPath(c.href);
    const opened = await open(browser, file, `${where} → ${c.name}`);
    if (opened.ready && opened.ready.ready !== c.keys)
      fail(where, `${c.name}'s page ready marker ${opened.ready.ready}, its card says ${c.keys} keys`);
    for (const e of opened.errors) fail(`${where} → ${c.name}`, `console error: ${e}`);
    await opened.page.close();
  }
  measured.cards = listed.cards.length;
  for (const e of errors) fail(where, `console error: ${e}`);
  await page.close();
  return measured;
}

const browser = await launch();
try {
  console.log(JSON.stringify({ browser: browserName, version: browser.version }));
  const fills = {};
  for (const p of spec.pages ?? []) {
    const measured = await checkViewer(browser, p);
    console.log(JSON.stringify(measured));
    fills[p.name] = measured.fill;
    // The same clip in another unit fills the view as much, within 10%.
    const like = fills[p.fill_like];
    if (p.fill_like && !(Math.abs(measured.fill / like - 1) <= 0.1))
      fail(`${browserName} ${p.name}`, `the figure fills ${measured.fill} of the view's height, ${p.fill_like}'s ${like}`);
  }
  for (const g of spec.galleries ?? []) console.log(JSON.stringify(await checkGallery(browser, g)));
} catch (e) {
  fail(browserName, e.stack || String(e));
} finally {
  await browser.close();
}
if (failures.length) {
  for (const f of failures) console.log(`FAILED ${f}`);
  process.exit(1);
}
console.log('ok');
