// The page's phases as an explicit state machine, in the manner of PathFinding.js's controller:
// a table of phases and the events that leave them. The engine reports what happened (a plan was
// requested or installed, the run played, paused, finished, failed); the controller moves to the
// phase the table names and ignores events a phase does not accept (a stray 'pause' while done).
//
//   loading --ready--> idle --plan--> planning --planned--> idle --play--> running --finish--> done
//   any phase but loading --fail--> error --plan--> planning
//
// `window.heatplan.state()` reports `phase` from here, so it answers in every phase, loading too.

/** Every phase and, per event, the phase it leads to. */
export const TRANSITIONS = {
  loading: { ready: 'idle', fail: 'error' },
  idle: { plan: 'planning', play: 'running', finish: 'done', fail: 'error' },
  planning: { plan: 'planning', planned: 'idle', fail: 'error' },
  running: { plan: 'planning', pause: 'idle', reset: 'idle', finish: 'done', fail: 'error' },
  done: { plan: 'planning', play: 'running', reset: 'idle', fail: 'error' },
  error: { plan: 'planning', planned: 'idle', reset: 'idle', play: 'running' },
};
export const PHASES = Object.keys(TRANSITIONS);

export class Controller extends EventTarget {
  constructor() {
    super();
    this.phase = 'loading';
    this.since = performance.now();
    this.error = null;
    this.log = []; // the last transitions, for debugging: [{from, event, to}]
  }

  /** Can `event` happen in the current phase? */
  can(event) {
    return event in TRANSITIONS[this.phase];
  }

  /** Take `event`; returns whether the phase accepted it. */
  fire(event, detail = null) {
    const to = TRANSITIONS[this.phase][event];
    if (!to) return false;
    const from = this.phase;
    this.error = to === 'error' ? String(detail ?? 'error') : null;
    this.log.push({ from, event, to });
    if (this.log.length > 50) this.log.shift();
    if (to !== from) {
      this.phase = to;
      this.since = performance.now();
      this.dispatchEvent(new CustomEvent('phase', { detail: { from, event, to } }));
    }
    return true;
  }

  /**
   * Follow an engine: its events become transitions. After a plan is installed the run plays
   * or waits (idle); after a reset it plays or waits; a finished run is done.
   */
  follow(eng) {
    const settle = () => {
      if (eng.error) return this.fire('fail', eng.error);
      if (eng.state().planning) return this.fire('plan');
      if (this.phase === 'planning' || this.phase === 'error') this.fire('planned');
      if (eng.running && !(eng.mode === 'plan' && eng.main.done())) this.fire('play');
      else if (eng.mode === 'plan' && eng.main.particle_count() && eng.main.done()) this.fire('finish');
      else this.fire(this.phase === 'running' ? 'pause' : 'reset');
    };
    eng.addEventListener('planning', () => this.fire('plan'));
    eng.addEventListener('error', (e) => this.fire('fail', e.detail));
    for (const type of ['plan', 'reset', 'run', 'mode']) eng.addEventListener(type, settle);
    eng.addEventListener('done', () => {
      if (!eng.autoRestart && !eng.state().planning) this.fire('finish');
    });
    this.fire('ready');
    settle();
  }
}
