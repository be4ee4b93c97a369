// Field worker: computes the score fields and the heat kernel off the main thread, so the page
// keeps drawing while a stroke or a goal move re-plans. The page runs two: one for the exact and
// Gaussian fields, one for the learned U-net (warmed up while the page is idle).
import init, { Planner } from '../pkg/heatplan.js';
import { computePlan, computeHeat, transfers } from './fields.js';

const ready = init({ module_or_path: new URL('../pkg/heatplan_bg.wasm', import.meta.url) });
let planner = null;

self.onmessage = async (e) => {
  const job = e.data;
  try {
    await ready;
    if (!planner) planner = new Planner();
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
    if (job.warm) self.postMessage({ warm: true, error: String(err && err.message ? err.message : err) });
    else self.postMessage({ id: job.id, error: String(err && err.message ? err.message : err) });
  }
};
