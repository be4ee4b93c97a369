// Where the page's main thread spends a goal move's re-plans: Chromium's sampling profiler (CDP)
// over six goal moves with the goal tool (as perf.mjs makes them) while 10,000 particles run;
// prints the functions with the most self time, then each re-plan's total and its wait for the
// page to take the worker's answer ('back'). Run: node profile.mjs; SIDE=256, FIELD=learned.
import { fileURLToPath } from 'node:url';
import { launch } from './browser.mjs';
import { serve } from '../../scripts/serve.mjs';

const WWW = process.env.WWW || fileURLToPath(new URL('../../www/', import.meta.url));
const SIDE = Number(process.env.SIDE || 64), K = SIDE / 64;
const SCENARIO = { ...(SIDE === 64 ? { size: 64 } : { version: 2, size: [SIDE, SIDE] }), name: 'p', obstacles: [{ rect: [30, 0, 4, 28].map((v) => v * K) }, { rect: [30, 35, 4, 29].map((v) => v * K) }], goals: [[52 * K, 32 * K]], starts: { rect: [4, 4, 20, 56].map((v) => v * K) }, particles: 10000, seed: 5 };
const server = await serve(WWW, 0);
const base = `http://127.0.0.1:${server.address().port}/`;
const { context, close } = await launch();
const page = context.pages()[0] || (await context.newPage());
await page.goto(`${base}?scenario=${encodeURIComponent(JSON.stringify(SCENARIO))}&speed=4`);
await page.waitForFunction(() => window.heatplan?.ready && window.heatplan.state().planVersion >= 1, null, { timeout: 180000 });
await page.evaluate(() => { window.heatplan.engine.autoRestart = true; window.heatplan.engine.holdMs = 0; window.heatplan.engine.play(); });
if (process.env.FIELD) { await page.evaluate((f) => window.heatplan.engine.setField(f), process.env.FIELD); }
await page.waitForFunction(() => !window.heatplan.engine.hasLearned || typeof window.heatplan.engine.svc.warm === 'object', null, { timeout: 180000 });
await page.waitForTimeout(1500);
const cdp = await context.newCDPSession(page);
await cdp.send('Profiler.enable');
await cdp.send('Profiler.setSamplingInterval', { interval: 200 });
const box = await page.locator('#map').boundingBox();
const at = (x, y) => [box.x + ((x * K) / SIDE) * box.width, box.y + ((y * K) / SIDE) * box.height];
await page.keyboard.press('g');
await cdp.send('Profiler.start');
let goal = [52, 32];
for (let k = 0; k < 6; k++) {
  const next = [50 + (k % 2 ? 4 : -2), 26 + k * 2];
  const n0 = await page.evaluate(() => window.heatplan.replans().length);
  await page.mouse.move(...at(...goal)); await page.mouse.down(); await page.mouse.move(...at(...next), { steps: 2 }); await page.mouse.up();
  goal = next;
  await page.waitForFunction((n0) => window.heatplan.replans().length > n0 && !window.heatplan.state().planning, n0);
}
const { profile } = await cdp.send('Profiler.stop');
const rp = await page.evaluate(() => window.heatplan.replans().slice(-6).map((r) => r.phases));
// self time per function
const byId = new Map(profile.nodes.map((n) => [n.id, n]));
const self = new Map();
const dts = profile.timeDeltas;
for (let i = 0; i < profile.samples.length; i++) {
  const n = byId.get(profile.samples[i]);
  const f = n.callFrame; const key = `${f.functionName || '(anon)'} ${f.url.split('/').pop()}:${f.lineNumber}`;
  self.set(key, (self.get(key) || 0) + (dts[i + 1] || 0) / 1000);
}
const total = (profile.endTime - profile.startTime) / 1000;
console.log('profile ms', total.toFixed(0));
for (const [k, v] of [...self.entries()].sort((a, b) => b[1] - a[1]).slice(0, 30)) console.log(v.toFixed(1).padStart(8), k);
console.log('re-plans [back, total] ms:', JSON.stringify(rp.map((p) => [p.back, p.total])));
await close(); server.close();
