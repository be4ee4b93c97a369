// Field worker: computes the score fields and the heat kernel off the main thread, so the page
// keeps drawing while a stroke or a goal move re-plans. The page runs one for the exact and
// Gaussian fields, one for the learned U-net (warmed up while the page is idle), one for the
// library's warnings about maps larger than the paper's (slow there), and a spare of each of
// the first two that takes over from a plan a newer edit made stale (js/engine.js, askSpare).
import init, { Planner } from '../pkg/heatplan.js';
import { computePlan, computeHeat, exportHeat, transfers, clock } from './fields.js';

// The page hands over its compiled module first ({module}): one compilation for the page and its
// workers, and code the engine has optimised in one of them serves all (a worker started to
// take over a job computes at full speed at once). Without it, the worker loads the wasm itself.
let ready = null;
const boot = (module) => (ready ??= init({ module_or_path: module ?? new URL('../pkg/heatplan_bg.wasm', import.meta.url) }));
let planner = null;

self.onmessage = async (e) => {
  const job = e.data;
  const received = clock();
  if (job.module) {
    boot(job.module);
    return;
  }
  try {
    await boot();
    if (!planner) planner = new Planner();
    if (job.ping) {
      // A spare worker: loaded (a learned one with its U-net; the code the engine optimised
      // comes with the page's module) and ready for a job.
      if (job.learned) planner.load_learned();
      self.postMessage({ ready: true });
      return;
    }
    if (job.notes) {
      // The library's warnings about a large map (the page's notes line).
      planner.set_map_sized(job.width, job.height, job.radius, job.mask, job.goals, job.startsKind, job.starts);
      let warnings;
      try {
        warnings = Array.from(planner.warnings());
      } catch (err) {
        warnings = [String(err && err.message ? err.message : err)];
      }
      self.postMessage({ notesFor: job.id, warnings });
      return;
    }
    if (job.warm) {
      const ms = planner.warm_up(job.warm);
      self.postMessage({ warm: true, ms });
      return;
    }
    if (job.phase === 'heat') {
      // The heat of a learned plan, computed here while the other worker runs the U-net.
      const heat = computeHeat(planner, job, true);
      self.postMessage(heat, transfers(heat));
      return;
    }
    // The plan first (the page installs it and starts the run), then the heat for the overlay:
    // the exact field's, computed with the plan, is only exported here.
    const plan = computePlan(planner, job, false);
    plan.marks.received = received;
    plan.marks.sent = clock();
    self.postMessage(plan, transfers(plan));
    if (job.phase !== 'plan') {
      const heat = planner.field_uses_heat(job.field) ? exportHeat(planner, job) : computeHeat(planner, job);
      self.postMessage(heat, transfers(heat));
    }
  } catch (err) {
    if (job.ping) return; // a spare that cannot load stays unused
    if (job.notes) self.postMessage({ notesFor: job.id, warnings: [String(err && err.message ? err.message : err)] });
    else if (job.warm) self.postMessage({ warm: true, error: String(err && err.message ? err.message : err) });
    else self.postMessage({ id: job.id, error: String(err && err.message ? err.message : err) });
  }
};
