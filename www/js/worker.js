// Field worker: computes the score fields and the heat kernel off the main thread, so the page
// keeps drawing while a stroke or a goal move re-plans. The page runs up to three: one for the
// exact and Gaussian fields, one for the learned U-net (warmed up while the page is idle), one
// for the library's warnings about maps larger than the paper's (slow there).
import init, { Planner } from '../pkg/heatplan.js';
import { computePlan, computeHeat, transfers } from './fields.js';

const ready = init({ module_or_path: new URL('../pkg/heatplan_bg.wasm', import.meta.url) });
let planner = null;

self.onmessage = async (e) => {
  const job = e.data;
  try {
    await ready;
    if (!planner) planner = new Planner();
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
    const plan = computePlan(planner, job);
    self.postMessage(plan, transfers(plan));
    if (!plan.heat && job.phase !== 'plan') {
      const heat = computeHeat(planner, job);
      self.postMessage(heat, transfers(heat));
    }
  } catch (err) {
    if (job.notes) self.postMessage({ notesFor: job.id, warnings: [String(err && err.message ? err.message : err)] });
    else if (job.warm) self.postMessage({ warm: true, error: String(err && err.message ? err.message : err) });
    else self.postMessage({ id: job.id, error: String(err && err.message ? err.message : err) });
  }
};
