// The cross-section: the user drags a line on the map; a plot beside it shows the heat
// of the current level along that line for the insulator heat kernel and for the plain Gaussian
// kernel (the library's cross_section(), in a worker that keeps the map's heat kernel), on a
// linear or a log scale, with the samples inside walls shaded. Where a wall cuts the line the
// insulator curve drops and the Gaussian does not.

import { fitCanvas, frame, axes, text, polyline, PLOT } from './plots.js';

export const SECTION = {
  insulator: '#c2410c',
  gaussian: '#1d4ed8',
  wall: 'rgba(23, 24, 28, 0.22)',
};
const LOG_DECADES = 8; // the log plot's range below the largest value (a choice of the plot)
const SAMPLES_PER_CELL = 4; // the plot's resolution along the line

export class Section {
  constructor(teach, host) {
    this.t = teach;
    this.eng = teach.eng;
    this.fig = document.createElement('figure');
    this.fig.className = 'teach-figure teach-section';
    this.fig.hidden = true;
    this.fig.innerHTML = `
      <canvas class="teach-plot teach-section-plot" role="img" aria-describedby="teach-section-text"></canvas>
      <figcaption class="teach-key">
        <span><i class="sw" style="background:${SECTION.insulator}"></i>insulator heat kernel</span>
        <span><i class="sw dashed" style="border-color:${SECTION.gaussian}"></i>plain Gaussian kernel</span>
        <span><i class="sw" style="background:${SECTION.wall}"></i>inside a wall</span>
      </figcaption>
      <label class="check"><input type="checkbox" class="teach-log"> Log scale</label>
      <p class="teach-readout" id="teach-section-text"></p>`;
    host.appendChild(this.fig);
    this.canvas = this.fig.querySelector('canvas');
    this.logBox = this.fig.querySelector('.teach-log');
    this.readout = this.fig.querySelector('.teach-readout');
    this.logBox.addEventListener('change', () => this.redraw());
    this.line = null; // [ax, ay, bx, by] in cells
    this.drag = null;
    this.profile = null;
    this.summary = null;
    this.jobId = 0;
    this.busy = null; // the request in flight
    this.asked = ''; // the last request's key (map version, level, line)
    this.wanted = ''; // the key of what the view should show now
    this.sent = -1; // the map version the worker has
    this.width = 320;
    this.error = null;
  }

  show(on) {
    this.fig.hidden = !on;
    this.asked = '';
    if (on && !this.line) this.defaultLine();
  }

  get active() {
    return !this.fig.hidden;
  }

  resize(cssW) {
    this.width = Math.max(200, Math.floor(cssW));
    this.redraw();
  }

  /** Across the map through the first goal (or the middle). */
  defaultLine() {
    const g = this.t.geometry();
    const y = this.eng.goals.length ? this.eng.goals[0][1] : g.height / 2;
    this.line = [0.5, y, g.width - 0.5, y];
  }

  setLine(ax, ay, bx, by) {
    this.line = [ax, ay, bx, by].map((v) => Math.round(v * 100) / 100);
  }

  // -- pointer: the map canvas's events while the view is on (the drawing tools get none)

  pointer(e, canvas) {
    const g = this.t.geometry();
    const r = canvas.getBoundingClientRect();
    const x = Math.min(g.width, Math.max(0, ((e.clientX - r.left) / r.width) * g.width));
    const y = Math.min(g.height, Math.max(0, ((e.clientY - r.top) / r.height) * g.height));
    if (e.type === 'pointerdown') {
      if (e.pointerType === 'mouse' && e.button !== 0) return;
      canvas.setPointerCapture?.(e.pointerId);
      this.drag = { id: e.pointerId, x, y };
      this.setLine(x, y, x, y);
    } else if (this.drag && e.pointerId === this.drag.id) {
      if (e.type === 'pointermove') this.setLine(this.drag.x, this.drag.y, x, y);
      else {
        // A tap (no drag) keeps a line of some length: across the map through the tapped point.
        const [ax, ay, bx, by] = this.line;
        if (Math.hypot(bx - ax, by - ay) < 1) this.setLine(0.5, y, g.width - 0.5, y);
        this.drag = null;
      }
    }
    e.preventDefault();
  }

  /**
   * Ask for the heat along the line when the map, the level or the line changed: in a worker
   * (the heat kernel of a large map takes seconds; the worker keeps it between requests), one
   * request at a time, the latest waiting; on the main thread if no worker starts.
   */
  tick(level) {
    if (!this.active || !this.line) return;
    const eng = this.eng;
    if (!eng.goals.length) {
      if (this.profile || !this.error) {
        this.profile = null;
        this.summary = null;
        this.error = 'Add a goal to see its heat.';
        this.asked = '';
        this.draw();
      }
      return;
    }
    const [ax, ay, bx, by] = this.line;
    const len = Math.hypot(bx - ax, by - ay);
    const samples = Math.max(2, Math.min(4096, Math.round(len * SAMPLES_PER_CELL) + 1));
    const key = `${eng.mapVersion}:${level}:${this.line.join(',')}`;
    this.wanted = key;
    if (key === this.asked || this.busy) return;
    this.asked = key;
    const job = { id: ++this.jobId, kind: 'section', key, mapVersion: eng.mapVersion, level, line: this.line.slice(), samples };
    if (this.sent !== eng.mapVersion) {
      job.map = this.t.editedMap();
      this.sent = eng.mapVersion;
    }
    this.busy = job;
    this.post(job);
  }

  post(job) {
    if (this.worker === undefined) {
      try {
        this.worker = new Worker(new URL('./teach-worker.js', import.meta.url), { type: 'module' });
        this.worker.onmessage = (e) => this.answer(e.data);
        this.worker.onerror = (e) => {
          e.preventDefault?.();
          this.worker = null;
          this.sent = -1;
          if (this.busy) this.post({ ...this.busy, map: this.t.editedMap() });
        };
      } catch (_) {
        this.worker = null;
      }
    }
    if (this.worker) {
      this.worker.postMessage(job);
      return;
    }
    // The main thread: the views' own planner on the edited map.
    setTimeout(() => {
      if (job.map) {
        this.inlineMemo = { version: -1 };
        this.t.inspectorWithHeat();
        this.inlineMemo.version = job.mapVersion;
      }
      const out = { id: job.id, kind: 'section', key: job.key };
      try {
        if (this.inlineMemo.version !== job.mapVersion || this.t.insp.v !== job.mapVersion) throw new Error('cross-section: the map changed');
        const [ax, ay, bx, by] = job.line;
        out.profile = this.t.inspectorWithHeat().cross_section(job.level, ax, ay, bx, by, job.samples);
      } catch (e) {
        out.error = String(e.message || e);
      }
      this.answer(out);
    }, 0);
  }

  answer(m) {
    const job = this.busy;
    if (!job || m.id !== job.id) return;
    this.busy = null;
    if (m.error) {
      this.profile = null;
      this.error = m.error;
      this.sent = -1; // hand the map over again next time
    } else {
      this.profile = m.profile;
      this.error = null;
      this.level = job.level;
      this.profileKey = job.key;
      this.profileLine = job.line;
    }
    this.summary = summarise(this.profile);
    this.draw();
  }

  /** Redraw at the plot's new size or scale. */
  redraw() {
    if (this.active) this.draw();
  }

  draw() {
    const ctx = fitCanvas(this.canvas, this.width, Math.round(this.width * 0.66));
    const f = frame(ctx, { left: 52, bottom: 34, top: 22 });
    axes(ctx, f);
    const p = this.profile;
    if (!p || !p.distance.length) {
      text(ctx, this.error || 'Drag a line on the map.', f.x0 + f.w / 2, f.y0 + f.h / 2, 'center', 'middle', PLOT.ink);
      this.readout.textContent = this.error || 'Drag a line on the map to see the heat along it.';
      return;
    }
    const n = p.distance.length;
    const dmax = p.distance[n - 1] || 1;
    const X = (d) => f.x0 + (d / dmax) * f.w;
    let max = 0;
    for (let k = 0; k < n; k++) max = Math.max(max, p.insulator[k], p.gaussian[k]);
    max = max || 1;
    const log = this.logBox.checked;
    const lo = Math.log10(max) - LOG_DECADES;
    const Y = log
      ? (v) => f.y1 - (v > 0 ? Math.max(0, (Math.log10(v) - lo) / LOG_DECADES) : 0) * f.h
      : (v) => f.y1 - (v / (max * 1.05)) * f.h;
    // Wall samples: shaded bands (each sample stands for the stretch around it).
    const half = n > 1 ? dmax / (n - 1) / 2 : 0.5;
    ctx.fillStyle = SECTION.wall;
    for (let k = 0; k < n; k++) {
      if (!p.obstacle[k]) continue;
      const x0 = X(Math.max(0, p.distance[k] - half));
      const x1 = X(Math.min(dmax, p.distance[k] + half));
      ctx.fillRect(x0, f.y0, Math.max(f.dpr, x1 - x0), f.h);
    }
    // Axes labels.
    ctx.font = f.font;
    if (log) {
      for (let d = 0; d <= LOG_DECADES; d += 2) {
        const v = 10 ** (lo + d);
        text(ctx, v.toExponential(0), f.x0 - 4 * f.dpr, Y(v), 'right', 'middle');
      }
    } else {
      text(ctx, (max * 1.05).toExponential(1), f.x0 - 4 * f.dpr, f.y0, 'right', 'middle');
      text(ctx, '0', f.x0 - 4 * f.dpr, f.y1, 'right', 'middle');
    }
    text(ctx, '0', f.x0, f.y1 + 4 * f.dpr, 'left', 'top');
    text(ctx, `${dmax.toFixed(0)} cells along the line`, f.x1, f.y1 + 4 * f.dpr, 'right', 'top');
    text(ctx, `heat along the line, level ${this.level}${log ? ' (log scale)' : ''}`, f.x0, f.y0 - 6 * f.dpr, 'left', 'bottom', PLOT.ink);
    const xs = p.distance.map(X);
    polyline(ctx, xs, p.gaussian.map(Y), SECTION.gaussian, 2.5 * f.dpr, [6 * f.dpr, 4 * f.dpr]);
    polyline(ctx, xs, p.insulator.map(Y), SECTION.insulator, 3 * f.dpr);
    const s = this.summary;
    let words;
    if (!s.wallSamples) words = 'The line crosses no wall: here the two kernels differ only by the heat that walls elsewhere turn away.';
    else if (s.insulatorZeroBehindWall) words = 'Where the wall cuts the line, the insulator heat drops to zero and stays zero behind it; the plain Gaussian kernel goes straight through.';
    else words = 'Where the wall cuts the line, the insulator heat drops to zero inside it; behind it there is only the heat that came round the wall. The plain Gaussian kernel does not notice the wall.';
    this.readout.textContent = `Level ${this.level}, ${n} samples, ${s.wallSamples} inside walls. ${words}`;
  }

  /** The line on the map (device px of one cell: `cell`). */
  overlay(ctx, cell) {
    if (!this.active || !this.line) return;
    const [ax, ay, bx, by] = this.line.map((v) => v * cell);
    ctx.save();
    ctx.lineCap = 'round';
    ctx.strokeStyle = 'rgba(255,255,255,0.95)';
    ctx.lineWidth = Math.max(4, cell * 0.9);
    ctx.beginPath();
    ctx.moveTo(ax, ay);
    ctx.lineTo(bx, by);
    ctx.stroke();
    ctx.strokeStyle = '#111827';
    ctx.lineWidth = Math.max(2, cell * 0.4);
    ctx.stroke();
    ctx.fillStyle = '#111827';
    for (const [x, y] of [[ax, ay], [bx, by]]) {
      ctx.beginPath();
      ctx.arc(x, y, Math.max(3, cell * 0.8), 0, Math.PI * 2);
      ctx.fill();
    }
    ctx.restore();
  }

  state() {
    const p = this.profile;
    return {
      active: this.active,
      line: this.line ? this.line.slice() : null,
      profileLine: p ? this.profileLine.slice() : null,
      upToDate: !!p && this.profileKey === this.wanted,
      pending: !!this.busy,
      level: p ? this.level : null,
      samples: p ? p.distance.length : 0,
      log: this.logBox.checked,
      error: this.error,
      ...(this.summary || {}),
    };
  }
}

/** What the plot shows, in numbers for the test hook: the wall samples and the heat around them. */
export function summarise(p) {
  if (!p || !p.distance.length) return { wallSamples: 0 };
  const n = p.distance.length;
  const wall = [];
  for (let k = 0; k < n; k++) if (p.obstacle[k]) wall.push(k);
  let firstEnd = -1;
  if (wall.length) {
    firstEnd = wall[0];
    while (firstEnd + 1 < n && p.obstacle[firstEnd + 1]) firstEnd++;
  }
  const behind = [];
  if (firstEnd >= 0) for (let k = firstEnd + 1; k < n; k++) if (!p.obstacle[k]) behind.push(k);
  const maxOf = (arr, ks) => ks.reduce((m, k) => Math.max(m, arr[k]), 0);
  const minOf = (arr, ks) => ks.reduce((m, k) => Math.min(m, arr[k]), Infinity);
  return {
    wallSamples: wall.length,
    behindSamples: behind.length,
    insulatorMax: maxOf(p.insulator, [...Array(n).keys()]),
    gaussianMax: maxOf(p.gaussian, [...Array(n).keys()]),
    insulatorMaxInWall: wall.length ? maxOf(p.insulator, wall) : null,
    gaussianMinInWall: wall.length ? minOf(p.gaussian, wall) : null,
    insulatorZeroInWall: wall.length > 0 && wall.every((k) => p.insulator[k] === 0),
    insulatorZeroBehindWall: behind.length > 0 && behind.every((k) => p.insulator[k] === 0),
    gaussianPositiveBehindWall: behind.length > 0 && behind.some((k) => p.gaussian[k] > 0),
  };
}
