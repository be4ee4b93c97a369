//! The baselines' building blocks: the behaviour-cloning expert, the plain Langevin update of
//! Gaussian diffusion, and the goal-then-RRT* pipeline.

use heatplan::evaluation::baselines::{bc, gaussian, rrt::RrtParams};
use heatplan::learned::generate::{self, Setting};
use heatplan::method::map::{dist, Map, Scene};
use heatplan::method::sampler::Sampler;
use heatplan::params::{OnCollision, SamplerParams, BC_STEPS, CELLS, SIZE, SUCCESS_RADIUS_PX};

fn centre(c: usize) -> [f32; 2] {
    [(c % SIZE) as f32 + 0.5, (c / SIZE) as f32 + 0.5]
}

#[test]
fn geodesic_distance_is_euclidean_in_free_space_up_to_the_16_direction_metric() {
    let map = Map::empty();
    let goal = [20.5, 31.5];
    let d = heatplan::method::geodesic::shortest_paths(&map, goal);
    for (c, &dc) in d.iter().enumerate().take(CELLS) {
        if map.insulators()[c] {
            assert!(dc.is_infinite());
            continue;
        }
        let e = dist(centre(c), goal);
        // 16-direction paths are at most 1.028 x the straight line (the worst case is halfway
        // between two directions, 13.3 degrees off).
        assert!(dc >= e - 1e-3 && dc <= 1.028 * e + 1e-3, "cell {c}: geodesic {} vs euclidean {e}", dc);
    }
}

#[test]
fn the_expert_reaches_its_goal_without_collisions_from_everywhere_it_can() {
    for seed in 0..12u64 {
        let scene = generate::episode(1000 + seed, if seed % 2 == 0 { Setting::Uni } else { Setting::Unreachable });
        let goals = bc::demonstrable_goals(&scene);
        let g = scene.goals[goals[0]];
        let field = bc::expert_displacement(&scene.map, g);
        let comp = scene.map.goal_component(g).unwrap();
        let starts: Vec<[f32; 2]> = (0..CELLS).filter(|&c| scene.map.components()[c] == comp).step_by(7).map(centre).collect();
        assert!(!starts.is_empty());
        let r = bc::rollout(&scene.map, &field, &starts, OnCollision::Stop, 0.99, false).unwrap();
        for (k, &p) in r.positions.iter().enumerate() {
            assert!(!r.collided[k], "map {seed}: the expert collided from {:?}", starts[k]);
            assert!(dist(p, g) <= 1.0, "map {seed}: the expert from {:?} ended at {p:?}, {} px from its goal", starts[k], dist(p, g));
        }
        // Cells that cannot reach the goal get no motion.
        for (c, v) in field.iter().enumerate().take(CELLS) {
            if scene.map.components()[c] != comp {
                assert_eq!(*v, [0.0, 0.0]);
            }
        }
    }
    // BC_STEPS covers the longest expert path of a 64 x 64 map at one px per step.
    assert!(BC_STEPS as f32 >= 2.0 * SIZE as f32);
}

#[test]
fn a_demonstration_heads_for_one_goal_its_component_can_reach() {
    let (mut multi, mut sealed_rooms) = (0, 0);
    for seed in 0..40u64 {
        let setting = if seed % 2 == 0 { Setting::Multi } else { Setting::Unreachable };
        let scene = generate::episode(2000 + seed, setting);
        let comps = scene.map.components();
        let goal_comps = scene.goal_components();
        let mut headed = std::collections::BTreeSet::new();
        for pick in 0..4 {
            let demo = bc::demonstration(&scene, pick);
            // Each component with goals follows the expert field of one of its own goals.
            for (g, gc) in goal_comps.iter().enumerate() {
                let Some(gc) = gc else { continue };
                let field = bc::expert_displacement(&scene.map, scene.goals[g]);
                let cells: Vec<usize> = (0..CELLS).filter(|&c| comps[c] == *gc).collect();
                if cells.iter().all(|&c| demo[c] == field[c]) {
                    headed.insert((pick % 2, g));
                }
                if goal_comps.iter().filter(|c| **c == Some(*gc)).count() == 1 {
                    assert!(cells.iter().all(|&c| demo[c] == field[c]), "map {seed}: the only goal of a component is not followed");
                }
            }
            // Components without a goal: no motion.
            for c in 0..CELLS {
                if comps[c] != 0 && !goal_comps.contains(&Some(comps[c])) {
                    assert_eq!(demo[c], [0.0, 0.0]);
                }
            }
            // Every level's pair of the training target holds the same field.
            let t = bc::expert_target(&scene, pick);
            assert_eq!(&t[..2 * CELLS], &t[18 * CELLS..]);
        }
        if setting == Setting::Multi && goal_comps[0].is_some() && goal_comps[0] == goal_comps[1] {
            // Two goals in one component: the picks head for both, one at a time.
            assert!(headed.contains(&(0, 0)) != headed.contains(&(0, 1)));
            assert!(headed.iter().map(|h| h.1).collect::<std::collections::BTreeSet<_>>().len() == 2);
            multi += 1;
        }
        if setting == Setting::Unreachable && goal_comps.iter().flatten().collect::<std::collections::BTreeSet<_>>().len() == 2 {
            sealed_rooms += 1;
        }
    }
    assert!(multi >= 10 && sealed_rooms >= 3, "multi {multi}, sealed rooms {sealed_rooms}");
}

fn one_goal_free_space() -> Scene {
    Scene::new(Map::empty(), vec![[30.0, 34.0]])
}

#[test]
fn plain_langevin_samples_the_finest_gaussian_and_the_final_step_lands_on_the_goal() {
    let scene = one_goal_free_space();
    let field = heatplan::learned::fields::gaussian_field(&scene);
    let g = scene.goals[0];
    let run = |eps: f32, final_denoise: bool| {
        let params = SamplerParams { eps, final_denoise, ..SamplerParams::langevin(OnCollision::Reject) };
        let mut s = Sampler::new(&scene, 2000, params, 7).unwrap();
        s.run(&field, &scene.map);
        s.positions().to_vec()
    };
    // With a step size that mixes each level in its 100 iterations (contraction
    // eps_1 / (2 sigma_1^2) = 3% per iteration at the last level) and without the last step,
    // the particles are a sample of the finest kernel N(goal, 5^2): E|x - g|^2 = 2 * 25.
    let noisy = run(heatplan::params::LANGEVIN_EPS, false);
    let msd = noisy.iter().map(|&p| dist(p, g).powi(2)).sum::<f32>() / noisy.len() as f32;
    assert!((40.0..60.0).contains(&msd), "mean squared distance {msd}, expected about 50");
    let within = noisy.iter().filter(|&&p| dist(p, g) <= SUCCESS_RADIUS_PX).count() as f32 / noisy.len() as f32;
    assert!((0.3..0.5).contains(&within), "{within} within 5 px, expected about 1 - e^-1/2 = 0.39");
    // Tweedie's step x + sigma^2 s lands on the goal (the field is sampled at cell centres, so
    // up to the bilinear interpolation error).
    let clean = run(heatplan::params::LANGEVIN_EPS, true);
    assert!(clean.iter().all(|&p| dist(p, g) < 1.0), "denoised particles off the goal");
}

#[test]
fn gaussian_plus_rrt_leaves_a_particle_whose_goal_is_sealed_at_its_start() {
    // A closed box around the goal.
    let mut obstacle = vec![false; CELLS];
    for i in 36..=52 {
        for &(x, y) in &[(i, 36), (i, 52), (36, i), (52, i)] {
            obstacle[y * SIZE + x] = true;
        }
    }
    let map = Map::new(obstacle);
    let starts = vec![[10.0, 10.0], [12.0, 50.0]];
    let goals = vec![[44.0, 44.0], [20.0, 20.0]];
    let r = gaussian::plan_to_goals(&map, &starts, &goals, &RrtParams::default(), 3, true);
    assert_eq!(r.failed_plans, 1);
    assert_eq!(r.positions[0], starts[0]);
    assert_eq!(r.positions[1], goals[1]);
    let path = &r.paths[1];
    assert_eq!(path.first(), Some(&starts[1]));
    assert_eq!(path.last(), Some(&goals[1]));
    assert!(path.windows(2).all(|w| !map.segment_hits_obstacle(w[0], w[1])));
}
