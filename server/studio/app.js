// The MSTypography studio: a page over the public /v1 API (nothing private).
// Plain ES module, no build step. Every authenticated request carries the key from
// sessionStorage; images behind auth are fetched and shown as blob: URLs; the job's
// Server-Sent Events are read with fetch (EventSource cannot send a header).

const $ = (id) => document.getElementById(id);
const KEY = 'mst.key';
const WHO = 'mst.who';
const STAGES = ['queued', 'global', 'culling', 'local', 'succeeded'];
const TERMINAL = new Set(['succeeded', 'failed', 'cancelled']);

const state = {
  key: sessionStorage.getItem(KEY) || '',
  shapes: [],
  fonts: [],
  shape: null,           // chosen built-in name
  uploadBlob: null,      // uploaded file
  drawn: false,          // the canvas has strokes
  seedSupported: false,  // the server's JobSpec has a `seed` field
  job: null,             // the job being watched (JobView)
  specs: new Map(),      // job id -> { spec, mask: Blob|null } as submitted from this page
  watch: null,           // AbortController of the live stream
  cands: new Map(),      // seed -> <li>
  results: [],           // ResultView[] of the shown job
  selected: 1,           // shown rank
  blobs: [],             // object URLs of the shown job (revoked on change)
  hist: { cursors: [], next: null },
};

// ---------------------------------------------------------------- API

class ApiError extends Error {
  constructor(status, code, message, retryAfter) {
    super(message);
    this.status = status;
    this.code = code;
    this.retryAfter = retryAfter;
  }
}

async function api(path, { method = 'GET', json, body, headers = {}, signal, raw = false } = {}) {
  const h = { ...headers };
  if (state.key) h.Authorization = `Bearer ${state.key}`;
  if (json !== undefined) {
    h['Content-Type'] = 'application/json';
    body = JSON.stringify(json);
  }
  let res;
  try {
    res = await fetch(path, { method, headers: h, body, signal });
  } catch (e) {
    if (e.name === 'AbortError') throw e;
    throw new ApiError(0, 'network', 'The server could not be reached.');
  }
  if (!res.ok) throw await toError(res);
  if (raw) return res;
  const ct = res.headers.get('content-type') || '';
  return ct.includes('json') ? res.json() : res.text();
}

async function toError(res) {
  let code = 'http_' + res.status, message = `The server answered ${res.status} ${res.statusText}.`;
  try {
    const b = await res.json();
    if (b && b.error) ({ code, message } = b.error);
  } catch { /* not the API's body */ }
  return new ApiError(res.status, code, message, res.headers.get('retry-after'));
}

async function blobUrl(path) {
  const res = await api(path, { raw: true });
  const url = URL.createObjectURL(await res.blob());
  state.blobs.push(url);
  return url;
}

// A few authenticated image loads at a time (many candidates can arrive at once).
const queue = { running: 0, waiting: [] };
function limited(fn) {
  return new Promise((resolve, reject) => {
    const go = () => {
      queue.running++;
      fn().then(resolve, reject).finally(() => {
        queue.running--;
        const next = queue.waiting.shift();
        if (next) next();
      });
    };
    if (queue.running < 4) go(); else queue.waiting.push(go);
  });
}
function loadImg(img, path) {
  limited(() => blobUrl(path)).then((u) => { img.src = u; }, () => { img.alt = 'not available'; });
}

// ---------------------------------------------------------------- errors next to fields

const FIELD_OF_CODE = {
  word_empty: 'word', word_too_long: 'word', uncovered_character: 'word', invalid_word: 'word',
  unknown_font: 'font', unknown_shape: 'shape', mask_missing: 'shape', mask_empty: 'shape',
  mask_too_small: 'shape', mask_too_large: 'shape', mask_not_image: 'shape', payload_too_large: 'shape',
};
const FIELDS = ['word', 'script', 'font', 'shape', 'candidates', 'top', 'iterations', 'seed'];

function fieldOf(err) {
  if (FIELD_OF_CODE[err.code]) return FIELD_OF_CODE[err.code];
  if (err.code === 'invalid_field') {
    // The API names the field in quotes: "'top' must be between 1 and 'candidates'."
    const m = /^'(\w+)'/.exec(err.message) || /'(\w+)'/.exec(err.message);
    if (m && FIELDS.includes(m[1])) return m[1];
  }
  return 'form';
}

function showError(id, message) {
  const p = $(id + '-error');
  p.textContent = message;
  p.hidden = false;
  const input = $(id);
  if (input && (input.tagName === 'INPUT' || input.tagName === 'SELECT')) input.setAttribute('aria-invalid', 'true');
}

function clearErrors(ids) {
  for (const id of ids) {
    const p = $(id + '-error');
    if (p) { p.hidden = true; p.textContent = ''; }
    const input = $(id);
    if (input) input.removeAttribute('aria-invalid');
  }
}

function showFormError(err) {
  const f = fieldOf(err);
  let msg = err.message;
  if (err.code === 'too_many_requests' && err.retryAfter) msg += ` (retry in ${err.retryAfter} s)`;
  showError(f, msg);
  const target = f === 'shape' ? document.querySelector('input[name=source]:checked') : $(f);
  if (target && f !== 'form') target.focus();
}

// ---------------------------------------------------------------- sign in

function signedIn(who) {
  sessionStorage.setItem(KEY, state.key);
  sessionStorage.setItem(WHO, who);
  $('who-text').textContent = who;
  $('who').hidden = false;
  $('signin').hidden = true;
  $('studio').hidden = false;
  loadHistory();
}

function signOut() {
  state.watch?.abort();
  state.key = '';
  sessionStorage.removeItem(KEY);
  sessionStorage.removeItem(WHO);
  $('who').hidden = true;
  $('studio').hidden = true;
  $('job').hidden = true;
  $('results').hidden = true;
  $('signin').hidden = false;
  $('key').value = '';
  $('key').focus();
}

async function checkKey(key) {
  const old = state.key;
  state.key = key;
  try {
    await api('/v1/jobs?limit=1');
    return true;
  } catch (e) {
    state.key = old;
    throw e;
  }
}

$('signin-form').addEventListener('submit', async (ev) => {
  ev.preventDefault();
  clearErrors(['key']);
  const key = $('key').value.trim();
  if (!key) return showError('key', 'Enter an API key.');
  try {
    await checkKey(key);
    signedIn(`Signed in with key …${key.slice(-4)}`);
  } catch (e) {
    showError('key', e.message);
    $('key').focus();
  }
});
$('sign-out').addEventListener('click', signOut);

async function start() {
  loadCatalog();
  loadOpenApi();
  if (state.key) {
    try {
      await checkKey(state.key);
      return signedIn(sessionStorage.getItem(WHO) || 'Signed in');
    } catch { state.key = ''; }
  }
  // The single-machine default: a loopback server hands its local key to this page.
  if (sessionStorage.getItem('mst.signedOut') !== '1') {
    try {
      const r = await fetch('/studio/local-key', { headers: { Accept: 'application/json' } });
      if (r.ok) {
        const { key, name } = await r.json();
        await checkKey(key);
        return signedIn(`Signed in as the local ${name}`);
      }
    } catch { /* not offered */ }
  }
  $('signin').hidden = false;
  $('key').focus();
}
$('sign-out').addEventListener('click', () => sessionStorage.setItem('mst.signedOut', '1'));

// ---------------------------------------------------------------- catalogue

async function loadCatalog() {
  try {
    const [{ shapes }, { fonts }] = await Promise.all([api('/v1/shapes'), api('/v1/fonts')]);
    state.shapes = shapes;
    const seen = new Set();
    state.fonts = fonts.filter((f) => !seen.has(f.name) && seen.add(f.name));
  } catch (e) {
    showError('shape', e.message);
    return;
  }
  renderGallery();
  renderFonts();
}

async function loadOpenApi() {
  try {
    const doc = await api('/v1/openapi.json');
    const spec = doc?.components?.schemas?.JobSpec;
    state.seedSupported = !!spec?.properties?.seed;
  } catch { state.seedSupported = false; }
  $('seed-field').hidden = !state.seedSupported;
}

function renderGallery() {
  const q = $('shape-search').value.trim().toLowerCase();
  const g = $('gallery');
  g.textContent = '';
  let shown = 0;
  for (const s of state.shapes) {
    const hay = [s.name, ...(s.synonyms || [])].join(' ').toLowerCase();
    if (q && !hay.includes(q) && s.emoji !== q) continue;
    shown++;
    const label = document.createElement('label');
    label.title = [s.name, ...(s.synonyms || [])].join(', ');
    const input = document.createElement('input');
    input.type = 'radio';
    input.name = 'shape';
    input.value = s.name;
    input.checked = state.shape === s.name;
    input.addEventListener('change', () => { state.shape = s.name; clearErrors(['shape']); updatePreview(); });
    const img = document.createElement('img');
    img.src = s.thumbnail;
    img.alt = '';
    img.loading = 'lazy';
    img.addEventListener('error', () => {
      // No thumbnail (the server refuses some names): show the shape's emoji instead.
      const e = document.createElement('b');
      e.className = 'emoji';
      e.textContent = s.emoji || '?';
      e.setAttribute('aria-hidden', 'true');
      img.replaceWith(e);
    }, { once: true });
    const span = document.createElement('span');
    span.textContent = s.name;
    label.append(input, img, span);
    g.append(label);
  }
  $('gallery-empty').hidden = shown > 0;
}
$('shape-search').addEventListener('input', renderGallery);

function effectiveScript() {
  return $('script').value || guessScript($('word').value);
}

function renderFonts() {
  const sel = $('font');
  const was = sel.value;
  const script = effectiveScript();
  sel.textContent = '';
  sel.append(new Option(`Default for ${script}`, ''));
  const fits = state.fonts.filter((f) => f.scripts.includes(script));
  const rest = state.fonts.filter((f) => !f.scripts.includes(script));
  for (const f of fits) sel.append(new Option(f.name, f.name));
  if (rest.length) {
    const grp = document.createElement('optgroup');
    grp.label = `Not covering ${script}`;
    for (const f of rest) grp.append(new Option(f.name, f.name));
    sel.append(grp);
  }
  if ([...sel.options].some((o) => o.value === was)) sel.value = was;
}

// ---------------------------------------------------------------- language guess

function guessScript(word) {
  if (/[\p{Script=Hiragana}\p{Script=Katakana}]/u.test(word)) return 'japanese';
  if (/\p{Script=Hangul}/u.test(word)) return 'korean';
  if (/\p{Script=Han}/u.test(word)) return 'chinese';
  if (/\p{Script=Arabic}/u.test(word)) return 'arabic';
  if (/\p{Script=Latin}/u.test(word) || !word.trim()) return 'latin';
  return 'other';
}

function updateScriptHint() {
  const g = guessScript($('word').value);
  $('script').options[0].textContent = `Auto (${g})`;
  $('script-hint').textContent = $('script').value ? 'Chosen by you.' : 'Guessed from the script.';
  renderFonts();
}
$('word').addEventListener('input', () => { clearErrors(['word']); updateScriptHint(); });
$('script').addEventListener('change', () => { clearErrors(['script']); updateScriptHint(); });
$('font').addEventListener('change', () => clearErrors(['font']));
for (const id of ['candidates', 'top', 'iterations', 'seed']) $(id).addEventListener('input', () => clearErrors([id]));

// ---------------------------------------------------------------- shape source

function source() {
  return document.querySelector('input[name=source]:checked').value;
}
for (const r of document.querySelectorAll('input[name=source]')) {
  r.addEventListener('change', () => {
    for (const s of ['gallery', 'upload', 'draw']) $('src-' + s).hidden = source() !== s;
    clearErrors(['shape']);
    updatePreview();
  });
}
$('upload').addEventListener('change', () => {
  state.uploadBlob = $('upload').files[0] || null;
  clearErrors(['shape']);
  updatePreview();
});

// Drawing: black paint on transparency (the server reads alpha > 127 as the object).
const draw = $('draw');
const dctx = draw.getContext('2d');
let stroke = null;
function drawPoint(ev) {
  const r = draw.getBoundingClientRect();
  const x = ((ev.clientX - r.left) / r.width) * draw.width;
  const y = ((ev.clientY - r.top) / r.height) * draw.height;
  const eraser = document.querySelector('input[name=tool]:checked').value === 'eraser';
  dctx.globalCompositeOperation = eraser ? 'destination-out' : 'source-over';
  dctx.strokeStyle = dctx.fillStyle = '#000';
  dctx.lineWidth = +$('brush-size').value;
  dctx.lineCap = dctx.lineJoin = 'round';
  dctx.beginPath();
  if (stroke) { dctx.moveTo(stroke.x, stroke.y); dctx.lineTo(x, y); dctx.stroke(); } else {
    dctx.arc(x, y, dctx.lineWidth / 2, 0, Math.PI * 2);
    dctx.fill();
  }
  stroke = { x, y };
  if (!eraser) state.drawn = true;
}
draw.addEventListener('pointerdown', (ev) => { draw.setPointerCapture(ev.pointerId); stroke = null; drawPoint(ev); ev.preventDefault(); });
draw.addEventListener('pointermove', (ev) => { if (stroke) drawPoint(ev); });
for (const t of ['pointerup', 'pointercancel']) {
  draw.addEventListener(t, () => { if (stroke) { stroke = null; clearErrors(['shape']); updatePreview(); } });
}
$('draw-clear').addEventListener('click', () => { dctx.clearRect(0, 0, draw.width, draw.height); state.drawn = false; updatePreview(); });

function drawnBlob() {
  return new Promise((resolve) => draw.toBlob(resolve, 'image/png'));
}

// ---------------------------------------------------------------- mask preview

// The same rule as the engine (worker/src/mask/load.rs): alpha > 127 when the image has
// any transparency, otherwise the Otsu class of luminance that touches the border less.
function binarise(data, w, h) {
  const n = w * h, out = new Uint8Array(n);
  let alpha = false;
  for (let i = 0; i < n; i++) if (data[i * 4 + 3] < 255) { alpha = true; break; }
  if (alpha) {
    for (let i = 0; i < n; i++) out[i] = data[i * 4 + 3] > 127 ? 1 : 0;
    return out;
  }
  const lum = new Uint8Array(n), hist = new Float64Array(256);
  for (let i = 0; i < n; i++) {
    const l = Math.floor((299 * data[i * 4] + 587 * data[i * 4 + 1] + 114 * data[i * 4 + 2] + 500) / 1000);
    lum[i] = l;
    hist[l]++;
  }
  let sum = 0;
  for (let i = 0; i < 256; i++) sum += i * hist[i];
  let w0 = 0, s0 = 0, best = -1, t = 255;
  for (let i = 0; i < 256; i++) {
    w0 += hist[i]; s0 += i * hist[i];
    const w1 = n - w0;
    if (w0 === 0 || w1 === 0) continue;
    const m0 = s0 / w0, m1 = (sum - s0) / w1, v = w0 * w1 * (m0 - m1) ** 2;
    if (v > best) { best = v; t = i; }
  }
  let bDark = 0, bLight = 0;
  const edge = (i) => { if (lum[i] <= t) bDark++; else bLight++; };
  for (let x = 0; x < w; x++) { edge(x); edge((h - 1) * w + x); }
  for (let y = 0; y < h; y++) { edge(y * w); edge(y * w + w - 1); }
  const objDark = bDark <= bLight;
  for (let i = 0; i < n; i++) out[i] = (lum[i] <= t) === objDark ? 1 : 0;
  return out;
}

let previewSeq = 0;
async function updatePreview() {
  const seq = ++previewSeq;
  const c = $('mask-preview'), ctx = c.getContext('2d');
  const W = c.width, H = c.height;
  let image = null, what = '';
  try {
    const src = source();
    if (src === 'gallery' && state.shape) {
      image = await loadImage(`/v1/shapes/${encodeURIComponent(state.shape)}.png`);
      what = `built-in “${state.shape}”`;
    } else if (src === 'upload' && state.uploadBlob) {
      image = await loadImage(URL.createObjectURL(state.uploadBlob));
      what = 'your image';
    } else if (src === 'draw' && state.drawn) {
      image = draw;
      what = 'your drawing';
    }
  } catch { image = null; what = 'an image the browser cannot read'; }
  if (seq !== previewSeq) return;
  ctx.fillStyle = '#fff';
  ctx.fillRect(0, 0, W, H);
  if (!image) {
    ctx.fillStyle = '#9aa1ae';
    ctx.font = '12px system-ui';
    ctx.textAlign = 'center';
    ctx.fillText(what ? 'cannot preview' : 'no shape yet', W / 2, H / 2);
    $('mask-caption').textContent = what ? `The server will judge ${what}.` : 'Choose, upload or draw a shape.';
    return;
  }
  const iw = image.naturalWidth || image.width, ih = image.naturalHeight || image.height;
  const s = Math.min(W / iw, H / ih), dw = Math.max(1, Math.round(iw * s)), dh = Math.max(1, Math.round(ih * s));
  const tmp = document.createElement('canvas');
  tmp.width = dw; tmp.height = dh;
  const tctx = tmp.getContext('2d');
  tctx.drawImage(image, 0, 0, dw, dh);
  const px = tctx.getImageData(0, 0, dw, dh);
  const bits = binarise(px.data, dw, dh);
  let on = 0;
  for (let i = 0; i < bits.length; i++) {
    on += bits[i];
    const v = bits[i] ? 17 : 255;
    px.data[i * 4] = px.data[i * 4 + 1] = px.data[i * 4 + 2] = v;
    px.data[i * 4 + 3] = 255;
  }
  ctx.putImageData(px, Math.floor((W - dw) / 2), Math.floor((H - dh) / 2));
  const pct = Math.round((100 * on) / bits.length);
  c.setAttribute('aria-label', `Mask preview: ${what}, ${pct}% object`);
  $('mask-caption').textContent = `The mask that will be used: ${what} (${pct}% object).`;
}

function loadImage(src) {
  return new Promise((resolve, reject) => {
    const img = new Image();
    img.onload = () => resolve(img);
    img.onerror = reject;
    img.src = src;
  });
}

// ---------------------------------------------------------------- submit

function intOrNull(id) {
  const v = $(id).value.trim();
  return v === '' ? null : Number(v);
}

async function readSpec() {
  const spec = { word: $('word').value };
  if ($('script').value) spec.script = $('script').value;
  if ($('font').value) spec.font = $('font').value;
  const k = intOrNull('candidates'), n = intOrNull('top'), it = intOrNull('iterations');
  if (k !== null) spec.candidates = k;
  if (n !== null) spec.top = n;
  if (it !== null) spec.iterations = it;
  if (state.seedSupported && intOrNull('seed') !== null) spec.seed = intOrNull('seed');
  spec.refine = $('refine').checked;
  let mask = null;
  const src = source();
  if (src === 'gallery') { if (state.shape) spec.shape = state.shape; }
  else if (src === 'upload') mask = state.uploadBlob;
  else if (src === 'draw' && state.drawn) mask = await drawnBlob();
  return { spec, mask };
}

async function submit(spec, mask) {
  const headers = { 'Idempotency-Key': crypto.randomUUID() };
  if (!mask) return api('/v1/jobs', { method: 'POST', json: spec, headers });
  const fd = new FormData();
  fd.append('spec', new Blob([JSON.stringify(spec)], { type: 'application/json' }));
  fd.append('mask', mask, 'mask.png');
  return api('/v1/jobs', { method: 'POST', body: fd, headers });
}

$('compose').addEventListener('submit', async (ev) => {
  ev.preventDefault();
  clearErrors([...FIELDS, 'form']);
  const btn = $('submit');
  btn.disabled = true;
  try {
    const { spec, mask } = await readSpec();
    const job = await submit(spec, mask);
    state.specs.set(job.id, { spec, mask });
    showJob(job);
    loadHistory();
  } catch (e) {
    if (e.code === 'unauthorized') return signOut();
    showFormError(e);
  } finally {
    btn.disabled = false;
  }
});

// ---------------------------------------------------------------- watching a job

function resetShown() {
  state.watch?.abort();
  state.watch = null;
  for (const u of state.blobs) URL.revokeObjectURL(u);
  state.blobs = [];
  state.cands = new Map();
  state.results = [];
  $('cands').textContent = '';
  $('ranked').textContent = '';
  $('big').removeAttribute('src');
  delete $('big').dataset.for;
  $('results').hidden = true;
  clearErrors(['job', 'results']);
}

function showJob(job) {
  resetShown();
  state.job = job;
  $('intro').hidden = true;
  $('job').hidden = false;
  $('job-h').textContent = `“${job.word}” · ${job.mask.replace(/^shape:/, '')}`;
  $('job').dataset.id = job.id;
  $('job-mask').removeAttribute('src');
  $('job-mask').alt = 'The mask as the server uses it';
  loadImg($('job-mask'), job.mask_url);
  for (const c of job.global_candidates || []) addCandidate(c);
  for (const r of job.results || []) addResult(r);
  renderJobState();
  if (TERMINAL.has(job.state)) finish();
  else watch(job.id);
  $('job').scrollIntoView({ block: 'nearest', behavior: 'smooth' });
}

function renderJobState() {
  const job = state.job;
  const ol = $('stages');
  ol.textContent = '';
  const at = STAGES.indexOf(job.state);
  for (const [i, s] of STAGES.entries()) {
    const li = document.createElement('li');
    li.textContent = s === 'succeeded' ? 'done' : s;
    if (job.state === 'failed' || job.state === 'cancelled') {
      if (i === 0) li.classList.add('done');
    } else if (i < at || job.state === 'succeeded') li.classList.add('done');
    else if (i === at) { li.classList.add('now'); li.setAttribute('aria-current', 'step'); }
    if (s === 'local' && (job.local === 'skipped' || job.local === 'unavailable')) {
      li.textContent = `local: ${job.local}`;
      li.className = 'skipped';
    }
    ol.append(li);
  }
  if (job.state === 'failed' || job.state === 'cancelled') {
    const li = document.createElement('li');
    li.className = 'bad';
    li.textContent = job.state;
    li.setAttribute('aria-current', 'step');
    ol.append(li);
  }
  const p = job.progress || { global: {}, local: {}, fraction: 0 };
  const g = p.global || {}, l = p.local || {};
  const stopped = job.state === 'failed' || job.state === 'cancelled';
  // A stopped job's bar shows the work that finished, not the tasks that were revoked.
  $('progress').value = job.state === 'succeeded' ? 1
    : stopped ? ((g.done || 0) + (l.done || 0)) / Math.max(1, (g.total || 0) + (l.total || 0)) : p.fraction || 0;
  let text = `${cap(job.state)} · ${g.done || 0} of ${g.total || job.candidates} candidates`;
  if (l.total) text += ` · ${l.done || 0} of ${l.total} refined`;
  $('progress').classList.toggle('stopped', stopped);
  if (!stopped) text += ` · ${Math.round(100 * ($('progress').value || 0))}%`;
  $('status').textContent = text;
  $('cancel').disabled = TERMINAL.has(job.state);
  $('cancel').hidden = TERMINAL.has(job.state);
  if (job.error) showError('job', job.error.message);
  markTop();
}

const cap = (s) => s.charAt(0).toUpperCase() + s.slice(1);
const fmt = (x) => (typeof x === 'number' ? x.toFixed(3) : '–');

function addCandidate(c) {
  if (state.cands.has(c.seed)) return;
  const li = document.createElement('li');
  li.dataset.seed = c.seed;
  li.dataset.iou = c.hull_iou;
  const img = document.createElement('img');
  img.alt = `Candidate seed ${c.seed}`;
  loadImg(img, c.links.png);
  const meta = document.createElement('div');
  meta.className = 'meta';
  meta.innerHTML = '<span class="s"></span><span class="v"></span>';
  meta.querySelector('.s').textContent = `seed ${c.seed}`;
  meta.querySelector('.v').textContent = `IoU ${fmt(c.hull_iou)}`;
  li.append(img, meta);
  state.cands.set(c.seed, li);
  // Keep the grid in seed order (they arrive in any order).
  const after = [...$('cands').children].find((x) => +x.dataset.seed > c.seed);
  $('cands').insertBefore(li, after || null);
  markTop();
}

// The culled top N: best hull IoU, ties by seed (as the scheduler ranks them).
function markTop() {
  const job = state.job;
  if (!job) return;
  const culled = ['local', 'succeeded'].includes(job.state) || (job.state === 'culling' && state.cands.size >= job.candidates);
  const lis = [...state.cands.values()];
  const ranked = lis.slice().sort((a, b) => b.dataset.iou - a.dataset.iou || a.dataset.seed - b.dataset.seed);
  const top = new Set(culled ? ranked.slice(0, job.top) : []);
  for (const li of lis) {
    if (li.classList.contains('result')) continue;
    li.classList.toggle('top', top.has(li));
    li.classList.toggle('culled', culled && !top.has(li));
    li.querySelector('.badge')?.remove();
    if (top.has(li)) {
      const b = document.createElement('span');
      b.className = 'badge';
      b.textContent = `top ${ranked.indexOf(li) + 1}`;
      li.append(b);
    }
  }
  $('cands-h').textContent = culled
    ? `Candidates: ${state.cands.size} of ${job.candidates}, top ${job.top} kept`
    : `Candidates: ${state.cands.size} of ${job.candidates}`;
}

function addResult(r) {
  if (state.results.some((x) => x.rank === r.rank)) return;
  state.results.push(r);
  state.results.sort((a, b) => a.rank - b.rank);
  // The refined result replaces its candidate in the grid.
  const li = state.cands.get(r.seed);
  if (li) {
    li.className = 'result';
    li.querySelector('.badge')?.remove();
    const img = li.querySelector('img');
    img.alt = `Result ${r.rank}, seed ${r.seed}`;
    if (r.level === 'local') loadImg(img, r.links.png);
    li.querySelector('.v').textContent = `score ${fmt(r.score)}`;
    const b = document.createElement('span');
    b.className = 'badge';
    b.textContent = `#${r.rank} ${r.level}`;
    li.append(b);
  }
  renderResults();
}

async function watch(id) {
  const ctl = new AbortController();
  state.watch = ctl;
  let last = null, tries = 0;
  while (!ctl.signal.aborted) {
    try {
      const headers = { Accept: 'text/event-stream' };
      if (last) headers['Last-Event-ID'] = last;
      const res = await api(`/v1/jobs/${id}/events`, { raw: true, headers, signal: ctl.signal });
      tries = 0;
      for await (const ev of sse(res.body)) {
        if (ev.id) last = ev.id;
        onEvent(ev);
      }
    } catch (e) {
      if (ctl.signal.aborted) return;
      if (e instanceof ApiError && e.status >= 400 && e.status < 500) return showError('job', e.message);
    }
    if (ctl.signal.aborted) return;
    // The stream ended: done, or dropped (reconnect and resume from the last event id).
    try {
      const job = await api(`/v1/jobs/${id}`, { signal: ctl.signal });
      if (TERMINAL.has(job.state)) {
        state.job = job;
        for (const c of job.global_candidates) addCandidate(c);
        for (const r of job.results) addResult(r);
        renderJobState();
        return finish();
      }
    } catch { /* retry below */ }
    await new Promise((r) => setTimeout(r, Math.min(5000, 300 * 2 ** tries++)));
  }
}

async function* sse(body) {
  const reader = body.pipeThrough(new TextDecoderStream()).getReader();
  let buf = '';
  for (;;) {
    const { value, done } = await reader.read();
    if (done) return;
    buf += value.replace(/\r\n?/g, '\n');
    let i;
    while ((i = buf.indexOf('\n\n')) >= 0) {
      const block = buf.slice(0, i);
      buf = buf.slice(i + 2);
      const ev = { event: 'message', data: '', id: null };
      const data = [];
      for (const line of block.split('\n')) {
        if (!line || line.startsWith(':')) continue;
        const c = line.indexOf(':');
        const f = c < 0 ? line : line.slice(0, c);
        const v = c < 0 ? '' : line.slice(c + 1).replace(/^ /, '');
        if (f === 'event') ev.event = v; else if (f === 'data') data.push(v); else if (f === 'id') ev.id = v;
      }
      if (!data.length) continue;
      try { ev.data = JSON.parse(data.join('\n')); } catch { continue; }
      yield ev;
    }
  }
}

function onEvent(ev) {
  const job = state.job, d = ev.data;
  switch (d.type) {
    case 'state':
      job.state = d.state;
      if (d.message && (d.state === 'failed' || d.state === 'cancelled')) showError('job', d.message);
      break;
    case 'progress': job.progress = d.progress; break;
    case 'candidate': addCandidate(d.candidate); break;
    case 'result': addResult(d.result); break;
  }
  renderJobState();
}

async function finish() {
  state.watch = null;
  // The final view says whether the local level ran, and carries any result we missed.
  try {
    const job = await api(`/v1/jobs/${state.job.id}`);
    if (job.id !== state.job.id) return;
    state.job = job;
    for (const c of job.global_candidates) addCandidate(c);
    for (const r of job.results) addResult(r);
    renderJobState();
  } catch { /* keep what we have */ }
  renderResults();
  loadHistory();
}

$('cancel').addEventListener('click', async () => {
  const job = state.job;
  if (!job) return;
  $('cancel').disabled = true;
  try {
    const v = await api(`/v1/jobs/${job.id}/cancel`, { method: 'POST' });
    state.job = v;
    renderJobState();
  } catch (e) {
    showError('job', e.message);
    $('cancel').disabled = false;
  }
});

// ---------------------------------------------------------------- results

function renderResults() {
  const job = state.job;
  if (!state.results.length) { $('results').hidden = true; return; }
  $('results').hidden = false;
  const note = {
    done: 'Ranked by score after local refinement.',
    skipped: 'Ranked global candidates (refinement was turned off).',
    unavailable: 'Ranked global candidates: this server\u2019s engine has no local refinement yet.',
    pending: 'Results so far.',
  }[job.local] || '';
  $('results-note').textContent = note;
  const ol = $('ranked');
  ol.textContent = '';
  for (const r of state.results) {
    const li = document.createElement('li');
    const b = document.createElement('button');
    b.type = 'button';
    b.setAttribute('aria-pressed', String(r.rank === state.selected));
    b.setAttribute('aria-label', `Result ${r.rank}: seed ${r.seed}, score ${fmt(r.score)}`);
    const img = document.createElement('img');
    img.alt = '';
    loadImg(img, r.links.png);
    const s = document.createElement('span');
    s.textContent = `#${r.rank} · ${fmt(r.score)}`;
    b.append(img, s);
    b.addEventListener('click', () => select(r.rank));
    li.append(b);
    ol.append(li);
  }
  if (!state.results.some((r) => r.rank === state.selected)) state.selected = state.results[0].rank;
  select(state.selected, false);
  const again = $('again');
  if (state.seedSupported) {
    again.textContent = 'Again with another seed';
    $('again-hint').textContent = 'Resubmits this job with a new random seed.';
  } else {
    const k = Math.min(64, job.candidates * 2);
    again.textContent = 'Again with new seeds';
    $('again-hint').textContent = job.candidates >= 64
      ? 'This server numbers seeds 0…K−1 and K is at its maximum (64).'
      : `This server numbers seeds 0…K−1: resubmits with ${k} candidates, so seeds ${job.candidates}…${k - 1} are new.`;
    again.disabled = job.candidates >= 64;
  }
}

async function select(rank, focus = true) {
  state.selected = rank;
  for (const b of $('ranked').querySelectorAll('button')) {
    b.setAttribute('aria-pressed', String(b.getAttribute('aria-label').startsWith(`Result ${rank}:`)));
  }
  const r = state.results.find((x) => x.rank === rank);
  if (!r) return;
  $('big-caption').textContent =
    `#${r.rank} of ${state.results.length} · seed ${r.seed} · ${r.level} · score ${fmt(r.score)} · hull IoU ${fmt(r.hull_iou)}` +
    (r.elapsed_ms ? ` · ${r.elapsed_ms < 1000 ? r.elapsed_ms + ' ms' : (r.elapsed_ms / 1000).toFixed(1) + ' s'}` : '');
  $('big').alt = `“${state.job.word}”, result ${r.rank}`;
  if ($('big').dataset.for === r.links.svg && $('big').src) return;
  $('big').dataset.for = r.links.svg;
  try {
    $('big').src = await limited(() => blobUrl(r.links.svg));
  } catch (e) { showError('results', e.message); }
  if (focus) $('big').scrollIntoView({ block: 'nearest' });
}

async function download(kind) {
  clearErrors(['results']);
  const r = state.results.find((x) => x.rank === state.selected);
  if (!r) return;
  try {
    const url = await blobUrl(r.links[kind]);
    const a = document.createElement('a');
    a.href = url;
    a.download = `${state.job.word}-${r.rank}.${kind}`;
    document.body.append(a);
    a.click();
    a.remove();
  } catch (e) { showError('results', e.message); }
}
$('dl-svg').addEventListener('click', () => download('svg'));
$('dl-png').addEventListener('click', () => download('png'));

$('again').addEventListener('click', async () => {
  clearErrors(['results']);
  const job = state.job;
  let known = state.specs.get(job.id);
  try {
    if (!known) {
      // A job from the history: rebuild its spec from the view (an upload: the mask as used).
      const spec = { word: job.word, candidates: job.candidates, top: job.top };
      let mask = null;
      if (job.mask.startsWith('shape:')) spec.shape = job.mask.slice(6);
      else mask = await (await api(job.mask_url, { raw: true })).blob();
      known = { spec, mask };
    }
    const spec = { ...known.spec };
    if (state.seedSupported) spec.seed = Math.floor(Math.random() * 2 ** 31);
    else spec.candidates = Math.min(64, (spec.candidates ?? job.candidates) * 2);
    const v = await submit(spec, known.mask);
    state.specs.set(v.id, { spec, mask: known.mask });
    showJob(v);
    loadHistory();
  } catch (e) { showError('results', e.message); }
});

// ---------------------------------------------------------------- history

async function loadHistory(cursor) {
  if (cursor === undefined) state.hist.cursors = [];
  clearErrors(['hist']);
  let page;
  try {
    const q = new URLSearchParams({ limit: '8' });
    if (cursor) q.set('cursor', cursor);
    page = await api(`/v1/jobs?${q}`);
  } catch (e) {
    if (e.code === 'unauthorized') return signOut();
    return showError('hist', e.message);
  }
  state.hist.next = page.next_cursor || null;
  const ul = $('hist');
  ul.textContent = '';
  for (const j of page.jobs) {
    const li = document.createElement('li');
    const w = document.createElement('span');
    w.className = 'w';
    w.textContent = j.word;
    w.title = `${j.word} · ${j.mask} · ${j.id}`;
    const m = document.createElement('span');
    m.className = 'm';
    m.textContent = `${j.mask.replace(/^shape:/, '')} · K ${j.candidates}`;
    const st = document.createElement('span');
    st.className = `st ${j.state}`;
    st.textContent = j.state;
    const t = document.createElement('time');
    t.dateTime = new Date(j.created_at).toISOString();
    t.textContent = new Date(j.created_at).toLocaleString([], { month: 'short', day: 'numeric', hour: '2-digit', minute: '2-digit' });
    const b = document.createElement('button');
    b.type = 'button';
    b.textContent = 'Open';
    b.setAttribute('aria-label', `Open job “${j.word}” (${j.state})`);
    b.addEventListener('click', () => showJob(j));
    li.append(w, m, st, t, b);
    ul.append(li);
  }
  $('hist-empty').hidden = page.jobs.length > 0;
  $('hist-older').disabled = !state.hist.next;
  $('hist-newer').disabled = state.hist.cursors.length === 0;
}
$('hist-older').addEventListener('click', () => {
  if (!state.hist.next) return;
  const cursors = [...state.hist.cursors, state.hist.next];
  loadHistory(state.hist.next).then(() => { state.hist.cursors = cursors; $('hist-newer').disabled = false; });
});
$('hist-newer').addEventListener('click', () => loadHistory());
$('hist-refresh').addEventListener('click', () => loadHistory());

updateScriptHint();
updatePreview();
start();
