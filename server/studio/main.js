// The MSTypography studio: a page over the public /v1 API (nothing private), as ES
// modules with no build step. This module is the only one that acts at load: it builds
// the parts, wires them together and signs in. The key lives in sessionStorage (this
// tab only) and in the one Client every part is given.

import { $, showError, clearErrors } from './dom.js';
import { Client, signInToken } from './api.js';
import { ShapeSource } from './shape.js';
import { Composer } from './compose.js';
import { JobView } from './job.js';
import { History } from './history.js';

const KEY = 'mst.key';
const WHO = 'mst.who';

const client = new Client(sessionStorage.getItem(KEY) || '');
const seedSupported = client.seedSupported();

const shape = new ShapeSource(client);
const jobList = new History({ client, onOpen: (job) => jobView.show(job), onUnauthorized: signOut });
const composer = new Composer({
  client, shape, seedSupported, onUnauthorized: signOut,
  onSubmitted: (job) => { jobView.show(job); jobList.load(); },
});
const jobView = new JobView({
  client, seedSupported,
  onAgain: async (job) => { jobView.show(await composer.again(job)); jobList.load(); },
  onFinished: () => jobList.load(),
});

function signedIn(who) {
  sessionStorage.setItem(KEY, client.key);
  sessionStorage.setItem(WHO, who);
  $('who-text').textContent = who;
  $('who').hidden = false;
  $('signin').hidden = true;
  $('studio').hidden = false;
  jobList.load();
}

// Also when the key stops working (a 401 anywhere).
function signOut() {
  jobView.stop();
  client.key = '';
  sessionStorage.removeItem(KEY);
  sessionStorage.removeItem(WHO);
  $('who').hidden = true;
  $('studio').hidden = true;
  $('job').hidden = true;
  $('results').hidden = true;
  $('signin').hidden = false;
  $('key').value = '';
  $('key').focus();
}

$('sign-out').addEventListener('click', signOut);

$('signin-form').addEventListener('submit', async (ev) => {
  ev.preventDefault();
  clearErrors(['key']);
  const key = $('key').value.trim();
  if (!key) return showError('key', 'Enter an API key.');
  try {
    await client.useKey(key);
    signedIn(`Signed in with key …${key.slice(-4)}`);
  } catch (e) {
    showError('key', e.message);
    $('key').focus();
  }
});

// The sign-in link's token, taken out of the address bar first: it is spent by the post
// below, and a reload or a bookmark must not carry it.
function takeSignInToken() {
  const token = signInToken(location.hash);
  if (location.hash.startsWith('#signin=')) history.replaceState(null, '', location.pathname + location.search);
  return token;
}

async function start() {
  shape.load();
  client.fonts().then((fonts) => composer.setFonts(fonts), (e) => showError('font', e.message));
  seedSupported.then((yes) => { $('seed-field').hidden = !yes; });
  const token = takeSignInToken();
  let linkError = null;
  if (token) {
    try {
      const { key, name } = await client.redeemSignIn(token);
      await client.useKey(key);
      return signedIn(`Signed in as the local ${name}`);
    } catch (e) { linkError = e; }
  }
  if (client.key) {
    try {
      await client.useKey(client.key);
      return signedIn(sessionStorage.getItem(WHO) || 'Signed in');
    } catch { client.key = ''; }
  }
  $('signin').hidden = false;
  if (linkError) showError('key', linkError.message);
  $('key').focus();
}

shape.update();
start();
