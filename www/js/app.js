// The full demo page: controls, keyboard, status line, URL and local storage, import / export,
// PNG, and the test hook window.heatplan.

import { Engine, LIMITS, MAX_PARTICLES, MAX_RADIUS, MIN_SIDE, MAX_SIDE, clampParticles } from './engine.js';
import { Controller } from './controller.js';
import { View } from './view.js';
import { Tools } from './tools.js';
import { PRESETS, DEFAULT_PRESET } from './presets.js';
import { statusText, mapDescription, levelText, compareText, resamplingText, sizeText } from './words.js';
import { fileOpener } from './files.js';
import { Address, URL_LIMIT, STORE_KEY, hashParams, storedScenario, setParam } from './address.js';
import { currentLevel as levelOnScreen, mapLayers, startPreset, makeTeach, hostState } from './host.js';

const $ = (id) => document.getElementById(id);
// Sizes offered for a new empty map and for imports (within the library's limits).
const SIZE_CHOICES = [64, 128, 256, 512];
// The import's longest side unless the user picks another.
const DEFAULT_IMPORT_SIDE = 256;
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
const address = new Address(eng, $('keep'));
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
  return levelOnScreen(eng, teach);
}

/** The map's layers ('main', or 'cmp': the side-by-side view's plain Gaussian side). */
function layersFor(which) {
  const useBg = $('bg').checked;
  if (useBg && bgVersion !== eng.mapVersion) {
    try {
      bgImage = eng.probe.render_image();
    } catch (e) {
      bgImage = null;
    }
    bgVersion = eng.mapVersion;
  }
  const background = useBg ? bgImage : null;
  return mapLayers(eng, currentLevel(), { heat: $('heat').checked, quiver: $('quiver').checked, gaussian: which === 'cmp', background });
}

let layersKey = '';
/** `marksOnly`: only goals changed (see View.setLayers). */
function refreshLayers(force = false, marksOnly = false) {
  const key = [eng.mapVersion, eng.fieldVersion, currentLevel(), $('bg').checked, $('heat').checked, $('quiver').checked, eng.compare, view.cell, eng.geom.width, eng.geom.height].join(':');
  if (!force && key === layersKey) return;
  layersKey = key;
  const opts = { marksOnly };
  view.setLayers(teach ? teach.layers('main', layersFor('main'), currentLevel()) : layersFor('main'), opts);
  if (eng.compare) cmpView.setLayers(layersFor('cmp'), opts);
}

// Edits that move, add or remove goals only: the map layer (obstacles, insulators, the heat and
// arrows of the plan in place) stays until the new plan is in, unless it shows the network's
// image, which draws the goals.
const GOAL_EDITS = new Set(['goal', 'goal-move', 'goal-remove']);

function fitCanvases() {
  const wrap = $('canvases');
  const avail = wrap.clientWidth;
  const maxH = Math.max(240, window.innerHeight - 250);
  const w = eng.compare ? (avail - 12) / 2 : Math.min(avail, 760);
  const h = eng.compare ? maxH : Math.min(maxH, 760);
  view.resize(w, h);
  cmpView.resize(w, h);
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
    $('resampled').textContent = resamplingText(eng);
    $('size-info').textContent = `${sizeText(eng.geom)} · robot radius ${eng.radius}`;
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

function pushUndo() {
  undoStack.push({
    mask: eng.mask.slice(), geom: eng.geom, radius: eng.radius,
    goals: eng.goals.map((g) => g.slice()), starts: eng.starts ? JSON.parse(JSON.stringify(eng.starts)) : null,
  });
  // Large maps take more memory per snapshot: keep about 64 MB of them.
  const limit = Math.max(8, Math.min(100, Math.floor((64 << 20) / eng.mask.length)));
  while (undoStack.length > limit) undoStack.shift();
}

function undo() {
  const u = undoStack.pop();
  if (!u) return;
  eng.mask = u.mask;
  eng.geom = u.geom;
  eng.radius = u.radius;
  eng.goals = u.goals;
  eng.starts = u.starts;
  eng.mapChanged('undo');
  syncControls();
}

function loadPreset(id, { autoplay = true, loop = false } = {}) {
  const p = startPreset(eng, id, { autoplay, loop });
  $('preset').value = p.id;
  syncControls();
  const url = new URL(location.href);
  url.searchParams.delete('scenario');
  url.searchParams.set('preset', p.id);
  url.hash = '';
  history.replaceState(null, '', url);
  Object.assign(address.keep, { where: 'url', urlLength: url.href.length });
  $('keep').textContent = '';
  $('restore').hidden = !storedScenario();
}

function syncControls() {
  $('particles').value = eng.particles;
  $('particles-out').textContent = eng.particles;
  $('field').value = eng.fieldKind;
  $('rule').value = eng.rule;
  $('clip-axis').checked = eng.clipPerAxis;
  $('speed').value = String(eng.speed);
  $('radius').value = String(eng.radius);
  $('radius-out').textContent = String(eng.radius);
  syncBrush();
}

function syncBrush() {
  const cells = tools ? tools.brushCells() : Number($('size').value);
  $('size-out').textContent = cells === Number($('size').value) ? `${cells}` : `${$('size').value} (${cells} cells)`;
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
  exact: 'the exact heat kernel', 'exact-neumann': 'the exact heat kernel with the Neumann score (narrow corridors)', gaussian: 'the plain Gaussian kernel', learned: 'the learned U-net field',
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
      address.schedule();
    }
    view.clearTrails();
    refreshLayers(true, GOAL_EDITS.has(e.detail.reason) && !$('bg').checked);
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
  eng.addEventListener('notes', () => updateTexts(performance.now(), true));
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
    address.schedule();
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
  $('clip-axis').addEventListener('change', () => {
    eng.setClipPerAxis($('clip-axis').checked);
    setParam('clip', eng.clipPerAxis ? 'axis' : null);
  });
  $('trails').addEventListener('change', () => {
    view.trails = cmpView.trails = $('trails').checked;
    view.clearTrails();
    cmpView.clearTrails();
  });
  document.querySelectorAll('input[name=tool]').forEach((r) => r.addEventListener('change', () => setTool(r.value)));
  $('size').addEventListener('input', () => {
    tools.size = Number($('size').value);
    syncBrush();
  });
  $('clear').addEventListener('click', () => {
    pushUndo();
    eng.mask = new Uint8Array(eng.geom.cells);
    eng.mapChanged('clear');
  });
  // Robot radius: the library checks it (0..limits().maxRadius) and recomputes the insulators.
  $('radius').max = String(MAX_RADIUS);
  $('radius').addEventListener('input', () => ($('radius-out').textContent = $('radius').value));
  $('radius').addEventListener('change', () => {
    const r = Number($('radius').value);
    pushUndo();
    try {
      eng.setRadius(r);
      show(null);
    } catch (e) {
      undoStack.pop();
      show(`Cannot use that radius: ${e.message}`, true);
    }
    syncControls();
  });
  // New empty maps of a chosen size.
  for (const n of SIZE_CHOICES.filter((n) => n >= MIN_SIDE && n <= MAX_SIDE)) {
    for (const id of ['new-size', 'import-size']) {
      const o = document.createElement('option');
      o.value = String(n);
      o.textContent = id === 'new-size' ? `${n} × ${n}` : `${n} cells`;
      $(id).appendChild(o);
    }
  }
  const own = document.createElement('option');
  own.value = '';
  own.textContent = `the file's own (if ${MIN_SIDE}-${MAX_SIDE})`;
  $('import-size').appendChild(own);
  $('new-size').value = String(eng.geom.width);
  $('import-size').value = String(DEFAULT_IMPORT_SIDE);
  $('new-map').addEventListener('click', () => {
    const n = Number($('new-size').value);
    pushUndo();
    try {
      eng.autoRestart = false;
      eng.autoplayNext = true;
      eng.newMap(n, n, [[Math.round(n * 0.75) + 0.5, Math.round(n * 0.5) + 0.5]]);
      $('preset').value = '';
      syncControls();
      address.save();
      show(`New empty map of ${sizeText(eng.geom)}: draw walls, move the goal.`);
    } catch (e) {
      undoStack.pop();
      show(`Cannot make that map: ${e.message}`, true);
    }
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
      address.save();
      $('restore').hidden = true;
      $('preset').value = '';
    } catch (e) {
      show(`Could not restore: ${e.message}`, true);
    }
  });
  $('copy').addEventListener('click', async () => {
    address.save();
    if (address.keep.where !== 'url') {
      show(`This map is too large for a link (${address.keep.urlLength.toLocaleString('en-US')} characters): use Export JSON to share it.`, true);
      return;
    }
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
    const files = [...$('import').files];
    $('import').value = '';
    if (files.length) await openFiles(files);
  });
  // Drop scenario or map files anywhere on the page to open them.
  const hasFiles = (e) => e.dataTransfer && [...(e.dataTransfer.types || [])].includes('Files');
  let dragDepth = 0;
  document.addEventListener('dragenter', (e) => {
    if (!hasFiles(e)) return;
    dragDepth++;
    document.body.classList.add('dropping');
  });
  document.addEventListener('dragleave', () => {
    if (--dragDepth <= 0) {
      dragDepth = 0;
      document.body.classList.remove('dropping');
    }
  });
  document.addEventListener('dragover', (e) => {
    if (!hasFiles(e)) return;
    e.preventDefault();
    e.dataTransfer.dropEffect = 'copy';
  });
  document.addEventListener('drop', async (e) => {
    dragDepth = 0;
    document.body.classList.remove('dropping');
    const files = e.dataTransfer ? [...e.dataTransfer.files] : [];
    if (!files.length) return;
    e.preventDefault();
    await openFiles(files);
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
      syncBrush();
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

const { openFiles, importText } = fileOpener({
  eng, show, syncControls, pushUndo,
  dropUndo: () => undoStack.pop(),
  save: () => address.save(),
  updateTexts: () => updateTexts(performance.now(), true),
});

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
  if (q.get('clip') === 'axis') {
    eng.setClipPerAxis(true);
    $('clip-axis').checked = true;
  }
  if (q.has('speed')) eng.speed = Math.max(1, Math.min(64, Number(q.get('speed')) || 4));
  const autoplay = q.has('autoplay') ? q.get('autoplay') !== '0' : !reducedMotion;
  let loaded = false;
  const h = hashParams();
  const fromAddress = h.has('scenario') ? h.get('scenario') : q.has('scenario') ? q.get('scenario') : null;
  if (fromAddress !== null) {
    try {
      eng.autoplayNext = autoplay;
      eng.loadScenario(fromAddress);
      $('preset').value = '';
      loaded = true;
      address.lastSavedJSON = fromAddress;
    } catch (e) {
      show(`The scenario in the address is not valid: ${e.message}. Showing a preset instead.`, true);
    }
  } else if (h.get('map') === 'local') {
    // A map too large for its link, kept in this browser by address.save().
    const saved = storedScenario();
    try {
      if (!saved) throw new Error('this browser has no map stored');
      eng.autoplayNext = autoplay;
      eng.loadScenario(saved);
      $('preset').value = '';
      loaded = true;
      address.save();
    } catch (e) {
      show(`The address points to a map kept in this browser, but it cannot be loaded: ${e.message}. Showing a preset instead.`, true);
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
  // A fragment edited by hand (or a pasted link in the same tab) loads its scenario.
  window.addEventListener('hashchange', () => {
    const sc = hashParams().get('scenario');
    if (sc && sc !== address.lastSavedJSON) importText(sc, 'the address');
  });
  fitCanvases();
  updateTexts(performance.now(), true);
  // The teaching views: what the page lends them.
  teach = makeTeach(eng, {
    $, setParam, loadPreset,
    view: () => view,
    layers: layersFor,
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


// The test hook and a small console API (a stub in index.html answers before this module runs).
window.heatplan = {
  // In every phase (during loading only the phase and any error), with what the teaching views
  // show (js/teach.js): view, teach.
  state: () => hostState(eng, controller, teach, { ready: window.heatplan.ready, ...(eng.main ? { kept: address.keep.where } : {}) }),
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
  /** Open files as the file picker does: [{name, bytes (Uint8Array or Array)}]. */
  open: (files) => openFiles(files.map((f) => new File([f.bytes instanceof Uint8Array ? f.bytes : Uint8Array.from(f.bytes)], f.name))),
  keep: () => ({ ...address.keep, limit: URL_LIMIT }),
  geometry: () => eng.geom,
  views: () => ({ view, cmpView, tools }),
  setSeed: (seed) => eng.setSeed(seed),
  statusText: () => $('status').textContent,
  teach: () => teach,
  ready: false,
};

main().then(() => {
  window.heatplan.ready = true;
  document.documentElement.dataset.ready = '1';
});
