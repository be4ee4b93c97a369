// Node tests of the built wasm package (www/pkg, wasm-pack --target web): the API's error
// paths come back as JS exceptions with a message, and the module keeps working afterwards.
// Run: node --test api.test.mjs (after `make wasm`).
import test from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import { fileURLToPath } from 'node:url';

const pkg = new URL('../../www/pkg/', import.meta.url);
const wasm = await import(new URL('heatplan.js', pkg));
wasm.initSync({ module: fs.readFileSync(fileURLToPath(new URL('heatplan_bg.wasm', pkg))) });
const { Planner } = wasm;

const SPEC_EXAMPLE = JSON.stringify({
  name: 'two-goals-one-sealed',
  size: 64,
  obstacles: [{ rect: [20, 8, 6, 40] }, { disc: [44, 44, 5] }],
  mask: null,
  goals: [[10.5, 10.5], [54.5, 50.0]],
  starts: { rect: [40, 4, 20, 20] },
  particles: 100,
  seed: 7,
});

/** Assert that fn throws an Error whose message matches re. */
function throwsWith(fn, re) {
  let caught = null;
  try {
    fn();
  } catch (e) {
    caught = e;
  }
  assert.ok(caught, `expected an exception matching ${re}`);
  assert.ok(caught instanceof Error, `expected an Error, got ${typeof caught}: ${caught}`);
  assert.match(caught.message, re);
  return caught.message;
}

function planned(json = SPEC_EXAMPLE) {
  const p = new Planner();
  p.load_scenario(json);
  p.compute();
  return p;
}

test('set_map rejects bad masks, goals and start regions', () => {
  const p = new Planner();
  const mask = new Uint8Array(4096);
  throwsWith(() => p.set_map(new Uint8Array(10), new Float32Array([5, 5]), 'anywhere', new Float32Array()), /^mask: expected 4096 cells/);
  throwsWith(() => p.set_map(mask, new Float32Array([5]), 'anywhere', new Float32Array()), /^goals: expected x, y pairs/);
  throwsWith(() => p.set_map(mask, new Float32Array([5, 70]), 'anywhere', new Float32Array()), /^goals\[0\]: .*outside the map/);
  throwsWith(() => p.set_map(mask, new Float32Array([5, 5, NaN, 3]), 'anywhere', new Float32Array()), /^goals\[1\]: non-finite/);
  throwsWith(() => p.set_map(mask, new Float32Array([5, 5]), 'rect', new Float32Array([1, 2, 3])), /^starts: a rect needs 4 numbers/);
  throwsWith(() => p.set_map(mask, new Float32Array([5, 5]), 'rect', new Float32Array([1, 2, -3, 4])), /^starts: w and h must be positive/);
  throwsWith(() => p.set_map(mask, new Float32Array([5, 5]), 'rect', new Float32Array([60, 2, 10, 4])), /^starts: the rect must lie on the map/);
  throwsWith(() => p.set_map(mask, new Float32Array([5, 5]), 'circle', new Float32Array()), /^starts: unknown kind 'circle'/);
  throwsWith(() => p.set_map(new Uint8Array(4096).fill(1), new Float32Array([5, 5]), 'anywhere', new Float32Array()), /no free cell/);
  throwsWith(() => p.set_map(mask, new Float32Array(40), 'anywhere', new Float32Array()), /^goals: at most 16 goals/);
});

test('load_scenario reports the offending field and keeps the current map', () => {
  const p = new Planner();
  p.load_scenario(SPEC_EXAMPLE);
  const before = p.obstacles();
  throwsWith(() => p.load_scenario('{"size": 64, '), /not JSON/);
  throwsWith(() => p.load_scenario(JSON.stringify({ ...JSON.parse(SPEC_EXAMPLE), colour: 'red' })), /unknown field "colour"/);
  throwsWith(() => p.load_scenario(JSON.stringify({ ...JSON.parse(SPEC_EXAMPLE), size: 32 })), /^size: must be 64/);
  throwsWith(() => p.load_scenario(JSON.stringify({ ...JSON.parse(SPEC_EXAMPLE), goals: [[10, 99]] })), /goals\[0\]/);
  throwsWith(() => p.load_scenario(JSON.stringify({ ...JSON.parse(SPEC_EXAMPLE), goals: [] })), /^goals: at least one goal/);
  throwsWith(() => p.load_scenario(JSON.stringify({ ...JSON.parse(SPEC_EXAMPLE), obstacles: [{ rect: [0, 0, -1, 4] }] })), /obstacles\[0\]\.rect/);
  throwsWith(() => p.load_scenario(JSON.stringify({ ...JSON.parse(SPEC_EXAMPLE), particles: 0 })), /^particles: must be at least 1/);
  assert.deepEqual(p.obstacles(), before, 'a rejected scenario must not change the map');
  assert.equal(p.name(), 'two-goals-one-sealed');
});

test('field, rule and level arguments are checked', () => {
  const p = new Planner();
  throwsWith(() => p.set_field('neural'), /^field: unknown field 'neural'/);
  assert.equal(p.field(), 'exact');
  throwsWith(() => p.set_rule('bounce'), /unknown collision rule 'bounce'/);
  assert.equal(p.rule(), 'reject');
  throwsWith(() => wasm.level_sigma(0), /^level: must be 1..=10/);
  throwsWith(() => wasm.level_heat_time(11), /^level: must be 1..=10/);
  assert.equal(wasm.level_sigma(10), 85);
  assert.equal(wasm.level_heat_time(1), 12.5);
});

test('calls in the wrong order explain what is missing', () => {
  const p = new Planner();
  p.load_scenario(SPEC_EXAMPLE);
  throwsWith(() => p.reset(100, 1n), /^field: nothing computed yet/);
  throwsWith(() => p.step(1), /^run: no run yet/);
  throwsWith(() => p.export_field(), /^field: nothing computed yet/);
  throwsWith(() => p.heat(3), /^heat: nothing computed yet/);
  throwsWith(() => p.forward_advance_to(10), /^forward: call forward_reset/);
  const empty = new Planner();
  empty.compute();
  throwsWith(() => empty.reset(100, 1n), /^goals: add at least one goal/);
});

test('run arguments and imported fields are validated', () => {
  const p = planned();
  throwsWith(() => p.reset(0, 1n), /^particles: must be 1..=100000/);
  throwsWith(() => p.reset(1_000_000, 1n), /^particles: must be 1..=100000/);
  throwsWith(() => p.import_field(new Float32Array(12)), /^field: expected 81920 floats/);
  const bad = new Float32Array(81920);
  bad[5] = Infinity;
  throwsWith(() => p.import_field(bad), /^field: non-finite value at index 5/);
  throwsWith(() => p.score(0), /^level: must be 1..=10/);
  // A start region with no free point.
  const q = new Planner();
  const mask = new Uint8Array(4096);
  for (let y = 10; y < 30; y++) for (let x = 10; x < 30; x++) mask[y * 64 + x] = 1;
  q.set_map(mask, new Float32Array([50, 50]), 'rect', new Float32Array([12, 12, 10, 10]));
  q.compute();
  throwsWith(() => q.reset(100, 1n), /^starts: no free point/);
  // The forward process needs a goal that releases heat.
  const r = new Planner();
  r.set_map(mask, new Float32Array([20, 20]), 'anywhere', new Float32Array());
  throwsWith(() => r.forward_reset(100, 1n, true), /^forward: no goal releases heat/);
  r.forward_reset(100, 1n, false); // without insulators the walk starts anyway
  const edge = new Planner();
  edge.set_map(new Uint8Array(4096), new Float32Array([0.5, 0.5]), 'anywhere', new Float32Array());
  throwsWith(() => edge.forward_reset(100, 1n, false), /^forward: no goal releases heat/);
  r.forward_advance_to(50);
  assert.equal(r.forward_steps(), 50);
});

test('the learned field either works or explains why not', () => {
  const p = new Planner();
  p.load_scenario(SPEC_EXAMPLE);
  p.set_field('learned');
  if (p.has_learned()) {
    p.compute();
    assert.equal(p.export_field().length, 81920);
  } else {
    throwsWith(() => p.compute(), /^learned: /);
  }
});

test('the Gaussian-diffusion U-net needs its weights handed over, and checks them', () => {
  const p = new Planner();
  p.load_scenario(SPEC_EXAMPLE);
  p.set_field('learned-gaussian');
  assert.equal(p.has_learned_gaussian(), false);
  throwsWith(() => p.compute_field(), /^learned-gaussian: no weights loaded/);
  throwsWith(() => p.load_weights('learned-gaussian', new Uint8Array([1, 2, 3])), /^load_weights\(learned-gaussian\): /);
  throwsWith(() => p.load_weights('exact', new Uint8Array(8)), /load_weights/);
  assert.equal(p.has_learned_gaussian(), false);
  p.load_weights('learned-gaussian', fs.readFileSync(fileURLToPath(new URL('gaussian.bpk', pkg))));
  assert.equal(p.has_learned_gaussian(), true);
  p.compute_field();
  const f = p.export_field();
  assert.equal(f.length, 81920);
  assert.ok(f.some((v) => v !== 0) && f.every(Number.isFinite));
});

test('after all those errors the module still plans', () => {
  const p = planned();
  p.reset(500, 7n);
  assert.equal(p.positions().length, 1000);
  assert.deepEqual([p.level(), p.iteration()], [10, 0]);
  p.step(1);
  assert.deepEqual([p.level(), p.iteration()], [10, 1]);
  p.step(99);
  assert.deepEqual([p.level(), p.iteration()], [10, 100]);
  p.step(1);
  assert.deepEqual([p.level(), p.iteration()], [9, 1]);
  let done = 0;
  while (!p.done()) done += p.step(50);
  assert.equal(done, 899);
  assert.deepEqual([p.level(), p.iteration(), p.iterations_done()], [1, 100, 1000]);
  const c = p.counts();
  // [particles, moving, reached, collided, stranded, in_obstacle, touched, refused, per goal...]
  assert.equal(c[0], 500);
  assert.equal(c[5], 0, 'no particle inside an obstacle');
  assert.ok(c[2] >= 475, `at least 95% reached a goal, got ${c[2]}`);
  assert.equal(p.statuses().length, 500);
  assert.equal(p.heat(10).length, 4096);
  assert.equal(p.score(10).length, 8192);
  assert.equal(p.render_image().length, 64 * 64 * 4);
  const json = p.scenario_json('again', 500, 7n, false);
  const q = new Planner();
  q.load_scenario(json);
  assert.deepEqual(q.obstacles(), p.obstacles(), 'the exported scenario loads back to the same map');
});
