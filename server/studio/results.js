// The shown job's ranked results: the list, the selected one large, its downloads and
// the "again" button.

import { $, showError, clearErrors } from './dom.js';
import { fmt, leanOf, readOf, stretchOf } from './format.js';

const NOTE = {
  done: 'Ranked by score after local refinement.',
  skipped: 'Ranked global candidates (refinement was turned off).',
  unavailable: 'Ranked global candidates: this server\u2019s engine has no local refinement yet.',
  pending: 'Results so far.',
};

export class Results {
  #images;
  #seed;          // Promise<boolean>: the server takes a `seed`
  #job = null;    // the view of the job these results belong to
  #list = [];     // ResultView[], by rank
  #selected = 1;  // the rank shown large

  /** `onAgain(job)` resubmits the job with new seeds (its errors are shown here). */
  constructor({ images, seedSupported, onAgain }) {
    this.#images = images;
    this.#seed = seedSupported;
    $('dl-svg').addEventListener('click', () => this.#download('svg'));
    $('dl-png').addEventListener('click', () => this.#download('png'));
    $('again').addEventListener('click', async () => {
      clearErrors(['results']);
      try { await onAgain(this.#job); } catch (e) { showError('results', e.message); }
    });
  }

  /** Forgets the shown results (another job is shown). */
  reset() {
    this.#list = [];
    $('ranked').textContent = '';
    $('big').removeAttribute('src');
    delete $('big').dataset.for;
    $('results').hidden = true;
  }

  /** Adds a result; false if its rank is already there. */
  add(r) {
    if (this.#list.some((x) => x.rank === r.rank)) return false;
    this.#list.push(r);
    this.#list.sort((a, b) => a.rank - b.rank);
    return true;
  }

  async render(job) {
    this.#job = job;
    if (!this.#list.length) { $('results').hidden = true; return; }
    $('results').hidden = false;
    $('results-note').textContent = NOTE[job.local] || '';
    const ol = $('ranked');
    ol.textContent = '';
    for (const r of this.#list) {
      const li = document.createElement('li');
      const b = document.createElement('button');
      b.type = 'button';
      b.setAttribute('aria-pressed', String(r.rank === this.#selected));
      b.setAttribute('aria-label', `Result ${r.rank}: seed ${r.seed}, score ${fmt(r.score)}`);
      const img = document.createElement('img');
      img.alt = '';
      this.#images.show(img, r.links.png);
      const s = document.createElement('span');
      s.textContent = `#${r.rank} · ${fmt(r.score)}`;
      b.append(img, s);
      b.addEventListener('click', () => this.#select(r.rank));
      li.append(b);
      ol.append(li);
    }
    if (!this.#list.some((r) => r.rank === this.#selected)) this.#selected = this.#list[0].rank;
    this.#select(this.#selected, false);
    const again = $('again');
    if (await this.#seed) {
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

  async #select(rank, focus = true) {
    this.#selected = rank;
    for (const b of $('ranked').querySelectorAll('button')) {
      b.setAttribute('aria-pressed', String(b.getAttribute('aria-label').startsWith(`Result ${rank}:`)));
    }
    const r = this.#list.find((x) => x.rank === rank);
    if (!r) return;
    const big = $('big');
    $('big-caption').textContent =
      `#${r.rank} of ${this.#list.length} · seed ${r.seed} · ${r.level} · score ${fmt(r.score)} · hull IoU ${fmt(r.hull_iou)}` + readOf(r, ' · ') + stretchOf(r, ' · ') + leanOf(r, ' · ') +
      (r.elapsed_ms ? ` · ${r.elapsed_ms < 1000 ? r.elapsed_ms + ' ms' : (r.elapsed_ms / 1000).toFixed(1) + ' s'}` : '');
    big.alt = `“${this.#job.word}”, result ${r.rank}`;
    if (big.dataset.for === r.links.svg && big.src) return;
    big.dataset.for = r.links.svg;
    try {
      big.src = await this.#images.queued(r.links.svg);
    } catch (e) { showError('results', e.message); }
    if (focus) big.scrollIntoView({ block: 'nearest' });
  }

  async #download(kind) {
    clearErrors(['results']);
    const r = this.#list.find((x) => x.rank === this.#selected);
    if (!r) return;
    try {
      const a = document.createElement('a');
      a.href = await this.#images.url(r.links[kind]);
      a.download = `${this.#job.word}-${r.rank}.${kind}`;
      document.body.append(a);
      a.click();
      a.remove();
    } catch (e) { showError('results', e.message); }
  }
}
