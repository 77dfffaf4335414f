// Where the job's shape comes from: a built-in silhouette (the searchable gallery), an
// uploaded image, or the drawing; it keeps the preview in step with the choice.

import { $, clearErrors } from './dom.js';
import { Drawing } from './draw.js';
import { Preview, loadImage } from './preview.js';

export class ShapeSource {
  #shapes = [];        // the catalogue's built-in shapes
  #shape = null;       // the chosen built-in's name
  #upload = null;      // the uploaded file
  #drawing = new Drawing(() => { clearErrors(['shape']); this.update(); });
  #preview = new Preview();

  constructor() {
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
    $('shape-search').addEventListener('input', () => this.#renderGallery());
  }

  /** 'gallery', 'upload' or 'draw'. */
  kind() {
    return document.querySelector('input[name=source]:checked').value;
  }

  setShapes(shapes) {
    this.#shapes = shapes;
    this.#renderGallery();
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
    const q = $('shape-search').value.trim().toLowerCase();
    const g = $('gallery');
    g.textContent = '';
    let shown = 0;
    for (const s of this.#shapes) {
      const hay = [s.name, ...(s.synonyms || [])].join(' ').toLowerCase();
      if (q && !hay.includes(q) && s.emoji !== q) continue;
      shown++;
      const label = document.createElement('label');
      label.title = [s.name, ...(s.synonyms || [])].join(', ');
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
      span.textContent = s.name;
      label.append(input, img, span);
      g.append(label);
    }
    $('gallery-empty').hidden = shown > 0;
  }
}
