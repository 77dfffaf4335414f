// "Your jobs": the signed-in user's jobs, newest first, paged with the API's cursor.

import { $, showError, clearErrors } from './dom.js';

export class History {
  #client;
  #onOpen;
  #onUnauthorized;
  #cursors = [];  // the cursors of the pages before the shown one (empty: the newest)
  #next = null;   // the cursor of the page after it

  /** `onOpen(job)` shows a listed job; `onUnauthorized()` runs when the key stopped working. */
  constructor({ client, onOpen, onUnauthorized }) {
    this.#client = client;
    this.#onOpen = onOpen;
    this.#onUnauthorized = onUnauthorized;
    $('hist-older').addEventListener('click', () => {
      if (!this.#next) return;
      const cursors = [...this.#cursors, this.#next];
      this.load(this.#next).then(() => { this.#cursors = cursors; $('hist-newer').disabled = false; });
    });
    $('hist-newer').addEventListener('click', () => this.load());
    $('hist-refresh').addEventListener('click', () => this.load());
  }

  /** Shows the page at `cursor`; without one, the newest page. */
  async load(cursor) {
    if (cursor === undefined) this.#cursors = [];
    clearErrors(['hist']);
    let page;
    try {
      const q = new URLSearchParams({ limit: '8' });
      if (cursor) q.set('cursor', cursor);
      page = await this.#client.request(`/v1/jobs?${q}`);
    } catch (e) {
      if (e.code === 'unauthorized') return this.#onUnauthorized();
      return showError('hist', e.message);
    }
    this.#next = page.next_cursor || null;
    const ul = $('hist');
    ul.textContent = '';
    for (const j of page.jobs) ul.append(this.#item(j));
    $('hist-empty').hidden = page.jobs.length > 0;
    $('hist-older').disabled = !this.#next;
    $('hist-newer').disabled = this.#cursors.length === 0;
  }

  #item(j) {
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
    b.addEventListener('click', () => this.#onOpen(j));
    li.append(w, m, st, t, b);
    return li;
  }
}
