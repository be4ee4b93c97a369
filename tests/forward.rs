//! The forward process: particles random-walking out of the goals reproduce the solver's heat.

use heatplan::learned::generate::{self, Setting};
use heatplan::method::forward::Forward;
use heatplan::method::heat;
use heatplan::params::level_steps;

#[test]
fn the_walk_histogram_is_the_heat_of_the_level() {
    let scene = generate::episode(3, Setting::Multi);
    let h = heat::solve(&scene.map, &scene.goals);
    let mut f = Forward::new(&scene.map, &scene.goals, 1_000_000, 1, true).unwrap();
    f.advance(level_steps(1));
    let hist = f.histogram();
    let l1: f32 = hist.iter().zip(h.raw(1)).map(|(a, b)| (a - b).abs()).sum();
    // sampling noise alone gives an L1 distance of about 0.02 at a million particles
    assert!(l1 < 0.04, "L1 distance {l1}");
    // no particle ever stands in an insulator
    for (c, &v) in hist.iter().enumerate() {
        if scene.map.insulators()[c] {
            assert_eq!(v, 0.0);
        }
    }
}

#[test]
fn goals_in_insulators_release_nothing() {
    let mut scene = generate::episode(4, Setting::Uni);
    let covered = (0..heatplan::params::CELLS).find(|&c| scene.map.obstacles()[c]).unwrap();
    scene.goals = vec![[(covered % 64) as f32 + 0.5, (covered / 64) as f32 + 0.5]];
    assert!(Forward::new(&scene.map, &scene.goals, 10, 0, true).unwrap_err().contains("no goal"));
}
