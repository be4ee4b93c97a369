// Presentation mode: full screen, large type, high contrast, and a five-step story
// driven by the arrow keys or PageUp / PageDown (presentation clickers send those). Each step is
// a preset (js/presets.js) with its field, its overlay and one sentence, in words.

export const STEPS = [
  {
    id: 'walls',
    title: 'Gaussian diffusion walks through walls',
    sentence: 'Without insulators, heat released at the goal spreads straight through the wall, and the particles that carry it walk through with it.',
    preset: 'present-door', field: 'gaussian', mode: 'forward', insulated: false, overlay: 'gaussian',
    quiver: false, trails: false, play: true,
  },
  {
    id: 'insulators',
    title: 'Heat with insulators',
    sentence: 'Make the walls insulators: the same heat flows around them and reaches the far side only through the door.',
    preset: 'present-door', field: 'exact', mode: 'forward', insulated: true, overlay: 'heat',
    quiver: false, trails: false, play: true,
  },
  {
    id: 'score',
    title: 'The score',
    sentence: 'The score is the slope of the log-heat: everywhere it points back along the way the heat came, around the wall and through the door.',
    preset: 'present-door', field: 'exact', mode: 'plan', overlay: 'heat',
    quiver: true, trails: false, play: false,
  },
  {
    id: 'reverse',
    title: 'The reverse process',
    sentence: 'Run the diffusion backwards: particles follow the score from where they start, coarse to fine, and gather at the goal without touching the wall.',
    preset: 'present-door', field: 'exact', mode: 'plan', overlay: 'heat',
    quiver: false, trails: true, play: true,
  },
  {
    id: 'unreachable',
    title: 'The unreachable goal',
    sentence: 'A goal sealed in a room releases no heat outside it, so nothing outside is ever drawn to it: every particle goes to a goal it can reach.',
    preset: 'sealed-room', field: 'exact', mode: 'plan', overlay: 'heat',
    quiver: false, trails: false, play: true,
  },
];

export class Present {
  constructor(teach, stage) {
    this.t = teach;
    this.eng = teach.eng;
    this.index = 0;
    this.activeFlag = false;
    this.bar = document.createElement('section');
    this.bar.className = 'teach-present';
    this.bar.hidden = true;
    this.bar.setAttribute('aria-label', 'Presentation');
    this.bar.innerHTML = `
      <p class="teach-present-count"></p>
      <h2 class="teach-present-title"></h2>
      <p class="teach-present-sentence" aria-live="polite"></p>
      <div class="teach-present-nav">
        <button type="button" class="teach-prev" title="Previous step (← or PageUp)">◀ Back</button>
        <button type="button" class="teach-next" title="Next step (→ or PageDown)">Next ▶</button>
        <button type="button" class="teach-exit" title="Leave the presentation (Esc)">Exit</button>
      </div>
      <ol class="teach-present-dots" aria-hidden="true">${STEPS.map(() => '<li></li>').join('')}</ol>`;
    stage.insertBefore(this.bar, stage.firstChild);
    this.bar.querySelector('.teach-prev').addEventListener('click', () => this.go(this.index - 1));
    this.bar.querySelector('.teach-next').addEventListener('click', () => this.go(this.index + 1));
    this.bar.querySelector('.teach-exit').addEventListener('click', () => this.t.setView('map'));
    this.overlay = null;
  }

  get active() {
    return this.activeFlag;
  }

  show(on, step = 0) {
    if (on === this.activeFlag) {
      if (on) this.go(step);
      return;
    }
    this.activeFlag = on;
    this.bar.hidden = !on;
    (this.t.app.modeHost || document.body).classList.toggle('teach-present-mode', on);
    if (on) {
      // Full screen needs a user gesture (a click or a key); without one the page still fills
      // the window.
      const el = this.t.app.fullscreen || document.documentElement;
      if (!document.fullscreenElement && el.requestFullscreen) el.requestFullscreen().catch(() => {});
      this.before = { field: this.eng.fieldKind };
      this.go(step);
    } else {
      if (document.fullscreenElement && document.exitFullscreen) document.exitFullscreen().catch(() => {});
      this.overlay = null;
      const eng = this.eng;
      const app = this.t.app;
      if (eng.forwardInsulated === false) {
        eng.forwardInsulated = true;
        if (eng.mode === 'forward') eng.forwardReset();
      }
      app.setToggle('forward', false);
      app.setToggle('trails', false);
      app.setToggle('quiver', false);
      app.setToggle('heat', true);
      // The page's field as it was before the story.
      if (this.before && this.eng.fieldKind !== this.before.field) app.setField(this.before.field);
      this.t.changed();
    }
  }

  /** Apply step `i` (clamped to the story). */
  go(i) {
    i = Math.max(0, Math.min(STEPS.length - 1, i));
    this.index = i;
    const s = STEPS[i];
    const eng = this.eng;
    const app = this.t.app;
    eng.forwardInsulated = s.insulated !== false;
    this.overlay = s.overlay;
    app.setToggle('compare', false);
    app.setToggle('bg', false);
    app.setToggle('heat', true);
    app.setToggle('quiver', !!s.quiver);
    app.setToggle('trails', !!s.trails);
    const reload = app.presetValue() !== s.preset;
    if (!s.play) eng.pause();
    if (eng.fieldKind !== s.field) app.setField(s.field);
    if (reload) app.loadPreset(s.preset, { autoplay: s.play });
    const forward = s.mode === 'forward';
    if ((eng.mode === 'forward') !== forward) app.setToggle('forward', forward);
    else if (forward) eng.forwardReset();
    if (forward) eng.running = true;
    else if (!reload) {
      eng.resetRun();
      if (s.play) eng.play();
      else eng.pause();
    }
    this.bar.querySelector('.teach-present-count').textContent = `Step ${i + 1} of ${STEPS.length}`;
    this.bar.querySelector('.teach-present-title').textContent = s.title;
    this.bar.querySelector('.teach-present-sentence').textContent = s.sentence;
    this.bar.querySelectorAll('.teach-present-dots li').forEach((li, k) => li.classList.toggle('on', k === i));
    this.bar.querySelector('.teach-prev').disabled = i === 0;
    this.bar.querySelector('.teach-next').disabled = i === STEPS.length - 1;
    this.t.changed();
  }

  /** Arrow keys, PageUp / PageDown (clickers), Home / End, Esc. True if the key was taken. */
  key(e) {
    if (!this.active) return false;
    const k = e.key;
    if (k === 'ArrowRight' || k === 'ArrowDown' || k === 'PageDown') this.go(this.index + 1);
    else if (k === 'ArrowLeft' || k === 'ArrowUp' || k === 'PageUp') this.go(this.index - 1);
    else if (k === 'Home') this.go(0);
    else if (k === 'End') this.go(STEPS.length - 1);
    else if (k === 'Escape') this.t.setView('map');
    else return false;
    e.preventDefault();
    return true;
  }

  /** The main map's heat in step (a) is the plain Gaussian kernel's. */
  layers(L, level) {
    if (!this.active || this.overlay !== 'gaussian' || !L.heat) return L;
    const cells = this.t.geometry().cells;
    const g = this.t.gaussianHeat();
    if (g && g.length === cells * this.t.levelCount()) {
      L.heat = g.subarray((level - 1) * cells, level * cells);
      L.gaussian = true;
    }
    return L;
  }

  state() {
    const s = STEPS[this.index];
    return {
      active: this.active,
      step: this.index + 1,
      steps: STEPS.length,
      id: s.id,
      title: s.title,
      sentence: s.sentence,
      preset: s.preset,
      overlay: this.active ? this.overlay : null,
      fullscreen: !!document.fullscreenElement,
      insulated: this.eng.forwardInsulated !== false,
    };
  }
}
