//! The interactive session under the page (`heatplan::app::session`): bounded reset on a thin start
//! region, counts that add up, sealed goals, the same metrics as the evaluation protocol, limits.

use std::time::{Duration, Instant};

use heatplan::app::session::{self, Counts, GoalState, Limits, Session};
use heatplan::evaluation::eval::run_scene;
use heatplan::learned::fields::{self, FieldKind};
use heatplan::method::map::{Grid, Scene, Starts};
use heatplan::method::metrics::{ParticleKind, ParticleState};
use heatplan::params::{OnCollision, SamplerParams, CELLS, LEVELS, MAX_GOALS, MAX_PARTICLES, SIZE};

fn cells(f: impl Fn(usize, usize) -> bool) -> Vec<bool> {
    (0..CELLS).map(|c| f(c % SIZE, c / SIZE)).collect()
}

/// Two blocks leaving a 6 px corridor (rows 29..35) between x = 10 and x = 54; open elsewhere.
fn corridor() -> Vec<bool> {
    cells(|x, y| (10..54).contains(&x) && !(29..35).contains(&y) && (8..56).contains(&y))
}

/// A room (walls 40..=60 x 40..=60) sealed on every side.
fn sealed_room() -> Vec<bool> {
    cells(|x, y| ((40..=60).contains(&x) && (y == 40 || y == 60)) || ((40..=60).contains(&y) && (x == 40 || x == 60)))
}

fn assert_adds_up(c: &Counts) {
    assert_eq!(c.moving + c.reached + c.collided + c.stranded, c.particles, "{c:?}");
    assert_eq!(c.reached_per_goal.iter().sum::<usize>(), c.reached, "{c:?}");
}

fn err<T: std::fmt::Debug>(r: Result<T, String>) -> String {
    r.expect_err("expected an error")
}

#[test]
fn reset_on_a_start_rect_over_a_6px_corridor_returns() {
    let mut s = Session::new();
    // The rectangle covers the corridor and both walls: its valid start points form a line.
    s.set_map(corridor(), vec![[60.0, 32.0]], Starts::Rect([14.0, 20.0, 30.0, 24.0])).unwrap();
    s.compute().unwrap();
    let t0 = Instant::now();
    s.reset(5000, 3).unwrap();
    assert!(t0.elapsed() < Duration::from_secs(5), "reset took {:?}", t0.elapsed());
    let sampler = s.sampler().unwrap();
    assert_eq!(sampler.len(), 5000);
    for p in sampler.starts() {
        assert!((29.0..35.0).contains(&p[1]) && s.scene().map.has_clearance(*p), "start {p:?} outside the corridor");
    }
    assert_adds_up(&s.counts());
    while s.step(100).unwrap() > 0 {
        assert_adds_up(&s.counts());
    }
    let c = s.counts();
    assert!(s.done());
    assert_eq!(c.in_obstacle, 0);
    assert!(c.reached as f64 >= 0.95 * c.particles as f64, "{c:?}");
}

#[test]
fn a_sealed_goal_gets_no_particle() {
    let mut s = Session::new();
    s.set_map(sealed_room(), vec![[14.0, 14.0], [50.0, 50.0]], Starts::Rect([4.0, 30.0, 30.0, 30.0])).unwrap();
    s.set_rule(OnCollision::Stop);
    s.compute().unwrap();
    assert_eq!(s.goal_states(), vec![GoalState::Reachable, GoalState::Reachable], "no run yet: nothing is known to be sealed");
    s.reset(2000, 11).unwrap();
    assert_eq!(s.goal_states(), vec![GoalState::Reachable, GoalState::Sealed]);
    s.step(usize::MAX).unwrap();
    let c = s.counts();
    assert_adds_up(&c);
    assert_eq!(c.reachable_per_goal, vec![2000, 0]);
    assert_eq!(c.reached_per_goal[1], 0, "{c:?}");
    assert!(s.states().iter().all(|st| *st != ParticleState::Reached(1)));
    // The flat views for drawing agree with the states.
    for (k, st) in s.states().iter().enumerate() {
        assert_eq!(s.state_kinds()[k], st.kind() as u8);
        assert_eq!(s.reached_goals()[k], st.goal().map_or(-1, |g| g as i8));
    }
    // A goal in an obstacle, and one in the rim next to a wall.
    s.set_map(sealed_room(), vec![[50.5, 40.5], [50.5, 41.5], [20.0, 20.0]], Starts::Anywhere).unwrap();
    assert_eq!(s.goal_states(), vec![GoalState::InObstacle, GoalState::InRim, GoalState::Reachable]);
}

#[test]
fn stepping_to_the_end_gives_the_metrics_of_run_scene() {
    let obstacles = corridor();
    let goals = vec![[60.0, 32.0], [4.0, 60.0]];
    let starts = Starts::Rect([0.0, 0.0, 30.0, 64.0]);
    for (rule, seed) in [(OnCollision::Reject, 7u64), (OnCollision::Stop, u64::MAX)] {
        let mut s = Session::new();
        s.set_map(obstacles.clone(), goals.clone(), starts.clone()).unwrap();
        s.set_rule(rule);
        s.compute().unwrap();
        s.reset(400, seed).unwrap();
        // Uneven chunks, as the page's frames step.
        for k in 1.. {
            if s.step(k % 7 + 1).unwrap() == 0 {
                break;
            }
        }
        let mut scene = Scene::new(heatplan::method::map::Map::new(obstacles.clone()), goals.clone());
        scene.starts = starts.clone();
        let want = run_scene(&scene, &fields::exact_field(&scene), 400, SamplerParams::robust(rule), seed).unwrap();
        let got = s.metrics().unwrap();
        assert_eq!(got, want, "rule {rule:?}");
        // The counts are the same classification.
        let c = s.counts();
        let scored = c.particles - c.stranded;
        assert_eq!(c.stranded, want.stranded);
        assert_eq!(Some(c.reached as f64 / scored as f64), want.success_rate);
        if rule == OnCollision::Reject {
            assert_eq!(c.collided, 0, "reject never freezes a particle");
        }
        assert_eq!(c.refused_moves, want.refused_moves);
    }
}

#[test]
fn level_and_iteration_follow_the_sampler() {
    let mut s = Session::new();
    s.set_map(vec![false; CELLS], vec![[32.0, 32.0]], Starts::Anywhere).unwrap();
    s.compute().unwrap();
    s.reset(50, 1).unwrap();
    let p = |s: &Session| (s.level(), s.iteration(), s.iterations_done());
    assert_eq!(p(&s), (LEVELS, 0, 0));
    s.step(1).unwrap();
    assert_eq!(p(&s), (10, 1, 1));
    s.step(99).unwrap();
    assert_eq!(p(&s), (10, 100, 100));
    s.step(1).unwrap();
    assert_eq!(p(&s), (9, 1, 101));
    assert_eq!(s.step(5000).unwrap(), 899);
    assert_eq!(p(&s), (1, 100, 1000));
    let pr = s.progress();
    assert!(pr.done && pr.total_iterations == Limits::current().total_iterations);
    assert_eq!(s.step(10).unwrap(), 0);
}

#[test]
fn limits_and_bad_input_are_refused_with_clear_messages() {
    let mut s = Session::new();
    let free = || vec![false; CELLS];
    assert_eq!(err(s.set_map(vec![false; 10], vec![], Starts::Anywhere)), "mask: expected 4096 cells (64 x 64), got 10");
    assert_eq!(err(s.set_map(free(), vec![[5.0, 5.0]; MAX_GOALS + 1], Starts::Anywhere)), "goals: at most 16 goals, got 17");
    assert!(err(s.set_map(free(), vec![[5.0, 70.0]], Starts::Anywhere)).starts_with("goals[0]: (5, 70) is outside the map"));
    assert!(err(s.set_map(free(), vec![[f32::NAN, 1.0]], Starts::Anywhere)).starts_with("goals[0]: non-finite"));
    assert_eq!(err(s.set_map(vec![true; CELLS], vec![[5.0, 5.0]], Starts::Anywhere)), "mask: the map has no free cell");
    assert!(err(session::starts_from(Grid::PAPER, "circle", &[])).starts_with("starts: unknown kind 'circle'"));
    assert!(err(session::starts_from(Grid::PAPER, "rect", &[1.0, 2.0, 3.0])).starts_with("starts: a rect needs 4 numbers"));
    assert!(err(session::starts_from(Grid::PAPER, "rect", &[60.0, 2.0, 10.0, 4.0])).starts_with("starts: the rect must lie on the map"));
    assert!(err(session::points(Grid::PAPER, "goals", &[1.0])).starts_with("goals: expected x, y pairs"));
    // Calls in the wrong order say what is missing.
    s.set_map(free(), vec![[32.0, 32.0]], Starts::Anywhere).unwrap();
    assert!(err(s.reset(10, 1)).starts_with("field: nothing computed yet"));
    assert!(err(s.step(1)).starts_with("run: no run yet"));
    assert!(err(s.export_heat()).starts_with("heat: nothing computed yet"));
    assert!(err(s.forward_advance_to(3)).starts_with("forward: call forward_reset"));
    s.compute().unwrap();
    assert_eq!(err(s.reset(0, 1)), format!("particles: must be in 1..={MAX_PARTICLES}, got 0"));
    assert_eq!(err(s.reset(MAX_PARTICLES + 1, 1)), format!("particles: must be in 1..={MAX_PARTICLES}, got {}", MAX_PARTICLES + 1));
    assert_eq!(err(s.forward_reset(0, 1, true)), format!("particles: must be in 1..={MAX_PARTICLES}, got 0"));
    assert_eq!(err(s.score(0)), "level: must be 1..=10, got 0");
    assert!(err(s.import_field(&[0.0; 12])).starts_with("field: expected 81920 floats"));
    s.set_field(FieldKind::LearnedGaussian);
    assert!(err(s.compute_field()).starts_with("learned-gaussian: no weights loaded"));
    assert!(err(s.load_weights(FieldKind::Exact, &[1, 2])).contains("not a learned field"));
    assert!(err(s.load_weights(FieldKind::LearnedGaussian, &[1, 2, 3])).starts_with("load_weights(learned-gaussian): "));
    s.set_map(free(), vec![], Starts::Anywhere).unwrap();
    s.set_field(FieldKind::Exact);
    s.compute().unwrap();
    assert!(err(s.reset(10, 1)).starts_with("goals: add at least one goal"));
    assert!(err(session::parse_seed("12x")).starts_with("seed: expected an integer 0..=18446744073709551615"));
    assert!(err(session::parse_seed("18446744073709551616")).starts_with("seed: "));
    let limits = Limits::current();
    assert_eq!((limits.max_particles, limits.max_goals, limits.size, limits.levels), (MAX_PARTICLES, MAX_GOALS, SIZE, LEVELS));
    assert_eq!(limits.level_table.len(), LEVELS);
    assert_eq!(limits.level_table[LEVELS - 1].sigma, 85.0);
}

#[test]
fn u64_seeds_round_trip_exactly() {
    for text in ["18446744073709551615", "9007199254740993", "0"] {
        let seed = session::parse_seed(text).unwrap();
        assert_eq!(seed.to_string(), text);
        let mut s = Session::new();
        s.set_map(vec![false; CELLS], vec![[32.0, 32.0]], Starts::Anywhere).unwrap();
        let json = s.scenario_json("seeded", 100, seed, false).unwrap();
        assert!(json.contains(&format!("\"seed\":{text}")), "{json}");
        let mut t = Session::new();
        t.load_scenario(json.as_bytes()).unwrap();
        assert_eq!(t.scenario_seed(), seed);
        assert_eq!(t.scenario_info().seed, text);
    }
    // The seed decides the run, to the last bit: 2^53 + 1 and 2^53 differ.
    let run = |seed: u64| {
        let mut s = Session::new();
        s.set_map(vec![false; CELLS], vec![[32.0, 32.0]], Starts::Anywhere).unwrap();
        s.compute().unwrap();
        s.reset(20, seed).unwrap();
        s.sampler().unwrap().starts().to_vec()
    };
    assert_ne!(run((1 << 53) + 1), run(1 << 53));
    assert_eq!(run((1 << 53) + 1), run((1 << 53) + 1));
}

#[test]
fn particle_state_is_the_one_classification() {
    let mut scene = Scene::new(heatplan::method::map::Map::new(sealed_room()), vec![[14.0, 14.0], [50.0, 50.0]]);
    scene.starts = Starts::Anywhere;
    let reach = scene.reachable_goals([10.0, 10.0]);
    assert_eq!(reach, vec![0]);
    assert_eq!(ParticleState::classify(&scene, &reach, [15.0, 15.0], false), ParticleState::Reached(0));
    assert_eq!(ParticleState::classify(&scene, &reach, [15.0, 15.0], true), ParticleState::Reached(0), "reaching comes first");
    assert_eq!(ParticleState::classify(&scene, &reach, [30.0, 30.0], true), ParticleState::Collided);
    assert_eq!(
        ParticleState::classify(&scene, &reach, [50.0, 50.0], false),
        ParticleState::Moving,
        "the sealed goal is not among its goals"
    );
    assert_eq!(ParticleState::classify(&scene, &[], [14.0, 14.0], false), ParticleState::Stranded);
    assert_eq!(ParticleState::Reached(3).kind(), ParticleKind::Reached);
    assert_eq!(heatplan::method::metrics::classify(&scene, [10.0, 10.0], [30.0, 30.0]), heatplan::method::metrics::Outcome::Failed);
}

/// The page computes a field in a worker's session and installs it in another one (export_field,
/// import_field): the levels come across exactly, the run on them is the same, and the heat
/// export is level-major with each level normalised.
/// A 96 x 80 map with a wall at x = 40..46 and a door at y = 36..44.
fn wall_with_a_door() -> (Grid, Vec<bool>) {
    let grid = Grid::new(96, 80).unwrap();
    (grid, (0..grid.cells()).map(|c| (40..46).contains(&(c % 96)) && !(36..44).contains(&(c / 96))).collect())
}

#[test]
fn a_field_exported_and_imported_gives_the_same_levels_and_run() {
    let (grid, mask) = wall_with_a_door();
    let goals = vec![[80.0, 40.0], [12.0, 70.0]];
    let starts = Starts::Rect([4.0, 4.0, 30.0, 30.0]);
    let mut worker = Session::new();
    worker.set_map_of(grid, 1, mask.clone(), goals.clone(), starts.clone()).unwrap();
    worker.compute().unwrap();
    let data = worker.export_field().unwrap();
    assert_eq!(data.len(), worker.geometry().field_len);
    let heat = worker.export_heat().unwrap();
    assert_eq!(heat.len(), LEVELS * grid.cells());
    for i in 0..LEVELS {
        let level = &heat[i * grid.cells()..(i + 1) * grid.cells()];
        assert!((level.iter().map(|&v| v as f64).sum::<f64>() - 1.0).abs() < 1e-4, "level {} sums to 1", i + 1);
        assert_eq!(level, worker.heat(i + 1).unwrap().as_slice());
    }
    let mut page = Session::new();
    page.set_map_of(grid, 1, mask, goals, starts).unwrap();
    page.import_field(&data).unwrap();
    for level in 1..=LEVELS {
        assert_eq!(page.score(level).unwrap(), worker.score(level).unwrap(), "level {level}");
    }
    let mut bad = data.clone();
    bad[7] = f32::NAN;
    assert_eq!(err(page.import_field(&bad)), "field: non-finite value at index 7");
    worker.reset(500, 9).unwrap();
    page.reset(500, 9).unwrap();
    while worker.step(50).unwrap() > 0 {
        page.step(50).unwrap();
        assert_eq!(page.sampler().unwrap().positions(), worker.sampler().unwrap().positions());
    }
    assert_eq!(page.counts(), worker.counts());
}

/// A spare worker loads the U-net ahead of its first job (load_learned): the field it then
/// computes is the one a fresh session computes.
#[test]
fn loading_the_learned_field_ahead_gives_the_same_field() {
    if !Session::has_learned() {
        return;
    }
    let mut ahead = Session::new();
    ahead.load_learned().unwrap();
    ahead.set_map(corridor(), vec![[60.0, 32.0]], Starts::Anywhere).unwrap();
    ahead.set_field(FieldKind::Learned);
    ahead.compute_field().unwrap();
    let mut fresh = Session::new();
    fresh.set_map(corridor(), vec![[60.0, 32.0]], Starts::Anywhere).unwrap();
    fresh.set_field(FieldKind::Learned);
    fresh.compute_field().unwrap();
    assert_eq!(ahead.export_field().unwrap(), fresh.export_field().unwrap());
}

/// The two exact fields share one heat solve: switching between them keeps the heat, and each
/// is the library's field of the scene (`fields::exact_field`, `fields::exact_neumann_field`).
#[test]
fn the_exact_and_the_neumann_field_are_the_librarys_and_share_the_heat() {
    let (grid, mask) = wall_with_a_door();
    let goals = vec![[80.0, 40.0]];
    let mut s = Session::new();
    s.set_map_of(grid, 1, mask.clone(), goals.clone(), Starts::Anywhere).unwrap();
    let scene = s.scene().clone();
    for kind in [FieldKind::Exact, FieldKind::ExactNeumann] {
        assert!(kind.uses_heat());
        s.set_field(kind);
        s.compute().unwrap();
        let want = if kind == FieldKind::Exact { fields::exact_field(&scene) } else { fields::exact_neumann_field(&scene) };
        for level in 1..=LEVELS {
            let got = s.score(level).unwrap();
            assert_eq!(got, want.level(level - 1).as_flattened(), "{kind:?} level {level}");
        }
        assert_eq!(s.heat(3).unwrap().len(), grid.cells(), "the heat is kept for drawing");
    }
    // They differ beside walls on every level.
    let paper = fields::exact_field(&scene);
    let neumann = fields::exact_neumann_field(&scene);
    for i in 0..LEVELS {
        assert_ne!(paper.level(i), neumann.level(i), "level {}", i + 1);
    }
    assert!(!FieldKind::Learned.uses_heat() && !FieldKind::Gaussian.uses_heat() && !FieldKind::LearnedGaussian.uses_heat());
    // The drift clip per axis is the session's choice, as the rule is.
    assert!(!s.params().drift_clip_per_axis);
    s.set_drift_clip_per_axis(true);
    assert_eq!(s.params(), SamplerParams { drift_clip_per_axis: true, ..SamplerParams::robust(OnCollision::Reject) });
}

#[test]
fn the_page_is_told_when_two_drawn_goals_are_too_close_to_tell_apart() {
    let mut s = Session::new();
    s.set_map(cells(|_, _| false), vec![[30.5, 32.5], [41.5, 32.5]], Starts::Anywhere).unwrap();
    let w = s.warnings().unwrap();
    assert!(w.iter().any(|m| m.contains("goals[0] and goals[1] are 11.0 px apart")), "{w:?}");
    s.set_map(cells(|_, _| false), vec![[26.5, 32.5], [46.5, 32.5]], Starts::Anywhere).unwrap();
    assert!(s.warnings().unwrap().is_empty());
}
