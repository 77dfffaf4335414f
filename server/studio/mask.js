// Which pixels of an image the engine takes as the object, for the studio's preview.
// No DOM: node --test checks it against masks the engine made (server/studio/tests/).
//
// This is the first step of the engine's rule (worker/src/mask/load.rs, `binarise`); the
// engine then fills holes, keeps every piece but specks (worker/src/mask/pieces.rs) and fits
// them into its square canvas. The preview draws every binarised pixel, so every piece shows,
// and `pieces` counts what the engine will keep and drop by the same rule.

/** A piece under this share of the object's ink (holes filled) is a speck (the engine's `PIECE_SHARE`). */
export const PIECE_SHARE = 0.02;

/**
 * 1 for object, 0 for background, one byte per pixel of RGBA `data` (`w`×`h`):
 * alpha > 127 when the image has any transparency, otherwise the Otsu class of
 * luminance that touches the border less (dark on light or light on dark).
 */
export function binarise(data, w, h) {
  const n = w * h, out = new Uint8Array(n);
  let alpha = false;
  for (let i = 0; i < n; i++) if (data[i * 4 + 3] < 255) { alpha = true; break; }
  if (alpha) {
    for (let i = 0; i < n; i++) out[i] = data[i * 4 + 3] > 127 ? 1 : 0;
    return out;
  }
  const lum = luminance(data, n);
  const t = otsu(lum);
  let bDark = 0, bLight = 0;
  const edge = (i) => { if (lum[i] <= t) bDark++; else bLight++; };
  for (let x = 0; x < w; x++) { edge(x); edge((h - 1) * w + x); }
  for (let y = 0; y < h; y++) { edge(y * w); edge(y * w + w - 1); }
  const objDark = bDark <= bLight;
  for (let i = 0; i < n; i++) out[i] = (lum[i] <= t) === objDark ? 1 : 0;
  return out;
}

// Rec. 601 weights in integers, rounded, as the engine computes them.
function luminance(data, n) {
  const lum = new Uint8Array(n);
  for (let i = 0; i < n; i++) {
    lum[i] = Math.floor((299 * data[i * 4] + 587 * data[i * 4 + 1] + 114 * data[i * 4 + 2] + 500) / 1000);
  }
  return lum;
}

/** The level maximising the between-class variance; `<= t` is the dark class (255 when flat). */
export function otsu(lum) {
  const n = lum.length, hist = new Float64Array(256);
  for (let i = 0; i < n; i++) hist[lum[i]]++;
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
  return t;
}

/**
 * How many pieces of binarised `bits` (`w`×`h`) the engine keeps and how many specks it
 * drops: holes filled (background the border cannot reach, 4-connected), pieces
 * 8-connected, a piece kept when it holds at least PIECE_SHARE of the ink (the largest always).
 */
export function pieces(bits, w, h) {
  const n = w * h, outside = new Uint8Array(n), stack = [];
  const seed = (i) => { if (!bits[i] && !outside[i]) { outside[i] = 1; stack.push(i); } };
  for (let x = 0; x < w; x++) { seed(x); seed((h - 1) * w + x); }
  for (let y = 0; y < h; y++) { seed(y * w); seed(y * w + w - 1); }
  while (stack.length) {
    const i = stack.pop(), x = i % w;
    if (x > 0) seed(i - 1);
    if (x + 1 < w) seed(i + 1);
    if (i >= w) seed(i - w);
    if (i + w < n) seed(i + w);
  }
  const label = new Int32Array(n), sizes = [];
  for (let s = 0; s < n; s++) {
    if (outside[s] || label[s]) continue;
    const id = sizes.length + 1;
    let size = 0;
    label[s] = id; stack.push(s);
    while (stack.length) {
      const i = stack.pop(), x = i % w, y = (i - x) / w;
      size++;
      for (let dy = -1; dy <= 1; dy++) {
        for (let dx = -1; dx <= 1; dx++) {
          const nx = x + dx, ny = y + dy;
          if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
          const j = ny * w + nx;
          if (!outside[j] && !label[j]) { label[j] = id; stack.push(j); }
        }
      }
    }
    sizes.push(size);
  }
  const ink = sizes.reduce((a, b) => a + b, 0), first = sizes.indexOf(sizes.reduce((a, b) => Math.max(a, b), 0));
  const kept = sizes.filter((s, k) => k === first || s >= PIECE_SHARE * ink).length;
  return { kept, specks: sizes.length - kept };
}
