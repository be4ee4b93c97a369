//! Maps of any size: the scale rule, scenario version 2, and planning on a map that
//! is a paper episode magnified, which must plan as well as the original.

use heatplan::evaluation::eval::{episode, run_scene, Suite};
use heatplan::io::scenario::{self, MaskSpec, Scenario};
use heatplan::learned::fields::{self, paper_size_scene};
use heatplan::learned::generate::Setting;
use heatplan::method::heat;
use heatplan::method::map::{Grid, Map, Scene, Starts};
use heatplan::params::{OnCollision, SamplerParams, Scale, LEVELS, LEVEL_N};

/// The scene magnified `k` times: every cell becomes k x k cells, goals and start points scale.
fn magnify(scene: &Scene, k: usize) -> Scene {
    let g = scene.map.grid();
    let big = Grid::new(g.width * k, g.height * k).unwrap();
    let obstacles = (0..big.cells())
        .map(|c| {
            let (x, y) = big.xy(c);
            scene.map.obstacles()[g.idx(x / k, y / k)]
        })
        .collect();
    let s = k as f32;
    let starts = match &scene.starts {
        Starts::Anywhere => Starts::Anywhere,
        Starts::Rect([x, y, w, h]) => Starts::Rect([x * s, y * s, w * s, h * s]),
        Starts::Points(p) => Starts::Points(p.iter().map(|q| [q[0] * s, q[1] * s]).collect()),
    };
    Scene {
        map: Map::with_grid(big, obstacles, scene.map.radius()).unwrap(),
        goals: scene.goals.iter().map(|q| [q[0] * s, q[1] * s]).collect(),
        starts,
    }
}

#[test]
fn the_levels_scale_with_the_longer_side() {
    assert_eq!(Scale::of(64, 64), Scale::PAPER);
    let s = Scale::of(128, 96);
    for (i, n) in LEVEL_N.iter().enumerate() {
        assert_eq!(s.level_n(i), 2 * n);
        assert_eq!(s.level_steps(i), 2 * (2 * n).pow(2), "heat time grows as s^2");
    }
    assert_eq!(s.px_per_unit(), 64.0);
    assert_eq!(s.success_radius_px(), 10.0);
    // Normalised units: the longer side spans [-1, 1] on every size.
    let g = Grid::new(128, 96).unwrap();
    assert_eq!(g.to_unit([0.0, 48.0]), [-1.0, 0.0]);
    assert_eq!(g.to_unit([128.0, 96.0]), [1.0, 0.75]);
    assert_eq!(g.to_px(g.to_unit([17.5, 3.25])), [17.5, 3.25]);
    assert!(Grid::new(15, 64).is_err() && Grid::new(64, 513).is_err());
}

#[test]
fn version_1_files_load_unchanged_and_write_back_as_version_1() {
    for entry in std::fs::read_dir("examples").unwrap() {
        let path = entry.unwrap().path();
        let loaded = scenario::load(&std::fs::read(&path).unwrap()).unwrap();
        assert_eq!(loaded.scene.map.grid(), Grid::PAPER, "{}", path.display());
        assert_eq!(loaded.scene.map.radius(), 1);
        let back = Scenario::from_scene("x", &loaded.scene, 10, 0);
        assert_eq!(back.version, None, "{}", path.display());
        assert_eq!(scenario::load(back.to_json().as_bytes()).unwrap().scene, loaded.scene);
    }
}

#[test]
fn version_2_round_trips_any_size_radius_and_png_mask() {
    let ep = episode(Suite::Paper(Setting::Uni), 5, 0);
    let mut scene = magnify(&ep.scene, 3);
    scene.map = scene.map.with_radius(2).unwrap();
    let sc = Scenario::from_scene("big", &scene, 100, 1);
    assert_eq!(sc.version, Some(2));
    assert!(matches!(sc.mask, Some(MaskSpec::Png(_))));
    let json = sc.to_json();
    assert!(json.len() < 8_000, "a 192 x 192 mask as a PNG stays small: {} bytes", json.len());
    let loaded = scenario::load(json.as_bytes()).unwrap();
    assert_eq!(loaded.scene, scene);

    // A 512 x 512 maze-like mask stays well under the file limit.
    let grid = Grid::new(512, 512).unwrap();
    let maze: Vec<bool> = (0..grid.cells()).map(|c| grid.xy(c).0.is_multiple_of(8) && grid.xy(c).1 % 64 != 5).collect();
    let big = Scene { map: Map::with_grid(grid, maze, 1).unwrap(), goals: vec![[4.5, 4.5]], starts: Starts::Anywhere };
    let json = Scenario::from_scene("maze", &big, 100, 0).to_json();
    assert!(json.len() < 20_000, "{} bytes", json.len());
    assert_eq!(scenario::load(json.as_bytes()).unwrap().scene.map, big.map);
}

#[test]
fn version_2_fields_are_checked_with_their_names() {
    let err = |json: &str| scenario::load(json.as_bytes()).unwrap_err().to_string();
    let base = r#""name": "t", "goals": [[20, 20]]"#;
    assert!(err(&format!(r#"{{{base}, "size": [128, 64]}}"#)).contains("size: [W, H] needs \"version\": 2"));
    assert!(err(&format!(r#"{{{base}, "size": 64, "radius": 2}}"#)).contains("radius: needs \"version\": 2"));
    assert!(err(&format!(r#"{{"version": 2, {base}, "size": [8, 64]}}"#)).contains("size: width 8 is outside 16..=512"));
    assert!(err(&format!(r#"{{"version": 2, {base}, "size": 64, "radius": 9}}"#)).contains("radius: must be at most 8"));
    assert!(err(&format!(r#"{{"version": 3, {base}, "size": 64}}"#)).contains("version: must be 1 or 2"));
    assert!(err(&format!(r#"{{"version": 2, {base}, "size": 64, "mask": {{"png": "@@@"}}}}"#)).contains("mask.png: not base64"));
    assert!(err(&format!(r#"{{"version": 2, {base}, "size": 64, "mask": {{"png": "aGVsbG8="}}}}"#)).contains("mask.png: not a PNG"));
    let png16 = heatplan::io::scenario::mask_png(Grid::new(16, 16).unwrap(), &[false; 256]);
    assert!(err(&format!(r#"{{"version": 2, {base}, "size": 64, "mask": {{"png": "{png16}"}}}}"#))
        .contains("the image is 16 x 16; the map is 64 x 64"));
    assert!(err(r#"{"version": 2, "name": "t", "goals": [[100, 20]], "size": [96, 64]}"#)
        .contains("goals[0]: x = 100 is outside the map (0..96)"));
    scenario::load(br#"{"version": 2, "name": "t", "goals": [[90, 20]], "size": [96, 64]}"#).unwrap();
}

#[test]
fn a_magnified_paper_episode_plans_as_well_as_the_original() {
    let params = SamplerParams::robust(OnCollision::Reject);
    for (k, e) in [(2usize, 0usize), (2, 1), (3, 2)] {
        let ep = episode(Suite::Paper(Setting::Multi), 11, e);
        let small = run_scene(&ep.scene, &fields::exact_field(&ep.scene), 100, params, ep.seed).unwrap();
        let scene = magnify(&ep.scene, k);
        let big = run_scene(&scene, &fields::exact_field(&scene), 100, params, ep.seed).unwrap();
        let (s, b) = (small.success_rate.unwrap(), big.success_rate.unwrap());
        assert!(b >= 0.97 && b >= s - 0.03, "x{k} episode {e}: {b} on the magnified map, {s} on the original");
        assert_eq!(big.stranded, small.stranded);
    }
}

#[test]
fn a_non_square_map_plans_and_its_heat_stays_out_of_insulators() {
    let grid = Grid::new(96, 40).unwrap();
    // A wall across the middle with a door near the bottom.
    let obstacles: Vec<bool> = (0..grid.cells()).map(|c| grid.xy(c).0 == 48 && grid.xy(c).1 < 28).collect();
    let scene =
        Scene { map: Map::with_grid(grid, obstacles, 1).unwrap(), goals: vec![[80.5, 10.5]], starts: Starts::Rect([6.0, 4.0, 20.0, 20.0]) };
    let h = heat::solve(&scene.map, &scene.goals);
    for i in 0..LEVELS {
        let raw = h.raw(i);
        assert!(raw.iter().zip(scene.map.insulators()).all(|(&u, &ins)| !ins || u == 0.0), "level {i}");
        let total: f32 = raw.iter().sum();
        assert!((total - 1.0).abs() < 1e-3, "level {i}: heat {total}");
    }
    let m = run_scene(&scene, &fields::exact_field(&scene), 100, SamplerParams::robust(OnCollision::Reject), 3).unwrap();
    assert!(m.success_rate.unwrap() >= 0.95, "{m:?}");
}

#[test]
fn the_network_sees_a_magnified_map_exactly_as_the_original() {
    let ep = episode(Suite::Paper(Setting::Uni), 2, 4);
    let big = magnify(&ep.scene, 2);
    let (small, r) = paper_size_scene(&big);
    assert_eq!(small.map, ep.scene.map, "2 x 2 any-obstacle pooling undoes the magnification");
    assert_eq!(r.factor, 2.0);
    assert_eq!(r.free_closed, 0.0);
    // A 1-cell corridor of a 128 map is closed at 64 and the report says so.
    let grid = Grid::new(128, 128).unwrap();
    let obstacles: Vec<bool> = (0..grid.cells()).map(|c| grid.xy(c).0.is_multiple_of(2)).collect();
    let s = Scene::new(Map::with_grid(grid, obstacles, 0).unwrap(), vec![[1.5, 64.5]]);
    assert_eq!(paper_size_scene(&s).1.free_closed, 1.0);
}

#[test]
fn radius_0_to_3_all_plan_the_magnified_maze() {
    let loaded = scenario::load(&std::fs::read("examples/maze.json").unwrap()).unwrap();
    let big = magnify(&loaded.scene, 2);
    for r in 0..=3 {
        let mut scene = big.clone();
        scene.map = scene.map.with_radius(r).unwrap();
        assert!(scene.unreachable_goals().is_empty(), "radius {r}");
        let m = run_scene(&scene, &fields::exact_field(&scene), 100, SamplerParams::robust(OnCollision::Reject), 9).unwrap();
        assert!(m.success_rate.unwrap() >= 0.95, "radius {r}: {m:?}");
    }
    // A larger robot keeps its centre further from the walls: the blocked cells (the collision
    // check) are the obstacles for r <= 1 and grow from r = 2; the insulators grow with every r.
    let count = |v: &[bool]| v.iter().filter(|&&b| b).count();
    let maps: Vec<_> = (0..=3).map(|r| big.map.with_radius(r).unwrap()).collect();
    assert_eq!(count(maps[0].blocked()), count(maps[1].blocked()));
    assert!(count(maps[1].blocked()) < count(maps[2].blocked()) && count(maps[2].blocked()) < count(maps[3].blocked()));
    assert!(maps.windows(2).all(|w| count(w[0].insulators()) < count(w[1].insulators())));
}
