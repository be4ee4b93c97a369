// One map's fields, computed by the wasm library: shared by the worker and the main-thread
// fallback (no DOM, no page state here).

/** Compute everything the page draws and runs for one map snapshot. */
export function computeFields(planner, job) {
  const t0 = performance.now();
  planner.set_map(job.mask, job.goals, job.startsKind, job.starts);
  planner.set_field(job.field);
  planner.compute_heat();
  const tHeat = performance.now();
  planner.compute_field();
  const field = planner.export_field();
  const heat = planner.export_heat();
  const gheat = planner.export_gaussian_heat();
  let gfield = field;
  if (job.field !== 'gaussian') {
    planner.set_field('gaussian');
    planner.compute_field();
    gfield = planner.export_field();
  }
  const t1 = performance.now();
  return { id: job.id, field, heat, gheat, gfield, ms: t1 - t0, heatMs: tHeat - t0 };
}
