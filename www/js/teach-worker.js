// The teaching views' worker: field B of the compare view and its angle maps (a
// learned field is a U-net pass per level), and the cross-section's heat kernel (seconds on a
// 512 x 512 map), off the main thread. The page runs one worker for each; the jobs are in
// teach-fields.js.
import init, { Planner } from '../pkg/heatplan.js';
import { runPairJob, runSectionJob } from './teach-fields.js';

const ready = init({ module_or_path: new URL('../pkg/heatplan_bg.wasm', import.meta.url) });
let planner = null;
let latest = 0;
const section = { planner: null, memo: { version: -1 } };

self.onmessage = async (e) => {
  const job = e.data;
  if (job.kind === 'section') {
    await ready;
    if (!section.planner) section.planner = new Planner();
    self.postMessage(runSectionJob(section.planner, job, section.memo));
    return;
  }
  latest = Math.max(latest, job.id);
  try {
    await ready;
    if (!planner) planner = new Planner();
    await runPairJob(planner, job, (msg, tr) => self.postMessage(msg, tr), () => job.id === latest);
  } catch (err) {
    self.postMessage({ id: job.id, kind: 'error', error: String(err && err.message ? err.message : err) });
  }
};
