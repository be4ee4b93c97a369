// The run and the map in words: the status line and the canvas's text alternative.

import { goalLetter, LEVELS, LIMITS } from './engine.js';

const fmt = (n) => Number(n).toLocaleString('en-US');
const goalName = (k) => `goal ${goalLetter(k)}`;
const cellsWord = (n) => `${fmt(n)} ${n === 1 ? 'cell' : 'cells'}`;
/** "the robot (radius 2 cells)": the radius matters for reachability when it is not the paper's. */
function robotWord(eng) {
  return `a robot of radius ${cellsWord(eng.radius)}`;
}

function list(items) {
  if (items.length <= 1) return items.join('');
  return `${items.slice(0, -1).join(', ')} and ${items[items.length - 1]}`;
}

/** Why each goal cannot be reached, in words ([] when all can); goals with the same reason share a sentence. */
export function goalProblems(eng) {
  const states = eng.info ? eng.info.goalStates : [];
  const reach = eng.reachable || [];
  const wide = eng.radius !== eng.defaultRadius;
  const by = { 'in-obstacle': [], 'in-rim': [], sealed: [] };
  eng.goals.forEach((_, k) => {
    const st = states[k];
    if (st === 'in-obstacle' || st === 'in-rim') by[st].push(k);
    else if (st === 'sealed' || (reach.length > k && reach[k] === 0 && eng.fields)) by.sealed.push(k);
  });
  const names = (ks) => (ks.length === 1 ? goalName(ks[0]) : `goals ${list(ks.map(goalLetter))}`);
  const verb = (ks, one, many) => (ks.length === 1 ? one : many);
  const out = [];
  const o = by['in-obstacle'];
  if (o.length) out.push(`${names(o)} ${verb(o, 'is', 'are')} covered by an obstacle`);
  const r = by['in-rim'];
  if (r.length) out.push(`${names(r)} ${verb(r, 'sits', 'sit')} in the insulating rim next to a wall (closer to it than ${robotWord(eng)} can come), so ${verb(r, 'it releases', 'they release')} no heat`);
  const sl = by.sealed;
  if (sl.length) {
    out.push(wide
      ? `${names(sl)} ${verb(sl, 'is', 'are')} sealed off: no path wide enough for ${robotWord(eng)} leads to ${verb(sl, 'it', 'them')} from the start region`
      : `${names(sl)} ${verb(sl, 'is', 'are')} sealed off: no path leads to ${verb(sl, 'it', 'them')} from the start region`);
  }
  return out;
}

/** Sealed flags per goal (free, but no particle can reach it). */
export function sealedGoals(eng) {
  const reach = eng.reachable || [];
  return eng.goals.map((_, k) => reach.length > k && reach[k] === 0);
}

/** The status line: who reached which goal, collisions, strandings, unreachable goals and why. */
export function statusText(eng) {
  if (eng.error) return `Cannot plan: ${eng.error}`;
  if (!eng.goals.length) {
    const imported = eng.importReport && eng.importVersion === eng.mapVersion ? `${importText(eng.importReport, eng.importName)} ` : '';
    return `${imported}No goal yet: choose the goal tool (g) and click on the map to add one.`;
  }
  const s = eng.state();
  const problems = goalProblems(eng);
  let tail = problems.length ? ` ${capitalise(list(problems))}.` : '';
  const resampled = resamplingText(eng);
  if (resampled) tail += ` ${resampled}`;
  if (eng.importReport && eng.importVersion === eng.mapVersion) tail += ` ${importText(eng.importReport, eng.importName)}`;
  if (eng.mode === 'forward') {
    return `Forward process: ${fmt(s.particles || eng.particles)} particles released at the goals spread out by the heat equation; walls reflect them, so they flow around obstacles and never leak into sealed rooms.${tail}`;
  }
  if (!s.particles) return `Computing the fields...${tail}`;
  const parts = [];
  const reached = s.reachedPerGoal
    .map((n, k) => [n, k])
    .filter(([n]) => n > 0)
    .map(([n, k]) => `${fmt(n)} reached ${goalName(k)}`);
  if (reached.length) parts.push(`${list(reached)} (of ${fmt(s.particles)})`);
  else parts.push(`None of ${fmt(s.particles)} particles has reached a goal yet`);
  if (s.moving) parts.push(`${fmt(s.moving)} ${s.done ? 'ended away from a goal' : 'still on the way'}`);
  if (s.rule === 'stop') parts.push(s.collided ? `${fmt(s.collided)} hit a wall and stopped there (stop rule)` : 'none hit a wall');
  else parts.push(s.touched ? `no collisions: ${fmt(s.touched)} had a move refused at a wall and went on (reject rule), so every path stays collision-free` : 'no collisions');
  if (s.stranded) parts.push(`${fmt(s.stranded)} stranded: no goal can be reached from where they start`);
  const when = s.done ? 'Finished: ' : '';
  return `${when}${capitalise(parts.join('; '))}.${tail}`;
}

/** Text alternative of the map canvas. */
export function mapDescription(eng) {
  let obstacles = 0;
  for (const v of eng.mask) obstacles += v ? 1 : 0;
  const pct = Math.round((100 * obstacles) / eng.mask.length);
  const g = eng.geom;
  const goals = eng.goals.map(([x, y], k) => `${goalLetter(k)} at (${Math.round(x)}, ${Math.round(y)})`);
  const starts = !eng.starts
    ? 'particles start anywhere in free space'
    : eng.starts.rect
      ? `particles start in the rectangle from (${eng.starts.rect[0]}, ${eng.starts.rect[1]}), ${eng.starts.rect[2]} by ${eng.starts.rect[3]} cells`
      : `particles start at ${eng.starts.points.length} given points`;
  const problems = goalProblems(eng);
  return `Map of ${g.width} by ${g.height} cells, ${pct}% obstacles (${fmt(obstacles)} cells), ${robotWord(eng)}. ` +
    `${goals.length ? `Goals: ${list(goals)}.` : 'No goals.'} ${capitalise(starts)}.` +
    `${problems.length ? ` ${capitalise(list(problems))}.` : ''} ${statusText(eng)}`;
}

/** Level, iteration, heat time and sigma, in words. */
export function levelText(eng) {
  if (eng.mode === 'forward') {
    const c = eng.forwardClock();
    return `Forward process · heat time k = ${c.heatTime.toFixed(1)} · σ = ${c.sigma.toFixed(1)} px · past level ${c.level} of ${LEVELS}`;
  }
  const s = eng.state();
  const level = s.level;
  const table = eng.levelTable();
  const k = table[level - 1].heatTime;
  const sigma = table[level - 1].sigma;
  const planning = s.planning ? ` · re-planning with the ${s.field} field…` : '';
  return `Level ${level} of ${LEVELS} (counting down) · iteration ${s.iteration} / ${eng.geom.itersPerLevel} · heat time k = ${k} · σ = ${sigma} px${planning}`;
}

function capitalise(s) {
  return s ? s[0].toUpperCase() + s.slice(1) : s;
}

/** One line about the Gaussian side of the side-by-side view. */
export function compareText(eng) {
  const c = eng.cmpCounts;
  if (eng.mode === 'forward') return 'Without insulators the particles walk straight through the walls.';
  if (!c) return '';
  const n = c.particles;
  const per = c.reachedPerGoal;
  const reached = per.map((v, k) => [v, k]).filter(([v]) => v > 0).map(([v, k]) => `${fmt(v)} at ${goalName(k)}`);
  const away = n - per.reduce((a, b) => a + b, 0);
  const parts = [];
  if (reached.length) parts.push(list(reached));
  if (away) parts.push(`${fmt(away)} elsewhere (${fmt(c.touched)} ran into walls)`);
  return `Gaussian: ${parts.join('; ')}.`;
}

/** The size of a map in words: "256 x 144 cells". */
export function sizeText(geom) {
  return `${geom.width} × ${geom.height} cells`;
}

/**
 * The learned field on a map of another size saw it pooled to the network's side: say so, and
 * how much free space the pooling closed (the library's resampling()). '' when not resampled.
 */
export function resamplingText(eng) {
  const r = eng.resampling;
  if (!r || !eng.fields || !/learned/.test(eng.fields.kind)) return '';
  const side = LIMITS.size;
  const pct = (100 * r.freeClosed).toFixed(r.freeClosed < 0.01 ? 2 : 1);
  return `The learned field saw this ${eng.geom.width} × ${eng.geom.height} map resampled to ${side} × ${side} ` +
    `(${fmt(Math.round(r.factor * 100) / 100)} cells per network pixel, any obstacle under a pixel makes it one): ` +
    `that closed ${pct}% of the free space, so passages narrower than a network pixel are walls to it.`;
}

/**
 * The report of a map file import, in words: the library's numbers (source and output sizes,
 * cell size, the free space the resampling closed and the obstacles it erased, the automatic goal,
 * warnings).
 */
export function importText(report, name) {
  if (!report) return '';
  const r = report;
  const parts = [];
  const [sw, sh] = r.sourceSize || [];
  const [w, h] = r.outputSize || [];
  if (w && h) parts.push(sw && sh && (sw !== w || sh !== h) ? `${sw} × ${sh} px resampled to ${w} × ${h} cells (pooling: ${r.pool})` : `${w} × ${h} cells`);
  if (r.cellM) parts.push(`a cell is ${fmt(Math.round(r.cellM * 1000) / 1000)} m`);
  else if (sw && w && sw > w) parts.push(`a cell is ${fmt(Math.round((sw / w) * 100) / 100)} source pixels wide`);
  else if (sw && w && sw < w) parts.push(`a source pixel is ${fmt(Math.round((w / sw) * 100) / 100)} cells wide`);
  const pct = (x) => (100 * x).toFixed(x && x < 0.01 ? 2 : 1);
  const erased = r.obstaclesOpened > 0 ? ` and erased ${pct(r.obstaclesOpened)}% of the obstacle pixels` : '';
  if (typeof r.freeClosed === 'number') parts.push(`the resampling closed ${pct(r.freeClosed)}% of the free space${erased}`);
  if (typeof r.unknownPixels === 'number' && r.unknownPixels) parts.push(`${fmt(r.unknownPixels)} unknown pixels`);
  const auto = (r.goals || []).filter((g) => g.automatic).length;
  if (auto) parts.push(`goal placed automatically in the largest open area`);
  const warn = (r.warnings || []).length ? ` Note: ${r.warnings.join('; ')}.` : '';
  return `Imported ${name}${r.format ? ` (${r.format})` : ''}: ${parts.join(', ')}.${warn}`;
}
