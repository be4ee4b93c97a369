// Maps of any size in the page, in Debian's chromium driven by playwright-core:
//  1. a 256 x 256 version 2 scenario plans with the exact field: the particles reach the goal,
//     none ends in an obstacle (checked against the map's own width); the brush paints in paper
//     cells (a wider stroke on a larger map); the map survives a reload from the URL fragment;
//  2. the learned field on that map says it was resampled to the network's side and how much
//     free space that closed (never silently);
//  3. a new empty map of a chosen size (128) plans;
//  4. the robot radius slider: at 2 the narrow door closes and the goal is reported sealed off,
//     at 3 a goal next to a wall is in the rim;
//  5. a map whose link would pass the page's limit stays in local storage, the page says so,
//     and a reload brings it back;
//  6. map files: den101d.map through the file input and through a synthetic drop, a ROS map
//     (.yaml + .pgm), planning on the imported map; a .map with a short row shows the error and
//     keeps the previous map; a 512 x 512 imported map survives a reload from the URL;
//  7. the <heat-planner> element takes a version 2 scenario of another size.
// Run: node sizes.test.mjs (after `make wasm`). Exit code 0 = pass.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import { fileURLToPath } from 'node:url';
import { launch, checks, pageErrors } from './browser.mjs';
import { serve } from '../../scripts/serve.mjs';

const OUT = fileURLToPath(new URL('./out/', import.meta.url));
fs.mkdirSync(OUT, { recursive: true });
const WWW = fileURLToPath(new URL('../../www/', import.meta.url));
const MAPS = fileURLToPath(new URL('../data/maps/', import.meta.url));

// A narrow-door map at four times the paper's side: version 2, rects in the map's cells.
export const BIG = {
  version: 2,
  name: 'browser-test-door-256',
  size: [256, 256],
  obstacles: [{ rect: [120, 0, 16, 112] }, { rect: [120, 140, 16, 116] }],
  goals: [[208, 128]],
  starts: { rect: [16, 16, 80, 224] },
  particles: 3000,
  seed: 7,
};

// The paper's map with a door of 4 cells: open for radius 1, closed for radius 2. Goal B lies
// 3 cells right of the wall: in the rim from radius 3 on.
const DOOR = {
  name: 'browser-test-door-4',
  size: 64,
  obstacles: [{ rect: [30, 0, 4, 30] }, { rect: [30, 34, 4, 30] }],
  goals: [[52, 32], [36.5, 10.5]],
  starts: { rect: [4, 4, 20, 56] },
  particles: 1000,
  seed: 3,
};

const { log, check, finish } = checks('sizes');

async function waitReady(page, timeout = 120000) {
  await page.waitForFunction(() => window.heatplan && window.heatplan.ready && window.heatplan.state().planVersion >= 1, null, { timeout, polling: 100 });
}

async function waitDone(page, minPlan = 1, timeout = 180000) {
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

async function planVersion(page) {
  return page.evaluate(() => window.heatplan.state().planVersion);
}

/** Particles on an obstacle cell or off the map, checked in the page against the map's size. */
async function particlesInObstacles(page) {
  return page.evaluate(() => {
    const { width, height } = window.heatplan.state();
    const pos = window.heatplan.positions();
    const mask = window.heatplan.obstacles();
    let n = 0;
    for (let i = 0; i < pos.length; i += 2) {
      const x = Math.floor(pos[i]);
      const y = Math.floor(pos[i + 1]);
      if (x < 0 || y < 0 || x >= width || y >= height || mask[y * width + x]) n++;
    }
    return n;
  });
}

/** Client coordinates of map point (x, y), in the map's cells. */
async function mapPoint(page, x, y) {
  const r = await page.locator('#map').boundingBox();
  const { width, height } = await page.evaluate(() => window.heatplan.state());
  return [r.x + (x / width) * r.width, r.y + (y / height) * r.height];
}

const obstacleCount = (page) => page.evaluate(() => window.heatplan.obstacles().reduce((a, b) => a + b, 0));
const obstacleString = (page) => page.evaluate(() => window.heatplan.obstacles().join(''));

/** Set a range input as a user would (input, then change). */
async function slide(page, id, value) {
  await page.evaluate(([id, value]) => {
    const el = document.getElementById(id);
    el.value = String(value);
    el.dispatchEvent(new Event('input', { bubbles: true }));
    el.dispatchEvent(new Event('change', { bubbles: true }));
  }, [id, value]);
}

async function main() {
  const server = await serve(WWW, 0);
  const base = `http://127.0.0.1:${server.address().port}/`;
  const { context, close } = await launch();
  const page = context.pages()[0] || (await context.newPage());
  const errors = pageErrors(page);

  try {
    await page.goto(`${base}?scenario=${encodeURIComponent(JSON.stringify(BIG))}&speed=16`);

    await check('a 256 x 256 version 2 scenario plans with the exact field: the particles reach the goal', async () => {
      const s = await waitDone(page);
      log('256 state', JSON.stringify({ ...s, levelTable: undefined }));
      assert.equal(s.width, 256);
      assert.equal(s.height, 256);
      assert.equal(s.field, 'exact');
      const geom = await page.evaluate(() => window.heatplan.geometry());
      assert.equal(s.fieldLen, geom.fieldLen);
      assert.equal(await page.evaluate(() => window.heatplan.engine.fields.field.length), geom.fieldLen, 'the worker field has the geometry\'s fieldLen');
      assert.equal(await page.evaluate(() => window.heatplan.engine.fields.heat.length / window.heatplan.limits().levels), geom.cells);
      assert.equal(s.particles, BIG.particles);
      assert.ok(s.reachedPerGoal[0] >= 0.95 * s.particles, `reached ${s.reachedPerGoal[0]} of ${s.particles}`);
      assert.equal(s.inObstacle, 0);
      assert.equal(await particlesInObstacles(page), 0);
      const canvas = await page.evaluate(() => [document.getElementById('map').width, document.getElementById('map').height]);
      assert.equal(canvas[0], canvas[1], `a square map on a square canvas: ${canvas}`);
      assert.ok(canvas[0] >= 400, `the map fills its box: ${canvas}`);
      assert.match(await page.textContent('#map-desc'), /Map of 256 by 256 cells/);
      await page.screenshot({ path: `${OUT}sizes-256.png` });
    });

    await check('the brush paints in paper cells on a 256 x 256 map (a 4-paper-cell brush is 16 cells wide)', async () => {
      const v = await planVersion(page);
      const before = await obstacleCount(page);
      await page.keyboard.press('b');
      assert.match(await page.textContent('#size-out'), /16 cells/);
      const [x0, y0] = await mapPoint(page, 160, 40);
      const [x1, y1] = await mapPoint(page, 240, 40);
      await page.mouse.move(x0, y0);
      await page.mouse.down();
      await page.mouse.move(x1, y1, { steps: 10 });
      await page.mouse.up();
      const added = (await obstacleCount(page)) - before;
      log(`stroke of 80 cells added ${added} obstacle cells`);
      assert.ok(added >= 80 * 14 && added <= 100 * 18, `added ${added}`);
      const s = await waitDone(page, v + 1);
      assert.equal(s.inObstacle, 0);
      assert.ok(s.reachedPerGoal[0] >= 0.9 * s.particles, `reached after the stroke: ${s.reachedPerGoal[0]}`);
    });

    await check('the 256 x 256 map survives a reload from the URL (version 2 scenario in the fragment)', async () => {
      await page.waitForTimeout(400); // written 250 ms after the last edit
      const url = page.url();
      assert.match(url, /#scenario=/);
      assert.match(decodeURIComponent(url.split('#scenario=')[1]), /"version":2.*"png":/);
      const before = await obstacleString(page);
      await page.reload();
      await waitReady(page);
      const s = await page.evaluate(() => window.heatplan.state());
      assert.equal(s.width, 256);
      assert.equal(await obstacleString(page), before);
    });

    await check('the learned field on a 256 x 256 map says it was resampled to 64 x 64 and how much free space closed', async () => {
      if (!(await page.evaluate(() => window.heatplan.engine.hasLearned))) {
        log('skip: this build has no learned field');
        return;
      }
      const v = await planVersion(page);
      await page.selectOption('#field', 'learned');
      await page.waitForFunction((v) => window.heatplan.state().planVersion > v && !window.heatplan.state().planning, v, { timeout: 120000 });
      const s = await page.evaluate(() => window.heatplan.state());
      log('resampling', JSON.stringify(s.resampling));
      assert.ok(s.resampling && s.resampling.factor === 4, JSON.stringify(s.resampling));
      assert.ok(s.resampling.freeClosed >= 0 && s.resampling.freeClosed < 1);
      const note = await page.textContent('#resampled');
      log('note:', note);
      assert.match(note, /resampled to 64 × 64/);
      assert.match(note, /closed \d+(\.\d+)?% of the free space/);
      assert.match(await page.evaluate(() => window.heatplan.statusText()), /resampled to 64 × 64/);
      const v2 = await planVersion(page);
      await page.selectOption('#field', 'exact');
      await waitDone(page, v2 + 1);
      assert.equal(await page.textContent('#resampled'), '', 'the exact field needs no resampling');
    });

    await check('a new empty 128 x 128 map from the size selector plans', async () => {
      const v = await planVersion(page);
      await page.selectOption('#new-size', '128');
      await page.click('#new-map');
      const s = await waitDone(page, v + 1);
      assert.equal(s.width, 128);
      assert.equal(s.height, 128);
      assert.equal(await obstacleCount(page), 0);
      assert.equal(s.goals, 1);
      assert.ok(s.reachedPerGoal[0] >= 0.95 * s.particles, `reached ${s.reachedPerGoal[0]} of ${s.particles}`);
      // Undo brings the 256 map back.
      await page.click('#undo');
      assert.equal((await page.evaluate(() => window.heatplan.state())).width, 256);
    });

    await check('robot radius: at 2 the 4-cell door closes and the goal is sealed off; at 3 a goal by the wall is in the rim', async () => {
      let v = await planVersion(page);
      await page.evaluate((t) => window.heatplan.load(t), JSON.stringify(DOOR));
      let s = await waitDone(page, v + 1);
      assert.equal(s.radius, 1);
      assert.ok(s.reachedPerGoal[0] + s.reachedPerGoal[1] >= 0.95 * s.particles, `radius 1 passes the door: ${s.reachedPerGoal}`);
      assert.deepEqual(s.goalStates, ['reachable', 'reachable']);
      v = await planVersion(page);
      await slide(page, 'radius', 2);
      s = await waitDone(page, v + 1);
      log('radius 2', JSON.stringify({ radius: s.radius, reachable: s.reachablePerGoal, reached: s.reachedPerGoal, stranded: s.stranded }));
      assert.equal(s.radius, 2);
      assert.deepEqual(s.reachablePerGoal, [0, 0], 'no start reaches the goals through the closed door');
      assert.equal(s.reached, 0);
      const status = await page.evaluate(() => window.heatplan.statusText());
      log('status at radius 2:', status);
      assert.match(status, /goals A and B are sealed off: no path wide enough for a robot of radius 2 cells/i);
      await page.screenshot({ path: `${OUT}sizes-radius-2.png` });
      v = await planVersion(page);
      await slide(page, 'radius', 3);
      s = await waitDone(page, v + 1);
      assert.equal(s.goalStates[1], 'in-rim', JSON.stringify(s.goalStates));
      assert.match(await page.evaluate(() => window.heatplan.statusText()), /goal B sits in the insulating rim/i);
      // The radius goes into the scenario (version 2) and comes back from the URL.
      await page.waitForTimeout(400);
      assert.match(decodeURIComponent(page.url()), /"radius":3/);
      await page.reload();
      await waitReady(page);
      assert.equal((await page.evaluate(() => window.heatplan.state())).radius, 3);
      assert.equal(await page.inputValue('#radius'), '3');
      v = await planVersion(page);
      await slide(page, 'radius', 1);
      await waitDone(page, v + 1);
    });

    await check('a map whose link would be too long stays in this browser, the page says so, and a reload brings it back', async () => {
      // 30,000 start points: about 0.6 MB of address, over the page's limit.
      const points = [];
      for (let i = 0; i < 30000; i++) points.push([+(6 + (i % 150) * 0.1).toFixed(2), +(6 + Math.floor(i / 150) * 0.25).toFixed(2)]);
      const heavy = { ...DOOR, name: 'browser-test-many-starts', starts: points, particles: 500 };
      const v = await planVersion(page);
      await page.evaluate((t) => window.heatplan.load(t), JSON.stringify(heavy));
      await waitReady(page);
      await page.waitForFunction((v) => window.heatplan.state().planVersion > v, v, { timeout: 60000 });
      const s = await page.evaluate(() => window.heatplan.state());
      const keep = await page.evaluate(() => window.heatplan.keep());
      log('keep', JSON.stringify(keep));
      assert.equal(s.kept, 'local');
      assert.ok(keep.urlLength > keep.limit);
      assert.ok(page.url().length <= keep.limit);
      assert.match(page.url(), /#map=local$/);
      const text = await page.textContent('#keep');
      log('keep note:', text);
      assert.match(text, /too large for a link/);
      assert.match(text, /kept in this browser/);
      await page.reload();
      await waitReady(page);
      const starts = await page.evaluate(() => window.heatplan.engine.starts);
      assert.equal(starts.points.length, points.length);
      assert.equal((await page.evaluate(() => window.heatplan.state())).kept, 'local');
      // A small map goes back into the address.
      await page.evaluate((t) => window.heatplan.load(t), JSON.stringify(DOOR));
      assert.match(page.url(), /#scenario=/);
      assert.equal(await page.textContent('#keep'), '');
    });

    const canImport = await page.evaluate(() => typeof window.heatplan.engine.probe.import_map === 'function');
    if (!canImport) log('SKIP the map file checks: this wasm has no Planner.import_map');
    const den = fs.readFileSync(`${MAPS}den101d.map`);
    let denObstacles = null;

    if (canImport) {
      await check('den101d.map through the file input: imported at the chosen size, reported, and planned on', async () => {
        await page.evaluate(() => window.heatplan.engine.setField('exact'));
        const v = await planVersion(page);
        await page.setInputFiles('#import', { name: 'den101d.map', mimeType: 'application/octet-stream', buffer: den });
        await page.waitForFunction(() => window.heatplan.state().importReport, null, { timeout: 30000 });
        const s = await page.evaluate(() => window.heatplan.state());
        log('import report', JSON.stringify(s.importReport), 'size', s.width, s.height);
        assert.equal(Math.max(s.width, s.height), 256, 'the longest side is the default 256');
        assert.ok(Math.abs(s.width / s.height - 73 / 41) < 0.05, `the aspect ratio is kept: ${s.width} x ${s.height}`);
        const status = await page.evaluate(() => window.heatplan.statusText());
        log('status:', status);
        assert.match(status, /Imported den101d\.map \(movingai\): 73 × 41 px resampled to 256 × 144 cells/);
        assert.match(status, /closed \d+(\.\d+)?% of the free space/);
        denObstacles = await obstacleString(page);
        // The import chose a goal (the report says where) and start points; the page plans on it.
        const d = await waitDone(page, v + 1);
        log('den101d run', JSON.stringify({ particles: d.particles, goals: d.goals, reached: d.reached, stranded: d.stranded, moving: d.moving, inObstacle: d.inObstacle }));
        assert.ok(d.goals >= 1, 'the imported map has a goal');
        assert.equal(d.inObstacle, 0);
        assert.equal(await particlesInObstacles(page), 0);
        const reachable = d.reachablePerGoal[0];
        assert.ok(reachable > 0, 'some particles can reach the goal');
        assert.ok(d.reachedPerGoal[0] >= 0.9 * reachable, `reached ${d.reachedPerGoal[0]} of the ${reachable} that can`);
        await page.screenshot({ path: `${OUT}sizes-den101d.png` });
      });

      await check('den101d.map dropped on the page (a synthetic drop event) imports the same map', async () => {
        await page.evaluate((t) => window.heatplan.load(t), JSON.stringify(DOOR));
        await page.waitForFunction(() => window.heatplan.state().width === 64);
        const dt = await page.evaluateHandle((bytes) => {
          const t = new DataTransfer();
          t.items.add(new File([new Uint8Array(bytes)], 'den101d.map', { type: '' }));
          return t;
        }, Array.from(den));
        await page.dispatchEvent('#map', 'dragenter', { dataTransfer: dt });
        await page.dispatchEvent('#map', 'dragover', { dataTransfer: dt });
        await page.dispatchEvent('#map', 'drop', { dataTransfer: dt });
        await page.waitForFunction(() => window.heatplan.state().importReport && window.heatplan.state().width !== 64, null, { timeout: 30000 });
        assert.equal(await obstacleString(page), denObstacles);
        assert.match(await page.evaluate(() => window.heatplan.statusText()), /Imported den101d\.map/);
      });

      await check('a ROS map (.yaml + .pgm, picked together) imports', async () => {
        const dir = `${MAPS}ros-small-warehouse/`;
        await page.setInputFiles('#import', [
          { name: 'map.yaml', mimeType: 'text/yaml', buffer: fs.readFileSync(`${dir}map.yaml`) },
          { name: 'map.pgm', mimeType: 'image/x-portable-graymap', buffer: fs.readFileSync(`${dir}map.pgm`) },
        ]);
        await page.waitForFunction(() => /Imported map/.test(window.heatplan.statusText()) || document.getElementById('message').classList.contains('error'), null, { timeout: 60000 });
        const msg = await page.evaluate(() => window.heatplan.statusText());
        log('ROS status:', msg);
        assert.match(msg, /Imported map\.yaml \+ map\.pgm \(ros\): 1536 × 1504 px/);
        assert.match(msg, /a cell is [\d.]+ m/);
        const s = await page.evaluate(() => window.heatplan.state());
        assert.equal(Math.max(s.width, s.height), 256);
      });

      await check('a pooling that erases the walls says so: maze512-4-0 at 128 under majority loses every wall, and the page says how many', async () => {
        const before = { pool: await page.inputValue('#import-pool'), size: await page.inputValue('#import-size') };
        const details = 'details.import-options';
        const wasOpen = await page.evaluate((d) => document.querySelector(d).open, details);
        await page.evaluate((d) => { document.querySelector(d).open = true; }, details);
        await page.selectOption('#import-pool', 'majority');
        await page.selectOption('#import-size', '128');
        try {
          await page.setInputFiles('#import', { name: 'maze512-4-0.map', mimeType: 'application/octet-stream', buffer: fs.readFileSync(`${MAPS}maze512-4-0.map`) });
          await page.waitForFunction(() => /Imported maze512-4-0\.map/.test(window.heatplan.statusText()), null, { timeout: 60000 });
          const s = await page.evaluate(() => window.heatplan.state());
          assert.equal(s.importReport.obstaclesOpened, 1);
          const status = await page.evaluate(() => window.heatplan.statusText());
          log('status:', status);
          assert.match(status, /erased 100\.0% of the obstacle pixels/);
          assert.match(status, /--pool any keeps every wall/);
        } finally {
          await page.selectOption('#import-pool', before.pool);
          await page.selectOption('#import-size', before.size);
          await page.evaluate(([d, open]) => { document.querySelector(d).open = open; }, [details, wasOpen]);
        }
      });

      await check('the 8 px maze at 256: the Neumann score plans its 2-cell corridors, all but a few with the drift clipped per axis; the paper\'s score does not', async () => {
        await page.selectOption('#field', 'exact-neumann');
        const v = await planVersion(page);
        await page.setInputFiles('#import', { name: 'maze512-8-0.map', mimeType: 'application/octet-stream', buffer: fs.readFileSync(`${MAPS}maze512-8-0.map`) });
        await page.waitForFunction(() => /Imported maze512-8-0\.map/.test(window.heatplan.statusText()), null, { timeout: 60000 });
        const n = await waitDone(page, v + 1);
        assert.equal(n.field, 'exact-neumann');
        assert.equal(n.width, 256);
        assert.equal(n.inObstacle, 0);
        // A 256 x 256 map runs 400 iterations a level, and the level line says so.
        assert.equal(await page.evaluate(() => window.heatplan.geometry().itersPerLevel), 400);
        assert.match(await page.textContent('#levelinfo'), /iteration 400 \/ 400 /);
        // The heat kernel of the overlay came with the plan (the field is taken from it).
        await page.waitForFunction(() => window.heatplan.engine.fields.heat && window.heatplan.engine.fields.heat.length === window.heatplan.limits().levels * window.heatplan.geometry().cells, null, { timeout: 30000 });
        const reachable = n.reachablePerGoal[0];
        log('maze, exact-neumann', JSON.stringify({ particles: n.particles, reachable, reached: n.reachedPerGoal }));
        assert.ok(n.reachedPerGoal[0] >= 0.4 * reachable, `exact-neumann reached ${n.reachedPerGoal[0]} of the ${reachable} that can`);
        await page.screenshot({ path: `${OUT}sizes-maze-neumann.png` });
        // With the drift clipped per axis (the checkbox) the particles follow the corridors home.
        await page.check('#clip-axis');
        // As after a change of the rule, the run goes back to its start and waits for Play.
        await page.waitForFunction(() => window.heatplan.state().clipPerAxis && !window.heatplan.state().done, null, { timeout: 30000 });
        await page.click('#play');
        const a = await waitDone(page);
        log('maze, exact-neumann, clipped per axis', JSON.stringify({ reached: a.reachedPerGoal }));
        assert.ok(a.reachedPerGoal[0] >= 0.95 * reachable, `per axis: reached ${a.reachedPerGoal[0]} of ${reachable}`);
        assert.match(page.url(), /[?&#]clip=axis\b|clip=axis/);
        await page.screenshot({ path: `${OUT}sizes-maze-per-axis.png` });
        await page.uncheck('#clip-axis');
        const v2 = await planVersion(page);
        await page.selectOption('#field', 'exact');
        const p = await waitDone(page, v2 + 1);
        log('maze, exact', JSON.stringify({ reached: p.reachedPerGoal }));
        assert.ok(p.reachedPerGoal[0] <= 0.1 * reachable, `exact reached ${p.reachedPerGoal[0]} of ${reachable}`);
      });

      await check('a .map with a short row shows the error and keeps the previous map', async () => {
        await page.evaluate((t) => window.heatplan.load(t), JSON.stringify(DOOR));
        await page.waitForFunction(() => window.heatplan.state().width === 64);
        const before = await obstacleString(page);
        const bad = 'type octile\nheight 3\nwidth 4\nmap\n....\n..\n....\n';
        await page.setInputFiles('#import', { name: 'short-row.map', mimeType: 'application/octet-stream', buffer: Buffer.from(bad) });
        await page.waitForFunction(() => document.getElementById('message').classList.contains('error'), null, { timeout: 30000 });
        const msg = await page.textContent('#message');
        log('bad file message:', msg);
        assert.match(msg, /Could not import short-row\.map: .*short-row\.map/);
        assert.match(msg, /unchanged/);
        assert.equal(await obstacleString(page), before, 'the map is still there');
        const s = await page.evaluate(() => window.heatplan.state());
        assert.equal(s.width, 64);
        assert.equal(s.goals, DOOR.goals.length);
      });

      await check('a 512 x 512 imported map survives a reload from the URL', async () => {
        await page.click('.import-options summary'); // the options are folded away
        await page.selectOption('#import-size', '512');
        await page.setInputFiles('#import', { name: '16room_000.map', mimeType: 'application/octet-stream', buffer: fs.readFileSync(`${MAPS}16room_000.map`) });
        await page.waitForFunction(() => window.heatplan.state().width === 512, null, { timeout: 60000 });
        await page.waitForTimeout(400);
        const keep = await page.evaluate(() => window.heatplan.keep());
        log('512 link', JSON.stringify(keep));
        assert.equal(keep.where, 'url');
        assert.match(page.url(), /#scenario=/);
        const before = await obstacleString(page);
        await page.reload();
        await page.waitForFunction(() => window.heatplan && window.heatplan.ready && window.heatplan.state().width === 512, null, { timeout: 120000 });
        assert.equal(await obstacleString(page), before);
        const s = await page.evaluate(() => window.heatplan.state());
        assert.equal(s.height, 512);
      });
    }

    await check('the <heat-planner> element takes a version 2 scenario of another size', async () => {
      const embed = await context.newPage();
      embed.on('pageerror', (e) => errors.push(`embed: ${e.message}`));
      const small = { ...BIG, size: [128, 96], obstacles: [{ rect: [60, 0, 8, 40] }, { rect: [60, 56, 8, 40] }], goals: [[104, 48]], starts: { rect: [8, 8, 40, 80] }, particles: 500 };
      await embed.goto(`${base}embed.html?scenario=${encodeURIComponent(JSON.stringify(small))}&speed=8`);
      await embed.waitForFunction(() => {
        const s = window.heatplan && window.heatplan.state();
        return s && s.planVersion >= 1 && s.done;
      }, null, { timeout: 120000 });
      const s = await embed.evaluate(() => window.heatplan.state());
      await embed.screenshot({ path: `${OUT}sizes-embed.png` });
      await embed.close();
      assert.equal(s.width, 128);
      assert.equal(s.height, 96);
      assert.ok(s.reachedPerGoal[0] >= 475, `embed: reached ${s.reachedPerGoal[0]}`);
    });

    await check('no uncaught errors on the page', async () => {
      assert.deepEqual(errors.filter((e) => !/willReadFrequently/.test(e)), []);
    });
  } finally {
    await close();
    server.close();
  }
  finish();
}

await main();
