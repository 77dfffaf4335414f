// Small text formatting shared by the job and results views. No DOM.

export const cap = (s) => s.charAt(0).toUpperCase() + s.slice(1);
export const fmt = (x) => (typeof x === 'number' ? x.toFixed(3) : '–');

// The word's legibility as the ranking read it, where a recognizer reads the script: why a
// score falls below its hull IoU.
export const readOf = (s, sep = ' ') => (typeof s.legibility === 'number' ? `${sep}read ${s.legibility.toFixed(2)}` : '');

// A glyph stretched past the ranking's free factor (2×) costs its result score: the other
// reason a score falls below its hull IoU. Nothing is shown within the factor.
export const WIDEST_FREE = 2;
export const stretchOf = (s, sep = ' ') =>
  typeof s.widest === 'number' && s.widest > WIDEST_FREE ? `${sep}stretched ${s.widest.toFixed(1)}×` : '';

// A glyph leaning past the ranking's free lean (15°) costs its result score too.
export const LEAN_FREE_DEG = 15;
export const leanOf = (s, sep = ' ') =>
  typeof s.lean === 'number' && s.lean > LEAN_FREE_DEG ? `${sep}leaning ${Math.round(s.lean)}°` : '';
