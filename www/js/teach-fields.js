// The compare view's work on one map (issue 12), shared by its worker (teach-worker.js) and the
// main-thread fallback: the second field of the pair, then the per-cell angle between the two
// fields level by level (the library's compare(); the current level first). No DOM here.
//   in:  {id, map: {width, height, radius, mask, goals, startsKind, starts}, a, b, levels, weights?}
//   out: {id, kind: 'field', field} then {id, kind: 'compare', level, error (NaN = not compared), summary}

/** Run `job` on `planner`; `post(message, transfers)`; `current()` false once a newer job came. */
export async function runPairJob(planner, job, post, current) {
  if (job.weights && !planner.has_learned_gaussian()) planner.load_weights('learned-gaussian', job.weights);
  const m = job.map;
  planner.set_map_sized(m.width, m.height, m.radius, m.mask, m.goals, m.startsKind, m.starts);
  planner.set_field(job.b);
  planner.compute_field();
  const field = planner.export_field();
  post({ id: job.id, kind: 'field', field }, [field.buffer]);
  for (const level of job.levels) {
    // Let a newer job in between levels (a learned field costs a U-net pass per call).
    await new Promise((r) => setTimeout(r, 0));
    if (!current()) return;
    const r = planner.compare(job.a, job.b, level);
    const error = Float32Array.from(r.error, (v) => (v === null ? NaN : v));
    post({ id: job.id, kind: 'compare', level, error, summary: r.summary }, [error.buffer]);
  }
}
