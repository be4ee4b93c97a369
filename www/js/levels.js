// The level scrubber: a slider over the levels of the run that shows one level's heat
// kernel, score arrows and where the particles were at the end of that level (the library's
// snapshot()), without restarting the run; for the forward process, a slider over the heat time
// (the engine's own animation clock, so the heat of each level is where the animation shows it).
// Arrow keys step it. The levels, their sigmas and steps come from the wasm (geometry()).

import { LEVELS, STATUS, FORWARD_FRAMES } from './engine.js';

export class Levels {
  constructor(teach, host) {
    this.t = teach;
    this.eng = teach.eng;
    this.pinned = null; // plan mode: the level (1..LEVELS) the user chose; null = follow the run
    this.cache = {}; // token:level -> frame
    this.root = document.createElement('div');
    this.root.className = 'teach-levels';
    this.root.hidden = true;
    this.root.innerHTML = `
      <input type="range" class="teach-level" min="0" max="${LEVELS - 1}" step="1" value="0" aria-label="Level" aria-describedby="teach-levels-text">
      <div class="teach-ticks" aria-hidden="true"></div>
      <div class="teach-levels-row">
        <button type="button" class="teach-follow" aria-pressed="true" title="Show the run as it goes (Esc)">Follow the run</button>
        <p class="teach-levels-text" id="teach-levels-text"></p>
      </div>`;
    host.appendChild(this.root);
    this.slider = this.root.querySelector('.teach-level');
    this.follow = this.root.querySelector('.teach-follow');
    this.ticks = this.root.querySelector('.teach-ticks');
    this.label = this.root.querySelector('.teach-levels-text');
    this.slider.addEventListener('input', () => this.fromSlider());
    this.follow.addEventListener('click', () => this.unpin());
    this.ticksFor = '';
    this.shown = null; // what the map shows: {level, snapshot, particles}
  }

  show(on) {
    this.root.hidden = !on;
    if (!on) this.unpin();
  }

  get active() {
    return !this.root.hidden;
  }

  table() {
    return this.t.geometry().levelTable;
  }

  // -- the slider's scale: run order in plan mode (level LEVELS first), the animation clock of the
  // forward process otherwise.

  fromSlider() {
    const v = Number(this.slider.value);
    if (this.eng.mode === 'forward') this.seekForward(v);
    else this.pin(LEVELS - v);
  }

  pin(level) {
    this.pinned = Math.max(1, Math.min(LEVELS, level));
    this.follow.setAttribute('aria-pressed', 'false');
    this.t.changed();
  }

  unpin() {
    if (this.pinned === null) return;
    this.pinned = null;
    this.follow.setAttribute('aria-pressed', 'true');
    this.t.changed();
  }

  /** Walk the forward particles to animation frame `f` (from their release when going back). */
  seekForward(f) {
    const eng = this.eng;
    f = Math.max(0, Math.min(FORWARD_FRAMES, Math.round(f)));
    eng.pause();
    const steps = eng.forwardStepsAt(f);
    try {
      if (steps < eng.main.forward_steps()) eng.forwardReset();
      eng.forwardFrame = f;
      eng.main.forward_advance_to(steps);
      if (eng.compare) eng.cmp.forward_advance_to(steps);
    } catch (e) {
      eng.fwdError = String(e.message || e);
    }
    eng.readFrame();
    this.t.changed();
  }

  /** One step with the keyboard: +1 = on in the run (a lower level), -1 = back (a higher level). */
  step(dir) {
    const eng = this.eng;
    if (eng.mode === 'forward') {
      // To the next (or previous) level boundary of the heat time.
      const b = this.forwardBounds();
      const f = Math.min(eng.forwardFrame, FORWARD_FRAMES);
      const next = dir > 0 ? b.find((x) => x > f) ?? FORWARD_FRAMES : [...b].reverse().find((x) => x < f) ?? 0;
      this.seekForward(next);
      return;
    }
    const cur = this.pinned ?? this.eng.state().level;
    this.pin(cur - dir);
  }

  home(end) {
    if (this.eng.mode === 'forward') this.seekForward(end ? FORWARD_FRAMES : 0);
    else this.pin(end ? 1 : LEVELS);
  }

  /** Animation frames at which the forward heat time reaches each level's (the engine's clock). */
  forwardBounds() {
    const t = this.table();
    const out = [];
    let f = 0;
    for (let l = 1; l <= LEVELS; l++) {
      while (f < FORWARD_FRAMES && this.eng.forwardStepsAt(f) < t[l - 1].explicitSteps) f++;
      out.push(f);
    }
    return out;
  }

  /** The level the map shows (null: the run's own). */
  level() {
    if (!this.active || this.eng.mode === 'forward') return null;
    return this.pinned;
  }

  /**
   * Fetch the snapshot of the pinned level of `planner`'s run (token: which run) if the run got
   * there. A wasm call: made in the tick, before this frame's particle views exist.
   */
  prepare(planner, token) {
    const level = this.level();
    if (level === null) return;
    const key = `${token}:${level}`;
    if (this.cache[key]) return;
    const pos = planner.particle_count() ? planner.snapshot(level) : undefined;
    if (!pos) return;
    const n = pos.length / 2;
    // Keep the snapshots of the current runs only.
    if (Object.keys(this.cache).length > 24) this.cache = {};
    this.cache[key] = { pos, status: new Uint8Array(n).fill(STATUS.MOVING), goal: new Int8Array(n).fill(-1), snapshot: true };
  }

  /** The particles to draw (live: the run's frame): at the end of the pinned level when the run
   * got there, all in the moving colour (a snapshot holds positions only). */
  frameFor(live, token) {
    const level = this.level();
    if (level === null) return live;
    return this.cache[`${token}:${level}`] || live;
  }

  /** A new run (token): its snapshots are new. */
  forget(token) {
    for (const k of Object.keys(this.cache)) if (k.startsWith(`${token}:`)) delete this.cache[k];
  }

  /** Keep the slider, its ticks and its words in step with the run (once a frame). */
  update() {
    if (!this.active) return;
    const eng = this.eng;
    const t = this.table();
    const fwd = eng.mode === 'forward';
    const tickKey = `${fwd}:${t.map((r) => r.explicitSteps).join(',')}`;
    if (tickKey !== this.ticksFor) {
      this.ticksFor = tickKey;
      this.slider.max = String(fwd ? FORWARD_FRAMES : LEVELS - 1);
      this.slider.setAttribute('aria-label', fwd ? 'Heat time of the forward process' : 'Level of the run');
      this.follow.hidden = fwd;
      const marks = fwd ? this.forwardBounds().map((f) => f / FORWARD_FRAMES) : t.map((_, i) => (LEVELS - 1 - i) / (LEVELS - 1));
      this.ticks.innerHTML = t.map((_, i) => `<span style="left:${(100 * marks[i]).toFixed(2)}%">${i + 1}</span>`).join('');
    }
    let text;
    if (fwd) {
      const f = Math.min(eng.forwardFrame, FORWARD_FRAMES);
      if (this.slider.getRootNode().activeElement !== this.slider) this.slider.value = String(f); // the page or a shadow root
      const { steps, level: lv, heatTime: k } = eng.forwardClock();
      text = `Forward process · heat time ${k.toFixed(1)} · past level ${lv} of ${LEVELS} (level ${lv}'s heat time is ${t[lv - 1].heatTime}) · ← → step by level`;
      this.shown = { level: lv, snapshot: false, particles: eng.frame.pos.length / 2, forwardSteps: steps, heatTime: k };
    } else {
      const s = eng.state();
      const lv = this.pinned ?? s.level;
      this.slider.value = String(LEVELS - lv);
      const has = this.pinned !== null && eng.main.particle_count() > 0 && this.cacheHas(lv);
      const sigma = t[lv - 1].sigma;
      if (this.pinned === null) text = `Following the run: level ${lv} of ${LEVELS} (σ = ${sigma} px). Drag the slider or press ← → to look at one level.`;
      else if (has) text = `Level ${lv} of ${LEVELS} (σ = ${sigma} px): its heat kernel and score, and the particles where they were at the end of this level. The run goes on; Esc follows it again.`;
      else text = `Level ${lv} of ${LEVELS} (σ = ${sigma} px): its heat kernel and score. The run has not finished this level yet, so the particles are shown where they are now.`;
      this.shown = { level: lv, snapshot: has, particles: has ? this.cache[`main${this.t.runId}:${lv}`].pos.length / 2 : eng.frame.pos.length / 2 };
    }
    if (text !== this.label.textContent) {
      this.label.textContent = text;
      const lv = this.shown.level;
      this.slider.setAttribute('aria-valuetext', fwd ? `heat time ${this.shown.heatTime.toFixed(1)}, past level ${lv}` : `level ${lv} of ${LEVELS}`);
    }
  }

  cacheHas(level) {
    return !!this.cache[`main${this.t.runId}:${level}`];
  }

  state() {
    const eng = this.eng;
    return {
      active: this.active,
      mode: eng.mode,
      pinned: this.pinned,
      following: this.pinned === null,
      value: Number(this.slider.value),
      max: Number(this.slider.max),
      ...(this.shown || {}),
    };
  }
}
