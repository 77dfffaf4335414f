// The job's event stream (text/event-stream), read as the HTML standard's "event stream
// interpretation" says. The page reads the stream with fetch because EventSource cannot
// send the Authorization header, so it needs its own parser. No DOM: node --test runs it.

/** Incremental parser: feed it decoded text in chunks of any size, get whole events. */
export class EventStreamParser {
  #line = '';      // the text after the last line break
  #cr = false;     // the last chunk ended in CR: an LF at the start of the next belongs to it
  #data = [];      // data lines of the event being read
  #type = '';      // its `event:` field
  /** The last `id:` seen; it outlives events and reconnections (sent as Last-Event-ID). */
  lastEventId = '';
  /** The reconnection delay the server asked for with `retry:` (ms), or null. */
  retry = null;

  /** The events that `text` completes, in order: `{ type, data, id }` (data a string). */
  push(text) {
    const out = [];
    if (this.#cr && text.length) {
      if (text[0] === '\n') text = text.slice(1);
      this.#cr = false;
    }
    const s = this.#line + text;
    let start = 0;
    for (let i = 0; i < s.length; i++) {
      const c = s[i];
      if (c !== '\n' && c !== '\r') continue;
      this.#field(s.slice(start, i), out);
      if (c === '\r') {
        if (i + 1 === s.length) this.#cr = true;
        else if (s[i + 1] === '\n') i++;
      }
      start = i + 1;
    }
    this.#line = s.slice(start);
    return out;
  }

  /** The stream ended (or dropped): an event without its closing blank line is dropped. */
  end() {
    this.#line = '';
    this.#cr = false;
    this.#data = [];
    this.#type = '';
  }

  #field(line, out) {
    if (line === '') return this.#dispatch(out);
    if (line[0] === ':') return; // a comment: the server's keep-alive
    const colon = line.indexOf(':');
    const name = colon < 0 ? line : line.slice(0, colon);
    let value = colon < 0 ? '' : line.slice(colon + 1);
    if (value[0] === ' ') value = value.slice(1);
    if (name === 'data') this.#data.push(value);
    else if (name === 'event') this.#type = value;
    else if (name === 'id') { if (!value.includes('\0')) this.lastEventId = value; }
    else if (name === 'retry') { if (/^[0-9]+$/.test(value)) this.retry = Number(value); }
  }

  #dispatch(out) {
    // A block with no data line is no event (its id, if any, still counts).
    if (this.#data.length) out.push({ type: this.#type || 'message', data: this.#data.join('\n'), id: this.lastEventId });
    this.#data = [];
    this.#type = '';
  }
}

/** The events of a fetch body (a byte stream), through `parser` (which keeps the id). */
export async function* readEvents(body, parser) {
  // The decoder keeps a UTF-8 character split across chunks whole, and drops a BOM.
  const reader = body.pipeThrough(new TextDecoderStream()).getReader();
  try {
    for (;;) {
      const { value, done } = await reader.read();
      if (done) return;
      yield* parser.push(value);
    }
  } finally {
    parser.end();
    reader.releaseLock();
  }
}
