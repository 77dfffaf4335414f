// The client of the public /v1 API (nothing private). No DOM: node --test can import it.
// Every request carries the key this client holds; the page owns one client.

export class ApiError extends Error {
  constructor(status, code, message, retryAfter) {
    super(message);
    this.status = status;
    this.code = code;
    this.retryAfter = retryAfter;
  }
}

/** The API's error body (`{ error: { code, message } }`) of a failed response, as an ApiError. */
export async function toError(res) {
  let code = 'http_' + res.status, message = `The server answered ${res.status} ${res.statusText}.`;
  try {
    const b = await res.json();
    if (b && b.error) ({ code, message } = b.error);
  } catch { /* not the API's body */ }
  return new ApiError(res.status, code, message, res.headers.get('retry-after'));
}

/**
 * The one-time token of a sign-in link (`http://127.0.0.1:8080/#signin=TOKEN`, printed by
 * a loopback server at start), from `location.hash`; null when the hash holds none.
 */
export function signInToken(hash) {
  const m = /^#signin=([0-9a-f]{64})$/.exec(hash || '');
  return m ? m[1] : null;
}

export class Client {
  /** The API key sent as `Authorization: Bearer`; empty when signed out. */
  key;

  constructor(key = '') {
    this.key = key;
  }

  /** JSON or text of a 2xx answer (the Response itself with `raw`); ApiError otherwise. */
  async request(path, { method = 'GET', json, body, headers = {}, signal, raw = false } = {}) {
    const h = { ...headers };
    if (this.key) h.Authorization = `Bearer ${this.key}`;
    if (json !== undefined) {
      h['Content-Type'] = 'application/json';
      body = JSON.stringify(json);
    }
    let res;
    try {
      res = await fetch(path, { method, headers: h, body, signal });
    } catch (e) {
      if (e.name === 'AbortError') throw e;
      throw new ApiError(0, 'network', 'The server could not be reached.');
    }
    if (!res.ok) throw await toError(res);
    if (raw) return res;
    const ct = res.headers.get('content-type') || '';
    return ct.includes('json') ? res.json() : res.text();
  }

  async blob(path) {
    return (await this.request(path, { raw: true })).blob();
  }

  /** Takes `key` if the server accepts it (one cheap authenticated call); else keeps the old one and throws. */
  async useKey(key) {
    const old = this.key;
    this.key = key;
    try {
      await this.request('/v1/jobs?limit=1');
    } catch (e) {
      this.key = old;
      throw e;
    }
  }

  /**
   * Trades a sign-in link's one-time token for a key of the local user (`{ key, name, role }`);
   * ApiError (401) when the link was used already or has expired.
   */
  redeemSignIn(token) {
    return this.request('/studio/sign-in', { method: 'POST', json: { token } });
  }

  /** The installed fonts, as listed. (Shapes come a page at a time: picker.js.) */
  async fonts() {
    return (await this.request('/v1/fonts')).fonts;
  }

  /** Whether this server's JobSpec takes a `seed` (older ones number seeds 0…K−1). */
  async seedSupported() {
    try {
      const doc = await this.request('/v1/openapi.json');
      return !!doc?.components?.schemas?.JobSpec?.properties?.seed;
    } catch { return false; }
  }

  /** POST /v1/jobs: JSON, or multipart with the mask image. A fresh idempotency key each call. */
  submit(spec, mask) {
    const headers = { 'Idempotency-Key': crypto.randomUUID() };
    if (!mask) return this.request('/v1/jobs', { method: 'POST', json: spec, headers });
    const fd = new FormData();
    fd.append('spec', new Blob([JSON.stringify(spec)], { type: 'application/json' }));
    fd.append('mask', mask, 'mask.png');
    return this.request('/v1/jobs', { method: 'POST', body: fd, headers });
  }
}
