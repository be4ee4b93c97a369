// The README's screenshot of the page: www/img/screenshot.png (and the side-by-side view,
// www/img/compare.png). Run: node screenshot.mjs (after `make wasm`).
// `node screenshot.mjs teach` writes only the teaching views': www/img/teach-*.png.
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
  const only = process.argv[2];
  if (only !== 'teach') {
    await shoot('?preset=sealed-room&particles=5000&speed=2', ['v'], 860, 'screenshot.png');
    await shoot('?preset=paper-unreachable&speed=2', ['c', 'v'], 700, 'compare.png');
    await shoot('?preset=narrow-door&particles=10000&speed=2', ['t'], 330, 'door.png');
  }
  // The teaching views (js/teach.js): the view in the URL, keys, then the run up to `iterations`.
  async function view(query, { keys = [], iterations = 1000, file, fullPage = false, before = null }) {
    await page.goto(`${base}${query}`);
    await page.waitForFunction(() => window.heatplan?.ready && window.heatplan.state().planVersion >= 1, null, { timeout: 60000 });
    if (before) await before();
    await page.waitForFunction((n) => window.heatplan.state().iterationsDone >= n || window.heatplan.state().mode === 'forward', iterations, { timeout: 120000 });
    await page.evaluate(() => window.heatplan.engine.pause());
    for (const k of keys) await page.keyboard.press(k);
    await page.waitForTimeout(900); // the worker's angle maps, the status line
    await page.screenshot({ path: `${WWW}img/${file}`, fullPage });
    console.log(`wrote www/img/${file}`);
  }
  const at = async (x, y) => {
    const r = await page.locator('#map').boundingBox();
    return [r.x + (x / 64) * r.width, r.y + (y / 64) * r.height];
  };
  await view('?preset=sealed-room&speed=8&view=levels', { keys: ['Home', 'ArrowRight', 'ArrowRight', 'ArrowRight', 'ArrowRight'], file: 'teach-levels.png' });
  await view('?preset=present-door&speed=8&view=cross-section', {
    keys: ['Home', 'ArrowRight', 'ArrowRight'], file: 'teach-cross-section.png',
    before: async () => {
      const a = await at(62, 20);
      const b = await at(2, 20);
      await page.mouse.move(...a);
      await page.mouse.down();
      await page.mouse.move(...b, { steps: 8 });
      await page.mouse.up();
    },
  });
  await page.setViewportSize({ width: 1280, height: 1180 });
  await view('?preset=maze&speed=8&view=compare', { keys: ['Home', 'ArrowRight', 'ArrowRight'], file: 'teach-compare.png' });
  await page.setViewportSize({ width: 1280, height: 860 });
  await view('?preset=paper-two-goals&particles=5000&speed=2&view=plots', { iterations: 640, file: 'teach-plots.png' });
  await page.setViewportSize({ width: 1280, height: 720 });
  await page.goto(`${base}?view=present&step=2&speed=2`);
  await page.waitForFunction(() => window.heatplan?.ready && window.heatplan.engine.name === 'present-door' && window.heatplan.engine.forwardFrame > 240, null, { timeout: 60000 });
  await page.screenshot({ path: `${WWW}img/teach-present.png` });
  console.log('wrote www/img/teach-present.png');
  await page.goto(`${base}?view=present&step=1&speed=2`);
  await page.waitForFunction(() => window.heatplan?.ready && window.heatplan.engine.name === 'present-door' && window.heatplan.engine.forwardFrame > 240, null, { timeout: 60000 });
  await page.screenshot({ path: `${WWW}img/teach-present-walls.png` });
  console.log('wrote www/img/teach-present-walls.png');
} finally {
  await close();
}
// A phone (390 px, touch): the cross-section view stacked under the map.
const phone = await launch({ viewport: { width: 390, height: 844 }, hasTouch: true, isMobile: true, deviceScaleFactor: 2 });
try {
  const page = phone.context.pages()[0] || (await phone.context.newPage());
  await page.goto(`${base}?preset=present-door&speed=8&view=cross-section`);
  await page.waitForFunction(() => window.heatplan?.ready && window.heatplan.state().iterationsDone >= 1000, null, { timeout: 120000 });
  await page.keyboard.press('Home');
  await page.keyboard.press('ArrowRight');
  await page.keyboard.press('ArrowRight');
  await page.evaluate(() => window.heatplan.teach().section.setLine(62, 20, 2, 20));
  await page.evaluate(() => window.scrollTo(0, document.getElementById('map').getBoundingClientRect().top + window.scrollY - 8));
  await page.waitForTimeout(600);
  await page.screenshot({ path: `${WWW}img/teach-phone.png` });
  console.log('wrote www/img/teach-phone.png');
} finally {
  await phone.close();
  server.close();
}
