// The preview's binarisation (mask.js) against masks the engine made: the fixtures in
// worker/tests/fixtures/binarise/, which worker/tests/binarise_fixtures.rs re-derives
// with the engine on every cargo test. The images are built so that the engine's steps
// after binarising change nothing (see that file), so the JS copy must match exactly:
// no tolerance.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { binarise, otsu, pieces } from '../mask.js';

const DIR = fileURLToPath(new URL('../../../worker/tests/fixtures/binarise/', import.meta.url));

/** RGBA pixels of a PAM (P7, RGB_ALPHA) file. */
function readPam(name) {
  const bytes = readFileSync(DIR + name);
  const end = bytes.indexOf('ENDHDR\n') + 'ENDHDR\n'.length;
  const header = bytes.subarray(0, end).toString('latin1');
  const field = (k) => new RegExp(`^${k} (\\S+)$`, 'm').exec(header)[1];
  assert.equal(field('TUPLTYPE'), 'RGB_ALPHA');
  const w = +field('WIDTH'), h = +field('HEIGHT');
  const data = new Uint8Array(bytes.subarray(end));
  assert.equal(data.length, w * h * 4);
  return { data, w, h };
}

/** The bits of a plain PBM (P1, 1 = object), one text row per pixel row. */
function readPbm(name) {
  const [magic, dims, ...rows] = readFileSync(DIR + name, 'utf8').trim().split('\n');
  assert.equal(magic, 'P1');
  const [w, h] = dims.split(' ').map(Number);
  const bits = Uint8Array.from(rows.join(''), Number);
  assert.equal(bits.length, w * h);
  return { bits, w, h };
}

function differing(a, b) {
  let n = 0;
  for (let i = 0; i < a.length; i++) n += a[i] !== b[i];
  return n;
}

for (const name of ['grey-on-white', 'light-on-dark', 'alpha']) {
  test(`${name}: the preview's mask is the engine's, pixel for pixel`, () => {
    const img = readPam(`${name}.pam`);
    const want = readPbm(`${name}.pbm`);
    assert.deepEqual([img.w, img.h], [want.w, want.h]);
    const got = binarise(img.data, img.w, img.h);
    assert.equal(differing(got, want.bits), 0, `${differing(got, want.bits)} of ${got.length} pixels differ`);
  });
}

// The fixtures only tie the JS to the engine if a simpler rule would fail on them.
test('the fixtures tell Otsu, the border rule and alpha apart from simpler rules', () => {
  const lum = ({ data, w, h }) => Array.from({ length: w * h }, (_, i) =>
    Math.floor((299 * data[i * 4] + 587 * data[i * 4 + 1] + 114 * data[i * 4 + 2] + 500) / 1000));
  const grey = readPam('grey-on-white.pam');
  const fixed = Uint8Array.from(lum(grey), (l) => (l < 128 ? 1 : 0));
  assert.ok(differing(fixed, readPbm('grey-on-white.pbm').bits) > 20, 'a fixed threshold of 128 would pass');
  const inverted = readPam('light-on-dark.pam');
  const darkIsObject = Uint8Array.from(lum(inverted), (l) => (l <= otsu(lum(inverted)) ? 1 : 0));
  assert.ok(differing(darkIsObject, readPbm('light-on-dark.pbm').bits) > 1000, 'always taking the dark class would pass');
  const alpha = readPam('alpha.pam');
  const opaque = Uint8Array.from(alpha.data.map((v, i) => (i % 4 === 3 ? 255 : v)));
  assert.ok(differing(binarise(opaque, alpha.w, alpha.h), readPbm('alpha.pbm').bits) > 500, 'ignoring alpha would pass');
  let edges = 0;
  for (let i = 3; i < alpha.data.length; i += 4) edges += alpha.data[i] === 127 || alpha.data[i] === 128;
  assert.ok(edges > 50, 'the alpha fixture has edges at 127/128');
});

test('otsu: two levels split between them; a flat image is one class', () => {
  const t = otsu(Uint8Array.from([...Array(100).fill(30), ...Array(50).fill(200)]));
  assert.ok(t >= 30 && t < 200, `t = ${t}`);
  assert.equal(otsu(new Uint8Array(10).fill(7)), 255);
});

/** RGBA of black discs `[cx, cy, r]` on white, `w`×`h`. */
function discs(w, h, list) {
  const data = new Uint8Array(w * h * 4).fill(255);
  for (let y = 0; y < h; y++) {
    for (let x = 0; x < w; x++) {
      if (list.some(([cx, cy, r]) => (x + 0.5 - cx) ** 2 + (y + 0.5 - cy) ** 2 < r * r)) {
        data.fill(20, (y * w + x) * 4, (y * w + x) * 4 + 3);
      }
    }
  }
  return data;
}

test('two discs: the preview shows both, and says two pieces and one speck dropped', () => {
  const w = 200, h = 100;
  const bits = binarise(discs(w, h, [[50, 50, 40], [150, 50, 40], [195, 5, 3]]), w, h);
  assert.equal(bits[50 * w + 50], 1, 'the left disc is object');
  assert.equal(bits[50 * w + 150], 1, 'the right disc is object');
  assert.equal(bits[50 * w + 100], 0, 'the gap is not');
  assert.deepEqual(pieces(bits, w, h), { kept: 2, specks: 1 });
});

test('pieces: holes are filled first, so a ring and its dot are one piece; the largest is always kept', () => {
  const w = 60, h = 60, bits = new Uint8Array(w * h);
  for (let y = 0; y < h; y++) {
    for (let x = 0; x < w; x++) {
      const d = Math.hypot(x - 30, y - 30);
      bits[y * w + x] = (d >= 15 && d <= 25) || d < 2 ? 1 : 0;
    }
  }
  assert.deepEqual(pieces(bits, w, h), { kept: 1, specks: 0 });
  // Sixty equal dots (each under 2% of the ink): the first largest is kept.
  const dots = new Uint8Array(300 * 2);
  for (let i = 0; i < 60; i++) dots[i * 5] = 1;
  assert.deepEqual(pieces(dots, 300, 2), { kept: 1, specks: 59 });
});
