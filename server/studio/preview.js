// The mask preview: the chosen image, scaled into the preview canvas and binarised by
// the engine's rule (mask.js), with the object's share in the caption.

import { $ } from './dom.js';
import { binarise, pieces } from './mask.js';

export class Preview {
  #canvas = $('mask-preview');
  #seq = 0; // only the latest request draws (image loads finish in any order)

  /**
   * `pick()` resolves to `{ image, what }`: something drawImage takes (or null when no
   * shape is chosen yet) and how the caption names it; it rejects if the image is unreadable.
   */
  async show(pick) {
    const seq = ++this.#seq;
    let image = null, what = '';
    try { ({ image, what } = await pick()); } catch { image = null; what = 'an image the browser cannot read'; }
    if (seq !== this.#seq) return;
    const c = this.#canvas, ctx = c.getContext('2d');
    const W = c.width, H = c.height;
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
    const { kept, specks } = pieces(bits, dw, dh);
    const parts = (kept > 1 ? `, ${kept} pieces, the word across them` : '')
      + (specks ? `, ${specks} speck${specks > 1 ? 's' : ''} dropped` : '');
    c.setAttribute('aria-label', `Mask preview: ${what}, ${pct}% object${parts}`);
    $('mask-caption').textContent = `The mask that will be used: ${what} (${pct}% object${parts}).`;
  }
}

/** An <img> of `src`, once loaded. */
export function loadImage(src) {
  return new Promise((resolve, reject) => {
    const img = new Image();
    img.onload = () => resolve(img);
    img.onerror = reject;
    img.src = src;
  });
}
