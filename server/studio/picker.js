// The shape picker's logic: which language to label shapes in, and the search itself
// (pages of GET /v1/shapes?q=, the newest query winning). No DOM: node --test checks it.

/** The languages the shape index has names and keywords in. */
export const LANGUAGES = ['en', 'zh', 'ja', 'ko', 'ar'];

/**
 * The language to show shape names in: the script of what the user typed when it is
 * not Latin (Han is Chinese unless the browser prefers Japanese), else the browser's
 * first language the index has, else English.
 */
export function labelLanguage(query, browserLanguages = []) {
  const prefs = browserLanguages.map((l) => String(l).toLowerCase().split('-')[0]);
  const q = query || '';
  if (/[\p{Script=Hiragana}\p{Script=Katakana}]/u.test(q)) return 'ja';
  if (/\p{Script=Hangul}/u.test(q)) return 'ko';
  if (/\p{Script=Arabic}/u.test(q)) return 'ar';
  if (/\p{Script=Han}/u.test(q)) return prefs.find((l) => l === 'ja' || l === 'zh') || 'zh';
  return prefs.find((l) => LANGUAGES.includes(l)) || 'en';
}

/** A shape's name in `lang` (its CLDR name there), else its library name. */
export function shapeLabel(shape, lang) {
  return (lang !== 'en' && shape.names && shape.names[lang]) || shape.name;
}

/** The catalogue path of one page: all shapes, or those `q` finds. */
export function shapesPath(q, cursor, limit) {
  const p = new URLSearchParams();
  if (q && q.trim()) p.set('q', q.trim());
  if (cursor) p.set('cursor', cursor);
  if (limit) p.set('limit', String(limit));
  const s = p.toString();
  return '/v1/shapes' + (s ? '?' + s : '');
}

/**
 * The picker's list: the shapes found so far for the current query and whether more
 * pages remain. `fetchPage(path)` returns a ShapeList. A query typed while an older one
 * is in flight wins: the older answer is dropped when it arrives.
 */
export class ShapeSearch {
  #fetchPage;
  #limit;
  #seq = 0;
  query = '';
  shapes = [];
  total = 0;
  #next = null;

  constructor(fetchPage, limit = 60) {
    this.#fetchPage = fetchPage;
    this.#limit = limit;
  }

  /** Whether another page can be loaded with `more()`. */
  get hasMore() {
    return this.#next !== null;
  }

  /** Starts over with `query`; true when this answer is the current one (not superseded). */
  async search(query) {
    const seq = ++this.#seq;
    const page = await this.#fetchPage(shapesPath(query, null, this.#limit));
    if (seq !== this.#seq) return false;
    this.query = query;
    this.shapes = page.shapes;
    this.total = page.total ?? page.shapes.length;
    this.#next = page.next_cursor ?? null;
    return true;
  }

  /** Appends the next page of the current query; true when it was appended. */
  async more() {
    if (this.#next === null) return false;
    const seq = this.#seq;
    const page = await this.#fetchPage(shapesPath(this.query, this.#next, this.#limit));
    if (seq !== this.#seq) return false;
    const have = new Set(this.shapes.map((s) => s.name));
    this.shapes = this.shapes.concat(page.shapes.filter((s) => !have.has(s.name)));
    this.#next = page.next_cursor ?? null;
    return true;
  }
}
