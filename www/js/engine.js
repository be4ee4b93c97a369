// The page's engine: holds the map the user edits, asks the wasm library (in a worker when
// possible, js/service.js) for the heat kernel and the score fields, runs the particles in the wasm
// sampler and reports the state. No part of the method is computed here: JavaScript only moves data.

import { FieldService } from './service.js';
import { clock } from './fields.js';
import { loadWasm, loadGaussianWeights, particleViews, nextSeed, errorMessage, LIMITS, MAX_PARTICLES, MIN_PARTICLES } from './wasm.js';

export {
  LIMITS, SIZE, CELLS, LEVELS, MAX_GOALS, TRAINED_MAX_GOALS, MAX_PARTICLES, MAX_RADIUS, MIN_SIDE, MAX_SIDE, STATUS, MIN_PARTICLES,
  loadWasm, loadGaussianWeights, goalLetter, nextSeed, particleViews,
} from './wasm.js';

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

  /** Forward process: the explicit steps at animation frame `frame` (the library's: its std grows
   * evenly to the widest level's over FORWARD_FRAMES). */
  forwardStepsAt(frame) {
    return this.main.forward_steps_at(Math.min(1, frame / FORWARD_FRAMES));
  }

  /** The forward walk's {steps, heatTime, sigma, level} (the library's clock). */
  forwardClock() {
    return this.main.forward_clock();
  }

  forwardLevel() {
    return this.forwardClock().level;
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
