// run.mjs — end-to-end tests of the photond web dashboard (web/) in headless Chromium (Debian's
// /usr/bin/chromium, driven by playwright-core; no browser is ever downloaded). Starts bin/photond
// on a free loopback port with bearer-token auth, a temporary data dir and --web-dir web, then
// does what a student would: types the token, submits cornell-specular at small settings, watches
// the progress bar, the live preview and the final image, opens layers, cancels a second job and
// submits invalid input; submits a scene with its files (file picker, folder, drag and drop, a
// zip) and sees what was uploaded. Also checks the static file server and the layers endpoint over plain
// HTTP. Screenshots go to tests/ui/artifacts/ (git-ignored). Prints "N passed, M failed" last and
// exits non-zero on any failure. Every wait is bounded.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import http from 'node:http';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const ROOT = path.resolve(HERE, '../..');
const PHOTOND = process.env.PHOTOND || path.join(ROOT, 'bin/photond');
const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
const ART = path.join(HERE, 'artifacts');
const TOKEN = 'lab-token-0123456789';
const SMALL = { width: 96, height: 96, spp: 16, fg: 16, global: 20000, caustic: 20000 };
// The progress test needs a render stage that lasts several of the page's 500 ms polls even on
// a fast machine (96x96 at 16 spp renders in 0.3 s, too quick to see the bar move).
const PROGRESS = { width: 192, height: 192, spp: 64, fg: 32, global: 20000, caustic: 20000 };

let pass = 0, fail = 0;
const results = [];
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'photond-ui.'));
let daemon = null, daemon2 = null, context = null;

function log(...a) { console.log(...a); }

async function test(name, fn, timeoutMs = 60000) {
  const t0 = Date.now();
  let timer;
  try {
    await Promise.race([fn(), new Promise((_, rej) => { timer = setTimeout(() => rej(new Error(`timed out after ${timeoutMs} ms`)), timeoutMs); })]);
    pass++;
    log(`ok   ${name} (${Date.now() - t0} ms)`);
    results.push([name, true]);
  } catch (e) {
    fail++;
    log(`FAIL ${name}: ${e && e.message ? e.message : e}`);
    results.push([name, false]);
  } finally {
    clearTimeout(timer);
  }
}

function check(cond, msg) { if (!cond) throw new Error(msg); }
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.listen(0, '127.0.0.1', () => { const p = s.address().port; s.close(() => resolve(p)); });
    s.on('error', reject);
  });
}

// A raw HTTP request (no path normalisation, unlike fetch).
function raw(port, method, p, headers = {}) {
  return new Promise((resolve, reject) => {
    const req = http.request({ host: '127.0.0.1', port, method, path: p, headers }, (res) => {
      const chunks = [];
      res.on('data', (c) => chunks.push(c));
      res.on('end', () => resolve({ status: res.statusCode, headers: res.headers, body: Buffer.concat(chunks) }));
    });
    req.setTimeout(20000, () => req.destroy(new Error('request timed out')));
    req.on('error', reject);
    req.end();
  });
}

// withToken: bearer auth on (--token-file). Each daemon has its own data dir.
async function startDaemon(withToken, name) {
  const port = await freePort();
  const tokenFile = path.join(tmp, 'token');
  fs.writeFileSync(tokenFile, `${TOKEN}\n`);
  const logFd = fs.openSync(path.join(tmp, 'daemon.log'), 'a');
  const child = spawn(PHOTOND, ['--listen', '127.0.0.1', '--port', String(port), '--threads', '2',
    '--data-dir', path.join(tmp, `data-${name}`), '--scenes', path.join(ROOT, 'scenes'), '--web-dir', path.join(ROOT, 'web'),
    ...(withToken ? ['--token-file', tokenFile] : [])], { stdio: ['ignore', logFd, logFd] });
  for (let i = 0; i < 100; i++) {
    try { if ((await raw(port, 'GET', '/v1/health')).status === 200) return { child, port }; } catch (e) { /* not yet */ }
    await sleep(100);
  }
  child.kill('SIGKILL');
  throw new Error(`photond did not come up; log:\n${fs.readFileSync(path.join(tmp, 'daemon.log'), 'utf8').slice(-2000)}`);
}

function cleanup() {
  for (const d of [daemon, daemon2]) if (d && d.child.exitCode === null) d.child.kill('SIGKILL');
  fs.rmSync(tmp, { recursive: true, force: true });
}

// Mean and spread of an <img>'s pixels (0..255 luminance), read through a canvas.
function imageStats(page, selector) {
  return page.evaluate(async (sel) => {
    const img = document.querySelector(sel);
    await img.decode();
    const c = document.createElement('canvas');
    c.width = img.naturalWidth;
    c.height = img.naturalHeight;
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let s = 0, s2 = 0, n = 0;
    for (let i = 0; i < d.length; i += 4) { const l = (d[i] + d[i + 1] + d[i + 2]) / 3; s += l; s2 += l * l; n++; }
    const mean = s / n;
    return { w: c.width, h: c.height, mean, std: Math.sqrt(Math.max(0, s2 / n - mean * mean)) };
  }, selector);
}

async function shot(page, name) {
  await page.screenshot({ path: path.join(ART, name), fullPage: true });
}

async function fillForm(page, o) {
  await page.goto(`${base()}/#/`);
  await page.waitForSelector('#scene_name option', { state: 'attached' });
  await page.check(`input[name=source][value=${o.json !== undefined ? 'json' : 'bundled'}]`);
  if (o.json !== undefined) await page.fill('#scene_json', o.json);
  else await page.selectOption('#scene_name', o.scene || 'cornell-specular');
  await page.selectOption('#integrator', o.integrator || '');
  for (const [id, v] of [['width', o.width], ['height', o.height], ['spp', o.spp], ['fg_rays', o.fg],
    ['photons_global', o.global], ['photons_caustic', o.caustic]])
    await page.fill(`#${id}`, v === undefined ? '' : String(v));
  await page.setChecked('#adaptive', !!o.adaptive);
}

let port = 0;
const base = () => `http://127.0.0.1:${port}`;
const auth = { Authorization: `Bearer ${TOKEN}` };

async function main() {
  fs.rmSync(ART, { recursive: true, force: true });
  fs.mkdirSync(ART, { recursive: true });
  if (!fs.existsSync(PHOTOND)) throw new Error(`${PHOTOND} is not built`);
  if (!fs.existsSync(CHROMIUM)) throw new Error(`${CHROMIUM} is missing (PHOTON_EXTRA_PKGS=chromium ./deploy/install-deps.sh)`);
  const { chromium } = await import('playwright-core');
  daemon = await startDaemon(true, 'auth');
  port = daemon.port;

  await test('static files: content types, cache validators, security headers', async () => {
    const want = { '/': 'text/html; charset=utf-8', '/index.html': 'text/html; charset=utf-8',
      '/app.js': 'text/javascript; charset=utf-8', '/style.css': 'text/css; charset=utf-8', '/favicon.svg': 'image/svg+xml' };
    for (const [p, ct] of Object.entries(want)) {
      const r = await raw(port, 'GET', p);
      check(r.status === 200, `${p}: status ${r.status}`);
      check(r.headers['content-type'] === ct, `${p}: content-type ${r.headers['content-type']}`);
      check(r.headers['cache-control'] === 'no-cache', `${p}: cache-control ${r.headers['cache-control']}`);
      check(/^"[0-9a-f]+-[0-9a-f]+"$/.test(r.headers.etag || ''), `${p}: etag ${r.headers.etag}`);
      check((r.headers['content-security-policy'] || '').includes("script-src 'self'"), `${p}: no CSP`);
      check(r.headers['x-content-type-options'] === 'nosniff', `${p}: no nosniff`);
      const again = await raw(port, 'GET', p, { 'If-None-Match': r.headers.etag });
      check(again.status === 304 && again.body.length === 0, `${p}: If-None-Match gave ${again.status}`);
    }
    const head = await raw(port, 'HEAD', '/app.js');
    check(head.status === 200 && head.body.length === 0, `HEAD /app.js: ${head.status}`);
  });

  await test('static files: no traversal, no hidden files, no listings; 404/405 as JSON', async () => {
    for (const p of ['/../Makefile', '/..%2fMakefile', '/%2e%2e/Makefile', '/web/../Makefile', '/.git/config',
      '/.gitignore', '//etc/passwd', '/scenes/', '/nope.html', '/a\\b', '/index.html/']) {
      const r = await raw(port, 'GET', p);
      check(r.status === 404, `${p}: status ${r.status}`);
      check(JSON.parse(r.body).error.code === 'not_found', `${p}: body ${r.body}`);
    }
    const post = await raw(port, 'POST', '/index.html');
    check(post.status === 405 && /GET/.test(post.headers.allow || ''), `POST /index.html: ${post.status}`);
    const api = await raw(port, 'GET', '/v1/jobs');
    check(api.status === 401, `/v1/jobs without a token: ${api.status} (the page is public, the API is not)`);
  });

  const userData = fs.mkdtempSync(path.join(tmp, 'chromium-'));
  context = await chromium.launchPersistentContext(userData, {
    executablePath: CHROMIUM, headless: true, viewport: { width: 1360, height: 900 },
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync'],
  });
  const page = context.pages()[0] || await context.newPage();
  const jsErrors = [];
  page.on('pageerror', (e) => jsErrors.push(String(e)));
  // network statuses are checked where they matter; everything else logged as an error counts
  page.on('console', (m) => { if (m.type() === 'error' && !/^Failed to load resource/.test(m.text())) jsErrors.push(m.text()); });
  page.setDefaultTimeout(20000);

  await test('the page asks for the token once and keeps it', async () => {
    await page.goto(`${base()}/`);
    await page.waitForSelector('#token-form:not([hidden])');
    await shot(page, '00-token.png');
    await page.fill('#token', TOKEN);
    await page.press('#token', 'Enter');
    await page.waitForSelector('#scene_name option[value=cornell-specular]', { state: 'attached' });
    await page.waitForSelector('#integrator option[value=photonmap]', { state: 'attached' });
    await page.reload();
    await page.waitForSelector('#scene_name option[value=cornell-specular]', { state: 'attached' });
    check(await page.isHidden('#token-form'), 'the token form came back after a reload');
    check(/photond \d/.test(await page.textContent('#health')), 'no health line');
  });

  let jobId = '';
  await test('submit cornell-specular (192x192, 64 spp); the progress bar moves; preview, then a final image that is not blank', async () => {
    await fillForm(page, { scene: 'cornell-specular', integrator: 'photonmap', ...PROGRESS, adaptive: true });
    await shot(page, '01-form.png');
    await page.click('#submit-btn');
    await page.waitForURL(/#\/jobs\//);
    jobId = decodeURIComponent(page.url().split('#/jobs/')[1]);
    const seen = new Set();
    let sawPreview = false, sawPhaseShot = false;
    const t0 = Date.now();
    for (;;) {
      check(Date.now() - t0 < 150000, `job did not finish; progress seen: ${[...seen].join(' | ')}`);
      const s = await page.evaluate(() => ({
        state: document.getElementById('job-state').textContent,
        value: document.getElementById('job-progress').value,
        text: document.getElementById('job-progress-text').textContent,
        kind: document.getElementById('job-image').dataset.kind || '',
      }));
      seen.add(`${s.text}`);
      if (!sawPhaseShot && /photons|irradiance|rendering/.test(s.text)) { sawPhaseShot = true; await shot(page, '02-progress.png'); }
      if (s.kind === 'preview' && !sawPreview) { sawPreview = true; await shot(page, '03-preview.png'); }
      if (s.state === 'failed') throw new Error(`the job failed: ${await page.textContent('#job-error')}`);
      if (s.state === 'done' && s.kind === 'final') break;
      await sleep(100);
    }
    const texts = [...seen];
    log(`     progress seen: ${texts.join(' | ')}`);
    check(texts.length >= 3, `the progress text changed only ${texts.length} times`);
    check(texts.some((t) => /^(photons|irradiance|rendering|writing) \d+%/.test(t)), 'no running phase with a percentage was shown');
    check(texts.some((t) => /^rendering [1-9]\d?%/.test(t)) || texts.filter((t) => /^rendering/.test(t)).length >= 2,
      'the rendering bar did not move');
    check(sawPreview, 'no live preview was shown while rendering');
    const st = await imageStats(page, '#job-image');
    log(`     final image ${st.w}x${st.h}, mean ${st.mean.toFixed(1)}, std ${st.std.toFixed(1)}`);
    check(st.w === PROGRESS.width && st.h === PROGRESS.height, `final image is ${st.w}x${st.h}`);
    check(st.mean > 10 && st.std > 10, `the final image looks blank (mean ${st.mean}, std ${st.std})`);
    check(await page.isVisible('a.button:has-text("Download EXR")'), 'no EXR download link');
    check(await page.isVisible('a.button:has-text("Download PNG")'), 'no PNG download link');
    await page.waitForSelector('#job-settings dt:has-text("spp")');
    await shot(page, '04-final.png');
  }, 180000);

  await test('open a layer; the exposure control changes it; the spp layer is there', async () => {
    check(jobId, 'no job from the previous test');
    await page.waitForSelector('#layers:not([hidden]) #layer-buttons button');
    const names = await page.$$eval('#layer-buttons button', (bs) => bs.map((b) => b.dataset.layer));
    log(`     layers: ${names.join(', ')}`);
    for (const n of ['beauty', 'direct', 'caustic', 'spp']) check(names.includes(n), `no ${n} layer (${names})`);
    await page.click('#layer-buttons button[data-layer=direct]');
    await page.waitForSelector('#layer-image[data-layer=direct][data-exposure="0"]');
    check(await page.getAttribute('#layer-buttons button[data-layer=direct]', 'aria-pressed') === 'true', 'not pressed');
    const dark = await imageStats(page, '#layer-image');
    await page.focus('#exposure');
    for (let i = 0; i < 4; i++) await page.keyboard.press('ArrowRight'); // +2 stops, by keyboard
    await page.waitForSelector('#layer-image[data-layer=direct][data-exposure="2"]');
    const bright = await imageStats(page, '#layer-image');
    log(`     direct layer mean ${dark.mean.toFixed(1)} at 0 stops, ${bright.mean.toFixed(1)} at +2`);
    check(bright.mean > dark.mean + 5, 'exposure +2 did not brighten the layer');
    await shot(page, '05-layer-direct.png');
    await page.click('#layer-buttons button[data-layer=spp]');
    await page.waitForSelector('#layer-image[data-layer=spp]');
    await page.click('#layer-buttons button[data-layer=caustic]');
    await page.waitForSelector('#layer-image[data-layer=caustic]');
    await shot(page, '06-layer-caustic.png');
  });

  await test('layers endpoint over HTTP: list, PNG, bad exposure, unknown layer', async () => {
    const id = encodeURIComponent(jobId);
    const list = await raw(port, 'GET', `/v1/jobs/${id}/layers`, auth);
    check(list.status === 200, `list: ${list.status}`);
    const doc = JSON.parse(list.body);
    check(doc.layers[0].name === 'beauty' && doc.image.width === PROGRESS.width, `list: ${list.body}`);
    check(doc.metadata && doc.metadata.photond_job === jobId, 'no metadata');
    const png = await raw(port, 'GET', `/v1/jobs/${id}/layers/spp.png?exposure=-1.5`, auth);
    check(png.status === 200 && png.headers['content-type'] === 'image/png' && png.body.subarray(1, 4).toString() === 'PNG',
      `spp.png: ${png.status}`);
    for (const e of ['abc', '99', '', 'nan']) {
      const r = await raw(port, 'GET', `/v1/jobs/${id}/layers/beauty.png?exposure=${e}`, auth);
      check(r.status === 400 && JSON.parse(r.body).error.field === 'exposure', `exposure=${e}: ${r.status}`);
    }
    const nope = await raw(port, 'GET', `/v1/jobs/${id}/layers/nope.png`, auth);
    check(nope.status === 404 && /beauty/.test(JSON.parse(nope.body).error.message), `nope.png: ${nope.status}`);
    const bad = await raw(port, 'GET', `/v1/jobs/${id}/layers/..%2fspec.json`, auth);
    check(bad.status === 404, `traversal: ${bad.status}`);
    const noauth = await raw(port, 'GET', `/v1/jobs/${id}/layers/beauty.png`);
    check(noauth.status === 401, `without the token: ${noauth.status}`);
  });

  await test('the job list shows the job: state, progress, timings, cache, skipped', async () => {
    await page.goto(`${base()}/#/`);
    const row = `#jobs-body tr[data-id="${jobId}"]`;
    await page.waitForSelector(`${row} .badge.state-done`);
    await page.waitForFunction((sel) => /total/.test(document.querySelector(`${sel} .times`).textContent), row);
    const cells = await page.$$eval(`${row} td`, (tds) => tds.map((t) => t.innerText.trim()));
    log(`     row: ${cells.join(' | ').replace(/\s+/g, ' ')}`);
    check(cells[1] === 'cornell-specular' && cells[2] === 'photonmap', 'scene or integrator');
    check(/done 100%/.test(cells[4]), `progress cell: ${cells[4]}`);
    check(/total .*\nphotons .*\nirradiance .*\nrender /.test(cells[5]), `times: ${cells[5]}`);
    check(cells[6] === 'miss', `cache: ${cells[6]}`);
    check(cells[7].length > 1, 'skipped cell empty');
    await shot(page, '07-list.png');
  });

  await test('cancel a second job from its page', async () => {
    // long enough to be running when cancelled; small tiles of work, so the render stops soon
    await fillForm(page, { scene: 'cornell-specular', integrator: 'path', width: 256, height: 256, spp: 256 });
    await page.click('#submit-btn');
    await page.waitForURL(/#\/jobs\//);
    await page.waitForFunction(() => ['queued', 'photons', 'rendering'].includes(document.getElementById('job-state').textContent));
    await page.waitForSelector('#job-cancel:not([disabled])');
    const before = await page.textContent('#job-state');
    const t0 = Date.now();
    await page.click('#job-cancel');
    await page.waitForSelector('#job-state.state-cancelled', { timeout: 30000 });
    log(`     cancelled while ${before}, after ${Date.now() - t0} ms`);
    check(await page.isDisabled('#job-cancel'), 'cancel still enabled');
    await shot(page, '08-cancelled.png');
    const id = decodeURIComponent(page.url().split('#/jobs/')[1]);
    const r = await raw(port, 'GET', `/v1/jobs/${encodeURIComponent(id)}/layers`, auth);
    check(r.status === 409, `layers of a cancelled job: ${r.status}`);
  }, 60000);

  await test('invalid scene JSON: the error is shown beside the scene field', async () => {
    await fillForm(page, { json: '{"camera": {"position": [0, 0, -5],' });
    await page.click('#submit-btn');
    await page.waitForSelector('#err-scene_json:not([hidden])');
    const msg = await page.textContent('#err-scene_json');
    check(/not valid JSON/.test(msg), `message: ${msg}`);
    check(await page.getAttribute('#scene_json', 'aria-invalid') === 'true', 'field not marked invalid');
    check(/#\/$/.test(page.url()), 'navigated away on an error');
    await shot(page, '09-invalid-json.png');
    // valid JSON that breaks a scene rule: the server's field (scene.camera) lands on the same field
    await page.fill('#scene_json', '{"camera": 5}');
    await page.click('#submit-btn');
    await page.waitForFunction(() => /camera/.test(document.getElementById('err-scene_json').textContent));
  });

  await test("the server's validation errors appear beside the field they name", async () => {
    await fillForm(page, { scene: 'cornell-specular', spp: 0, width: 64 });
    await page.click('#submit-btn');
    await page.waitForSelector('#err-spp:not([hidden])');
    const msg = await page.textContent('#err-spp');
    check(/render\.spp/.test(msg), `spp message: ${msg}`);
    check(await page.isHidden('#err-width'), 'an error beside width too');
    await shot(page, '10-field-error.png');
    await fillForm(page, { scene: 'cornell-specular', fg: 0 });
    await page.click('#submit-btn');
    await page.waitForSelector('#err-fg_rays:not([hidden])');
    check(await page.isHidden('#err-spp'), 'the old spp error stayed');
  });

  // ---- a scene with its files (issue 18): file picker, folder picker, drag and drop, a zip ----
  const bdir = path.join(tmp, 'myscene');
  fs.mkdirSync(path.join(bdir, 'models'), { recursive: true });
  const textured = JSON.parse(fs.readFileSync(path.join(ROOT, 'scenes/cornell-textured.json'), 'utf8'));
  fs.writeFileSync(path.join(bdir, 'scene.json'), JSON.stringify(textured));
  for (const f of ['crate.obj', 'crate.png']) fs.copyFileSync(path.join(ROOT, 'scenes/models', f), path.join(bdir, 'models', f));
  const crateObj = fs.readFileSync(path.join(bdir, 'models/crate.obj'));
  const FILES = { width: 48, height: 48, spp: 4 };
  const dataDir = path.join(tmp, 'data-auth');

  async function fillFiles(o) {
    await fillForm(page, { scene: 'cornell-textured', integrator: 'path', ...FILES });
    await page.check('input[name=source][value=files]');
    check(await page.isVisible('#bundle-drop') && await page.isHidden('#scene_json'), 'the files field is not shown');
    if (o.files) await page.setInputFiles('#bundle_files', o.files);
    if (o.dir) await page.setInputFiles('#bundle_dir', o.dir);
  }
  async function listed() {
    return page.$$eval('#bundle-list li', (lis) => lis.map((li) => li.querySelector('.path').textContent + ' ' +
      li.querySelector('.size').textContent));
  }
  async function finishes() {
    await page.click('#submit-btn');
    await page.waitForURL(/#\/jobs\//, { timeout: 20000 });
    const id = decodeURIComponent(page.url().split('#/jobs/')[1]);
    await page.waitForSelector('#job-state.state-done', { timeout: 60000 });
    await page.waitForSelector('#job-image[data-kind=final]', { timeout: 20000 });
    const st = await imageStats(page, '#job-image');
    check(st.w === FILES.width && st.mean > 10 && st.std > 5, `the image looks wrong: ${JSON.stringify(st)}`);
    return id;
  }

  await test('scene with files (file picker): the list names each file as the scene does; renders; the job page shows the uploads', async () => {
    // picked flat: crate.obj / crate.png are matched to the scene's models/crate.obj / models/crate.png
    await fillFiles({ files: ['scene.json', 'models/crate.obj', 'models/crate.png'].map((f) => path.join(bdir, f)) });
    await page.waitForFunction(() => document.querySelectorAll('#bundle-list li').length === 3);
    const items = await listed();
    log(`     list: ${items.join(' | ')}`);
    check(items.some((t) => /^scene: scene\.json/.test(t)), `no scene line: ${items}`);
    check(items.some((t) => t.startsWith('models/crate.obj 958 B')), `crate.obj not listed as models/crate.obj: ${items}`);
    check(items.some((t) => t.startsWith('models/crate.png')), `crate.png not listed: ${items}`);
    await shot(page, '11-files-picked.png');
    const id = await finishes();
    const up = await page.$$eval('#job-files li .path', (l) => l.map((x) => x.textContent));
    check(up.join(',') === 'scene.json,models/crate.obj,models/crate.png', `uploaded files shown: ${up}`);
    const onDisk = path.join(dataDir, 'jobs', id, 'bundle', 'models', 'crate.obj');
    check(fs.existsSync(onDisk) && fs.readFileSync(onDisk).equals(crateObj), `the daemon does not hold ${onDisk}`);
    const doc = JSON.parse((await raw(port, 'GET', `/v1/jobs/${encodeURIComponent(id)}`, auth)).body);
    check(doc.image.width === FILES.width, `the form's settings were not sent (image ${JSON.stringify(doc.image)})`);
    await shot(page, '12-files-job.png');
  }, 90000);

  await test('scene with files: a folder picked, drag and drop, a .zip', async () => {
    await fillFiles({ dir: bdir });
    await page.waitForFunction(() => document.querySelectorAll('#bundle-list li').length === 3);
    const items = await listed();
    check(items.some((t) => t.startsWith('models/crate.obj')) && !items.some((t) => /myscene/.test(t)),
      `folder paths not relative to the folder: ${items}`);
    await finishes();
    // drag and drop: files made in the page, dropped on the zone
    await fillFiles({});
    const b64 = (f) => fs.readFileSync(path.join(bdir, f)).toString('base64');
    await page.evaluate(({ files }) => {
      const dt = new DataTransfer();
      for (const [name, data] of files) {
        const bytes = Uint8Array.from(atob(data), (c) => c.charCodeAt(0));
        dt.items.add(new File([bytes], name));
      }
      const zone = document.getElementById('bundle-drop');
      zone.dispatchEvent(new DragEvent('dragover', { dataTransfer: dt, bubbles: true, cancelable: true }));
      zone.dispatchEvent(new DragEvent('drop', { dataTransfer: dt, bubbles: true, cancelable: true }));
    }, { files: [['scene.json', b64('scene.json')], ['crate.obj', b64('models/crate.obj')], ['crate.png', b64('models/crate.png')]] });
    await page.waitForFunction(() => document.querySelectorAll('#bundle-list li').length === 3);
    check((await listed()).some((t) => t.startsWith('models/crate.png')), 'dropped files not matched to the scene');
    await shot(page, '13-files-dropped.png');
    await finishes();
    // a zip, sent as it is (its own job.json sets the size)
    const zip = path.join(tmp, 'myscene.zip');
    const py = spawn('python3', ['-c', `import json, sys, zipfile
d = sys.argv[1]
with zipfile.ZipFile(sys.argv[2], "w") as z:
    for n in ("scene.json", "models/crate.obj", "models/crate.png"): z.write(d + "/" + n, n)
    z.writestr("job.json", json.dumps({"image": {"width": 48, "height": 48}, "render": {"integrator": "path", "spp": 4}}))`, bdir, zip]);
    await new Promise((res, rej) => py.on('exit', (c) => (c === 0 ? res() : rej(new Error(`python3 exited ${c}`)))));
    await fillFiles({ files: [zip] });
    await page.waitForFunction(() => /archive/.test(document.getElementById('bundle-list').textContent));
    await finishes();
  }, 150000);

  await test('scene with files: a file the scene names is missing -> listed as missing, the server error beside the field', async () => {
    await fillFiles({ files: [path.join(bdir, 'scene.json'), path.join(bdir, 'models/crate.png')] });
    await page.waitForSelector('#bundle-list li.missing');
    check((await page.textContent('#bundle-list li.missing')).includes('models/crate.obj'), 'the missing file is not named');
    await page.click('#submit-btn');
    await page.waitForSelector('#err-bundle:not([hidden])');
    const msg = await page.textContent('#err-bundle');
    check(/crate\.obj/.test(msg) && /shapes/.test(msg), `message: ${msg}`);
    check(/#\/$/.test(page.url()), 'navigated away on an error');
    check(await page.getAttribute('#bundle-drop', 'aria-invalid') === 'true', 'the files field is not marked invalid');
    await shot(page, '14-files-missing.png');
  });

  await test('without token auth the page asks for nothing and works', async () => {
    daemon2 = await startDaemon(false, 'open');
    const p2 = await context.newPage();
    p2.on('pageerror', (e) => jsErrors.push(String(e)));
    await p2.goto(`http://127.0.0.1:${daemon2.port}/`);
    await p2.waitForSelector('#scene_name option[value=cornell-specular]', { state: 'attached' });
    await p2.waitForSelector('#jobs-empty:not([hidden])');
    check(await p2.isHidden('#token-form'), 'a token form without auth');
    await p2.close();
    daemon2.child.kill('SIGTERM');
  });

  await test('no JavaScript errors', async () => {
    check(jsErrors.length === 0, jsErrors.join('; '));
  });
}

let code = 0;
try {
  await main();
} catch (e) {
  fail++;
  log(`FAIL setup: ${e && e.stack ? e.stack : e}`);
}
try { if (context) await context.close(); } catch (e) { /* closing anyway */ }
cleanup();
log(`screenshots: ${path.relative(process.cwd(), ART) || ART}`);
if (fail) code = 1;
log(`${pass} passed, ${fail} failed`);
process.exit(code);
