// Editing tools on a map canvas, with pointer events (mouse, pen and touch alike): brush and
// eraser with a size, rectangle, goal (click to add, drag to move, click to remove) and start
// region. Edits change the engine's mask / goals / starts and ask it to re-plan. Maps of any
// size: positions are in the map's cells (its geometry's width x height), and the brush size
// and the goal pick distance are in paper cells (times the map's scale s), so a stroke looks
// the same on a 64 x 64 map and a 256 x 256 one.

import { MAX_GOALS, TRAINED_MAX_GOALS } from './engine.js';

export const TOOLS = ['brush', 'eraser', 'rect', 'goal', 'start'];

export class Tools {
  constructor(engine, canvas, { onPreview, onMessage } = {}) {
    this.engine = engine;
    this.canvas = canvas;
    this.tool = 'brush';
    this.size = 4; // brush diameter in paper cells (x the map's scale: brushCells())
    this.onPreview = onPreview || (() => {});
    this.onMessage = onMessage || (() => {});
    this.drag = null;
    this.preview = null;
    this.enabled = true;
    canvas.style.touchAction = 'none';
    canvas.addEventListener('pointerdown', (e) => this.down(e));
    canvas.addEventListener('pointermove', (e) => this.move(e));
    canvas.addEventListener('pointerup', (e) => this.up(e));
    canvas.addEventListener('pointercancel', (e) => this.cancel(e));
    canvas.addEventListener('pointerleave', () => {
      if (!this.drag) this.setPreview(null);
    });
  }

  /** The map's size in cells and its scale. */
  grid() {
    const g = this.engine.geom;
    return { w: g.width, h: g.height, s: g.scale || 1 };
  }

  /** The brush diameter in the map's cells. */
  brushCells() {
    return Math.max(1, Math.round(this.size * this.grid().s));
  }

  at(e) {
    const { w, h } = this.grid();
    const r = this.canvas.getBoundingClientRect();
    const x = ((e.clientX - r.left) / r.width) * w;
    const y = ((e.clientY - r.top) / r.height) * h;
    return [Math.min(w - 0.01, Math.max(0, x)), Math.min(h - 0.01, Math.max(0, y))];
  }

  setPreview(p) {
    this.preview = p;
    this.onPreview(p);
  }

  down(e) {
    if (!this.enabled || (e.pointerType === 'mouse' && e.button !== 0)) return;
    e.preventDefault();
    this.canvas.setPointerCapture?.(e.pointerId);
    const p = this.at(e);
    const eng = this.engine;
    this.drag = { id: e.pointerId, start: p, last: p, moved: false };
    if (this.tool === 'brush' || this.tool === 'eraser') {
      this.paintLine(p, p);
      eng.mapChanged('stroke');
    } else if (this.tool === 'goal') {
      const k = this.nearestGoal(p);
      this.drag.goal = k;
      if (k < 0) {
        if (eng.goals.length >= MAX_GOALS) {
          this.onMessage(`At most ${MAX_GOALS} goals. Click a goal to remove it.`);
          this.drag = null;
          return;
        }
        eng.goals.push([round1(p[0]), round1(p[1])]);
        if (eng.goals.length === TRAINED_MAX_GOALS + 1) this.onMessage(`Note: the learned field was trained with up to ${TRAINED_MAX_GOALS} goals; the exact field takes up to ${MAX_GOALS}.`);
        this.drag.goal = eng.goals.length - 1;
        this.drag.added = true;
        eng.mapChanged('goal');
      }
    }
  }

  move(e) {
    const p = this.at(e);
    if (!this.drag || this.drag.id !== e.pointerId) {
      if (this.tool === 'brush' || this.tool === 'eraser') {
        this.setPreview({ brush: [p[0], p[1], this.brushCells() / 2], erase: this.tool === 'eraser' });
      }
      return;
    }
    e.preventDefault();
    const d = this.drag;
    if (Math.hypot(p[0] - d.start[0], p[1] - d.start[1]) > 0.6 * this.grid().s) d.moved = true;
    const eng = this.engine;
    if (this.tool === 'brush' || this.tool === 'eraser') {
      if (this.paintLine(d.last, p)) eng.mapChanged('stroke');
      this.setPreview({ brush: [p[0], p[1], this.brushCells() / 2], erase: this.tool === 'eraser' });
    } else if (this.tool === 'rect' || this.tool === 'start') {
      const { w, h } = this.grid();
      this.setPreview({ rect: rectOf(d.start, p, w, h), kind: this.tool });
    } else if (this.tool === 'goal' && d.goal >= 0 && d.moved) {
      const g = [round1(p[0]), round1(p[1])];
      const cur = eng.goals[d.goal];
      if (cur[0] !== g[0] || cur[1] !== g[1]) {
        eng.goals[d.goal] = g;
        eng.mapChanged('goal-move');
      }
    }
    d.last = p;
  }

  up(e) {
    const d = this.drag;
    if (!d || d.id !== e.pointerId) return;
    e.preventDefault();
    this.drag = null;
    const p = this.at(e);
    const eng = this.engine;
    const { w, h } = this.grid();
    if (this.tool === 'rect') {
      const r = rectOf(d.start, p, w, h);
      if (r[2] >= 1 && r[3] >= 1) {
        fillRect(eng.mask, r, 1, w);
        eng.mapChanged('rect');
      }
      this.setPreview(null);
    } else if (this.tool === 'start') {
      const r = rectOf(d.start, p, w, h);
      if (d.moved && r[2] >= 2 && r[3] >= 2) eng.starts = { rect: r };
      else {
        eng.starts = null;
        this.onMessage('Start region cleared: particles start anywhere in free space.');
      }
      eng.mapChanged('start');
      this.setPreview(null);
    } else if (this.tool === 'goal') {
      if (!d.moved && !d.added && d.goal >= 0) {
        eng.goals.splice(d.goal, 1);
        eng.mapChanged('goal-remove');
      }
    }
  }

  cancel(e) {
    if (this.drag && this.drag.id === e.pointerId) this.drag = null;
    this.setPreview(null);
  }

  nearestGoal(p) {
    let best = -1;
    let bd = 3.2 * this.grid().s;
    this.engine.goals.forEach((g, k) => {
      const d = Math.hypot(g[0] - p[0], g[1] - p[1]);
      if (d < bd) {
        bd = d;
        best = k;
      }
    });
    return best;
  }

  /** Stamp discs of the brush along a -> b. Returns whether any cell changed. */
  paintLine(a, b) {
    const mask = this.engine.mask;
    const { w, h } = this.grid();
    const v = this.tool === 'eraser' ? 0 : 1;
    const r = this.brushCells() / 2;
    const len = Math.hypot(b[0] - a[0], b[1] - a[1]);
    const n = Math.max(1, Math.ceil(len / Math.max(0.5, r / 2)));
    let changed = false;
    for (let k = 0; k <= n; k++) {
      const t = k / n;
      const cx = a[0] + t * (b[0] - a[0]);
      const cy = a[1] + t * (b[1] - a[1]);
      const x0 = Math.max(0, Math.floor(cx - r));
      const x1 = Math.min(w - 1, Math.ceil(cx + r));
      const y0 = Math.max(0, Math.floor(cy - r));
      const y1 = Math.min(h - 1, Math.ceil(cy + r));
      for (let y = y0; y <= y1; y++) {
        for (let x = x0; x <= x1; x++) {
          const dx = x + 0.5 - cx;
          const dy = y + 0.5 - cy;
          if (dx * dx + dy * dy <= Math.max(r * r, 0.5)) {
            const i = y * w + x;
            if (mask[i] !== v) {
              mask[i] = v;
              changed = true;
            }
          }
        }
      }
    }
    return changed;
  }
}

function round1(v) {
  return Math.round(v * 10) / 10;
}

/** Whole-cell rect [x, y, w, h] spanned by two points on a `cols` x `rows` map. */
export function rectOf(a, b, cols, rows) {
  const x0 = Math.floor(Math.min(a[0], b[0]));
  const y0 = Math.floor(Math.min(a[1], b[1]));
  const x1 = Math.min(cols, Math.ceil(Math.max(a[0], b[0])));
  const y1 = Math.min(rows, Math.ceil(Math.max(a[1], b[1])));
  return [x0, y0, Math.max(0, x1 - x0), Math.max(0, y1 - y0)];
}

/** Set the cells of a rect of a map `cols` cells wide. */
export function fillRect(mask, [x, y, w, h], v, cols) {
  for (let j = y; j < y + h; j++) for (let i = x; i < x + w; i++) mask[j * cols + i] = v;
}
