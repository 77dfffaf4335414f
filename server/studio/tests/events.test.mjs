// The event-stream parser (events.js) on the HTML standard's rules, fed the way fetch
// delivers a body: in chunks that split lines, line breaks and UTF-8 characters anywhere.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { EventStreamParser, readEvents } from '../events.js';

// What the server sends for one job (axum's Sse: `event`, `data`, `id`, keep-alive comments).
const STREAM =
  ': keep-alive\n\n' +
  'event: state\ndata: {"type":"state","state":"global"}\nid: 1\n\n' +
  'event: candidate\ndata: {"type":"candidate","candidate":{"seed":3,"word":"鲨鱼"}}\nid: 2\n\n' +
  'event: progress\ndata: {"type":"progress","progress":{"fraction":0.5}}\n\n';

const EXPECTED = [
  { type: 'state', data: '{"type":"state","state":"global"}', id: '1' },
  { type: 'candidate', data: '{"type":"candidate","candidate":{"seed":3,"word":"鲨鱼"}}', id: '2' },
  // An event without an id carries the last one (what a reconnection resumes from).
  { type: 'progress', data: '{"type":"progress","progress":{"fraction":0.5}}', id: '2' },
];

function parseAll(chunks) {
  const p = new EventStreamParser();
  return chunks.flatMap((c) => p.push(c));
}

test('a whole stream at once', () => {
  assert.deepEqual(parseAll([STREAM]), EXPECTED);
});

test('every split into two chunks gives the same events', () => {
  for (let i = 0; i <= STREAM.length; i++) {
    assert.deepEqual(parseAll([STREAM.slice(0, i), STREAM.slice(i)]), EXPECTED, `split at ${i}`);
  }
});

test('one character at a time, with CRLF and with bare CR line breaks', () => {
  for (const nl of ['\r\n', '\r']) {
    const s = STREAM.replaceAll('\n', nl);
    assert.deepEqual(parseAll([...s]), EXPECTED, JSON.stringify(nl));
    // A CRLF split between chunks is one line break, not an empty line (which would end an event early).
    assert.deepEqual(parseAll(s.split('\n').flatMap((x, i, a) => (i < a.length - 1 ? [x, '\n'] : [x]))), EXPECTED);
  }
  const p = new EventStreamParser();
  assert.deepEqual(p.push('data: a\r'), []);
  assert.deepEqual(p.push(''), [], 'an empty chunk keeps the pending CR');
  assert.deepEqual(p.push('\ndata: b\r\n\r\n'), [{ type: 'message', data: 'a\nb', id: '' }]);
});

test('several data lines are joined with LF; one leading space is dropped, no more', () => {
  const ev = parseAll(['data:one\ndata:  two\ndata\ndata: \n\n']);
  assert.deepEqual(ev, [{ type: 'message', data: 'one\n two\n\n', id: '' }]);
});

test('comments, unknown fields and blocks without data dispatch nothing', () => {
  const p = new EventStreamParser();
  assert.deepEqual(p.push(':hello\n\n: keep-alive\n\nevent: state\nfoo: bar\n\n'), []);
  // The type of a block without data does not leak into the next event.
  assert.deepEqual(p.push('data: x\n\n'), [{ type: 'message', data: 'x', id: '' }]);
});

test('ids: kept across events, set even by a block without data, reset by an empty id, NUL ignored', () => {
  const p = new EventStreamParser();
  assert.deepEqual(p.push('id: 7\n\n'), []);
  assert.equal(p.lastEventId, '7');
  assert.deepEqual(p.push('data: a\n\n'), [{ type: 'message', data: 'a', id: '7' }]);
  p.push('id: 8\0\n\n');
  assert.equal(p.lastEventId, '7', 'an id containing NUL is ignored');
  assert.deepEqual(p.push('id\ndata: b\n\n'), [{ type: 'message', data: 'b', id: '' }]);
});

test('retry: digits only set the reconnection delay', () => {
  const p = new EventStreamParser();
  assert.equal(p.retry, null);
  p.push('retry: 2500\n\n');
  assert.equal(p.retry, 2500);
  for (const bad of ['retry: 1.5\n', 'retry: -3\n', 'retry: soon\n', 'retry:\n']) p.push(bad);
  assert.equal(p.retry, 2500);
});

test('an event cut off by the end of the stream is dropped; the id survives for the reconnection', () => {
  const p = new EventStreamParser();
  assert.deepEqual(p.push('id: 4\ndata: {"type":"state"'), []);
  p.end();
  assert.equal(p.lastEventId, '4');
  assert.deepEqual(p.push('data: fresh\n\n'), [{ type: 'message', data: 'fresh', id: '4' }]);
});

// readEvents over a real byte stream, split inside a multi-byte character (鲨 is 3 bytes in UTF-8).
test('readEvents decodes UTF-8 split across chunks', async () => {
  const bytes = new TextEncoder().encode(STREAM);
  const cut = bytes.indexOf(0xe9) + 1; // inside the first byte sequence of 鲨
  assert.ok(cut > 0);
  const body = new ReadableStream({
    start(c) {
      c.enqueue(bytes.slice(0, cut));
      c.enqueue(bytes.slice(cut, cut + 1));
      c.enqueue(bytes.slice(cut + 1));
      c.close();
    },
  });
  const p = new EventStreamParser();
  const got = [];
  for await (const ev of readEvents(body, p)) got.push(ev);
  assert.deepEqual(got, EXPECTED);
  assert.equal(JSON.parse(got[1].data).candidate.word, '鲨鱼');
});
