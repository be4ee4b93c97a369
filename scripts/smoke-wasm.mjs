#!/usr/bin/env node
// Load a wasm-pack --target web package in node and plan one small map: catches a module that
// does not instantiate (e.g. a broken optimisation pass). usage: node scripts/smoke-wasm.mjs DIR
import fs from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const dir = path.resolve(process.argv[2] || 'www/pkg');
const mod = await import(pathToFileURL(path.join(dir, 'heatplan.js')).href);
mod.initSync({ module: fs.readFileSync(path.join(dir, 'heatplan_bg.wasm')) });
const p = new mod.Planner();
p.load_scenario(JSON.stringify({ name: 'smoke', size: 64, obstacles: [{ rect: [20, 8, 6, 40] }], goals: [[50, 30]] }));
p.compute_field();
p.reset(200, '1');
while (!p.done()) p.step(100);
const { reached } = p.counts();
if (reached < 150) throw new Error(`smoke: only ${reached} of 200 particles reached the goal`);
console.log(`smoke-wasm: ok (${reached}/200 reached, ${dir})`);
