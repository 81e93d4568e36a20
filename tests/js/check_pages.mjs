// Opens gwo-keys pages in a real browser and checks what a user would see.
//
//   node check_pages.mjs --browser chromium|firefox --shots DIR SPEC.json
//
// SPEC.json, written by tests/browser.rs:
//   { "pages":     [{ "html", "name", "count", "keys", "worst", "position_max", "height" }],
//     "galleries": [{ "index", "name", "clips": [names], "failed": [names] }] }
// with lengths in the clip's file units. Prints one JSON line per page with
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
async function open(browser, file, where) {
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
  await page.goto(pathToFileURL(file).href);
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
  }));
  measured.painted_pixels = state.painted;
  if (JSON.stringify(state.keys) !== JSON.stringify(spec.keys)) fail(where, `keys ${state.keys} != report ${spec.keys}`);
  if (state.painted < 200) fail(where, `only ${state.painted} pixels drawn in the 3D view`);

  // At every key the ghost is the original.
  let atKeys = 0;
  for (const k of spec.keys) {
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
  const target = spec.keys[Math.floor(spec.keys.length / 2)];
  await page.click(`#strip .key[data-frame="${target}"]`);
  const afterKey = await page.evaluate(() => ({
    frame: window.gwoKeys.frame,
    scrubber: Number(document.getElementById('scrubber').value),
    on: [...document.querySelectorAll('#strip .key.on')].map((e) => Number(e.dataset.frame)),
  }));
  if (afterKey.frame !== target || afterKey.scrubber !== target)
    fail(where, `clicking key ${target} left the frame at ${afterKey.frame}, the scrubber at ${afterKey.scrubber}`);
  if (JSON.stringify(afterKey.on) !== JSON.stringify([target])) fail(where, `highlighted keys ${afterKey.on}`);
  await page.click('#worst');
  const afterWorst = await page.evaluate(() => Number(document.getElementById('scrubber').value));
  if (afterWorst !== spec.worst) fail(where, `the worst-frame button moved the scrubber to ${afterWorst}, not ${spec.worst}`);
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
  for (const n of [spec.keys[0], spec.worst, spec.keys[spec.keys.length - 1]]) {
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

  for (const e of errors) fail(where, `console error: ${e}`);
  await page.close();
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
  for (const p of spec.pages ?? []) console.log(JSON.stringify(await checkViewer(browser, p)));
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
