// The full demo page: controls, keyboard, status line, URL and local storage, import / export,
// PNG, and the test hook window.heatplan.

import { Engine, LIMITS, CELLS, MAX_PARTICLES, clampParticles } from './engine.js';
import { Controller } from './controller.js';
import { View } from './view.js';
import { Tools } from './tools.js';
import { Teach } from './teach.js'; // the teaching views (issue 12)
import { PRESETS, DEFAULT_PRESET, presetById } from './presets.js';
import { statusText, mapDescription, levelText, sealedGoals, compareText } from './words.js';

const $ = (id) => document.getElementById(id);
const STORE_KEY = 'heatplan.user-scenario';
const reducedMotion = window.matchMedia?.('(prefers-reduced-motion: reduce)').matches ?? false;

const TOOL_HINTS = {
  brush: 'Drag to paint obstacles. [ and ] change the size.',
  eraser: 'Drag to erase obstacles.',
  rect: 'Drag to draw a solid rectangle.',
  goal: 'Click to add a goal, drag one to move it, click one to remove it.',
  start: 'Drag a rectangle where the particles start; click once to let them start anywhere.',
};

const eng = new Engine({ particles: 3000 });
const controller = new Controller();
let view; // the canvases' views, made once the wasm (and so the map size) is there
let cmpView;
let tools;
let teach = null; // the teaching views (js/teach.js)
let bgImage = null;
let bgVersion = -1;
let userTouched = false; // the user changed the map since the page opened
const undoStack = [];
let preview = null;

// -- frame timing (for the README's figures and the perf line) --------------------------------
const perf = { frames: 0, since: performance.now(), fps: 0, work: [], step: [], draw: [], workAvg: 0 };

let messageKind = null;
function show(msg, isError = false, kind = 'info') {
  const el = $('message');
  messageKind = msg ? kind : null;
  if (!msg) {
    el.hidden = true;
    el.textContent = '';
    return;
  }
  el.hidden = false;
  el.textContent = msg;
  el.classList.toggle('error', isError);
}

function currentLevel() {
  const pinned = teach && teach.pinnedLevel(); // the level scrubber's
  if (pinned) return pinned;
  if (eng.mode === 'forward') return eng.forwardLevel();
  return eng.state().level;
}

function layersFor(which) {
  const f = eng.fields;
  const level = currentLevel();
  const i = level - 1;
  const cells = CELLS;
  const useBg = $('bg').checked;
  if (useBg && bgVersion !== eng.mapVersion) {
    try {
      bgImage = eng.probe.render_image();
    } catch (e) {
      bgImage = null;
    }
    bgVersion = eng.mapVersion;
  }
  const gaussian = which === 'cmp';
  const heatAll = f && $('heat').checked ? (gaussian ? f.gheat : f.heat) : null;
  const heat = heatAll ? heatAll.subarray(i * cells, (i + 1) * cells) : null;
  const scoreAll = f ? (gaussian ? f.gfield : f.field) : null;
  const score = scoreAll && $('quiver').checked ? scoreAll.subarray(i * cells * 2, (i + 1) * cells * 2) : null;
  return {
    mask: eng.mask,
    insulators: eng.info ? eng.info.insulators : null,
    background: useBg ? bgImage : null,
    heat,
    gaussian,
    score,
    quiver: !!score,
    sigma: LIMITS.levelTable[level - 1].sigma,
    starts: eng.starts,
    goals: eng.goals,
    goalStates: eng.info ? eng.info.goalStates : [],
    sealed: sealedGoals(eng),
  };
}

let layersKey = '';
function refreshLayers(force = false) {
  const key = [eng.mapVersion, eng.fieldVersion, currentLevel(), $('bg').checked, $('heat').checked, $('quiver').checked, eng.compare, view.cell].join(':');
  if (!force && key === layersKey) return;
  layersKey = key;
  view.setLayers(teach ? teach.layers('main', layersFor('main'), currentLevel()) : layersFor('main'));
  if (eng.compare) cmpView.setLayers(layersFor('cmp'));
}

function fitCanvases() {
  const wrap = $('canvases');
  const avail = wrap.clientWidth;
  const maxH = Math.max(240, window.innerHeight - 250);
  const size = eng.compare ? Math.min((avail - 12) / 2, maxH) : Math.min(avail, maxH, 760);
  view.resize(size);
  cmpView.resize(size);
  refreshLayers(true);
  const teachSize = teach && teach.fit(avail, maxH); // a teaching view's own size of the map
  if (teachSize) {
    view.resize(teachSize);
    refreshLayers(true);
  }
}

// -- status, level line, description ------------------------------------------------------------
let lastStatus = '';
let lastStatusAt = 0;
function updateTexts(now, force = false) {
  $('levelinfo').textContent = levelText(eng);
  const s = eng.state();
  $('progress-bar').style.width = eng.mode === 'forward' ? '0%' : `${(100 * s.iterationsDone) / s.totalIterations}%`;
  // The live region is updated at most twice a second, and at once on changes of state.
  if (force || now - lastStatusAt > 500 || s.done) {
    const text = statusText(eng);
    if (text !== lastStatus) {
      $('status').textContent = text;
      lastStatus = text;
    }
    lastStatusAt = now;
    $('map-desc').textContent = mapDescription(eng);
    // Validation notes the status line does not already give (goals near walls, many goals).
    const notes = (eng.info ? eng.info.warnings : []).filter((w) => !/unreachable|stranded/.test(w));
    $('notes').textContent = notes.length ? `Note: ${notes.join('; ')}.` : '';
    if (eng.compare) $('cmp-status').textContent = compareText(eng);
  }
  $('play').textContent = eng.running ? 'Pause' : 'Play';
  $('play').setAttribute('aria-pressed', String(eng.running));
}

function updatePerf() {
  const last = eng.replans[eng.replans.length - 1];
  const parts = [`${perf.fps.toFixed(0)} fps`, `frame work ${perf.workAvg.toFixed(1)} ms`, `${eng.particles.toLocaleString('en-US')} particles`];
  if (last) parts.push(`last re-plan ${last.ms.toFixed(0)} ms (${last.field}, ${last.mode}, compute ${last.computeMs.toFixed(0)} ms)`);
  $('perf').textContent = parts.join(' · ');
}

// -- animation loop -----------------------------------------------------------------------------
function frame(now) {
  const t0 = performance.now();
  eng.tick(now);
  if (teach) teach.tick(now);
  const t1 = performance.now();
  refreshLayers();
  eng.ensureFrame();
  view.draw(teach ? teach.frameFor(eng.frame) : eng.frame, teach ? teach.preview(preview) : preview);
  if (eng.compare && eng.cmpFrame) cmpView.draw(eng.cmpFrame, null);
  if (teach) teach.draw(now, preview);
  const t2 = performance.now();
  updateTexts(now);
  const work = performance.now() - t0;
  perf.work.push(work);
  perf.step.push(t1 - t0);
  perf.draw.push(t2 - t1);
  if (perf.work.length > 120) {
    perf.work.shift();
    perf.step.shift();
    perf.draw.shift();
  }
  perf.frames++;
  if (now - perf.since >= 1000) {
    perf.fps = (perf.frames * 1000) / (now - perf.since);
    perf.frames = 0;
    perf.since = now;
    perf.workAvg = perf.work.reduce((a, b) => a + b, 0) / perf.work.length;
    updatePerf();
  }
  requestAnimationFrame(frame);
}

// -- URL and storage ------------------------------------------------------------------------------
let saveTimer = 0;
function scheduleSave() {
  clearTimeout(saveTimer);
  saveTimer = setTimeout(saveNow, 250);
}
function saveNow() {
  let json;
  try {
    json = eng.scenarioJSON(false);
  } catch (e) {
    return;
  }
  const url = new URL(location.href);
  url.searchParams.delete('preset');
  url.searchParams.set('scenario', json);
  history.replaceState(null, '', url);
  try {
    localStorage.setItem(STORE_KEY, json);
  } catch (_) {
    /* storage may be disabled */
  }
}

/** Keep a view setting in the address (null removes it). */
function setParam(key, value) {
  const url = new URL(location.href);
  if (value === null) url.searchParams.delete(key);
  else url.searchParams.set(key, value);
  history.replaceState(null, '', url);
}

function pushUndo() {
  undoStack.push({ mask: eng.mask.slice(), goals: eng.goals.map((g) => g.slice()), starts: eng.starts ? JSON.parse(JSON.stringify(eng.starts)) : null });
  if (undoStack.length > 100) undoStack.shift();
}

function undo() {
  const u = undoStack.pop();
  if (!u) return;
  eng.mask = u.mask;
  eng.goals = u.goals;
  eng.starts = u.starts;
  eng.mapChanged('undo');
}

function loadPreset(id, { autoplay = true, loop = false } = {}) {
  const p = presetById(id) || presetById(DEFAULT_PRESET);
  eng.autoRestart = loop;
  eng.autoplayNext = autoplay;
  eng.running = false;
  eng.loadScenario(p.scenario);
  $('preset').value = p.id;
  syncControls();
  const url = new URL(location.href);
  url.searchParams.delete('scenario');
  url.searchParams.set('preset', p.id);
  history.replaceState(null, '', url);
  let saved = null;
  try {
    saved = localStorage.getItem(STORE_KEY);
  } catch (_) {
    /* no storage */
  }
  $('restore').hidden = !saved;
}

function syncControls() {
  $('particles').value = eng.particles;
  $('particles-out').textContent = eng.particles;
  $('field').value = eng.fieldKind;
  $('rule').value = eng.rule;
  $('speed').value = String(eng.speed);
}

function download(name, blob) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

const FIELD_NAMES = {
  exact: 'the exact heat kernel', gaussian: 'the plain Gaussian kernel', learned: 'the learned U-net field',
  'learned-gaussian': 'the Gaussian-diffusion baseline (a U-net trained without insulators)',
};
function updateCaption() {
  const overlay = $('heat').checked ? (eng.fieldKind.includes('gaussian') ? ' · colours: the insulator heat kernel, for contrast' : ' · colours: the insulator heat kernel') : '';
  $('map-caption').textContent = `Particles follow ${FIELD_NAMES[eng.fieldKind] || eng.fieldKind}${overlay}`;
}

function setTool(t) {
  tools.tool = t;
  const r = document.querySelector(`input[name=tool][value=${t}]`);
  if (r) r.checked = true;
  $('tool-hint').textContent = TOOL_HINTS[t];
  preview = null;
}

function toggle(id) {
  const el = $(id);
  el.checked = !el.checked;
  el.dispatchEvent(new Event('change'));
}

// -- wiring ---------------------------------------------------------------------------------------
function wire() {
  for (const p of PRESETS) {
    const o = document.createElement('option');
    o.value = p.id;
    o.textContent = p.label;
    $('preset').appendChild(o);
  }
  const custom = document.createElement('option');
  custom.value = '';
  custom.textContent = 'Your map';
  $('preset').appendChild(custom);

  tools = new Tools(eng, $('map'), {
    onPreview: (p) => (preview = p),
    onMessage: (m) => show(m),
  });
  // Undo snapshots before each edit gesture.
  $('map').addEventListener('pointerdown', (e) => {
    if (e.button === 0 || e.pointerType !== 'mouse') pushUndo();
  }, { capture: true });
  setTool('brush');

  eng.addEventListener('map', (e) => {
    if (e.detail.reason !== 'load') {
      userTouched = true;
      eng.autoRestart = false;
      eng.name = eng.name && !eng.name.endsWith('(edited)') && !eng.name.startsWith('my-') ? `${eng.name} (edited)` : eng.name || 'my map';
      $('preset').value = '';
      scheduleSave();
    }
    view.clearTrails();
    refreshLayers(true);
  });
  eng.addEventListener('plan', () => {
    if (messageKind === 'plan' && !eng.error) show(null);
    updateCaption();
    view.clearTrails();
    cmpView.clearTrails();
    refreshLayers(true);
    updateTexts(performance.now(), true);
    updatePerf();
  });
  eng.addEventListener('reset', () => {
    view.clearTrails();
    cmpView.clearTrails();
    updateTexts(performance.now(), true);
  });
  eng.addEventListener('done', () => updateTexts(performance.now(), true));
  eng.addEventListener('error', (e) => {
    show(`Cannot plan: ${e.detail}`, true, 'plan');
    updateTexts(performance.now(), true);
  });

  $('play').addEventListener('click', () => eng.toggle());
  $('step').addEventListener('click', () => eng.stepOnce());
  $('reset').addEventListener('click', () => {
    eng.resetRun();
  });
  $('particles').addEventListener('input', () => {
    $('particles-out').textContent = $('particles').value;
  });
  $('particles').addEventListener('change', () => {
    eng.setParticles(clampParticles($('particles').value));
    syncControls();
    scheduleSave();
  });
  $('speed').addEventListener('change', () => (eng.speed = Number($('speed').value)));
  $('field').addEventListener('change', () => {
    try {
      eng.setField($('field').value);
      setParam('field', eng.fieldKind === 'exact' ? null : eng.fieldKind);
      show(null);
    } catch (e) {
      show(e.message, true);
      $('field').value = eng.fieldKind;
    }
  });
  $('rule').addEventListener('change', () => {
    eng.setRule($('rule').value);
    setParam('rule', eng.rule === 'reject' ? null : eng.rule);
  });
  $('trails').addEventListener('change', () => {
    view.trails = cmpView.trails = $('trails').checked;
    view.clearTrails();
    cmpView.clearTrails();
  });
  document.querySelectorAll('input[name=tool]').forEach((r) => r.addEventListener('change', () => setTool(r.value)));
  $('size').addEventListener('input', () => {
    tools.size = Number($('size').value);
    $('size-out').textContent = $('size').value;
  });
  $('clear').addEventListener('click', () => {
    pushUndo();
    eng.mask = new Uint8Array(CELLS);
    eng.mapChanged('clear');
  });
  $('undo').addEventListener('click', undo);
  for (const id of ['bg', 'heat', 'quiver']) $(id).addEventListener('change', () => {
    refreshLayers(true);
    updateCaption();
  });
  $('forward').addEventListener('change', () => {
    eng.setMode($('forward').checked ? 'forward' : 'plan');
    if ($('forward').checked) eng.running = true;
    view.clearTrails();
  });
  $('compare').addEventListener('change', () => {
    eng.setCompare($('compare').checked);
    $('cmp-figure').hidden = !eng.compare;
    updateCaption();
    fitCanvases();
  });
  $('preset').addEventListener('change', () => {
    if ($('preset').value) loadPreset($('preset').value, { autoplay: true });
  });
  $('restore').addEventListener('click', () => {
    try {
      eng.autoplayNext = true;
      eng.loadScenario(localStorage.getItem(STORE_KEY));
      syncControls();
      saveNow();
      $('restore').hidden = true;
      $('preset').value = '';
    } catch (e) {
      show(`Could not restore: ${e.message}`, true);
    }
  });
  $('copy').addEventListener('click', async () => {
    saveNow();
    try {
      await navigator.clipboard.writeText(location.href);
      show('Link copied: it holds the whole scenario.');
    } catch (_) {
      show('Copy the address from the address bar: it holds the whole scenario.');
    }
  });
  $('export').addEventListener('click', () => {
    const json = eng.scenarioJSON(true);
    download(`${(eng.name || 'scenario').replace(/[^\w.-]+/g, '-')}.json`, new Blob([json], { type: 'application/json' }));
  });
  $('import').addEventListener('change', async () => {
    const file = $('import').files[0];
    $('import').value = '';
    if (file) importText(await file.text(), file.name);
  });
  // Drop a JSON file on the map to import it.
  $('map').addEventListener('dragover', (e) => e.preventDefault());
  $('map').addEventListener('drop', async (e) => {
    e.preventDefault();
    const file = e.dataTransfer.files[0];
    if (file) importText(await file.text(), file.name);
  });
  $('png').addEventListener('click', () => {
    $('map').toBlob((b) => b && download(`${(eng.name || 'heatplan').replace(/[^\w.-]+/g, '-')}.png`, b), 'image/png');
  });

  document.addEventListener('keydown', (e) => {
    if (e.ctrlKey || e.metaKey || e.altKey) return;
    const t = e.target;
    const typing = t && (t.tagName === 'TEXTAREA' || (t.tagName === 'INPUT' && !['checkbox', 'radio', 'range', 'file'].includes(t.type)) || t.tagName === 'SELECT');
    if (typing) return;
    if (teach && teach.key(e)) return; // the teaching views' keys (arrows, PageUp / PageDown, 1-6)
    const k = e.key;
    const map = { b: 'brush', e: 'eraser', x: 'rect', g: 'goal', a: 'start' };
    if (k === ' ') {
      if (t && t.tagName === 'BUTTON') return; // the button's own activation
      e.preventDefault();
      eng.toggle();
    } else if (k === 'r') eng.resetRun();
    else if (k === 's') eng.stepOnce();
    else if (map[k]) setTool(map[k]);
    else if (k === '[' || k === ']') {
      const v = Math.max(1, Math.min(12, tools.size + (k === ']' ? 1 : -1)));
      tools.size = v;
      $('size').value = v;
      $('size-out').textContent = v;
    } else if (k === 'z') undo();
    else if (k === 'h') toggle('heat');
    else if (k === 'v') toggle('quiver');
    else if (k === 'f') toggle('forward');
    else if (k === 'c') toggle('compare');
    else if (k === 'k') toggle('bg');
    else if (k === 't') toggle('trails');
    else return;
  });

  new ResizeObserver(() => fitCanvases()).observe($('canvases'));
  window.addEventListener('resize', fitCanvases);
  matchMedia(`(resolution: ${window.devicePixelRatio}dppx)`).addEventListener?.('change', fitCanvases);
}

function importText(text, from = 'file') {
  try {
    const warnings = eng.loadScenario(text);
    syncControls();
    $('preset').value = '';
    eng.autoRestart = false;
    eng.autoplayNext = true;
    saveNow();
    show(warnings.length ? `Imported ${from}. Note: ${warnings.join('; ')}.` : `Imported ${from}.`);
  } catch (e) {
    // The current map stays as it is.
    show(`Could not import ${from}: ${e.message}. Your current map is unchanged.`, true);
  }
}

async function main() {
  try {
    await eng.init();
  } catch (e) {
    controller.fire('fail', e.message || e);
    show(`This browser could not start the WebAssembly module: ${e.message || e}`, true);
    return;
  }
  view = new View($('map'));
  cmpView = new View($('cmp'));
  $('particles').max = String(MAX_PARTICLES);
  if (!eng.hasLearned) {
    const o = $('field').querySelector('option[value=learned]');
    o.disabled = true;
    o.textContent += ' (not in this build)';
  }
  wire();
  const q = new URLSearchParams(location.search);
  if (q.has('field')) {
    try {
      eng.setField(q.get('field'));
    } catch (e) {
      show(e.message, true);
    }
  }
  if (q.has('rule')) {
    try {
      eng.setRule(q.get('rule'));
    } catch (e) {
      show(e.message, true);
    }
  }
  if (q.has('speed')) eng.speed = Math.max(1, Math.min(64, Number(q.get('speed')) || 4));
  const autoplay = q.has('autoplay') ? q.get('autoplay') !== '0' : !reducedMotion;
  let loaded = false;
  if (q.has('scenario')) {
    try {
      eng.autoplayNext = autoplay;
      eng.loadScenario(q.get('scenario'));
      $('preset').value = '';
      loaded = true;
    } catch (e) {
      show(`The scenario in the address is not valid: ${e.message}. Showing a preset instead.`, true);
    }
  }
  if (!loaded) {
    loadPreset(q.get('preset') || DEFAULT_PRESET, { autoplay, loop: !q.has('preset') && autoplay });
  }
  updateCaption();
  if (q.has('particles')) eng.particles = clampParticles(q.get('particles'));
  syncControls();
  if (!autoplay) eng.userPaused = true;
  controller.follow(eng);
  fitCanvases();
  updateTexts(performance.now(), true);
  // The teaching views (issue 12): what the page lends them.
  teach = new Teach(eng, {
    $, layersFor, setParam, loadPreset,
    get view() {
      return view;
    },
    checked: (id) => $(id).checked,
    setToggle: (id, on) => {
      if ($(id).checked !== on) toggle(id);
    },
    setField: (kind) => {
      $('field').value = kind;
      $('field').dispatchEvent(new Event('change'));
    },
    presetValue: () => $('preset').value,
    refresh: () => refreshLayers(true),
    fit: fitCanvases,
  });
  if (q.has('view')) {
    try {
      teach.setView(q.get('view'));
      if (q.has('step') && teach.view === 'present') teach.present.go(Number(q.get('step')) - 1);
    } catch (e) {
      show(e.message, true);
    }
  }
  requestAnimationFrame(frame);
}

/** The state of the page in every phase: during loading only the phase (and any error). */
function pageState() {
  const base = { phase: controller.phase, ready: window.heatplan.ready, error: controller.error };
  if (!eng.main || controller.phase === 'loading') return { ...base, planVersion: 0, running: false, done: false };
  return { ...eng.state(), ...base, error: eng.error ?? controller.error };
}

// The test hook and a small console API (a stub in index.html answers before this module runs).
window.heatplan = {
  // With what the teaching views show (js/teach.js): view, teach.
  state: () => ({ ...pageState(), view: teach ? teach.view : 'map', teach: teach ? teach.state() : null }),
  engine: eng,
  controller,
  limits: () => LIMITS,
  positions: () => Array.from(eng.mode === 'forward' ? eng.main.forward_positions() : eng.main.positions()),
  statuses: () => Array.from(eng.frame.status || []),
  obstacles: () => Array.from(eng.mask),
  goals: () => eng.goals.map((g) => g.slice()),
  replans: () => eng.replans.slice(),
  perf: () => ({ fps: perf.fps, workAvg: perf.workAvg, work: perf.work.slice(), step: perf.step.slice(), draw: perf.draw.slice() }),
  scenario: () => eng.scenarioJSON(true),
  load: (json) => importText(typeof json === 'string' ? json : JSON.stringify(json), 'scenario'),
  setSeed: (seed) => eng.setSeed(seed),
  statusText: () => $('status').textContent,
  teach: () => teach,
  ready: false,
};

main().then(() => {
  window.heatplan.ready = true;
  document.documentElement.dataset.ready = '1';
});
