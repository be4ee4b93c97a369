// The teaching views' work off the main thread, shared by their worker
// (teach-worker.js) and the main-thread fallback. No DOM here.
// Two fields (js/pair.js): the second field of the pair, then the per-cell angle between the two
// fields level by level (the library's compare(); the current level first):
//   in:  {id, map: {width, height, radius, mask, goals, startsKind, starts}, a, b, levels, weights?}
//   out: {id, kind: 'field', field, gheat?} then {id, kind: 'compare', level, error (NaN = not compared), summary}
// The cross-section (js/section.js): the heat along a line (the library's cross_section(); the
// map, and so its heat kernel, only when it changed: a 512 x 512 map's heat takes seconds):
//   in:  {id, kind: 'section', key, mapVersion, map?, level, line: [ax, ay, bx, by], samples}
//   out: {id, kind: 'section', key, profile: {distance, insulator, gaussian, obstacle}} or {..., error}

/** Run `job` on `planner`; `post(message, transfers)`; `current()` false once a newer job came. */
export async function runPairJob(planner, job, post, current) {
  if (job.weights && !planner.has_learned_gaussian()) planner.load_weights('learned-gaussian', job.weights);
  const m = job.map;
  planner.set_map_sized(m.width, m.height, m.radius, m.mask, m.goals, m.startsKind, m.starts);
  planner.set_field(job.b);
  planner.compute_field();
  const field = planner.export_field();
  // The plain Gaussian kernel, the heat drawn under a Gaussian field B.
  const gheat = job.b === 'gaussian' || job.b === 'learned-gaussian' ? planner.export_gaussian_heat() : null;
  post({ id: job.id, kind: 'field', field, gheat }, gheat ? [field.buffer, gheat.buffer] : [field.buffer]);
  for (const level of job.levels) {
    // Let a newer job in between levels (a learned field costs a U-net pass per call).
    await new Promise((r) => setTimeout(r, 0));
    if (!current()) return;
    const r = planner.compare(job.a, job.b, level);
    const error = Float32Array.from(r.error, (v) => (v === null ? NaN : v));
    post({ id: job.id, kind: 'compare', level, error, summary: r.summary }, [error.buffer]);
  }
}

/** The cross-section job on `planner`; `memo.version`: the map version its heat is of. */
export function runSectionJob(planner, job, memo) {
  const out = { id: job.id, kind: 'section', key: job.key };
  try {
    if (job.map) {
      const m = job.map;
      memo.version = -1;
      planner.set_map_sized(m.width, m.height, m.radius, m.mask, m.goals, m.startsKind, m.starts);
      planner.compute_heat();
      memo.version = job.mapVersion;
    }
    if (memo.version !== job.mapVersion) throw new Error('cross-section: the map was not handed over');
    const [ax, ay, bx, by] = job.line;
    out.profile = planner.cross_section(job.level, ax, ay, bx, by, job.samples);
  } catch (e) {
    out.error = String(e && e.message ? e.message : e);
  }
  return out;
}
