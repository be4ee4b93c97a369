//! The map families beyond the paper's: every family gives valid, seeded, deterministic scenes
//! with what its name promises.

use heatplan::eval::{episode, Suite};
use heatplan::families::{self, Family};
use heatplan::generate::largest_component;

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
        let field = heatplan::fields::exact_field(&ep.scene);
        let m = heatplan::eval::run_scene(&ep.scene, &field, 60, SamplerParams::robust(OnCollision::Reject), ep.seed).unwrap();
        assert!(m.success_rate.unwrap() > 0.8, "{}: exact field success {:?}", f.name(), m.success_rate);
        assert_eq!(m.collision_rate, 0.0, "{}: reject rule let a particle into a wall", f.name());
    }
}

#[test]
fn the_edge_family_puts_its_first_goal_near_the_frame_and_training_never_draws_it() {
    use heatplan::generate::{GOAL_MAX, GOAL_MIN};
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
            d = d.min(heatplan::map::dist(*a, *b));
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
        let field = heatplan::fields::exact_field(&ep.scene);
        let rate = heatplan::eval::run_scene(&ep.scene, &field, 100, params, ep.seed).unwrap().success_rate.unwrap();
        let d = nearest_goals(&ep.scene.goals);
        if d >= GOALS_MERGE_PX {
            assert!(rate >= 0.95, "{}: goals {d:.1} px apart, exact field {rate}", ep.name);
        }
        if e == 96 {
            assert!(d < GOALS_MERGE_PX && rate < 0.7, "{}: goals {d:.1} px apart, exact field {rate}", ep.name);
            let warnings = heatplan::scenario::goal_warnings(&ep.scene);
            assert!(warnings.iter().any(|w| w.contains("px apart")), "{warnings:?}");
        }
    }
}

#[test]
fn the_learned_fields_misses_on_the_rooms_are_its_narrow_levels() {
    // The shipped network's worst rooms episodes (seed 2023, as `heatplan eval --field learned
    // --settings rooms`): rooms-067 and -013 plan 72 and 89%, the rest 98% or more (a network
    // trained with the goal markers drawn over the walls planned rooms-067, -024 and -003 33, 51
    // and 54%). Each is a miss of the
    // network alone, and with the three narrowest levels from the exact field (all of the score,
    // or only its direction at the learned magnitude) each plans 95% or more.
    use heatplan::fields::{splice_exact, Splice};
    use heatplan::params::{OnCollision, SamplerParams};
    let params = SamplerParams::robust(OnCollision::Reject);
    // The U-net alone: the far-field head leaves these episodes' misses, which lie
    // near the goals, where its fields are the network's own.
    let model = heatplan::model::LearnedField::pretrained().unwrap().without_far_head();
    let rate = |ep: &heatplan::eval::Episode, field: &heatplan::score::ScoreGrid| {
        heatplan::eval::run_scene(&ep.scene, field, 100, params, ep.seed).unwrap().success_rate.unwrap()
    };
    for e in [67, 13] {
        let ep = episode(Suite::Family(Family::Rooms), 2023, e);
        let learned = heatplan::fields::learned(&model, &ep.scene, ep.seed).field;
        let exact = heatplan::fields::exact_field(&ep.scene);
        let alone = rate(&ep, &learned);
        // If the network now plans it, the claim has to be made again on its new worst episodes.
        assert!(alone < 0.9, "{}: the network alone plans {alone}: not one of its misses", ep.name);
        for what in [Splice::Score, Splice::Direction] {
            let spliced = rate(&ep, &splice_exact(&learned, &exact, &[0, 1, 2], what));
            println!("{}: learned {alone}, with the exact levels 0-2 ({what:?}) {spliced}", ep.name);
            assert!(spliced >= 0.95, "{}: learned {alone}, with the exact levels 0-2 ({what:?}) {spliced}", ep.name);
        }
    }
}

#[test]
fn splicing_takes_the_chosen_levels_and_nothing_else() {
    use heatplan::fields::{splice_exact, Splice};
    use heatplan::params::LEVELS;
    let ep = episode(Suite::Family(Family::Maze), 2023, 0);
    let exact = heatplan::fields::exact_field(&ep.scene);
    let other = heatplan::fields::gaussian_field(&ep.scene);
    let whole = splice_exact(&other, &exact, &[1, 4, 99], Splice::Score);
    let dir = splice_exact(&other, &exact, &[1], Splice::Direction);
    for l in 0..LEVELS {
        let want = if l == 1 || l == 4 { exact.level(l) } else { other.level(l) };
        assert_eq!(whole.level(l), want, "level {l}");
        if l != 1 {
            assert_eq!(dir.level(l), other.level(l), "level {l}");
        }
    }
    for ((d, e), o) in dir.level(1).iter().zip(exact.level(1)).zip(other.level(1)) {
        let (nd, ne, no) = (d[0].hypot(d[1]), e[0].hypot(e[1]), o[0].hypot(o[1]));
        if ne > 0.0 {
            assert!((nd - no).abs() <= 1e-5 * no.max(1.0), "magnitude {nd} against {no}");
            assert!(no == 0.0 || (d[0] * e[0] + d[1] * e[1]) >= 0.9999 * nd * ne, "direction {d:?} against {e:?}");
        } else {
            assert_eq!(d, o);
        }
    }
}
