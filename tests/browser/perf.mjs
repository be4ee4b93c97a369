// Measure the page in headless chromium: frame rate with 10,000 particles, and re-plan latency
// (pointer edit -> new field installed and the run restarted, performance.now in the page) for
// the exact, Gaussian and learned fields. Writes out/perf.json (out/perf-SIDE.json for SIDE != 64).
// Run: node perf.mjs; SIDE=256 node perf.mjs measures the same narrow-door map magnified to
// 256 x 256 (a version 2 scenario); FIELDS=exact limits the re-plan fields.
import fs from 'node:fs';
import { fileURLToPath } from 'node:url';
import { launch } from './browser.mjs';
import { serve } from '../../scripts/serve.mjs';

const OUT = fileURLToPath(new URL('./out/', import.meta.url));
fs.mkdirSync(OUT, { recursive: true });
// WWW=dir measures another copy of the page (e.g. a build of another commit, to compare two builds
// in one sitting).
const WWW = process.env.WWW || fileURLToPath(new URL('../../www/', import.meta.url));
const SIDE = Number(process.env.SIDE || 64);
const K = SIDE / 64; // the paper map's coordinates, magnified
const FIELDS = (process.env.FIELDS || 'exact,gaussian,learned').split(',');
const SCENARIO = {
  ...(SIDE === 64 ? { size: 64 } : { version: 2, size: [SIDE, SIDE] }),
  name: `perf-narrow-door-${SIDE}`,
  obstacles: [{ rect: [30, 0, 4, 28].map((v) => v * K) }, { rect: [30, 35, 4, 29].map((v) => v * K) }],
  goals: [[52 * K, 32 * K]], starts: { rect: [4, 4, 20, 56].map((v) => v * K) }, particles: 10000, seed: 5,
};

/** Per key, the median of the values of a list of objects. */
function medians(list) {
  const out = {};
  for (const k of new Set(list.flatMap((o) => Object.keys(o)))) {
    const v = list.map((o) => o[k]).filter((x) => x !== undefined).sort((a, b) => a - b);
    out[k] = v[v.length >> 1];
  }
  return out;
}

const server = await serve(WWW, 0);
const base = `http://127.0.0.1:${server.address().port}/`;
const { context, close } = await launch();
const page = context.pages()[0] || (await context.newPage());
page.on('pageerror', (e) => console.log('pageerror', e.message));
const result = { userAgent: await page.evaluate(() => navigator.userAgent), side: SIDE };
try {
  await page.goto(`${base}?scenario=${encodeURIComponent(JSON.stringify(SCENARIO))}&speed=4`);
  await page.waitForFunction(() => window.heatplan?.ready && window.heatplan.state().planVersion >= 1 && window.heatplan.state().particles === 10000, null, { timeout: 180000 });
  result.firstPlan = await page.evaluate(() => window.heatplan.replans()[0]);
  await page.evaluate(() => {
    window.heatplan.engine.autoRestart = true; // keep running for the measurement
    window.heatplan.engine.holdMs = 0;
  });
  // VIEW=plots (or another teaching view of js/teach.js) measures the page with that view on.
  result.view = process.env.VIEW || 'map';
  if (process.env.VIEW) await page.evaluate((v) => window.heatplan.teach().setView(v), process.env.VIEW);
  // Let the U-net warm-up (its own worker, at idle) finish before timing frames.
  await page.waitForFunction(() => !window.heatplan.engine.hasLearned || (window.heatplan.engine.svc.warm && typeof window.heatplan.engine.svc.warm === 'object'), null, { timeout: 180000 });
  result.learnedWarmUp = await page.evaluate(() => window.heatplan.engine.svc.warm);
  result.loadAverage = (await import('node:os')).loadavg();
  // Frame rate over 5 s of running (the run loops), at 4 and at 2 iterations per frame.
  const measure = (speed) => page.evaluate((speed) => new Promise((resolve) => {
    window.heatplan.engine.speed = speed;
    window.heatplan.engine.play();
    const times = [];
    const t0 = performance.now();
    const tick = (t) => {
      times.push(t);
      if (t - t0 < 5000) requestAnimationFrame(tick);
      else {
        const gaps = times.slice(1).map((v, i) => v - times[i]).sort((a, b) => a - b);
        const pf = window.heatplan.perf();
        const work = pf.work.slice().sort((a, b) => a - b);
        const step = pf.step.slice().sort((a, b) => a - b);
        const draw = pf.draw.slice().sort((a, b) => a - b);
        resolve({
          frames: times.length - 1, seconds: (times[times.length - 1] - times[0]) / 1000,
          fps: (times.length - 1) / ((times[times.length - 1] - times[0]) / 1000),
          medianFrameMs: gaps[gaps.length >> 1], p95FrameMs: gaps[Math.floor(gaps.length * 0.95)],
          medianWorkMs: work[work.length >> 1], p95WorkMs: work[Math.floor(work.length * 0.95)],
          medianStepMs: step[step.length >> 1], p95StepMs: step[Math.floor(step.length * 0.95)],
          medianDrawMs: draw[draw.length >> 1], p95DrawMs: draw[Math.floor(draw.length * 0.95)],
          particles: window.heatplan.state().particles, iterationsPerFrame: speed,
        });
      }
    };
    requestAnimationFrame(tick);
  }), speed);
  result.fps10k = await measure(4);
  console.log('frame rate', JSON.stringify(result.fps10k));
  result.fps10kSpeed2 = await measure(2);
  console.log('frame rate', JSON.stringify(result.fps10kSpeed2));
  result.loadAverageAfter = (await import('node:os')).loadavg();
  if (process.env.FPS_ONLY) throw new Error('FPS_ONLY');

  // Re-plan latency: goal moves with the goal tool, one at a time, for each field.
  const box = await page.locator('#map').boundingBox();
  const at = (x, y) => [box.x + ((x * K) / SIDE) * box.width, box.y + ((y * K) / SIDE) * box.height];
  result.replan = {};
  for (const field of FIELDS) {
    const v0 = await page.evaluate(() => window.heatplan.state().planVersion);
    const ok = await page.evaluate(async (field) => {
      if (window.heatplan.engine.fieldKind === field) return 'same';
      try {
        window.heatplan.engine.setField(field);
      } catch (e) {
        return String(e.message);
      }
      return true;
    }, field);
    if (ok !== true && ok !== 'same') {
      result.replan[field] = { error: ok };
      continue;
    }
    if (ok === true) await page.waitForFunction((v0) => window.heatplan.state().planVersion > v0 || window.heatplan.state().error, v0, { timeout: 180000 });
    const err = await page.evaluate(() => window.heatplan.state().error);
    if (err) {
      result.replan[field] = { error: err };
      continue;
    }
    await page.keyboard.press('g');
    const superseded0 = await page.evaluate(() => window.heatplan.engine.svc.superseded ?? 0);
    const samples = [];
    let goal = [52, 32];
    for (let k = 0; k < 6; k++) {
      const next = [50 + (k % 2 ? 4 : -2), 26 + k * 2];
      const n0 = await page.evaluate(() => window.heatplan.replans().length);
      const [x0, y0] = at(goal[0], goal[1]);
      const [x1, y1] = at(next[0], next[1]);
      await page.mouse.move(x0, y0);
      await page.mouse.down();
      await page.mouse.move(x1, y1, { steps: 2 });
      await page.mouse.up();
      goal = next;
      await page.waitForFunction((n0) => window.heatplan.replans().length > n0 && !window.heatplan.state().planning, n0, { timeout: 180000 });
      const r = await page.evaluate(() => window.heatplan.replans().slice(-1)[0]);
      samples.push(r);
    }
    // Plans of the goal moves' intermediate positions dropped midway for the next one's.
    const superseded = (await page.evaluate(() => window.heatplan.engine.svc.superseded ?? 0)) - superseded0;
    // A brush stroke, too.
    await page.keyboard.press('b');
    const n0 = await page.evaluate(() => window.heatplan.replans().length);
    const [sx, sy] = at(10, 20);
    const [ex, ey] = at(20, 20);
    await page.mouse.move(sx, sy);
    await page.mouse.down();
    await page.mouse.move(ex, ey, { steps: 6 });
    await page.mouse.up();
    await page.waitForFunction((n0) => window.heatplan.replans().length > n0 && !window.heatplan.state().planning, n0, { timeout: 180000 });
    const stroke = await page.evaluate((n0) => window.heatplan.replans().slice(n0), n0);
    await page.keyboard.press('z');
    const ms = samples.map((s) => s.ms).sort((a, b) => a - b);
    result.replan[field] = {
      goalMoveMs: { median: ms[ms.length >> 1], max: ms[ms.length - 1], all: ms.map((v) => +v.toFixed(1)) },
      computeMs: samples.map((s) => +s.computeMs.toFixed(1)),
      // What the page adds to the worker's compute (waits, messages, installing): less
      // sensitive to the load of the machine than the re-plan itself.
      overheadMs: (() => {
        const o = samples.map((s) => s.ms - s.computeMs).sort((a, b) => a - b);
        return { median: +o[o.length >> 1].toFixed(1), all: o.map((v) => +v.toFixed(1)) };
      })(),
      strokeMs: stroke.map((s) => +s.ms.toFixed(1)),
      strokeSinceFirstEditMs: stroke.map((s) => +s.sinceFirstEdit.toFixed(1)),
      mode: samples[0].mode,
      superseded,
      // Where the time of a goal move's re-plan goes (the engine's timeline, ms): the median
      // of each phase, and every sample's.
      phasesMedian: medians(samples.map((s) => s.phases || {})),
      phases: samples.map((s) => s.phases),
    };
    console.log('re-plan', field, JSON.stringify(result.replan[field]));
  }
} finally {
  await close();
  server.close();
}
const outFile = `${OUT}perf${SIDE === 64 ? '' : `-${SIDE}`}.json`;
fs.writeFileSync(outFile, JSON.stringify(result, null, 2));
console.log(`wrote ${outFile}`);
