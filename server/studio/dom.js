// The page's element lookup and its errors shown next to fields (`#ID-error` under `#ID`).

export const $ = (id) => document.getElementById(id);

export function showError(id, message) {
  const p = $(id + '-error');
  p.textContent = message;
  p.hidden = false;
  const input = $(id);
  if (input && (input.tagName === 'INPUT' || input.tagName === 'SELECT')) input.setAttribute('aria-invalid', 'true');
}

export function clearErrors(ids) {
  for (const id of ids) {
    const p = $(id + '-error');
    if (p) { p.hidden = true; p.textContent = ''; }
    const input = $(id);
    if (input) input.removeAttribute('aria-invalid');
  }
}
