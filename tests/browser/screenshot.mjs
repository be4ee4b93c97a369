// The README's screenshot of the page: www/img/screenshot.png (and the side-by-side view,
// www/img/compare.png). Run: node screenshot.mjs (after `make wasm`).
import { fileURLToPath } from 'node:url';
import { launch } from './browser.mjs';
import { serve } from '../../scripts/serve.mjs';

const WWW = fileURLToPath(new URL('../../www/', import.meta.url));
const server = await serve(WWW, 0);
const base = `http://127.0.0.1:${server.address().port}/`;
const { context, close } = await launch();
const page = context.pages()[0] || (await context.newPage());
await page.setViewportSize({ width: 1280, height: 860 });
try {
  async function shoot(query, keys, iterations, file) {
    await page.goto(`${base}${query}`);
    await page.waitForFunction(() => window.heatplan?.ready && window.heatplan.state().planVersion >= 1);
    for (const k of keys) await page.keyboard.press(k);
    await page.waitForFunction((n) => window.heatplan.state().iterationsDone >= n, iterations, { timeout: 60000 });
    await page.evaluate(() => window.heatplan.engine.pause());
    await page.waitForTimeout(700); // let the status line catch up
    await page.screenshot({ path: `${WWW}img/${file}` });
    console.log(`wrote www/img/${file}`);
  }
  await shoot('?preset=sealed-room&particles=5000&speed=2', ['v'], 860, 'screenshot.png');
  await shoot('?preset=paper-unreachable&speed=2', ['c', 'v'], 700, 'compare.png');
  await shoot('?preset=narrow-door&particles=10000&speed=2', ['t'], 330, 'door.png');
} finally {
  await close();
  server.close();
}
