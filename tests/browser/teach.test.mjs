// The teaching views of the page in Debian's chromium, driven by playwright-core. Each
// check reads what the view shows through window.heatplan.state().teach AND reads back pixels of
// its canvas:
//  1. the level scrubber: a finished run, the end of level 10 shown again (its snapshot, drawn in
//     the moving colour) without restarting the run; arrow keys step it; the forward process's
//     heat time steps level by level, forwards and back;
//  2. the cross-section: a line dragged across a sealing wall: the insulator heat is zero in and
//     behind the wall, the plain Gaussian's is not; both curves and the wall shading are drawn;
//     the log scale; the drawing tools get none of the drag;
//  3. two fields side by side: field B's run in lockstep with the page's, the angle summary from
//     compare(); exact vs exact agrees everywhere (the blue end of the scale is drawn);
//  4. live plots: the history's length and last point, the per-goal shares, their colours;
//  5. presentation mode: five steps by PageDown / arrows, each its preset, overlay and sentence;
//     the Gaussian walk crosses walls and the insulated one does not; large type, black page;
//  7. a 390 px wide phone with touch: every view stacks without horizontal scrolling; a brush
//     stroke and a cross-section line drawn with touch events.
// Run: node teach.test.mjs (after `make wasm`). Exit code 0 = pass.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import { fileURLToPath } from 'node:url';
import { launch, checks, pageErrors } from './browser.mjs';
import { serve } from '../../scripts/serve.mjs';

const OUT = fileURLToPath(new URL('./out/', import.meta.url));
fs.mkdirSync(OUT, { recursive: true });
const WWW = fileURLToPath(new URL('../../www/', import.meta.url));

const SEALED = {
  name: 'teach-two-goals-one-sealed', size: 64,
  obstacles: [{ rect: [36, 34, 28, 3] }, { rect: [36, 34, 3, 30] }],
  goals: [[14, 14], [52, 50]],
  starts: { rect: [4, 40, 26, 20] },
  particles: 2000, seed: 11,
};
// A wall from top to bottom seals the right half; the goal is on the left.
const WALLED = {
  name: 'teach-walled', size: 64,
  obstacles: [{ rect: [30, 0, 4, 64] }],
  goals: [[15.5, 32.5]],
  starts: { rect: [4, 4, 20, 56] },
  particles: 1000, seed: 3,
};

// Not square and not the paper's size (version 2): a wall seals the right part.
const WIDE = {
  version: 2, name: 'teach-wide', size: [160, 96],
  obstacles: [{ rect: [80, 0, 8, 96] }],
  goals: [[40, 48]],
  starts: { rect: [8, 8, 60, 80] },
  particles: 1000, seed: 5,
};

// Colours the views draw (js/view.js, js/plots.js, js/section.js, js/pair.js).
const MOVING = [29, 78, 216];
const GOAL_A = [31, 157, 85];
const INSULATOR = [194, 65, 12];
const GAUSSIAN = [29, 78, 216];
const WALL_SHADE = [205, 205, 205]; // rgba(23, 24, 28, 0.22) over white
const AGREE = [44, 123, 182]; // 0 degrees on the angle scale

const { log, check, finish } = checks('teach');

const url = (base, scenario, q = '') => `${base}?scenario=${encodeURIComponent(JSON.stringify(scenario))}${q}`;
const state = (page) => page.evaluate(() => window.heatplan.state());
const teach = async (page) => (await state(page)).teach;

async function ready(page, minPlan = 1) {
  await page.waitForFunction((m) => window.heatplan?.ready && window.heatplan.state().planVersion >= m, minPlan, { timeout: 90000, polling: 100 });
}
async function waitDone(page, minPlan = 1, timeout = 120000) {
  await page.waitForFunction((m) => {
    const s = window.heatplan?.ready && window.heatplan.state();
    return s && s.planVersion >= m && s.done && !s.planning;
  }, minPlan, { timeout, polling: 100 });
  return state(page);
}

/** Pixels of the canvas `selector` within `tol` (sum of |dr|+|dg|+|db|) of `rgb`. */
async function countColour(page, selector, rgb, tol = 24) {
  return page.evaluate(([sel, rgb, tol]) => {
    const c = document.querySelector(sel);
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (Math.abs(d[i] - rgb[0]) + Math.abs(d[i + 1] - rgb[1]) + Math.abs(d[i + 2] - rgb[2]) <= tol) n++;
    return n;
  }, [selector, rgb, tol]);
}

/** Client coordinates of map point (x, y) in cells. */
async function mapPoint(page, x, y) {
  const r = await page.locator('#map').boundingBox();
  const g = await page.evaluate(() => window.heatplan.engine.geom);
  return [r.x + (x / g.width) * r.width, r.y + (y / g.height) * r.height];
}

async function mouseDrag(page, a, b, steps = 10) {
  await page.mouse.move(a[0], a[1]);
  await page.mouse.down();
  await page.mouse.move(b[0], b[1], { steps });
  await page.mouse.up();
}

/** A one-finger drag with real touch events (CDP), which the page sees as touch pointers. */
async function touchDrag(cdp, a, b, steps = 10) {
  const at = (t) => [{ x: a[0] + t * (b[0] - a[0]), y: a[1] + t * (b[1] - a[1]), id: 1 }];
  await cdp.send('Input.dispatchTouchEvent', { type: 'touchStart', touchPoints: at(0) });
  for (let i = 1; i <= steps; i++) await cdp.send('Input.dispatchTouchEvent', { type: 'touchMove', touchPoints: at(i / steps) });
  await cdp.send('Input.dispatchTouchEvent', { type: 'touchEnd', touchPoints: [] });
}

const obstacleCount = (page) => page.evaluate(() => window.heatplan.obstacles().reduce((a, b) => a + b, 0));

/** Particles (forward or planned) on obstacle cells. */
async function particlesInObstacles(page) {
  return page.evaluate(() => {
    const pos = window.heatplan.positions();
    const mask = window.heatplan.obstacles();
    const { width: w, height: h } = window.heatplan.engine.geom;
    let n = 0;
    for (let i = 0; i < pos.length; i += 2) {
      const x = Math.floor(pos[i]);
      const y = Math.floor(pos[i + 1]);
      if (x >= 0 && y >= 0 && x < w && y < h && mask[y * w + x]) n++;
    }
    return n;
  });
}

async function desktop(base, context) {
  const page = context.pages()[0] || (await context.newPage());
  const errors = pageErrors(page);

  await check('1. level scrubber: a level of a finished run again, its heat, score and snapshot, without restarting it; arrow keys; the forward heat time', async () => {
    await page.goto(url(base, SEALED, '&speed=16&view=levels'));
    const done = await waitDone(page);
    let t = done.teach;
    assert.equal(done.view, 'levels');
    assert.equal(t.scrubber.active, true);
    assert.equal(t.scrubber.following, true);
    assert.equal(t.scrubber.level, 1, 'a finished run is at level 1');
    assert.ok(await page.isChecked('#heat') && await page.isChecked('#quiver'), 'the scrubber shows the heat and the score arrows');
    await page.waitForTimeout(200);
    const blueLive = await countColour(page, '#map', MOVING, 30);
    // The end of level 10 (Home): where the particles were then, in the moving colour.
    await page.keyboard.press('Home');
    await page.waitForTimeout(300);
    t = await teach(page);
    log('scrubber at level 10', JSON.stringify(t.scrubber));
    assert.equal(t.scrubber.pinned, 10);
    assert.equal(t.scrubber.snapshot, true);
    assert.equal(t.scrubber.particles, SEALED.particles);
    const blue10 = await countColour(page, '#map', MOVING, 30);
    log(`moving-colour pixels: live ${blueLive}, snapshot of level 10 ${blue10}`);
    assert.ok(blue10 > 2000 && blue10 > 5 * blueLive, `the snapshot is drawn (${blue10} against ${blueLive})`);
    const s = await state(page);
    assert.equal(s.done, true);
    assert.equal(s.iterationsDone, s.totalIterations, 'the run was not restarted');
    assert.equal(s.planVersion, done.planVersion);
    // The snapshot is the library's, not the live positions.
    const same = await page.evaluate(() => {
      const snap = window.heatplan.engine.main.snapshot(10);
      const live = window.heatplan.positions();
      let d = 0;
      for (let i = 0; i < live.length; i++) d += Math.abs(snap[i] - live[i]);
      return d / live.length;
    });
    assert.ok(same > 1, `level 10's snapshot differs from the end of the run (mean |d| ${same.toFixed(2)} px)`);
    await page.keyboard.press('ArrowRight');
    assert.equal((await teach(page)).scrubber.pinned, 9);
    await page.keyboard.press('ArrowRight');
    await page.keyboard.press('ArrowLeft');
    assert.equal((await teach(page)).scrubber.pinned, 9);
    // The slider itself (native keys).
    await page.focus('.teach-level');
    await page.keyboard.press('End');
    await page.waitForTimeout(100);
    t = await teach(page);
    assert.equal(t.scrubber.pinned, 1);
    assert.equal(t.scrubber.value, t.scrubber.max);
    await page.screenshot({ path: `${OUT}teach-levels.png` });
    await page.locator('.teach-follow').click();
    assert.equal((await teach(page)).scrubber.following, true);
    // The forward process: the slider is the heat time; arrows go level by level.
    await page.keyboard.press('f');
    await page.waitForFunction(() => window.heatplan.state().mode === 'forward');
    const table = await page.evaluate(() => window.heatplan.engine.main.geometry().levelTable);
    for (let k = 1; k <= 4; k++) await page.keyboard.press('ArrowRight');
    await page.waitForTimeout(100);
    t = await teach(page);
    log('forward scrubber', JSON.stringify(t.scrubber));
    assert.equal(t.scrubber.mode, 'forward');
    assert.equal((await state(page)).running, false, 'scrubbing pauses the animation');
    assert.equal(t.scrubber.level, 4);
    assert.ok(t.scrubber.forwardSteps >= table[3].explicitSteps && t.scrubber.forwardSteps < table[4].explicitSteps, `steps ${t.scrubber.forwardSteps}`);
    assert.ok(Math.abs(t.scrubber.heatTime - table[3].heatTime) / table[3].heatTime < 0.05, `heat time ${t.scrubber.heatTime} at level 4's start`);
    await page.keyboard.press('ArrowLeft');
    await page.waitForTimeout(100);
    const back = await teach(page);
    assert.equal(back.scrubber.level, 3);
    assert.ok(back.scrubber.forwardSteps < t.scrubber.forwardSteps, 'back in heat time: the walk starts again from the goals');
    assert.equal((await page.evaluate(() => window.heatplan.positions().length)) / 2, SEALED.particles);
    await page.keyboard.press('f');
  });

  await check('2. cross-section: across a sealing wall the insulator heat is zero in and behind it, the Gaussian is not; curves, wall shading, log scale', async () => {
    await page.goto(url(base, WALLED, '&speed=16&view=cross-section'));
    await ready(page);
    const before = await obstacleCount(page);
    await page.keyboard.press('Home'); // level 10, the widest: the two kernels part most
    const a = await mapPoint(page, 5.5, 32.5);
    const b = await mapPoint(page, 60.5, 32.5);
    await mouseDrag(page, a, b, 12);
    await page.waitForFunction(() => {
      const c = window.heatplan.state().teach.crossSection;
      return c.upToDate && c.samples > 0 && c.line[2] > 58;
    }, null, { timeout: 20000 });
    await page.waitForTimeout(200);
    const c = (await teach(page)).crossSection;
    log('cross-section', JSON.stringify(c));
    const [ax, ay, bx, by] = c.line;
    assert.ok(Math.abs(ax - 5.5) < 0.6 && Math.abs(ay - 32.5) < 0.6 && Math.abs(bx - 60.5) < 0.6 && Math.abs(by - 32.5) < 0.6, `line ${c.line}`);
    assert.equal(c.level, 10);
    assert.equal(c.samples, Math.round(Math.hypot(bx - ax, by - ay) * 4) + 1, 'four samples a cell, none dropped');
    assert.ok(c.wallSamples >= 12, `wall samples ${c.wallSamples}`);
    assert.equal(c.insulatorZeroInWall, true);
    assert.equal(c.insulatorZeroBehindWall, true, 'the insulator heat is zero behind the sealing wall');
    assert.equal(c.gaussianPositiveBehindWall, true, 'the plain Gaussian goes through the wall');
    assert.ok(c.gaussianMinInWall > 0 && c.insulatorMax > 0);
    assert.equal(await obstacleCount(page), before, 'the drag drew no obstacle');
    const ins = await countColour(page, '.teach-section-plot', INSULATOR, 30);
    const gau = await countColour(page, '.teach-section-plot', GAUSSIAN, 30);
    const wall = await countColour(page, '.teach-section-plot', WALL_SHADE, 6);
    log(`plot pixels: insulator ${ins}, Gaussian ${gau}, wall shading ${wall}`);
    assert.ok(ins > 200 && gau > 100 && wall > 500, 'both curves and the wall are drawn');
    // The line on the map: its dark core.
    assert.ok(await countColour(page, '#map', [17, 24, 39], 12) > 200, 'the line is drawn on the map');
    await page.screenshot({ path: `${OUT}teach-cross-section.png` });
    await page.locator('.teach-log').check();
    await page.waitForFunction(() => window.heatplan.state().teach.crossSection.log);
    await page.waitForTimeout(200);
    assert.ok(await countColour(page, '.teach-section-plot', INSULATOR, 30) > 200, 'log scale: the insulator curve');
    // The level follows the scrubber (shown with the cross-section); zero behind the wall at
    // every level.
    for (let k = 0; k < 9; k++) await page.keyboard.press('ArrowRight');
    await page.waitForFunction(() => window.heatplan.state().teach.crossSection.level === 1 && window.heatplan.state().teach.crossSection.upToDate, null, { timeout: 10000 });
    const c1 = (await teach(page)).crossSection;
    assert.equal(c1.insulatorZeroBehindWall, true);
    assert.equal(c1.gaussianPositiveBehindWall, true);
  });

  await check('3. two fields side by side: B runs in lockstep, the angle map and its summary; exact vs exact agrees', async () => {
    await page.goto(url(base, SEALED, '&speed=16&view=compare'));
    const done = await waitDone(page);
    const learned = await page.evaluate(() => window.heatplan.engine.hasLearned);
    if (!learned) await page.selectOption('.teach-bsel', 'gaussian');
    await page.waitForFunction(() => {
      const c = window.heatplan.state().teach.compare;
      return c.ready && c.summary && c.iterationsB === window.heatplan.state().totalIterations && c.levelsCompared.length === 10;
    }, null, { timeout: 120000, polling: 200 });
    let c = (await teach(page)).compare;
    log('compare', JSON.stringify({ ...c, counts: c.counts && c.counts.reachedPerGoal }));
    assert.equal(c.a, 'exact');
    assert.equal(c.b, learned ? 'learned' : 'gaussian');
    assert.equal(c.counts.particles, SEALED.particles, 'B runs the same particles');
    assert.ok(c.summary.cells > 1000, `cells ${c.summary.cells}`);
    assert.ok(c.summary.mean >= 0 && c.summary.mean <= 180 && c.summary.within30 >= 0 && c.summary.within30 <= 1);
    assert.equal(c.drawnLevel, done.level);
    assert.ok(await countColour(page, '.teach-b-canvas', GOAL_A, 30) > 50, 'B\'s particles are drawn');
    await page.screenshot({ path: `${OUT}teach-compare.png` });
    // Exact against exact: zero everywhere.
    await page.selectOption('.teach-bsel', 'exact');
    await page.waitForFunction(() => {
      const c = window.heatplan.state().teach.compare;
      return c.b === 'exact' && c.ready && c.summary;
    }, null, { timeout: 60000, polling: 100 });
    c = (await teach(page)).compare;
    assert.ok(c.summary.mean < 0.01 && c.summary.within30 === 1, JSON.stringify(c.summary));
    await page.waitForTimeout(200);
    const agree = await countColour(page, '.teach-errmap', AGREE, 6);
    log(`exact vs exact: ${agree} pixels at the 0-degree end of the scale`);
    assert.ok(agree > 5000, 'the angle map is drawn in the colour of agreement');
    // Against the plain Gaussian, which points through the walls, at the widest level (the
    // slider is shown with the two maps; Home = level 10).
    await page.selectOption('.teach-bsel', 'gaussian');
    await page.keyboard.press('Home');
    await page.waitForFunction(() => {
      const c = window.heatplan.state().teach.compare;
      return c.b === 'gaussian' && c.ready && c.summary && c.level === 10 && c.drawnLevel === 10;
    }, null, { timeout: 60000, polling: 100 });
    c = (await teach(page)).compare;
    log('exact vs gaussian, level 10', JSON.stringify(c.summary));
    assert.ok(c.summary.mean > 20 && c.summary.within30 < 0.8, JSON.stringify(c.summary));
    const disagree = await countColour(page, '.teach-errmap', [215, 25, 28], 40);
    log(`exact vs gaussian: ${disagree} pixels at the 180-degree end of the scale`);
    assert.ok(disagree > 100, 'opposite directions are drawn in the colour of the other end');
    assert.equal((await teach(page)).scrubber.snapshot, true, 'the two maps show the end of level 10');
    assert.match(await page.textContent('.teach-summary'), /differ by/);
    assert.match(await page.textContent('.teach-a-counts'), /at A/);
  });

  await check('4. live plots: the history of the run and the shares per goal', async () => {
    await page.goto(url(base, SEALED, '&speed=4&view=plots'));
    await ready(page);
    await page.waitForFunction(() => window.heatplan.state().teach.plots.historyLength > 5, null, { timeout: 60000 });
    const mid = (await teach(page)).plots.historyLength;
    const s = await waitDone(page);
    await page.waitForTimeout(300);
    const p = s.teach.plots.last ? (await teach(page)).plots : s.teach.plots;
    const n = await page.evaluate(() => window.heatplan.engine.main.history().length);
    log('plots', JSON.stringify({ ...p, mid, n }));
    assert.ok(p.historyLength > mid, 'the plot grows while the run goes');
    assert.equal(p.historyLength, n);
    assert.equal(p.last.iterations, s.totalIterations);
    assert.equal(p.last.reached, s.reached);
    assert.ok(Math.abs(p.perGoal[0] - s.reachedPerGoal[0] / s.particles) < 1e-9);
    assert.equal(p.perGoal[1], 0);
    const green = await countColour(page, '.teach-history', GOAL_A, 30);
    const blue = await countColour(page, '.teach-history', MOVING, 30);
    const bar = await countColour(page, '.teach-goals', GOAL_A, 30);
    log(`plot pixels: reached ${green}, moving ${blue}, goal A's bar ${bar}`);
    assert.ok(green > 100 && blue > 100 && bar > 500);
    await page.screenshot({ path: `${OUT}teach-plots.png` });
  });

  await check('5. presentation mode: five steps by PageDown and arrows, presets, overlays, sentences; full screen, large type, black', async () => {
    await page.goto(`${base}?preset=paper-one-goal&speed=8`);
    await ready(page);
    const v0 = (await state(page)).planVersion;
    await page.locator('input[name=view][value=present]').check(); // a click: full screen may start
    await page.waitForFunction((v) => window.heatplan.state().planVersion > v && window.heatplan.engine.name === 'present-door', v0, { timeout: 60000 });
    let s = await state(page);
    let p = s.teach.present;
    log('present 1', JSON.stringify(p));
    assert.equal(s.view, 'present');
    assert.equal(p.step, 1);
    assert.equal(p.id, 'walls');
    assert.equal(p.overlay, 'gaussian');
    assert.equal(p.insulated, false);
    assert.equal(s.mode, 'forward');
    const look = await page.evaluate(() => ({
      bg: getComputedStyle(document.body).backgroundColor,
      title: getComputedStyle(document.querySelector('.teach-present-title')).color,
      sentence: parseFloat(getComputedStyle(document.querySelector('.teach-present-sentence')).fontSize),
      panel: getComputedStyle(document.querySelector('.panel')).display,
      map: document.getElementById('map').getBoundingClientRect().width,
      text: document.querySelector('.teach-present-sentence').textContent,
    }));
    log('present look', JSON.stringify(look));
    assert.equal(look.bg, 'rgb(0, 0, 0)');
    assert.equal(look.title, 'rgb(255, 212, 0)');
    assert.ok(look.sentence >= 24, `sentence ${look.sentence}px`);
    assert.equal(look.panel, 'none');
    assert.ok(look.map >= 600, `map ${look.map}px wide`);
    assert.equal(look.text, p.sentence);
    assert.doesNotMatch(p.sentence, /\d/, 'the sentence is words');
    // Without insulators the walk crosses the wall.
    await page.waitForFunction(() => window.heatplan.engine.forwardFrame > 250, null, { timeout: 30000 });
    const inWall = await particlesInObstacles(page);
    log(`step 1: ${inWall} forward particles inside the wall`);
    assert.ok(inWall > 0, 'the Gaussian walk goes through walls');
    await page.screenshot({ path: `${OUT}teach-present-1.png` });
    await page.keyboard.press('PageDown');
    p = (await teach(page)).present;
    assert.equal(p.step, 2);
    assert.equal(p.insulated, true);
    assert.equal(p.overlay, 'heat');
    await page.waitForFunction(() => window.heatplan.engine.forwardFrame > 250, null, { timeout: 30000 });
    assert.equal(await particlesInObstacles(page), 0, 'the insulated walk never enters a wall');
    await page.keyboard.press('ArrowRight');
    s = await state(page);
    assert.equal(s.teach.present.step, 3);
    assert.equal(s.mode, 'plan');
    assert.equal(s.running, false, 'the score step waits');
    assert.ok(await page.isChecked('#quiver'));
    await page.keyboard.press('PageDown');
    s = await state(page);
    assert.equal(s.teach.present.step, 4);
    assert.equal(s.running, true);
    assert.ok(await page.isChecked('#trails'));
    const v4 = s.planVersion;
    await page.keyboard.press('ArrowDown');
    await page.waitForFunction((v) => window.heatplan.state().planVersion > v && window.heatplan.engine.name === 'sealed-room', v4, { timeout: 60000 });
    await page.keyboard.press('ArrowRight'); // the last step stays
    s = await waitDone(page, v4 + 1);
    assert.equal(s.teach.present.step, 5);
    assert.equal(s.teach.present.id, 'unreachable');
    assert.equal(s.goals, 2);
    assert.equal(s.reachedPerGoal[1], 0, 'nobody reaches the sealed goal');
    await page.screenshot({ path: `${OUT}teach-present-5.png` });
    await page.keyboard.press('PageUp');
    assert.equal((await teach(page)).present.step, 4);
    await page.keyboard.press('Escape');
    s = await state(page);
    assert.equal(s.view, 'map');
    assert.equal(s.teach.present.active, false);
    assert.equal(await page.evaluate(() => document.body.classList.contains('teach-present-mode')), false);
    assert.notEqual(await page.evaluate(() => getComputedStyle(document.querySelector('.panel')).display), 'none');
  });

  await check('the views on a 160 x 96 map: cross-section, scrubber, two fields, plots', async () => {
    await page.goto(url(base, WIDE, '&speed=16&view=cross-section'));
    const done = await waitDone(page);
    assert.deepEqual([done.width, done.height], [160, 96]);
    await page.keyboard.press('Home');
    await mouseDrag(page, await mapPoint(page, 10.5, 48.5), await mapPoint(page, 150.5, 48.5), 12);
    await page.waitForFunction(() => {
      const c = window.heatplan.state().teach.crossSection;
      return c.upToDate && c.samples > 0 && c.line[2] > 148;
    }, null, { timeout: 20000 });
    let t = await teach(page);
    log('wide cross-section', JSON.stringify(t.crossSection));
    assert.equal(t.crossSection.samples, Math.round(140 * 4) + 1);
    assert.equal(t.crossSection.insulatorZeroBehindWall, true);
    assert.equal(t.crossSection.gaussianPositiveBehindWall, true);
    assert.equal(t.scrubber.snapshot, true);
    await page.locator('input[name=view][value=compare]').check();
    await page.selectOption('.teach-bsel', 'gaussian');
    await page.waitForFunction(() => {
      const c = window.heatplan.state().teach.compare;
      return c.b === 'gaussian' && c.ready && c.summary && c.drawnLevel === c.level && c.iterationsB === window.heatplan.state().totalIterations;
    }, null, { timeout: 60000, polling: 100 });
    t = await teach(page);
    log('wide compare', JSON.stringify(t.compare.summary));
    assert.ok(t.compare.summary.cells > 2000, 'the angles over the 160 x 96 map');
    const box = await page.locator('.teach-errmap').boundingBox();
    assert.ok(Math.abs(box.width / box.height - 160 / 96) < 0.05, `the angle map is ${box.width} x ${box.height}`);
    await page.locator('input[name=view][value=plots]').check();
    await page.waitForFunction(() => window.heatplan.state().teach.plots.historyLength > 0, null, { timeout: 20000 });
    t = await teach(page);
    assert.equal(t.plots.last.iterations, done.totalIterations);
    await page.screenshot({ path: `${OUT}teach-wide.png` });
  });

  await check('a 512 x 512 map: the cross-section\'s heat is solved off the main thread', async () => {
    const huge = { ...WIDE, name: 'teach-512', size: [512, 512], obstacles: [{ rect: [256, 0, 24, 512] }], goals: [[128, 256]], starts: { rect: [32, 32, 160, 448] }, particles: 500 };
    await page.goto(url(base, huge, '&speed=16&view=cross-section&autoplay=0'));
    await ready(page);
    const gaps = await page.evaluate(() => new Promise((resolve) => {
      // The default line (through the goal) was asked for at once; watch the frames until it is in.
      const t0 = performance.now();
      let last = t0;
      let max = 0;
      const tick = (t) => {
        max = Math.max(max, t - last);
        last = t;
        const c = window.heatplan.state().teach.crossSection;
        if ((c.upToDate && c.samples > 0) || t - t0 > 60000) resolve({ max, waited: t - t0, c });
        else requestAnimationFrame(tick);
      };
      requestAnimationFrame(tick);
    }));
    log('512 x 512 cross-section', JSON.stringify({ max: gaps.max, waited: gaps.waited, samples: gaps.c.samples, zero: gaps.c.insulatorZeroBehindWall }));
    assert.ok(gaps.c.upToDate && gaps.c.samples > 2000, 'the profile came');
    assert.equal(gaps.c.insulatorZeroBehindWall, true);
    assert.ok(gaps.max < 400, `the page kept drawing: longest frame ${gaps.max.toFixed(0)} ms while the heat was solved (${gaps.waited.toFixed(0)} ms)`);
  });

  await check('no uncaught errors on the page', async () => {
    assert.deepEqual(errors, []);
  });
}

async function phone(base) {
  const { context, close } = await launch({ viewport: { width: 390, height: 844 }, hasTouch: true, isMobile: true, deviceScaleFactor: 2 });
  const page = context.pages()[0] || (await context.newPage());
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  try {
    await check('7. a 390 px phone: every view stacks without horizontal scrolling', async () => {
      await page.goto(url(base, SEALED, '&speed=8'));
      await ready(page);
      for (const v of ['map', 'levels', 'cross-section', 'compare', 'plots', 'present']) {
        await page.locator(`input[name=view][value="${v}"]`).tap();
        await page.waitForFunction((v) => window.heatplan.state().view === v, v);
        await page.waitForTimeout(400);
        const m = await page.evaluate(() => {
          const vis = (el) => el.getClientRects().length > 0 && getComputedStyle(el).visibility !== 'hidden';
          const canvases = [...document.querySelectorAll('canvas')].filter(vis).map((c) => {
            const r = c.getBoundingClientRect();
            return [c.id || c.className, Math.round(r.left), Math.round(r.right), Math.round(r.top), Math.round(r.bottom)];
          });
          const map = document.getElementById('map').getBoundingClientRect();
          const panel = document.querySelector('.panel').getBoundingClientRect();
          return { scroll: document.documentElement.scrollWidth, inner: window.innerWidth, canvases, mapBottom: map.bottom, panelTop: panel.top, panelShown: vis(document.querySelector('.panel')) };
        });
        log(`phone ${v}`, JSON.stringify(m));
        assert.ok(m.scroll <= m.inner + 1, `${v}: page ${m.scroll} px wide in a ${m.inner} px viewport`);
        for (const [name, l, r] of m.canvases) assert.ok(l >= -1 && r <= m.inner + 1, `${v}: canvas ${name} from ${l} to ${r}`);
        if (m.panelShown) assert.ok(m.panelTop >= m.mapBottom - 1, `${v}: the controls come below the map`);
        // The view's figures come below the map, not beside it.
        for (const [name, l, , top] of m.canvases) if (name !== 'map' && /teach-(plot|b-canvas|errmap)/.test(name)) assert.ok(top >= m.mapBottom - 1 && l < 60, `${v}: ${name} below the map`);
        await page.screenshot({ path: `${OUT}teach-phone-${v}.png`, fullPage: v !== 'present' });
      }
      await page.locator('.teach-present-nav .teach-exit').tap();
      await page.waitForFunction(() => window.heatplan.state().view === 'map');
    });

    await check('7. touch: a brush stroke and a cross-section line drawn with touch events', async () => {
      const cdp = await context.newCDPSession(page);
      await page.goto(url(base, SEALED, '&speed=8'));
      await ready(page);
      await page.evaluate(() => {
        window.__pointerTypes = [];
        document.getElementById('map').addEventListener('pointerdown', (e) => window.__pointerTypes.push(e.pointerType), { capture: true });
      });
      await page.evaluate(() => document.getElementById('map').scrollIntoView({ block: 'center' }));
      await page.waitForTimeout(100);
      const before = await obstacleCount(page);
      const v = (await state(page)).planVersion;
      await touchDrag(cdp, await mapPoint(page, 2, 28), await mapPoint(page, 24, 28));
      await page.waitForFunction((v) => window.heatplan.state().planVersion > v, v, { timeout: 60000 });
      const after = await obstacleCount(page);
      log(`touch brush: obstacles ${before} -> ${after}`);
      assert.ok(after > before + 20, 'the touch stroke painted a wall');
      assert.ok((await page.evaluate(() => window.__pointerTypes)).includes('touch'), 'touch pointers');
      // The first tap after the CDP touch drag is sometimes not turned into a click by headless
      // Chromium (the radio is on top at its centre and unchecked, the view stays "map"): tap
      // again, as a user would, and say so.
      const radio = page.locator('input[name=view][value="cross-section"]');
      for (let tap = 1; tap <= 3; tap++) {
        await radio.tap();
        const switched = await page
          .waitForFunction(() => window.heatplan.state().view === 'cross-section', null, { timeout: 3000 })
          .then(() => true, () => false);
        if (switched) break;
        log(`tap ${tap} on the cross-section radio did not switch the view; tapping again`);
      }
      await page.waitForFunction(() => window.heatplan.state().view === 'cross-section');
      await page.waitForTimeout(300); // the view's layout
      await page.evaluate(() => document.getElementById('map').scrollIntoView({ block: 'center' }));
      await page.waitForTimeout(100);
      await touchDrag(cdp, await mapPoint(page, 6, 50), await mapPoint(page, 58, 50));
      try {
        await page.waitForFunction(() => {
          const c = window.heatplan.state().teach.crossSection;
          return c.upToDate && c.line && c.line[2] > 55 && c.samples > 0;
        }, null, { timeout: 20000 });
      } catch (e) {
        log('DEBUG', JSON.stringify(await page.evaluate(() => ({ types: window.__pointerTypes, c: window.heatplan.state().teach.crossSection, map: document.getElementById('map').getBoundingClientRect(), sy: window.scrollY, vh: window.innerHeight }))));
        throw e;
      }
      const c = (await teach(page)).crossSection;
      log('touch cross-section', JSON.stringify(c));
      assert.ok(Math.abs(c.line[0] - 6) < 1 && Math.abs(c.line[1] - 50) < 1 && Math.abs(c.line[3] - 50) < 1, `line ${c.line}`);
      assert.ok(c.wallSamples > 0, 'the line crosses the sealed room\'s wall');
      assert.equal(await obstacleCount(page), after, 'the line drew no obstacle');
      await page.waitForTimeout(200);
      assert.ok(await countColour(page, '.teach-section-plot', INSULATOR, 30) > 100, 'the plot is drawn on the phone');
      await page.screenshot({ path: `${OUT}teach-phone-touch.png`, fullPage: true });
    });

    await check('no uncaught errors on the phone', async () => {
      assert.deepEqual(errors, []);
    });
  } finally {
    await close();
  }
}

async function main() {
  const server = await serve(WWW, 0);
  const base = `http://127.0.0.1:${server.address().port}/`;
  const { context, close } = await launch();
  // ONLY=desktop or ONLY=phone runs one half.
  try {
    if (process.env.ONLY !== 'phone') await desktop(base, context);
  } finally {
    await close();
  }
  try {
    if (process.env.ONLY !== 'desktop') await phone(base);
  } finally {
    server.close();
  }
  finish();
}

await main();
