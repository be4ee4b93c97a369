// The field service of the engine (js/engine.js): plans (heat kernel, score fields) and the
// validation notes of a map, in module workers when the browser allows it (the page keeps drawing
// while the wasm computes), on the main thread otherwise; newer edits supersede older ones.

import * as wasm from '../pkg/heatplan.js';
import { computePlan, computeHeat, clock } from './fields.js';
import { compiledModule, errorMessage } from './wasm.js';

/**
 * Computes fields for a map snapshot: in a module worker when the browser allows it (the page
 * keeps drawing while the heat kernel or the U-net runs), on the main thread otherwise.
 */
export class FieldService {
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
        if (compiledModule()) w.postMessage({ module: compiledModule() });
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
