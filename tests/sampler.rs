//! The annealed Langevin sampler: determinism, obstacle-free positions under both collision
//! rules, parameter validation, and end-to-end planning outcomes on the exact field.

use heatplan::evaluation::eval::{episode, run_scene, Suite};
use heatplan::learned::fields;
use heatplan::learned::generate::{self, Setting};
use heatplan::method::heat;
use heatplan::method::map::{dist, Grid, Map, Scene, Starts};
use heatplan::method::sampler::Sampler;
use heatplan::method::score;
use heatplan::params::{OnCollision, SamplerParams, CELLS};
use proptest::prelude::*;

const G: Grid = Grid::PAPER;

fn short(on: OnCollision) -> SamplerParams {
    SamplerParams { iters_per_level: 20, ..SamplerParams::robust(on) }
}

#[test]
fn the_same_seed_gives_the_same_run_and_another_seed_another() {
    let scene = generate::episode(5, Setting::Multi);
    let field = fields::exact_field(&scene);
    let run = |seed| {
        let mut s = Sampler::new(&scene, 50, SamplerParams::default(), seed).unwrap();
        s.run(&field, &scene.map);
        s.positions().to_vec()
    };
    assert_eq!(run(3), run(3));
    assert_ne!(run(3), run(4));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn no_particle_ever_stands_inside_an_obstacle(seed in any::<u64>(), reject in any::<bool>()) {
        let scene = generate::rich_episode(seed);
        let field = fields::exact_field(&scene);
        let on = if reject { OnCollision::Reject } else { OnCollision::Stop };
        // the paper's parameters (no drift clip), the harshest case
        let params = SamplerParams { iters_per_level: 30, on_collision: on, ..SamplerParams::default() };
        let mut s = Sampler::new(&scene, 60, params, seed).unwrap().record_paths();
        s.run(&field, &scene.map);
        for path in s.paths().unwrap() {
            for w in path.windows(2) {
                prop_assert!(!scene.map.is_obstacle_at(w[1]));
                prop_assert!(!scene.map.segment_hits_obstacle(w[0], w[1]), "a move crossed an obstacle");
            }
        }
    }
}

#[test]
fn initial_particles_respect_the_start_region_and_the_clearance() {
    let mut scene = generate::episode(9, Setting::Uni);
    scene.starts = Starts::Rect([10.0, 10.0, 20.0, 20.0]);
    if let Ok(s) = Sampler::new(&scene, 200, SamplerParams::default(), 1) {
        for p in s.starts() {
            assert!(p[0] >= 10.0 && p[0] <= 30.0 && p[1] >= 10.0 && p[1] <= 30.0);
            assert!(scene.map.obstacle_distance(*p, 3.0) >= 3.0);
        }
    }
    let mut full = vec![true; CELLS];
    full[G.idx(40, 40)] = false;
    let blocked = Scene { map: Map::new(full), goals: vec![[40.5, 40.5]], starts: Starts::Anywhere };
    let err = Sampler::new(&blocked, 10, SamplerParams::default(), 1).unwrap_err();
    assert!(err.contains("starts"), "{err}");
}

#[test]
fn bad_sampler_parameters_are_errors() {
    let scene = generate::episode(1, Setting::Uni);
    for (p, field) in [
        (SamplerParams { eps: -1.0, ..Default::default() }, "eps"),
        (SamplerParams { eps: f32::NAN, ..Default::default() }, "eps"),
        (SamplerParams { iters_per_level: 0, ..Default::default() }, "iters_per_level"),
        (SamplerParams { drift_clip_px: Some(0.0), ..Default::default() }, "drift_clip"),
        (SamplerParams { bound: 1.5, ..Default::default() }, "bound"),
    ] {
        let e = Sampler::new(&scene, 10, p, 0).unwrap_err();
        assert!(e.contains(field), "{e}");
    }
    assert!(Sampler::new(&scene, 0, SamplerParams::default(), 0).unwrap_err().contains("particles"));
}

#[test]
fn levels_run_from_the_widest_down() {
    let scene = generate::episode(2, Setting::Uni);
    let field = fields::exact_field(&scene);
    let mut s = Sampler::new(&scene, 4, short(OnCollision::Reject), 0).unwrap();
    assert_eq!((s.level(), s.iteration()), (9, 0));
    s.steps(21, &field, &scene.map);
    assert_eq!((s.level(), s.iteration()), (8, 1));
    s.run(&field, &scene.map);
    assert!(s.done());
    assert_eq!(s.iterations_done(), 200);
}

#[test]
fn exact_field_plans_reach_the_reachable_goals_on_the_paper_settings() {
    for suite in [Suite::Paper(Setting::Uni), Suite::Paper(Setting::Multi), Suite::Paper(Setting::Unreachable), Suite::Rich] {
        let mut total = 0.0;
        let n = 6;
        for e in 0..n {
            let ep = episode(suite, 11, e);
            let field = fields::exact_field(&ep.scene);
            let m = run_scene(&ep.scene, &field, 100, SamplerParams::robust(OnCollision::Reject), ep.seed).unwrap();
            total += m.success_rate.unwrap_or(1.0);
        }
        assert!(total / n as f64 >= 0.97, "{}: mean success {}", suite.name(), total / n as f64);
    }
}

#[test]
fn a_goal_sealed_in_a_room_receives_no_particle_from_outside() {
    for e in 0..8 {
        let ep = episode(Suite::Paper(Setting::Unreachable), 21, e);
        let field = fields::exact_field(&ep.scene);
        let mut s = Sampler::new(&ep.scene, 100, SamplerParams::robust(OnCollision::Reject), ep.seed).unwrap();
        s.run(&field, &ep.scene.map);
        for (start, end) in s.starts().iter().zip(s.positions()) {
            let reachable = ep.scene.reachable_goals(*start);
            for (g, goal) in ep.scene.goals.iter().enumerate() {
                let d = dist(*goal, *end);
                if !reachable.contains(&g) {
                    assert!(d > 5.0, "episode {e}: a particle from {start:?} reached sealed goal {g}");
                }
            }
        }
    }
}

#[test]
fn runs_are_bounded() {
    use heatplan::params::{MAX_ITERS_PER_LEVEL, MAX_PARTICLES};
    let scene = generate::episode(1, Setting::Uni);
    let e = Sampler::new(&scene, MAX_PARTICLES + 1, SamplerParams::default(), 0).unwrap_err();
    assert!(e.contains("particles") && e.contains("100000"), "{e}");
    let e = Sampler::with_starts(vec![[32.0, 32.0]; MAX_PARTICLES + 1], SamplerParams::default(), 0).unwrap_err();
    assert!(e.contains("particles"), "{e}");
    let p = SamplerParams { iters_per_level: MAX_ITERS_PER_LEVEL + 1, ..Default::default() };
    assert!(Sampler::new(&scene, 10, p, 0).unwrap_err().contains("iters_per_level"));
    let p = SamplerParams { k2: f32::INFINITY, ..Default::default() };
    assert_eq!(heatplan::method::sampler::check_params(&p).unwrap_err().param, "k2");
}

#[test]
fn start_problems_are_the_samplers_errors() {
    use heatplan::method::sampler::start_problem;
    // A 6 px corridor: only its centre line is 3 px from both walls; the lattice finds it.
    let mut cells = vec![true; CELLS];
    for y in 29..35 {
        for x in 0..64 {
            cells[G.idx(x, y)] = false;
        }
    }
    let map = Map::new(cells);
    let rect = Starts::Rect([10.0, 20.0, 40.0, 24.0]);
    assert_eq!(start_problem(&map, &rect, 0.99), None);
    let scene = Scene { map: map.clone(), goals: vec![[50.0, 32.0]], starts: rect };
    let s = Sampler::new(&scene, 500, SamplerParams::default(), 4).unwrap();
    assert!(s.starts().iter().all(|&p| map.has_clearance(p) && (p[1] - 32.0).abs() < 0.2), "starts off the centre line");
    // A rect that misses the centre line, and a bound that leaves no region: errors naming starts.
    for (starts, bound) in [(Starts::Rect([10.0, 20.0, 40.0, 11.0]), 0.99), (Starts::Rect([0.0, 0.0, 5.0, 5.0]), 0.5)] {
        let (field, _) = start_problem(&map, &starts, bound).expect("a problem");
        assert_eq!(field, "starts");
        let scene = Scene { map: map.clone(), goals: vec![[50.0, 32.0]], starts };
        let p = SamplerParams { bound, ..Default::default() };
        assert!(Sampler::new(&scene, 10, p, 0).unwrap_err().starts_with("starts: "));
    }
    // Start points: inside an obstacle, outside the bound.
    let (field, msg) = start_problem(&map, &Starts::Points(vec![[20.0, 32.0], [5.0, 5.0]]), 0.99).unwrap();
    assert_eq!((field.as_str(), msg.contains("inside an obstacle")), ("starts[1]", true));
    let (field, msg) = start_problem(&map, &Starts::Points(vec![[0.1, 32.0]]), 0.99).unwrap();
    assert_eq!((field.as_str(), msg.contains("bound")), ("starts[0]", true));
}

#[test]
fn a_door_the_rim_closes_is_closed_for_the_particles_too() {
    // A wall across the map with a 2-cell door: under radius 1 the door is all rim (the heat
    // does not pass), and a particle's centre could once squeeze through it. The other side
    // has its own goal, so the particles would reach a goal their start cannot reach.
    let mut obstacle = vec![false; CELLS];
    for x in 0..64 {
        if !(30..32).contains(&x) {
            obstacle[G.idx(x, 32)] = true;
        }
    }
    let map = Map::new(obstacle);
    for x in 30..32 {
        assert!(map.insulators()[G.idx(x, 32)] && map.blocked()[G.idx(x, 32)], "door cell ({x}, 32) is open");
    }
    // The rim along one side's wall stays open to the particles.
    assert!(map.insulators()[G.idx(10, 31)] && !map.blocked()[G.idx(10, 31)]);
    let mut scene = Scene::new(map, vec![[31.0, 10.5], [31.0, 54.5]]);
    scene.starts = Starts::Rect([26.0, 24.0, 12.0, 6.0]); // just above the door
    let field = fields::exact_field(&scene);
    let params = SamplerParams::robust(OnCollision::Reject);
    let pushed = heatplan::evaluation::eval::planning_field(&field, &scene, &params).into_owned();
    let mut s = Sampler::new(&scene, 300, params, 4).unwrap();
    s.run(&pushed, &scene.map);
    assert!(s.positions().iter().all(|p| p[1] < 32.0), "a particle crossed the closed door");
    let m = heatplan::method::metrics::evaluate(&scene, &s);
    assert!(m.success_rate.unwrap() >= 0.95, "{:?}", m.success_rate);
}

/// Why the `exact-neumann` field keeps the paper's blur on the narrowest level
/// (`heatplan::params::FREE_BLUR_FROM_LEVEL`): the paper's episode uni-003 (base seed 2023) has
/// its goal 4.7 px from the frame and 4.8 px from a block. Smoothed over free cells only, the
/// narrowest level's heat peaks in that corner, 5.9 px from the goal, outside the success
/// radius (measured: 0%); with the paper's blur it plans (100%).
#[test]
fn the_neumann_field_plans_a_goal_near_a_corner_that_a_free_blur_on_every_level_misses() {
    let ep = episode(Suite::Paper(Setting::Uni), 2023, 3);
    let scene = &ep.scene;
    assert!((scene.goals[0][0] - 6.66).abs() < 0.01 && (scene.goals[0][1] - 51.84).abs() < 0.01, "the episode changed: {:?}", scene.goals);
    let (grid, ins) = (scene.map.grid(), scene.map.insulators());
    let solved = heat::solve(&scene.map, &scene.goals);
    let levels = (0..heatplan::params::LEVELS).map(|i| score::neumann_score_from_heat(grid, solved.raw(i), ins)).collect();
    let mut free_everywhere = score::ScoreGrid::from_levels(grid, levels);
    heatplan::method::geodesic::complete(&scene.map, &scene.goals, &solved, &mut free_everywhere);
    let params = SamplerParams::robust(OnCollision::Reject);
    let success = |field| run_scene(scene, field, 100, params, ep.seed).unwrap().success_rate.unwrap();
    let (ours, free) = (success(&fields::exact_neumann_field(scene)), success(&free_everywhere));
    assert!(ours >= 0.95, "exact-neumann: {ours}");
    assert!(free < 0.2, "a free blur on every level: {free}");
}
