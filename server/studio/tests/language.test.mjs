// The form's language guess for the five words and the edge cases.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { guessScript } from '../language.js';

test('each script by its characters; kana wins over kanji; empty is Latin', () => {
  const cases = { SHARK: 'latin', 鲨鱼: 'chinese', うさぎ: 'japanese', 猫かわいい: 'japanese', 고양이: 'korean', جمل: 'arabic', 'Ωμέγα': 'other', '  ': 'latin' };
  for (const [word, script] of Object.entries(cases)) assert.equal(guessScript(word), script, word);
});
