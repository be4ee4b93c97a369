// The teaching views of the page, one at a time beside the map:
//   levels         the level scrubber (js/levels.js)
//   cross-section  the heat along a line, insulator vs plain Gaussian kernel (js/section.js)
//   compare        two fields side by side with their runs and the angle map (js/pair.js)
//   plots          live plots of the run (js/plots.js)
//   present        presentation mode, a five-step story (js/present.js)
// The page (app.js) and the element each make one Teach (host.js's makeTeach) and call its
// hooks: level() and layers() when they build the map's layers, tick() after the engine's tick
// (the wasm calls), frameFor() / preview() / draw() when they draw, fit() when they size the
// canvases, key() first in their key handlers, state() in the test hook. Everything the views
// show comes from the wasm API; the levels and sizes from geometry().

import { LEVELS } from './engine.js';
import { Levels } from './levels.js';
import { Section } from './section.js';
import { Pair } from './pair.js';
import { Plots } from './plots.js';
import { Present } from './present.js';

export const VIEWS = ['map', 'levels', 'cross-section', 'compare', 'plots', 'present'];
const HINTS = {
  map: '',
  levels: 'Drag the slider or press ← → to look at one level: its heat, its score and the particles at its end.',
  'cross-section': 'Drag a line across a wall on the map: the plot shows the heat along it.',
  compare: 'Field A is the page’s field; choose field B. Both runs start from the same particles; the slider picks the level of the angle map.',
  plots: 'The plots follow the run: the share of particles in each state, and at each goal.',
  present: 'Full screen, five steps: → or PageDown for the next, ← or PageUp to go back, Esc to leave.',
};

export class Teach {
  /**
   * `app`: what the page lends the views: {$, view (the map's View), layersFor(which),
   * checked(id), setToggle(id, on), setField(kind), loadPreset(id, opts), presetValue(),
   * refresh() (the map's layers), fit() (the canvases)}; and where the views go, each optional
   * (the page's elements by default; the <heat-planner> element passes its shadow DOM's): `root`
   * (where the view radios are, document), `row` (the map's row, #canvases), `stage` (.stage),
   * `mapBox` (the map canvas's figure), `modeHost` (gets the class teach-present-mode, body),
   * `fullscreen` (the element the presentation puts full screen, the document's).
   */
  constructor(eng, app) {
    this.eng = eng;
    this.app = app;
    this.view = 'map';
    this.runId = 0;
    this.geomCache = { v: -1, g: null };
    const $ = app.$;
    const row = (this.row = app.row || $('canvases'));
    this.doc = app.root || document;
    this.side = document.createElement('div');
    this.side.className = 'teach-side';
    row.appendChild(this.side);
    this.below = document.createElement('div');
    this.below.className = 'teach-below';
    row.after(this.below);
    this.levels = new Levels(this, this.below);
    this.section = new Section(this, this.side);
    this.plots = new Plots(this, this.side);
    this.pair = new Pair(this, row, this.below);
    this.present = new Present(this, app.stage || document.querySelector('.stage'));
    this.hint = $('view-hint');
    eng.addEventListener('reset', () => {
      this.runId++;
      if (this.pair.active) this.pair.reset();
    });
    eng.addEventListener('plan', () => {
      if (this.pair.active) this.pair.request();
    });
    this.doc.querySelectorAll('input[name=view]').forEach((r) => r.addEventListener('change', () => r.checked && this.setView(r.value)));
    // The cross-section takes the map's pointer events (before the drawing tools see them).
    row.addEventListener('pointerdown', (e) => this.mapPointer(e), { capture: true });
    row.addEventListener('pointermove', (e) => this.mapPointer(e), { capture: true });
    row.addEventListener('pointerup', (e) => this.mapPointer(e), { capture: true });
    row.addEventListener('pointercancel', (e) => this.mapPointer(e), { capture: true });
  }

  /** The current map's size and level table (the library's geometry()), once per map version. */
  geometry() {
    const eng = this.eng;
    if (eng.geom && eng.geom.levelTable) return eng.geom;
    if (this.geomCache.v !== eng.mapVersion) this.geomCache = { v: eng.mapVersion, g: eng.probe.geometry() };
    return this.geomCache.g;
  }

  /**
   * A planner of the views' own on the page's edited map (set once per map version): the
   * cross-section's heat, the plain Gaussian kernel of the presentation's first step.
   */
  inspector() {
    const eng = this.eng;
    if (!this.insp) this.insp = { planner: new eng.w.Planner(), v: -1, heat: -1, gheat: null };
    const s = this.insp;
    if (s.v !== eng.mapVersion) {
      this.syncPlanner(s.planner);
      s.v = eng.mapVersion;
      s.gheat = null;
    }
    return s.planner;
  }

  /** The number of levels (the library's). */
  levelCount() {
    return LEVELS;
  }

  /** The exact heat kernel on the inspector (solved once per map version). */
  inspectorWithHeat() {
    const p = this.inspector();
    if (this.insp.heat !== this.eng.mapVersion) {
      p.compute_heat();
      this.insp.heat = this.eng.mapVersion;
    }
    return p;
  }

  /** The plain Gaussian kernel of all levels of the edited map (the library's, level-major). */
  gaussianHeat() {
    const p = this.inspector();
    if (!this.insp.gheat) this.insp.gheat = p.export_gaussian_heat();
    return this.insp.gheat;
  }

  /** The page's edited map, for a planner in a worker. */
  editedMap() {
    const eng = this.eng;
    const g = this.geometry();
    const [startsKind, starts] = eng.startsArgs();
    return { width: g.width, height: g.height, radius: eng.radius ?? g.radius, mask: eng.mask.slice(), goals: eng.goalsArray(), startsKind, starts };
  }

  /** Put the page's edited map on `planner`. */
  syncPlanner(planner) {
    const eng = this.eng;
    const g = this.geometry();
    const [kind, starts] = eng.startsArgs();
    planner.set_map_sized(g.width, g.height, eng.radius ?? g.radius, eng.mask, eng.goalsArray(), kind, starts);
  }

  /** The map the page's run is planned on (its main planner's), for a second planner. */
  installedMap() {
    const p = this.eng.main;
    const g = p.geometry();
    const info = p.scenario();
    const st = info.starts;
    const [startsKind, starts] = st === 'anywhere' || !st
      ? ['anywhere', new Float32Array(0)]
      : st.rect ? ['rect', Float32Array.from(st.rect)] : ['points', Float32Array.from(st.points.flat())];
    return { width: g.width, height: g.height, radius: g.radius, cells: g.cells, mask: p.obstacles(), goals: Float32Array.from(info.goals.flat()), startsKind, starts };
  }

  setView(v) {
    if (!VIEWS.includes(v)) throw new Error(`view: expected one of ${VIEWS.join(', ')}, got ${v}`);
    const prev = this.view;
    this.view = v;
    const r = this.doc.querySelector(`input[name=view][value="${v}"]`);
    if (r) r.checked = true;
    if (this.hint) this.hint.textContent = HINTS[v];
    this.levels.show(v === 'levels' || v === 'cross-section' || v === 'compare');
    this.section.show(v === 'cross-section');
    this.plots.show(v === 'plots');
    if (v === 'compare' && this.eng.compare) this.app.setToggle('compare', false);
    this.pair.show(v === 'compare');
    if (v === 'levels') {
      // The scrubber shows the level's heat and its score.
      this.app.setToggle('heat', true);
      this.app.setToggle('quiver', true);
    }
    this.present.show(v === 'present');
    this.row.classList.toggle('teach-has-side', v === 'cross-section' || v === 'plots');
    this.app.setParam('view', v === 'map' ? null : v);
    if (prev !== v) this.changed(true);
  }

  /** Something the map shows changed: its layers and the canvases' sizes. */
  changed(refit = false) {
    if (refit) this.app.fit();
    else this.app.refresh();
  }

  // -- hooks of app.js ---------------------------------------------------------------------------

  /** The level the map shows: the scrubber's, or null (the run's). */
  pinnedLevel() {
    return this.levels.level();
  }

  /** The level on screen (the scrubber's or the run's). */
  level() {
    return this.pinnedLevel() ?? (this.eng.mode === 'forward' ? this.eng.forwardLevel() : this.eng.state().level);
  }

  layers(which, L, level) {
    return which === 'main' ? this.present.layers(L, level) : L;
  }

  layersKey() {
    return `${this.view}:${this.present.active ? this.present.overlay : ''}`;
  }

  /** After the engine's tick: every wasm call of the views this frame (before particle views). */
  tick(now) {
    if (this.view === 'map') return;
    this.levels.prepare(this.eng.main, `main${this.runId}`);
    this.pair.tick();
    this.section.tick(this.level());
    this.plots.tick(now);
  }

  frameFor(live) {
    return this.levels.frameFor(live, `main${this.runId}`);
  }

  preview(p) {
    return this.view === 'cross-section' ? null : p;
  }

  /** After the map is drawn: overlays on it, and the views' own canvases. */
  draw(now, preview) {
    if (this.view === 'map') return;
    const v = this.app.view;
    this.section.overlay(v.ctx, v.cell);
    this.pair.draw(preview);
    this.levels.update();
  }

  mapPointer(e) {
    if (this.view !== 'cross-section' || e.target !== this.app.view.canvas) return;
    e.stopPropagation();
    this.section.pointer(e, e.target);
  }

  /**
   * The canvases' size for this view (null: the page's own rule); sizes the views' canvases too.
   * `avail`: the stage's width, `maxH`: the height the map may take.
   */
  fit(avail, maxH) {
    const v = this.view;
    const narrow = avail < 620;
    let size = null;
    if (v === 'compare') {
      size = narrow ? Math.min(avail, maxH) : Math.min((avail - 12) / 2, maxH);
      this.pair.resize(size);
    } else if (v === 'cross-section' || v === 'plots') {
      size = narrow ? Math.min(avail, maxH) : Math.min(avail * 0.56, maxH, 620);
      const side = narrow ? avail : avail - size - 14;
      this.side.style.width = `${Math.floor(side)}px`;
      this.section.resize(side);
      this.plots.resize(side);
    } else if (v === 'present') {
      const wide = window.innerWidth > window.innerHeight * 1.1;
      size = wide ? Math.min(window.innerHeight * 0.92, window.innerWidth * 0.6) : Math.min(avail, window.innerHeight * 0.62);
    }
    if (v !== 'cross-section' && v !== 'plots') this.side.style.width = '';
    // A phone: the map, then the view's figures, each the width of the page.
    this.row.classList.toggle('teach-stack', narrow && ['compare', 'cross-section', 'plots'].includes(v));
    return size;
  }

  /** Keys of the views; true when taken. */
  key(e) {
    if (this.present.key(e)) return true;
    const t = e.target;
    // Other controls keep their own arrow keys (radio groups, selects, the other sliders).
    if (t && (t.tagName === 'SELECT' || (t.tagName === 'INPUT' && (t.type === 'radio' || (t.type === 'range' && t !== this.levels.slider))))) return false;
    if (this.levels.active && t !== this.levels.slider) {
      const k = e.key;
      if (k === 'ArrowRight' || k === 'ArrowDown') this.levels.step(1);
      else if (k === 'ArrowLeft' || k === 'ArrowUp') this.levels.step(-1);
      else if (k === 'Home' || k === 'End') this.levels.home(k === 'End');
      else if (k === 'Escape') this.levels.unpin();
      else return false;
      e.preventDefault();
      return true;
    }
    if (this.levels.active && e.key === 'Escape') {
      this.levels.unpin();
      return true;
    }
    if (e.key === 'p') {
      this.setView(this.view === 'present' ? 'map' : 'present');
      return true;
    }
    const n = Number(e.key);
    if (Number.isInteger(n) && n >= 1 && n <= VIEWS.length && e.key.length === 1) {
      this.setView(VIEWS[n - 1]);
      return true;
    }
    return false;
  }

  /** What each view shows (window.heatplan.state().teach). */
  state() {
    return {
      view: this.view,
      scrubber: this.levels.state(),
      crossSection: this.section.state(),
      compare: this.pair.state(),
      plots: this.plots.state(),
      present: this.present.state(),
    };
  }
}
