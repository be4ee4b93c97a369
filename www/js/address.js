// Where the page keeps the user's map: the address's fragment, and local storage for a map too
// large for a link; and the view settings in the address's query.

// The map lives in the address's fragment, #scenario=<URL-encoded scenario JSON> (version 2 for
// maps other than the paper's: a PNG mask), which browsers never send to the server, so a long
// map cannot make a static server refuse the request. ?scenario= (the embed's links) is
// read too. A map whose address would pass URL_LIMIT is kept in local storage (#map=local).

export const STORE_KEY = 'heatplan.user-scenario';
// The longest address the page writes (characters). A choice of the page, not of the method:
// browsers take about 2 MB (Chrome), but long links break in mail and chat. A map whose link
// would be longer stays in this browser's storage (the address says #map=local) and the page
// says so; Export JSON shares it. A 512 x 512 map as a v2 scenario (PNG mask) takes 15-95 KB.
export const URL_LIMIT = 256 * 1024;

/** The fragment's keys (#a=1&b=2), decoded. */
export function hashParams(hash = location.hash) {
  const out = new Map();
  for (const part of hash.replace(/^#/, '').split('&')) {
    if (!part) continue;
    const i = part.indexOf('=');
    try {
      out.set(decodeURIComponent(i < 0 ? part : part.slice(0, i)), i < 0 ? '' : decodeURIComponent(part.slice(i + 1)));
    } catch (_) {
      /* a malformed key is ignored */
    }
  }
  return out;
}
export function hashString(params) {
  return [...params].map(([k, v]) => `${encodeURIComponent(k)}=${encodeURIComponent(v)}`).join('&');
}

export function storedScenario() {
  try {
    return localStorage.getItem(STORE_KEY);
  } catch (_) {
    return null;
  }
}

/** Keep a view setting in the address (null removes it). */
export function setParam(key, value) {
  const url = new URL(location.href);
  if (value === null) url.searchParams.delete(key);
  else url.searchParams.set(key, value);
  history.replaceState(null, '', url);
}

/** Keeps the engine's map in the address or in storage, and says where in `note`. */
export class Address {
  constructor(eng, note) {
    this.eng = eng;
    this.note = note;
    this.timer = 0;
    this.lastSavedJSON = null; // the scenario the address holds
    this.keep = { where: 'url', urlLength: 0 }; // where the map is kept: 'url', 'local' or 'page'
  }

  /** Save a little later (edits come in bursts), and not while a plan is computed: the page would
   * take the worker's answer that much later. */
  schedule() {
    clearTimeout(this.timer);
    this.timer = setTimeout(() => (this.eng.svc.planning() ? this.schedule() : this.save()), 250);
  }

  /** Write the map into the address (or storage) now. */
  save() {
    clearTimeout(this.timer);
    let json;
    try {
      json = this.eng.scenarioJSON(false);
    } catch (e) {
      return;
    }
    this.lastSavedJSON = json;
    const url = new URL(location.href);
    url.searchParams.delete('preset');
    url.searchParams.delete('scenario');
    const h = hashParams(url.hash);
    h.delete('map');
    h.set('scenario', json);
    url.hash = hashString(h);
    const length = url.href.length;
    let stored = true;
    try {
      localStorage.setItem(STORE_KEY, json);
    } catch (_) {
      stored = false; // storage may be disabled or full
    }
    if (length > URL_LIMIT) {
      h.delete('scenario');
      if (stored) h.set('map', 'local');
      url.hash = hashString(h);
    }
    history.replaceState(null, '', url);
    const where = length <= URL_LIMIT ? 'url' : stored ? 'local' : 'page';
    Object.assign(this.keep, { where, urlLength: length });
    const fmt = (n) => n.toLocaleString('en-US');
    this.note.textContent = where === 'url' ? '' : where === 'local'
      ? `This map is too large for a link (its address would have ${fmt(length)} characters; the page writes at most ${fmt(URL_LIMIT)}), so it is kept in this browser instead: a reload keeps it. Use Export JSON to share it.`
      : `This map is too large for a link (${fmt(length)} characters) and this browser's storage refused it: it is kept in this page only. Use Export JSON to keep it.`;
  }
}
