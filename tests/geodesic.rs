//! The far field (`src/method/geodesic.rs`): the geodesic distance through the free space, the
//! far-field limit of the score where the heat is below the solver's resolution, and what it
//! does for planning on long routes.

#![allow(clippy::needless_range_loop)] // cells are addressed by index across several grids

use heatplan::evaluation::eval::planning_field;
use heatplan::learned::fields;
use heatplan::method::geodesic;
use heatplan::method::heat;
use heatplan::method::map::{dist, Grid, Map, Scene};
use heatplan::method::sampler::Sampler;
use heatplan::method::score::ScoreGrid;
use heatplan::params::{OnCollision, SamplerParams, LEVELS};

fn map_of(grid: Grid, blocked: impl Fn(usize, usize) -> bool) -> Map {
    let obstacle = (0..grid.cells()).map(|c| blocked(grid.xy(c).0, grid.xy(c).1)).collect();
    Map::with_grid(grid, obstacle, 1).unwrap()
}

/// A serpentine: horizontal walls from alternate sides, leaving a `gap`-cell opening at the
/// other end, every `pitch` rows.
fn serpentine(side: usize, pitch: usize, gap: usize) -> Map {
    let grid = Grid::new(side, side).unwrap();
    map_of(grid, |x, y| {
        let k = y / pitch;
        y % pitch == 0 && k > 0 && if k % 2 == 1 { x < side - gap } else { x >= gap }
    })
}

#[test]
fn distance_is_euclidean_in_open_space_within_the_chamfer_error() {
    let map = Map::empty();
    let goal = [32.5, 32.5];
    let d = geodesic::distance(&map, &[goal]);
    let grid = map.grid();
    let mut checked = 0;
    for c in 0..grid.cells() {
        if map.insulators()[c] {
            assert!(d[c].is_infinite());
            continue;
        }
        let p = grid.centre(c);
        let e = dist(p, goal);
        assert!(d[c] >= 0.985 * e - 1e-3 && d[c] <= 1.08 * e + 1e-3, "cell {:?}: {} against {e}", grid.xy(c), d[c]);
        checked += 1;
    }
    assert!(checked > 3000);
}

#[test]
fn distance_goes_around_walls_and_never_into_a_sealed_room() {
    // A wall across the map with a door at its right end, and a sealed room.
    let grid = Grid::PAPER;
    let map = map_of(grid, |x, y| {
        (y == 30 && x < 52) || ((x == 8 || x == 20) && (40..=52).contains(&y)) || ((y == 40 || y == 52) && (8..=20).contains(&x))
    });
    let goal = [10.5, 10.5];
    let d = geodesic::distance(&map, &[goal]);
    // Just below the wall, 22 px from the goal in a straight line: the route goes through the door.
    let below = d[grid.idx(10, 33)];
    assert!(below > 2.0 * 45.0 && below.is_finite(), "{below}");
    for y in 42..51 {
        for x in 10..19 {
            assert!(d[grid.idx(x, y)].is_infinite(), "the sealed room at ({x}, {y}) has a distance");
        }
    }
    // A goal in an obstacle is no source.
    assert!(geodesic::distance(&map, &[[10.5, 30.5]]).iter().all(|v| v.is_infinite()));
}

/// The cells of level `i` where the smoothed heat is unresolved and a goal is reached.
fn unresolved(map: &Map, d: &[f32], h: &heat::HeatLevels, i: usize) -> Vec<usize> {
    let (u, floor) = (h.smoothed(i), geodesic::unresolved_below(h.smoothed(i)));
    (0..u.len()).filter(|&c| d[c].is_finite() && !map.insulators()[c] && u[c] < floor).collect()
}

#[test]
fn the_far_field_leads_along_a_serpentine_where_the_heat_is_unresolved() {
    let map = serpentine(256, 24, 8);
    let goal = [128.5, 250.5];
    let scene = Scene::new(map.clone(), vec![goal]);
    let h = heat::solve(&map, &scene.goals);
    let solved = heatplan::method::score::score_fields(&map, &h);
    let field = fields::exact_field(&scene);
    let d = geodesic::distance(&map, &scene.goals);
    let grid = map.grid();
    for i in [0, 4, LEVELS - 1] {
        let cells = unresolved(&map, &d, &h, i);
        if i == 0 {
            assert!(cells.len() > grid.cells() / 2, "level 0 should be unresolved on most of the serpentine");
        }
        // Each unresolved cell's far-field score has the magnitude d / sigma^2 and a 1 px step
        // along it brings the particle closer to the goal along the route.
        let sigma = grid.scale().sigma_px(i);
        let mut downhill = 0;
        for &c in &cells {
            let s = field.level(i)[c];
            let m = (s[0] * s[0] + s[1] * s[1]).sqrt();
            assert!((m - d[c] / (sigma * sigma)).abs() <= 1e-3 * m.max(1e-6), "level {i} cell {:?}: |score| {m}", grid.xy(c));
            let p = grid.centre(c);
            let q = [p[0] + 1.5 * s[0] / m, p[1] + 1.5 * s[1] / m];
            let dq = grid.cell_of(q).map_or(f32::INFINITY, |(x, y)| d[grid.idx(x, y)]);
            if dq < d[c] || dq.is_infinite() {
                // Downhill, or into the insulating rim, where the wall push takes over.
                downhill += 1;
            }
        }
        assert!(
            downhill as f64 >= 0.99 * cells.len() as f64,
            "level {i}: {downhill} of {} cells lead downhill or into the rim",
            cells.len()
        );
        // Where the heat is resolved the field is the solved score, unchanged.
        let (u, floor) = (h.smoothed(i), geodesic::unresolved_below(h.smoothed(i)));
        for c in 0..grid.cells() {
            if u[c] >= floor {
                assert_eq!(field.level(i)[c], solved.level(i)[c]);
            }
        }
    }
}

#[test]
fn the_far_field_gives_a_sealed_room_nothing() {
    let grid = Grid::new(128, 128).unwrap();
    let map = map_of(grid, |x, y| ((x == 70 || x == 110) && (70..=110).contains(&y)) || ((y == 70 || y == 110) && (70..=110).contains(&x)));
    let scene = Scene::new(map.clone(), vec![[20.5, 20.5]]);
    let field = fields::exact_field(&scene);
    for i in 0..LEVELS {
        for y in 72..109 {
            for x in 72..109 {
                assert_eq!(field.level(i)[grid.idx(x, y)], [0.0, 0.0], "level {i} ({x}, {y})");
            }
        }
    }
}

/// Plan `particles` from the scene's starts with the robust recipe (the sampler scales its
/// iterations to the map) and return the success rate.
fn success(scene: &Scene, field: &ScoreGrid, particles: usize) -> f64 {
    let params = SamplerParams::robust(OnCollision::Reject);
    let field = planning_field(field, scene, &params);
    let mut sampler = Sampler::new(scene, particles, params, 0).unwrap();
    sampler.run(field.as_ref(), &scene.map);
    heatplan::method::metrics::evaluate(scene, &sampler).success_rate.unwrap()
}

#[test]
fn the_far_field_plans_the_long_routes_of_a_512_maze() {
    // The Moving AI maze with 8 px corridors at its own size: its routes are several times the
    // widest level's std (680 px), so without the far field particles wander where the heat
    // is unresolved.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/maps/maze512-8-0.map");
    let bytes = std::fs::read(path).unwrap();
    let opts = heatplan::io::import::ScenarioOptions { size: Some(heatplan::io::import::Target::Longest(512)), ..Default::default() };
    let (scenario, _) = heatplan::io::import::import_files(&[("maze512-8-0.map", bytes)], &opts).unwrap();
    let (scene, _) = scenario.to_scene().unwrap();
    let with = success(&scene, &fields::exact_field(&scene), 100);
    let without = success(&scene, &fields::solved_field(&scene), 100);
    println!("maze512-8-0 at 512: {:.1}% with the far field, {:.1}% without", 100.0 * with, 100.0 * without);
    assert!(with >= 0.99, "{with}");
    assert!(without <= 0.9, "{without}");
}

#[test]
fn the_distance_from_source_cells_is_the_distance_from_the_goals() {
    let map = serpentine(64, 12, 6);
    let grid = map.grid();
    let goals = [[5.5, 5.5], [58.5, 58.5]];
    let cells: Vec<usize> = goals.iter().map(|g| grid.cell_of(*g).map(|(x, y)| grid.idx(x, y)).unwrap()).collect();
    assert_eq!(geodesic::distance_from(grid, map.insulators(), &cells), geodesic::distance(&map, &goals));
    // A source in an insulator is none.
    let wall = grid.idx(20, 12);
    assert!(map.insulators()[wall]);
    assert!(geodesic::distance_from(grid, map.insulators(), &[wall]).iter().all(|v| v.is_infinite()));
}

#[test]
fn the_far_field_by_route_replaces_the_score_beyond_its_reach_and_nowhere_else() {
    // A serpentine and a sealed room; the goal at the serpentine's far end.
    let grid = Grid::PAPER;
    let map = map_of(grid, |x, y| {
        let k = y / 12;
        let serp = y % 12 == 0 && k > 0 && x < 40 && (if k % 2 == 1 { x < 34 } else { x >= 6 });
        serp || ((x == 44 || x == 60) && (20..=36).contains(&y)) || ((y == 20 || y == 36) && (44..=60).contains(&x))
    });
    let goal = grid.idx(5, 58);
    let d = geodesic::distance_from(grid, map.insulators(), &[goal]);
    let mark = [7.0f32, -7.0];
    let mut field = ScoreGrid::zeros(grid);
    for i in 0..LEVELS {
        field.level_mut(i).fill(mark);
    }
    let k = 3.0;
    let set = geodesic::far_field_by_route(map.insulators(), &[goal], k, &mut field);
    assert!(set > 1000, "{set} cells set");
    let mut far = 0;
    for i in 0..LEVELS {
        let sigma = grid.scale().sigma_px(i);
        for c in 0..grid.cells() {
            let v = field.level(i)[c];
            if d[c].is_finite() && d[c] > k * sigma {
                // The far-field limit: (d / sigma^2) along the descent of d.
                let g = geodesic::descent(grid, &d, c);
                let want = [d[c] / (sigma * sigma) * g[0], d[c] / (sigma * sigma) * g[1]];
                assert!((v[0] - want[0]).abs() < 1e-5 && (v[1] - want[1]).abs() < 1e-5, "level {i} cell {:?}", grid.xy(c));
                far += 1;
            } else {
                assert_eq!(v, mark, "level {i} cell {:?} (d {})", grid.xy(c), d[c]);
            }
        }
    }
    assert_eq!(far, set);
    // The sealed room keeps the field's own score on every level; the narrowest level is set
    // all along the serpentine's far corridors, the widest nowhere on a 64 x 64 map.
    assert!((0..LEVELS).all(|i| field.level(i)[grid.idx(52, 28)] == mark));
    assert_ne!(field.level(0)[grid.idx(20, 6)], mark);
    assert!(field.level(LEVELS - 1).iter().all(|&v| v == mark));
}
