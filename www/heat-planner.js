// <heat-planner>: the demo as one custom element, for any page, with one script tag:
//
//   <script type="module" src="heat-planner.js"></script>
//   <heat-planner scenario="sealed-room" particles="3000" field="exact" autoplay controls="minimal"></heat-planner>
//
// Attributes:
//   scenario  a preset id (paper-one-goal, paper-two-goals, paper-unreachable, maze, narrow-door,
//             sealed-room), a scenario JSON (docs/method.md §10; version 2 for maps of any size,
//             16..512 cells a side), or the URL of a scenario file
//   particles 100 .. the library's MAX_PARTICLES (default: the scenario's)
//   field     exact | exact-neumann | gaussian | learned | learned-gaussian (default exact)
//   rule      reject | stop (default reject)
//   autoplay  present = play on load (ignored when the user prefers reduced motion)
//   controls  none | minimal (play, reset, field; default) | tools (minimal plus drawing tools)
//   view      a teaching view of the page (js/teach.js) inside the element: levels (the level
//             scrubber) | cross-section (drag a line on the map: the heat along it) | compare (a
//             second field beside the map, the angle map) | plots (live plots of the run) |
//             present (the five-step story); absent or map = the plain element. Can be switched
//             live; state().view and state().teach say what the view shows
//
// All paths are relative to this file, so the folder works from any static host, offline.

import { Engine } from './js/engine.js';
import { Controller } from './js/controller.js';
import { View } from './js/view.js';
import { Tools } from './js/tools.js';
import { presetById, DEFAULT_PRESET } from './js/presets.js';
import { statusText, mapDescription, levelText } from './js/words.js';
import { VIEWS } from './js/teach.js';
import { currentLevel, mapLayers, startPreset, makeTeach, hostState } from './js/host.js';

const CSS = `
:host { display: block; font: 14px/1.4 system-ui, sans-serif; color: #1f2933; max-width: 100%;
  --muted: #52606d; --panel: #ffffff; --line: #d9d4c7; --radius: 8px; }
[hidden] { display: none !important; }
.canvases { display: flex; gap: 12px; justify-content: center; }
.map-figure { margin: 0; display: flex; flex-direction: column; align-items: center; gap: 4px; }
.sr-only { position: absolute; width: 1px; height: 1px; overflow: hidden; clip: rect(0 0 0 0); white-space: nowrap; }
.wrap.teach-present-mode { background: #000; color: #fff; padding: 8px; }
.wrap.teach-present-mode .teach-below, .wrap.teach-present-mode .teach-side, .wrap.teach-present-mode .bar { display: none !important; }
.teach-present-nav button { font-size: 15px; background: #000; color: #fff; border-color: #fff; }
.wrap { display: flex; flex-direction: column; gap: 6px; }
.box { width: 100%; display: flex; justify-content: center; }
canvas { display: block; border-radius: 4px; box-shadow: 0 0 0 1px rgba(0,0,0,.12); touch-action: none; image-rendering: pixelated; background: #f6f3ec; }
canvas:focus-visible { outline: 3px solid #1d4ed8; outline-offset: 2px; }
.bar { display: flex; flex-wrap: wrap; gap: 6px; align-items: center; }
.bar[hidden] { display: none; }
button, select { font: inherit; font-size: 13px; border: 1px solid #b8b2a3; background: #f4f1ea; border-radius: 6px; padding: 3px 9px; cursor: pointer; }
button.primary { background: #1d4ed8; color: #fff; border-color: #1d4ed8; min-width: 4.6em; }
button[aria-pressed=true].tool { background: #1e3a8a; color: #fff; }
.level { font-size: 12px; color: #52606d; font-variant-numeric: tabular-nums; }
.status { font-size: 13px; margin: 0; }
.sr { position: absolute; width: 1px; height: 1px; overflow: hidden; clip: rect(0 0 0 0); white-space: nowrap; }
`;

class HeatPlanner extends HTMLElement {
  static get observedAttributes() {
    return ['scenario', 'particles', 'field', 'rule', 'controls', 'view'];
  }

  constructor() {
    super();
    this.controller = new Controller(); // loading until the wasm is there
    const root = this.attachShadow({ mode: 'open' });
    root.innerHTML = `<link rel="stylesheet" href="${new URL('./css/teach.css', import.meta.url)}"><style>${CSS}</style>
      <div class="wrap stage">
        <div class="box canvases" id="canvases"><figure class="map-figure"><canvas role="img" tabindex="0" part="canvas"></canvas></figure></div>
        <p class="sr" id="desc"></p>
        <div class="bar" part="controls">
          <button class="primary" id="play" type="button" aria-pressed="false">Play</button>
          <button id="reset" type="button">Reset</button>
          <select id="field" aria-label="Field">
            <option value="exact">Exact heat kernel</option>
            <option value="exact-neumann">Exact, Neumann score</option>
            <option value="gaussian">Plain Gaussian</option>
            <option value="learned">Learned U-net</option>
            <option value="learned-gaussian">Gaussian-diffusion U-net</option>
          </select>
          <span id="tools" hidden>
            <button class="tool" data-tool="brush" type="button" aria-pressed="true">Brush</button>
            <button class="tool" data-tool="eraser" type="button" aria-pressed="false">Eraser</button>
            <button class="tool" data-tool="goal" type="button" aria-pressed="false">Goal</button>
          </span>
          <span class="level" id="level"></span>
        </div>
        <p class="status" id="status" role="status" aria-live="polite"></p>
      </div>`;
    this.$ = (id) => root.getElementById(id);
    this.canvas = root.querySelector('canvas');
    this.canvas.setAttribute('aria-describedby', 'desc');
    this.started = false;
    this.toggles = { heat: true, quiver: false, trails: false, forward: false, compare: false, bg: false };
    this.teach = null;
  }

  connectedCallback() {
    if (this.started) return;
    this.started = true;
    this.start().catch((e) => {
      this.$('status').textContent = `Cannot start: ${e.message || e}`;
    });
  }

  disconnectedCallback() {
    this.stopped = true;
  }

  attributeChangedCallback(name) {
    if (!this.eng || !this.eng.main) return;
    if (name === 'scenario') this.loadScenarioAttr();
    else if (name === 'particles') this.eng.setParticles(Number(this.getAttribute('particles')));
    else if (name === 'field') this.setField(this.getAttribute('field'));
    else if (name === 'rule') this.eng.setRule(this.getAttribute('rule') || 'reject');
    else if (name === 'controls') this.applyControls();
    else if (name === 'view') this.applyView();
  }

  /** The view attribute: a teaching view (js/teach.js) or the plain element (absent, map). */
  applyView() {
    const v = (this.getAttribute('view') || 'map').trim() || 'map';
    if (!VIEWS.includes(v)) {
      this.$('status').textContent = `view: expected one of ${VIEWS.join(', ')}, got ${v}`;
      return;
    }
    if (v === 'map' && !this.teach) return;
    if (!this.teach) this.teach = this.makeTeach();
    if (this.teach.view !== v) this.teach.setView(v);
  }

  /** The teaching views on the element's engine and view: the element's side of their callbacks. */
  makeTeach() {
    const root = this.shadowRoot;
    return makeTeach(this.eng, {
      $: (id) => root.getElementById(id),
      root,
      row: root.getElementById('canvases'),
      stage: root.querySelector('.stage'),
      mapBox: root.querySelector('.map-figure'),
      modeHost: root.querySelector('.wrap'),
      fullscreen: this,
      view: () => this.view,
      layers: () => this.layersFor(),
      checked: (id) => !!this.toggles[id],
      setToggle: (id, on) => this.setToggle(id, on),
      setField: (kind) => this.setField(kind),
      loadPreset: (id, { autoplay = true } = {}) => (this.presetId = startPreset(this.eng, id, { autoplay }).id),
      presetValue: () => this.presetId || '',
      setParam: (name, value) => {
        // The view the keys chose (1-6, p, Esc): the attribute follows it.
        if (name !== 'view') return;
        if (value === null) this.removeAttribute('view');
        else this.setAttribute('view', value);
      },
      refresh: () => (this.layersKey = ''),
      fit: () => this.fit(),
    });
  }

  /** The page's toggles the views set (heat, quiver, trails, forward; compare and bg are the page's). */
  setToggle(id, on) {
    if (!!this.toggles[id] === on) return;
    this.toggles[id] = on;
    if (id === 'forward') {
      this.eng.setMode(on ? 'forward' : 'plan');
      if (on) this.eng.running = true;
    } else if (id === 'trails') this.view.trails = on;
    this.layersKey = '';
  }

  /** The level on screen: a teaching view's (the level scrubber's) or the run's. */
  currentLevel() {
    return currentLevel(this.eng, this.teach);
  }

  /** The map's layers at the level on screen. */
  layersFor() {
    return mapLayers(this.eng, this.currentLevel(), { heat: this.toggles.heat, quiver: this.toggles.quiver });
  }

  setField(kind) {
    try {
      this.eng.setField(kind || 'exact');
      this.$('field').value = this.eng.fieldKind;
    } catch (e) {
      this.$('status').textContent = e.message;
    }
  }

  applyControls() {
    const c = this.getAttribute('controls') || 'minimal';
    this.shadowRoot.querySelector('.bar').hidden = c === 'none';
    this.$('tools').hidden = c !== 'tools';
    this.tools.enabled = c === 'tools';
    this.canvas.style.cursor = c === 'tools' ? 'crosshair' : 'default';
  }

  async loadScenarioAttr() {
    const a = (this.getAttribute('scenario') || '').trim();
    let scenario;
    if (!a) scenario = presetById(DEFAULT_PRESET).scenario;
    else if (a.startsWith('{')) scenario = a;
    else if (presetById(a)) scenario = presetById(a).scenario;
    else {
      const res = await fetch(new URL(a, document.baseURI));
      if (!res.ok) throw new Error(`scenario: cannot fetch ${a} (${res.status})`);
      scenario = await res.text();
    }
    const reduced = window.matchMedia?.('(prefers-reduced-motion: reduce)').matches;
    this.eng.autoplayNext = this.hasAttribute('autoplay') && !reduced;
    this.eng.loadScenario(scenario);
    if (this.hasAttribute('particles')) this.eng.setParticles(Number(this.getAttribute('particles')));
  }

  async start() {
    const eng = (this.eng = new Engine({ particles: 3000 }));
    try {
      await eng.init();
    } catch (e) {
      this.controller.fire('fail', e.message || e);
      this.$('status').textContent = `This browser could not start the WebAssembly module: ${e.message || e}`;
      return;
    }
    this.view = new View(this.canvas);
    this.tools = new Tools(eng, this.canvas, { onMessage: (m) => (this.$('status').textContent = m) });
    this.applyControls();
    if (this.getAttribute('rule')) eng.setRule(this.getAttribute('rule'));
    if (this.getAttribute('field')) this.setField(this.getAttribute('field'));
    this.$('play').addEventListener('click', () => eng.toggle());
    this.$('reset').addEventListener('click', () => eng.resetRun());
    this.$('field').addEventListener('change', () => this.setField(this.$('field').value));
    if (!eng.hasLearned) this.$('field').querySelector('option[value=learned]').disabled = true;
    this.shadowRoot.querySelectorAll('.tool').forEach((b) =>
      b.addEventListener('click', () => {
        this.tools.tool = b.dataset.tool;
        this.shadowRoot.querySelectorAll('.tool').forEach((o) => o.setAttribute('aria-pressed', String(o === b)));
      }),
    );
    this.shadowRoot.addEventListener('keydown', (e) => {
      if (this.teach && this.teach.key(e)) return; // the teaching views' keys
      if (e.target !== this.canvas) return;
      if (e.key === ' ') {
        e.preventDefault();
        eng.toggle();
      } else if (e.key === 'r') eng.resetRun();
    });
    const refresh = () => (this.layersKey = '');
    for (const t of ['map', 'plan', 'heat', 'reset']) eng.addEventListener(t, refresh);
    try {
      await this.loadScenarioAttr();
    } catch (e) {
      this.$('status').textContent = e.message;
    }
    this.controller.follow(eng);
    if (this.hasAttribute('view')) this.applyView();
    new ResizeObserver(() => this.fit()).observe(this);
    this.fit();
    const frame = (now) => {
      if (this.stopped) return;
      eng.tick(now);
      const teach = this.teach;
      if (teach) teach.tick(now);
      const level = this.currentLevel();
      const t = this.toggles;
      const key = `${eng.mapVersion}:${eng.fieldVersion}:${level}:${this.view.cell}:${t.heat}:${t.quiver}:${teach ? teach.layersKey() : ''}`;
      if (key !== this.layersKey) {
        this.layersKey = key;
        const L = this.layersFor();
        this.view.setLayers(teach ? teach.layers('main', L, level) : L);
      }
      eng.ensureFrame();
      const preview = this.tools.preview;
      this.view.draw(teach ? teach.frameFor(eng.frame) : eng.frame, teach ? teach.preview(preview) : preview);
      if (teach) teach.draw(now, preview);
      if (!this.lastText || now - this.lastText > 400) {
        this.lastText = now;
        // Written only when the run's own text changes, so that a message put on the status
        // line (a wrong attribute, a tool's note) stays until there is news of the run.
        const text = statusText(eng);
        if (text !== this.lastStatus) this.$('status').textContent = this.lastStatus = text;
        this.$('level').textContent = eng.fields ? levelText(eng) : '';
        this.$('desc').textContent = mapDescription(eng);
        this.$('play').textContent = eng.running ? 'Pause' : 'Play';
        this.$('play').setAttribute('aria-pressed', String(eng.running));
      }
      requestAnimationFrame(frame);
    };
    requestAnimationFrame(frame);
  }

  fit() {
    const w = this.clientWidth || 480;
    const h = this.hasAttribute('fill') ? Math.max(160, window.innerHeight - 90) : Infinity;
    // A square box for a square map; a wide map gets the width and its own height.
    this.view.resize(Math.min(w, h), Math.min(w, h));
    this.layersKey = '';
    // A teaching view's own size of the map (and of its figures).
    const size = this.teach && this.teach.fit(w, Math.min(h, 760));
    if (size) this.view.resize(size);
  }

  /** Counts of the run (same as the page's window.heatplan.state()), with what a teaching view
   * shows (state().view and state().teach). */
  state() {
    return hostState(this.eng, this.controller, this.teach);
  }
}

if (!customElements.get('heat-planner')) customElements.define('heat-planner', HeatPlanner);
export { HeatPlanner };
