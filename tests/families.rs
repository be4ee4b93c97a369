//! The map families beyond the paper's: every family gives valid, seeded, deterministic scenes
//! with what its name promises.

use heatplan::evaluation::eval::{episode, Suite};
use heatplan::learned::families::{self, Family};
use heatplan::learned::generate::largest_component;

#[test]
fn every_family_is_deterministic_and_has_a_reachable_goal() {
    for f in Family::all() {
        for seed in 0..20u64 {
            let a = families::episode(seed, f);
            assert_eq!(a, families::episode(seed, f), "{} seed {seed} is not deterministic", f.name());
            assert!((1..=4).contains(&a.goals.len()), "{}: {} goals", f.name(), a.goals.len());
            let (big, _) = largest_component(&a.map).unwrap();
            assert!(a.goal_components().contains(&Some(big)), "{} seed {seed}: no goal in the largest free component", f.name());
            assert!(
                a.goals.iter().all(|&g| a.map.has_clearance(g) || a.map.goal_component(g).is_none()),
                "{}: goal too close to a wall",
                f.name()
            );
        }
    }
}

#[test]
fn family_names_round_trip_and_reach_the_eval_suites() {
    for (f, name) in Family::NAMED {
        assert_eq!(Family::parse(name), Some(f));
        assert_eq!(f.name(), name);
        assert_eq!(name.parse::<Suite>().unwrap(), Suite::Family(f));
        assert_eq!(episode(Suite::Family(f), 2023, 0).scene, episode(Suite::Family(f), 2023, 0).scene);
    }
    assert!("labyrinth".parse::<Suite>().unwrap_err().contains("maze-loops"));
}

#[test]
fn a_perfect_maze_is_one_free_component_and_the_sealed_family_seals_a_goal() {
    for seed in 0..20u64 {
        let m = families::episode(seed, Family::Maze);
        // Every corridor cell of a perfect maze is connected to every other: one component.
        assert_eq!(m.map.n_components(), 1, "maze seed {seed} has {} components", m.map.n_components());
        let s = families::episode(seed, Family::Sealed);
        let (big, _) = largest_component(&s.map).unwrap();
        let comps = s.goal_components();
        assert!(comps.iter().any(|c| c.is_some() && *c != Some(big)), "sealed seed {seed}: no goal in a closed room");
        assert!(comps.contains(&Some(big)), "sealed seed {seed}: no reachable goal");
    }
}

#[test]
fn the_exact_field_plans_the_winding_families() {
    use heatplan::params::{OnCollision, SamplerParams};
    for f in [Family::Serpentine, Family::Maze, Family::Rooms] {
        let ep = episode(Suite::Family(f), 7, 1);
        let field = heatplan::learned::fields::exact_field(&ep.scene);
        let m = heatplan::evaluation::eval::run_scene(&ep.scene, &field, 60, SamplerParams::robust(OnCollision::Reject), ep.seed).unwrap();
        assert!(m.success_rate.unwrap() > 0.8, "{}: exact field success {:?}", f.name(), m.success_rate);
        assert_eq!(m.collision_rate, 0.0, "{}: reject rule let a particle into a wall", f.name());
    }
}

#[test]
fn the_edge_family_puts_its_first_goal_near_the_frame_and_training_never_draws_it() {
    use heatplan::learned::generate::{GOAL_MAX, GOAL_MIN};
    for seed in 0..20u64 {
        let s = families::episode(seed, Family::Edge);
        let edge = |g: [f32; 2]| g[0].min(g[1]).min(64.0 - g[0]).min(64.0 - g[1]);
        // Some goal lies where no other setting puts one: nearer the edge than 6.4 px, but 3.5 px
        // or more from it, and reachable.
        let near: Vec<_> = s.goals.iter().filter(|&&g| edge(g) < GOAL_MIN).collect();
        assert!(!near.is_empty() && near.iter().all(|&&g| edge(g) >= 3.5), "edge seed {seed}: goals {:?}", s.goals);
        assert!(near.iter().any(|&&g| s.map.goal_component(g) == largest_component(&s.map).map(|b| b.0)));
        // The other families keep the paper's goal range.
        for f in Family::TRAINED {
            let t = families::episode(seed, f);
            assert!(t.goals.iter().all(|g| g.iter().all(|&v| (GOAL_MIN..=GOAL_MAX).contains(&v))), "{} seed {seed}", f.name());
        }
    }
    assert!(!Family::TRAINED.contains(&Family::Edge) && Family::all().any(|f| f == Family::Edge));
}

/// The distance between the two nearest goals of a scene (infinite with one goal).
fn nearest_goals(goals: &[[f32; 2]]) -> f32 {
    let mut d = f32::INFINITY;
    for (i, a) in goals.iter().enumerate() {
        for b in &goals[i + 1..] {
            d = d.min(heatplan::method::map::dist(*a, *b));
        }
    }
    d
}

#[test]
fn the_exact_fields_misses_on_the_corridors_are_goals_too_close_to_tell_apart() {
    // The benchmark's corridor episodes (seed 2023, as `heatplan eval --settings corridor`): the
    // family with the exact field's worst episode (corridor-096, 55%). Every episode whose goals
    // are at least GOALS_MERGE_PX apart plans 95% or more (measured: 98% at worst); the worst one
    // has two goals 11.5 px apart, and its scenario warns of them.
    use heatplan::params::{OnCollision, SamplerParams, GOALS_MERGE_PX};
    let params = SamplerParams::robust(OnCollision::Reject);
    for e in 0..100 {
        let ep = episode(Suite::Family(Family::Corridor), 2023, e);
        let field = heatplan::learned::fields::exact_field(&ep.scene);
        let rate = heatplan::evaluation::eval::run_scene(&ep.scene, &field, 100, params, ep.seed).unwrap().success_rate.unwrap();
        let d = nearest_goals(&ep.scene.goals);
        if d >= GOALS_MERGE_PX {
            assert!(rate >= 0.95, "{}: goals {d:.1} px apart, exact field {rate}", ep.name);
        }
        if e == 96 {
            assert!(d < GOALS_MERGE_PX && rate < 0.7, "{}: goals {d:.1} px apart, exact field {rate}", ep.name);
            let warnings = heatplan::io::scenario::goal_warnings(&ep.scene);
            assert!(warnings.iter().any(|w| w.contains("px apart")), "{warnings:?}");
        }
    }
}
