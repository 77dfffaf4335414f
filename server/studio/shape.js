// Where the job's shape comes from: a built-in silhouette (the gallery, searched on the
// server by name and keyword in the user's language), an uploaded image, or the drawing;
// it keeps the preview in step with the choice.

import { $, clearErrors } from './dom.js';
import { Drawing } from './draw.js';
import { Preview, loadImage } from './preview.js';
import { ShapeSearch, labelLanguage, shapeLabel } from './picker.js';

const TYPING_MS = 150;   // a search starts once typing pauses this long

export class ShapeSource {
  #search;             // the gallery's list: pages of /v1/shapes?q=
  #timer = 0;
  #shape = null;       // the chosen built-in's name
  #upload = null;      // the uploaded file
  #drawing = new Drawing(() => { clearErrors(['shape']); this.update(); });
  #preview = new Preview();

  /** `client`: the page's API client (the catalogue is public, but one client sends every request). */
  constructor(client) {
    this.#search = new ShapeSearch((path) => client.request(path));
    for (const r of document.querySelectorAll('input[name=source]')) {
      r.addEventListener('change', () => {
        for (const s of ['gallery', 'upload', 'draw']) $('src-' + s).hidden = this.kind() !== s;
        clearErrors(['shape']);
        this.update();
      });
    }
    $('upload').addEventListener('change', () => {
      this.#upload = $('upload').files[0] || null;
      clearErrors(['shape']);
      this.update();
    });
    $('shape-search').addEventListener('input', () => {
      clearTimeout(this.#timer);
      this.#timer = setTimeout(() => this.#find($('shape-search').value), TYPING_MS);
    });
    $('gallery-more').addEventListener('click', async () => {
      try {
        if (await this.#search.more()) this.#renderGallery();
      } catch (e) { showGalleryError(e); }
    });
  }

  /** Loads the gallery: the first page of every shape, or of those `query` finds. */
  async #find(query) {
    try {
      if (await this.#search.search(query)) this.#renderGallery();
    } catch (e) { showGalleryError(e); }
  }

  /** 'gallery', 'upload' or 'draw'. */
  kind() {
    return document.querySelector('input[name=source]:checked').value;
  }

  /** Shows the catalogue's first page (the hand-chosen shapes come first). */
  load() {
    return this.#find($('shape-search').value);
  }

  /** What the job spec takes: `{ shape }` (a built-in's name) or `{ mask }` (a PNG/JPEG/WebP blob); empty when nothing is chosen. */
  async choice() {
    const src = this.kind();
    if (src === 'gallery') return this.#shape ? { shape: this.#shape } : {};
    if (src === 'upload') return this.#upload ? { mask: this.#upload } : {};
    return this.#drawing.drawn ? { mask: await this.#drawing.png() } : {};
  }

  /** Redraws the preview for the current choice. */
  update() {
    return this.#preview.show(async () => {
      const src = this.kind();
      if (src === 'gallery' && this.#shape) {
        return { image: await loadImage(`/v1/shapes/${encodeURIComponent(this.#shape)}.png`), what: `built-in “${this.#shape}”` };
      }
      if (src === 'upload' && this.#upload) {
        const url = URL.createObjectURL(this.#upload);
        try { return { image: await loadImage(url), what: 'your image' }; } finally { URL.revokeObjectURL(url); }
      }
      if (src === 'draw' && this.#drawing.drawn) return { image: this.#drawing.canvas, what: 'your drawing' };
      return { image: null, what: '' };
    });
  }

  #renderGallery() {
    const { query, shapes } = this.#search;
    const lang = labelLanguage(query, globalThis.navigator?.languages || []);
    const g = $('gallery');
    g.textContent = '';
    for (const s of shapes) {
      const label = document.createElement('label');
      const shown = shapeLabel(s, lang);
      label.title = [shown, s.name, ...(s.synonyms || [])].filter((x, i, a) => a.indexOf(x) === i).join(', ');
      const input = document.createElement('input');
      input.type = 'radio';
      input.name = 'shape';
      input.value = s.name;
      input.checked = this.#shape === s.name;
      input.addEventListener('change', () => { this.#shape = s.name; clearErrors(['shape']); this.update(); });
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
      span.textContent = shown;
      if (lang === 'ar') span.dir = 'rtl';
      label.append(input, img, span);
      g.append(label);
    }
    $('gallery-empty').textContent = 'No shape matches.';
    $('gallery-empty').hidden = shapes.length > 0;
    $('gallery-more').hidden = !this.#search.hasMore;
    $('gallery-count').textContent = query.trim()
      ? `${this.#search.total} shape${this.#search.total === 1 ? '' : 's'} match “${query.trim()}”`
      : `${this.#search.total} built-in shapes`;
  }
}

function showGalleryError(e) {
  const p = $('gallery-empty');
  p.textContent = e.message;
  p.hidden = false;
}
