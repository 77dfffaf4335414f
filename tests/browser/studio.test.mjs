// The studio in a real browser (Debian's chromium via playwright-core) against a real
// mst-server with embedded workers. Run by deploy/browser-test.sh, which starts the
// server and passes MST_URL (its address), MST_SIGNIN_URL (the one-time sign-in link it
// printed at start) and MST_DATA (its data dir, for admin.key).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { existsSync, mkdirSync, mkdtempSync, readFileSync, rmSync, statSync, copyFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = dirname(fileURLToPath(import.meta.url));
const URL_ = process.env.MST_URL;
const DATA = process.env.MST_DATA;
const SIGNIN_URL = process.env.MST_SIGNIN_URL;
const SHOTS = join(here, 'screenshots');
const DOCS_PNG = join(here, '..', '..', 'docs', 'studio.png');
if (!URL_ || !DATA || !SIGNIN_URL) throw new Error('run through deploy/browser-test.sh (MST_URL, MST_SIGNIN_URL or MST_DATA unset)');
mkdirSync(SHOTS, { recursive: true });

const adminKey = readFileSync(join(DATA, 'admin.key'), 'utf8').trim();
let context, page, profile, userKey;

async function apiPost(path, body, key) {
  const r = await fetch(URL_ + path, {
    method: 'POST',
    headers: { Authorization: `Bearer ${key}`, 'Content-Type': 'application/json' },
    body: JSON.stringify(body),
  });
  return { status: r.status, body: await r.json() };
}

const shot = (name) => page.screenshot({ path: join(SHOTS, name), fullPage: true });

before(async () => {
  const made = await apiPost('/v1/admin/users', { name: 'studio-test', role: 'user' }, adminKey);
  assert.equal(made.status, 201, JSON.stringify(made.body));
  userKey = made.body.key;
  // A fresh profile every run. Playwright refuses '--user-data-dir' in args: the
  // persistent context passes it to chromium itself.
  profile = process.env.MST_PROFILE || mkdtempSync(join(tmpdir(), 'mst-chromium-'));
  context = await chromium.launchPersistentContext(profile, {
    executablePath: '/usr/bin/chromium',
    headless: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-component-update',
      '--disable-sync', '--no-first-run'],
    viewport: { width: 1366, height: 900 },
    acceptDownloads: true,
  });
  page = context.pages()[0] || await context.newPage();
  page.setDefaultTimeout(30_000);
  page.on('pageerror', (e) => { console.error('page error:', e); pageErrors.push(e); });
});
const pageErrors = [];

after(async () => {
  const t = Date.now();
  await context?.close();
  console.log(`browser closed in ${Date.now() - t} ms`);
  if (!process.env.MST_PROFILE && profile) rmSync(profile, { recursive: true, force: true });
});

test('the printed sign-in link opens the page signed in as the local user, and signs in with a key', async () => {
  assert.ok(SIGNIN_URL.startsWith(URL_ + '/#signin='), SIGNIN_URL);
  assert.equal(readFileSync(join(DATA, 'sign-in.url'), 'utf8').trim(), SIGNIN_URL, 'the file holds the printed link');
  assert.equal(statSync(join(DATA, 'sign-in.url')).mode & 0o777, 0o600);
  const res = await page.goto(SIGNIN_URL);
  assert.equal(res.status(), 200);
  assert.match(res.headers()['content-type'], /^text\/html/);
  await page.getByText('Signed in as the local admin').waitFor();
  assert.equal(page.url(), URL_ + '/', 'the token is taken out of the address bar');
  const key = await page.evaluate(() => sessionStorage.getItem('mst.key'));
  assert.match(key, /^mst_[0-9a-f]{32}$/);
  assert.notEqual(key, adminKey, 'a key of its own, not the admin.key file');
  assert.equal(existsSync(join(DATA, 'sign-in.url')), false, 'the spent link\'s file is removed');
  // A reload keeps the tab signed in (sessionStorage), with no link.
  await page.reload();
  await page.getByText('Signed in as the local admin').waitFor();

  await page.getByRole('button', { name: 'Sign out' }).click();
  await page.getByLabel('API key').waitFor();
  await page.getByLabel('API key').fill('not-a-key');
  await page.getByRole('button', { name: 'Sign in' }).click();
  await page.locator('#key-error').getByText('That API key is not valid.').waitFor();

  await page.getByLabel('API key').fill(userKey);
  await page.getByRole('button', { name: 'Sign in' }).click();
  await page.getByText(`Signed in with key …${userKey.slice(-4)}`).waitFor();
  await page.locator('#gallery label').first().waitFor();
  await shot('1-signed-in.png');
});

test('the shape picker searches a thousand shapes in the user\'s language, with thumbnails', async () => {
  const labels = page.locator('#gallery label');
  await page.getByLabel('Search shapes').fill('');
  await page.getByText(/^\d+ built-in shapes$/).waitFor();
  assert.ok(Number((await page.locator('#gallery-count').textContent()).split(' ')[0]) >= 1000);
  const firstPage = await labels.count();
  await page.getByRole('button', { name: 'More shapes' }).click();
  await page.waitForFunction((n) => document.querySelectorAll('#gallery label').length > n, firstPage);
  for (const [q, shown, name] of [['狐狸', '狐狸', 'fox'], ['고양이', '고양이', 'cat'], ['teapot', 'teapot', 'teapot']]) {
    await page.getByLabel('Search shapes').fill(q);
    await page.getByText(new RegExp(`match “${q}”`)).waitFor();
    const first = labels.first();
    assert.equal(await first.locator('span').textContent(), shown, q);
    assert.equal(await first.locator('input').getAttribute('value'), name, q);
    await page.waitForFunction(() => {
      const img = document.querySelector('#gallery label img');
      return img && img.complete && img.naturalWidth > 0;
    });
  }
  await labels.first().click();
  await page.getByText(/The mask that will be used: built-in “teapot”/).waitFor();
  await page.getByLabel('Search shapes').fill('qqqqzzzz');
  await page.getByText('No shape matches.').waitFor();
});

test('the sign-in link works once: a second tab opening it is told so and offered the key form', async () => {
  const other = await context.newPage();
  try {
    await other.goto(SIGNIN_URL);
    await other.locator('#key-error').getByText(/This sign-in link is not valid \(any more\)/).waitFor();
    assert.equal(await other.getByLabel('API key').isVisible(), true);
    assert.equal(other.url(), URL_ + '/');
    assert.equal(await other.evaluate(() => sessionStorage.getItem('mst.key')), null);
    const token = SIGNIN_URL.split('#signin=')[1];
    const again = await fetch(URL_ + '/studio/sign-in', {
      method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify({ token }),
    });
    assert.equal(again.status, 401);
    assert.equal((await again.json()).error.code, 'unauthorized');
  } finally {
    await other.close();
  }
});

test('a validation error is shown next to the word, in the API\'s words', async () => {
  const word = 'ABCDEFGHIJKLM'; // 13 characters: one too many
  const direct = await apiPost('/v1/jobs', { word, shape: 'fish' }, userKey);
  assert.equal(direct.status, 422);
  assert.equal(direct.body.error.code, 'word_too_long');

  await page.getByLabel('Word', { exact: true }).fill(word);
  await page.getByLabel('Search shapes').fill('fish');
  await page.locator('#gallery label', { hasText: 'fish' }).first().click();
  await page.getByRole('button', { name: 'Shape it' }).click();
  const err = page.locator('#word-error');
  await err.waitFor();
  assert.equal(await err.textContent(), direct.body.error.message);
  assert.equal(await page.getByLabel('Word', { exact: true }).getAttribute('aria-invalid'), 'true');
  await shot('2-validation-error.png');
});

test('pick a shape, submit, watch candidates arrive, get a result, download its SVG', async () => {
  await page.getByLabel('Word', { exact: true }).fill('FISH');
  assert.equal(await page.locator('#word-error').isHidden(), true, 'editing the word clears its error');
  await page.getByLabel('Search shapes').fill('fish');
  await page.locator('#gallery label', { hasText: 'fish' }).first().click();
  await page.getByText(/The mask that will be used: built-in “fish”/).waitFor();
  await page.getByRole('spinbutton', { name: 'Candidates' }).fill('4');
  await page.getByRole('spinbutton', { name: 'Top N' }).fill('2');
  await page.getByRole('spinbutton', { name: 'Iterations' }).fill('80');
  const t0 = Date.now();
  await page.getByRole('button', { name: 'Shape it' }).click();

  await page.locator('#job').waitFor();
  await page.locator('#cands li').first().waitFor();
  await page.locator('#cands li img[src^="blob:"]').first().waitFor();
  assert.match(await page.locator('#cands li .v').first().textContent(), /IoU|score/);
  await shot('3-running.png');

  await page.locator('#stages li.done', { hasText: 'done' }).waitFor({ timeout: 120_000 });
  await page.locator('#results').waitFor();
  assert.equal(await page.locator('#ranked li').count(), 2);
  assert.equal(await page.locator('#cands li').count(), 4);
  assert.equal(await page.locator('#cands li.result').count(), 2);
  await page.locator('#big[src^="blob:"]').waitFor();
  // FISH is Latin, which the recognizer the test command installs reads: the caption says
  // how well, beside the score it lowers.
  assert.match(await page.locator('#big-caption').textContent(), /score \d\.\d{3} · hull IoU \d\.\d{3} · read \d\.\d\d/);
  await page.waitForFunction(() => [...document.querySelectorAll('img')].every((i) => !i.src || i.complete));
  console.log(`job finished in the page after ${Date.now() - t0} ms`);

  const [download] = await Promise.all([
    page.waitForEvent('download'),
    page.getByRole('button', { name: 'Download SVG' }).click(),
  ]);
  assert.match(download.suggestedFilename(), /^FISH-1\.svg$/);
  const svg = readFileSync(await download.path(), 'utf8');
  assert.match(svg, /<svg[\s>]/);
  assert.match(svg, /<path/);

  // The history lists the job.
  await page.locator('#hist li', { hasText: 'FISH' }).first().waitFor();
  await page.locator('#hist li', { hasText: 'succeeded' }).first().waitFor();
  await page.locator('#results').scrollIntoViewIfNeeded();
  await shot('4-finished.png');
  await page.screenshot({ path: join(SHOTS, 'studio-viewport.png') });

  // Tablet, portrait.
  await page.setViewportSize({ width: 820, height: 1180 });
  await page.evaluate(() => window.scrollTo(0, 0));
  await shot('5-tablet.png');
  await page.setViewportSize({ width: 1366, height: 900 });
});

test('again with another seed resubmits the job with new seeds, and a running job can be cancelled', async () => {
  await page.getByRole('button', { name: 'Again with another seed' }).click();
  // The new job's candidates carry seeds from a random start, not 0..K−1.
  await page.waitForFunction(() => [...document.querySelectorAll('#cands li')].some((li) => +li.dataset.seed >= 4), null, { timeout: 60_000 });
  await page.locator('#stages li.done', { hasText: 'done' }).waitFor({ timeout: 120_000 });
  assert.equal(await page.locator('#cands li').count(), 4);

  await page.getByRole('spinbutton', { name: 'Candidates' }).fill('64');
  await page.getByRole('spinbutton', { name: 'Top N' }).fill('1');
  await page.getByRole('spinbutton', { name: 'Iterations' }).fill('2000');
  await page.getByRole('button', { name: 'Shape it' }).click();
  await page.locator('#cands-h', { hasText: 'of 64' }).waitFor();
  await page.getByRole('button', { name: 'Cancel' }).click();
  await page.locator('#stages li.bad', { hasText: 'cancelled' }).waitFor();
  await shot('5b-cancelled.png');
});

test('draw a mask with brush and eraser, and see it in the preview', async () => {
  await page.getByLabel('Draw', { exact: true }).check();
  const canvas = page.locator('#draw');
  const box = await canvas.boundingBox();
  await page.mouse.move(box.x + box.width * 0.2, box.y + box.height * 0.5);
  await page.mouse.down();
  for (let i = 0; i <= 12; i++) await page.mouse.move(box.x + box.width * (0.2 + 0.05 * i), box.y + box.height * (0.5 + 0.1 * Math.sin(i / 2)));
  await page.mouse.up();
  await page.getByText(/The mask that will be used: your drawing \(\d+% object\)/).waitFor();
  await page.getByLabel('Eraser', { exact: true }).check();
  await page.mouse.click(box.x + box.width * 0.5, box.y + box.height * 0.5);
  await page.getByLabel('Brush', { exact: true }).check();
  await shot('6-draw.png');

  // A drawn blob, submitted as an upload (multipart): it runs like a built-in shape.
  await page.locator('#brush-size').fill('64');
  await page.mouse.move(box.x + box.width * 0.25, box.y + box.height * 0.3);
  await page.mouse.down();
  for (let row = 0; row < 5; row++) {
    await page.mouse.move(box.x + box.width * 0.75, box.y + box.height * (0.3 + row * 0.1), { steps: 6 });
    await page.mouse.move(box.x + box.width * 0.25, box.y + box.height * (0.35 + row * 0.1), { steps: 6 });
  }
  await page.mouse.up();
  await page.getByRole('spinbutton', { name: 'Candidates' }).fill('2');
  await page.getByRole('spinbutton', { name: 'Top N' }).fill('1');
  await page.getByRole('spinbutton', { name: 'Iterations' }).fill('60');
  await page.getByRole('button', { name: 'Shape it' }).click();
  await page.locator('#job-h', { hasText: 'upload' }).waitFor();
  await page.locator('#stages li.done', { hasText: 'done' }).waitFor({ timeout: 120_000 });
  await page.locator('#ranked li').first().waitFor();
  // Keyboard: the shape source radios are reachable and switch panes.
  await page.getByLabel('Built-in', { exact: true }).focus();
  await page.keyboard.press('ArrowRight');
  assert.equal(await page.locator('#src-upload').isVisible(), true);
  // An uploaded image is previewed as the engine will binarise it.
  const cat = Buffer.from(await (await fetch(URL_ + '/v1/shapes/cat.png')).arrayBuffer());
  await page.locator('#upload').setInputFiles({ name: 'cat.png', mimeType: 'image/png', buffer: cat });
  await page.getByText(/The mask that will be used: your image \(\d+% object\)/).waitFor();
  assert.deepEqual(pageErrors, []);
});

test('the job history pages with the API\'s cursor', async () => {
  for (let i = 0; i < 6; i++) {
    const r = await apiPost('/v1/jobs', { word: `W${i}`, shape: 'star', candidates: 1, top: 1, iterations: 10 }, userKey);
    assert.equal(r.status, 201, JSON.stringify(r.body));
  }
  await page.getByRole('button', { name: 'Refresh' }).click();
  await page.locator('#hist li', { hasText: 'W5' }).waitFor();
  assert.equal(await page.locator('#hist li').count(), 8);
  await page.getByRole('button', { name: 'Older' }).click();
  await page.locator('#hist li', { hasText: 'W5' }).waitFor({ state: 'detached' });
  await page.locator('#hist li', { hasText: 'FISH' }).first().waitFor();
  assert.equal(await page.locator('#hist li', { hasText: /^W\d/ }).count(), 0);
  await page.getByRole('button', { name: 'Newest' }).click();
  await page.locator('#hist li', { hasText: 'W5' }).waitFor();
  await page.locator('#hist li', { hasText: 'W5' }).getByRole('button', { name: /^Open/ }).click();
  await page.locator('#job-h', { hasText: 'W5' }).waitFor();
});

test('the studio assets are served with types and caching headers', async () => {
  const html = await fetch(URL_ + '/');
  assert.equal(html.headers.get('cache-control'), 'no-cache');
  assert.ok(html.headers.get('content-security-policy'));
  const body = await html.text();
  const [js, version] = body.match(/\/studio\/([0-9a-f]{16})\/main\.js/);
  const r = await fetch(URL_ + js);
  assert.match(r.headers.get('content-type'), /^text\/javascript/);
  assert.match(r.headers.get('cache-control'), /immutable/);
  // main.js imports the other modules by relative URL: each resolves under the same version.
  const imports = [...(await r.text()).matchAll(/^import .* from '\.\/(\w+\.js)';$/gm)].map((m) => m[1]);
  assert.ok(imports.length >= 4, imports.join());
  for (const name of imports) {
    const m = await fetch(new URL(`./${name}`, URL_ + js));
    assert.equal(m.status, 200, name);
    assert.match(m.headers.get('content-type'), /^text\/javascript/, name);
    assert.match(m.headers.get('cache-control'), /immutable/, name);
    assert.ok(body.includes(`/studio/${version}/${name}`), `${name} is preloaded`);
    await m.arrayBuffer();
  }
  const again = await fetch(URL_ + js, { headers: { 'If-None-Match': r.headers.get('etag') } });
  assert.equal(again.status, 304);
  // The old header-only local key route is gone (with the browser's same-origin marker
  // too); another version's files (an older page) and the old unversioned paths are not found.
  const oldRoute = await fetch(URL_ + '/studio/local-key', { headers: { 'Sec-Fetch-Site': 'same-origin' } });
  assert.equal(oldRoute.status, 404);
  assert.equal((await oldRoute.json()).error.code, 'not_found');
  const other = version.replace(/^./, (c) => (c === '0' ? '1' : '0'));
  for (const path of ['/studio/local-key', '/studio/nope.js', '/studio/app.js', `/studio/${other}/main.js`, `/studio/${version}/nope.js`]) {
    const res = await fetch(URL_ + path);
    await res.arrayBuffer();
    assert.equal(res.status, 404, path);
  }
});

test('the finished page is saved for the README (docs/studio.png)', async () => {
  if (process.env.MST_UPDATE_DOCS !== '1') return;
  mkdirSync(dirname(DOCS_PNG), { recursive: true });
  copyFileSync(join(SHOTS, '4-finished.png'), DOCS_PNG);
  assert.ok(statSync(DOCS_PNG).size <= 200 * 1024, 'docs/studio.png must stay small');
});
