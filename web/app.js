/* app.js — the photond dashboard. Talks only to the /v1 API (the one curl uses), by polling:
 * the job list and submit form at #/, a job's page at #/jobs/ID (live preview, final image,
 * EXR layers with an exposure control, settings, stats, downloads, cancel). With token auth the
 * token is asked for once and kept in localStorage; every request, images included, is a
 * fetch() carrying "Authorization: Bearer TOKEN" (images become blob: URLs). No dependencies. */
'use strict';

(() => {
  const TOKEN_KEY = 'photond.token';
  const LIST_LIMIT = 25;
  const HOME_POLL_MS = 1000;
  const JOB_POLL_MS = 500;
  const TERMINAL = new Set(['done', 'failed', 'cancelled']);
  const PHASE_LABEL = {queued: 'queued', photons: 'photons', preprocess: 'irradiance', rendering: 'rendering',
                       writing: 'writing', done: 'done'};

  const $ = (id) => document.getElementById(id);
  let token = localStorage.getItem(TOKEN_KEY) || '';
  let health = null;
  let scenes = [];
  const docs = new Map();  /* job id -> last full job document (finished ones never change) */

  /* ---- API ---- */

  class ApiError extends Error {
    constructor(status, body) {
      const e = (body && body.error) || {};
      super(e.message || `HTTP ${status}`);
      this.status = status;
      this.code = e.code || '';
      this.field = e.field == null ? null : e.field;
    }
  }

  async function api(path, opts = {}) {
    const headers = Object.assign({}, opts.headers);
    if (token) headers.Authorization = `Bearer ${token}`;
    let res;
    try {
      res = await fetch(path, Object.assign({}, opts, {headers, cache: 'no-store'}));
    } catch (e) {
      showBanner('Cannot reach photond; retrying…');
      throw e;
    }
    showBanner('');
    if (res.status === 401) askToken(token ? 'The token was refused; type it again.' : 'This photond needs an access token.');
    return res;
  }

  async function apiJson(path, opts) {
    const res = await api(path, opts);
    let body = null;
    try { body = await res.json(); } catch (e) { /* not JSON */ }
    if (!res.ok) throw new ApiError(res.status, body);
    return body;
  }

  /* An image resource as a blob: URL (fetched with the token). */
  async function apiImage(path) {
    const res = await api(path);
    if (!res.ok) {
      let body = null;
      try { body = await res.json(); } catch (e) { /* not JSON */ }
      throw new ApiError(res.status, body);
    }
    return URL.createObjectURL(await res.blob());
  }

  /* Swap img to path once the new picture has loaded (no flicker); returns false on failure. */
  async function setImage(img, path) {
    let url;
    try { url = await apiImage(path); } catch (e) { return false; }
    const ok = await new Promise((resolve) => {
      const probe = new Image();
      probe.onload = () => resolve(true);
      probe.onerror = () => resolve(false);
      probe.src = url;
    });
    if (!ok) { URL.revokeObjectURL(url); return false; }
    const old = img.dataset.blob;
    img.src = url;
    img.dataset.blob = url;
    img.dataset.path = path;
    img.hidden = false;
    if (old) URL.revokeObjectURL(old);
    return true;
  }

  /* ---- small helpers ---- */

  function el(tag, attrs = {}, ...children) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs)) {
      if (k === 'class') e.className = v;
      else if (k === 'text') e.textContent = v;
      else e.setAttribute(k, v);
    }
    for (const c of children) if (c != null) e.append(c);
    return e;
  }

  function seconds(s) {
    if (s == null || !isFinite(s) || s < 0) return '–';
    if (s < 10) return `${s.toFixed(s < 1 ? 2 : 1)} s`;
    if (s < 60) return `${Math.round(s)} s`;
    const m = Math.floor(s / 60);
    return `${m} min ${String(Math.round(s - 60 * m)).padStart(2, '0')} s`;
  }

  function count(n) { return n == null ? '–' : Number(n).toLocaleString('en-US'); }

  function localTime(iso) { return iso ? new Date(iso).toLocaleTimeString() : '–'; }

  function showBanner(text) {
    const b = $('banner');
    b.textContent = text;
    b.hidden = !text;
  }

  /* "rendering 42% · ETA 3 s" and the bar value, for a job document (or a list summary). */
  function progressOf(doc) {
    const p = doc.progress || {};
    const state = doc.state;
    if (state === 'failed' || state === 'cancelled') return {value: 0, text: state, phase: state};
    if (state === 'done') return {value: 100, text: 'done 100%', phase: 'done'};
    /* a job just picked up may still report phase "queued" under a running state */
    const phase = !p.phase || (p.phase === 'queued' && state !== 'queued') ? state : p.phase;
    const label = PHASE_LABEL[phase] || phase;
    if (phase === 'queued') {
      const q = p.queue_position;
      return {value: 0, text: q != null ? `queued (${q === 0 ? 'next' : `${q} ahead`})` : 'queued', phase};
    }
    if (phase === 'preprocess') /* no fraction is counted here: an indeterminate bar */
      return {value: null, text: 'irradiance (precomputing)…', phase};
    const f = p.fraction != null ? p.fraction : doc.fraction || 0;
    const pct = Math.floor(100 * f);
    let text = `${label} ${pct}%`;
    if (phase === 'rendering' && p.tiles_total) text += ` · ${p.tiles_done}/${p.tiles_total} tiles`;
    if (p.eta_s != null) text += ` · ETA ${seconds(p.eta_s)}`;
    return {value: pct, text, phase};
  }

  function setBar(bar, value) {
    if (value == null) bar.removeAttribute('value');
    else bar.value = value;
  }

  function badge(span, state) {
    span.textContent = state;
    span.className = `badge state-${state}`;
  }

  /* ---- token ---- */

  function askToken(msg) {
    $('token-form').hidden = false;
    $('token-msg').textContent = msg || '';
    $('token-forget').hidden = !token;
  }

  function setupToken() {
    $('token-form').addEventListener('submit', (ev) => {
      ev.preventDefault();
      token = $('token').value.trim();
      if (!token) return;
      localStorage.setItem(TOKEN_KEY, token);
      $('token').value = '';
      $('token-form').hidden = true;
      $('token-forget').hidden = false;
      loadBasics().then(route);
    });
    $('token-forget').addEventListener('click', () => {
      token = '';
      localStorage.removeItem(TOKEN_KEY);
      $('token-forget').hidden = true;
      if (health && health.auth) askToken('Token forgotten.');
    });
    $('token-forget').hidden = !token;
  }

  /* ---- polling: one loop per view, replaced on navigation ---- */

  let pollGen = 0;
  function poll(fn, ms) {
    const gen = ++pollGen;
    const tick = async () => {
      if (gen !== pollGen) return;
      if (!document.hidden) {
        try { await fn(); } catch (e) { /* shown by the banner or the view */ }
      }
      if (gen === pollGen) setTimeout(tick, ms);
    };
    tick();
  }

  /* ---- header: health ---- */

  async function refreshHealth() {
    try {
      const res = await fetch('/v1/health', {cache: 'no-store'});
      health = await res.json();
    } catch (e) {
      showBanner('Cannot reach photond; retrying…');
      return;
    }
    $('health').textContent = `photond ${health.version} · ${health.running} running · queue ` +
      `${health.queue_length}/${health.queue_limit}${health.status !== 'ok' ? ` · ${health.status}` : ''}`;
    if (health.auth && !token) askToken('This photond needs an access token.');
  }

  /* ---- the submit form ---- */

  /* Where the API's error field points in the form. */
  function inputFor(field) {
    if (field == null) return null;
    if (field === 'scene_name') return 'scene_name';
    if (sourceIs('files') && (field === '' || /^(scene|part:|bundle:|bundle$|part$|Content-Type$)/.test(field)))
      return 'bundle';
    if (field === '' || field === 'scene' || field.startsWith('scene.') || field.startsWith('scene['))
      return 'scene_json';
    const map = {'image.width': 'width', 'image.height': 'height', 'image': 'width',
                 'render.integrator': 'integrator', 'render.spp': 'spp',
                 'render.photons.global': 'photons_global', 'render.photons.caustic': 'photons_caustic',
                 'render.final_gather.rays': 'fg_rays'};
    if (map[field]) return map[field];
    if (field.startsWith('render.adaptive')) return 'adaptive';
    return null;
  }

  function clearErrors() {
    for (const p of document.querySelectorAll('#submit-form .field-error')) {
      p.hidden = true;
      p.textContent = '';
    }
    for (const i of document.querySelectorAll('#submit-form [aria-invalid]')) i.removeAttribute('aria-invalid');
    $('err-form').hidden = true;
  }

  function showError(inputId, message) {
    const p = inputId && $(`err-${inputId}`);
    if (!p) {
      $('err-form').textContent = message;
      $('err-form').hidden = false;
      return;
    }
    p.textContent = message;
    p.hidden = false;
    const target = $(inputId) || $(`${inputId}-drop`); /* the files field is marked on its drop zone */
    target.setAttribute('aria-invalid', 'true');
    target.focus();
  }

  function sourceIs(v) { return document.querySelector('input[name=source]:checked').value === v; }
  function sourceIsJson() { return sourceIs('json'); }

  function syncSource() {
    $('f-scene_name').hidden = !sourceIs('bundled');
    $('f-scene_json').hidden = !sourceIs('json');
    $('f-bundle').hidden = !sourceIs('files');
    syncPlaceholders();
  }

  function syncPlaceholders() {
    const sc = scenes.find((s) => s.name === $('scene_name').value);
    const fromScene = sourceIs('bundled') && sc;
    $('width').placeholder = fromScene ? String(sc.width) : 'scene’s';
    $('height').placeholder = fromScene ? String(sc.height) : 'scene’s';
    const first = $('integrator').options[0];
    if (first) first.textContent = fromScene ? `scene default (${sc.integrator})` : 'scene default';
  }

  function fillSelects() {
    const ss = $('scene_name');
    const keep = ss.value;
    ss.replaceChildren(...scenes.map((s) => el('option', {value: s.name, text: s.name})));
    if (scenes.some((s) => s.name === keep)) ss.value = keep;
    const is = $('integrator');
    const keepI = is.value;
    const names = (health && health.integrators) || [];
    is.replaceChildren(el('option', {value: '', text: 'scene default'}),
                       ...names.map((n) => el('option', {value: n, text: n})));
    is.value = names.includes(keepI) ? keepI : '';
    syncPlaceholders();
  }

  function buildRequest() {
    const req = {};
    if (sourceIsJson()) {
      const text = $('scene_json').value.trim();
      if (!text) return {error: ['scene_json', 'Paste a scene document (JSON), or load a file.']};
      let scene;
      try {
        scene = JSON.parse(text);
      } catch (e) {
        return {error: ['scene_json', `This is not valid JSON: ${e.message}`]};
      }
      if (scene === null || typeof scene !== 'object' || Array.isArray(scene))
        return {error: ['scene_json', 'The scene must be a JSON object ({...}).']};
      req.scene = scene;
    } else if (sourceIs('files')) {
      if (!bundleFiles.length) return {error: ['bundle', 'Pick or drop the scene (scene.json) and its files, or a .zip.']};
    } else {
      if (!$('scene_name').value) return {error: ['scene_name', 'Pick a scene.']};
      req.scene_name = $('scene_name').value;
    }
    const num = (id) => {
      const v = $(id).value.trim();
      if (v === '') return undefined;
      return Number(v);
    };
    const image = {};
    const render = {};
    if (num('width') !== undefined) image.width = num('width');
    if (num('height') !== undefined) image.height = num('height');
    if ($('integrator').value) render.integrator = $('integrator').value;
    if (num('spp') !== undefined) render.spp = num('spp');
    const photons = {};
    if (num('photons_global') !== undefined) photons.global = num('photons_global');
    if (num('photons_caustic') !== undefined) photons.caustic = num('photons_caustic');
    if (Object.keys(photons).length) render.photons = photons;
    if (num('fg_rays') !== undefined) render.final_gather = {rays: num('fg_rays')};
    if ($('adaptive').checked) render.adaptive = {enabled: true};
    /* a number field holding text reads as "": say so rather than send the scene's value */
    for (const id of ['width', 'height', 'spp', 'fg_rays', 'photons_global', 'photons_caustic'])
      if ($(id).validity && $(id).validity.badInput) return {error: [id, 'Type a number.']};
    if (Object.keys(image).length) req.image = image;
    if (Object.keys(render).length) req.render = render;
    req.outputs = ['exr', 'png'];
    return {req};
  }

  /* ---- a scene with its files: multipart/form-data (or an archive as it is) ---- */

  let bundleFiles = []; /* [{path, file}]: path relative to the scene's folder */
  const ARCHIVE = [[/\.zip$/i, 'application/zip'], [/\.(tar\.gz|tgz)$/i, 'application/gzip'], [/\.tar$/i, 'application/x-tar']];
  const archiveType = (name) => (ARCHIVE.find(([re]) => re.test(name)) || [])[1];

  function sizeText(n) {
    return n < 1024 ? `${n} B` : n < 1048576 ? `${(n / 1024).toFixed(1)} kB` : `${(n / 1048576).toFixed(1)} MB`;
  }

  /* The paths a scene document names (shapes' and lights' "file", materials' "texture"). */
  function sceneRefs(scene) {
    const refs = new Set();
    const walk = (o) => {
      if (Array.isArray(o)) o.forEach(walk);
      else if (o && typeof o === 'object')
        for (const [k, v] of Object.entries(o)) {
          if ((k === 'file' || k === 'texture') && typeof v === 'string') refs.add(v);
          else walk(v);
        }
    };
    walk(scene);
    return refs;
  }
  const baseName = (p) => p.slice(p.lastIndexOf('/') + 1);

  /* Take picked or dropped files: a folder's common top directory is dropped from their paths. */
  function setBundleFiles(list) {
    list = list.filter((f) => f.file && f.path);
    const tops = new Set(list.map((f) => (f.path.includes('/') ? f.path.split('/')[0] : '')));
    if (tops.size === 1 && !tops.has('')) {
      const cut = [...tops][0].length + 1;
      list = list.map((f) => ({path: f.path.slice(cut), file: f.file}));
    }
    bundleFiles = list;
    planBundle().then(showBundlePlan, (e) => showBundlePlan({error: e.message}));
  }

  /* What will be sent: {archive} or {sceneText, parts: [{name, file}], missing: [path]} or {error}. */
  async function planBundle() {
    if (bundleFiles.length === 1 && archiveType(bundleFiles[0].file.name))
      return {archive: bundleFiles[0].file, type: archiveType(bundleFiles[0].file.name)};
    if (bundleFiles.some((f) => archiveType(f.file.name)))
      return {error: 'Send an archive on its own (one .zip, .tar or .tar.gz), or the files without it.'};
    const jsons = bundleFiles.filter((f) => /\.json$/i.test(f.path));
    const sc = jsons.find((f) => f.path === 'scene.json') || jsons.find((f) => baseName(f.path) === 'scene.json') ||
      (jsons.length === 1 ? jsons[0] : null);
    if (!sc) return {error: jsons.length ? 'Several .json files: name the scene scene.json.' : 'No scene among the files (a .json scene document).'};
    const sceneText = await sc.file.text();
    let scene;
    try { scene = JSON.parse(sceneText); } catch (e) { return {error: `${sc.path} is not valid JSON: ${e.message}`}; }
    const refs = sceneRefs(scene);
    const byBase = new Map();
    for (const r of refs) byBase.set(baseName(r), byBase.has(baseName(r)) ? null : r);
    const parts = [], used = new Set();
    for (const f of bundleFiles) {
      if (f === sc) continue;
      /* as the scene names it: its own path, else the one reference with its file name */
      const name = refs.has(f.path) ? f.path : (byBase.get(baseName(f.path)) || f.path);
      if (used.has(name)) return {error: `Two files for ${name}.`};
      used.add(name);
      parts.push({name, file: f.file});
    }
    const missing = [...refs].filter((r) => !used.has(r));
    return {sceneName: sc.path, sceneText, sceneSize: sc.file.size, parts, missing};
  }

  function showBundlePlan(plan) {
    const ul = $('bundle-list');
    const li = (path, size, cls) => el('li', cls ? {class: cls} : {}, el('span', {class: 'path', text: path}),
                                      el('span', {class: 'size', text: size}));
    $('err-bundle').hidden = !plan.error;
    $('err-bundle').textContent = plan.error || '';
    if (plan.error) { ul.replaceChildren(); return; }
    if (plan.archive) {
      ul.replaceChildren(li(plan.archive.name, `${sizeText(plan.archive.size)} · archive, sent as it is`));
      return;
    }
    ul.replaceChildren(li(`scene: ${plan.sceneName}`, sizeText(plan.sceneSize)),
                       ...plan.parts.map((p) => li(p.name, sizeText(p.file.size))),
                       ...plan.missing.map((m) => li(m, 'missing: the scene names it', 'missing')));
  }

  /* Files of a drop, folders walked (webkitGetAsEntry), else the flat file list. */
  async function droppedFiles(dt) {
    const entries = [...(dt.items || [])].map((i) => (i.webkitGetAsEntry ? i.webkitGetAsEntry() : null)).filter(Boolean);
    if (!entries.length) return [...(dt.files || [])].map((f) => ({path: f.name, file: f}));
    const out = [];
    const walk = async (e) => {
      if (e.isFile) {
        out.push({path: e.fullPath.replace(/^\//, ''), file: await new Promise((res, rej) => e.file(res, rej))});
      } else if (e.isDirectory) {
        const rd = e.createReader();
        for (;;) {
          const batch = await new Promise((res, rej) => rd.readEntries(res, rej));
          if (!batch.length) break;
          for (const c of batch) await walk(c);
        }
      }
    };
    for (const e of entries) await walk(e);
    return out;
  }

  function setupBundle() {
    $('bundle_files').addEventListener('change', () =>
      setBundleFiles([...$('bundle_files').files].map((f) => ({path: f.name, file: f}))));
    $('bundle_dir').addEventListener('change', () =>
      setBundleFiles([...$('bundle_dir').files].map((f) => ({path: f.webkitRelativePath || f.name, file: f}))));
    const drop = $('bundle-drop');
    drop.addEventListener('click', () => $('bundle_files').click());
    drop.addEventListener('keydown', (ev) => { if (ev.key === 'Enter' || ev.key === ' ') { ev.preventDefault(); $('bundle_files').click(); } });
    drop.addEventListener('dragover', (ev) => { ev.preventDefault(); drop.classList.add('over'); });
    drop.addEventListener('dragleave', () => drop.classList.remove('over'));
    drop.addEventListener('drop', async (ev) => {
      ev.preventDefault();
      drop.classList.remove('over');
      setBundleFiles(await droppedFiles(ev.dataTransfer));
    });
  }

  const uploads = new Map(); /* job id -> [[name, bytes]] the dashboard sent with it */

  /* The fetch body of a scene-with-files job: FormData (scene, job, one part per file) or the archive. */
  async function bundleBody(req) {
    const plan = await planBundle();
    if (plan.error) throw new ApiError(400, {error: {message: plan.error, field: 'bundle'}});
    if (plan.archive)
      return {body: plan.archive, headers: {'Content-Type': plan.type}, sent: [[plan.archive.name, plan.archive.size]],
              note: ' (an archive: its own job.json applies, not the form\'s settings)'};
    const fd = new FormData();
    fd.append('scene', new Blob([plan.sceneText], {type: 'application/json'}), 'scene.json');
    const job = Object.assign({}, req);
    delete job.scene;
    fd.append('job', JSON.stringify(job));
    for (const p of plan.parts) fd.append(p.name, p.file, baseName(p.name));
    return {body: fd, headers: {}, note: '',
            sent: [['scene.json', plan.sceneSize], ...plan.parts.map((p) => [p.name, p.file.size])]};
  }

  function setupForm() {
    setupBundle();
    for (const r of document.querySelectorAll('input[name=source]')) r.addEventListener('change', syncSource);
    $('scene_name').addEventListener('change', syncPlaceholders);
    $('scene_file').addEventListener('change', async () => {
      const f = $('scene_file').files[0];
      if (f) $('scene_json').value = await f.text();
    });
    $('submit-form').addEventListener('submit', async (ev) => {
      ev.preventDefault();
      clearErrors();
      const {req, error} = buildRequest();
      if (error) { showError(error[0], error[1]); return; }
      const btn = $('submit-btn');
      btn.disabled = true;
      $('submit-status').textContent = 'Submitting…';
      try {
        let doc;
        if (sourceIs('files')) {
          const b = await bundleBody(req);
          const bytes = b.sent.reduce((a, [, n]) => a + n, 0);
          $('submit-status').textContent = `Uploading ${b.sent.length} files (${sizeText(bytes)})…`;
          doc = await apiJson('/v1/jobs', {method: 'POST', headers: b.headers, body: b.body});
          uploads.set(doc.id, b.sent);
          $('submit-status').textContent = `Submitted ${doc.id} with ${b.sent.length} files (${sizeText(bytes)})${b.note}.`;
        } else {
          doc = await apiJson('/v1/jobs', {method: 'POST', headers: {'Content-Type': 'application/json'},
                                           body: JSON.stringify(req)});
          $('submit-status').textContent = `Submitted ${doc.id}.`;
        }
        docs.set(doc.id, doc);
        location.hash = `#/jobs/${encodeURIComponent(doc.id)}`;
      } catch (e) {
        $('submit-status').textContent = '';
        if (e instanceof ApiError) showError(inputFor(e.field), e.message);
        else showError(null, 'Cannot reach photond.');
      } finally {
        btn.disabled = false;
      }
    });
  }

  /* ---- the job list ---- */

  const rows = new Map(); /* id -> {tr, cells} */

  function makeRow(id) {
    const link = el('a', {href: `#/jobs/${encodeURIComponent(id)}`, class: 'mono', text: id});
    const bar = el('progress', {max: '100', value: '0', 'aria-label': `progress of job ${id}`});
    const cells = {
      scene: el('td'), integrator: el('td'), state: el('span', {class: 'badge'}),
      bar, ptext: el('span', {class: 'ptext'}), times: el('td', {class: 'times'}), cache: el('td'),
      skipped: el('td', {class: 'skipped-cell'}),
    };
    const tr = el('tr', {'data-id': id}, el('td', {}, link), cells.scene, cells.integrator,
                  el('td', {}, cells.state), el('td', {class: 'progress-cell'}, bar, cells.ptext),
                  cells.times, cells.cache, cells.skipped);
    return {tr, cells, key: ''};
  }

  /* "total 3.8 s" over "photons 0.7 s · irradiance 1.9 s · render 1.2 s" */
  function timesNode(st) {
    const t = (st && st.times) || {};
    if (!(t.total_s > 0)) return [document.createTextNode('–')];
    const parts = [];
    if (t.photons_s > 0) parts.push(`photons ${seconds(t.photons_s)}`);
    if (t.preprocess_s > 0) parts.push(`irradiance ${seconds(t.preprocess_s)}`);
    if (t.render_s > 0) parts.push(`render ${seconds(t.render_s)}`);
    return [el('span', {class: 'total', text: `total ${seconds(t.total_s)}`}),
            ...parts.map((p) => el('span', {class: 'parts', text: p}))];
  }

  function skippedNode(list) {
    if (!list || !list.length) return document.createTextNode('–');
    return el('details', {}, el('summary', {text: list.length === 1 ? list[0] : `${list.length} notes: ${list[0]}`}),
              el('ul', {}, ...list.map((s) => el('li', {text: s}))));
  }

  function updateRow(row, doc) {
    const c = row.cells;
    const st = doc.stats;
    const pr = progressOf(doc);
    c.scene.textContent = doc.scene_name || 'inline scene';
    c.integrator.textContent = doc.integrator;
    badge(c.state, doc.state);
    setBar(c.bar, pr.value);
    c.ptext.textContent = pr.text;
    const tk = JSON.stringify(st && st.times);
    if (tk !== row.tkey) { row.tkey = tk; c.times.replaceChildren(...timesNode(st)); }
    c.cache.textContent = st ? st.photon_cache : '–';
    const sk = JSON.stringify(st ? st.skipped : []);
    if (sk !== row.key) { /* rebuilt only on change: an open <details> stays open */
      row.key = sk;
      c.skipped.replaceChildren(skippedNode(st && st.skipped));
    }
  }

  async function refreshJobs() {
    let list;
    try {
      list = await apiJson(`/v1/jobs?limit=${LIST_LIMIT}`);
    } catch (e) {
      if (e instanceof ApiError && e.status === 401 && !rows.size) {
        $('jobs-empty').textContent = 'Type the access token above to see the jobs.';
        $('jobs-empty').hidden = false;
      }
      throw e;
    }
    $('jobs-empty').textContent = 'No jobs yet. Render one with the form.';
    const jobs = list.jobs || [];
    /* details of every job that may have changed; finished ones are fetched once */
    await Promise.all(jobs.map(async (s) => {
      const known = docs.get(s.id);
      if (known && TERMINAL.has(known.state) && known.state === s.state) return;
      try { docs.set(s.id, await apiJson(`/v1/jobs/${encodeURIComponent(s.id)}`)); } catch (e) { /* next time */ }
    }));
    const body = $('jobs-body');
    const wanted = [];
    for (const s of jobs) {
      let row = rows.get(s.id);
      if (!row) { row = makeRow(s.id); rows.set(s.id, row); }
      updateRow(row, docs.get(s.id) || s);
      wanted.push(row.tr);
    }
    for (const [id, row] of rows) if (!jobs.some((s) => s.id === id)) { row.tr.remove(); rows.delete(id); }
    wanted.forEach((tr, i) => { if (body.children[i] !== tr) body.insertBefore(tr, body.children[i] || null); });
    $('jobs-empty').hidden = jobs.length > 0;
  }

  let healthCounter = 0;
  function showHome() {
    $('submit-status').textContent = '';
    $('view-home').hidden = false;
    $('view-job').hidden = true;
    document.title = 'photond';
    poll(async () => {
      if (healthCounter++ % 5 === 0) refreshHealth();
      await refreshJobs();
    }, HOME_POLL_MS);
  }

  /* ---- a job's page ---- */

  let job = null; /* {id, doc, previewTiles, finalShown, layers, layer} */

  function kv(dl, pairs) {
    dl.replaceChildren();
    for (const [k, v] of pairs) {
      if (v == null || v === '') continue;
      dl.append(el('dt', {text: k}), el('dd', {text: String(v)}));
    }
  }

  function renderJobDoc(doc) {
    if (job.announced !== doc.state) { /* screen readers hear state changes, not every percent */
      job.announced = doc.state;
      $('job-announce').textContent = `Job ${doc.id} is ${doc.state}.`;
    }
    $('job-id').textContent = doc.id;
    badge($('job-state'), doc.state);
    const pr = progressOf(doc);
    setBar($('job-progress'), pr.value);
    $('job-progress-text').textContent = pr.text;
    $('job-cancel').disabled = TERMINAL.has(doc.state);
    const err = $('job-error');
    err.hidden = !doc.error;
    err.textContent = doc.error ? `${doc.error.code}: ${doc.error.message}${doc.error.field ? ` (${doc.error.field})` : ''}` : '';

    const meta = (job.layers && job.layers.metadata) || {};
    kv($('job-settings'), [
      ['scene', doc.scene_name || 'inline scene'], ['integrator', doc.integrator],
      ['image', `${doc.image.width} × ${doc.image.height}`], ['outputs', (doc.outputs || []).join(', ')],
      ['priority', doc.priority], ['spp', meta.spp], ['mean spp', meta.mean_spp], ['passes', meta.passes],
      ['stopped by', meta.stop_reason], ['seed', meta.seed], ['max depth', meta.max_depth],
      ['created', localTime(doc.created)], ['started', localTime(doc.started)],
      ['finished', localTime(doc.finished)],
    ]);
    const st = doc.stats;
    const t = (st && st.times) || {};
    kv($('job-stats'), st && TERMINAL.has(doc.state) ? [
      ['photon cache', st.photon_cache], ['photons emitted', count(st.photons.emitted)],
      ['global photons', count(st.photons.global)], ['caustic photons', count(st.photons.caustic)],
      ['photon time', seconds(t.photons_s)], ['irradiance time', seconds(t.preprocess_s)],
      ['render time', seconds(t.render_s)], ['total time', seconds(t.total_s)],
      ['camera samples', count(st.samples)], ['NaN samples', count(st.nan_samples)],
      ['negative samples', count(st.negative_samples)], ['estimated error', meta.estimated_error],
    ] : [['photon cache', st ? st.photon_cache : null], ['statistics', 'when the job ends']]);
    const sk = (st && st.skipped) || [];
    $('job-skipped').replaceChildren(...(sk.length ? sk.map((s) => el('li', {text: s}))
                                                   : [el('li', {class: 'empty', text: 'nothing'})]));

    const up = uploads.get(doc.id);
    $('job-files-box').hidden = !up;
    if (up)
      $('job-files').replaceChildren(...up.map(([n, b]) => el('li', {}, el('span', {class: 'path', text: n}),
                                                               el('span', {class: 'size', text: sizeText(b)}))));
    const dl = $('downloads');
    dl.replaceChildren();
    const links = doc.links || {};
    if (doc.state === 'done') {
      if (links.result_exr) dl.append(downloadLink(links.result_exr, `${doc.id}.exr`, 'Download EXR'));
      if (links.result_png) dl.append(downloadLink(links.result_png, `${doc.id}.png`, 'Download PNG'));
    }
  }

  /* A link that downloads with the token (a plain link cannot send Authorization). */
  function downloadLink(path, name, text) {
    const a = el('a', {href: path, download: name, class: 'button', text});
    a.addEventListener('click', async (ev) => {
      if (!token) return; /* the browser downloads it */
      ev.preventDefault();
      try {
        const url = await apiImage(path);
        const tmp = el('a', {href: url, download: name});
        document.body.append(tmp);
        tmp.click();
        tmp.remove();
        setTimeout(() => URL.revokeObjectURL(url), 10000);
      } catch (e) { showBanner(`Download failed: ${e.message}`); }
    });
    return a;
  }

  function sizeFrame(img, doc) {
    img.width = doc.image.width;
    img.height = doc.image.height;
    /* small renders are scaled up without smoothing, so pixels stay visible */
    img.classList.toggle('pixelated', doc.image.width < 320);
  }

  async function refreshImage(doc) {
    const img = $('job-image');
    const cap = $('job-image-caption');
    const empty = $('job-image-empty');
    sizeFrame(img, doc);
    const p = doc.progress || {};
    if (doc.state === 'done') {
      if (job.finalShown) return;
      const links = doc.links || {};
      const path = links.result_png || (links.result_exr && `/v1/jobs/${encodeURIComponent(doc.id)}/layers/beauty.png`);
      if (path && await setImage(img, path)) {
        job.finalShown = true;
        img.alt = `Final image of job ${doc.id}`;
        img.dataset.kind = 'final';
        cap.textContent = 'Final image';
        empty.hidden = true;
      }
      return;
    }
    if (p.phase === 'rendering' || p.phase === 'writing') {
      const key = `${p.tiles_done}/${p.tiles_total}/${p.phase}`;
      if (key === job.previewKey) return;
      if (await setImage(img, doc.links.preview)) {
        job.previewKey = key;
        img.alt = `Live preview of job ${doc.id}`;
        img.dataset.kind = 'preview';
        cap.textContent = `Live preview · ${p.tiles_done}/${p.tiles_total} tiles`;
        empty.hidden = true;
      }
      return;
    }
    if (img.hidden) {
      const ph = progressOf(doc).phase;
      empty.textContent = TERMINAL.has(doc.state) ? `no image (${doc.state})`
        : {queued: 'waiting in the queue', photons: 'tracing photons…', preprocess: 'precomputing irradiance…'}[ph]
          || `${PHASE_LABEL[ph] || ph}…`;
      cap.textContent = '';
    }
  }

  async function loadLayers(doc) {
    if (job.layers || doc.state !== 'done' || !(doc.outputs || []).includes('exr')) return;
    try {
      job.layers = await apiJson(`/v1/jobs/${encodeURIComponent(doc.id)}/layers`);
    } catch (e) { return; }
    const group = $('layer-buttons');
    group.replaceChildren(...job.layers.layers.map((l) => {
      const b = el('button', {type: 'button', 'aria-pressed': 'false', 'data-layer': l.name,
                              text: l.name === 'spp' ? 'spp (sample count)' : l.name});
      b.addEventListener('click', () => selectLayer(l.name));
      return b;
    }));
    $('layers').hidden = false;
    sizeFrame($('layer-image'), doc);
    selectLayer(job.layers.layers[0].name);
    renderJobDoc(doc); /* the metadata adds settings */
  }

  function exposure() { return Number($('exposure').value); }

  async function selectLayer(name) {
    job.layer = name;
    for (const b of $('layer-buttons').children) b.setAttribute('aria-pressed', String(b.dataset.layer === name));
    await showLayer();
  }

  async function showLayer() {
    if (!job || !job.layers || !job.layer) return;
    const e = exposure();
    const l = job.layers.layers.find((x) => x.name === job.layer);
    const img = $('layer-image');
    const want = `${l.png}?exposure=${e}`;
    if (img.dataset.path === want) return;
    $('layer-caption').textContent = `${job.layer} · loading…`;
    if (await setImage(img, want) && job && job.layer === l.name) {
      img.alt = `Layer ${l.name} of job ${job.id} at exposure ${e}`;
      img.dataset.layer = l.name;
      img.dataset.exposure = String(e);
      $('layer-caption').textContent = `${l.name}${l.name === 'spp' ? ' (white = most samples)' : ''} · ` +
        `exposure ${e > 0 ? '+' : ''}${e} stops`;
    }
  }

  function setupJobView() {
    $('job-cancel').addEventListener('click', async () => {
      if (!job) return;
      $('job-cancel').disabled = true;
      try {
        const doc = await apiJson(`/v1/jobs/${encodeURIComponent(job.id)}`, {method: 'DELETE'});
        job.doc = doc;
        docs.set(doc.id, doc);
        renderJobDoc(doc);
      } catch (e) {
        $('job-error').textContent = e.message;
        $('job-error').hidden = false;
      }
    });
    let timer = 0;
    $('exposure').addEventListener('input', () => {
      const e = exposure();
      $('exposure-out').textContent = `${e > 0 ? '+' : ''}${e} stops`;
      clearTimeout(timer);
      timer = setTimeout(showLayer, 150);
    });
  }

  function showJob(id) {
    $('view-home').hidden = true;
    $('view-job').hidden = false;
    document.title = `photond · ${id}`;
    if (!job || job.id !== id) {
      job = {id, doc: null, previewKey: '', finalShown: false, layers: null, layer: null};
      for (const img of [$('job-image'), $('layer-image')]) {
        if (img.dataset.blob) URL.revokeObjectURL(img.dataset.blob);
        img.removeAttribute('src');
        delete img.dataset.blob;
        delete img.dataset.path;
        delete img.dataset.kind;
        img.hidden = true;
      }
      $('job-image-empty').hidden = false;
      $('job-image-empty').textContent = 'loading…';
      $('job-image-caption').textContent = '';
      $('layers').hidden = true;
      $('layer-buttons').replaceChildren();
      $('job-error').hidden = true;
    }
    const mine = job;
    poll(async () => {
      let doc;
      try {
        doc = await apiJson(`/v1/jobs/${encodeURIComponent(id)}`);
      } catch (e) {
        if (e instanceof ApiError && e.status === 404) {
          $('job-error').textContent = `There is no job ${id}.`;
          $('job-error').hidden = false;
        }
        return;
      }
      if (job !== mine) return;
      job.doc = doc;
      docs.set(id, doc);
      renderJobDoc(doc);
      await refreshImage(doc);
      await loadLayers(doc);
    }, JOB_POLL_MS);
  }

  /* ---- start ---- */

  function route() {
    const m = /^#\/jobs\/([^/]+)$/.exec(location.hash);
    if (m) showJob(decodeURIComponent(m[1]));
    else showHome();
  }

  async function loadBasics() {
    await refreshHealth();
    try {
      scenes = (await apiJson('/v1/scenes')).scenes || [];
    } catch (e) { scenes = []; }
    fillSelects();
  }

  document.addEventListener('DOMContentLoaded', async () => {
    setupToken();
    setupForm();
    setupJobView();
    syncSource();
    window.addEventListener('hashchange', () => { route(); $('main').focus({preventScroll: true}); });
    await loadBasics();
    route();
  });
})();
