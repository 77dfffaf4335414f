// The API client's error mapping, on real fetch Responses (Node's own).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { ApiError, toError } from '../api.js';

test('an API error body gives its code, message and Retry-After', async () => {
  const res = new Response(JSON.stringify({ error: { code: 'too_many_requests', message: 'Slow down.' } }),
    { status: 429, headers: { 'content-type': 'application/json', 'retry-after': '5' } });
  const e = await toError(res);
  assert.ok(e instanceof ApiError);
  assert.deepEqual([e.status, e.code, e.message, e.retryAfter], [429, 'too_many_requests', 'Slow down.', '5']);
});

test('a body that is not the API\'s names the HTTP status', async () => {
  const e = await toError(new Response('<html>bad gateway</html>', { status: 502, statusText: 'Bad Gateway' }));
  assert.deepEqual([e.status, e.code, e.message, e.retryAfter], [502, 'http_502', 'The server answered 502 Bad Gateway.', null]);
});

test('a sign-in link\'s token is read from the hash, and nothing else is taken for one', async () => {
  const { signInToken } = await import('../api.js');
  const token = 'a'.repeat(32) + '0123456789abcdef'.repeat(2);
  assert.equal(signInToken('#signin=' + token), token);
  for (const hash of ['', '#', '#main', '#signin=', '#signin=' + token.slice(1), '#signin=' + token + 'x',
    '#signin=' + token.toUpperCase(), '#x&signin=' + token, undefined]) {
    assert.equal(signInToken(hash), null, String(hash));
  }
});
