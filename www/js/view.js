// Drawing of one map canvas: crisp cells for a map of any size, W x H (the backing store is a
// whole number of device pixels per cell), the clutter background, insulators, obstacles, the
// heat kernel as a colour map, score arrows, the start region, goals, particles and trails.
// Marks (goal rings, arrows, dashes) are sized in "paper cells": the map's scale s (from the
// library's geometry) times the cell, so they look the same on a 64 x 64 map and a 512 x 512 one.

import { STATUS, goalLetter } from './engine.js';

export const GOAL_COLOURS = ['#1f9d55', '#d97706', '#7c3aed', '#0e7490', '#be185d', '#4d7c0f', '#9333ea', '#0369a1'];
// Forward particles: darker shades of the goal colours, readable on the heat colour map.
export const FORWARD_COLOURS = ['#065f46', '#1e3a8a', '#4c1d95', '#134e4a', '#831843', '#365314', '#581c87', '#0c4a6e'];
export const COLOURS = {
  moving: '#1d4ed8',
  collided: '#dc2626',
  stranded: '#6b7280',
  forward: '#c2410c',
  obstacle: '#17181c',
  paper: '#f6f3ec',
  rim: 'rgba(120, 113, 108, 0.28)',
};

// Heat colour map: transparent pale yellow -> orange -> deep red (log scale), 256 entries.
const HEAT_LUT = (() => {
  const stops = [
    [0.0, [255, 247, 188, 0]],
    [0.25, [254, 217, 118, 120]],
    [0.5, [253, 141, 60, 170]],
    [0.75, [227, 26, 28, 195]],
    [1.0, [128, 0, 38, 215]],
  ];
  const lut = new Uint8ClampedArray(256 * 4);
  for (let i = 0; i < 256; i++) {
    const t = i / 255;
    let k = 0;
    while (k < stops.length - 2 && t > stops[k + 1][0]) k++;
    const [t0, c0] = stops[k];
    const [t1, c1] = stops[k + 1];
    const u = (t - t0) / (t1 - t0);
    for (let j = 0; j < 4; j++) lut[i * 4 + j] = c0[j] + u * (c1[j] - c0[j]);
  }
  return lut;
})();

// The cached map layer is read back (getImageData) each time it changes, for the particles'
// pixels: kept in memory, so that the read is a copy and not a wait for the GPU.
const BASE_CONTEXT = { willReadFrequently: true };

function small(w, h) {
  const c = document.createElement('canvas');
  c.width = w;
  c.height = h;
  return c;
}

export class View {
  constructor(canvas) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d', { alpha: false });
    this.cell = 8;
    this.cols = 0; // map size in cells (setGrid)
    this.rows = 0;
    this.scale = 1; // the map's scale s: cells per paper cell
    this.cssBox = [512, 512];
    this.base = small(1, 1); // cached map layer
    this.trail = small(1, 1);
    this.bgSmall = small(1, 1);
    this.setGrid(64, 64, 1);
    this.layers = null;
    this.baseDirty = true;
    this.trails = false;
    this.trailsDirty = true;
  }

  /** The map's size in cells and its scale s (cells per paper cell). */
  setGrid(cols, rows, scale = 1) {
    if (cols === this.cols && rows === this.rows && scale === this.scale) return false;
    this.cols = cols;
    this.rows = rows;
    this.scale = scale || 1;
    this.heatSmall = small(cols, rows);
    this.maskSmall = small(cols, rows);
    this.base32 = null;
    this.resize(...this.cssBox);
    return true;
  }

  /**
   * Fit the canvas into `cssW` x `cssH` CSS pixels (`cssH` defaults to `cssW`). With 4 device
   * pixels a cell or more, each cell is a whole number of them (crisp cells); a finer map (256
   * or 512 cells in a small box) gets a fractional cell instead, so that it still fills the box.
   */
  resize(cssW, cssH = cssW) {
    this.cssBox = [cssW, cssH];
    const dpr = window.devicePixelRatio || 1;
    const fit = Math.min((cssW * dpr) / this.cols, (cssH * dpr) / this.rows);
    const cell = fit >= 4 ? Math.floor(fit) : Math.max(0.05, fit);
    const pw = Math.max(1, Math.round(cell * this.cols));
    const ph = Math.max(1, Math.round(cell * this.rows));
    if (this.canvas.width !== pw || this.canvas.height !== ph || this.base.width !== pw || this.base.height !== ph) {
      this.canvas.width = pw;
      this.canvas.height = ph;
      this.base = small(pw, ph);
      this.trail = small(pw, ph);
      this.base32 = null;
      this.baseDirty = true;
      this.trailsDirty = true;
    }
    this.canvas.style.width = `${pw / dpr}px`;
    this.canvas.style.height = `${ph / dpr}px`;
    this.cell = cell;
  }

  /** Device pixels of one paper cell (the unit of the marks). */
  get mark() {
    return this.cell * this.scale;
  }

  /**
   * Map-side layers: {width, height, scale, mask, insulators, background (the network's RGBA
   * image, square, or null), heat, score, sigma, starts, goals, goalStates, quiver}.
   * `marksOnly`: only the goals and their states changed, which are drawn over the cached map
   * layer each frame: that layer is kept (on a goal move it is redrawn once, with the new heat).
   */
  setLayers(layers, { marksOnly = false } = {}) {
    const L = this.layers;
    if (marksOnly && L && L.width === layers.width && L.height === layers.height && L.scale === layers.scale) {
      this.layers = layers;
      return;
    }
    if (layers.width && layers.height) this.setGrid(layers.width, layers.height, layers.scale);
    this.layers = layers;
    this.baseDirty = true;
  }

  clearTrails() {
    this.trailsDirty = true;
  }

  drawBase() {
    const L = this.layers;
    const pw = this.canvas.width;
    const ph = this.canvas.height;
    const cols = this.cols;
    const rows = this.rows;
    const cells = cols * rows;
    const cell = this.cell;
    const mark = this.mark;
    const ctx = this.base.getContext('2d', BASE_CONTEXT);
    ctx.imageSmoothingEnabled = false;
    ctx.globalAlpha = 1;
    ctx.fillStyle = COLOURS.paper;
    ctx.fillRect(0, 0, pw, ph);
    if (!L) return;
    if (L.background) {
      // The network's square image of the map pooled to its side: the map covers its top-left
      // part, cols / f x rows / f pixels with f = (longer side) / (image side).
      const side = Math.round(Math.sqrt(L.background.length / 4));
      if (this.bgSmall.width !== side) this.bgSmall = small(side, side);
      this.bgSmall.getContext('2d').putImageData(new ImageData(new Uint8ClampedArray(L.background), side, side), 0, 0);
      const f = Math.max(cols, rows) / side;
      ctx.drawImage(this.bgSmall, 0, 0, cols / f, rows / f, 0, 0, pw, ph);
    }
    // Heat kernel (log scale over four decades below the maximum).
    if (L.heat && L.heat.length === cells) {
      const img = new ImageData(cols, rows);
      let max = 0;
      for (let i = 0; i < cells; i++) if (L.heat[i] > max) max = L.heat[i];
      const lmax = Math.log(max || 1e-30);
      const decades = Math.log(1e4);
      for (let i = 0; i < cells; i++) {
        const v = L.heat[i];
        if (!(v > 0) || (L.insulators && L.insulators[i] && !L.gaussian)) continue;
        const t = 1 + (Math.log(v) - lmax) / decades;
        if (t <= 0) continue;
        const k = Math.min(255, Math.round(t * 255)) * 4;
        img.data[i * 4] = HEAT_LUT[k];
        img.data[i * 4 + 1] = HEAT_LUT[k + 1];
        img.data[i * 4 + 2] = HEAT_LUT[k + 2];
        img.data[i * 4 + 3] = HEAT_LUT[k + 3];
      }
      this.heatSmall.getContext('2d').putImageData(img, 0, 0);
      ctx.imageSmoothingEnabled = true;
      ctx.imageSmoothingQuality = 'high';
      ctx.drawImage(this.heatSmall, 0, 0, pw, ph);
      ctx.imageSmoothingEnabled = false;
    }
    // Insulating rim (dilation and frame), then obstacles, cell-exact.
    const m = new ImageData(cols, rows);
    const ins = L.insulators && L.insulators.length === cells ? L.insulators : null;
    for (let i = 0; i < cells; i++) {
      if (L.mask[i]) {
        m.data[i * 4] = 23; m.data[i * 4 + 1] = 24; m.data[i * 4 + 2] = 28; m.data[i * 4 + 3] = 255;
      } else if (ins && ins[i] && L.showRim !== false) {
        m.data[i * 4] = 120; m.data[i * 4 + 1] = 113; m.data[i * 4 + 2] = 108; m.data[i * 4 + 3] = L.background ? 110 : 60;
      }
    }
    this.maskSmall.getContext('2d').putImageData(m, 0, 0);
    ctx.drawImage(this.maskSmall, 0, 0, pw, ph);
    // Start region.
    if (L.starts && L.starts.rect) {
      const [x, y, w, h] = L.starts.rect;
      ctx.fillStyle = 'rgba(29, 78, 216, 0.07)';
      ctx.fillRect(x * cell, y * cell, w * cell, h * cell);
      ctx.strokeStyle = 'rgba(29, 78, 216, 0.75)';
      ctx.lineWidth = Math.max(1, mark / 4);
      ctx.setLineDash([mark, mark * 0.6]);
      ctx.strokeRect(x * cell, y * cell, w * cell, h * cell);
      ctx.setLineDash([]);
    } else if (L.starts && L.starts.points) {
      // Small rings, so that start points do not read as (moving) particles.
      const r = Math.max(2, Math.min(mark * 0.5, 6 * (window.devicePixelRatio || 1)));
      const path = new Path2D();
      for (const [x, y] of L.starts.points) {
        path.moveTo(x * cell + r, y * cell);
        path.arc(x * cell, y * cell, r, 0, Math.PI * 2);
      }
      ctx.lineWidth = Math.max(1, r / 3);
      ctx.strokeStyle = 'rgba(29, 78, 216, 0.75)';
      ctx.stroke(path);
    }
    if (L.score && L.quiver && L.score.length === 2 * cells) this.drawQuiver(ctx, L.score, L.sigma || 1, ins);
  }

  drawQuiver(ctx, score, sigma, ins) {
    const cell = this.cell;
    const cols = this.cols;
    const rows = this.rows;
    // One arrow every 4 paper cells, as long as 3.2 paper cells at most.
    const stepCells = Math.max(1, Math.round(4 * this.scale));
    const unit = this.mark;
    const first = Math.floor(stepCells / 2);
    const segs = [];
    for (let cy = first; cy < rows; cy += stepCells) {
      for (let cx = first; cx < cols; cx += stepCells) {
        const i = cy * cols + cx;
        if (ins && ins[i]) continue;
        const dx = score[2 * i];
        const dy = score[2 * i + 1];
        const mag = Math.hypot(dx, dy);
        if (!(mag > 1e-6)) continue;
        // Length grows with the sigma-scaled magnitude, saturating at 3.2 cells.
        const len = (0.45 + 0.55 * Math.min(1, (mag * sigma) / 2)) * 3.2 * unit;
        const ux = dx / mag;
        const uy = dy / mag;
        const x0 = (cx + 0.5) * cell - (ux * len) / 2;
        const y0 = (cy + 0.5) * cell - (uy * len) / 2;
        segs.push([x0, y0, x0 + ux * len, y0 + uy * len, ux, uy, Math.min(0.9 * unit, len * 0.38)]);
      }
    }
    const path = new Path2D();
    for (const [x0, y0, x1, y1, ux, uy, head] of segs) {
      path.moveTo(x0, y0);
      path.lineTo(x1, y1);
      path.moveTo(x1 - ux * head - uy * head * 0.55, y1 - uy * head + ux * head * 0.55);
      path.lineTo(x1, y1);
      path.lineTo(x1 - ux * head + uy * head * 0.55, y1 - uy * head - ux * head * 0.55);
    }
    ctx.lineCap = 'round';
    ctx.lineJoin = 'round';
    ctx.strokeStyle = 'rgba(255,255,255,0.85)';
    ctx.lineWidth = Math.max(2, unit * 0.45);
    ctx.stroke(path);
    ctx.strokeStyle = 'rgba(17, 24, 39, 0.9)';
    ctx.lineWidth = Math.max(1, unit * 0.2);
    ctx.stroke(path);
  }

  drawGoals(ctx) {
    const L = this.layers;
    if (!L || !L.goals) return;
    const cell = this.cell;
    const mark = this.mark;
    const dpr = window.devicePixelRatio || 1;
    const r = Math.max(mark * 1.7, 6 * dpr);
    const fs = Math.max(Math.round(10 * dpr), Math.round(mark * 1.9));
    ctx.font = `700 ${fs}px system-ui, sans-serif`;
    ctx.textAlign = 'center';
    ctx.textBaseline = 'middle';
    L.goals.forEach(([x, y], k) => {
      const st = L.goalStates && L.goalStates[k];
      const bad = (st && st !== 'reachable' && st !== 'sealed') || (L.sealed && L.sealed[k]);
      const col = bad ? '#4b5563' : GOAL_COLOURS[k % GOAL_COLOURS.length];
      const cx = x * cell;
      const cy = y * cell;
      // Ring with a white halo, so it reads on any background and leaves the particles visible.
      ctx.beginPath();
      ctx.arc(cx, cy, r, 0, Math.PI * 2);
      ctx.lineWidth = Math.max(3, mark * 0.75);
      ctx.strokeStyle = 'rgba(255,255,255,0.9)';
      ctx.stroke();
      ctx.lineWidth = Math.max(1.5, mark * 0.35);
      ctx.strokeStyle = col;
      if (bad) ctx.setLineDash([Math.max(3, mark * 0.6), Math.max(2, mark * 0.45)]);
      ctx.stroke();
      ctx.setLineDash([]);
      // Label tag up and to the right (inside the map).
      const tw = fs * 1.25;
      let tx = cx + r + tw * 0.35;
      let ty = cy - r - fs * 0.2;
      if (tx + tw / 2 > this.canvas.width) tx = cx - r - tw * 0.35;
      if (ty - fs / 2 < 0) ty = cy + r + fs * 0.2;
      if (bad) {
        // A cross over the goal: no particle will come (in an obstacle, in the rim, sealed off).
        const k2 = r * 0.55;
        ctx.beginPath();
        ctx.moveTo(cx - k2, cy - k2);
        ctx.lineTo(cx + k2, cy + k2);
        ctx.moveTo(cx + k2, cy - k2);
        ctx.lineTo(cx - k2, cy + k2);
        ctx.lineWidth = Math.max(1.5, mark * 0.3);
        ctx.strokeStyle = col;
        ctx.stroke();
      }
      ctx.fillStyle = col;
      roundRect(ctx, tx - tw / 2, ty - fs * 0.62, tw, fs * 1.24, fs * 0.3);
      ctx.fill();
      ctx.fillStyle = '#fff';
      ctx.fillText(goalLetter(k), tx, ty + fs * 0.05);
    });
  }

  drawParticles(ctx, frame, alpha = 0.9) {
    const { pos, status, goal } = frame;
    const n = pos.length / 2;
    const cell = this.cell;
    const s = Math.max(1.5, Math.min(cell * 0.34 * this.scale, cell * 1.5));
    const h = s / 2;
    const groups = new Map();
    const add = (key, i) => {
      let p = groups.get(key);
      if (!p) groups.set(key, (p = new Path2D()));
      p.rect(pos[2 * i] * cell - h, pos[2 * i + 1] * cell - h, s, s);
    };
    for (let i = 0; i < n; i++) {
      if (!status) add(goal && goal.length > i ? FORWARD_COLOURS[goal[i] % FORWARD_COLOURS.length] : COLOURS.forward, i);
      else if (status[i] === STATUS.REACHED) add(GOAL_COLOURS[goal[i] % GOAL_COLOURS.length], i);
      else if (status[i] === STATUS.COLLIDED) add(COLOURS.collided, i);
      else if (status[i] === STATUS.STRANDED) add(COLOURS.stranded, i);
      else add(COLOURS.moving, i);
    }
    ctx.globalAlpha = alpha;
    for (const [colour, path] of groups) {
      ctx.fillStyle = colour;
      ctx.fill(path);
    }
    ctx.globalAlpha = 1;
  }

  /**
   * Particles as solid squares written straight into a copy of the map layer's pixels: much
   * cheaper than thousands of canvas rects when the canvas is rasterised on the CPU.
   */
  splat(frame) {
    const px = this.canvas.width;
    const py = this.canvas.height;
    if (!this.base32 || this.frameData.width !== px || this.frameData.height !== py) {
      const data = this.base.getContext('2d', BASE_CONTEXT).getImageData(0, 0, px, py);
      this.base32 = new Uint32Array(data.data.buffer);
      this.frameData = new ImageData(px, py);
      this.frame32 = new Uint32Array(this.frameData.data.buffer);
    }
    const out = this.frame32;
    out.set(this.base32);
    const { pos, status, goal } = frame;
    const n = pos.length / 2;
    const cell = this.cell;
    // A third of a paper cell, two device pixels at least and never more than 1.5 cells.
    const size = Math.max(2, Math.round(Math.min(cell * 0.34 * this.scale, cell * 1.5)));
    const half = size / 2;
    const goalCols = GOAL_COLOURS.map(rgba32);
    const fwdCols = FORWARD_COLOURS.map(rgba32);
    const cMoving = rgba32(COLOURS.moving);
    const cCollided = rgba32(COLOURS.collided);
    const cStranded = rgba32(COLOURS.stranded);
    const cForward = rgba32(COLOURS.forward);
    for (let i = 0; i < n; i++) {
      let c;
      if (!status) c = goal && goal.length > i ? fwdCols[goal[i] % fwdCols.length] : cForward;
      else {
        const st = status[i];
        c = st === STATUS.REACHED ? goalCols[goal[i] % goalCols.length] : st === STATUS.COLLIDED ? cCollided : st === STATUS.STRANDED ? cStranded : cMoving;
      }
      let x0 = Math.round(pos[2 * i] * cell - half);
      let y0 = Math.round(pos[2 * i + 1] * cell - half);
      let x1 = x0 + size;
      let y1 = y0 + size;
      if (x0 < 0) x0 = 0;
      if (y0 < 0) y0 = 0;
      if (x1 > px) x1 = px;
      if (y1 > py) y1 = py;
      for (let y = y0; y < y1; y++) out.fill(c, y * px + x0, y * px + x1);
    }
    this.ctx.putImageData(this.frameData, 0, 0);
  }

  /** Draw one frame: the cached map layer, trails, particles, goals and the tool preview. */
  draw(frame, preview) {
    if (this.baseDirty) {
      this.drawBase();
      this.baseDirty = false;
      this.base32 = null;
    }
    const ctx = this.ctx;
    ctx.imageSmoothingEnabled = false;
    if (!this.trails && frame && frame.pos.length) {
      this.splat(frame);
      this.drawGoals(ctx);
      if (preview) this.drawPreview(ctx, preview);
      return;
    }
    ctx.drawImage(this.base, 0, 0);
    if (this.trails && frame && frame.pos.length) {
      const t = this.trail.getContext('2d');
      if (this.trailsDirty) {
        t.clearRect(0, 0, this.trail.width, this.trail.height);
        this.trailsDirty = false;
      }
      t.globalCompositeOperation = 'destination-out';
      t.fillStyle = 'rgba(0,0,0,0.05)';
      t.fillRect(0, 0, this.trail.width, this.trail.height);
      t.globalCompositeOperation = 'source-over';
      this.drawParticles(t, frame, 0.35);
      ctx.drawImage(this.trail, 0, 0);
    }
    if (frame && frame.pos.length) this.drawParticles(ctx, frame);
    this.drawGoals(ctx);
    if (preview) this.drawPreview(ctx, preview);
  }

  drawPreview(ctx, p) {
    const cell = this.cell;
    if (p.rect) {
      const [x, y, w, h] = p.rect;
      ctx.lineWidth = Math.max(1, this.mark / 4);
      ctx.setLineDash([this.mark * 0.8, this.mark * 0.5]);
      ctx.strokeStyle = p.kind === 'start' ? '#1d4ed8' : '#111827';
      ctx.fillStyle = p.kind === 'start' ? 'rgba(29,78,216,0.12)' : 'rgba(17,24,39,0.35)';
      ctx.fillRect(x * cell, y * cell, w * cell, h * cell);
      ctx.strokeRect(x * cell, y * cell, w * cell, h * cell);
      ctx.setLineDash([]);
    }
    if (p.brush) {
      const [x, y, r] = p.brush;
      ctx.beginPath();
      ctx.arc(x * cell, y * cell, r * cell, 0, Math.PI * 2);
      ctx.lineWidth = Math.max(1, this.mark / 5);
      ctx.strokeStyle = p.erase ? '#dc2626' : '#111827';
      ctx.stroke();
    }
  }
}

function roundRect(ctx, x, y, w, h, r) {
  ctx.beginPath();
  ctx.moveTo(x + r, y);
  ctx.arcTo(x + w, y, x + w, y + h, r);
  ctx.arcTo(x + w, y + h, x, y + h, r);
  ctx.arcTo(x, y + h, x, y, r);
  ctx.arcTo(x, y, x + w, y, r);
  ctx.closePath();
}

/** '#rrggbb' -> the little-endian RGBA word of an ImageData pixel. */
const RGBA_CACHE = new Map();
function rgba32(hex) {
  let v = RGBA_CACHE.get(hex);
  if (v === undefined) {
    const r = parseInt(hex.slice(1, 3), 16);
    const g = parseInt(hex.slice(3, 5), 16);
    const b = parseInt(hex.slice(5, 7), 16);
    v = ((255 << 24) | (b << 16) | (g << 8) | r) >>> 0;
    RGBA_CACHE.set(hex, v);
  }
  return v;
}
