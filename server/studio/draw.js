// The drawing canvas: black paint on transparency (the engine reads alpha > 127 as the
// object), a brush and an eraser.

import { $ } from './dom.js';

export class Drawing {
  canvas = $('draw');
  #ctx = this.canvas.getContext('2d');
  #stroke = null;     // the last point of the stroke under way
  /** Whether anything has been painted since the last clear. */
  drawn = false;

  /** `onStroke` runs after each finished stroke and after a clear. */
  constructor(onStroke) {
    const c = this.canvas;
    c.addEventListener('pointerdown', (ev) => { c.setPointerCapture(ev.pointerId); this.#stroke = null; this.#point(ev); ev.preventDefault(); });
    c.addEventListener('pointermove', (ev) => { if (this.#stroke) this.#point(ev); });
    for (const t of ['pointerup', 'pointercancel']) {
      c.addEventListener(t, () => { if (this.#stroke) { this.#stroke = null; onStroke(); } });
    }
    $('draw-clear').addEventListener('click', () => {
      this.#ctx.clearRect(0, 0, c.width, c.height);
      this.drawn = false;
      onStroke();
    });
  }

  #point(ev) {
    const c = this.canvas, ctx = this.#ctx;
    const r = c.getBoundingClientRect();
    const x = ((ev.clientX - r.left) / r.width) * c.width;
    const y = ((ev.clientY - r.top) / r.height) * c.height;
    const eraser = document.querySelector('input[name=tool]:checked').value === 'eraser';
    ctx.globalCompositeOperation = eraser ? 'destination-out' : 'source-over';
    ctx.strokeStyle = ctx.fillStyle = '#000';
    ctx.lineWidth = +$('brush-size').value;
    ctx.lineCap = ctx.lineJoin = 'round';
    ctx.beginPath();
    const s = this.#stroke;
    if (s) { ctx.moveTo(s.x, s.y); ctx.lineTo(x, y); ctx.stroke(); } else {
      ctx.arc(x, y, ctx.lineWidth / 2, 0, Math.PI * 2);
      ctx.fill();
    }
    this.#stroke = { x, y };
    if (!eraser) this.drawn = true;
  }

  /** The drawing as PNG (what is uploaded). */
  png() {
    return new Promise((resolve) => this.canvas.toBlob(resolve, 'image/png'));
  }
}
