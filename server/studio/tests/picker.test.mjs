// The shape picker's logic: label language, paths, and searches where the newest query wins.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { ShapeSearch, labelLanguage, shapeLabel, shapesPath } from '../picker.js';

test('names are shown in the language the user types in, else the browser\'s', () => {
  assert.equal(labelLanguage('狐狸', ['en-GB']), 'zh');
  assert.equal(labelLanguage('狐', ['ja-JP', 'en']), 'ja', 'kanji under a Japanese browser');
  assert.equal(labelLanguage('きつね', []), 'ja');
  assert.equal(labelLanguage('고양이', ['zh-CN']), 'ko');
  assert.equal(labelLanguage('ثعلب', []), 'ar');
  assert.equal(labelLanguage('fox', ['fr-FR', 'ko-KR']), 'ko', 'Latin text: the first browser language the index has');
  assert.equal(labelLanguage('', ['fr']), 'en');
  const fox = { name: 'fox', names: { en: 'fox', zh: '狐狸', ko: '여우 얼굴' } };
  assert.equal(shapeLabel(fox, 'zh'), '狐狸');
  assert.equal(shapeLabel(fox, 'ja'), 'fox', 'no Japanese name: the library name');
  assert.equal(shapeLabel({ name: 'cat' }, 'ko'), 'cat');
});

test('paths carry the query, cursor and limit, encoded', () => {
  assert.equal(shapesPath('', null, 0), '/v1/shapes');
  assert.equal(shapesPath(' 狐狸 ', null, 60), '/v1/shapes?q=%E7%8B%90%E7%8B%B8&limit=60');
  assert.equal(shapesPath('red fox', '60', 60), '/v1/shapes?q=red+fox&cursor=60&limit=60');
});

/** A server of `n` shapes named s0…s{n-1}, paged as /v1/shapes pages them; `q` keeps names containing it. */
function server(n, calls = []) {
  return async (path) => {
    calls.push(path);
    const u = new URL(path, 'http://x');
    const q = u.searchParams.get('q') || '';
    const all = Array.from({ length: n }, (_, i) => ({ name: 's' + i })).filter((s) => s.name.includes(q));
    const at = Number(u.searchParams.get('cursor') || 0), limit = Number(u.searchParams.get('limit'));
    const next = at + limit < all.length ? String(at + limit) : undefined;
    return { shapes: all.slice(at, at + limit), total: all.length, next_cursor: next };
  };
}

test('a search pages through every match, then stops', async () => {
  const s = new ShapeSearch(server(25), 10);
  assert.equal(await s.search(''), true);
  assert.deepEqual([s.shapes.length, s.total, s.hasMore], [10, 25, true]);
  await s.more();
  await s.more();
  assert.deepEqual([s.shapes.length, s.hasMore], [25, false]);
  assert.equal(new Set(s.shapes.map((x) => x.name)).size, 25, 'no shape twice');
  assert.equal(await s.more(), false);
  await s.search('s1');
  assert.deepEqual(s.shapes.map((x) => x.name), ['s1', 's10', 's11', 's12', 's13', 's14', 's15', 's16', 's17', 's18']);
  assert.equal(s.total, 11);
});

test('an older answer that arrives after a newer query is dropped', async () => {
  let release;
  const slow = new Promise((r) => { release = r; });
  const fast = server(30);
  const s = new ShapeSearch(async (path) => (path.includes('q=s2') ? (await slow, fast(path)) : fast(path)), 5);
  const older = s.search('s2');
  assert.equal(await s.search('s1'), true);
  release();
  assert.equal(await older, false, 'superseded');
  assert.equal(s.query, 's1');
  assert.ok(s.shapes.every((x) => x.name.includes('s1')));
});
