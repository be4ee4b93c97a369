//! RRT* baseline: collision-free paths, anytime improvement, failure modes, timing.

use heatplan::evaluation::baselines::rrt::*;
use heatplan::learned::generate::{self, Mask, Setting};
use heatplan::method::map::{dist, Map};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// A uniform point of the map at least 3 px from every obstacle.
fn clear_point(map: &Map, rng: &mut StdRng) -> [f32; 2] {
    loop {
        let p = [rng.random_range(0.0..64.0), rng.random_range(0.0..64.0)];
        if map.has_clearance(p) {
            return p;
        }
    }
}

fn assert_valid(map: &Map, start: [f32; 2], goal: [f32; 2], path: &RrtPath) {
    let pts = &path.points;
    assert_eq!(pts.first(), Some(&start));
    assert_eq!(pts.last(), Some(&goal));
    for w in pts.windows(2) {
        assert!(!map.segment_hits_obstacle(w[0], w[1]), "segment {:?} -> {:?} hits an obstacle", w[0], w[1]);
    }
    let len: f32 = pts.windows(2).map(|w| dist(w[0], w[1])).sum();
    assert!((path.cost - len).abs() < 1e-3, "cost {} != polyline length {len}", path.cost);
}

#[test]
fn paths_are_collision_free_on_random_maps() {
    let params = RrtParams::default();
    let (mut reachable, mut found) = (0, 0);
    for seed in 0..60u64 {
        let paper = Setting::ALL.map(|setting| generate::episode(seed, setting));
        for scene in paper.into_iter().chain([generate::rich_episode(seed)]) {
            let map = &scene.map;
            let mut rng = StdRng::seed_from_u64(seed);
            let start = clear_point(map, &mut rng);
            for &goal in &scene.goals {
                let same_component = map.component_at(start).is_some() && map.component_at(start) == map.goal_component(goal);
                reachable += same_component as usize;
                match plan(map, start, goal, &params, &mut rng) {
                    Ok(path) => {
                        assert_valid(map, start, goal, &path);
                        found += same_component as usize;
                    }
                    Err(PlanError::GoalInObstacle { .. }) => assert!(map.is_obstacle_at(goal)),
                    Err(e) => assert!(matches!(e, PlanError::NoPath { .. }), "{e}"),
                }
            }
        }
    }
    println!("random maps: paths to {found} of {reachable} goals in the start's component");
    assert!(found as f32 >= 0.95 * reachable as f32, "found {found} of {reachable} reachable goals");
}

/// A wall at x in [30, 34) with a gap at y in [28, 36); start and goal on either side, above it.
fn wall_with_gap() -> (Map, [f32; 2], [f32; 2], f32) {
    let mut mask = Mask::default();
    mask.rect([30.0, 0.0, 4.0, 28.0]);
    mask.rect([30.0, 36.0, 4.0, 28.0]);
    let (start, goal) = ([10.0, 10.0], [54.0, 10.0]);
    // Shortest path: start -> corner (30, 28) -> corner (34, 28) -> goal.
    let shortest = dist(start, [30.0, 28.0]) + 4.0 + dist([34.0, 28.0], goal);
    (mask.into_map(), start, goal, shortest)
}

#[test]
fn cost_falls_with_iterations_towards_the_shortest_path() {
    let (map, start, goal, shortest) = wall_with_gap();
    let mean_cost = |max_iters: usize| {
        let params = RrtParams { max_iters, ..Default::default() };
        let costs: Vec<f32> = (0..20u64)
            .map(|seed| {
                let path = plan(&map, start, goal, &params, &mut StdRng::seed_from_u64(seed)).expect("a path");
                assert_valid(&map, start, goal, &path);
                assert!(path.cost >= shortest - 0.5, "cost {} below the shortest path {shortest}", path.cost);
                path.cost
            })
            .collect();
        costs.iter().sum::<f32>() / costs.len() as f32
    };
    let (few, many) = (mean_cost(500), mean_cost(3000));
    println!("wall with gap: shortest {shortest:.2}, mean cost {few:.2} at 500 iterations, {many:.2} at 3000");
    assert!(few > many, "{few} <= {many}");
    assert!(many <= 1.10 * shortest, "{many} not within 10% of {shortest}");
}

#[test]
fn failures_and_shortcut() {
    let params = RrtParams::default();
    let mut rng = StdRng::seed_from_u64(7);

    let mut room = Mask::default();
    room.ring(20, 20, 40, 40, 2);
    let room = room.into_map();
    assert_eq!(plan(&room, [5.5, 5.5], [30.5, 30.5], &params, &mut rng), Err(PlanError::NoPath { iterations: 1500 }));

    let mut block = Mask::default();
    block.rect([20.0, 20.0, 10.0, 10.0]);
    let block = block.into_map();
    let (inside, outside) = ([25.0, 25.0], [5.0, 5.0]);
    assert_eq!(plan(&block, outside, inside, &params, &mut rng), Err(PlanError::GoalInObstacle { goal: inside }));
    assert_eq!(plan(&block, inside, outside, &params, &mut rng), Err(PlanError::StartInObstacle { start: inside }));
    let off = [64.0, 3.0];
    assert_eq!(
        plan(&block, off, outside, &params, &mut rng),
        Err(PlanError::OutOfMap { what: "start", point: off, width: 64, height: 64 })
    );
    assert_eq!(plan(&block, outside, off, &params, &mut rng), Err(PlanError::OutOfMap { what: "goal", point: off, width: 64, height: 64 }));

    let (a, b) = ([5.0, 5.0], [60.0, 12.0]);
    let path = plan(&block, a, b, &params, &mut rng).unwrap();
    assert_eq!(path.points, vec![a, b]);
    assert_eq!((path.cost, path.iterations), (dist(a, b), 0));
}

#[test]
fn deterministic_for_a_seed() {
    let (map, start, goal, _) = wall_with_gap();
    let params = RrtParams::default();
    let run = || plan(&map, start, goal, &params, &mut StdRng::seed_from_u64(3));
    assert_eq!(run(), run());
}

/// On-CPU time of this thread in s, where Linux tells it (wall time is inflated on a busy
/// machine).
fn thread_cpu_secs() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    Some(stat.split_whitespace().next()?.parse::<f64>().ok()? * 1e-9)
}

/// Not an assertion: prints the time per plan on the paper's maps (run with --nocapture).
#[test]
fn timing() {
    let params = RrtParams::default();
    for setting in Setting::ALL {
        let (mut plans, mut wall, mut cpu) = (0, 0.0, Some(0.0));
        for seed in 0..100u64 {
            let scene = generate::episode(1000 + seed, setting);
            let mut rng = StdRng::seed_from_u64(seed);
            let start = clear_point(&scene.map, &mut rng);
            for &goal in &scene.goals {
                let (t, c) = (std::time::Instant::now(), thread_cpu_secs());
                let out = plan(&scene.map, start, goal, &params, &mut rng);
                // Only plans that grow a tree (no straight-line shortcut, no invalid goal).
                if matches!(&out, Ok(p) if p.iterations > 0) || matches!(out, Err(PlanError::NoPath { .. })) {
                    wall += t.elapsed().as_secs_f64();
                    cpu = cpu.zip(c).zip(thread_cpu_secs()).map(|((sum, c0), c1)| sum + c1 - c0);
                    plans += 1;
                }
            }
        }
        let ms = |s: f64| format!("{:.2} ms", 1e3 * s / plans.max(1) as f64);
        let cpu = cpu.map_or("unknown".into(), ms);
        println!("rrt* {setting}: {plans} tree-growing plans, per plan {} wall, {cpu} cpu", ms(wall));
    }
}
