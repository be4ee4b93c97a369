// Two fields side by side: the page's run (field A, the page's field) on the map, a
// second run on the same map with field B beside it (a Planner of its own, stepped in lockstep
// with the page's run, same particles, seed and rule), their counts, and a map of the angle
// between the two score fields in every cell at the current level (the library's compare(), in a
// worker: a learned field costs a U-net pass per level), with its colour scale and summary.

import { LEVELS, goalLetter, particleViews, loadGaussianWeights } from './engine.js';
import { View, COLOURS } from './view.js';
import { runPairJob } from './teach-fields.js';

export const FIELD_LABELS = {
  exact: 'Exact heat kernel',
  'exact-neumann': 'Exact, Neumann score',
  learned: 'Learned U-net',
  gaussian: 'Plain Gaussian',
  'learned-gaussian': 'Gaussian-diffusion U-net',
};
const FIELD_WORDS = {
  exact: 'the exact heat kernel',
  'exact-neumann': 'the exact heat kernel with the Neumann score',
  learned: 'the learned U-net',
  gaussian: 'the plain Gaussian kernel',
  'learned-gaussian': 'the Gaussian-diffusion U-net',
};

// The angle scale, 0 (the fields agree) to 180 degrees (they point opposite ways).
const ANGLE_STOPS = [
  [0, [44, 123, 182]],
  [0.25, [171, 217, 233]],
  [0.5, [255, 255, 191]],
  [0.75, [253, 174, 97]],
  [1, [215, 25, 28]],
];
export const ANGLE_LUT = (() => {
  const lut = new Uint8ClampedArray(256 * 3);
  for (let i = 0; i < 256; i++) {
    const t = i / 255;
    let k = 0;
    while (k < ANGLE_STOPS.length - 2 && t > ANGLE_STOPS[k + 1][0]) k++;
    const [t0, c0] = ANGLE_STOPS[k];
    const [t1, c1] = ANGLE_STOPS[k + 1];
    const u = (t - t0) / (t1 - t0);
    for (let j = 0; j < 3; j++) lut[i * 3 + j] = c0[j] + u * (c1[j] - c0[j]);
  }
  return lut;
})();
/** RGB of an angle in degrees. */
export function angleColour(deg) {
  const k = Math.max(0, Math.min(255, Math.round((deg / 180) * 255))) * 3;
  return [ANGLE_LUT[k], ANGLE_LUT[k + 1], ANGLE_LUT[k + 2]];
}

const fmt = (n) => Number(n).toLocaleString('en-US');
const EMPTY = { pos: new Float32Array(0), status: new Uint8Array(0), goal: new Int8Array(0) };

export class Pair {
  constructor(teach, row, below) {
    this.t = teach;
    this.eng = teach.eng;
    this.kind = 'learned';
    this.planner = null;
    this.view = null;
    this.jobId = 0;
    this.installed = null; // {jobId, planVersion, field, map}
    this.errors = {}; // level -> {error, summary} of the installed job
    this.frame = EMPTY;
    this.counts = null;
    this.runId = 0;
    this.worker = null;
    this.inline = null;
    this.error = null;
    this.layersKey = '';
    this.errKey = '';

    // Field B's map, beside the page's map.
    this.fig = document.createElement('figure');
    this.fig.className = 'map-figure teach-b';
    this.fig.hidden = true;
    this.fig.innerHTML = `
      <canvas class="teach-b-canvas" width="512" height="512" role="img" aria-describedby="teach-b-counts"></canvas>
      <figcaption class="teach-b-caption"></figcaption>
      <p class="teach-counts" id="teach-b-counts" aria-live="off"></p>`;
    row.appendChild(this.fig);
    this.canvas = this.fig.querySelector('canvas');
    this.caption = this.fig.querySelector('figcaption');
    this.countsB = this.fig.querySelector('.teach-counts');
    // Field A's counts under the page's map.
    this.countsA = document.createElement('p');
    this.countsA.className = 'teach-counts teach-a-counts';
    this.countsA.hidden = true;
    (teach.app.mapBox || document.getElementById('map').parentElement).appendChild(this.countsA);

    // The angle map, its scale, the summary and the choice of the two fields.
    this.errFig = document.createElement('figure');
    this.errFig.className = 'teach-error';
    this.errFig.hidden = true;
    const options = (sel) => Object.entries(FIELD_LABELS).map(([k, v]) => `<option value="${k}"${k === sel ? ' selected' : ''}>${v}</option>`).join('');
    this.errFig.innerHTML = `
      <div class="teach-pick">
        <label>A <select class="teach-a" aria-label="Field A (the page's field)">${options('exact')}</select></label>
        <span>vs</span>
        <label>B <select class="teach-bsel" aria-label="Field B">${options(this.kind)}</select></label>
      </div>
      <div class="teach-error-body">
        <canvas class="teach-errmap" role="img" aria-describedby="teach-error-text"></canvas>
        <div class="teach-error-side">
          <p class="teach-error-title">Angle between the two score fields in each cell</p>
          <div class="teach-scale" aria-hidden="true"><div class="teach-scale-bar"></div>
            <div class="teach-scale-ticks"><span>0°</span><span>45°</span><span>90°</span><span>135°</span><span>180°</span></div>
            <div class="teach-scale-words"><span>same way</span><span>opposite</span></div>
          </div>
          <p class="teach-key"><span><i class="sw" style="background:${COLOURS.obstacle}"></i>obstacle</span><span><i class="sw" style="background:#9ca3af"></i>not compared (insulating rim, no score)</span></p>
          <p class="teach-summary" id="teach-error-text" aria-live="polite"></p>
        </div>
      </div>`;
    below.appendChild(this.errFig);
    this.errCanvas = this.errFig.querySelector('.teach-errmap');
    this.summaryEl = this.errFig.querySelector('.teach-summary');
    this.selA = this.errFig.querySelector('.teach-a');
    this.selB = this.errFig.querySelector('.teach-bsel');
    this.errFig.querySelector('.teach-scale-bar').style.background =
      `linear-gradient(to right, ${ANGLE_STOPS.map(([t, c]) => `rgb(${c.join(',')}) ${t * 100}%`).join(', ')})`;
    this.selA.addEventListener('change', () => this.t.app.setField(this.selA.value));
    this.selB.addEventListener('change', () => this.setKind(this.selB.value));
    this.errSmall = document.createElement('canvas');
  }

  get active() {
    return !this.fig.hidden;
  }

  show(on) {
    this.fig.hidden = !on;
    this.errFig.hidden = !on;
    this.countsA.hidden = !on;
    if (on) {
      if (!this.view) {
        this.view = new View(this.canvas);
        this.planner = new this.eng.w.Planner();
        // B defaults to the field the page does not run: the learned U-net against the exact
        // kernel, the exact kernel against any other.
        this.kind = this.eng.fieldKind === 'exact' ? (this.eng.hasLearned ? 'learned' : 'gaussian') : 'exact';
      }
      for (const sel of [this.selA, this.selB]) sel.querySelector('option[value=learned]').disabled = !this.eng.hasLearned;
      if (this.selB.value !== this.kind) this.selB.value = this.kind;
      this.request();
    }
  }

  /** Field B (A is the page's field: its select sets the page's). */
  setKind(kind) {
    if (!FIELD_LABELS[kind]) throw new Error(`field: unknown kind ${kind}`);
    this.kind = kind;
    this.selB.value = kind;
    this.request();
  }

  resize(size) {
    if (!this.view) return;
    this.view.resize(size);
    this.errSize = Math.max(160, Math.min(size, 360));
    this.layersKey = '';
    this.errKey = '';
  }

  // -- the worker --------------------------------------------------------------------------------

  post(job) {
    if (!this.worker && this.worker !== false) {
      try {
        this.worker = new Worker(new URL('./teach-worker.js', import.meta.url), { type: 'module' });
        this.worker.onmessage = (e) => this.message(e.data);
        this.worker.onerror = (e) => {
          e.preventDefault?.();
          this.worker = false;
          this.post(job);
        };
      } catch (_) {
        this.worker = false;
      }
    }
    if (this.worker) {
      this.worker.postMessage(job);
      return;
    }
    // The main thread: between frames, one level at a time.
    if (!this.inline) this.inline = new this.eng.w.Planner();
    setTimeout(() => runPairJob(this.inline, job, (m) => this.message(m), () => job.id === this.jobId).catch((e) => this.message({ id: job.id, kind: 'error', error: String(e.message || e) })), 0);
  }

  /** Ask for field B and the angle maps of the page's installed map (after each plan). */
  async request() {
    if (!this.active) return;
    const eng = this.eng;
    this.installed = null;
    this.errors = {};
    this.errKey = '';
    this.frame = EMPTY;
    this.counts = null;
    if (!eng.fields || !eng.goals.length) return;
    const id = ++this.jobId;
    const map = this.t.installedMap();
    const a = eng.fieldKind;
    const b = this.kind;
    const level = this.t.level();
    const levels = [level, ...Array.from({ length: LEVELS }, (_, i) => LEVELS - i).filter((l) => l !== level)];
    const job = { id, map, a, b, levels, planVersion: eng.planVersion };
    this.pending = job;
    if (a === 'learned-gaussian' || b === 'learned-gaussian') {
      try {
        job.weights = await loadGaussianWeights();
      } catch (e) {
        this.error = `learned-gaussian: ${e.message || e}`;
        return;
      }
      if (id !== this.jobId) return;
    }
    this.error = null;
    this.post({ id, map, a, b, levels, weights: job.weights });
  }

  message(m) {
    if (m.id !== this.jobId) return;
    const job = this.pending;
    if (m.kind === 'error') {
      this.error = m.error;
      return;
    }
    if (m.kind === 'field') {
      try {
        const p = this.planner;
        const g = job.map;
        p.set_map_sized(g.width, g.height, g.radius, g.mask, g.goals, g.startsKind, g.starts);
        p.set_field(job.b);
        p.import_field(m.field);
        this.installed = { ...job, field: m.field, gheat: m.gheat || null };
        this.reset();
      } catch (e) {
        this.error = String(e.message || e);
      }
      return;
    }
    if (m.kind === 'compare') {
      this.errors[m.level] = { error: m.error, summary: m.summary };
      this.errKey = '';
    }
  }

  // -- the run -------------------------------------------------------------------------------------

  /** The page's run was reset: B starts again with the same particles, seed and rule. */
  reset() {
    if (!this.installed || !this.planner) return;
    const eng = this.eng;
    try {
      eng.applyRecipe(this.planner);
      this.planner.reset(eng.particles, eng.seed);
      this.runId++;
      this.bDone = 0;
      this.error = null;
    } catch (e) {
      this.error = String(e.message || e);
    }
    this.layersKey = '';
  }

  /** Step B up to the page's run (wasm calls; B's particle views are made last). */
  tick() {
    if (!this.active || !this.installed) return;
    const eng = this.eng;
    const p = this.planner;
    if (!p.particle_count()) return;
    const aDone = eng.mode === 'plan' && eng.progress ? eng.progress.iterationsDone : this.bDone;
    if (aDone < this.bDone) this.reset();
    if (aDone > this.bDone) this.bDone += p.step(aDone - this.bDone);
    this.counts = p.counts();
    this.t.levels.prepare(p, `b${this.runId}`);
    this.frame = particleViews(p);
  }

  draw(preview) {
    if (!this.active || !this.view) return;
    const eng = this.eng;
    // A memory growth since the tick detaches the views: make them again.
    if (this.installed && this.frame.pos.length === 0 && this.planner.particle_count() > 0) this.frame = particleViews(this.planner);
    const level = this.t.level();
    const key = [this.installed && this.installed.id, eng.fieldVersion, level, this.t.app.checked('heat'), this.t.app.checked('quiver'), this.view.cell, eng.mapVersion].join(':');
    if (key !== this.layersKey) {
      this.layersKey = key;
      this.view.setLayers(this.layers(level));
    }
    const f = this.installed ? this.t.levels.frameFor(this.frame, `b${this.runId}`) : EMPTY;
    this.view.draw(f, preview);
    this.drawErrors(level);
    this.words();
  }

  layers(level) {
    const L = this.t.app.layersFor('main');
    const g = this.t.geometry();
    const i = level - 1;
    const gaussian = this.kind === 'gaussian' || this.kind === 'learned-gaussian';
    const f = this.eng.fields;
    const fresh = f && (f.cells === undefined || f.cells === g.cells);
    const heatAll = fresh && this.t.app.checked('heat') ? (gaussian ? this.installed && this.installed.gheat : f.heat) : null;
    L.heat = heatAll && heatAll.length >= (i + 1) * g.cells ? heatAll.subarray(i * g.cells, (i + 1) * g.cells) : null;
    L.gaussian = gaussian;
    const field = this.installed && this.installed.map.cells === g.cells && this.installed.field;
    L.score = field && this.t.app.checked('quiver') ? field.subarray(i * g.cells * 2, (i + 1) * g.cells * 2) : null;
    L.quiver = !!L.score;
    return L;
  }

  drawErrors(level) {
    const e = this.errors[level];
    const size = this.errSize || 240;
    const key = `${this.installed && this.installed.id}:${level}:${!!e}:${size}:${this.eng.mapVersion}`;
    if (key === this.errKey) return;
    this.errKey = key;
    const g = this.t.geometry();
    const W = g.width;
    const H = g.height;
    if (this.errSmall.width !== W || this.errSmall.height !== H) {
      this.errSmall.width = W;
      this.errSmall.height = H;
    }
    const img = new ImageData(W, H);
    const mask = this.installed ? this.installed.map.mask : this.eng.mask;
    for (let c = 0; c < W * H; c++) {
      let r = 156;
      let gr = 163;
      let b = 175; // not compared
      if (mask[c]) [r, gr, b] = [23, 24, 28];
      else if (e && Number.isFinite(e.error[c])) [r, gr, b] = angleColour(e.error[c]);
      else if (!e) [r, gr, b] = [236, 233, 225]; // not computed yet
      img.data[c * 4] = r;
      img.data[c * 4 + 1] = gr;
      img.data[c * 4 + 2] = b;
      img.data[c * 4 + 3] = 255;
    }
    this.errSmall.getContext('2d').putImageData(img, 0, 0);
    const dpr = window.devicePixelRatio || 1;
    const cell = Math.max(1, Math.floor((size * dpr) / Math.max(W, H)));
    const c = this.errCanvas;
    if (c.width !== cell * W || c.height !== cell * H) {
      c.width = cell * W;
      c.height = cell * H;
    }
    c.style.width = `${(cell * W) / dpr}px`;
    c.style.height = `${(cell * H) / dpr}px`;
    const ctx = c.getContext('2d');
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(this.errSmall, 0, 0, c.width, c.height);
    // The goals, as rings.
    ctx.lineWidth = Math.max(1.5, cell * 0.4);
    ctx.strokeStyle = '#111827';
    for (const [x, y] of this.eng.goals) {
      ctx.beginPath();
      ctx.arc(x * cell, y * cell, cell * 1.6, 0, Math.PI * 2);
      ctx.stroke();
    }
    this.drawnLevel = e ? level : null;
  }

  words() {
    const eng = this.eng;
    const a = eng.fieldKind;
    const level = this.t.level();
    this.caption.textContent = `B: particles follow ${FIELD_WORDS[this.kind]}`;
    if (this.selA.value !== a) this.selA.value = a;
    const countsText = (c) => {
      if (!c || !c.particles) return '';
      const goals = c.reachedPerGoal.map((v, k) => `${fmt(v)} at ${goalLetter(k)}`).join(', ');
      return `${goals}; ${fmt(c.moving)} moving, ${fmt(c.collided)} collided, ${fmt(c.stranded)} stranded (of ${fmt(c.particles)})`;
    };
    const ta = `A, ${FIELD_WORDS[a]}: ${countsText(eng.counts)}`;
    if (this.countsA.textContent !== ta) this.countsA.textContent = ta;
    const tb = this.error ? `B: ${this.error}` : this.installed ? `B, ${FIELD_WORDS[this.kind]}: ${countsText(this.counts)}` : eng.goals.length ? 'Computing field B…' : 'Add a goal to plan.';
    if (this.countsB.textContent !== tb) this.countsB.textContent = tb;
    const e = this.errors[level];
    const ts = e
      ? `Level ${level}: over ${fmt(e.summary.cells)} free cells the two fields differ by ${e.summary.mean.toFixed(1)}° on average (median ${e.summary.median.toFixed(1)}°); they agree within 30° in ${Math.round(100 * e.summary.within30)}% of the cells.`
      : this.error ? '' : `Level ${level}: comparing the two fields…`;
    if (this.summaryEl.textContent !== ts) this.summaryEl.textContent = ts;
  }

  state() {
    const level = this.t.level();
    const e = this.errors[level];
    return {
      active: this.active,
      a: this.eng.fieldKind,
      b: this.kind,
      level,
      ready: !!this.installed,
      summary: e ? e.summary : null,
      levelsCompared: Object.keys(this.errors).map(Number).sort((x, y) => x - y),
      drawnLevel: this.drawnLevel ?? null,
      counts: this.counts,
      iterationsB: this.bDone ?? 0,
      error: this.error,
    };
  }
}
