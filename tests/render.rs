//! The renderer: determinism, exact black obstacles, no dark background, a marker on each goal,
//! planar input, speed.

use heatplan::learned::generate::{self, Setting};
use heatplan::learned::render::{background, input_planes, render, MIN_BACKGROUND_SUM};
use heatplan::method::map::{Map, Scene};
use heatplan::params::{CELLS, SIZE};

fn scenes() -> Vec<Scene> {
    let mut out: Vec<Scene> = (0..20).map(|s| generate::episode(s, Setting::ALL[s as usize % 3])).collect();
    out.extend((0..20).map(generate::rich_episode));
    out
}

fn near_goal(scene: &Scene, x: usize, y: usize, r: f32) -> bool {
    scene.goals.iter().any(|g| (x as f32 + 0.5 - g[0]).abs() <= r && (y as f32 + 0.5 - g[1]).abs() <= r)
}

#[test]
fn deterministic_for_a_seed() {
    let s = generate::episode(3, Setting::Multi);
    assert_eq!(render(&s, 11), render(&s, 11));
    assert_ne!(render(&s, 11), render(&s, 12));
    assert_eq!(background(5), background(5));
    assert_eq!(render(&s, 11).dimensions(), (SIZE as u32, SIZE as u32));
}

#[test]
fn obstacles_exactly_black_and_nothing_else_dark() {
    for (k, scene) in scenes().iter().enumerate() {
        let img = render(scene, k as u64);
        for y in 0..SIZE {
            for x in 0..SIZE {
                let p = img.get_pixel(x as u32, y as u32).0;
                let sum: u32 = p.iter().map(|&v| v as u32).sum();
                if near_goal(scene, x, y, 8.0) {
                    continue; // the marker is drawn over everything
                }
                if scene.map.obstacles()[y * SIZE + x] {
                    assert_eq!(p, [0, 0, 0], "scene {k}: obstacle cell ({x}, {y}) must be black");
                } else {
                    assert!(sum >= 30, "scene {k}: free cell ({x}, {y}) is black-ish: {p:?}");
                }
            }
        }
    }
}

#[test]
fn background_is_never_dark() {
    for seed in 0..200 {
        let img = background(seed);
        let min = img.pixels().map(|p| p.0.iter().map(|&v| v as f32).sum::<f32>()).fold(f32::MAX, f32::min);
        assert!(min >= MIN_BACKGROUND_SUM - 1.0, "seed {seed}: darkest background pixel sum {min}");
    }
}

fn reddish(p: [u8; 3]) -> bool {
    p[0] > 140 && (p[1] as i32) < p[0] as i32 - 90 && (p[2] as i32) < p[0] as i32 - 90
}

#[test]
fn marker_near_each_goal_and_only_there() {
    for (k, scene) in scenes().iter().enumerate() {
        let img = render(scene, 100 + k as u64);
        for g in &scene.goals {
            let red = (0..SIZE * SIZE)
                .filter(|&c| {
                    let (x, y) = (c % SIZE, c / SIZE);
                    (x as f32 + 0.5 - g[0]).abs() <= 6.0
                        && (y as f32 + 0.5 - g[1]).abs() <= 6.0
                        && reddish(img.get_pixel(x as u32, y as u32).0)
                })
                .count();
            assert!(red >= 25, "scene {k}: only {red} reddish pixels at goal {g:?}");
        }
        // Far from goals no pixel looks like the apple.
        for y in 0..SIZE {
            for x in 0..SIZE {
                if !near_goal(scene, x, y, 8.0) {
                    let p = img.get_pixel(x as u32, y as u32).0;
                    assert!(!reddish(p), "scene {k}: apple-red pixel {p:?} at ({x}, {y}) far from goals");
                }
            }
        }
    }
}

#[test]
fn goal_inside_obstacle_is_still_drawn() {
    let mut obstacle = vec![false; CELLS];
    for y in 10..40 {
        for x in 10..40 {
            obstacle[y * SIZE + x] = true;
        }
    }
    let scene = Scene::new(Map::new(obstacle), vec![[25.0, 25.0]]);
    let img = render(&scene, 0);
    assert!(reddish(img.get_pixel(25, 25).0) || reddish(img.get_pixel(24, 26).0));
    assert_eq!(img.get_pixel(12, 12).0, [0, 0, 0]);
}

#[test]
fn planes_are_planar_and_in_unit_range() {
    let scene = generate::episode(1, Setting::Uni);
    let img = render(&scene, 4);
    let planes = input_planes(&img);
    assert_eq!(planes.len(), 3 * CELLS);
    assert!(planes.iter().all(|v| (0.0..=1.0).contains(v)));
    let (x, y) = (17u32, 42u32);
    let p = img.get_pixel(x, y).0;
    let i = (y as usize) * SIZE + x as usize;
    for c in 0..3 {
        assert_eq!(planes[c * CELLS + i], p[c] as f32 / 255.0);
    }
}

#[test]
fn fast_enough() {
    let scenes = scenes();
    let n = 400;
    let t = std::time::Instant::now();
    for k in 0..n {
        std::hint::black_box(render(&scenes[k % scenes.len()], k as u64));
    }
    let per = t.elapsed().as_secs_f64() * 1e3 / n as f64;
    println!("render: {per:.3} ms per image");
    assert!(per < 5.0, "render takes {per:.3} ms per image");
}

/// `cargo test --test render -- --ignored` writes /tmp/heatplan-render.png: rendered maps of
/// every kind, 6x upscaled, in a grid.
#[test]
#[ignore]
fn write_preview() {
    let scale = 6u32;
    let scenes = scenes();
    let cols = 5u32;
    let rows = 4u32;
    let side = SIZE as u32 * scale + 4;
    let mut sheet = image::RgbImage::from_pixel(cols * side, rows * side, image::Rgb([255, 255, 255]));
    for (k, scene) in scenes.iter().step_by(2).take((cols * rows) as usize).enumerate() {
        let img = render(scene, k as u64 * 7 + 1);
        let (ox, oy) = ((k as u32 % cols) * side + 2, (k as u32 / cols) * side + 2);
        for (x, y, p) in img.enumerate_pixels() {
            for dy in 0..scale {
                for dx in 0..scale {
                    sheet.put_pixel(ox + x * scale + dx, oy + y * scale + dy, *p);
                }
            }
        }
    }
    sheet.save("/tmp/heatplan-render.png").unwrap();
}

/// `cargo test --test render -- --ignored` also writes /tmp/heatplan-examples.png: every
/// scenario of examples/, rendered with its seed, 6x upscaled, in file-name order.
#[test]
#[ignore]
fn write_examples_preview() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let mut paths: Vec<_> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|e| e == "json")).collect();
    paths.sort();
    let scale = 6u32;
    let side = SIZE as u32 * scale + 4;
    let mut sheet = image::RgbImage::from_pixel(4 * side, paths.len().div_ceil(4) as u32 * side, image::Rgb([255; 3]));
    for (k, path) in paths.iter().enumerate() {
        let sc = heatplan::io::scenario::parse(&std::fs::read_to_string(path).unwrap()).unwrap();
        let (scene, _) = sc.to_scene().unwrap();
        let img = render(&scene, sc.seed());
        let (ox, oy) = ((k as u32 % 4) * side + 2, (k as u32 / 4) * side + 2);
        for (x, y, p) in img.enumerate_pixels() {
            for d in 0..scale * scale {
                sheet.put_pixel(ox + x * scale + d % scale, oy + y * scale + d / scale, *p);
            }
        }
    }
    sheet.save("/tmp/heatplan-examples.png").unwrap();
}

#[test]
fn under_walls_the_obstacles_stay_black_and_the_rest_is_the_same_image() {
    use heatplan::learned::render::{render_with, GoalLayer};
    let mut differ = 0;
    for (k, scene) in scenes().iter().enumerate() {
        let top = render(scene, k as u64);
        let under = render_with(scene, k as u64, GoalLayer::UnderWalls);
        assert_eq!(render_with(scene, k as u64, GoalLayer::OnTop), top);
        let mut changed = 0;
        for c in 0..CELLS {
            let (x, y) = ((c % SIZE) as u32, (c / SIZE) as u32);
            if scene.map.obstacles()[c] {
                assert_eq!(under.get_pixel(x, y).0, [0, 0, 0], "scene {k}: obstacle cell ({x}, {y}) under the marker");
                changed += (top.get_pixel(x, y) != under.get_pixel(x, y)) as usize;
            } else {
                assert_eq!(top.get_pixel(x, y), under.get_pixel(x, y), "scene {k}: free cell ({x}, {y})");
            }
        }
        // Where a marker covers an obstacle the layers differ; elsewhere they cannot.
        let covered = (0..CELLS)
            .any(|c| scene.map.obstacles()[c] && near_goal(scene, c % SIZE, c / SIZE, heatplan::learned::render::MARKER_RADIUS + 0.5));
        if !covered {
            assert_eq!(changed, 0, "scene {k}");
        }
        differ += (changed > 0) as usize;
    }
    assert!(differ > 0, "no scene has a marker over an obstacle: the test shows nothing");
    // A goal inside an obstacle is hidden under walls (it releases no heat).
    let mut obstacle = vec![false; CELLS];
    for y in 10..40 {
        for x in 10..40 {
            obstacle[y * SIZE + x] = true;
        }
    }
    let scene = Scene::new(Map::new(obstacle), vec![[25.0, 25.0]]);
    let img = render_with(&scene, 0, GoalLayer::UnderWalls);
    assert_eq!(img.get_pixel(25, 25).0, [0, 0, 0]);
    assert!("under-walls".parse::<GoalLayer>() == Ok(GoalLayer::UnderWalls) && "over".parse::<GoalLayer>().is_err());
}
