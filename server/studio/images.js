// Images behind auth: fetched with the key and shown as blob: URLs, a few at a time
// (many candidates can arrive at once). Each job view owns one Images and revokes its
// URLs when it shows another job.

// One queue for the whole page, shared by every Images.
const MAX_RUNNING = 4;
let running = 0;
const waiting = [];

function limited(fn) {
  return new Promise((resolve, reject) => {
    const go = () => {
      running++;
      fn().then(resolve, reject).finally(() => {
        running--;
        const next = waiting.shift();
        if (next) next();
      });
    };
    if (running < MAX_RUNNING) go(); else waiting.push(go);
  });
}

export class Images {
  #client;
  #urls = [];

  constructor(client) {
    this.#client = client;
  }

  /** A blob: URL of `path`, fetched now (a download). */
  async url(path) {
    const u = URL.createObjectURL(await this.#client.blob(path));
    this.#urls.push(u);
    return u;
  }

  /** A blob: URL of `path`, fetched when the queue has room. */
  queued(path) {
    return limited(() => this.url(path));
  }

  /** Sets `img.src` once loaded; marks it 'not available' if the load fails. */
  show(img, path) {
    this.queued(path).then((u) => { img.src = u; }, () => { img.alt = 'not available'; });
  }

  revokeAll() {
    for (const u of this.#urls) URL.revokeObjectURL(u);
    this.#urls = [];
  }
}
