// Field worker: computes the heat kernel and the score fields off the main thread, so the page
// keeps drawing while a stroke or a goal move re-plans.
import init, { Planner } from '../pkg/heatplan.js';
import { computeFields } from './fields.js';

const ready = init({ module_or_path: new URL('../pkg/heatplan_bg.wasm', import.meta.url) });
let planner = null;

self.onmessage = async (e) => {
  const job = e.data;
  try {
    await ready;
    if (!planner) planner = new Planner();
    const res = computeFields(planner, job);
    self.postMessage(res, [res.field.buffer, res.heat.buffer, res.gheat.buffer].concat(res.gfield === res.field ? [] : [res.gfield.buffer]));
  } catch (err) {
    self.postMessage({ id: job.id, error: String(err && err.message ? err.message : err) });
  }
};
