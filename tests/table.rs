//! The paper's qualitative findings, asserted on a small fixed benchmark (the same episodes
//! for every method): BC reaches a single goal but not both goals of a two-goal map (from a
//! start region between them: MSE averages the two demonstrated modes);
//! Gaussian diffusion collides; Gaussian + RRT* fails to plan for a large share of the particles
//! in the unreachable setting (it generates the sealed goal); the heat kernel does none of this.

use std::sync::OnceLock;

use heatplan::evaluation::eval::{episode, Episode, Suite};
use heatplan::evaluation::table::{cell, run_method, run_table, Cell, Method, MethodRun, Nets, Protocol, Record, TableSpec};
use heatplan::learned::generate::Setting;
use heatplan::learned::model::{LearnedField, Target};
use heatplan::method::map::{Map, Scene, Starts};
use heatplan::method::metrics::reached_goal;
use heatplan::params::OnCollision;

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

/// The library's Table 1 loop on one method and one setting, every path recorded.
fn runs(method: Method, setting: Setting) -> Vec<MethodRun> {
    let protocol = Protocol::new(PARTICLES, OnCollision::Stop);
    let spec = TableSpec { settings: vec![setting], methods: vec![method], episodes: EPISODES, seed: SEED, record: Record::All };
    let mut done = 0;
    let mut table = run_table(&spec, nets(), &protocol, |s, e| {
        assert_eq!((s, e), (setting, done), "progress after each episode, in order");
        done += 1;
    })
    .unwrap();
    assert_eq!(done, EPISODES);
    let (m, runs) = table.remove(0).runs.remove(0);
    assert_eq!((m, runs.len()), (method, EPISODES));
    runs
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

/// Two goals left and right above a start region on their bisector, open space: the expert
/// demonstrations head left or right at random, so MSE learns their mean, which points up the
/// bisector and, on the segment between the goals, nearly cancels.
fn symmetric_two_goals() -> Episode {
    let mut scene = Scene::new(Map::empty(), vec![[16.0, 20.0], [48.0, 20.0]]);
    scene.starts = Starts::Rect([26.0, 44.0, 12.0, 12.0]);
    Episode { name: "symmetric-two-goals".into(), suite: Suite::Paper(Setting::Multi), scene, seed: 3 }
}

#[test]
fn bc_reaches_a_single_goal_but_not_both_goals() {
    let (uni, _) = summary(Method::Bc, Setting::Uni);
    let uni_s = uni.summary.success_rate.unwrap();
    assert!(uni_s >= 0.8, "BC on one goal: {uni_s}");

    // Two goals: BC's particles stop between them, where no demonstration goes.
    let ep = symmetric_two_goals();
    let protocol = Protocol::new(200, OnCollision::Stop);
    let bc = run_method(Method::Bc, &ep, nets(), &protocol, true).unwrap();
    let s = bc.metrics.success_rate.unwrap();
    assert!(s <= 0.1, "BC reached a goal with {s} of the particles");
    let t = bc.trace.unwrap();
    let between = t.positions.iter().filter(|p| p[0] > 21.0 && p[0] < 43.0 && (p[1] - 20.0).abs() < 4.0).count();
    assert!(between as f64 >= 0.8 * t.positions.len() as f64, "only {between} of {} BC particles between the goals", t.positions.len());
    // The heat kernel, from the same image (learned) or the map (exact), reaches both.
    for method in [Method::HeatLearned, Method::HeatExactRobust] {
        let h = run_method(method, &ep, nets(), &protocol, false).unwrap();
        eprintln!("{method:?} on the two goals: success {:?}, mode shares {:?}", h.metrics.success_rate, h.metrics.mode_shares);
        assert!(h.metrics.success_rate.unwrap() >= 0.9, "{method:?}: {:?}", h.metrics.success_rate);
        assert!(h.metrics.mode_shares.iter().all(|&m| m >= 0.2), "{method:?} mode shares {:?}", h.metrics.mode_shares);
    }
}

#[test]
fn gaussian_diffusion_collides() {
    for setting in [Setting::Uni, Setting::Multi] {
        let (g, _) = summary(Method::Gaussian, setting);
        let (h, _) = summary(Method::HeatLearned, setting);
        assert!(g.summary.collision_rate >= 0.3, "{setting:?}: Gaussian collision rate {}", g.summary.collision_rate);
        assert!(
            g.summary.collision_rate > 2.0 * h.summary.collision_rate,
            "{setting:?}: Gaussian {} vs heat {}",
            g.summary.collision_rate,
            h.summary.collision_rate
        );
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
    let (h, _) = summary(Method::HeatLearnedRobust, Setting::Multi);
    assert!(h.summary.success_rate.unwrap() >= 0.9);
    let both = h.all_modes_reached.unwrap();
    assert!(both >= 0.75, "the heat kernel reached both goals in only {both} of the episodes");
    assert_eq!(h.failed_plan_rate, 0.0);
}

#[test]
fn run_table_checks_its_spec_before_running() {
    let protocol = Protocol::new(PARTICLES, OnCollision::Stop);
    let spec =
        |episodes, record| TableSpec { settings: vec![Setting::Uni], methods: vec![Method::HeatExact], episodes, seed: SEED, record };
    let err = |s: TableSpec| run_table(&s, nets(), &protocol, |_, _| panic!("ran an episode")).err().unwrap();
    assert!(err(spec(0, Record::None)).contains("episodes"));
    assert!(err(spec(2, Record::Episode(2))).contains("episode 2"));
    // One recorded episode: only it keeps its paths.
    let t = run_table(&spec(2, Record::Episode(1)), nets(), &protocol, |_, _| {}).unwrap();
    assert_eq!(t[0].recorded.iter().map(|r| r.0).collect::<Vec<_>>(), vec![1]);
    let runs = &t[0].runs[0].1;
    assert!(runs[0].trace.is_none() && runs[1].trace.is_some());
    assert_eq!(t[0].cells().len(), 1);
}
