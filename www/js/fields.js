// One map's fields, computed by the wasm library: shared by the worker and the main-thread
// fallback (no DOM, no page state here). Two phases, so that a plan with the learned or the
// Gaussian field is installed before the exact heat kernel (only drawn) is ready:
//   computePlan -> {id, field, gfield?, resampling, ms[, heat, gheat?]}   (exact: the heat comes with it)
//   computeHeat -> {id, heatOnly: true, heat, gheat?, ms}
// A job carries its map's size and robot radius (`width`, `height`, `radius`); every array has
// the length the library gives for that map (its geometry's fieldLen and cells). The Gaussian
// side of the side-by-side view (`gfield`, `gheat`) is computed only when `job.compare` is set
// (or the field is the Gaussian one, whose field it is anyway).

function setMap(planner, job) {
  planner.set_map_sized(job.width, job.height, job.radius, job.mask, job.goals, job.startsKind, job.starts);
}

/** The score field that drives the particles, and the Gaussian one for the side-by-side view. */
export function computePlan(planner, job) {
  const t0 = performance.now();
  setMap(planner, job);
  const res = { id: job.id };
  if (job.field === 'exact') {
    planner.set_field('exact');
    planner.compute_heat();
    planner.compute_field();
    res.heat = planner.export_heat();
    if (job.compare) res.gheat = planner.export_gaussian_heat();
  } else {
    if (job.field === 'learned-gaussian' && !planner.has_learned_gaussian()) {
      if (!job.weights) throw new Error('learned-gaussian: the weights were not handed over');
      planner.load_weights('learned-gaussian', job.weights);
    }
    planner.set_field(job.field);
    planner.compute_field();
  }
  // How the learned fields saw a map of another size (null otherwise): the page says so.
  res.resampling = planner.resampling();
  res.field = planner.export_field();
  if (job.field === 'gaussian') {
    if (job.compare) res.gfield = res.field.slice();
  } else if (job.compare) {
    planner.set_field('gaussian');
    planner.compute_field();
    res.gfield = planner.export_field();
  }
  res.ms = performance.now() - t0;
  return res;
}

/** The exact heat kernel of the map (for the overlays); `fresh` = set the map first. */
export function computeHeat(planner, job, fresh = false) {
  const t0 = performance.now();
  if (fresh) setMap(planner, job);
  planner.compute_heat();
  const res = { id: job.id, heatOnly: true, heat: planner.export_heat(), ms: 0 };
  if (job.compare) res.gheat = planner.export_gaussian_heat();
  res.ms = performance.now() - t0;
  return res;
}

export function transfers(res) {
  return [res.field, res.gfield, res.heat, res.gheat].filter(Boolean).map((a) => a.buffer);
}
