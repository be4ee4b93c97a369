// The page's engine: holds the map the user edits, asks the wasm library (in a worker when
// possible) for the heat kernel and the score fields, runs the particles in the wasm sampler and
// reports the state. No part of the method is computed here: JavaScript only moves data.

import init, * as wasm from '../pkg/heatplan.js';
import { computePlan, computeHeat, clock } from './fields.js';

const WASM_URL = new URL('../pkg/heatplan_bg.wasm', import.meta.url);
// The Gaussian-diffusion baseline's U-net is not embedded in the wasm (it would add 1 MB for
// everyone): fetched the first time that field is chosen.
const GAUSSIAN_WEIGHTS_URL = new URL('../pkg/gaussian.bpk', import.meta.url);
let gaussianWeights = null;

/** The baseline's weights, fetched once per page. */
export function loadGaussianWeights() {
  if (!gaussianWeights) {
    gaussianWeights = fetch(GAUSSIAN_WEIGHTS_URL).then((r) => {
      if (!r.ok) throw new Error(`gaussian.bpk: HTTP ${r.status}`);
      return r.arrayBuffer();
    }).then((b) => new Uint8Array(b));
    gaussianWeights.catch(() => (gaussianWeights = null)); // a later choice retries
  }
  return gaussianWeights;
}
let wasmReady = null;
let memory = null;
let wasmModule = null; // the compiled module, handed to the field workers

/** Compile the module (streaming when the server sends it as application/wasm). */
async function compileWasm(url) {
  if (typeof WebAssembly.compileStreaming === 'function') {
    try {
      return await WebAssembly.compileStreaming(fetch(url));
    } catch (_) {
      // Another MIME type (or no streaming): compile the bytes.
    }
  }
  const res = await fetch(url);
  if (!res.ok) throw new Error(`failed to fetch Wasm: ${res.status} ${res.statusText} fetching '${res.url}'`);
  return WebAssembly.compile(await res.arrayBuffer());
}

// Limits and sizes, read from the wasm library when it loads (live bindings: importers see the
// values once loadWasm() has resolved; nothing here restates a number of the library).
export let LIMITS = null;
export let SIZE = 0;
export let CELLS = 0;
export let LEVELS = 0;
export let MAX_GOALS = 0;
export let TRAINED_MAX_GOALS = 0;
export let MAX_PARTICLES = 0;
export let MAX_RADIUS = 0;
export let MIN_SIDE = 0;
export let MAX_SIDE = 0;
/** Particle state bytes (the library's ParticleKind). */
export let STATUS = null;

/** Load the wasm module once per page (idempotent). */
export function loadWasm() {
  if (!wasmReady) {
    wasmReady = compileWasm(WASM_URL).then((module) => {
      wasmModule = module;
      return init({ module_or_path: module });
    }).then((exports) => {
      memory = exports.memory;
      LIMITS = wasm.limits();
      ({ size: SIZE, cells: CELLS, levels: LEVELS, maxGoals: MAX_GOALS, trainedMaxGoals: TRAINED_MAX_GOALS, maxParticles: MAX_PARTICLES, maxRadius: MAX_RADIUS, minSide: MIN_SIDE, maxSide: MAX_SIDE } = LIMITS);
      const K = wasm.ParticleKind;
      STATUS = { MOVING: K.Moving, REACHED: K.Reached, COLLIDED: K.Collided, STRANDED: K.Stranded };
      return wasm;
    });
  }
  return wasmReady;
}

/** The letter of goal k (A, B, ...). */
export function goalLetter(k) {
  return String.fromCharCode(65 + k);
}

/** The next seed of a looped run: u64 arithmetic on decimal strings (exact beyond 2^53). */
export function nextSeed(seed) {
  return ((BigInt(seed) + 1n) % (1n << 64n)).toString();
}

/** Zero-copy views of a planner's particles (fresh each frame: memory may grow). */
export function particleViews(p) {
  const n = p.particle_count();
  if (!n || !memory) return { pos: new Float32Array(0), status: new Uint8Array(0), goal: new Int8Array(0) };
  const buf = memory.buffer;
  return {
    pos: new Float32Array(buf, p.positions_ptr(), 2 * n),
    status: new Uint8Array(buf, p.states_ptr(), n),
    goal: new Int8Array(buf, p.reached_goals_ptr(), n),
  };
}

export const MIN_PARTICLES = 100; // the page's slider floor (a choice of the page, not a limit)

function errorMessage(e) {
  if (e && typeof e === 'object' && 'message' in e) return String(e.message);
  return String(e);
}

/**
 * Computes fields for a map snapshot: in a module worker when the browser allows it (the page
 * keeps drawing while the heat kernel or the U-net runs), on the main thread otherwise.
 */
class FieldService {
  constructor(onPlan, onHeat, onNotes = () => {}) {
    this.onPlan = onPlan;
    this.onHeat = onHeat;
    this.onNotes = onNotes;
    this.notesBusy = null; // validation notes of a large map, in their own worker (coalesced too)
    this.notesQueued = null;
    this.busy = null; // job whose plan is being computed
    this.heating = null; // job whose plan is in and whose heat (for the overlay) is still coming
    this.queued = null; // latest job waiting (older waiting jobs are dropped: coalescing)
    this.inline = null;
    this.workers = {}; // 'fast' (exact, Gaussian), 'learned' and 'notes' (validation of large maps)
    this.spares = {}; // per worker kind ('fast', 'learned'): {worker, ready} (see askSpare)
    this.superseded = 0; // plans dropped midway for a newer edit's (their worker ended)
    this.mode = 'inline';
    this.warm = null; // learned warm-up: null, 'running', {ms} or {error}
    if (this.spawn('fast')) this.mode = 'worker';
  }

  /** A field worker, or null when the browser refuses (e.g. a cross-origin embed). */
  newWorker() {
    try {
      const w = new Worker(new URL('./worker.js', import.meta.url), { type: 'module' });
      try {
        if (wasmModule) w.postMessage({ module: wasmModule });
      } catch (_) {
        // A browser that cannot send a compiled module: the worker loads the wasm itself.
      }
      w.onmessage = (e) => {
        const d = e.data;
        if (d.ready) {
          const spare = Object.values(this.spares).find((sp) => sp.worker === w);
          if (spare) spare.ready = true;
        } else if (d.warm) this.warm = d;
        else if (d.notesFor) this.notesDone(d);
        else this.message(d);
      };
      w.onerror = (e) => {
        // A module worker that fails to start: fall back to the main thread.
        e.preventDefault?.();
        for (const other of [...Object.values(this.workers), ...Object.values(this.spares).map((sp) => sp.worker)]) if (other !== w) other.terminate();
        this.workers = {};
        this.spares = {};
        this.mode = 'inline';
        const job = this.busy;
        this.busy = null;
        if (job) this.request(job);
      };
      return w;
    } catch (_) {
      return null;
    }
  }

  /** Start a worker; false when the browser refuses. */
  spawn(name) {
    if (this.workers[name]) return true;
    if (this.mode === 'inline' && name !== 'fast') return false;
    const w = this.newWorker();
    if (!w) return false;
    this.workers[name] = w;
    return true;
  }

  /** The worker kind of a field's plan. */
  static kindOf(field) {
    return field === 'learned' || field === 'learned-gaussian' ? 'learned' : 'fast';
  }

  /**
   * Start a spare worker of `kind` ('fast': exact and Gaussian fields, 'learned': the U-nets,
   * with the embedded one loaded) once a plan of that kind is in. The wasm cannot be stopped
   * midway, so a newer edit that comes while a plan is computed hands its job to the spare and
   * ends the worker of the plan nobody wants any more, instead of waiting for it (half a plan
   * on average: on a 256 x 256 map, 50-150 ms). The spare loads in its own thread with the
   * page's compiled module (a few ms of work); the next one starts when the next plan is in, so
   * a long drag still gets its plans one after the other.
   */
  askSpare(kind) {
    if (this.spares[kind] || this.mode !== 'worker' || !this.workers[kind]) return;
    const w = this.newWorker();
    if (!w) return;
    this.spares[kind] = { worker: w, ready: false };
    w.postMessage({ ping: true, learned: kind === 'learned' });
  }

  /** Hand `job` to the ready spare and end the worker computing the plan in flight (see askSpare). */
  supersede(job) {
    const kind = FieldService.kindOf(this.busy.field);
    const spare = this.spares[kind];
    if (!spare || !spare.ready || FieldService.kindOf(job.field) !== kind || this.workerFor(job.field) !== this.workers[kind]) return false;
    this.workers[kind].terminate();
    this.workers[kind] = spare.worker;
    delete this.spares[kind];
    this.busy = null;
    this.queued = null;
    // An exact or Gaussian plan's heat came from the ended worker too: the overlay keeps the
    // last one. (A learned plan's heat comes from the 'fast' worker: it is dropped on arrival.)
    if (kind === 'fast') this.heating = null;
    this.superseded++;
    this.request(job);
    return true;
  }

  /** Load the U-net and let the engine optimise it, in its own worker, before it is needed. */
  prewarm() {
    if (this.warm || this.mode !== 'worker' || !this.spawn('learned')) return;
    this.warm = 'running';
    this.workers.learned.postMessage({ warm: 3 });
  }

  workerFor(field) {
    if (this.mode !== 'worker') return null;
    if ((field === 'learned' || field === 'learned-gaussian') && this.spawn('learned')) return this.workers.learned;
    return this.workers.fast;
  }

  request(job) {
    if (this.busy) {
      if (!this.busy.planned && this.supersede(job)) return;
      this.queued = job;
      return;
    }
    this.busy = job;
    job.marks.posted = clock();
    const worker = this.workerFor(job.field);
    if (worker) {
      // Each message gets its own copies of the arrays and hands them over (no second copy).
      const post = (w, phase) => {
        const m = {
          id: job.id, field: job.field, startsKind: job.startsKind, phase, weights: job.weights,
          width: job.width, height: job.height, radius: job.radius, compare: job.compare,
          mask: job.mask.slice(), goals: job.goals.slice(), starts: job.starts.slice(),
        };
        w.postMessage(m, [m.mask.buffer, m.goals.buffer, m.starts.buffer]);
      };
      if (worker !== this.workers.fast) {
        // Learned: the U-net in its worker, the heat kernel (overlay) in the other, in parallel.
        post(worker, 'plan');
        post(this.workers.fast, 'heat');
      } else post(worker, 'both');
    } else {
      // Let the current frame finish first; the heat follows in a later task.
      setTimeout(() => {
        const plan = this.inlineCall(computePlan, job);
        this.message(plan);
        if (!plan.error && !plan.heat) setTimeout(() => this.message(this.inlineCall(computeHeat, job)), 0);
      }, 0);
    }
  }

  /** Is a plan being computed or waiting? (The notes wait for it: they would share the cores.) */
  planning() {
    return this.busy !== null || this.queued !== null;
  }

  /**
   * The library's warnings about a map (goals near walls, unreachable goals, the start region):
   * on a large map they take a large part of a second, so they are computed in a worker of
   * their own and come back later (`onNotes`), never in the way of a stroke or a re-plan.
   */
  notes(job) {
    // Notes in flight are of a map that has changed since: their worker ends (it would share
    // the cores with the new plan), and a new one starts after the plan.
    if (this.notesBusy && this.workers.notes) {
      this.workers.notes.terminate();
      delete this.workers.notes;
      this.notesBusy = null;
    }
    this.notesQueued = job;
    // After the plan this edit asks for (requested right after the notes): the notes are not
    // needed to start the run, and their worker would take a core from the field's.
    queueMicrotask(() => this.flushNotes());
  }

  flushNotes() {
    if (this.notesBusy || !this.notesQueued || this.planning()) return;
    const job = this.notesQueued;
    this.notesQueued = null;
    this.notesBusy = job;
    const msg = {
      notes: true, id: job.id, width: job.width, height: job.height, radius: job.radius, startsKind: job.startsKind,
      mask: job.mask.slice(), goals: job.goals.slice(), starts: job.starts.slice(),
    };
    if (this.mode === 'worker' && this.spawn('notes')) this.workers.notes.postMessage(msg);
    else {
      setTimeout(() => {
        let res;
        try {
          if (!this.inline) this.inline = new wasm.Planner();
          this.inline.set_map_sized(msg.width, msg.height, msg.radius, msg.mask, msg.goals, msg.startsKind, msg.starts);
          res = { notesFor: msg.id, warnings: Array.from(this.inline.warnings()) };
        } catch (e) {
          res = { notesFor: msg.id, warnings: [errorMessage(e)] };
        }
        this.notesDone(res);
      }, 0);
    }
  }

  notesDone(res) {
    this.notesBusy = null;
    this.onNotes(res);
    this.flushNotes();
  }

  inlineCall(fn, job) {
    try {
      if (!this.inline) this.inline = new wasm.Planner();
      return fn(this.inline, job);
    } catch (e) {
      return { id: job.id, error: errorMessage(e) };
    }
  }

  /**
   * A worker's answer: a job's plan, or its heat (for the overlay), which may come before the
   * plan (learned fields: parallel workers) or after it. Once the plan is in, the next job
   * waiting is sent at once (before this plan is installed: the workers compute it meanwhile);
   * a worker answers its messages in order, so the heat still comes.
   */
  message(res) {
    if (res.marks) res.marks.got = clock();
    if (res.heatOnly) {
      const job = [this.busy, this.heating].find((j) => j && j.id === res.id);
      if (!job) return;
      job.heated = res;
      if (job.planned) {
        this.heating = null;
        this.onHeat(job, res);
      }
      return;
    }
    const job = this.busy;
    if (!job || res.id !== job.id) return;
    job.planned = true;
    this.busy = null;
    if (res.heat) job.heated = res;
    this.heating = res.error || job.heated ? null : job;
    const next = this.queued;
    this.queued = null;
    if (next) this.request(next);
    this.onPlan(job, res);
    if (!res.heat && job.heated) this.onHeat(job, job.heated);
    this.flushNotes();
    if (!res.error) this.askSpare(FieldService.kindOf(job.field));
  }
}

export class Engine extends EventTarget {
  constructor(opts = {}) {
    super();
    this.particles = clampParticles(opts.particles ?? 3000);
    this.fieldKind = opts.field ?? 'exact';
    this.rule = opts.rule ?? 'reject';
    this.clipPerAxis = false; // the drift clipped per axis (mazes) instead of in length
    this.speed = opts.speed ?? 4; // Langevin iterations per frame
    this.seed = '1'; // u64 as a decimal string
    this.name = 'untitled';
    this.mask = null; // set by init(), once the size is known: one byte per cell, row-major
    this.geom = null; // the library's geometry() of the map: {width, height, cells, radius, scale, successRadius, fieldLen, levelTable}
    this.radius = null; // robot radius in cells (null until init: the library's default)
    this.resampling = null; // {factor, freeClosed} of the installed learned field on a map of another size
    this.importReport = null; // the report of the last map file import
    this.goals = []; // [[x, y], ...] px
    this.starts = null; // null = anywhere, {rect:[x,y,w,h]} or {points:[[x,y],...]}
    this.running = false;
    this.autoRestart = false; // loop the run (the landing preset)
    this.compare = false;
    this.mode = 'plan'; // 'plan' | 'forward'
    this.fields = null; // {heat, gheat, field, gfield} of the installed plan
    this.fieldVersion = 0;
    this.mapVersion = 0;
    this.planVersion = 0;
    this.reqId = 0;
    this.installedId = 0;
    this.pendingSince = null;
    this.replans = []; // {ms, field, computeMs}
    this.error = null;
    this.warnings = [];
    this.frame = { pos: new Float32Array(0), status: new Uint8Array(0), goal: new Int8Array(0) };
    this.cmpFrame = { pos: new Float32Array(0), status: new Uint8Array(0), goal: new Int8Array(0) };
    this.counts = null;
    this.forwardFrame = 0;
    this.holdUntil = 0;
    this.userPaused = false;
    this.autoplayNext = false;
    this.holdMs = 2500; // pause between looped runs of the landing preset
  }

  async init() {
    this.w = await loadWasm();
    this.main = new this.w.Planner();
    this.cmp = new this.w.Planner();
    this.probe = new this.w.Planner();
    this.geom = this.probe.geometry(); // the library's default map (its size and radius)
    this.radius = this.geom.radius;
    this.defaultRadius = this.geom.radius; // the paper's robot (the library's default)
    this.mask = new Uint8Array(this.geom.cells);
    this.particles = clampParticles(this.particles);
    this.hasLearned = this.main.has_learned();
    this.svc = new FieldService((job, res) => this.install(job, res), (job, res) => this.installHeat(job, res), (res) => this.installNotes(res));
    return this;
  }

  emit(type, detail) {
    this.dispatchEvent(new CustomEvent(type, { detail }));
  }

  // -- scenario ------------------------------------------------------------------------------

  /**
   * Load a scenario JSON (string or object). Throws an Error with the validation message and
   * leaves the current map untouched when it is invalid.
   */
  loadScenario(json, { keepParticles = false } = {}) {
    // A string or a file's bytes go to the library as they are (it reports BOMs, UTF-8 and JSON).
    const text = typeof json === 'string' || json instanceof Uint8Array ? json : JSON.stringify(json);
    const warnings = this.probe.load_scenario(text); // throws with the message
    this.adoptProbe({ keepParticles });
    this.importReport = null;
    this.warnings = Array.from(warnings);
    this.mapChanged('load');
    return this.warnings;
  }

  /** Take the probe's scene (just loaded or imported) as the page's map. */
  adoptProbe({ keepParticles = false, keepSettings = false } = {}) {
    this.geom = this.probe.geometry();
    this.radius = this.geom.radius;
    this.mask = this.probe.obstacles();
    const info = this.probe.scenario(); // {name, particles, seed (string), goals, starts}
    this.goals = info.goals;
    this.starts = info.starts === 'anywhere' ? null : info.starts;
    if (keepSettings) return;
    this.name = info.name;
    if (!keepParticles) this.particles = clampParticles(info.particles);
    this.seed = info.seed;
  }

  /**
   * Import map files (Moving AI .map, ROS .yaml + .pgm/.png, PNG/JPEG/PGM pictures) through the
   * library's importer: `files` [{name, bytes: Uint8Array}], `options` {size, pool, unknown,
   * radius, ...} as the library takes them. Returns the library's report; throws its message
   * and keeps the current map on a bad file.
   */
  importMap(files, options = {}) {
    if (typeof this.probe.import_map !== 'function') throw new Error('this build of the library cannot import map files (no import_map)');
    const report = this.probe.import_map(files, options); // throws with the message
    this.adoptProbe({ keepSettings: true });
    const base = files.length ? files[0].name.replace(/^.*[\\/]/, '').replace(/\.[^.]*$/, '') : 'imported';
    this.name = (report && report.name) || base || 'imported';
    this.importReport = report;
    this.importName = files.map((f) => f.name).join(' + ');
    this.warnings = [];
    this.mapChanged('load');
    this.importVersion = this.mapVersion;
    return report;
  }

  /** An empty `width` x `height` map (the library checks the size; throws and keeps the map). */
  newMap(width, height, goals = []) {
    const mask = new Uint8Array(width * height);
    this.probe.set_map_sized(width, height, this.radius, mask, Float32Array.from(goals.flat()), 'anywhere', new Float32Array(0));
    this.geom = this.probe.geometry();
    this.mask = mask;
    this.goals = goals;
    this.starts = null;
    this.name = `empty-${width}x${height}`;
    this.importReport = null;
    this.mapChanged('new');
  }

  /** The robot radius in cells (the library checks it: throws and keeps the radius). */
  setRadius(r) {
    r = Number(r);
    if (r === this.radius) return;
    const [kind, starts] = this.startsArgs();
    this.probe.set_map_sized(this.geom.width, this.geom.height, r, this.mask, this.goalsArray(), kind, starts);
    this.radius = r;
    this.mapChanged('radius');
  }

  /** The current map as scenario JSON (compact for the URL, pretty for export). */
  scenarioJSON(pretty = false) {
    this.syncProbe();
    return this.probe.scenario_json(this.name || 'untitled', this.particles, this.seed, pretty);
  }

  startsArgs() {
    if (!this.starts) return ['anywhere', new Float32Array(0)];
    if (this.starts.rect) return ['rect', Float32Array.from(this.starts.rect)];
    return ['points', Float32Array.from(this.starts.points.flat())];
  }

  goalsArray() {
    return Float32Array.from(this.goals.flat());
  }

  syncProbe() {
    const [kind, starts] = this.startsArgs();
    const g = this.geom;
    this.probe.set_map_sized(g.width, g.height, this.radius, this.mask, this.goalsArray(), kind, starts);
    this.geom = this.probe.geometry();
  }

  /**
   * Insulators and goal states of the current (edited) map (after syncProbe), from the library; its warnings at
   * once on a map of the paper's size or smaller, from the notes worker on a larger one or when
   * they were slow to check (the last ones are kept until they arrive).
   */
  mapInfo() {
    let warnings = this.info ? this.info.warnings : [];
    if (this.geom.cells <= LIMITS.cells && !this.notesSlow) {
      const t0 = performance.now();
      try {
        warnings = Array.from(this.probe.warnings());
      } catch (e) {
        warnings = [errorMessage(e)];
      }
      // A start region over a long thin corridor makes the check slow even on a small map:
      // from then on this map's notes come from the worker too.
      if (performance.now() - t0 > 20) this.notesSlow = true;
    } else {
      const [startsKind, starts] = this.startsArgs();
      this.svc.notes({
        id: this.mapVersion, width: this.geom.width, height: this.geom.height, radius: this.radius,
        startsKind, starts, mask: this.mask, goals: this.goalsArray(),
      });
    }
    return { insulators: this.probe.insulators(), goalStates: this.probe.goal_states(), warnings };
  }

  installNotes(res) {
    if (!this.info || res.notesFor !== this.mapVersion) return; // a newer edit asks again
    this.info.warnings = res.warnings;
    this.emit('notes');
  }

  /** Call after any edit of mask / goals / starts: re-plans (coalesced). */
  mapChanged(reason = 'edit') {
    this.editedAt = clock();
    this.mapVersion++;
    // A new map (loaded, imported, another size): the last run's particles belong to the old
    // one, so they go until the new plan is in (the status line says the fields are computed).
    const resized = this.planned && (this.planned.width !== this.geom.width || this.planned.height !== this.geom.height);
    if (reason === 'load' || reason === 'new') this.notesSlow = false;
    if (this.main && (reason === 'load' || reason === 'new' || resized)) {
      this.main.clear_run();
      this.cmp.clear_run();
      this.readFrame();
    }
    try {
      this.syncProbe(); // the library's check of the edited map (throws with its message)
      this.error = null;
    } catch (e) {
      this.error = errorMessage(e);
      this.emit('error', this.error);
      return;
    }
    // The plan first: the worker computes it while the page looks at the map (its insulators,
    // goal states and notes) and redraws it.
    this.requestPlan();
    try {
      this.info = this.mapInfo();
    } catch (e) {
      this.error = errorMessage(e);
      this.emit('error', this.error);
      return;
    }
    this.emit('map', { reason });
    this.lastJob.marks.redrawn = clock();
  }

  requestPlan() {
    const [startsKind, starts] = this.startsArgs();
    const t0 = performance.now();
    if (this.pendingSince === null) this.pendingSince = t0;
    const job = {
      id: ++this.reqId, t0, marks: { edit: this.editedAt ?? clock(), request: clock() }, field: this.fieldKind, startsKind, starts,
      width: this.geom.width, height: this.geom.height, radius: this.radius, compare: this.compare,
      mask: this.mask.slice(), goals: this.goalsArray(), mapVersion: this.mapVersion,
    };
    this.editedAt = null;
    this.lastJob = job;
    if (job.field !== 'learned-gaussian') this.svc.request(job);
    else {
      // The baseline's weights travel with the job (the worker loads them once).
      loadGaussianWeights().then((w) => {
        if (job.id !== this.reqId) return; // a newer request took over
        job.weights = w;
        this.svc.request(job);
      }, (e) => {
        this.error = `learned-gaussian: ${errorMessage(e)}`;
        this.pendingSince = null;
        this.emit('error', this.error);
      });
    }
    this.emit('planning');
  }

  install(job, res) {
    if (res.id <= this.installedId) return;
    if (res.error) {
      this.error = res.error;
      this.pendingSince = null;
      this.emit('error', res.error);
      return;
    }
    const marks = { ...job.marks, ...res.marks, install: clock() };
    try {
      this.main.set_map_sized(job.width, job.height, job.radius, job.mask, job.goals, job.startsKind, job.starts);
      marks.mainMap = clock();
      this.main.set_field(job.field);
      this.main.import_field(res.field);
      marks.mainImport = clock();
      this.cmp.set_map_sized(job.width, job.height, job.radius, job.mask, job.goals, job.startsKind, job.starts);
      this.cmp.set_field('gaussian');
      if (res.gfield) this.cmp.import_field(res.gfield);
      else this.cmp.clear_run();
      this.applyRecipe(this.main);
      this.applyRecipe(this.cmp);
      marks.cmp = clock();
    } catch (e) {
      this.error = errorMessage(e);
      this.emit('error', this.error);
      return;
    }
    this.installedId = res.id;
    this.resampling = res.resampling ?? null;
    this.planned = { width: job.width, height: job.height, cells: job.width * job.height, compare: !!res.gfield };
    // Until this map's heat arrives (learned and Gaussian fields), the overlay keeps the last one.
    const old = this.fields;
    this.fields = {
      heat: res.heat || (old && old.heatFor && old.cells === job.width * job.height ? old.heat : null),
      gheat: res.gheat || (old && old.heatFor && old.cells === job.width * job.height ? old.gheat : null),
      cells: job.width * job.height,
      field: res.field, gfield: res.gfield, kind: job.field, heatFor: res.heat ? res.id : old && old.heatFor,
    };
    this.fieldVersion++;
    const now = performance.now();
    const latency = now - job.t0;
    if (this.hasLearned && !this.svc.warm) {
      // Warm the U-net up while the page is idle, so that choosing it re-plans at once.
      if (window.requestIdleCallback) window.requestIdleCallback(() => this.svc.prewarm(), { timeout: 3000 });
      else setTimeout(() => this.svc.prewarm(), 1000);
    }
    this.replans.push({ ms: latency, sinceFirstEdit: now - (this.pendingSince ?? job.t0), field: job.field, computeMs: res.ms, mode: this.svc.mode });
    if (this.replans.length > 200) this.replans.shift();
    if (job.id === this.reqId) this.pendingSince = null;
    this.error = null;
    // A new plan plays unless the user paused (or autoplay is off for the first plan).
    const play = this.autoplayNext || (this.planVersion === 0 ? this.running : !this.userPaused);
    if (this.autoplayNext) this.userPaused = false;
    this.autoplayNext = false;
    marks.reset = clock();
    this.resetRun();
    marks.end = clock();
    this.replans[this.replans.length - 1].phases = phases(marks);
    this.running = play && !this.error;
    this.planVersion++;
    this.emit('plan', { latency, computeMs: res.ms });
  }

  installHeat(job, res) {
    if (!this.fields || res.id !== this.installedId) return;
    this.fields.heat = res.heat;
    this.fields.gheat = res.gheat || null;
    this.fields.heatFor = res.id;
    this.fieldVersion++;
    this.emit('heat');
  }

  // -- run -----------------------------------------------------------------------------------

  resetRun() {
    if (!this.fields) return false;
    this.error = null;
    if (!this.goals.length) {
      // Nothing to plan for: no particles until a goal is added (the status line says so).
      this.main.clear_run();
      this.cmp.clear_run();
      this.running = false;
      this.readFrame();
      this.emit('reset');
      return false;
    }
    try {
      this.applyRecipe(this.main);
      this.main.reset(this.particles, this.seed);
      if (this.compare && this.planned && this.planned.compare) {
        this.applyRecipe(this.cmp);
        this.cmp.reset(this.particles, this.seed);
      } else this.cmp.clear_run();
    } catch (e) {
      this.error = errorMessage(e);
      this.running = false;
      this.emit('error', this.error);
      this.readFrame();
      return false;
    }
    this.forwardFrame = 0;
    if (this.mode === 'forward') this.forwardReset();
    this.readFrame();
    this.emit('reset');
    return true;
  }

  forwardReset() {
    try {
      this.main.forward_reset(this.particles, this.seed, true);
      if (this.compare && this.planned && this.planned.compare) {
        this.cmp.forward_reset(this.particles, this.seed, false);
        this.cmpSources = this.cmp.forward_sources();
      }
      // The presentation's walk through walls (js/present.js): no insulators.
      if (this.forwardInsulated === false) this.main.forward_reset(this.particles, this.seed, false);
      this.forwardFrame = 0;
      this.fwdSources = this.main.forward_sources();
      this.fwdError = null;
    } catch (e) {
      this.fwdError = errorMessage(e);
    }
  }

  setMode(mode) {
    this.mode = mode;
    if (mode === 'forward') this.forwardReset();
    this.readFrame();
    this.emit('mode');
  }

  /** Re-make the particle views if a memory growth detached them (call before drawing). */
  ensureFrame() {
    if (this.mode === 'plan' && this.frame.pos.length === 0 && this.main.particle_count() > 0) this.readFrame();
    else if (this.compare && this.cmpFrame && this.cmpFrame.pos.length === 0 && this.cmp.particle_count() > 0) this.readFrame();
  }

  readFrame() {
    const m = this.main;
    if (this.mode === 'forward') {
      const pos = m.forward_positions();
      if (!this.fwdSources || this.fwdSources.length * 2 !== pos.length) this.fwdSources = m.forward_sources();
      this.frame = { pos, status: null, goal: this.fwdSources, forward: true };
      if (this.compare) {
        const cpos = this.cmp.forward_positions();
        if (!this.cmpSources || this.cmpSources.length * 2 !== cpos.length) this.cmpSources = this.cmp.forward_sources();
        this.cmpFrame = { pos: cpos, status: null, goal: this.cmpSources, forward: true };
      } else this.cmpFrame = null;
      return;
    }
    // Calls that allocate come first: views are made last, so that no memory growth detaches them.
    this.counts = m.particle_count() ? m.counts() : null;
    this.progress = m.progress();
    this.reachable = this.counts ? this.counts.reachablePerGoal : [];
    const cmp = this.compare && this.cmp.particle_count() > 0;
    this.cmpCounts = cmp ? this.cmp.counts() : null;
    this.frame = particleViews(m);
    if (cmp) {
      this.cmpFrame = particleViews(this.cmp);
    } else {
      this.cmpFrame = null;
      this.cmpCounts = null;
    }
  }

  play() {
    if (this.mode === 'plan' && this.main.done()) this.resetRun();
    this.userPaused = false;
    this.running = true;
    this.emit('run');
  }
  pause() {
    this.userPaused = true;
    this.running = false;
    this.emit('run');
  }
  toggle() {
    this.running ? this.pause() : this.play();
  }
  stepOnce() {
    this.userPaused = true;
    this.running = false;
    this.advance(1);
    this.emit('run');
  }

  /** Forward process: heat time grows so that sigma grows linearly over FORWARD_FRAMES. */
  forwardStepsAt(frame) {
    const sigma = this.levelTable()[LEVELS - 1].sigma * Math.min(1, frame / FORWARD_FRAMES);
    return Math.round(2 * sigma * sigma);
  }

  forwardLevel() {
    const steps = this.main.forward_steps();
    let lv = 1;
    const table = this.levelTable();
    for (let l = 1; l <= LEVELS; l++) if (steps >= table[l - 1].explicitSteps) lv = l;
    return lv;
  }

  /** Heat time, sigma and explicit steps per level of the current map (the library's). */
  levelTable() {
    return (this.geom || LIMITS).levelTable;
  }

  advance(iters) {
    if (this.mode === 'forward') {
      this.forwardFrame += iters;
      const steps = this.forwardStepsAt(this.forwardFrame);
      try {
        this.main.forward_advance_to(steps);
        if (this.compare && this.planned && this.planned.compare) this.cmp.forward_advance_to(steps);
      } catch (e) {
        this.fwdError = errorMessage(e);
      }
      this.readFrame();
      return;
    }
    if (!this.main.particle_count()) return;
    this.main.step(iters);
    if (this.compare && this.cmp.particle_count()) this.cmp.step(iters);
    this.readFrame();
  }

  /** Called once per animation frame. */
  tick(now) {
    if (!this.running) return false;
    if (this.mode === 'forward') {
      if (this.forwardFrame >= FORWARD_FRAMES + FORWARD_HOLD) this.forwardReset();
      else this.advance(1);
      return true;
    }
    if (!this.main.particle_count()) return false;
    if (this.main.done()) {
      if (this.autoRestart) {
        if (!this.holdUntil) this.holdUntil = now + this.holdMs;
        if (now >= this.holdUntil) {
          this.holdUntil = 0;
          this.seed = nextSeed(this.seed);
          this.resetRun();
        }
        return true;
      }
      this.running = false;
      this.emit('done');
      this.emit('run');
      return false;
    }
    this.advance(this.speed);
    if (this.main.done()) this.emit('done');
    return true;
  }

  setField(kind) {
    if (kind === this.fieldKind) return;
    this.main.set_field(kind); // throws on unknown kinds
    this.fieldKind = kind;
    if (this.mapVersion > 0) this.requestPlan();
  }

  setRule(rule) {
    this.main.set_rule(rule); // throws on unknown rules
    this.rule = rule;
    this.resetRun();
  }

  /** Clip the drift per axis (true) or in length (false) from the next run on. */
  setClipPerAxis(on) {
    this.clipPerAxis = Boolean(on);
    this.resetRun();
  }

  /** The collision rule and the drift clip of the page's runs, on a planner. */
  applyRecipe(planner) {
    planner.set_rule(this.rule);
    planner.set_drift_clip_per_axis(this.clipPerAxis);
  }

  /** The seed of the next runs: a decimal string, a BigInt or a safe integer (u64, exact; the
   * library checks it and throws a message naming the seed). */
  setSeed(v) {
    this.probe.scenario_json('seed-check', 1, typeof v === 'bigint' ? v.toString() : v, false);
    this.seed = String(v);
    this.resetRun();
  }

  setParticles(n) {
    this.particles = clampParticles(n);
    this.resetRun();
  }

  setCompare(on) {
    this.compare = on;
    // The Gaussian side's field is computed only for the side-by-side view: ask for it.
    if (on && this.fields && !(this.planned && this.planned.compare)) this.requestPlan();
    else this.resetRun();
  }

  /** Counts and level of the run, by name (the test hook `window.heatplan.state()`). */
  state() {
    const c = this.counts || {};
    const pr = this.progress || this.main.progress();
    const last = this.replans[this.replans.length - 1];
    return {
      level: pr.level,
      iteration: pr.iteration,
      iterationsDone: pr.iterationsDone,
      totalIterations: pr.totalIterations,
      particles: c.particles ?? 0,
      moving: c.moving ?? 0,
      reached: c.reached ?? 0,
      collided: c.collided ?? 0,
      stranded: c.stranded ?? 0,
      inObstacle: c.inObstacle ?? 0,
      touched: c.touched ?? 0,
      refusedMoves: c.refusedMoves ?? 0,
      reachedPerGoal: c.reachedPerGoal ?? [],
      reachablePerGoal: c.reachablePerGoal ?? [],
      running: this.running,
      done: pr.done,
      planning: this.svc.queued !== null || (this.svc.busy !== null && !this.svc.busy.planned),
      mode: this.mode,
      field: this.fieldKind,
      rule: this.rule,
      clipPerAxis: this.clipPerAxis,
      seed: this.seed,
      goals: this.goals.length,
      width: this.geom.width,
      height: this.geom.height,
      cells: this.geom.cells,
      radius: this.radius,
      scale: this.geom.scale,
      successRadius: this.geom.successRadius,
      fieldLen: this.geom.fieldLen,
      goalStates: this.info ? Array.from(this.info.goalStates) : [],
      resampling: this.resampling,
      importReport: this.importReport,
      mapVersion: this.mapVersion,
      planVersion: this.planVersion,
      fieldVersion: this.fieldVersion,
      lastReplanMs: last ? last.ms : null,
      computeMs: last ? last.computeMs : null,
      worker: this.svc.mode === 'worker',
      error: this.error,
    };
  }
}

/**
 * A re-plan's timeline as durations (ms) between its marks (`clock()` in the page and the
 * worker): the edit's own work before the request (the map's insulators and goal states, the
 * notes of a small map), waiting behind another job, to the worker, its map, heat, field and export, back to
 * the page, then the install (map and field of the main planner, the side-by-side planner) and
 * the particle reset. Absent marks give no entry.
 */
function phases(m) {
  const steps = [
    ['edit', 'edit', 'request'], ['queued', 'request', 'posted'], ['toWorker', 'posted', 'received'], ['wait', 'received', 'start'], ['map', 'start', 'map'],
    ['heat', 'map', 'heat'], ['field', m.heat ? 'heat' : 'map', 'field'], ['export', 'field', 'done'], ['post', 'done', 'sent'],
    ['back', 'sent', 'got'], ['toInstall', 'got', 'install'], ['mainMap', 'install', 'mainMap'], ['mainImport', 'mainMap', 'mainImport'],
    ['cmp', 'mainImport', 'cmp'], ['prep', 'cmp', 'reset'], ['reset', 'reset', 'end'], ['total', 'request', 'end'],
    // On the page while the worker computes: the 'planning' and 'map' events (the edited map redrawn).
    ['redraw', 'request', 'redrawn'],
  ];
  const out = {};
  for (const [name, a, b] of steps) if (m[a] !== undefined && m[b] !== undefined) out[name] = +(m[b] - m[a]).toFixed(1);
  return out;
}

export const FORWARD_FRAMES = 420;
export const FORWARD_HOLD = 90;

/** A particle count within the page's floor and the library's MAX_PARTICLES (unclamped above
 * until the wasm has loaded; init() clamps again). */
export function clampParticles(n) {
  n = Math.round(Number(n));
  if (!Number.isFinite(n)) n = 3000;
  return Math.max(MIN_PARTICLES, MAX_PARTICLES ? Math.min(MAX_PARTICLES, n) : n);
}
