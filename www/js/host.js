// What the full page (js/app.js) and the <heat-planner> element (heat-planner.js) share: the level
// on screen, the map's layers at that level, a preset's start, the teaching views' adaptor and the
// state() of the test hook. Each host says only how it reads its own controls.

import { presetById, DEFAULT_PRESET } from './presets.js';
import { sealedGoals } from './words.js';
import { Teach } from './teach.js';

/** The level on screen: a teaching view's (the level scrubber's) or the run's. */
export function currentLevel(eng, teach) {
  if (teach) return teach.level();
  return eng.mode === 'forward' ? eng.forwardLevel() : eng.state().level;
}

/**
 * The map's layers at `level` (1-based) for View.setLayers: `heat` and `quiver` say whether the
 * heat kernel and the score arrows are drawn, `gaussian` picks the plain Gaussian side of the
 * side-by-side view, `background` is the network's input image (or null).
 */
export function mapLayers(eng, level, { heat = true, quiver = false, gaussian = false, background = null } = {}) {
  const g = eng.geom;
  const cells = g.cells;
  const i = level - 1;
  // Fields of another map size (a new map is being planned) are not drawn.
  const f = eng.fields && eng.fields.cells === cells ? eng.fields : null;
  const heatAll = f && heat ? (gaussian ? f.gheat : f.heat) : null;
  const scoreAll = f && quiver ? (gaussian ? f.gfield : f.field) : null;
  const score = scoreAll ? scoreAll.subarray(i * cells * 2, (i + 1) * cells * 2) : null;
  return {
    width: g.width,
    height: g.height,
    scale: g.scale,
    mask: eng.mask,
    insulators: eng.info ? eng.info.insulators : null,
    background,
    heat: heatAll ? heatAll.subarray(i * cells, (i + 1) * cells) : null,
    gaussian,
    score,
    quiver: !!score,
    sigma: eng.levelTable()[i].sigma,
    starts: eng.starts,
    goals: eng.goals,
    goalStates: eng.info ? eng.info.goalStates : [],
    sealed: sealedGoals(eng),
  };
}

/** Load preset `id` (the default one if unknown) into the engine; returns the preset. */
export function startPreset(eng, id, { autoplay = true, loop = false } = {}) {
  const p = presetById(id) || presetById(DEFAULT_PRESET);
  eng.autoRestart = loop;
  eng.autoplayNext = autoplay;
  eng.running = false;
  eng.loadScenario(p.scenario);
  return p;
}

/**
 * The teaching views on a host. `host` says how the host does what the views ask (js/teach.js):
 * `$`, `view()` (the map's View), `layers(which)` (its map layers), `checked(id)`,
 * `setToggle(id, on)`, `setField(kind)`, `loadPreset(id, opts)`, `presetValue()`,
 * `setParam(name, value)`, `refresh()`, `fit()`; and, for a shadow DOM, where the views go
 * (`root`, `row`, `stage`, `mapBox`, `modeHost`, `fullscreen`).
 */
export function makeTeach(eng, host) {
  const places = {};
  for (const k of ['root', 'row', 'stage', 'mapBox', 'modeHost', 'fullscreen']) if (host[k]) places[k] = host[k];
  return new Teach(eng, {
    ...places,
    $: host.$,
    get view() {
      return host.view();
    },
    layersFor: (which = 'main') => host.layers(which),
    checked: (id) => host.checked(id),
    setToggle: (id, on) => host.setToggle(id, on),
    setField: (kind) => host.setField(kind),
    loadPreset: (id, opts) => host.loadPreset(id, opts),
    presetValue: () => host.presetValue(),
    setParam: (name, value) => host.setParam(name, value),
    refresh: () => host.refresh(),
    fit: () => host.fit(),
  });
}

/**
 * The host's state for the test hook: only the phase (and any error) while the wasm loads, then
 * the engine's counts and settings, with `extra` (the host's own keys) and what the teaching
 * views show (`view`, `teach`).
 */
export function hostState(eng, controller, teach, extra = {}) {
  const base = { phase: controller.phase, error: controller.error, ...extra };
  const views = { view: teach ? teach.view : 'map', teach: teach ? teach.state() : null };
  if (!eng || !eng.main || controller.phase === 'loading') return { ...base, planVersion: 0, running: false, done: false, ...views };
  return { ...eng.state(), ...base, error: eng.error ?? controller.error, ...views };
}
