//! The annealed Langevin sampler (`docs/method.md` §7): for level 10 down to 1, 100 iterations each,
//! `x <- x + alpha^k1 s(x) + alpha^((k1 + k2) / 2) z` in normalised units, with
//! `alpha_i = eps * lambda_i / lambda_10`. Particles move on any [`ScoreField`]; the field is
//! computed once per map, so a step is a bilinear lookup per particle.
//!
//! Collisions follow [`OnCollision`]: `stop` freezes the particle for the rest of the run (the
//! paper's table), `reject` refuses the move for that iteration. A move is a collision when the
//! straight segment it travels touches an obstacle cell, so `reject` paths are collision-free.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;

use crate::method::map::{Grid, Map, Scene, Starts};
use crate::method::score::ScoreField;
use crate::params::{OnCollision, SamplerParams, CLEARANCE_PX, LEVELS, MAX_ITERS_PER_LEVEL, MAX_PARTICLES};

/// A particle swarm in the middle of an annealed Langevin run.
#[derive(Clone, Debug)]
pub struct Sampler {
    params: SamplerParams,
    rng: StdRng,
    start: Vec<[f32; 2]>,
    pos: Vec<[f32; 2]>,
    /// Tried at least once to enter an obstacle.
    collided: Vec<bool>,
    /// Frozen by the `stop` rule.
    stopped: Vec<bool>,
    /// Refused moves (the `reject` rule), per particle.
    refused: Vec<u32>,
    /// Iterations done, 0..=total.
    t: usize,
    paths: Option<Vec<Vec<[f32; 2]>>>,
}

impl Sampler {
    /// `n` particles drawn from the scene's start region, seeded.
    /// The iterations per level follow the map's scale ([`SamplerParams::for_scale`]).
    pub fn new(scene: &Scene, n: usize, params: SamplerParams, seed: u64) -> Result<Sampler, String> {
        check_particles(n)?;
        check_params(&params).map_err(|e| e.to_string())?;
        let params = params.for_scale(scene.map.scale());
        let mut rng = StdRng::seed_from_u64(seed);
        let start = initial_positions(&scene.map, &scene.starts, n, params.bound, &mut rng)?;
        Ok(Sampler::from_starts(start, params, rng))
    }

    /// Particles at the given start positions (pixel coordinates), seeded.
    pub fn with_starts(start: Vec<[f32; 2]>, params: SamplerParams, seed: u64) -> Result<Sampler, String> {
        check_particles(start.len())?;
        check_params(&params).map_err(|e| e.to_string())?;
        Ok(Sampler::from_starts(start, params, StdRng::seed_from_u64(seed)))
    }

    fn from_starts(start: Vec<[f32; 2]>, params: SamplerParams, rng: StdRng) -> Sampler {
        let n = start.len();
        Sampler {
            params,
            rng,
            pos: start.clone(),
            start,
            collided: vec![false; n],
            stopped: vec![false; n],
            refused: vec![0; n],
            t: 0,
            paths: None,
        }
    }

    /// Record every particle's path (its position after each iteration).
    pub fn record_paths(mut self) -> Sampler {
        self.paths = Some(self.pos.iter().map(|&p| vec![p]).collect());
        self
    }

    pub fn params(&self) -> &SamplerParams {
        &self.params
    }
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }
    /// Start positions, px.
    pub fn starts(&self) -> &[[f32; 2]] {
        &self.start
    }
    /// Current positions, px.
    pub fn positions(&self) -> &[[f32; 2]] {
        &self.pos
    }
    /// Which particles tried at least once to enter an obstacle.
    pub fn collided(&self) -> &[bool] {
        &self.collided
    }
    /// Which particles the `stop` rule froze.
    pub fn stopped(&self) -> &[bool] {
        &self.stopped
    }
    /// Refused moves per particle (`reject`).
    pub fn refused(&self) -> &[u32] {
        &self.refused
    }
    /// Recorded paths, if requested.
    pub fn paths(&self) -> Option<&[Vec<[f32; 2]>]> {
        self.paths.as_deref()
    }
    /// Iterations done so far.
    pub fn iterations_done(&self) -> usize {
        self.t
    }
    /// Has the run finished (all levels)?
    pub fn done(&self) -> bool {
        self.t >= self.params.total_iters()
    }
    /// Current level, 0-based (9 = the widest, first; 0 = the last), of the next iteration.
    pub fn level(&self) -> usize {
        let t = self.t.min(self.params.total_iters() - 1);
        LEVELS - 1 - t / self.params.iters_per_level
    }
    /// Iteration within the current level (0-based).
    pub fn iteration(&self) -> usize {
        self.t.min(self.params.total_iters() - 1) % self.params.iters_per_level
    }

    /// One iteration for every particle. Does nothing once the run is done.
    pub fn step(&mut self, field: &(impl ScoreField + ?Sized), map: &Map) {
        if self.done() {
            return;
        }
        let level = self.level();
        let alpha = self.params.alpha(level);
        // Normalised units (one unit = 32 s px on a map of scale s) to px.
        let ppu = map.scale().px_per_unit();
        let clip = self.params.drift_clip_px.map(|c| (c, self.params.drift_clip_per_axis));
        let drift_scale = self.params.drift_gain * alpha.powf(self.params.k1);
        let noise_scale = alpha.powf(0.5 * (self.params.k1 + self.params.k2));
        for k in 0..self.pos.len() {
            let z: [f32; 2] = [self.rng.sample(StandardNormal), self.rng.sample(StandardNormal)];
            if self.stopped[k] {
                continue;
            }
            let p = self.pos[k];
            let s = field.score(level, p);
            let drift = clip_px([drift_scale * ppu * s[0] * ppu, drift_scale * ppu * s[1] * ppu], clip);
            let q = [p[0] + drift[0] + noise_scale * z[0] * ppu, p[1] + drift[1] + noise_scale * z[1] * ppu];
            self.try_move(k, q, map);
        }
        self.t += 1;
        if self.done() && self.params.final_denoise {
            // Tweedie's estimate of the noise-free point, E[x_0 | x_1] = x_1 + sigma_1^2 s_1(x_1),
            // taken as one more (collision-checked) move.
            let s2 = map.scale().sigma_px(0) * map.scale().sigma_px(0);
            for k in 0..self.pos.len() {
                if !self.stopped[k] {
                    let (p, s) = (self.pos[k], field.score(0, self.pos[k]));
                    self.try_move(k, [p[0] + s2 * s[0], p[1] + s2 * s[1]], map);
                }
            }
        }
        self.record();
    }

    /// Move every particle that is not frozen by `displacement(position)` (px), under the same
    /// collision rules, without noise and without advancing the levels: the rollout of a policy
    /// such as behaviour cloning.
    pub fn step_by(&mut self, displacement: impl Fn([f32; 2]) -> [f32; 2], map: &Map) {
        for k in 0..self.pos.len() {
            if !self.stopped[k] {
                let (p, d) = (self.pos[k], displacement(self.pos[k]));
                self.try_move(k, [p[0] + d[0], p[1] + d[1]], map);
            }
        }
        self.record();
    }

    /// Append the current positions to the recorded paths, if any.
    fn record(&mut self) {
        if let Some(paths) = &mut self.paths {
            for (path, &p) in paths.iter_mut().zip(&self.pos) {
                path.push(p);
            }
        }
    }

    /// Move particle `k` to `q` unless the rules forbid it: out of the box (undone), through an
    /// obstacle (a collision: `stop` or `reject`), into the wall margin while closing in.
    fn try_move(&mut self, k: usize, q: [f32; 2], map: &Map) {
        let p = self.pos[k];
        if !within_bound(map.grid(), q, self.params.bound) {
            return; // the reference undoes a step that leaves the box
        }
        if map.segment_hits_obstacle(p, q) {
            self.collided[k] = true;
            match self.params.on_collision {
                OnCollision::Stop => self.stopped[k] = true,
                OnCollision::Reject => self.refused[k] += 1,
            }
            return;
        }
        if let Some(m) = self.params.wall_margin_px {
            let dq = map.obstacle_distance(q, m);
            if dq < m && dq < map.obstacle_distance(p, m) {
                return; // inside the wall margin and closing in: stay
            }
        }
        self.pos[k] = q;
    }

    /// Run `n` iterations (fewer if the run ends).
    pub fn steps(&mut self, n: usize, field: &(impl ScoreField + ?Sized), map: &Map) {
        for _ in 0..n {
            self.step(field, map);
        }
    }

    /// Run to the end.
    pub fn run(&mut self, field: &(impl ScoreField + ?Sized), map: &Map) {
        while !self.done() {
            self.step(field, map);
        }
    }
}

/// A sampler parameter out of its range: the [`SamplerParams`] field and what is wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{param}: {message}")]
pub struct ParamError {
    /// The field of [`SamplerParams`] (`eps`, `bound`, `drift_clip_px`, ...).
    pub param: &'static str,
    pub message: String,
}

/// Check every sampler parameter against its range (the same check for the CLI and the page).
pub fn check_params(p: &SamplerParams) -> Result<(), ParamError> {
    let bad = |param, message: String| Err(ParamError { param, message });
    if !(1..=MAX_ITERS_PER_LEVEL).contains(&p.iters_per_level) {
        return bad("iters_per_level", format!("must be in 1..={MAX_ITERS_PER_LEVEL}, got {}", p.iters_per_level));
    }
    let finite_pos = |v: f32| v.is_finite() && v > 0.0;
    let finite_non_neg = |v: f32| v.is_finite() && v >= 0.0;
    if !finite_pos(p.eps) {
        return bad("eps", format!("must be a positive number, got {}", p.eps));
    }
    if !(p.k1.is_finite() && p.k1 >= 0.0) {
        return bad("k1", format!("must be a finite number >= 0 (the drift's step factor), got {}", p.k1));
    }
    if !(p.k2.is_finite() && p.k2 >= 0.0) {
        return bad("k2", format!("must be a finite number >= 0 (the noise's factor), got {}", p.k2));
    }
    if !finite_non_neg(p.drift_gain) {
        return bad("drift_gain", format!("must be a non-negative number, got {}", p.drift_gain));
    }
    if let Some(c) = p.drift_clip_px.filter(|&c| !finite_pos(c)) {
        return bad("drift_clip_px", format!("must be a positive number, got {c}"));
    }
    if p.drift_clip_per_axis && p.drift_clip_px.is_none() {
        return bad("drift_clip_per_axis", "needs a drift clip (drift_clip_px) to clip each axis to".into());
    }
    if let Some(m) = p.wall_margin_px.filter(|&m| !finite_non_neg(m)) {
        return bad("wall_margin_px", format!("must be a non-negative number, got {m}"));
    }
    if let Some(w) = p.wall_push.filter(|&w| !finite_non_neg(w)) {
        return bad("wall_push", format!("must be a non-negative number, got {w}"));
    }
    if !(p.bound > 0.0 && p.bound <= 1.0) {
        return bad("bound", format!("must be in (0, 1], got {}", p.bound));
    }
    Ok(())
}

/// A particle count must be in 1..=[`MAX_PARTICLES`].
pub fn check_particles(n: usize) -> Result<(), String> {
    if (1..=MAX_PARTICLES).contains(&n) {
        Ok(())
    } else {
        Err(format!("particles: must be in 1..={MAX_PARTICLES}, got {n}"))
    }
}

/// Clip a displacement to at most `c` px in length, or, with `per_axis`, to at most `c` px
/// along each axis.
fn clip_px(d: [f32; 2], clip: Option<(f32, bool)>) -> [f32; 2] {
    match clip {
        Some((c, true)) => [d[0].clamp(-c, c), d[1].clamp(-c, c)],
        Some((c, false)) => {
            let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
            if len > c {
                [d[0] * c / len, d[1] * c / len]
            } else {
                d
            }
        }
        None => d,
    }
}

/// The box of the sampler's bound in px, [x0, y0, x1, y1]: the map shrunk about its centre to
/// `bound` of each half-side (|x|, |y| <= bound in normalised units on a square map).
pub fn bound_box(grid: Grid, bound: f32) -> [f32; 4] {
    let (hw, hh) = (0.5 * grid.width as f32, 0.5 * grid.height as f32);
    [hw * (1.0 - bound), hh * (1.0 - bound), hw * (1.0 + bound), hh * (1.0 + bound)]
}

/// Is the pixel position inside the sampler's bound ([`bound_box`])?
pub fn within_bound(grid: Grid, p: [f32; 2], bound: f32) -> bool {
    let [x0, y0, x1, y1] = bound_box(grid, bound);
    (x0..=x1).contains(&p[0]) && (y0..=y1).contains(&p[1])
}

/// Is `p` a valid initial particle: inside the bound and at least 3 px from every obstacle?
pub fn valid_start(map: &Map, p: [f32; 2], bound: f32) -> bool {
    within_bound(map.grid(), p, bound) && map.has_clearance(p)
}

/// The points of a quarter-px lattice over the region [x0, y0, x1, y1] (a non-finite or
/// inverted region has none; at most 4 side + 1 points a side for regions on the map).
fn lattice_points(grid: Grid, region: [f32; 4]) -> impl Iterator<Item = [f32; 2]> {
    let [x0, y0, x1, y1] = region;
    let side = grid.width.max(grid.height) as f32;
    let steps = move |a: f32, b: f32| {
        if a.is_finite() && b.is_finite() {
            ((b - a) * 4.0).clamp(0.0, 4.0 * side) as usize
        } else {
            0
        }
    };
    let (nx, ny) = (steps(x0, x1), steps(y0, y1));
    (0..=ny)
        .flat_map(move |ky| (0..=nx).map(move |kx| [x0 + kx as f32 * 0.25, y0 + ky as f32 * 0.25]))
        .filter(move |p| p[0] < x1 && p[1] < y1)
}

/// The valid start points of a quarter-px lattice over the region [x0, y0, x1, y1].
pub fn start_lattice(map: &Map, region: [f32; 4], bound: f32) -> Vec<[f32; 2]> {
    lattice_points(map.grid(), region).filter(|&p| valid_start(map, p, bound)).collect()
}

/// The start region [x0, y0, x1, y1] in px, clipped to the bound (None for start points).
fn start_region(grid: Grid, starts: &Starts, bound: f32) -> Option<[f32; 4]> {
    let [lx, ly, hx, hy] = bound_box(grid, bound);
    match starts {
        Starts::Points(_) => None,
        Starts::Anywhere => Some([lx, ly, hx, hy]),
        Starts::Rect([x, y, w, h]) => Some([x.max(lx), y.max(ly), (x + w).min(hx), (y + h).min(hy)]),
    }
}

/// Why [`initial_positions`] cannot place particles in the start region, as (field, message)
/// with field `starts` or `starts[i]`; None when it can. Scenario validation asks the same
/// question with the default bound, so a valid scenario always gets its particles.
pub fn start_problem(map: &Map, starts: &Starts, bound: f32) -> Option<(String, String)> {
    if let Starts::Points(points) = starts {
        if points.is_empty() {
            return Some(("starts".into(), "the list of start points is empty".into()));
        }
        for (i, &p) in points.iter().enumerate() {
            let what = if map.is_obstacle_at(p) {
                "lies inside an obstacle".to_string()
            } else if !within_bound(map.grid(), p, bound) {
                let [x0, y0, x1, y1] = bound_box(map.grid(), bound);
                format!("is outside the sampler's bound (x {x0:.2}..{x1:.2}, y {y0:.2}..{y1:.2} px: {bound} of each half-side)")
            } else {
                continue;
            };
            return Some((format!("starts[{i}]"), format!("({}, {}) {what}", p[0], p[1])));
        }
        return None;
    }
    let region = start_region(map.grid(), starts, bound)?;
    let [x0, y0, x1, y1] = region;
    if !(x1 > x0 && y1 > y0) {
        return Some(("starts".into(), format!("the start region is empty inside the map's bound (|x|, |y| <= {bound})")));
    }
    if !lattice_points(map.grid(), region).any(|p| valid_start(map, p, bound)) {
        return Some(("starts".into(), format!("no free point at least {CLEARANCE_PX} px from obstacles in the start region")));
    }
    None
}

/// Draw `n` initial positions uniformly from the start region (`docs/method.md` §7). Always
/// returns in bounded time: see the placement rule inside.
pub fn initial_positions(map: &Map, starts: &Starts, n: usize, bound: f32, rng: &mut impl Rng) -> Result<Vec<[f32; 2]>, String> {
    if let Some((field, message)) = start_problem(map, starts, bound) {
        return Err(format!("{field}: {message}"));
    }
    if let Starts::Points(points) = starts {
        return Ok((0..n).map(|k| points[k % points.len()]).collect());
    }
    let region = start_region(map.grid(), starts, bound).expect("a rect or the whole map has a region");
    let [x0, y0, x1, y1] = region;
    // Bounded placement, never open-ended rejection: first rejection draws (exactly uniform
    // when the valid set has area); if fewer than about one in 64 is valid (a region whose valid
    // points form a thin strip or a line, such as a rectangle over a 6 px corridor), draw from
    // the valid points of a quarter-px lattice over the region, jittered within their lattice
    // cell where the jitter stays valid. The switch comes after 64 (hits + 16) misses, so a
    // region with no area costs about a thousand draws, not 64 per particle.
    let mut out = Vec::with_capacity(n);
    let mut misses = 0usize;
    while out.len() < n && misses < 64 * (out.len() + 16) {
        let p = [rng.random_range(x0..x1), rng.random_range(y0..y1)];
        if valid_start(map, p, bound) {
            out.push(p);
        } else {
            misses += 1;
        }
    }
    if out.len() < n {
        let mut lattice = start_lattice(map, region, bound);
        lattice.extend_from_slice(&out);
        if lattice.is_empty() {
            return Err(format!("starts: no free point at least {CLEARANCE_PX} px from obstacles in the start region"));
        }
        while out.len() < n {
            let q = lattice[rng.random_range(0..lattice.len() as u32) as usize];
            let j = [q[0] + rng.random_range(-0.125f32..0.125), q[1] + rng.random_range(-0.125f32..0.125)];
            out.push(if valid_start(map, j, bound) { j } else { q });
        }
    }
    debug_assert!(out.iter().all(|&p| map.grid().cell_of(p).is_some()));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::clip_px;

    #[test]
    fn the_clip_of_the_length_and_per_axis() {
        // Across a corridor 20 times the score along it: clipped in length, the step along it
        // shrinks to a twentieth of the clip; clipped per axis it keeps its full length.
        let d = [0.5, 10.0];
        let l = clip_px(d, Some((1.0, false)));
        assert!(((l[0] * l[0] + l[1] * l[1]).sqrt() - 1.0).abs() < 1e-6 && (l[0] - 0.5 / 10.0125).abs() < 1e-4, "{l:?}");
        assert_eq!(clip_px(d, Some((1.0, true))), [0.5, 1.0]);
        assert_eq!(clip_px([-3.0, 2.0], Some((1.0, true))), [-1.0, 1.0]);
        assert_eq!(clip_px([0.3, -0.2], Some((1.0, true))), [0.3, -0.2]);
        assert_eq!(clip_px([0.3, -0.2], Some((1.0, false))), [0.3, -0.2]);
        assert_eq!(clip_px(d, None), d);
    }
}
