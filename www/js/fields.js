// One map's fields, computed by the wasm library: shared by the worker and the main-thread
// fallback (no DOM, no page state here). Two phases, so that a plan is installed before the
// exact heat kernel (only drawn) is exported or, for the learned and Gaussian fields, computed:
//   computePlan -> {id, field, gfield?, resampling, ms[, heat, gheat?]}   (exact with `withHeat`:
//                  the heat comes with it; without, exportHeat sends the heat it computed)
//   computeHeat -> {id, heatOnly: true, heat, gheat?, ms}
//   exportHeat  -> the same, of the heat computePlan left in the planner (exact)
// A job carries its map's size and robot radius (`width`, `height`, `radius`); every array has
// the length the library gives for that map (its geometry's fieldLen and cells). The Gaussian
// side of the side-by-side view (`gfield`, `gheat`) is computed only when `job.compare` is set
// (or the field is the Gaussian one, whose field it is anyway).

/** A clock shared by the page and its workers (ms since the epoch): the re-plan's timeline. */
export function clock() {
  return performance.timeOrigin + performance.now();
}

function setMap(planner, job) {
  planner.set_map_sized(job.width, job.height, job.radius, job.mask, job.goals, job.startsKind, job.starts);
}

/**
 * The score field that drives the particles, and the Gaussian one for the side-by-side view;
 * `withHeat`: the exact field's heat kernel comes with it (otherwise call exportHeat next).
 */
export function computePlan(planner, job, withHeat = true) {
  const t0 = performance.now();
  const marks = { start: clock() };
  setMap(planner, job);
  marks.map = clock();
  const res = { id: job.id, marks };
  if (job.field === 'learned-gaussian' && !planner.has_learned_gaussian()) {
    if (!job.weights) throw new Error('learned-gaussian: the weights were not handed over');
    planner.load_weights('learned-gaussian', job.weights);
  }
  planner.set_field(job.field);
  if (planner.field_uses_heat(job.field)) {
    planner.compute_heat();
    marks.heat = clock();
    planner.compute_field();
    marks.field = clock();
    if (withHeat) Object.assign(res, heatOf(planner, job));
  } else {
    planner.compute_field();
    marks.field = clock();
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
  marks.done = clock();
  return res;
}

/** The exact heat kernel of the map (for the overlays); `fresh` = set the map first. */
export function computeHeat(planner, job, fresh = false) {
  const t0 = performance.now();
  if (fresh) setMap(planner, job);
  planner.compute_heat();
  const res = { id: job.id, heatOnly: true, ...heatOf(planner, job), ms: 0 };
  res.ms = performance.now() - t0;
  return res;
}

/** The heat kernel computePlan(planner, job, false) computed for an exact field. */
export function exportHeat(planner, job) {
  const t0 = performance.now();
  const res = { id: job.id, heatOnly: true, ...heatOf(planner, job), ms: 0 };
  res.ms = performance.now() - t0;
  return res;
}

function heatOf(planner, job) {
  const res = { heat: planner.export_heat() };
  if (job.compare) res.gheat = planner.export_gaussian_heat();
  return res;
}

export function transfers(res) {
  return [res.field, res.gfield, res.heat, res.gheat].filter(Boolean).map((a) => a.buffer);
}
