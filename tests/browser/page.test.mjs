// The demo page in Debian's chromium, driven by playwright-core:
//  1. load ?scenario= with two goals, one sealed; wait for the run to finish; >= 95% of the
//     particles reach the reachable goal, none the sealed one, none ends inside an obstacle;
//  2. draw an obstacle with the pointer: the plan changes (new field, new run), still safe;
//     the Gaussian-diffusion baseline's U-net (weights fetched on demand) plans on the same map;
//  3. the drawn map survives a reload (it lives in the URL); a bad import keeps the map;
//  4. window.heatplan.state() answers while the wasm loads (phase 'loading'); a wrong type for a
//     string parameter is a JS Error; u64 seeds stay exact; dragging a start rectangle over a
//     6 px corridor leaves the page answering;
//  5. screenshots in tests/browser/out/.
// Run: node page.test.mjs (after `make wasm`). Exit code 0 = pass.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import { fileURLToPath } from 'node:url';
import { launch, checks, pageErrors } from './browser.mjs';
import { serve } from '../../scripts/serve.mjs';

const OUT = fileURLToPath(new URL('./out/', import.meta.url));
fs.mkdirSync(OUT, { recursive: true });
const WWW = fileURLToPath(new URL('../../www/', import.meta.url));

export const SEALED = {
  name: 'browser-test-two-goals-one-sealed',
  size: 64,
  obstacles: [{ rect: [36, 34, 28, 3] }, { rect: [36, 34, 3, 30] }],
  goals: [[14, 14], [52, 50]],
  starts: { rect: [4, 40, 26, 20] },
  particles: 2000,
  seed: 11,
};

const { log, check, finish } = checks('page');

/** Independent check in the page: how many particles sit on an obstacle cell. */
async function particlesInObstacles(page) {
  return page.evaluate(() => {
    const pos = window.heatplan.positions();
    const mask = window.heatplan.obstacles();
    let n = 0;
    for (let i = 0; i < pos.length; i += 2) {
      const x = Math.floor(pos[i]);
      const y = Math.floor(pos[i + 1]);
      if (x < 0 || y < 0 || x >= 64 || y >= 64 || mask[y * 64 + x]) n++;
    }
    return n;
  });
}

async function waitDone(page, minPlan = 1, timeout = 90000) {
  await page.waitForFunction(
    (minPlan) => {
      const s = window.heatplan && window.heatplan.ready && window.heatplan.state();
      return s && s.planVersion >= minPlan && s.done && !s.planning;
    },
    minPlan,
    { timeout, polling: 100 },
  );
  return page.evaluate(() => window.heatplan.state());
}

/** Client coordinates of map point (x, y) in cells. */
async function mapPoint(page, x, y) {
  const r = await page.locator('#map').boundingBox();
  return [r.x + (x / 64) * r.width, r.y + (y / 64) * r.height];
}

async function main() {
  const server = await serve(WWW, 0);
  const base = `http://127.0.0.1:${server.address().port}/`;
  const { context, close } = await launch();
  const page = context.pages()[0] || (await context.newPage());
  const errors = pageErrors(page);

  try {
    const url = `${base}?scenario=${encodeURIComponent(JSON.stringify(SEALED))}&speed=8`;
    await page.goto(url);

    let first;
    await check('window.heatplan.state() answers while the wasm is still loading', async () => {
      const slow = await context.newPage();
      slow.on('pageerror', (e) => errors.push(`slow: ${e.message}`));
      let release;
      const gate = new Promise((r) => (release = r));
      await slow.route('**/heatplan_bg.wasm', async (route) => {
        await gate;
        await route.continue();
      });
      await slow.goto(url, { waitUntil: 'commit' });
      // Before any module ran (the stub in index.html), then with app.js loaded but no wasm yet.
      await slow.waitForFunction(() => !!window.heatplan, null, { timeout: 20000 });
      const early = await slow.evaluate(() => window.heatplan.state());
      assert.equal(early && early.phase, 'loading', JSON.stringify(early));
      await slow.waitForFunction(() => window.heatplan && window.heatplan.engine, null, { timeout: 20000 });
      const s = await slow.evaluate(() => window.heatplan.state());
      log('state while loading', JSON.stringify(s));
      assert.equal(s.phase, 'loading');
      assert.equal(s.ready, false);
      release();
      await slow.waitForFunction(() => window.heatplan.ready && window.heatplan.state().phase !== 'loading', null, { timeout: 60000 });
      const after = await slow.evaluate(() => window.heatplan.state());
      assert.ok(['idle', 'planning', 'running', 'done'].includes(after.phase), after.phase);
      await slow.close();
    });

    await check('run on two goals, one sealed: >= 95% reach the reachable goal, none the sealed one, none in an obstacle', async () => {
      first = await waitDone(page);
      log('state', JSON.stringify(first));
      assert.equal(first.particles, SEALED.particles);
      assert.ok(first.reachedPerGoal[0] >= 0.95 * first.particles, `reached A: ${first.reachedPerGoal[0]} of ${first.particles}`);
      assert.equal(first.reachedPerGoal[1], 0, 'nobody reaches the sealed goal B');
      assert.equal(first.inObstacle, 0);
      assert.equal(await particlesInObstacles(page), 0);
      const status = await page.evaluate(() => window.heatplan.statusText());
      log('status line:', status);
      assert.match(status, /goal B is sealed off/i);
      assert.equal(first.phase, 'done');
      const trail = await page.evaluate(() => window.heatplan.controller.log.map((t) => t.to));
      for (const phase of ['idle', 'planning', 'running', 'done']) assert.ok(trail.includes(phase), `the controller went through ${phase}: ${trail}`);
      assert.equal(first.totalIterations, await page.evaluate(() => window.heatplan.limits().totalIterations));
    });

    await check('a wrong type for a string parameter of the wasm API is a JS Error naming it', async () => {
      const r = await page.evaluate(() => {
        const out = [];
        const p = window.heatplan.engine.main;
        for (const f of [() => p.set_field(42), () => p.set_rule({}), () => p.load_scenario(7), () => window.heatplan.engine.probe.scenario_json('x', 10, 1.5, false)]) {
          try {
            f();
            out.push('no error');
          } catch (e) {
            out.push(`${e instanceof Error}:${e.message}`);
          }
        }
        return out;
      });
      log('wrong types:', JSON.stringify(r));
      assert.match(r[0], /^true:field: expected a string, got number/);
      assert.match(r[1], /^true:rule: expected a string, got object/);
      assert.match(r[2], /^true:json: expected a string, got number/);
      assert.match(r[3], /^true:seed: the number 1.5 is not an exact/);
      assert.equal((await page.evaluate(() => window.heatplan.state())).error, null, 'the page goes on');
    });

    await check('u64 seeds round-trip exactly through the page', async () => {
      // A seed beyond 2^53 in the scenario text (JSON.stringify of a JS number could not hold it).
      const big = JSON.stringify({ ...SEALED, particles: 200 }).replace('"seed":11', '"seed":18446744073709551615');
      await page.evaluate((t) => window.heatplan.load(t), big);
      assert.equal((await page.evaluate(() => window.heatplan.state())).seed, '18446744073709551615');
      assert.match(await page.evaluate(() => window.heatplan.scenario()), /"seed": 18446744073709551615\b/);
      await page.evaluate(() => window.heatplan.setSeed('9007199254740993'));
      assert.equal((await page.evaluate(() => window.heatplan.state())).seed, '9007199254740993');
      assert.match(await page.evaluate(() => window.heatplan.scenario()), /"seed": 9007199254740993\b/);
      await page.evaluate(() => window.heatplan.setSeed(2n ** 53n + 1n));
      assert.equal((await page.evaluate(() => window.heatplan.state())).seed, '9007199254740993');
      const bad = await page.evaluate(() => {
        try {
          window.heatplan.setSeed(2 ** 53 + 2);
          return 'no error';
        } catch (e) {
          return e.message;
        }
      });
      assert.match(bad, /^seed: the number .* is not an exact/);
      // Back to the test's scenario (the version is read before the load: the plan may finish
      // before a read after it).
      const before = await page.evaluate(() => window.heatplan.state().planVersion);
      await page.evaluate((t) => window.heatplan.load(t), JSON.stringify(SEALED));
      await waitDone(page, before + 1);
    });
    await page.screenshot({ path: `${OUT}sealed-done.png` });

    await check('the Gaussian-diffusion U-net (fetched weights) plans on the same map and is drawn to the sealed goal', async () => {
      const v = await page.evaluate(() => window.heatplan.state().planVersion);
      await page.selectOption('#field', 'learned-gaussian');
      const g = await waitDone(page, v + 1);
      log('gaussian state', JSON.stringify(g));
      assert.equal(await page.evaluate(() => window.heatplan.engine.fields.kind), 'learned-gaussian');
      assert.equal(g.particles, SEALED.particles);
      assert.equal(await particlesInObstacles(page), 0, 'the reject rule still keeps particles out of obstacles');
      // Blind to the insulators, the Gaussian kernel pulls particles toward the sealed goal too:
      // fewer reach A than with the heat kernel.
      assert.ok(g.reachedPerGoal[0] < first.reachedPerGoal[0] - 0.1 * g.particles, `Gaussian reached A ${g.reachedPerGoal[0]}, heat ${first.reachedPerGoal[0]}`);
      assert.match(await page.textContent('#map-caption'), /Gaussian-diffusion baseline/);
      await page.screenshot({ path: `${OUT}sealed-gaussian.png` });
      const v2 = await page.evaluate(() => window.heatplan.state().planVersion);
      await page.selectOption('#field', 'exact');
      await waitDone(page, v2 + 1);
    });

    await check('drawing an obstacle with the pointer re-plans', async () => {
      const before = await page.evaluate(() => {
        const f = window.heatplan.engine.fields.field;
        let h = 0;
        for (let i = 0; i < f.length; i += 7) h = (h * 31 + Math.round(f[i] * 1e4)) | 0;
        return { state: window.heatplan.state(), hash: h, obstacles: window.heatplan.obstacles().reduce((a, b) => a + b, 0) };
      });
      // Brush a wall across the left part of the map, between the start region and goal A,
      // leaving a way round on the right.
      await page.keyboard.press('b');
      const [x0, y0] = await mapPoint(page, 2, 28);
      const [x1, y1] = await mapPoint(page, 24, 28);
      await page.mouse.move(x0, y0);
      await page.mouse.down();
      await page.mouse.move(x1, y1, { steps: 12 });
      await page.mouse.up();
      const after = await waitDone(page, before.state.planVersion + 1);
      const now = await page.evaluate(() => {
        const f = window.heatplan.engine.fields.field;
        let h = 0;
        for (let i = 0; i < f.length; i += 7) h = (h * 31 + Math.round(f[i] * 1e4)) | 0;
        return { hash: h, obstacles: window.heatplan.obstacles().reduce((a, b) => a + b, 0), replans: window.heatplan.replans() };
      });
      log('after stroke', JSON.stringify(after));
      log('re-plans (ms):', now.replans.map((r) => r.ms.toFixed(1)).join(', '));
      assert.ok(now.obstacles > before.obstacles + 20, `the stroke added obstacle cells (${before.obstacles} -> ${now.obstacles})`);
      assert.notEqual(now.hash, before.hash, 'the score field changed');
      assert.ok(after.planVersion > before.state.planVersion, 'a new plan was installed');
      assert.equal(after.inObstacle, 0);
      assert.equal(await particlesInObstacles(page), 0, 'no particle inside the new wall either');
      assert.equal(after.reachedPerGoal[1], 0);
      assert.ok(after.reachedPerGoal[0] >= 0.9 * after.particles, `reached A after the stroke: ${after.reachedPerGoal[0]}`);
      assert.match(page.url(), /[?&#]scenario=/, 'the edited map is in the URL');
    });
    await page.screenshot({ path: `${OUT}after-stroke.png` });

    await check('a bad import shows the validation message and keeps the map', async () => {
      const before = await page.evaluate(() => window.heatplan.obstacles().join(''));
      await page.setInputFiles('#import', { name: 'bad.json', mimeType: 'application/json', buffer: Buffer.from(JSON.stringify({ ...SEALED, size: 32 })) });
      await page.waitForFunction(() => !document.getElementById('message').hidden);
      const msg = await page.textContent('#message');
      log('import message:', msg);
      assert.match(msg, /size: must be 64/);
      assert.equal(await page.evaluate(() => window.heatplan.obstacles().join('')), before);
    });

    await check('export JSON and save PNG download the scenario and the canvas', async () => {
      const [json] = await Promise.all([page.waitForEvent('download'), page.click('#export')]);
      await json.saveAs(`${OUT}exported.json`);
      const sc = JSON.parse(fs.readFileSync(`${OUT}exported.json`, 'utf8'));
      assert.equal(sc.size, 64);
      assert.equal(sc.mask.length, 64);
      assert.deepEqual(sc.goals, SEALED.goals);
      const cells = sc.mask.join('').split('').filter((c) => c === '#').length;
      assert.equal(cells, await page.evaluate(() => window.heatplan.obstacles().reduce((a, b) => a + b, 0)));
      const [png] = await Promise.all([page.waitForEvent('download'), page.click('#png')]);
      await png.saveAs(`${OUT}canvas.png`);
      const bytes = fs.readFileSync(`${OUT}canvas.png`);
      assert.equal(bytes.subarray(1, 4).toString(), 'PNG');
      assert.ok(bytes.length > 2000);
    });

    await check('the drawn map survives a reload', async () => {
      await page.waitForTimeout(400); // the URL is written 250 ms after the last edit
      const before = await page.evaluate(() => window.heatplan.obstacles().join(''));
      await page.reload();
      await page.waitForFunction(() => window.heatplan && window.heatplan.ready && window.heatplan.state().planVersion >= 1);
      assert.equal(await page.evaluate(() => window.heatplan.obstacles().join('')), before);
    });

    await check('keyboard: space pauses and plays, r resets', async () => {
      await page.evaluate(() => window.heatplan.engine.play());
      await page.locator('#map').focus();
      await page.keyboard.press(' ');
      assert.equal(await page.evaluate(() => window.heatplan.state().running), false);
      await page.keyboard.press(' ');
      assert.equal(await page.evaluate(() => window.heatplan.state().running), true);
      await page.waitForFunction(() => window.heatplan.state().iterationsDone > 20);
      const before = await page.evaluate(() => window.heatplan.state().iterationsDone);
      await page.keyboard.press('r');
      // The reset may take a frame or two to land on a loaded machine, and the run goes on at
      // 8 iterations a frame: the count drops below where it was (a bound of 20 iterations
      // missed the reset when the check reached the page a few frames late).
      await page.waitForFunction((b) => window.heatplan.state().iterationsDone < b, before, { timeout: 10000 });
    });

    await check('the landing preset plays by itself, but not with reduced motion', async () => {
      await page.goto(base);
      await page.waitForFunction(() => window.heatplan?.ready && window.heatplan.state().planVersion >= 1);
      await page.waitForFunction(() => window.heatplan.state().iterationsDone > 10, null, { timeout: 20000 });
      const reduced = await context.newPage();
      await reduced.emulateMedia({ reducedMotion: 'reduce' });
      await reduced.goto(base);
      await reduced.waitForFunction(() => window.heatplan?.ready && window.heatplan.state().planVersion >= 1);
      await reduced.waitForTimeout(500);
      const s = await reduced.evaluate(() => window.heatplan.state());
      await reduced.close();
      assert.equal(s.running, false);
      assert.equal(s.iterationsDone, 0);
    });

    await check('the <heat-planner> element (embed.html) plans too', async () => {
      const embed = await context.newPage();
      embed.on('pageerror', (e) => errors.push(`embed: ${e.message}`));
      await embed.goto(`${base}embed.html?scenario=${encodeURIComponent(JSON.stringify({ ...SEALED, particles: 500 }))}&speed=8`);
      await embed.waitForFunction(() => {
        const s = window.heatplan && window.heatplan.state();
        return s && s.planVersion >= 1 && s.done;
      }, null, { timeout: 90000 });
      const s = await embed.evaluate(() => window.heatplan.state());
      await embed.screenshot({ path: `${OUT}embed.png` });
      await embed.close();
      assert.equal(s.particles, 500);
      assert.ok(s.reachedPerGoal[0] >= 475, `embed: reached A ${s.reachedPerGoal[0]}`);
      assert.equal(s.reachedPerGoal[1], 0);
    });

    await check('dragging a start rectangle over a 6 px corridor does not freeze the page', async () => {
      await page.goto(`${base}?speed=8&autoplay=0`);
      await page.waitForFunction(() => window.heatplan?.ready && window.heatplan.state().planVersion >= 1);
      const corridor = {
        name: 'browser-test-corridor', size: 64,
        obstacles: [{ rect: [10, 8, 44, 21] }, { rect: [10, 35, 44, 21] }],
        goals: [[60, 32]], starts: { rect: [1, 2, 6, 60] }, particles: 20000, seed: 3,
      };
      const v = await page.evaluate((c) => {
        window.heatplan.load(c);
        return window.heatplan.state().planVersion;
      }, corridor);
      await page.waitForFunction((v) => window.heatplan.state().planVersion > v, v, { timeout: 60000 });
      await page.evaluate(() => window.heatplan.engine.pause()); // the next plan waits at its start positions
      await page.keyboard.press('a');
      const before = await page.evaluate(() => window.heatplan.state().planVersion);
      // Over the corridor (rows 29..35) and both walls: the valid start points form a thin line.
      const [x0, y0] = await mapPoint(page, 16, 20);
      const [x1, y1] = await mapPoint(page, 44, 44);
      await page.mouse.move(x0, y0);
      await page.mouse.down();
      await page.mouse.move(x1, y1, { steps: 10 });
      await page.mouse.up();
      const t0 = Date.now();
      const answer = await Promise.race([
        page.evaluate(() => window.heatplan.state()),
        new Promise((r) => setTimeout(() => r(null), 1000)),
      ]);
      log(`state() after the drag answered in ${Date.now() - t0} ms`);
      assert.ok(answer, 'the page did not answer state() within a second of the drag');
      const starts = await page.evaluate(() => window.heatplan.engine.starts);
      assert.ok(starts && starts.rect && starts.rect[1] < 29 && starts.rect[1] + starts.rect[3] > 35, JSON.stringify(starts));
      await page.waitForFunction((b) => window.heatplan.state().planVersion > b && window.heatplan.state().particles > 0, before, { timeout: 60000, polling: 100 });
      const s = await page.evaluate(() => window.heatplan.state());
      assert.equal(s.error, null);
      assert.equal(s.particles, corridor.particles);
      const ys = await page.evaluate(() => window.heatplan.engine.main.positions().filter((_, i) => i % 2 === 1));
      assert.ok(ys.every((y) => y > 29 && y < 35), 'every particle starts in the corridor');
      await page.screenshot({ path: `${OUT}corridor-start.png` });
    });

    await check('no uncaught errors on the page', async () => {
      assert.deepEqual(errors, []);
    });
  } finally {
    await close();
    server.close();
  }
  finish();
}

await main();
