// The job being watched: its stages and progress, its candidates as they arrive (the
// culled top N marked), its results, and cancelling it. Live updates come from the
// job's event stream, resumed from the last event id when the connection drops.

import { $, showError, clearErrors } from './dom.js';
import { ApiError } from './api.js';
import { EventStreamParser, readEvents } from './events.js';
import { Images } from './images.js';
import { Results } from './results.js';
import { cap, fmt, leanOf, readOf, stretchOf } from './format.js';

const STAGES = ['queued', 'global', 'culling', 'local', 'succeeded'];
const TERMINAL = new Set(['succeeded', 'failed', 'cancelled']);

export class JobView {
  #client;
  #images;
  #results;
  #onFinished;
  #job = null;        // the JobView (API) being shown
  #watch = null;      // AbortController of the live stream
  #cands = new Map(); // seed -> <li>

  /** `onFinished()` runs once the shown job reaches a final state. */
  constructor({ client, seedSupported, onAgain, onFinished }) {
    this.#client = client;
    this.#images = new Images(client);
    this.#results = new Results({ images: this.#images, seedSupported, onAgain });
    this.#onFinished = onFinished;
    $('cancel').addEventListener('click', () => this.#cancel());
  }

  /** Shows `job` (an API job view) and follows it until it is final. */
  show(job) {
    this.#reset();
    this.#job = job;
    $('intro').hidden = true;
    $('job').hidden = false;
    $('job-h').textContent = `“${job.word}” · ${job.mask.replace(/^shape:/, '')}`;
    $('job').dataset.id = job.id;
    $('job-mask').removeAttribute('src');
    $('job-mask').alt = 'The mask as the server uses it';
    this.#images.show($('job-mask'), job.mask_url);
    this.#merge(job);
    if (TERMINAL.has(job.state)) this.#finish();
    else this.#follow(job.id);
    $('job').scrollIntoView({ block: 'nearest', behavior: 'smooth' });
  }

  /** Stops following the stream (signing out). */
  stop() {
    this.#watch?.abort();
  }

  #reset() {
    this.#watch?.abort();
    this.#watch = null;
    this.#images.revokeAll();
    this.#cands = new Map();
    $('cands').textContent = '';
    this.#results.reset();
    clearErrors(['job', 'results']);
  }

  // A full view's candidates and results (the known ones are skipped), then the stages.
  #merge(job) {
    for (const c of job.global_candidates || []) this.#addCandidate(c);
    for (const r of job.results || []) this.#addResult(r);
    this.#renderState();
  }

  async #follow(id) {
    const ctl = new AbortController();
    this.#watch = ctl;
    const parser = new EventStreamParser();
    let tries = 0;
    while (!ctl.signal.aborted) {
      try {
        const headers = { Accept: 'text/event-stream' };
        if (parser.lastEventId) headers['Last-Event-ID'] = parser.lastEventId;
        const res = await this.#client.request(`/v1/jobs/${id}/events`, { raw: true, headers, signal: ctl.signal });
        tries = 0;
        for await (const ev of readEvents(res.body, parser)) {
          let data;
          try { data = JSON.parse(ev.data); } catch { continue; }
          this.#onEvent(data);
        }
      } catch (e) {
        if (ctl.signal.aborted) return;
        if (e instanceof ApiError && e.status >= 400 && e.status < 500) return showError('job', e.message);
      }
      if (ctl.signal.aborted) return;
      // The stream ended: done, or dropped (reconnect and resume from the last event id).
      try {
        const job = await this.#client.request(`/v1/jobs/${id}`, { signal: ctl.signal });
        if (TERMINAL.has(job.state)) {
          this.#job = job;
          this.#merge(job);
          return this.#finish();
        }
      } catch { /* retry below */ }
      await new Promise((r) => setTimeout(r, Math.min(5000, (parser.retry ?? 300) * 2 ** tries++)));
    }
  }

  #onEvent(d) {
    const job = this.#job;
    switch (d.type) {
      case 'state':
        job.state = d.state;
        if (d.message && (d.state === 'failed' || d.state === 'cancelled')) showError('job', d.message);
        break;
      case 'progress': job.progress = d.progress; break;
      case 'candidate': this.#addCandidate(d.candidate); break;
      case 'result': this.#addResult(d.result); break;
    }
    this.#renderState();
  }

  async #finish() {
    this.#watch = null;
    const id = this.#job.id;
    // The final view says whether the local level ran, and carries any result we missed.
    try {
      const job = await this.#client.request(`/v1/jobs/${id}`);
      if (this.#job.id !== id) return; // another job is shown meanwhile
      this.#job = job;
      this.#merge(job);
    } catch { /* keep what we have */ }
    this.#results.render(this.#job);
    this.#onFinished();
  }

  async #cancel() {
    const job = this.#job;
    if (!job) return;
    $('cancel').disabled = true;
    try {
      this.#job = await this.#client.request(`/v1/jobs/${job.id}/cancel`, { method: 'POST' });
      this.#renderState();
    } catch (e) {
      showError('job', e.message);
      $('cancel').disabled = false;
    }
  }

  #addCandidate(c) {
    if (this.#cands.has(c.seed)) return;
    const li = document.createElement('li');
    li.dataset.seed = c.seed;
    li.dataset.score = c.score;
    const img = document.createElement('img');
    img.alt = `Candidate seed ${c.seed}`;
    this.#images.show(img, c.links.png);
    const meta = document.createElement('div');
    meta.className = 'meta';
    meta.innerHTML = '<span class="s"></span><span class="v"></span>';
    meta.querySelector('.s').textContent = `seed ${c.seed}`;
    meta.querySelector('.v').textContent = `IoU ${fmt(c.hull_iou)}` + readOf(c) + stretchOf(c) + leanOf(c);
    li.append(img, meta);
    this.#cands.set(c.seed, li);
    // Keep the grid in seed order (they arrive in any order).
    const after = [...$('cands').children].find((x) => +x.dataset.seed > c.seed);
    $('cands').insertBefore(li, after || null);
    this.#markTop();
  }

  // The culled top N: best score, ties by seed (as the scheduler ranks them).
  #markTop() {
    const job = this.#job;
    if (!job) return;
    const n = this.#cands.size;
    const culled = ['local', 'succeeded'].includes(job.state) || (job.state === 'culling' && n >= job.candidates);
    const lis = [...this.#cands.values()];
    const ranked = lis.slice().sort((a, b) => b.dataset.score - a.dataset.score || a.dataset.seed - b.dataset.seed);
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
      ? `Candidates: ${n} of ${job.candidates}, top ${job.top} kept`
      : `Candidates: ${n} of ${job.candidates}`;
  }

  #addResult(r) {
    if (!this.#results.add(r)) return;
    // The refined result replaces its candidate in the grid.
    const li = this.#cands.get(r.seed);
    if (li) {
      li.className = 'result';
      li.querySelector('.badge')?.remove();
      const img = li.querySelector('img');
      img.alt = `Result ${r.rank}, seed ${r.seed}`;
      if (r.level === 'local') this.#images.show(img, r.links.png);
      li.querySelector('.v').textContent = `score ${fmt(r.score)}`;
      const b = document.createElement('span');
      b.className = 'badge';
      b.textContent = `#${r.rank} ${r.level}`;
      li.append(b);
    }
    this.#results.render(this.#job);
  }

  #renderState() {
    const job = this.#job;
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
    this.#markTop();
  }
}
