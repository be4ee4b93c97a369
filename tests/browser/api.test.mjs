// Node tests of the built wasm package (www/pkg, wasm-pack --target web): the API's error
// paths come back as JS exceptions with a message, and the module keeps working afterwards.
// Run: node --test api.test.mjs (after `make wasm`).
import test from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import { fileURLToPath } from 'node:url';

const pkg = new URL('../../www/pkg/', import.meta.url);
const wasm = await import(new URL('heatplan.js', pkg));
const exports = wasm.initSync({ module: fs.readFileSync(fileURLToPath(new URL('heatplan_bg.wasm', pkg))) });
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
  p.compute_heat();
  p.compute_field();
  return p;
}

const L = wasm.limits();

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
  throwsWith(() => p.set_map(mask, new Float32Array(40), 'anywhere', new Float32Array()), new RegExp(`^goals: at most ${L.maxGoals} goals`));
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
  assert.equal(p.scenario().name, 'two-goals-one-sealed');
});

test('field, rule and level arguments are checked', () => {
  const p = new Planner();
  throwsWith(() => p.set_field('neural'), /^field: unknown field 'neural'/);
  throwsWith(() => p.set_rule('bounce'), /unknown collision rule 'bounce'/);
  throwsWith(() => p.score(0), /^level: must be 1..=10/);
  assert.equal(L.levelTable.length, L.levels);
  assert.equal(L.levelTable[L.levels - 1].sigma, 85);
  assert.equal(L.levelTable[0].heatTime, 12.5);
});

test('calls in the wrong order explain what is missing', () => {
  const p = new Planner();
  p.load_scenario(SPEC_EXAMPLE);
  throwsWith(() => p.reset(100, 1n), /^field: nothing computed yet/);
  throwsWith(() => p.step(1), /^run: no run yet/);
  throwsWith(() => p.export_field(), /^field: nothing computed yet/);
  throwsWith(() => p.export_heat(), /^heat: nothing computed yet/);
  throwsWith(() => p.forward_advance_to(10), /^forward: call forward_reset/);
  const empty = new Planner();
  empty.compute_field();
  throwsWith(() => empty.reset(100, 1n), /^goals: add at least one goal/);
});

test('run arguments and imported fields are validated', () => {
  const p = planned();
  const range = new RegExp(`^particles: must be in 1..=${L.maxParticles}`);
  throwsWith(() => p.reset(0, 1n), range);
  throwsWith(() => p.reset(L.maxParticles + 1, 1n), range);
  throwsWith(() => p.import_field(new Float32Array(12)), new RegExp(`^field: expected ${L.fieldLen} floats`));
  const bad = new Float32Array(L.fieldLen);
  bad[5] = Infinity;
  throwsWith(() => p.import_field(bad), /^field: non-finite value at index 5/);
  throwsWith(() => p.score(0), /^level: must be 1..=10/);
  // A start region with no free point.
  const q = new Planner();
  const mask = new Uint8Array(4096);
  for (let y = 10; y < 30; y++) for (let x = 10; x < 30; x++) mask[y * 64 + x] = 1;
  throwsWith(() => q.set_map(mask, new Float32Array([50, 50]), 'rect', new Float32Array([12, 12, 10, 10])), /^starts: no free point/);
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
    p.compute_field();
    assert.equal(p.export_field().length, L.fieldLen);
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
  assert.equal(f.length, L.fieldLen);
  assert.ok(f.some((v) => v !== 0) && f.every(Number.isFinite));
});

test('after all those errors the module still plans', () => {
  const p = planned();
  p.reset(500, '7');
  assert.equal(p.positions().length, 1000);
  const at = () => { const g = p.progress(); return [g.level, g.iteration]; };
  assert.deepEqual(at(), [L.levels, 0]);
  p.step(1);
  assert.deepEqual(at(), [L.levels, 1]);
  p.step(L.itersPerLevel - 1);
  assert.deepEqual(at(), [L.levels, L.itersPerLevel]);
  p.step(1);
  assert.deepEqual(at(), [L.levels - 1, 1]);
  let done = 0;
  while (!p.done()) done += p.step(50);
  assert.equal(done, L.totalIterations - L.itersPerLevel - 1);
  assert.deepEqual(p.progress(), { level: 1, iteration: L.itersPerLevel, iterationsDone: L.totalIterations, totalIterations: L.totalIterations, done: true });
  const c = p.counts();
  assert.equal(c.particles, 500);
  assert.equal(c.moving + c.reached + c.collided + c.stranded, 500, 'the named counts add up');
  assert.equal(c.reachedPerGoal.reduce((a, b) => a + b, 0), c.reached);
  assert.equal(c.inObstacle, 0, 'no particle inside an obstacle');
  assert.ok(c.reached >= 475, `at least 95% reached a goal, got ${c.reached}`);
  assert.deepEqual(p.goal_states(), ['reachable', 'reachable']);
  const m = p.metrics();
  assert.equal(m.particles, 500);
  assert.equal(m.success_rate, c.reached / (c.particles - c.stranded), 'the metrics use the same classification');
  assert.equal(p.export_heat().length, L.levels * L.cells);
  assert.equal(p.score(10).length, 2 * L.cells);
  assert.equal(p.render_image().length, L.cells * 4);
  const json = p.scenario_json('again', 500, 7n, false);
  const q = new Planner();
  q.load_scenario(json);
  assert.deepEqual(q.obstacles(), p.obstacles(), 'the exported scenario loads back to the same map');
  assert.deepEqual(q.scenario().starts, { rect: [40, 4, 20, 20] });
});

test('a wrong type for a string parameter is a JS Error naming the parameter, not a trap', () => {
  const p = new Planner();
  const mask = new Uint8Array(L.cells);
  throwsWith(() => p.set_field(42), /^field: expected a string, got number/);
  throwsWith(() => p.set_field({ kind: 'exact' }), /^field: expected a string, got object/);
  throwsWith(() => p.set_rule(undefined), /^rule: expected a string, got undefined/);
  throwsWith(() => p.load_scenario({ size: 64 }), /^json: expected a string, got object/);
  throwsWith(() => p.load_scenario(7), /^json: expected a string, got number/);
  throwsWith(() => p.set_map(mask, new Float32Array([5, 5]), 3, new Float32Array()), /^starts_kind: expected a string, got number/);
  throwsWith(() => p.load_weights(null, new Uint8Array(3)), /^load_weights: expected a string, got object/);
  throwsWith(() => p.scenario_json(1, 100, '1', false), /^name: expected a string, got number/);
  throwsWith(() => p.scenario_json('x', 100, {}, false), /^seed: expected a string, got object/);
  // The module still works.
  p.load_scenario(SPEC_EXAMPLE);
  p.set_field('gaussian');
  p.compute_field();
  p.reset(10, '3');
  assert.equal(p.particle_count(), 10);
});

test('u64 seeds round-trip exactly (strings and BigInts, beyond 2^53)', () => {
  const p = planned();
  for (const seed of ['18446744073709551615', '9007199254740993', 18446744073709551615n, 2n ** 53n + 1n, '0']) {
    const json = p.scenario_json('seeded', 100, seed, false);
    assert.ok(json.includes(`"seed":${seed}`), json.slice(-60));
    const q = new Planner();
    q.load_scenario(json);
    assert.equal(q.scenario().seed, String(seed));
    p.reset(5, seed);
  }
  // 2^53 + 1 and 2^53 are different seeds (a JS number would merge them).
  const starts = (seed) => { p.reset(20, seed); p.step(1); return Array.from(p.positions()); };
  assert.notDeepEqual(starts('9007199254740993'), starts('9007199254740992'));
  assert.deepEqual(starts(2n ** 53n + 1n), starts('9007199254740993'));
  assert.deepEqual(starts(12), starts('12'), 'a safe integer is accepted as itself');
  throwsWith(() => p.reset(5, 2 ** 53 + 2), /^seed: the number .* is not an exact/);
  throwsWith(() => p.reset(5, -1), /^seed: the number -1 is not an exact/);
  throwsWith(() => p.reset(5, '18446744073709551616'), /^seed: expected an integer 0..=18446744073709551615/);
  throwsWith(() => p.reset(5, 2n ** 64n), /^seed: the BigInt is outside/);
  throwsWith(() => p.reset(5, 'seven'), /^seed: expected an integer/);
});

test('the particle states are the library enum, read through zero-copy views', () => {
  const p = planned();
  p.reset(300, '5');
  while (!p.done()) p.step(200);
  const n = p.particle_count();
  const c = p.counts();
  const K = wasm.ParticleKind;
  assert.equal(new Set([K.Moving, K.Reached, K.Collided, K.Stranded]).size, 4);
  const st = new Uint8Array(exports.memory.buffer, p.states_ptr(), n);
  const goal = new Int8Array(exports.memory.buffer, p.reached_goals_ptr(), n);
  assert.equal(st.filter((s) => s === K.Reached).length, c.reached);
  assert.equal(st.filter((s) => s === K.Moving).length, c.moving);
  assert.equal(goal.filter((g) => g === 0).length, c.reachedPerGoal[0]);
});

test('numbers and booleans are taken as strictly as the scenario file takes them', () => {
  const p = planned();
  const { maxParticles: maxN, maxRadius } = L;
  // Integers: a wrong type, a fraction, a negative or too large value names the argument.
  throwsWith(() => p.set_radius(undefined), new RegExp(`^radius: expected an integer 0..=${maxRadius}, got undefined`));
  throwsWith(() => p.set_radius('2'), /^radius: expected an integer 0..=\d+, got string/);
  throwsWith(() => p.set_radius(1.5), /^radius: expected an integer 0..=\d+, got 1.5/);
  throwsWith(() => p.set_radius(maxRadius + 1), new RegExp(`^radius: must be in 0..=${maxRadius}, got ${maxRadius + 1}`));
  throwsWith(() => p.reset(2 ** 32 + 100, '1'), new RegExp(`^particles: must be in 1..=${maxN}, got 4294967396`));
  throwsWith(() => p.reset(-1, '1'), new RegExp(`^particles: must be in 1..=${maxN}, got -1`));
  throwsWith(() => p.reset(NaN, '1'), /^particles: expected an integer 1..=\d+, got NaN/);
  throwsWith(() => p.reset(100n, '1'), /^particles: expected an integer 1..=\d+, got bigint/);
  throwsWith(() => p.reset(true, '1'), /^particles: expected an integer 1..=\d+, got boolean/);
  throwsWith(() => p.warm_up(-1), /^passes: must be in 1..=\d+, got -1/);
  throwsWith(() => p.warm_up(2 ** 32 - 1), /^passes: must be in 1..=\d+, got 4294967295/);
  throwsWith(() => p.score('1'), /^level: expected an integer/);
  throwsWith(() => p.score(1e10), /^level: must be in 0..=4294967295/);
  throwsWith(() => p.snapshot(null), /^level: expected an integer 0..=\d+, got null/);
  throwsWith(() => p.step(-5), /^iterations: must be in 0..=\d+, got -5/);
  throwsWith(() => p.scenario_json('x', 0, '1', false), new RegExp(`^particles: must be in 1..=${maxN}, got 0`));
  throwsWith(() => p.forward_advance_to(-1), /^steps: must be in 0..=\d+, got -1/);
  throwsWith(() => p.cross_section(10, 1, 2, 'a', 4, 16), /^bx: expected a number, got string/);
  throwsWith(() => p.cross_section(10, 1, 2, 3, Infinity, 16), /^by: expected a finite number, got Infinity/);
  throwsWith(() => p.forward_steps_at(1.5), /^fraction: must be in 0..=1, got 1.5/);
  // Booleans: a string, a number or undefined is not a boolean.
  throwsWith(() => p.set_drift_clip_per_axis('false'), /^on: expected true or false, got string/);
  throwsWith(() => p.set_drift_clip_per_axis(1), /^on: expected true or false, got number/);
  throwsWith(() => p.set_drift_clip_per_axis(), /^on: expected true or false, got undefined/);
  throwsWith(() => p.scenario_json('x', 100, '1', 'yes'), /^pretty: expected true or false, got string/);
  throwsWith(() => p.forward_reset(100, '1', 0), /^insulated: expected true or false, got number/);
  // Arrays: a mask is a Uint8Array, numbers come as a Float32Array or an array of numbers.
  const mask = new Uint8Array(L.cells);
  throwsWith(() => p.set_map('#'.repeat(L.cells), new Float32Array([5, 5]), 'anywhere', new Float32Array()), /^mask: expected a Uint8Array, got string/);
  throwsWith(() => p.set_map(Array.from(mask), new Float32Array([5, 5]), 'anywhere', new Float32Array()), /^mask: expected a Uint8Array, got array/);
  throwsWith(() => p.set_map(mask, '5 5', 'anywhere', new Float32Array()), /^goals: expected a Float32Array or an array of numbers, got string/);
  throwsWith(() => p.set_map(mask, [5, '5'], 'anywhere', new Float32Array()), /^goals\[1\]: expected a number, got string/);
  throwsWith(() => p.set_map_sized(64.5, 64, 1, mask, [5, 5], 'anywhere', []), /^width: expected an integer/);
  throwsWith(() => p.set_map_sized(64, 64, '1', mask, [5, 5], 'anywhere', []), /^radius: expected an integer 0..=\d+, got string/);
  throwsWith(() => p.load_weights('learned-gaussian', 'abc'), /^bytes: expected a Uint8Array, got string/);
  throwsWith(() => p.import_field('0'), /^field: expected a Float32Array or an array of numbers, got string/);
  // None of it changed the planner: the run and the settings are the ones before.
  assert.deepEqual(p.scenario().goals, [[10.5, 10.5], [54.5, 50.0]]);
  p.set_drift_clip_per_axis(true);
  p.reset(50, '3');
  p.step(10);
  assert.equal(p.particle_count(), 50);
  // Plain arrays of numbers are taken as the typed arrays are.
  const q = new Planner();
  q.set_map(mask, [20.5, 20.5], 'points', [40.5, 40.5, 30.5, 30.5]);
  assert.deepEqual(q.scenario().starts, { points: [[40.5, 40.5], [30.5, 30.5]] });
});

test('a bad import_map call is an error and the planner stays usable', () => {
  const p = planned();
  throwsWith(() => p.import_map(null), /^files: expected an array of \{name, bytes\}, got null/);
  throwsWith(() => p.import_map('map.png'), /^files: expected an array of \{name, bytes\}, got string/);
  throwsWith(() => p.import_map([null]), /^files\[0\]\.name: expected a string, got undefined/);
  throwsWith(() => p.import_map([{ name: 'a.map', bytes: 'x' }]), /^files\[0\]\.bytes: expected a Uint8Array, got string/);
  throwsWith(() => p.import_map([{ name: 'a.map', bytes: new Uint8Array(3) }], 7), /^options: expected an object, got number/);
  // Still the scenario's map, and it still plans.
  assert.equal(p.scenario().name, 'two-goals-one-sealed');
  p.reset(20, '1');
  p.step(5);
  assert.equal(p.progress().iterationsDone, 5);
});

test('set_map refuses a map the scenario file could not load back', () => {
  const p = new Planner();
  p.load_scenario(SPEC_EXAMPLE);
  const mask = new Uint8Array(L.cells);
  for (let y = 10; y < 30; y++) for (let x = 10; x < 30; x++) mask[y * 64 + x] = 1;
  throwsWith(() => p.set_map(mask, [50.5, 50.5], 'points', [20.5, 20.5]), /^starts\[0\]: \(20.5, 20.5\) lies inside an obstacle/);
  const many = new Float32Array(2 * (L.maxParticles + 1)).fill(40.5);
  throwsWith(() => p.set_map(mask, [50.5, 50.5], 'points', many), new RegExp(`^starts: at most ${L.maxParticles} start points, got ${L.maxParticles + 1}`));
  assert.equal(p.scenario().name, 'two-goals-one-sealed', 'a refused map keeps the current one');
  // What it accepts loads back through the scenario file's validation.
  p.set_map(mask, [50.5, 50.5], 'points', [40.5, 40.5, 5.5, 45.5]);
  const q = new Planner();
  q.load_scenario(p.scenario_json('back', 100, '1', false));
  assert.deepEqual(q.obstacles(), p.obstacles());
  assert.deepEqual(q.scenario().starts, { points: [[40.5, 40.5], [5.5, 45.5]] });
  // A map without goals is accepted (the page edits it), but no run starts on it.
  p.set_map(mask, [], 'anywhere', []);
  p.compute_field();
  throwsWith(() => p.reset(10, '1'), /^goals: add at least one goal/);
});

test('the forward walk\'s clock is the library\'s', () => {
  const p = new Planner();
  p.load_scenario(SPEC_EXAMPLE);
  const table = p.geometry().levelTable;
  const widest = table[L.levels - 1].explicitSteps;
  assert.equal(p.forward_steps_at(0), 0);
  assert.equal(p.forward_steps_at(1), widest);
  assert.equal(p.forward_steps_at(0.5), Math.round(2 * (table[L.levels - 1].sigma * 0.5) ** 2));
  assert.deepEqual(p.forward_clock(), { steps: 0, heatTime: 0, sigma: 0, level: 1 });
  p.forward_reset(200, '1', true);
  p.forward_advance_to(table[2].explicitSteps);
  const c = p.forward_clock();
  assert.equal(c.steps, table[2].explicitSteps);
  assert.equal(c.level, 3);
  assert.equal(c.heatTime, table[2].heatTime);
  assert.equal(c.sigma, table[2].sigma);
});
