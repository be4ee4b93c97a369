// The compare view's worker (issue 12): field B of the pair and the angle maps off the main
// thread (a learned field is a U-net pass per level). The jobs are in teach-fields.js.
import init, { Planner } from '../pkg/heatplan.js';
import { runPairJob } from './teach-fields.js';

const ready = init({ module_or_path: new URL('../pkg/heatplan_bg.wasm', import.meta.url) });
let planner = null;
let latest = 0;

self.onmessage = async (e) => {
  const job = e.data;
  latest = Math.max(latest, job.id);
  try {
    await ready;
    if (!planner) planner = new Planner();
    await runPairJob(planner, job, (msg, tr) => self.postMessage(msg, tr), () => job.id === latest);
  } catch (err) {
    self.postMessage({ id: job.id, kind: 'error', error: String(err && err.message ? err.message : err) });
  }
};
