// The preview's binarisation (mask.js) against masks the engine made: the fixtures in
// worker/tests/fixtures/binarise/, which worker/tests/binarise_fixtures.rs re-derives
// with the engine on every cargo test. The images are built so that the engine's steps
// after binarising change nothing (see that file), so the JS copy must match exactly:
// no tolerance.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { binarise, otsu } from '../mask.js';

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
