//! Physics of the insulator heat kernel: conservation, insulation, sealed rooms, the free-space
//! Gaussian, and agreement of the fast Chebyshev solver with the plain explicit loop.

use heatplan::learned::fields;
use heatplan::learned::generate;
use heatplan::method::heat::{self, reference, SolverOptions};
use heatplan::method::map::{Grid, Map, Scene};
use heatplan::method::score;
use heatplan::params::{CELLS, LEVELS};
use proptest::prelude::*;

const G: Grid = Grid::PAPER;

fn total(u: &[f32]) -> f64 {
    u.iter().map(|&v| v as f64).sum()
}

/// Heat released by the goals: 1/n per goal in a free cell.
fn released(scene: &Scene) -> f64 {
    let valid = scene.goal_components().iter().filter(|c| c.is_some()).count();
    valid as f64 / scene.goals.len() as f64
}

/// For each component that holds a goal, the heat it holds in `u` minus the heat its goals
/// release (1/n per goal in it); and the heat outside those components.
fn component_imbalance(scene: &Scene, u: &[f32]) -> (Vec<(u32, f64)>, f64) {
    let comps = scene.map.components();
    let goal_comps = scene.goal_components();
    let mut heated: Vec<u32> = goal_comps.iter().flatten().copied().collect();
    heated.sort_unstable();
    heated.dedup();
    let share = 1.0 / scene.goals.len() as f64;
    let imbalance = heated
        .iter()
        .map(|&k| {
            let held: f64 = u.iter().zip(comps).filter(|(_, &c)| c == k).map(|(&v, _)| v as f64).sum();
            let released = goal_comps.iter().filter(|&&g| g == Some(k)).count() as f64 * share;
            (k, held - released)
        })
        .collect();
    let stray = u.iter().zip(comps).filter(|(_, c)| !heated.contains(c)).map(|(&v, _)| (v as f64).abs()).sum();
    (imbalance, stray)
}

/// Every component that holds a goal keeps exactly its goals' heat at every level (raw heat),
/// and there is none anywhere else (insulators, components without a goal).
fn assert_conserved_per_component(scene: &Scene, h: &heat::HeatLevels, tol: f64) {
    let grid = scene.map.grid();
    for i in 0..LEVELS {
        let (imbalance, stray) = component_imbalance(scene, h.raw(i));
        assert!(!imbalance.is_empty() || scene.goal_components().iter().all(Option::is_none), "{grid}: no heated component");
        for (k, d) in imbalance {
            assert!(d.abs() < tol, "{grid} level {i}: component {k} is off its goals' heat by {d}");
        }
        assert_eq!(stray, 0.0, "{grid} level {i}: heat outside the goals' components");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn heat_is_conserved_at_every_level(seed in any::<u64>()) {
        let scene = generate::rich_episode(seed);
        let h = heat::solve(&scene.map, &scene.goals);
        for i in 0..LEVELS {
            prop_assert!((total(h.raw(i)) - released(&scene)).abs() < 1e-4, "level {i}: raw {}", total(h.raw(i)));
            prop_assert!((total(h.smoothed(i)) - released(&scene)).abs() < 1e-4, "level {i}: smoothed");
        }
    }

    #[test]
    fn each_component_keeps_the_heat_of_its_own_goals(seed in any::<u64>()) {
        let scene = generate::rich_episode(seed);
        let h = heat::solve(&scene.map, &scene.goals);
        assert_conserved_per_component(&scene, &h, 1e-4);
    }

    #[test]
    fn no_heat_in_insulators_or_in_components_without_a_goal(seed in any::<u64>()) {
        let scene = generate::rich_episode(seed);
        let h = heat::solve(&scene.map, &scene.goals);
        let heated: Vec<u32> = scene.goal_components().into_iter().flatten().collect();
        for i in 0..LEVELS {
            for c in 0..CELLS {
                let comp = scene.map.components()[c];
                if comp == 0 || !heated.contains(&comp) {
                    prop_assert!(h.raw(i)[c] == 0.0, "level {i}, cell {c}: {} (component {comp})", h.raw(i)[c]);
                }
            }
        }
    }

    #[test]
    fn score_is_zero_in_insulators_and_finite(seed in any::<u64>()) {
        let scene = generate::rich_episode(seed);
        let f = fields::exact_field(&scene);
        for i in 0..LEVELS {
            for (c, v) in f.level(i).iter().enumerate() {
                prop_assert!(v[0].is_finite() && v[1].is_finite());
                if scene.map.insulators()[c] {
                    prop_assert_eq!(*v, [0.0, 0.0]);
                }
            }
        }
    }
}

/// A closed ring of obstacle cells of `grid` from (x0, y0) to (x1, y1) inclusive.
fn ring(grid: Grid, obstacle: &mut [bool], x0: usize, y0: usize, x1: usize, y1: usize) {
    for x in x0..=x1 {
        obstacle[grid.idx(x, y0)] = true;
        obstacle[grid.idx(x, y1)] = true;
    }
    for y in y0..=y1 {
        obstacle[grid.idx(x0, y)] = true;
        obstacle[grid.idx(x1, y)] = true;
    }
}

#[test]
fn no_heat_leaks_into_a_sealed_room() {
    let mut obstacle = vec![false; CELLS];
    ring(G, &mut obstacle, 36, 36, 56, 56);
    let map = Map::new(obstacle);
    let outside = [12.5, 12.5];
    let inside = [46.5, 46.5];
    let h = heat::solve(&map, &[outside]);
    for i in 0..LEVELS {
        let room: f64 = (38..55).flat_map(|y| (38..55).map(move |x| (x, y))).map(|(x, y)| h.raw(i)[G.idx(x, y)] as f64).sum();
        assert_eq!(room, 0.0, "level {i}");
    }
    // and the heat of a goal inside stays inside, conserved
    let h = heat::solve(&map, &[inside]);
    let last = h.raw(LEVELS - 1);
    let room: f64 = (38..55).flat_map(|y| (38..55).map(move |x| (x, y))).map(|(x, y)| last[G.idx(x, y)] as f64).sum();
    assert!((room - 1.0).abs() < 1e-4, "room holds {room}");
}

#[test]
fn a_sealed_room_and_the_ground_around_it_each_keep_their_goals_heat() {
    // One goal inside a sealed room, two outside: a third of the heat stays in the room and two
    // thirds outside at every level, on the paper's grid and on 256 x 256 (several workers, and
    // the coarse grid for the wide levels).
    for (grid, room, goals) in [
        (G, (36, 36, 56, 56), vec![[46.5, 46.5], [12.5, 12.5], [20.5, 50.5]]),
        (Grid::new(256, 256).unwrap(), (150, 150, 230, 230), vec![[190.5, 190.5], [40.5, 40.5], [60.5, 200.5]]),
    ] {
        let scene = Scene::new(ring_map(grid, room.0, room.1, room.2, room.3), goals);
        let comps: Vec<Option<u32>> = scene.goal_components();
        assert!(comps.iter().all(Option::is_some) && comps[0] != comps[1] && comps[1] == comps[2], "{grid}: the room splits the map");
        let h = heat::solve(&scene.map, &scene.goals);
        assert_conserved_per_component(&scene, &h, 1e-4);
        for i in 0..LEVELS {
            for (c, &ins) in scene.map.insulators().iter().enumerate() {
                assert!(!ins || h.raw(i)[c] == 0.0, "{grid} level {i}: heat {} in insulator cell {c}", h.raw(i)[c]);
            }
        }
    }
}

/// The free-space kernel of levels 0 and 1 on an empty map, heat released at the centre cell
/// `(cx, cx)`: the raw walk's second moment per axis is exactly 2k, and the smoothed heat is the
/// Gaussian density of variance 2k (+ 1/2 per axis from the [1 2 1]/4 smoothing), pointwise.
fn check_free_space_kernel(map: &Map, cx: usize) {
    let grid = map.grid();
    let h = heat::solve(map, &[[cx as f32 + 0.5, cx as f32 + 0.5]]);
    let scale = map.scale();
    for i in 0..2 {
        let var = (scale.level_n(i) * scale.level_n(i)) as f64;
        assert_eq!(var, 2.0 * scale.heat_time(i) as f64);
        let offset = |c: usize| (grid.xy(c).0 as f64 - cx as f64, grid.xy(c).1 as f64 - cx as f64);
        let (mut mass, mut ex, mut ey, mut mx, mut my, mut mxy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for c in 0..grid.cells() {
            let ((x, y), u) = (offset(c), h.raw(i)[c] as f64);
            (mass, ex, ey) = (mass + u, ex + u * x, ey + u * y);
            (mx, my, mxy) = (mx + u * x * x, my + u * y * y, mxy + u * x * y);
        }
        // all the heat, centred on the source, uncorrelated axes of variance 2k each
        assert!((mass - 1.0).abs() < 1e-5, "level {i}: total {mass}");
        assert!(ex.abs() < 1e-3 && ey.abs() < 1e-3, "level {i}: mean ({ex}, {ey})");
        assert!((mxy / var).abs() < 2e-3, "level {i}: cross moment {mxy} vs {var}");
        assert!((mx / var - 1.0).abs() < 2e-3 && (my / var - 1.0).abs() < 2e-3, "level {i}: {mx} {my} vs {var}");
        let v = var + 0.5;
        let peak = 1.0 / (2.0 * std::f64::consts::PI * v);
        let mut worst: f64 = 0.0;
        for c in 0..grid.cells() {
            let (x, y) = offset(c);
            worst = worst.max((h.smoothed(i)[c] as f64 - peak * (-(x * x + y * y) / (2.0 * v)).exp()).abs());
        }
        assert!(worst < 0.02 * peak, "level {i}: worst error {worst} against peak {peak}");
    }
}

#[test]
fn free_space_kernel_is_the_gaussian_of_std_sqrt_2k() {
    // levels 1 and 2 (std 5 and 8 px): the frame is 30 px away, beyond 3.7 std
    check_free_space_kernel(&Map::empty(), 32);
}

#[test]
fn fast_solver_matches_the_plain_explicit_loop() {
    for seed in [1u64, 2, 3] {
        let scene = generate::rich_episode(seed);
        let u0 = heat::source(&scene.map, &scene.goals);
        let fast = heat::levels_chebyshev(&scene.map, &u0);
        let plain = reference::levels(&scene.map, &u0);
        for i in 0..LEVELS {
            let peak = plain[i].iter().cloned().fold(0.0f32, f32::max);
            let err = fast[i].iter().zip(&plain[i]).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
            assert!(err <= 1e-5 * peak.max(1e-3) * 10.0 && err < 2e-6, "seed {seed} level {i}: max error {err}, peak {peak}");
        }
        // and the score fields agree where the heat is not vanishingly small (the solver's
        // score, before the far field completes it where the heat is unresolved)
        let a = fields::solved_field(&scene);
        let b = fields::exact_field_by_plain_loop(&scene);
        let h = reference::solve(&scene.map, &scene.goals);
        for i in 0..LEVELS {
            let total: f32 = h.smoothed(i).iter().sum();
            for c in 0..CELLS {
                if h.smoothed(i)[c] / total.max(1e-30) > 1e-6 {
                    let (x, y) = (a.level(i)[c], b.level(i)[c]);
                    assert!((x[0] - y[0]).abs() < 1e-2 && (x[1] - y[1]).abs() < 1e-2, "seed {seed} level {i} cell {c}: {x:?} vs {y:?}");
                }
            }
        }
    }
}

#[test]
fn chebyshev_coefficients_sum_to_one() {
    // x^n at x = 1 is 1 and T_k(1) = 1: the coefficients must sum to 1.
    for n in [50usize, 288, 14450] {
        let s: f64 = heat::power_coefficients(n).iter().sum();
        assert!((s - 1.0).abs() < 1e-8, "n = {n}: {s}");
    }
}

#[test]
fn a_goal_in_an_insulator_releases_no_heat() {
    let mut obstacle = vec![false; CELLS];
    for y in 20..30 {
        for x in 20..30 {
            obstacle[G.idx(x, y)] = true;
        }
    }
    let map = Map::new(obstacle);
    let h = heat::solve(&map, &[[25.5, 25.5]]);
    assert_eq!(total(h.raw(LEVELS - 1)), 0.0);
    let f = fields::exact_field(&Scene::new(map, vec![[25.5, 25.5]]));
    assert!(f.level(0).iter().all(|v| *v == [0.0, 0.0]));
}

// ---------------------------------------------------------------------------------------------
// The same physics on maps of other sizes: a non-square 96 x 48 map and 128 x 128.

/// Conservation, no heat in insulators or in components without a goal, a finite score that is
/// zero in insulators, on one scene of any size.
fn check_physics(scene: &Scene) {
    let grid = scene.map.grid();
    let h = heat::solve(&scene.map, &scene.goals);
    let heated: Vec<u32> = scene.goal_components().into_iter().flatten().collect();
    for i in 0..LEVELS {
        assert!((total(h.raw(i)) - released(scene)).abs() < 1e-4, "{grid} level {i}: raw {}", total(h.raw(i)));
        assert!((total(h.smoothed(i)) - released(scene)).abs() < 1e-4, "{grid} level {i}: smoothed {}", total(h.smoothed(i)));
        for c in 0..grid.cells() {
            let comp = scene.map.components()[c];
            if comp == 0 || !heated.contains(&comp) {
                assert!(h.raw(i)[c] == 0.0, "{grid} level {i}, cell {c}: {} (component {comp})", h.raw(i)[c]);
            }
        }
    }
    assert_conserved_per_component(scene, &h, 1e-4);
    let f = score::score_fields(&scene.map, &h);
    for i in 0..LEVELS {
        for (c, v) in f.level(i).iter().enumerate() {
            assert!(v[0].is_finite() && v[1].is_finite());
            if scene.map.insulators()[c] {
                assert_eq!(*v, [0.0, 0.0]);
            }
        }
    }
}

#[test]
fn heat_physics_on_a_non_square_and_a_128_map() {
    for seed in [1u64, 7, 40] {
        check_physics(&heatplan::evaluation::bench_maps::tiled_scene(96, 48, seed));
    }
    check_physics(&heatplan::evaluation::bench_maps::tiled_scene(128, 128, 3));
}

/// A map of the grid with a closed ring of obstacle cells from (x0, y0) to (x1, y1).
fn ring_map(grid: Grid, x0: usize, y0: usize, x1: usize, y1: usize) -> Map {
    let mut obstacle = vec![false; grid.cells()];
    ring(grid, &mut obstacle, x0, y0, x1, y1);
    Map::with_grid(grid, obstacle, 1).unwrap()
}

#[test]
fn no_heat_leaks_into_a_sealed_room_of_a_non_square_a_128_and_a_256_map() {
    // At 256 x 256 levels 6-9 go through the coarse grid (`docs/method.md` §3.2).
    for (grid, room, outside, inside) in [
        (Grid::new(96, 48).unwrap(), (60, 10, 90, 40), [20.5, 20.5], [75.5, 25.5]),
        (Grid::new(128, 128).unwrap(), (72, 72, 112, 112), [24.5, 24.5], [92.5, 92.5]),
        (Grid::new(256, 256).unwrap(), (150, 150, 230, 230), [40.5, 40.5], [190.5, 190.5]),
    ] {
        let map = ring_map(grid, room.0, room.1, room.2, room.3);
        let in_room = |u: &[f32]| -> f64 {
            ((room.1 + 2)..(room.3 - 1))
                .flat_map(|y| ((room.0 + 2)..(room.2 - 1)).map(move |x| (x, y)))
                .map(|(x, y)| u[grid.idx(x, y)] as f64)
                .sum()
        };
        let h = heat::solve(&map, &[outside]);
        for i in 0..LEVELS {
            assert_eq!(in_room(h.raw(i)), 0.0, "{grid} level {i}");
        }
        let h = heat::solve(&map, &[inside]);
        let held = in_room(h.raw(LEVELS - 1));
        assert!((held - 1.0).abs() < 1e-4, "{grid}: the room holds {held}");
    }
}

#[test]
fn free_space_kernel_is_the_gaussian_of_std_n_on_a_128_map() {
    // levels 1 and 2 (std 10 and 16 px): the frame is 62 px away, beyond 3.8 std
    let grid = Grid::new(128, 128).unwrap();
    check_free_space_kernel(&Map::with_grid(grid, vec![false; grid.cells()], 1).unwrap(), 64);
}

/// Largest error of each level relative to its peak, fast solver against the plain loop.
fn level_errors(scene: &Scene) -> Vec<f32> {
    let u0 = heat::source(&scene.map, &scene.goals);
    let fast = heat::levels_chebyshev(&scene.map, &u0);
    let plain = reference::levels(&scene.map, &u0);
    (0..LEVELS)
        .map(|i| {
            let peak = plain[i].iter().cloned().fold(0.0f32, f32::max);
            fast[i].iter().zip(&plain[i]).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max) / peak
        })
        .collect()
}

#[test]
fn fast_solver_matches_the_plain_loop_on_a_non_square_map() {
    // Measured: 2.1e-5 and 2.5e-5 of the peak (f32 rounding of the recurrence, largest at the
    // widest level); the paper's maps give 1e-5 to 3e-5.
    for seed in [2u64, 11] {
        let scene = heatplan::evaluation::bench_maps::tiled_scene(96, 48, seed);
        for (i, e) in level_errors(&scene).into_iter().enumerate() {
            assert!(e < 1e-4, "seed {seed} level {i}: error {e} of the peak");
        }
    }
}

#[test]
fn solver_options_that_only_skip_work_change_nothing() {
    // Spans, the band of reached rows, the wavefront and the workers decide where and in which
    // order cells are swept, never how: the levels are equal bit for bit.
    for scene in [
        heatplan::evaluation::bench_maps::tiled_scene(96, 48, 5),
        heatplan::evaluation::bench_maps::tiled_scene(128, 128, 9),
        heatplan::evaluation::bench_maps::tiled_scene(256, 192, 4),
        heatplan::evaluation::bench_maps::tiled_scene(141, 259, 6),
    ] {
        let u0 = heat::source(&scene.map, &scene.goals);
        let base = heat::levels_with(&scene.map, &u0, &SolverOptions { threads: 1, ..SolverOptions::default() });
        let mut variants = vec![
            SolverOptions { gap: 0, ..SolverOptions::default() },
            SolverOptions { band: false, ..SolverOptions::default() },
            SolverOptions { block: 1, ..SolverOptions::default() },
            SolverOptions { block: 5, chunk: 700, ..SolverOptions::default() },
        ];
        let two = SolverOptions { threads: 2, ..SolverOptions::default() };
        if heat::workers(&two, scene.map.grid()) == 2 {
            variants.push(two);
            variants.push(SolverOptions { block: 7, ..two });
        }
        for o in variants {
            assert!(heat::levels_with(&scene.map, &u0, &o) == base, "{}: {o:?}", scene.map.grid());
        }
    }
    assert_eq!(heat::workers(&SolverOptions { threads: 2, ..SolverOptions::default() }, Grid::new(128, 128).unwrap()), 2);
}

#[test]
fn fast_score_matches_the_library_score() {
    // score::score_fields takes its own vectorised logarithm; it must agree with
    // score::score_from_heat (f32::ln) to rounding.
    for scene in [generate::rich_episode(4), heatplan::evaluation::bench_maps::tiled_scene(96, 48, 3)] {
        let h = heat::solve(&scene.map, &scene.goals);
        let f = score::score_fields(&scene.map, &h);
        for i in 0..LEVELS {
            let lib = score::score_from_heat(scene.map.grid(), h.smoothed(i), scene.map.insulators());
            for (a, b) in f.level(i).iter().zip(&lib) {
                assert!((a[0] - b[0]).abs() < 1e-5 && (a[1] - b[1]).abs() < 1e-5, "level {i}: {a:?} vs {b:?}");
            }
        }
    }
}

/// The levels of `scene` with `opts`, computed on another thread; `None` if they take longer
/// than `secs` seconds (a deadlock of the workers fails the test instead of hanging the suite;
/// the stuck thread is left behind). A worker's panic is passed on.
fn levels_within(scene: &Scene, opts: SolverOptions, secs: u64) -> Option<Vec<Vec<f32>>> {
    let (tx, rx) = std::sync::mpsc::channel();
    let map = scene.map.clone();
    let u0 = heat::source(&scene.map, &scene.goals);
    let worker = std::thread::spawn(move || {
        let _ = tx.send(heat::levels_with(&map, &u0, &opts));
    });
    match rx.recv_timeout(std::time::Duration::from_secs(secs)) {
        Ok(levels) => Some(levels),
        Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => match worker.join() {
            Err(panic) => std::panic::resume_unwind(panic),
            Ok(()) => unreachable!("the thread sends before it ends"),
        },
        Err(std::sync::mpsc::RecvTimeoutError::Timeout) => None,
    }
}

#[test]
fn workers_give_the_one_worker_levels_on_non_square_maps() {
    // Widths and heights that are not multiples of the 16 lanes, odd band sizes, short bands
    // (the halo arithmetic; 125 x 128 deadlocked with two workers: one panicked on an unaligned
    // sweep, the other waited for it at the barrier), and maps too short to be split.
    let sizes = [
        (125, 128),
        (128, 125),
        (125, 125),
        (100, 130),
        (129, 64),
        (200, 77),
        (17, 300),
        (300, 17),
        (250, 250),
        (16, 512),
        (141, 259),
        (511, 133),
    ];
    let mut split = 0;
    for (i, &(w, h)) in sizes.iter().enumerate() {
        let scene = heatplan::evaluation::bench_maps::tiled_scene(w, h, 20 + i as u64);
        let grid = scene.map.grid();
        let base = levels_within(&scene, SolverOptions::default(), 60).expect("one worker finishes");
        for threads in [2usize, 3, 4] {
            for opts in [
                SolverOptions { threads, ..SolverOptions::default() },
                SolverOptions { threads, block: 3, chunk: 500, ..SolverOptions::default() },
            ] {
                split += usize::from(heat::workers(&opts, grid) > 1);
                let levels = levels_within(&scene, opts, 60).unwrap_or_else(|| panic!("{grid}: {opts:?} did not finish in 60 s"));
                assert!(levels == base, "{grid}: {opts:?} differs from one worker");
            }
        }
    }
    assert!(split >= 40, "only {split} of the cases were split into bands");
}

#[test]
fn workers_give_the_one_worker_levels_on_the_imported_sample_maps() {
    // The sample maps imported as `heatplan import --size 128` and `--size 256` do: non-square
    // grids such as 113 x 128 (AR0204SR) and 128 x 125 (the ROS warehouse).
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/maps");
    let files = ["16room_000.map", "AR0204SR.map", "AR0307SR.map", "den101d.map", "ros-small-warehouse/map.yaml"];
    let mut split = 0;
    for file in files {
        for side in [128usize, 256] {
            let opts =
                heatplan::io::import::ScenarioOptions { size: Some(heatplan::io::import::Target::Longest(side)), ..Default::default() };
            let (scenario, _) = heatplan::io::import::import_path(&dir.join(file), &opts).expect("a sample map");
            let (scene, _) = scenario.to_scene().expect("a valid scenario");
            let grid = scene.map.grid();
            let base = levels_within(&scene, SolverOptions::default(), 60).expect("one worker finishes");
            for threads in [2usize, 3] {
                let opts = SolverOptions { threads, ..SolverOptions::default() };
                split += usize::from(heat::workers(&opts, grid) > 1);
                let levels =
                    levels_within(&scene, opts, 60).unwrap_or_else(|| panic!("{file} at {grid}: {threads} workers did not finish"));
                assert!(levels == base, "{file} at {grid}: {threads} workers differ from one");
            }
        }
    }
    assert!(split >= 10, "only {split} of the cases were split into bands");
}

// The coarse grid of the wide levels (`docs/method.md` §3.2): on maps of 192 cells a side or
// more, the levels of std >= 128 px go on from the last narrow level on a grid of 2 x 2 blocks.

/// Per wide level of `scene`: the heat's relative change of its total against the fine solve,
/// and the mean and 99th percentile of the score angle (degrees) against the fine solve's, over
/// the free cells whose fine heat is at least 1e-4 of the level's peak (where the far field
/// does not take over) and whose fine score is at least 1e-4 per px (not a component whose heat
/// has evened out, where the score is rounding noise).
fn coarse_errors(scene: &Scene) -> Vec<(usize, f64, f32, f32)> {
    let map = &scene.map;
    let u0 = heat::source(map, &scene.goals);
    let fine_opts = SolverOptions { coarse_px: 0, ..SolverOptions::default() };
    let coarse = heat::HeatLevels::from_raw(map.grid(), heat::levels_with(map, &u0, &SolverOptions::default()));
    let fine = heat::HeatLevels::from_raw(map.grid(), heat::levels_with(map, &u0, &fine_opts));
    let (fc, ff) = (score::score_fields(map, &coarse), score::score_fields(map, &fine));
    let first = (0..LEVELS).find(|&i| map.scale().level_n(i) >= heat::COARSE_SIGMA_PX).unwrap_or(LEVELS);
    (first..LEVELS)
        .map(|i| {
            let peak = fine.smoothed(i).iter().cloned().fold(0.0f32, f32::max);
            let flat = |c: usize| ff.level(i)[c][0].hypot(ff.level(i)[c][1]) < 1e-4;
            let skip: Vec<bool> =
                (0..map.grid().cells()).map(|c| map.insulators()[c] || fine.smoothed(i)[c] < 1e-4 * peak || flat(c)).collect();
            let mut a: Vec<f32> = heatplan::app::inspect::angle_error(&fc, &ff, i, &skip).into_iter().filter(|x| x.is_finite()).collect();
            a.sort_by(f32::total_cmp);
            let mean = a.iter().sum::<f32>() / a.len().max(1) as f32;
            let p99 = a.get(a.len() * 99 / 100).copied().unwrap_or(0.0);
            (i, total(coarse.raw(i)) / total(fine.raw(i)) - 1.0, mean, p99)
        })
        .collect()
}

#[test]
fn the_coarse_grid_keeps_the_wide_levels_heat_and_score() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/maps");
    let mut scenes = vec![
        ("bench 256".to_string(), heatplan::evaluation::bench_maps::bench_scene(256)),
        ("tiled 256 x 192".to_string(), heatplan::evaluation::bench_maps::tiled_scene(256, 192, 4)),
    ];
    for file in ["16room_000.map", "AR0204SR.map", "den101d.map", "ros-small-warehouse/map.yaml"] {
        let opts = heatplan::io::import::ScenarioOptions { size: Some(heatplan::io::import::Target::Longest(256)), ..Default::default() };
        let (scenario, _) = heatplan::io::import::import_path(&dir.join(file), &opts).expect("a sample map");
        scenes.push((format!("{file} at 256"), scenario.to_scene().expect("a valid scenario").0));
    }
    for (name, scene) in &scenes {
        let errors = coarse_errors(scene);
        assert!(!errors.is_empty(), "{name}: no level on the coarse grid");
        for (i, heat, mean, p99) in errors {
            eprintln!("{name} level {i}: heat {heat:+.2e}, angle mean {mean:.2} p99 {p99:.2} degrees");
            assert!(heat.abs() < 1e-3, "{name} level {i}: the coarse grid changed the heat by {heat:+.2e}");
            assert!(mean < 1.0 && p99 < 8.0, "{name} level {i}: score angle mean {mean} p99 {p99} degrees");
        }
    }
}
