// The script a word is written in, as the form's "Auto" language guesses it. No DOM.

export function guessScript(word) {
  if (/[\p{Script=Hiragana}\p{Script=Katakana}]/u.test(word)) return 'japanese';
  if (/\p{Script=Hangul}/u.test(word)) return 'korean';
  if (/\p{Script=Han}/u.test(word)) return 'chinese';
  if (/\p{Script=Arabic}/u.test(word)) return 'arabic';
  if (/\p{Script=Latin}/u.test(word) || !word.trim()) return 'latin';
  return 'other';
}
