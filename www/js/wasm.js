// The wasm library in the page: compiled once (streaming when it can), its limits and sizes read
// from limits() (nothing here restates a number of the library), the particle views over its
// memory, and the Gaussian baseline's weights, fetched when that field is first chosen.

import init, * as wasm from '../pkg/heatplan.js';

const WASM_URL = new URL('../pkg/heatplan_bg.wasm', import.meta.url);
// The Gaussian-diffusion baseline's U-net is not embedded in the wasm (it would add 1 MB for
// everyone): fetched the first time that field is chosen.
const GAUSSIAN_WEIGHTS_URL = new URL('../pkg/gaussian.bpk', import.meta.url);
let gaussianWeights = null;

/** The baseline's weights, fetched once per page. */
export function loadGaussianWeights() {
  if (!gaussianWeights) {
    gaussianWeights = fetch(GAUSSIAN_WEIGHTS_URL).then((r) => {
      if (!r.ok) throw new Error(`gaussian.bpk: HTTP ${r.status}`);
      return r.arrayBuffer();
    }).then((b) => new Uint8Array(b));
    gaussianWeights.catch(() => (gaussianWeights = null)); // a later choice retries
  }
  return gaussianWeights;
}
let wasmReady = null;
let memory = null;
let wasmModule = null; // the compiled module, handed to the field workers

/** The compiled module (null until loadWasm() has resolved), for the field workers. */
export function compiledModule() {
  return wasmModule;
}

/** Compile the module (streaming when the server sends it as application/wasm). */
async function compileWasm(url) {
  if (typeof WebAssembly.compileStreaming === 'function') {
    try {
      return await WebAssembly.compileStreaming(fetch(url));
    } catch (_) {
      // Another MIME type (or no streaming): compile the bytes.
    }
  }
  const res = await fetch(url);
  if (!res.ok) throw new Error(`failed to fetch Wasm: ${res.status} ${res.statusText} fetching '${res.url}'`);
  return WebAssembly.compile(await res.arrayBuffer());
}

// Limits and sizes, read from the wasm library when it loads (live bindings: importers see the
// values once loadWasm() has resolved; nothing here restates a number of the library).
export let LIMITS = null;
export let SIZE = 0;
export let CELLS = 0;
export let LEVELS = 0;
export let MAX_GOALS = 0;
export let TRAINED_MAX_GOALS = 0;
export let MAX_PARTICLES = 0;
export let MAX_RADIUS = 0;
export let MIN_SIDE = 0;
export let MAX_SIDE = 0;
/** Particle state bytes (the library's ParticleKind). */
export let STATUS = null;

/** Load the wasm module once per page (idempotent). */
export function loadWasm() {
  if (!wasmReady) {
    wasmReady = compileWasm(WASM_URL).then((module) => {
      wasmModule = module;
      return init({ module_or_path: module });
    }).then((exports) => {
      memory = exports.memory;
      LIMITS = wasm.limits();
      ({ size: SIZE, cells: CELLS, levels: LEVELS, maxGoals: MAX_GOALS, trainedMaxGoals: TRAINED_MAX_GOALS, maxParticles: MAX_PARTICLES, maxRadius: MAX_RADIUS, minSide: MIN_SIDE, maxSide: MAX_SIDE } = LIMITS);
      const K = wasm.ParticleKind;
      STATUS = { MOVING: K.Moving, REACHED: K.Reached, COLLIDED: K.Collided, STRANDED: K.Stranded };
      return wasm;
    });
  }
  return wasmReady;
}

/** The letter of goal k (A, B, ...). */
export function goalLetter(k) {
  return String.fromCharCode(65 + k);
}

/** The next seed of a looped run: u64 arithmetic on decimal strings (exact beyond 2^53). */
export function nextSeed(seed) {
  return ((BigInt(seed) + 1n) % (1n << 64n)).toString();
}

/** Zero-copy views of a planner's particles (fresh each frame: memory may grow). */
export function particleViews(p) {
  const n = p.particle_count();
  if (!n || !memory) return { pos: new Float32Array(0), status: new Uint8Array(0), goal: new Int8Array(0) };
  const buf = memory.buffer;
  return {
    pos: new Float32Array(buf, p.positions_ptr(), 2 * n),
    status: new Uint8Array(buf, p.states_ptr(), n),
    goal: new Int8Array(buf, p.reached_goals_ptr(), n),
  };
}

export const MIN_PARTICLES = 100; // the page's slider floor (a choice of the page, not a limit)

/** The message of a thrown value (a wasm JsError, an Error, anything). */
export function errorMessage(e) {
  if (e && typeof e === 'object' && 'message' in e) return String(e.message);
  return String(e);
}
