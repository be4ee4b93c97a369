// The <heat-planner> element's teaching views, in Debian's chromium:
//  1. view="compare": field B's run beside the map and the angle map, with its summary;
//  2. view="cross-section": a synthetic drag across a wall on the element's map gives a profile
//     with samples, some inside the wall, and the plot draws the insulator curve;
//  3. view="plots": the plots' history grows while the run goes, and the plot is drawn;
//  4. the view attribute switches live (plots -> levels -> none) and state().view follows;
//  5. the page's own view radios are untouched (the element's views live in its shadow DOM).
// Each checked through the element's state() and the pixels of its canvases.
// Run: node element-views.test.mjs (after `make wasm`). Exit code 0 = pass.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import { fileURLToPath } from 'node:url';
import { launch, checks } from './browser.mjs';
import { serve } from '../../scripts/serve.mjs';

// page.test.mjs's map: two goals, B sealed in a room whose walls run x 36..39 and y 34..37.
const SEALED = {
  name: 'browser-test-two-goals-one-sealed',
  size: 64,
  obstacles: [{ rect: [36, 34, 28, 3] }, { rect: [36, 34, 3, 30] }],
  goals: [[14, 14], [52, 50]],
  starts: { rect: [4, 40, 26, 20] },
  particles: 2000,
  seed: 11,
};

const OUT = fileURLToPath(new URL('./out/', import.meta.url));
fs.mkdirSync(OUT, { recursive: true });
const WWW = fileURLToPath(new URL('../../www/', import.meta.url));

const { log, check, finish } = checks('element-views');

const scenario = JSON.stringify({ ...SEALED, particles: 800 }).replace(/'/g, '&#39;');
const HTML = `<!doctype html><html lang="en"><head><meta charset="utf-8"><link rel="icon" href="data:,">
<title>heat-planner views</title>
<style>heat-planner { width: 900px; margin: 8px; }</style>
<script type="module" src="heat-planner.js"></script></head><body>
<heat-planner id="cmp" view="compare" scenario='${scenario}' autoplay controls="minimal"></heat-planner>
<heat-planner id="sec" view="cross-section" scenario='${scenario}' controls="none"></heat-planner>
<heat-planner id="plots" view="plots" scenario='${scenario}' autoplay controls="none"></heat-planner>
</body></html>`;

/** Pixels of a canvas in the element's shadow DOM: how many are close to `rgb` (or, without
 * one, how many differ from the canvas's first pixel). */
function pixels(page, id, selector, rgb = null, tol = 40) {
  return page.evaluate(({ id, selector, rgb, tol }) => {
    const c = document.getElementById(id).shadowRoot.querySelector(selector);
    if (!c || !c.width || !c.height) return { size: 0, n: 0 };
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    const ref = rgb || [d[0], d[1], d[2]];
    let n = 0;
    for (let i = 0; i < d.length; i += 4) {
      const dist = Math.abs(d[i] - ref[0]) + Math.abs(d[i + 1] - ref[1]) + Math.abs(d[i + 2] - ref[2]);
      if (rgb ? dist <= tol : dist > tol) n++;
    }
    return { size: c.width * c.height, n };
  }, { id, selector, rgb, tol });
}

const state = (page, id) => page.evaluate((id) => document.getElementById(id).state(), id);

async function main() {
  const server = await serve(WWW, 0);
  const base = `http://127.0.0.1:${server.address().port}/`;
  const { context, close } = await launch();
  const errors = [];
  try {
    const page = await context.newPage();
    page.on('pageerror', (e) => errors.push(e.message));
    await page.route(`${base}element-views.html`, (r) => r.fulfill({ contentType: 'text/html', body: HTML }));
    await page.goto(`${base}element-views.html`);
    await page.waitForFunction(() => ['cmp', 'sec', 'plots'].every((id) => {
      const s = document.getElementById(id).state();
      return s.planVersion >= 1 && s.teach;
    }), null, { timeout: 120000, polling: 200 });

    await check('view="compare": field B runs beside the map, the angle map has its summary', async () => {
      // The state is taken in the same poll that finds it ready: the summary is the angle map's
      // at the slider's level, which follows the run, so a later read can find a level whose
      // angle map is still being computed (summary null).
      const ready = await page.waitForFunction(() => {
        const s = document.getElementById('cmp').state();
        const c = s.teach.compare;
        return c.ready && c.summary && c.drawnLevel !== null && c.iterationsB > 0 ? s : false;
      }, null, { timeout: 120000, polling: 200 });
      const s = await ready.jsonValue();
      log('compare', JSON.stringify({ a: s.teach.compare.a, b: s.teach.compare.b, summary: s.teach.compare.summary }));
      assert.equal(s.view, 'compare');
      assert.equal(s.teach.view, 'compare');
      assert.equal(s.teach.compare.active, true);
      assert.notEqual(s.teach.compare.a, s.teach.compare.b);
      assert.ok(s.teach.compare.summary.cells > 0);
      assert.ok(Number.isFinite(s.teach.compare.summary.mean));
      // Both maps and the angle map are drawn.
      const a = await pixels(page, 'cmp', 'canvas[part=canvas]');
      const b = await pixels(page, 'cmp', '.teach-b-canvas');
      const err = await pixels(page, 'cmp', '.teach-errmap');
      log('compare pixels', JSON.stringify({ a, b, err }));
      for (const p of [a, b, err]) assert.ok(p.size > 0 && p.n > p.size * 0.01, JSON.stringify(p));
      const bShown = await page.evaluate(() => !document.getElementById('cmp').shadowRoot.querySelector('.teach-b').hidden);
      assert.ok(bShown);
    });

    await check('view="cross-section": a drag across the wall gives a profile with samples', async () => {
      const box = await page.evaluate(() => {
        const c = document.getElementById('sec').shadowRoot.querySelector('canvas[part=canvas]');
        c.scrollIntoView();
        const r = c.getBoundingClientRect();
        return { x: r.x, y: r.y, w: r.width, h: r.height };
      });
      const at = (x, y) => [box.x + (x / 64) * box.w, box.y + (y / 64) * box.h];
      // Across the vertical wall (x 36..39) at y = 50.
      await page.mouse.move(...at(20, 50));
      await page.mouse.down();
      for (let k = 1; k <= 8; k++) await page.mouse.move(...at(20 + (k * 40) / 8, 50));
      await page.mouse.up();
      await page.waitForFunction(() => {
        const c = document.getElementById('sec').state().teach.crossSection;
        return c.upToDate && c.samples > 0 && c.line[0] > 15 && c.line[0] < 25;
      }, null, { timeout: 90000, polling: 200 });
      const s = await state(page, 'sec');
      const c = s.teach.crossSection;
      log('cross-section', JSON.stringify({ line: c.line, samples: c.samples, wallSamples: c.wallSamples, zeroInWall: c.insulatorZeroInWall }));
      assert.equal(s.view, 'cross-section');
      assert.ok(Math.abs(c.line[1] - 50) < 1 && Math.abs(c.line[3] - 50) < 1 && c.line[2] > 55, JSON.stringify(c.line));
      assert.ok(c.samples >= 100, `samples ${c.samples}`);
      assert.ok(c.wallSamples > 0, 'the line crosses the wall');
      assert.equal(c.insulatorZeroInWall, true);
      assert.ok(c.gaussianMinInWall > 0, 'the plain Gaussian kernel goes through the wall');
      // The plot draws the insulator curve (#c2410c) and the map the line (#111827).
      const curve = await pixels(page, 'sec', '.teach-section-plot', [0xc2, 0x41, 0x0c], 60);
      const line = await pixels(page, 'sec', 'canvas[part=canvas]', [0x11, 0x18, 0x27], 30);
      log('cross-section pixels', JSON.stringify({ curve, line }));
      assert.ok(curve.n > 50, `insulator curve pixels ${curve.n}`);
      assert.ok(line.n > 50, `line pixels ${line.n}`);
    });

    await check('view="plots": the history grows while the run goes, and is drawn', async () => {
      await page.waitForFunction(() => document.getElementById('plots').state().teach.plots.historyLength > 0, null, { timeout: 60000, polling: 100 });
      const first = (await state(page, 'plots')).teach.plots.historyLength;
      await page.waitForFunction((n) => {
        const s = document.getElementById('plots').state();
        return s.teach.plots.historyLength > n || s.done;
      }, first, { timeout: 60000, polling: 100 });
      await page.waitForFunction(() => document.getElementById('plots').state().done, null, { timeout: 120000, polling: 200 });
      await page.waitForTimeout(300);
      const s = await state(page, 'plots');
      const p = s.teach.plots;
      log('plots', JSON.stringify({ first, historyLength: p.historyLength, perGoal: p.perGoal, drawn: p.drawn }));
      assert.equal(s.view, 'plots');
      assert.ok(p.historyLength > first, `history ${first} -> ${p.historyLength}`);
      assert.equal(p.drawn.history, p.historyLength);
      assert.equal(p.perGoal.length, 2);
      assert.ok(p.perGoal[0] > 0.9 && p.perGoal[1] === 0, JSON.stringify(p.perGoal));
      // The history plot is not white only: the lines are drawn (any colour but white).
      const hist = await pixels(page, 'plots', '.teach-history', [255, 255, 255], 6);
      log('plots pixels', JSON.stringify(hist));
      assert.ok(hist.size > 0 && hist.size - hist.n > hist.size * 0.02, JSON.stringify(hist));
      await page.screenshot({ path: `${OUT}element-views.png`, fullPage: true });
    });

    await check('the view attribute switches live; without it the plain element', async () => {
      await page.evaluate(() => document.getElementById('plots').setAttribute('view', 'levels'));
      await page.waitForFunction(() => document.getElementById('plots').state().teach.scrubber.active, null, { timeout: 10000 });
      let s = await state(page, 'plots');
      assert.equal(s.view, 'levels');
      assert.equal(s.teach.plots.active, false);
      await page.evaluate(() => document.getElementById('plots').removeAttribute('view'));
      await page.waitForFunction(() => document.getElementById('plots').state().view === 'map', null, { timeout: 10000 });
      s = await state(page, 'plots');
      assert.equal(s.teach.scrubber.active, false);
      // A wrong value is a message on the status line, not an exception, and it stays there
      // after the element's next refreshes of the line (every 400 ms) while the run has no news.
      await page.waitForFunction(() => document.getElementById('plots').state().done, null, { timeout: 60000 });
      await page.evaluate(() => document.getElementById('plots').setAttribute('view', 'nonsense'));
      await page.waitForTimeout(1000);
      const status = await page.evaluate(() => document.getElementById('plots').shadowRoot.getElementById('status').textContent);
      assert.match(status, /view: expected one of/);
      assert.equal((await state(page, 'plots')).view, 'map');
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
