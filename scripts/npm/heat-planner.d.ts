// Types of the <heat-planner> custom element (heat-planner.js). Hand-written: keep them in step
// with www/heat-planner.js, www/js/engine.js and www/js/controller.js.
//
//   import 'heatplan';                       // registers <heat-planner> (side effect)
//   import { HeatPlanner } from 'heatplan';  // the class, if you need it
//
// The wasm library itself (the Planner class, limits()) is the entry 'heatplan/wasm'.

/** A preset id of the element (www/js/presets.js). */
export type HeatPlannerPreset =
  | 'paper-one-goal'
  | 'paper-two-goals'
  | 'paper-unreachable'
  | 'maze'
  | 'narrow-door'
  | 'sealed-room';

/** The score field that drives the particles. */
export type HeatPlannerField = 'exact' | 'gaussian' | 'learned' | 'learned-gaussian';

/** What a particle does when a step would enter an obstacle. */
export type HeatPlannerRule = 'reject' | 'stop';

/** Which controls the element shows. */
export type HeatPlannerControls = 'none' | 'minimal' | 'tools';

/** The teaching views the element can show (`map`: none, the plain element). */
export type HeatPlannerView = 'map' | 'levels' | 'cross-section' | 'compare' | 'plots' | 'present';

/** The element's phases (www/js/controller.js). */
export type HeatPlannerPhase = 'loading' | 'idle' | 'planning' | 'running' | 'done' | 'error';

/**
 * The attributes, as strings (all optional):
 * - `scenario`: a preset id, a scenario JSON (starts with `{`), or the URL of a scenario file
 *   (resolved against the document's base URL)
 * - `particles`: 100 up to the library's maximum (`limits().maxParticles` of 'heatplan/wasm');
 *   default: the scenario's
 * - `field`: exact (default) | gaussian | learned | learned-gaussian
 * - `rule`: reject (default) | stop
 * - `autoplay`: present = play on load (ignored when the user prefers reduced motion)
 * - `controls`: none | minimal (default: play, reset, field) | tools (minimal plus drawing tools)
 * - `fill`: present = size the map to the window's height as well as the element's width
 * - `view`: a teaching view inside the element: levels | cross-section | compare | plots |
 *   present; absent or map = the plain element (can be switched live)
 */
export interface HeatPlannerAttributes {
  scenario?: HeatPlannerPreset | string;
  particles?: string | number;
  field?: HeatPlannerField;
  rule?: HeatPlannerRule;
  autoplay?: boolean | '';
  controls?: HeatPlannerControls;
  fill?: boolean | '';
  view?: HeatPlannerView;
}

/**
 * The run's counts and progress, by name. While the wasm loads only `phase`, `error`,
 * `planVersion` (0), `running` and `done` (false) are there; the rest come with the first plan.
 */
export interface HeatPlannerState {
  phase: HeatPlannerPhase;
  error: string | null;
  planVersion: number;
  running: boolean;
  done: boolean;
  /** The current noise level (1-based) and the iteration within it. */
  level?: number;
  iteration?: number;
  iterationsDone?: number;
  totalIterations?: number;
  particles?: number;
  moving?: number;
  reached?: number;
  collided?: number;
  stranded?: number;
  inObstacle?: number;
  touched?: number;
  refusedMoves?: number;
  /** Particles that ended at each goal, in the scenario's goal order. */
  reachedPerGoal?: number[];
  /** Particles whose start can reach each goal. */
  reachablePerGoal?: number[];
  /** A new field is being computed. */
  planning?: boolean;
  mode?: 'plan' | 'forward';
  field?: HeatPlannerField;
  rule?: HeatPlannerRule;
  /** u64 as a decimal string (exact beyond 2^53). */
  seed?: string;
  goals?: number;
  mapVersion?: number;
  fieldVersion?: number;
  /** From the last edit to the new plan installed, in ms. */
  lastReplanMs?: number | null;
  /** Time the field computation itself took, in ms. */
  computeMs?: number | null;
  /** Fields computed in a module worker (false: on the main thread, e.g. a cross-origin embed). */
  worker?: boolean;
  /** The teaching view shown (the `view` attribute; 'map' without one). */
  view?: HeatPlannerView;
  /**
   * What the teaching view shows (null without a view), as the demo page's
   * `window.heatplan.state().teach`: scrubber, crossSection (line, samples, wallSamples, ...),
   * compare (a, b, ready, summary {cells, mean, median, within30}, ...), plots (historyLength,
   * last, perGoal, ...), present (step, steps, id, title, ...).
   */
  teach?: {
    view: HeatPlannerView;
    scrubber: Record<string, unknown>;
    crossSection: Record<string, unknown>;
    compare: Record<string, unknown>;
    plots: Record<string, unknown>;
    present: Record<string, unknown>;
  } | null;
}

/** `detail` of the controller's `phase` event. */
export interface HeatPlannerPhaseChange {
  from: HeatPlannerPhase;
  event: string;
  to: HeatPlannerPhase;
}

/**
 * The element's phase machine: `el.controller`, there from construction on. Listen to
 * `phase` (a CustomEvent with a HeatPlannerPhaseChange detail) to follow a run:
 * `el.controller.addEventListener('phase', (e) => e.detail.to === 'done' && ...)`.
 */
export interface HeatPlannerController extends EventTarget {
  readonly phase: HeatPlannerPhase;
  readonly error: string | null;
  /** The last transitions, for debugging. */
  readonly log: HeatPlannerPhaseChange[];
  addEventListener(type: 'phase', listener: (e: CustomEvent<HeatPlannerPhaseChange>) => void, options?: boolean | AddEventListenerOptions): void;
  addEventListener(type: string, listener: EventListenerOrEventListenerObject | null, options?: boolean | AddEventListenerOptions): void;
}

/** Events of `el.eng` (CustomEvents; `detail` where noted). */
export type HeatPlannerEngineEvent =
  | 'map' // the map changed: detail {reason}
  | 'planning' // a field was requested
  | 'plan' // a new field is installed and the run restarted: detail {latency, computeMs} (ms)
  | 'heat' // the heat overlay of the installed plan arrived
  | 'reset' // the run was reset
  | 'run' // played, paused or stepped
  | 'done' // the run ended
  | 'mode' // plan / forward process switched
  | 'error'; // detail: the message

/**
 * The element's engine: `el.eng`, there once the element is connected (its wasm may still be
 * loading: `state().phase === 'loading'`). Setters throw an Error naming a bad value.
 */
export interface HeatPlannerEngine extends EventTarget {
  state(): Required<Omit<HeatPlannerState, 'phase'>>;
  play(): void;
  pause(): void;
  toggle(): void;
  stepOnce(): void;
  /** Restart the run on the installed field; false when there is nothing to run. */
  resetRun(): boolean;
  setField(kind: HeatPlannerField): void;
  setRule(rule: HeatPlannerRule): void;
  /** u64: a decimal string, a BigInt or a safe integer. */
  setSeed(seed: string | bigint | number): void;
  setParticles(n: number): void;
  /** A scenario JSON (string or object); throws with the validation message, keeping the map. */
  loadScenario(json: string | object, opts?: { keepParticles?: boolean }): string[];
  /** The current map as scenario JSON. */
  scenarioJSON(pretty?: boolean): string;
  /** Iterations per animation frame. */
  speed: number;
  readonly fieldKind: HeatPlannerField;
  readonly rule: HeatPlannerRule;
  readonly seed: string;
  readonly particles: number;
  readonly running: boolean;
  readonly hasLearned: boolean;
  readonly error: string | null;
  addEventListener(type: HeatPlannerEngineEvent, listener: (e: CustomEvent) => void, options?: boolean | AddEventListenerOptions): void;
  addEventListener(type: string, listener: EventListenerOrEventListenerObject | null, options?: boolean | AddEventListenerOptions): void;
}

/**
 * `<heat-planner>`: plans particles on a map with the insulator heat kernel (or the other
 * fields), draws them, and reports the run. Observed attributes: scenario, particles, field,
 * rule, controls, view. Shadow parts: `canvas`, `controls`.
 */
export declare class HeatPlanner extends HTMLElement {
  static readonly observedAttributes: string[];
  /** The phase machine (events: `phase`). */
  readonly controller: HeatPlannerController;
  /** The engine, once connected. */
  readonly eng?: HeatPlannerEngine;
  /** The run's counts (the same as the demo page's `window.heatplan.state()`). */
  state(): HeatPlannerState;
  /** Set the field (errors go to the status line, not thrown). */
  setField(kind: HeatPlannerField): void;
}

declare global {
  interface HTMLElementTagNameMap {
    'heat-planner': HeatPlanner;
  }
}
