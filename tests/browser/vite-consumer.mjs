// The npm package from its tarball alone, in a fresh Vite app, in Debian's chromium:
//  1. write a minimal Vite app in a temp dir (index.html with a <heat-planner>, main.js with
//     `import 'heatplan'`);
//  2. `npm install --offline` the tarball of `make pack` (no dependencies, an empty npm cache:
//     nothing but the tarball is read);
//  3. `vite build` with the vite of this folder's node_modules; the wasm, the field worker and
//     the Gaussian baseline's weights must be in dist/ (bundlers copy what
//     `new URL('...', import.meta.url)` names);
//  4. serve dist/ under a sub-path (any base path must work), open it: the element plans the
//     one-goal preset with the exact field in its worker and the particles reach the goal; then
//     the Gaussian-diffusion U-net (weights fetched from dist/) plans too.
// Run: node vite-consumer.mjs [TARBALL] (after `make pack`). Exit code 0 = pass.
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { launch } from './browser.mjs';
import { serve } from '../../scripts/serve.mjs';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const ROOT = path.resolve(HERE, '../..');
const OUT = path.join(HERE, 'out');
const PARTICLES = 500;
const BASE = '/some/base/'; // the app is served below a sub-path, as on many static hosts
const log = (...a) => console.log('[vite]', ...a);
const t00 = performance.now();
const secs = (t0) => `${((performance.now() - t0) / 1000).toFixed(1)} s`;

function fail(msg) {
  console.error(`[vite] FAIL ${msg}`);
  process.exit(1);
}

function tarball() {
  if (process.argv[2]) return path.resolve(process.argv[2]);
  const version = /^version = "([^"]+)"/m.exec(fs.readFileSync(path.join(ROOT, 'Cargo.toml'), 'utf8'))[1];
  return path.join(ROOT, 'target', 'npm', `heatplan-${version}.tgz`);
}

function run(cmd, args, cwd, what) {
  const t0 = performance.now();
  const r = spawnSync(cmd, args, { cwd, encoding: 'utf8', env: { ...process.env, NO_COLOR: '1' } });
  if (r.error) fail(`${what}: cannot run ${cmd}: ${r.error.message}`);
  if (r.status !== 0) fail(`${what} exited with ${r.status}:\n${r.stdout}\n${r.stderr}`);
  log(`${what}: ok (${secs(t0)})`);
  return r.stdout + r.stderr;
}

const TGZ = tarball();
if (!fs.existsSync(TGZ)) fail(`no tarball at ${TGZ}: run make pack first`);
const VITE = path.join(HERE, 'node_modules', 'vite', 'bin', 'vite.js');
if (!fs.existsSync(VITE)) fail(`no vite at ${VITE}: run npm ci in tests/browser (scripts/setup-web.sh --browser)`);
const viteVersion = JSON.parse(fs.readFileSync(path.join(HERE, 'node_modules', 'vite', 'package.json'), 'utf8')).version;
log(`tarball ${path.relative(ROOT, TGZ)} (${fs.statSync(TGZ).size} bytes), vite ${viteVersion}`);

// 1. The app.
const app = fs.mkdtempSync(path.join(os.tmpdir(), 'heatplan-vite-'));
fs.writeFileSync(path.join(app, 'package.json'), JSON.stringify({ name: 'heatplan-vite-consumer', private: true, type: 'module' }, null, 2));
fs.writeFileSync(
  path.join(app, 'index.html'),
  `<!doctype html>
<html lang="en">
<head><meta charset="utf-8"><link rel="icon" href="data:,"><title>heatplan in a Vite app</title></head>
<body>
<heat-planner scenario="paper-one-goal" particles="${PARTICLES}" autoplay></heat-planner>
<script type="module" src="./main.js"></script>
</body>
</html>
`,
);
fs.writeFileSync(path.join(app, 'main.js'), "import 'heatplan';\n");
fs.writeFileSync(path.join(app, 'vite.config.js'), `export default { base: '${BASE}', logLevel: 'warn' };\n`);

async function main() {
  // 2. Install the tarball, offline, with an empty cache.
  run('npm', ['install', '--offline', '--no-audit', '--no-fund', '--cache', path.join(app, '.npm-cache'), TGZ], app, 'npm install --offline <tarball>');
  const pkg = JSON.parse(fs.readFileSync(path.join(app, 'node_modules', 'heatplan', 'package.json'), 'utf8'));
  log(`installed heatplan ${pkg.version}`);

  // 3. Build.
  const said = run(process.execPath, [VITE, 'build'], app, `vite ${viteVersion} build`).trim();
  if (said) log(`vite said:\n${said}`);
  const dist = path.join(app, 'dist');
  const assets = fs.readdirSync(path.join(dist, 'assets'));
  const size = (f) => fs.statSync(path.join(dist, 'assets', f)).size;
  log(`dist/assets: ${assets.map((f) => `${f} (${size(f)} B)`).join(', ')}`);
  for (const [what, re] of [['the wasm', /\.wasm$/], ['the Gaussian baseline weights', /^gaussian.*\.bpk$/], ['the field worker', /^worker.*\.js$/]]) {
    assert.ok(assets.some((f) => re.test(f)), `${what}: not in dist/assets (${assets.join(', ')}): the bundler did not see its new URL('...', import.meta.url)`);
  }

  // 4. Serve dist/ under BASE and open it in chromium.
  const site = path.join(app, 'site');
  fs.cpSync(dist, path.join(site, BASE), { recursive: true });
  const server = await serve(site, 0);
  const url = `http://127.0.0.1:${server.address().port}${BASE}`;
  const { context, close } = await launch();
  const problems = [];
  try {
    const page = context.pages()[0] || (await context.newPage());
    page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
    page.on('console', (m) => m.type() === 'error' && problems.push(`console error: ${m.text()}`));
    page.on('requestfailed', (r) => problems.push(`request failed: ${r.url()} ${r.failure()?.errorText}`));
    const fetched = [];
    page.on('response', (r) => {
      fetched.push(`${r.status()} ${r.url().slice(url.length - 1)}`);
      if (r.status() >= 400) problems.push(`HTTP ${r.status()} for ${r.url()}`);
    });
    const t0 = performance.now();
    await page.goto(url);
    const el = 'document.querySelector("heat-planner")';
    const state = () => page.evaluate(`${el}.state()`);
    const waitRun = async (what, minPlan, timeout = 120000) => {
      try {
        await page.waitForFunction(
          ([minPlan]) => {
            const s = document.querySelector('heat-planner')?.state?.();
            return s && (s.phase === 'error' || (s.planVersion >= minPlan && s.done && !s.planning));
          },
          [minPlan],
          { timeout, polling: 100 },
        );
      } catch (e) {
        const s = await state().catch(() => null);
        throw new Error(`${what}: no finished run within ${timeout / 1000} s; state ${JSON.stringify(s)}; problems ${JSON.stringify(problems)}`);
      }
      const s = await state();
      if (s.phase === 'error') throw new Error(`${what}: the element is in phase error: ${s.error}; problems ${JSON.stringify(problems)}`);
      return s;
    };

    const s = await waitRun('exact field', 1);
    log(`exact field: ${s.reached}/${s.particles} reached, ${s.collided} collided, ${s.stranded} stranded, worker ${s.worker}, done in ${secs(t0)} from load`);
    assert.equal(await page.evaluate(`customElements.get('heat-planner') === ${el}.constructor`), true, '<heat-planner> is not registered by `import "heatplan"`');
    assert.equal(s.particles, PARTICLES, `the particles attribute: ${s.particles} particles`);
    assert.equal(s.field, 'exact');
    assert.equal(s.worker, true, 'the fields were not computed in the module worker (the bundled worker did not start)');
    assert.ok(s.reached >= 0.95 * s.particles, `only ${s.reached} of ${s.particles} particles reached the goal`);
    assert.equal(s.inObstacle, 0, `${s.inObstacle} particles ended inside an obstacle`);
    await page.screenshot({ path: path.join(OUT, 'vite-consumer.png') });

    // The baseline's weights: fetched from dist/ by the URL the bundler rewrote.
    const t1 = performance.now();
    await page.evaluate(`${el}.setAttribute('field', 'learned-gaussian')`);
    const g = await waitRun('learned-gaussian field', s.planVersion + 1);
    log(`learned-gaussian field: ${g.reached}/${g.particles} reached, ${g.collided} collided (${secs(t1)})`);
    assert.equal(g.field, 'learned-gaussian');
    assert.ok(fetched.some((f) => /^200 .*gaussian.*\.bpk$/.test(f)), `the weights were not fetched: ${fetched.join(', ')}`);
    assert.deepEqual(problems, [], 'errors or failed requests in the page');
    log(`fetched: ${fetched.join(', ')}`);
  } finally {
    await close();
    server.close();
  }
}

fs.mkdirSync(OUT, { recursive: true });
try {
  await main();
  if (!process.env.KEEP) fs.rmSync(app, { recursive: true, force: true });
  log(`ok   the tarball installs offline into a Vite app, builds, and <heat-planner> plans in chromium (${secs(t00)})`);
} catch (e) {
  fail(`${e.stack || e}\n(the app is kept in ${app})`);
}
