//! The paper's qualitative findings, asserted on a small fixed benchmark (the same episodes
//! for every method): BC reaches a single goal but not both goals of the multi-goal setting;
//! Gaussian diffusion collides; Gaussian + RRT* fails to plan for a large share of the particles
//! in the unreachable setting (it generates the sealed goal); the heat kernel does none of this.

use std::sync::OnceLock;

use heatplan::eval::{episode, Suite};
use heatplan::generate::Setting;
use heatplan::metrics::reached_goal;
use heatplan::model::{LearnedField, Target};
use heatplan::params::OnCollision;
use heatplan::table::{cell, run_method, Cell, Method, MethodRun, Nets, Protocol};

const EPISODES: usize = 12;
const PARTICLES: usize = 60;
const SEED: u64 = 7;

fn nets() -> &'static Nets {
    static NETS: OnceLock<Nets> = OnceLock::new();
    NETS.get_or_init(|| {
        let load = |t: Target| LearnedField::pretrained_for(t).unwrap();
        Nets { heat: load(Target::Heat), gaussian: load(Target::Gaussian), bc: load(Target::Bc) }
    })
}

fn runs(method: Method, setting: Setting) -> Vec<MethodRun> {
    let protocol = Protocol::new(PARTICLES, OnCollision::Stop);
    (0..EPISODES).map(|e| run_method(method, &episode(Suite::Paper(setting), SEED, e), nets(), &protocol, true).unwrap()).collect()
}

/// Share of the particles that end within the success radius of a goal they cannot reach
/// from their start (e.g. inside a sealed room, seen from outside).
fn misdirected(setting: Setting, runs: &[MethodRun]) -> f64 {
    let (mut bad, mut n) = (0usize, 0usize);
    for (e, r) in runs.iter().enumerate() {
        let scene = episode(Suite::Paper(setting), SEED, e).scene;
        let t = r.trace.as_ref().expect("recorded");
        for (&s, &p) in t.starts.iter().zip(&t.positions) {
            let reachable = scene.reachable_goals(s);
            let all: Vec<usize> = (0..scene.goals.len()).collect();
            if let Some(g) = reached_goal(&scene, &all, p) {
                if !reachable.contains(&g) {
                    bad += 1;
                }
            }
            n += 1;
        }
    }
    bad as f64 / n as f64
}

fn summary(method: Method, setting: Setting) -> (Cell, Vec<MethodRun>) {
    let r = runs(method, setting);
    (cell(method, setting, &r), r)
}

/// Episodes in which both goals got at least 10% of the successful particles.
fn both_goals_share(runs: &[MethodRun]) -> f64 {
    let both = runs.iter().filter(|r| r.metrics.mode_shares.len() == 2 && r.metrics.mode_shares.iter().all(|&s| s >= 0.1)).count();
    both as f64 / runs.len() as f64
}

#[test]
fn bc_reaches_a_single_goal_but_not_both_goals() {
    let (uni, _) = summary(Method::Bc, Setting::Uni);
    let (multi, multi_runs) = summary(Method::Bc, Setting::Multi);
    let uni_s = uni.summary.success_rate.unwrap();
    assert!(uni_s >= 0.8, "BC on one goal: {uni_s}");
    let both = both_goals_share(&multi_runs);
    assert!(both <= 0.25, "BC reached both goals in {both} of the multi-goal episodes");
    let multi_s = multi.summary.success_rate.unwrap();
    assert!(multi_s < uni_s - 0.3, "BC multi {multi_s} vs uni {uni_s}: MSE should average the two modes");
}

#[test]
fn gaussian_diffusion_collides() {
    for setting in [Setting::Uni, Setting::Multi] {
        let (g, _) = summary(Method::Gaussian, setting);
        let (h, _) = summary(Method::HeatLearned, setting);
        assert!(g.summary.collision_rate >= 0.3, "{setting:?}: Gaussian collision rate {}", g.summary.collision_rate);
        assert!(g.summary.collision_rate > 2.0 * h.summary.collision_rate, "{setting:?}: Gaussian {} vs heat {}", g.summary.collision_rate, h.summary.collision_rate);
        assert!(g.summary.success_rate.unwrap() + 0.2 < h.summary.success_rate.unwrap());
    }
}

#[test]
fn gaussian_plus_rrt_fails_on_the_sealed_goal_where_the_heat_kernel_does_not() {
    let (gr, gr_runs) = summary(Method::GaussianRrt, Setting::Unreachable);
    // It plans well to reachable goals...
    let (gr_uni, _) = summary(Method::GaussianRrt, Setting::Uni);
    assert!(gr_uni.summary.success_rate.unwrap() >= 0.8, "Gaussian + RRT* on one goal: {:?}", gr_uni.summary.success_rate);
    // ...but the Gaussian kernel generates the sealed goal too: RRT* cannot reach it, and the
    // particles stay where they started (or would end at a goal they cannot reach).
    let lost = gr.failed_plan_rate + misdirected(Setting::Unreachable, &gr_runs);
    assert!(lost >= 0.2, "Gaussian + RRT* lost only {lost} of the particles to the sealed goal");
    assert!(gr.summary.success_rate.unwrap() <= 0.8);
    // The heat kernel sends (almost) nobody to the sealed goal and succeeds.
    for method in [Method::HeatLearnedRobust, Method::HeatExactRobust] {
        let (h, h_runs) = summary(method, Setting::Unreachable);
        let s = h.summary.success_rate.unwrap();
        assert!(s >= 0.9, "{method:?} on the unreachable setting: {s}");
        assert!(s > gr.summary.success_rate.unwrap() + 0.15);
        let m = misdirected(Setting::Unreachable, &h_runs);
        assert!(m <= 0.01, "{method:?} sent {m} of the particles to a goal they cannot reach");
    }
}

#[test]
fn the_heat_kernel_reaches_both_goals() {
    let (h, h_runs) = summary(Method::HeatLearnedRobust, Setting::Multi);
    assert!(h.summary.success_rate.unwrap() >= 0.9);
    let both = both_goals_share(&h_runs);
    assert!(both >= 0.75, "the heat kernel reached both goals in only {both} of the episodes");
    assert_eq!(h.failed_plan_rate, 0.0);
}
