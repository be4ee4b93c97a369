//! Random maps: determinism per seed and the guarantees of each setting.

use heatplan::learned::generate::{self, largest_component, Setting, GOAL_MAX, GOAL_MIN};
use heatplan::method::map::Scene;

const SEEDS: u64 = 200;

fn reachable_from_largest(scene: &Scene) -> usize {
    let (big, _) = largest_component(&scene.map).expect("free space");
    scene.goal_components().iter().filter(|c| **c == Some(big)).count()
}

fn in_goal_range(g: [f32; 2]) -> bool {
    (GOAL_MIN..=GOAL_MAX).contains(&g[0]) && (GOAL_MIN..=GOAL_MAX).contains(&g[1])
}

#[test]
fn deterministic_per_seed() {
    for setting in Setting::ALL {
        for seed in 0..20 {
            assert_eq!(generate::episode(seed, setting), generate::episode(seed, setting));
        }
        assert_ne!(generate::episode(1, setting), generate::episode(2, setting));
    }
    for seed in 0..20 {
        assert_eq!(generate::rich_episode(seed), generate::rich_episode(seed));
    }
    assert_ne!(generate::rich_episode(1), generate::rich_episode(2));
}

#[test]
fn setting_names_round_trip() {
    for s in Setting::ALL {
        assert_eq!(s.name().parse::<Setting>().unwrap(), s);
    }
    assert!("both".parse::<Setting>().is_err());
}

#[test]
fn uni_guarantees() {
    for seed in 0..SEEDS {
        let s = generate::episode(seed, Setting::Uni);
        assert_eq!(s.goals.len(), 1, "seed {seed}");
        assert_eq!(reachable_from_largest(&s), 1, "seed {seed}");
        assert!(s.map.has_clearance(s.goals[0]) && in_goal_range(s.goals[0]), "seed {seed}");
    }
}

#[test]
fn multi_guarantees() {
    for seed in 0..SEEDS {
        let s = generate::episode(seed, Setting::Multi);
        assert_eq!(s.goals.len(), 2, "seed {seed}");
        assert_eq!(reachable_from_largest(&s), 2, "seed {seed}: both goals in the largest component");
        for &g in &s.goals {
            assert!(s.map.has_clearance(g) && in_goal_range(g), "seed {seed}");
        }
    }
}

#[test]
fn unreachable_guarantees() {
    let (mut rooms, mut covers) = (0, 0);
    for seed in 0..SEEDS {
        let s = generate::episode(seed, Setting::Unreachable);
        assert_eq!(s.goals.len(), 2, "seed {seed}");
        assert_eq!(reachable_from_largest(&s), 1, "seed {seed}: exactly one goal reachable");
        for &g in &s.goals {
            if s.map.is_obstacle_at(g) {
                covers += 1;
            } else {
                assert!(s.map.has_clearance(g), "seed {seed}: goal {g:?} too close to an obstacle");
                if s.map.goal_component(g) != Some(largest_component(&s.map).unwrap().0) {
                    rooms += 1;
                }
            }
        }
    }
    assert!(rooms > SEEDS / 4 && covers > SEEDS / 4, "both ways of sealing: rooms {rooms}, covers {covers}");
}

#[test]
fn paper_coverage_near_forty_percent() {
    let mut total = 0.0;
    let mut counts = [0usize; 6];
    for seed in 0..SEEDS {
        let s = generate::episode(seed, Setting::Uni);
        let cov = s.map.obstacles().iter().filter(|&&b| b).count() as f32 / 4096.0;
        assert!((0.25..=0.5).contains(&cov), "seed {seed}: coverage {cov}");
        total += cov;
        let mut rng = <rand::rngs::StdRng as rand::SeedableRng>::seed_from_u64(seed);
        let rects = generate::paper_rects(&mut rng);
        counts[rects.len()] += 1;
        for r in &rects {
            assert!((16..=38).contains(&r[2]) && (16..=38).contains(&r[3]));
        }
    }
    let mean = total / SEEDS as f32;
    assert!((0.36..=0.44).contains(&mean), "mean coverage {mean}");
    assert!(counts[2] + counts[3] + counts[4] + counts[5] > 0, "{counts:?}");
    println!("mean coverage {mean:.3}, rect counts {counts:?}");
}

#[test]
fn rich_guarantees() {
    let mut goal_counts = [0usize; 5];
    let (mut covered, mut sealed) = (0, 0);
    for seed in 0..SEEDS {
        let s = generate::rich_episode(seed);
        let n = s.goals.len();
        assert!((1..=4).contains(&n), "seed {seed}");
        goal_counts[n] += 1;
        let cov = s.map.obstacles().iter().filter(|&&b| b).count() as f32 / 4096.0;
        assert!(cov <= 0.53, "seed {seed}: coverage {cov}");
        assert!(s.map.free_cells() > 0);
        assert!(reachable_from_largest(&s) >= 1, "seed {seed}: a goal in the largest component");
        let big = largest_component(&s.map).unwrap().0;
        for &g in &s.goals {
            assert!(in_goal_range(g), "seed {seed}");
            if s.map.is_obstacle_at(g) {
                covered += 1;
            } else {
                assert!(s.map.has_clearance(g), "seed {seed}: goal {g:?}");
                if s.map.goal_component(g) != Some(big) {
                    sealed += 1;
                }
            }
        }
    }
    assert!(goal_counts[1..].iter().all(|&c| c > 20), "{goal_counts:?}");
    assert!(covered > 5 && sealed > 5, "covered {covered}, sealed {sealed}");
}

#[test]
fn rich_with_fixed_goal_count() {
    let mut rng = <rand::rngs::StdRng as rand::SeedableRng>::seed_from_u64(9);
    for n in 1..=4 {
        for _ in 0..10 {
            assert_eq!(generate::rich(&mut rng, n).goals.len(), n);
        }
    }
}
