// Small text formatting shared by the job and results views. No DOM.

export const cap = (s) => s.charAt(0).toUpperCase() + s.slice(1);
export const fmt = (x) => (typeof x === 'number' ? x.toFixed(3) : '–');
