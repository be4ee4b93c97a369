//! The session's particle run and forward process.

use std::collections::HashMap;
use std::rc::Rc;

use crate::app::inspect::{self, AngleSummary, HistoryPoint, Profile};
use crate::evaluation::eval::planning_field;
use crate::learned::fields::FieldKind;
use crate::method::forward::Forward;
use crate::method::map::Scene;
use crate::method::metrics::{self, ParticleState, RunMetrics};
use crate::method::sampler::{check_particles, Sampler};
use crate::method::score::ScoreGrid;
use crate::params::{OnCollision, SamplerParams, LEVELS};

use super::{level_index, normalised, Counts, Progress, Session};

/// A run: the sampler, the scene and field it started with, the state of every particle.
pub(super) struct Run {
    pub(super) sampler: Sampler,
    pub(super) scene: Scene,
    pub(super) field: Rc<ScoreGrid>,
    /// Reachable goals per particle, shared by the particles of one start component.
    pub(super) reachable: Vec<Rc<Vec<usize>>>,
    pub(super) states: Vec<ParticleState>,
    /// Flat views of `states` for drawing: the kind byte and the goal (-1 = none).
    pub(super) kinds: Vec<u8>,
    pub(super) goals: Vec<i8>,
    /// Counts after each call of [`Session::step`] (and at the start).
    pub(super) history: Vec<HistoryPoint>,
    /// Positions at the end of each finished level, in run order (the widest level first).
    pub(super) snapshots: Vec<Vec<[f32; 2]>>,
}

impl Run {
    fn classify(&mut self) {
        let stopped = self.sampler.stopped();
        for (k, &p) in self.sampler.positions().iter().enumerate() {
            let s = ParticleState::classify(&self.scene, &self.reachable[k], p, stopped[k]);
            self.states[k] = s;
            self.kinds[k] = s.kind() as u8;
            self.goals[k] = s.goal().map_or(-1, |g| g as i8);
        }
    }

    /// How many particles are in each state, and at each goal.
    fn tally(&self) -> HistoryPoint {
        let mut p = HistoryPoint {
            iterations: self.sampler.iterations_done(),
            reached: 0,
            moving: 0,
            collided: 0,
            stranded: 0,
            per_goal: vec![0; self.scene.goals.len()],
        };
        for s in &self.states {
            match s {
                ParticleState::Moving => p.moving += 1,
                ParticleState::Reached(g) => {
                    p.reached += 1;
                    p.per_goal[*g] += 1;
                }
                ParticleState::Collided => p.collided += 1,
                ParticleState::Stranded => p.stranded += 1,
            }
        }
        p
    }

    fn record(&mut self) {
        let p = self.tally();
        self.history.push(p);
    }
}

impl Session {
    /// The collision rule of the next [`Session::reset`].
    pub fn set_rule(&mut self, rule: OnCollision) {
        self.rule = rule;
    }
    /// The collision rule.
    pub fn rule(&self) -> OnCollision {
        self.rule
    }
    /// Clip the drift per axis in the next resets (mazes and corridors along the axes).
    pub fn set_drift_clip_per_axis(&mut self, on: bool) {
        self.clip_per_axis = on;
    }
    /// The sampler parameters of a run: the robust recipe with the session's collision rule and
    /// drift clip.
    pub fn params(&self) -> SamplerParams {
        SamplerParams { drift_clip_per_axis: self.clip_per_axis, ..SamplerParams::robust(self.rule) }
    }

    /// Start a run: `n` particles from the start region, seeded, on the computed field (with the
    /// wall treatment of the robust recipe, as the CLI and `eval::run_scene` apply it).
    pub fn reset(&mut self, n: usize, seed: u64) -> Result<(), String> {
        check_particles(n)?;
        if self.scene.goals.is_empty() {
            return Err("goals: add at least one goal before starting a run".into());
        }
        let base = self.field.clone().ok_or("field: nothing computed yet (call compute() first)")?;
        let params = self.params();
        let sampler = Sampler::new(&self.scene, n, params, seed)?;
        let field = match planning_field(&base, &self.scene, &params) {
            std::borrow::Cow::Owned(pushed) => Rc::new(pushed),
            std::borrow::Cow::Borrowed(_) => base.clone(),
        };
        // Reachable goals depend only on the start component: look each component up once.
        let mut cache: HashMap<Option<u32>, Rc<Vec<usize>>> = HashMap::new();
        let goal_comps = self.scene.goal_components();
        let reachable = sampler
            .starts()
            .iter()
            .map(|&s| {
                let c = self.scene.map.component_at(s);
                cache
                    .entry(c)
                    .or_insert_with(|| Rc::new((0..goal_comps.len()).filter(|&g| c.is_some() && goal_comps[g] == c).collect()))
                    .clone()
            })
            .collect();
        let mut run = Run {
            sampler,
            scene: self.scene.clone(),
            field,
            reachable,
            states: vec![ParticleState::Moving; n],
            kinds: vec![0; n],
            goals: vec![-1; n],
            history: Vec::new(),
            snapshots: Vec::new(),
        };
        run.classify();
        run.record();
        self.run = Some(run);
        Ok(())
    }

    /// Drop the run.
    pub fn clear_run(&mut self) {
        self.run = None;
    }
    /// Is there a run?
    pub fn has_run(&self) -> bool {
        self.run.is_some()
    }

    /// Run up to `iterations` Langevin iterations; returns how many ran (fewer at the end).
    pub fn step(&mut self, iterations: usize) -> Result<usize, String> {
        let run = self.run.as_mut().ok_or("run: no run yet (call reset() first)")?;
        let before = run.sampler.iterations_done();
        let per_level = run.sampler.params().iters_per_level;
        let mut todo = iterations.min(run.sampler.params().total_iters() - before);
        // In chunks that end at level boundaries, so the positions at the end of each level
        // are kept for the level scrubber.
        while todo > 0 {
            let chunk = todo.min(per_level - run.sampler.iterations_done() % per_level);
            run.sampler.steps(chunk, run.field.as_ref(), &run.scene.map);
            todo -= chunk;
            if run.sampler.iterations_done().is_multiple_of(per_level) {
                run.snapshots.push(run.sampler.positions().to_vec());
            }
        }
        run.classify();
        if run.sampler.iterations_done() > before {
            run.record();
        }
        Ok(run.sampler.iterations_done() - before)
    }

    /// The counts after each [`Session::step`] of the run, from its start (empty without a run).
    pub fn history(&self) -> &[HistoryPoint] {
        self.run.as_ref().map_or(&[], |r| &r.history)
    }

    /// The particles' positions at the end of `level` (1-based; level 10 runs first), if the
    /// run got that far.
    pub fn snapshot(&self, level: usize) -> Result<Option<&[[f32; 2]]>, String> {
        let i = level_index(level)?;
        Ok(self.run.as_ref().and_then(|r| r.snapshots.get(LEVELS - 1 - i)).map(Vec::as_slice))
    }

    /// The heat of `level` (1-based) along the line a -> b, for the insulator kernel (needs
    /// [`Session::compute_heat`]) and the plain Gaussian kernel, `samples` points.
    pub fn cross_section(&self, level: usize, a: [f32; 2], b: [f32; 2], samples: usize) -> Result<Profile, String> {
        let i = level_index(level)?;
        if !(2..=4096).contains(&samples) {
            return Err(format!("samples: must be in 2..=4096, got {samples}"));
        }
        for (name, p) in [("a", a), ("b", b)] {
            if !p[0].is_finite() || !p[1].is_finite() {
                return Err(format!("{name}: non-finite number"));
            }
        }
        let map = &self.scene.map;
        let insulator = normalised(self.heat_ref()?.smoothed(i));
        let gaussian = inspect::gaussian_kernel(map.grid(), map.scale(), &self.scene.goals, i);
        Ok(inspect::profile(map, &insulator, &gaussian, a, b, samples))
    }

    /// The angle between the score fields `a` and `b` of `level` (1-based) in every free cell
    /// (degrees; NaN in insulators and where either field is zero), and its summary. Computes
    /// both fields for the current scene (learned ones need their weights).
    pub fn compare(&mut self, a: FieldKind, b: FieldKind, level: usize) -> Result<(Vec<f32>, AngleSummary), String> {
        let i = level_index(level)?;
        let fa = self.field_for(a)?.0;
        let fb = self.field_for(b)?.0;
        let err = inspect::angle_error(&fa, &fb, i, self.scene.map.insulators());
        let summary = inspect::summarise_angles(&err);
        Ok((err, summary))
    }

    /// The run's sampler (positions, starts, collision flags...).
    pub fn sampler(&self) -> Option<&Sampler> {
        self.run.as_ref().map(|r| &r.sampler)
    }
    /// Per-particle states of the run (empty without a run).
    pub fn states(&self) -> &[ParticleState] {
        self.run.as_ref().map_or(&[], |r| &r.states)
    }
    /// [`Session::states`] as [`ParticleKind`] bytes, for drawing.
    pub fn state_kinds(&self) -> &[u8] {
        self.run.as_ref().map_or(&[], |r| &r.kinds)
    }
    /// The goal each particle reached (-1 = none), for drawing.
    pub fn reached_goals(&self) -> &[i8] {
        self.run.as_ref().map_or(&[], |r| &r.goals)
    }
    /// Number of particles of the run (0 without a run).
    pub fn particle_count(&self) -> usize {
        self.states().len()
    }

    /// The counts of the run (all zero without a run).
    pub fn counts(&self) -> Counts {
        let Some(r) = &self.run else { return Counts::default() };
        let t = r.tally();
        let mut c = Counts {
            particles: r.states.len(),
            moving: t.moving,
            reached: t.reached,
            collided: t.collided,
            stranded: t.stranded,
            reached_per_goal: t.per_goal,
            reachable_per_goal: self.reachable_counts(),
            ..Counts::default()
        };
        c.in_obstacle = r.sampler.positions().iter().filter(|&&p| r.scene.map.is_obstacle_at(p)).count();
        c.touched = r.sampler.collided().iter().filter(|&&b| b).count();
        c.refused_moves = r.sampler.refused().iter().map(|&x| x as u64).sum();
        c
    }

    /// Per goal of the run: how many particles can reach it.
    pub fn reachable_counts(&self) -> Vec<usize> {
        let Some(r) = &self.run else { return Vec::new() };
        let mut c = vec![0; r.scene.goals.len()];
        for g in r.reachable.iter().flat_map(|v| v.iter()) {
            c[*g] += 1;
        }
        c
    }

    /// The paper's metrics of the run so far ([`metrics::evaluate`]).
    pub fn metrics(&self) -> Option<RunMetrics> {
        self.run.as_ref().map(|r| metrics::evaluate(&r.scene, &r.sampler))
    }

    /// The level of the last iteration run, 1-based (10 = the widest, run first); 10 before the
    /// first step.
    pub fn level(&self) -> usize {
        match self.sampler() {
            Some(s) if s.iterations_done() > 0 => LEVELS - ((s.iterations_done() - 1) / s.params().iters_per_level).min(LEVELS - 1),
            _ => LEVELS,
        }
    }
    /// The index of the last iteration run within its level, 1..=100 (0 before the first step).
    pub fn iteration(&self) -> usize {
        match self.sampler() {
            Some(s) if s.iterations_done() > 0 => (s.iterations_done() - 1) % s.params().iters_per_level + 1,
            _ => 0,
        }
    }
    /// Iterations done in the run.
    pub fn iterations_done(&self) -> usize {
        self.sampler().map_or(0, |s| s.iterations_done())
    }
    /// Iterations of a whole run (of the current run, or of one on the current map).
    pub fn total_iterations(&self) -> usize {
        self.sampler().map_or_else(|| self.params().for_scale(self.scene.map.scale()).total_iters(), |s| s.params().total_iters())
    }
    /// Has the run finished?
    pub fn done(&self) -> bool {
        self.sampler().is_some_and(|s| s.done())
    }
    /// Level, iteration, iterations done and in all, done.
    pub fn progress(&self) -> Progress {
        Progress {
            level: self.level(),
            iteration: self.iteration(),
            iterations_done: self.iterations_done(),
            total_iterations: self.total_iterations(),
            done: self.done(),
        }
    }

    // -- the forward process --------------------------------------------------------------------

    /// Release `n` particles at the goals; `insulated`: walls reflect them (the heat kernel),
    /// otherwise they walk through obstacles (the plain Gaussian kernel).
    pub fn forward_reset(&mut self, n: usize, seed: u64, insulated: bool) -> Result<(), String> {
        check_particles(n)?;
        self.forward = Some(Forward::new(&self.scene.map, &self.scene.goals, n, seed, insulated)?);
        Ok(())
    }
    /// Advance the forward walk to `steps` explicit steps in all (never backwards; at most twice
    /// the widest level's steps per call).
    pub fn forward_advance_to(&mut self, steps: usize) -> Result<(), String> {
        let f = self.forward.as_mut().ok_or("forward: call forward_reset() first")?;
        let widest = self.scene.map.scale().level_steps(LEVELS - 1);
        f.advance(steps.saturating_sub(f.steps()).min(widest * 2));
        Ok(())
    }
    /// The forward process, if released.
    pub fn forward(&self) -> Option<&Forward> {
        self.forward.as_ref()
    }
}
