// Small canvas charts of the teaching views, and the live plots: reached / moving /
// collided / stranded over the iterations of the run (the library's history()) and the share of
// the particles at each goal (the modes of the plan). Everything plotted is read from the wasm;
// nothing of the method is computed here.

import { LEVELS, goalLetter } from './engine.js';
import { COLOURS, GOAL_COLOURS } from './view.js';

export const PLOT = {
  ink: '#1f2933',
  muted: '#6b7280',
  grid: 'rgba(31, 41, 51, 0.12)',
  reached: GOAL_COLOURS[0],
  moving: COLOURS.moving,
  collided: COLOURS.collided,
  stranded: COLOURS.stranded,
};

/** Size a canvas to `cssW` x `cssH` CSS pixels at the device's resolution; returns its 2D context. */
export function fitCanvas(canvas, cssW, cssH) {
  const dpr = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.round(cssW * dpr));
  const h = Math.max(1, Math.round(cssH * dpr));
  if (canvas.width !== w || canvas.height !== h) {
    canvas.width = w;
    canvas.height = h;
  }
  canvas.style.width = `${cssW}px`;
  canvas.style.height = `${cssH}px`;
  return canvas.getContext('2d');
}

/** A plot frame inside `ctx`'s canvas: margins in CSS px, mapping helpers in device px. */
export function frame(ctx, { left = 44, right = 10, top = 10, bottom = 30, font = 11 } = {}) {
  const dpr = window.devicePixelRatio || 1;
  const W = ctx.canvas.width;
  const H = ctx.canvas.height;
  const f = {
    dpr, W, H,
    x0: left * dpr, x1: W - right * dpr, y0: top * dpr, y1: H - bottom * dpr,
    font: `${font * dpr}px system-ui, sans-serif`,
  };
  f.w = f.x1 - f.x0;
  f.h = f.y1 - f.y0;
  return f;
}

/** Clear to white and draw the axes box. */
export function axes(ctx, f) {
  ctx.setLineDash([]);
  ctx.fillStyle = '#ffffff';
  ctx.fillRect(0, 0, f.W, f.H);
  ctx.strokeStyle = PLOT.muted;
  ctx.lineWidth = f.dpr;
  ctx.beginPath();
  ctx.moveTo(f.x0, f.y0);
  ctx.lineTo(f.x0, f.y1);
  ctx.lineTo(f.x1, f.y1);
  ctx.stroke();
  ctx.font = f.font;
  ctx.fillStyle = PLOT.muted;
}

export function text(ctx, s, x, y, align = 'left', base = 'alphabetic', colour = PLOT.muted) {
  ctx.fillStyle = colour;
  ctx.textAlign = align;
  ctx.textBaseline = base;
  ctx.fillText(s, x, y);
}

/** A polyline through (xs[i], ys[i]) in device px. */
export function polyline(ctx, xs, ys, colour, width, dash = []) {
  if (!xs.length) return;
  ctx.strokeStyle = colour;
  ctx.lineWidth = width;
  ctx.setLineDash(dash);
  ctx.lineJoin = 'round';
  ctx.beginPath();
  ctx.moveTo(xs[0], ys[0]);
  for (let i = 1; i < xs.length; i++) ctx.lineTo(xs[i], ys[i]);
  ctx.stroke();
  ctx.setLineDash([]);
}

const pct = (v) => `${Math.round(100 * v)}%`;
const fmt = (n) => Number(n).toLocaleString('en-US');

/** The live plots, beside the map while the run goes. */
export class Plots {
  constructor(teach, host) {
    this.t = teach;
    this.eng = teach.eng;
    this.fig = document.createElement('figure');
    this.fig.className = 'teach-figure teach-plots';
    this.fig.hidden = true;
    this.fig.innerHTML = `
      <canvas class="teach-plot teach-history" role="img" aria-label="Share of the particles reached, moving, collided and stranded over the iterations of the run"></canvas>
      <figcaption class="teach-key">
        <span><i class="sw" style="background:${PLOT.reached}"></i>reached</span>
        <span><i class="sw" style="background:${PLOT.moving}"></i>moving</span>
        <span><i class="sw" style="background:${PLOT.collided}"></i>collided</span>
        <span><i class="sw dashed" style="border-color:${PLOT.stranded}"></i>stranded</span>
      </figcaption>
      <canvas class="teach-plot teach-goals" role="img" aria-label="Share of the particles at each goal"></canvas>
      <figcaption>Share of the particles at each goal (filled) and that can reach it (outline)</figcaption>
      <p class="sr-only teach-plots-text" aria-live="off"></p>`;
    host.appendChild(this.fig);
    this.hist = this.fig.querySelector('.teach-history');
    this.goals = this.fig.querySelector('.teach-goals');
    this.srText = this.fig.querySelector('.teach-plots-text');
    this.history = [];
    this.runKey = '';
    this.iterations = -1;
    this.drawnAt = 0;
    this.width = 320;
    this.drawn = { history: 0, goals: 0 };
  }

  show(on) {
    this.fig.hidden = !on;
    this.runKey = '';
  }

  get active() {
    return !this.fig.hidden;
  }

  resize(cssW) {
    this.width = Math.max(200, Math.floor(cssW));
    this.runKey = '';
  }

  /** Read the run's history (wasm calls: before any particle view is made this frame). */
  tick(now) {
    if (!this.active) return;
    const eng = this.eng;
    const pr = eng.progress || eng.main.progress();
    const runKey = `${eng.planVersion}:${this.t.runId}:${eng.mode}:${this.width}:${eng.goals.length}`;
    const same = runKey === this.runKey;
    if (same && pr.iterationsDone === this.iterations) return;
    // At most 15 redraws a second while the run goes (the plot moves by a pixel or so a frame).
    if (same && !pr.done && now - this.drawnAt < 66) return;
    this.runKey = runKey;
    this.iterations = pr.iterationsDone;
    this.drawnAt = now;
    this.history = eng.mode === 'plan' && eng.main.particle_count() ? eng.main.history() : [];
    this.counts = eng.counts;
    this.total = pr.totalIterations;
    this.draw();
  }

  draw() {
    const eng = this.eng;
    const h = this.history;
    const n = eng.counts ? eng.counts.particles : 0;
    const cssW = this.width;
    // -- over the iterations
    let ctx = fitCanvas(this.hist, cssW, Math.round(cssW * 0.62));
    let f = frame(ctx, { left: 38, bottom: 30 });
    axes(ctx, f);
    const total = this.total || 1;
    const per = total / LEVELS;
    const X = (it) => f.x0 + (it / total) * f.w;
    const Y = (share) => f.y1 - share * f.h;
    // Level bands (the run counts the levels down), labelled under the axis.
    for (let l = 0; l < LEVELS; l++) {
      if (l % 2) {
        ctx.fillStyle = 'rgba(31, 41, 51, 0.04)';
        ctx.fillRect(X(l * per), f.y0, X((l + 1) * per) - X(l * per), f.h);
      }
      text(ctx, String(LEVELS - l), X((l + 0.5) * per), f.y1 + 4 * f.dpr, 'center', 'top');
    }
    text(ctx, 'level', f.x0 - 4 * f.dpr, f.y1 + 4 * f.dpr, 'right', 'top');
    for (const s of [0, 0.5, 1]) {
      ctx.strokeStyle = PLOT.grid;
      ctx.beginPath();
      ctx.moveTo(f.x0, Y(s));
      ctx.lineTo(f.x1, Y(s));
      ctx.stroke();
      text(ctx, pct(s), f.x0 - 4 * f.dpr, Y(s), 'right', 'middle');
    }
    if (eng.mode === 'forward') {
      text(ctx, 'the forward process has no run to plot', f.x0 + f.w / 2, f.y0 + f.h / 2, 'center', 'middle', PLOT.ink);
    }
    if (h.length && n) {
      const xs = h.map((p) => X(p.iterations));
      const series = [
        ['stranded', PLOT.stranded, [5 * f.dpr, 4 * f.dpr]],
        ['collided', PLOT.collided, []],
        ['moving', PLOT.moving, []],
        ['reached', PLOT.reached, []],
      ];
      for (const [k, colour, dash] of series) {
        if (k === 'stranded' && !h.some((p) => p.stranded)) continue;
        polyline(ctx, xs, h.map((p) => Y(p[k] / n)), colour, 2.5 * f.dpr, dash);
      }
    }
    this.drawn.history = h.length;
    // -- per goal
    const goals = eng.goals.length;
    const rowH = 22;
    ctx = fitCanvas(this.goals, cssW, Math.max(1, goals) * rowH + 12);
    f = frame(ctx, { left: 24, right: 86, top: 6, bottom: 6 });
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(0, 0, f.W, f.H);
    ctx.font = f.font;
    const c = eng.counts;
    const shares = [];
    for (let k = 0; k < goals; k++) {
      const y = f.y0 + k * rowH * f.dpr;
      const bh = (rowH - 8) * f.dpr;
      const col = GOAL_COLOURS[k % GOAL_COLOURS.length];
      const got = c && n ? (c.reachedPerGoal[k] || 0) / n : 0;
      const can = c && n ? (c.reachablePerGoal[k] || 0) / n : 0;
      shares.push(got);
      text(ctx, goalLetter(k), f.x0 - 8 * f.dpr, y + bh / 2, 'right', 'middle', col);
      ctx.fillStyle = 'rgba(31, 41, 51, 0.06)';
      ctx.fillRect(f.x0, y, f.w, bh);
      ctx.fillStyle = col;
      ctx.fillRect(f.x0, y, got * f.w, bh);
      ctx.strokeStyle = col;
      ctx.lineWidth = 1.5 * f.dpr;
      ctx.strokeRect(f.x0, y, can * f.w, bh);
      text(ctx, c ? `${pct(got)} (${fmt(c.reachedPerGoal[k] || 0)})` : '', f.x1 + 6 * f.dpr, y + bh / 2, 'left', 'middle', PLOT.ink);
    }
    this.shares = shares;
    this.drawn.goals = goals;
    const last = h[h.length - 1];
    if (last && n) {
      this.srText.textContent = `After ${fmt(last.iterations)} iterations: ${pct(last.reached / n)} reached, ${pct(last.moving / n)} moving, ${pct(last.collided / n)} collided. ` +
        shares.map((s, k) => `goal ${goalLetter(k)}: ${pct(s)}`).join(', ');
    }
  }

  state() {
    const last = this.history[this.history.length - 1] || null;
    return {
      active: this.active,
      historyLength: this.history.length,
      last,
      perGoal: this.shares || [],
      drawn: { ...this.drawn },
    };
  }
}
