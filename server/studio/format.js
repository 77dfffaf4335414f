// Small text formatting shared by the job and results views. No DOM.

export const cap = (s) => s.charAt(0).toUpperCase() + s.slice(1);
export const fmt = (x) => (typeof x === 'number' ? x.toFixed(3) : '–');

// The word's legibility as the ranking read it, where a recognizer reads the script: why a
// score falls below its hull IoU.
export const readOf = (s, sep = ' ') => (typeof s.legibility === 'number' ? `${sep}read ${s.legibility.toFixed(2)}` : '');
