// The "New job" form: word, language, font and options, submitted with the shape
// source's choice; the API's validation errors are shown next to the field they name.
// It remembers what it submitted, so "again" can resubmit a job exactly.

import { $, showError, clearErrors } from './dom.js';
import { guessScript } from './language.js';

const FIELD_OF_CODE = {
  word_empty: 'word', word_too_long: 'word', uncovered_character: 'word', invalid_word: 'word',
  unknown_font: 'font', unknown_shape: 'shape', mask_missing: 'shape', mask_empty: 'shape',
  mask_too_small: 'shape', mask_too_large: 'shape', mask_not_image: 'shape', payload_too_large: 'shape',
  top_exceeds_candidates: 'top',
};
const FIELDS = ['word', 'script', 'font', 'shape', 'candidates', 'top', 'iterations', 'seed'];

/** The form field an ApiError is about ('form' when none). */
export function fieldOf(err) {
  if (FIELD_OF_CODE[err.code]) return FIELD_OF_CODE[err.code];
  if (err.code === 'invalid_field') {
    // The API names the field in quotes: "'top' must be between 1 and 'candidates'."
    const m = /^'(\w+)'/.exec(err.message) || /'(\w+)'/.exec(err.message);
    if (m && FIELDS.includes(m[1])) return m[1];
  }
  return 'form';
}

function intOrNull(id) {
  const v = $(id).value.trim();
  return v === '' ? null : Number(v);
}

export class Composer {
  #client;
  #shape;             // the ShapeSource
  #seed;              // Promise<boolean>: the server takes a `seed`
  #fonts = [];
  #specs = new Map(); // job id -> { spec, mask: Blob|null } as submitted from this page

  /**
   * `onSubmitted(job)` gets each new job's view; `onUnauthorized()` runs when the key
   * stopped working.
   */
  constructor({ client, shape, seedSupported, onSubmitted, onUnauthorized }) {
    this.#client = client;
    this.#shape = shape;
    this.#seed = seedSupported;
    const update = () => this.#updateScriptHint();
    $('word').addEventListener('input', () => { clearErrors(['word']); update(); });
    $('script').addEventListener('change', () => { clearErrors(['script']); update(); });
    $('font').addEventListener('change', () => clearErrors(['font']));
    for (const id of ['candidates', 'top', 'iterations', 'seed']) $(id).addEventListener('input', () => clearErrors([id]));
    $('compose').addEventListener('submit', async (ev) => {
      ev.preventDefault();
      clearErrors([...FIELDS, 'form']);
      const btn = $('submit');
      btn.disabled = true;
      try {
        const { spec, mask } = await this.#read();
        onSubmitted(await this.#submit(spec, mask));
      } catch (e) {
        if (e.code === 'unauthorized') return onUnauthorized();
        this.#showFormError(e);
      } finally {
        btn.disabled = false;
      }
    });
    update();
  }

  /** The catalogue's fonts (one entry per name), offered for the word's script first. */
  setFonts(fonts) {
    const seen = new Set();
    this.#fonts = fonts.filter((f) => !seen.has(f.name) && seen.add(f.name));
    this.#renderFonts();
  }

  /**
   * Submits `job` again with fresh seeds: a random `seed` where the server takes one,
   * else twice the candidates (seeds are 0…K−1 there). A job this page did not submit
   * (from the history) is rebuilt from its view; an upload's mask is the mask as used.
   */
  async again(job) {
    let known = this.#specs.get(job.id);
    if (!known) {
      const spec = { word: job.word, candidates: job.candidates, top: job.top };
      let mask = null;
      if (job.mask.startsWith('shape:')) spec.shape = job.mask.slice(6);
      else mask = await this.#client.blob(job.mask_url);
      known = { spec, mask };
    }
    const spec = { ...known.spec };
    if (await this.#seed) spec.seed = Math.floor(Math.random() * 2 ** 31);
    else spec.candidates = Math.min(64, (spec.candidates ?? job.candidates) * 2);
    return this.#submit(spec, known.mask);
  }

  async #submit(spec, mask) {
    const job = await this.#client.submit(spec, mask);
    this.#specs.set(job.id, { spec, mask });
    return job;
  }

  async #read() {
    const spec = { word: $('word').value };
    if ($('script').value) spec.script = $('script').value;
    if ($('font').value) spec.font = $('font').value;
    const k = intOrNull('candidates'), n = intOrNull('top'), it = intOrNull('iterations');
    if (k !== null) spec.candidates = k;
    if (n !== null) spec.top = n;
    if (it !== null) spec.iterations = it;
    if ((await this.#seed) && intOrNull('seed') !== null) spec.seed = intOrNull('seed');
    spec.refine = $('refine').checked;
    const { shape, mask = null } = await this.#shape.choice();
    if (shape) spec.shape = shape;
    return { spec, mask };
  }

  #showFormError(err) {
    const f = fieldOf(err);
    let msg = err.message;
    if (err.code === 'too_many_requests' && err.retryAfter) msg += ` (retry in ${err.retryAfter} s)`;
    showError(f, msg);
    const target = f === 'shape' ? document.querySelector('input[name=source]:checked') : $(f);
    if (target && f !== 'form') target.focus();
  }

  #script() {
    return $('script').value || guessScript($('word').value);
  }

  #updateScriptHint() {
    const g = guessScript($('word').value);
    $('script').options[0].textContent = `Auto (${g})`;
    $('script-hint').textContent = $('script').value ? 'Chosen by you.' : 'Guessed from the script.';
    this.#renderFonts();
  }

  #renderFonts() {
    const sel = $('font');
    const was = sel.value;
    const script = this.#script();
    sel.textContent = '';
    sel.append(new Option(`Default for ${script}`, ''));
    const fits = this.#fonts.filter((f) => f.scripts.includes(script));
    const rest = this.#fonts.filter((f) => !f.scripts.includes(script));
    for (const f of fits) sel.append(new Option(f.name, f.name));
    if (rest.length) {
      const grp = document.createElement('optgroup');
      grp.label = `Not covering ${script}`;
      for (const f of rest) grp.append(new Option(f.name, f.name));
      sel.append(grp);
    }
    if ([...sel.options].some((o) => o.value === was)) sel.value = was;
  }
}
