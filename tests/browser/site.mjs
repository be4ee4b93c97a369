// The static folder of `make site` (target/site/), copied below a sub-path of a plain static
// server as on any host: the page (index.html) and the iframe page (embed.html) load from it
// alone (no HTTP error, no failed request) and plan; the field worker and the Gaussian
// baseline's weights come from the folder too.
// Run: node site.mjs [SITE_DIR] (after `make site`). Exit code 0 = pass.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { launch } from './browser.mjs';
import { serve } from '../../scripts/serve.mjs';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const SITE = path.resolve(process.argv[2] || path.join(HERE, '../../target/site'));
const BASE = '/static/heatplan/';
const log = (...a) => console.log('[site]', ...a);
const t00 = performance.now();

function fail(msg) {
  console.error(`[site] FAIL ${msg}`);
  process.exit(1);
}

if (!fs.existsSync(path.join(SITE, 'index.html'))) fail(`no ${SITE}/index.html: run make site first`);
const root = fs.mkdtempSync(path.join(os.tmpdir(), 'heatplan-site-'));
fs.cpSync(SITE, path.join(root, BASE), { recursive: true });
const server = await serve(root, 0);
const url = `http://127.0.0.1:${server.address().port}${BASE}`;
const { context, close } = await launch();
let failed = false;
try {
  for (const [name, query] of [
    ['index.html', '?preset=paper-one-goal&particles=500&speed=8'],
    ['embed.html', '?scenario=sealed-room&particles=500'],
  ]) {
    const page = await context.newPage();
    const problems = [];
    page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
    page.on('console', (m) => m.type() === 'error' && problems.push(`console error: ${m.text()}`));
    page.on('requestfailed', (r) => problems.push(`request failed: ${r.url()} ${r.failure()?.errorText}`));
    page.on('response', (r) => r.status() >= 400 && problems.push(`HTTP ${r.status()} for ${r.url()}`));
    try {
      await page.goto(url + name + query);
      await page.waitForFunction(() => {
        const s = window.heatplan && window.heatplan.state();
        return s && (s.phase === 'error' || (s.planVersion >= 1 && s.done && !s.planning));
      }, null, { timeout: 120000, polling: 100 });
      const s = await page.evaluate(() => window.heatplan.state());
      log(`${name}: ${s.reached}/${s.particles} reached, worker ${s.worker}`);
      assert.notEqual(s.phase, 'error', `${name}: ${s.error}`);
      assert.equal(s.particles, 500, `${name}: particles`);
      assert.ok(s.reached >= 0.9 * s.particles, `${name}: only ${s.reached} of ${s.particles} reached`);
      assert.equal(s.worker, true, `${name}: the field worker did not start`);
      if (name === 'embed.html') {
        // The Gaussian baseline's weights (pkg/gaussian.bpk), fetched when that field is chosen.
        await page.evaluate(() => document.querySelector('heat-planner').setAttribute('field', 'learned-gaussian'));
        await page.waitForFunction((v) => {
          const g = window.heatplan.state();
          return g.phase === 'error' || (g.planVersion > v && g.done && !g.planning);
        }, s.planVersion, { timeout: 120000, polling: 100 });
        const g = await page.evaluate(() => window.heatplan.state());
        log(`${name}, learned-gaussian: ${g.reached}/${g.particles} reached`);
        assert.notEqual(g.phase, 'error', `${name}, learned-gaussian: ${g.error}`);
        assert.equal(g.field, 'learned-gaussian');
      }
      assert.deepEqual(problems, [], `${name}: errors or failed requests`);
      log(`ok   ${name} plans from the folder alone`);
    } catch (e) {
      failed = true;
      console.error(`[site] FAIL ${name}: ${e.message}\n${problems.join('\n')}`);
    }
    await page.close();
  }
} finally {
  await close();
  server.close();
  fs.rmSync(root, { recursive: true, force: true });
}
if (failed) process.exit(1);
log(`ok   ${path.relative(process.cwd(), SITE) || SITE} works from a sub-path of a static host (${((performance.now() - t00) / 1000).toFixed(1)} s)`);
