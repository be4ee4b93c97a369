//! `heatplan import` end to end (the built binary, as `tests/cli.rs` runs it) and the scenarios
//! it writes: bad files and bad options exit 2 with a message naming the file or the option and
//! write nothing; the sample maps of `tests/data/maps/` import at 128 and 256 cells and plan
//! with the exact field; a radius-2 robot cannot pass a door that a radius-1 robot passes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use heatplan::io::import::{self, Occupancy, ScenarioOptions};
use heatplan::learned::fields::{self, FieldKind};
use heatplan::method::map::{dist, Scene};
use heatplan::method::sampler::Sampler;
use heatplan::params::{OnCollision, SamplerParams, LEVELS};

mod common;
use common::png_header;

fn heatplan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_heatplan")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().expect("run heatplan")
}

fn maps() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/maps")
}

/// A fresh scratch folder for this test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("heatplan-import-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn stderr(r: &Output) -> String {
    String::from_utf8_lossy(&r.stderr).into_owned()
}

/// `heatplan import` must fail with status 2, say `want` on stderr and write no `out`.
fn refused(args: &[&str], out: &Path, want: &str) {
    let mut all = vec!["import"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", s(out)]);
    let r = heatplan(&all);
    assert_eq!(r.status.code(), Some(2), "{all:?}: {}", stderr(&r));
    assert!(stderr(&r).contains(want), "{all:?}: stderr {:?} does not say {want:?}", stderr(&r));
    assert!(!out.exists(), "{all:?} wrote {}", out.display());
}

#[test]
fn bad_files_exit_2_with_their_message_and_write_nothing() {
    let dir = scratch("bad-files");
    let out = dir.join("out.json");
    let pgm = dir.join("wrong.pgm");
    std::fs::write(&pgm, b"P5\n12 abc\n255\n\0\0\0").unwrap();
    refused(&[s(&pgm)], &out, &format!("{}: not a PGM/PNG/JPEG image", pgm.display()));
    let nowhere = maps().join("ros-small-warehouse/map_rotated.yaml");
    refused(&[s(&nowhere)], &out, &format!("{}: field \"image\": points to \"map_rotated.png\", which does not exist", nowhere.display()));
    let huge = dir.join("huge.png");
    std::fs::write(&huge, png_header(10_000, 10_000, false)).unwrap();
    refused(&[s(&huge)], &out, &format!("{}: 10000 x 10000 px is too large to import", huge.display()));
    let short = dir.join("short.map");
    let mut text = String::from("type octile\nheight 4\nwidth 64\nmap\n");
    for r in 0..4 {
        text.push_str(&".".repeat(if r == 2 { 60 } else { 64 }));
        text.push('\n');
    }
    std::fs::write(&short, text).unwrap();
    refused(&[s(&short)], &out, &format!("{} line 7: row has 60 characters, the header says width 64", short.display()));
    refused(&[s(&dir.join("missing.map"))], &out, &format!("{}: cannot read", dir.join("missing.map").display()));
}

#[test]
fn bad_options_exit_2_naming_the_option() {
    let dir = scratch("bad-options");
    let out = dir.join("out.json");
    let den = maps().join("den101d.map");
    let ros = maps().join("ros-small-warehouse/map.yaml");
    let cases: Vec<(Vec<&str>, String)> = vec![
        (vec![s(&den), "--threshold", "0.3"], format!("--threshold: applies to plain images only; {} is a Moving AI .map", den.display())),
        (vec![s(&ros), "--negate"], format!("--negate: applies to plain images only; {} is a ROS map", ros.display())),
        (vec![s(&ros), "--threshold", "0.3", "--size", "64"], "--threshold: applies to plain images only".into()),
        (vec![s(&den), "--size", "8"], "--size: the map would be 8 x 4 cells; each side must be in 16..=512".into()),
        (vec![s(&den), "--size", "600x40"], "--size: the map would be 600 x 40 cells".into()),
        (vec![s(&den), "--size", "big"], "--size".into()),
        (vec![s(&den), "--cell-m", "0.1"], "--cell-m: the map has no cell size in metres".into()),
        (vec![s(&den), "--crop", "60,0,20,20"], "--crop: 60,0,20,20 reaches past the map, which is 73 x 41".into()),
        (vec![s(&den), "--crop", "1,2,3"], "--crop".into()),
        (vec![s(&den), "--goal", "500,3"], "--goal: 500,3 is outside the map, which is 73 x 41 cells".into()),
        (vec![s(&den), "--radius", "9"], "--radius: must be at most 8 cells, got 9".into()),
        (vec![s(&den), "--particles", "0"], "--particles: must be in 1..=100000, got 0".into()),
        (vec![s(&den), "--pool", "max"], "--pool".into()),
        (vec![s(&den), "--format", "ros"], format!("{}: not a YAML file", den.display())),
        (vec![s(&den), "--radius", "8"], format!("{}: at 73 x 41 cells with radius 8 the map has no free cell", den.display())),
    ];
    for (args, want) in cases {
        refused(&args, &out, &want);
    }
}

#[test]
fn import_prints_its_report_and_writes_a_version_2_scenario() {
    let dir = scratch("report");
    let out = dir.join("wh.json");
    let ros = maps().join("ros-small-warehouse/map.yaml");
    let r = heatplan(&["import", s(&ros), "--size", "128", "--out", s(&out), "--seed", "3", "--json"]);
    assert!(r.status.success(), "{}", stderr(&r));
    let rep: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(rep["format"], "ros");
    assert_eq!(rep["sourceSize"], serde_json::json!([1536, 1504]));
    assert_eq!(rep["outputSize"], serde_json::json!([128, 125]));
    assert!((rep["cellM"].as_f64().unwrap() - 0.24).abs() < 0.01, "{rep}");
    assert!(rep["freeClosed"].as_f64().unwrap() < 0.2, "{rep}");
    assert_eq!(rep["goals"][0]["automatic"], true);
    assert_eq!(rep["goals"][0]["reachable"], true);
    assert_eq!(rep["starts"], 64);
    assert_eq!(rep["seed"], "3");
    let loaded = heatplan::io::scenario::load(&std::fs::read(&out).unwrap()).unwrap();
    assert_eq!(loaded.scenario.version, Some(2));
    assert_eq!(loaded.scenario.name, "map");
    assert_eq!(loaded.scenario.seed, Some(3));
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    // The text report names what was done.
    let r = heatplan(&["import", s(&ros), "--size", "128", "--out", s(&out)]);
    let text = String::from_utf8_lossy(&r.stdout);
    for want in [
        "source        1536 x 1504 px, 0.020 m per cell",
        "output        128 x 125 cells, pool any, 0.240 m per cell",
        "automatic, reachable",
    ] {
        assert!(text.contains(want), "{text}");
    }
    // Given goals are kept as they are; the same seed gives the same file.
    let a = dir.join("a.json");
    let b = dir.join("b.json");
    for p in [&a, &b] {
        let r = heatplan(&["import", s(&maps().join("den101d.map")), "--goal", "20.5,20.5", "--goal", "50.5,20.5", "--out", s(p)]);
        assert!(r.status.success(), "{}", stderr(&r));
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let sc = heatplan::io::scenario::load(&std::fs::read(&a).unwrap()).unwrap().scenario;
    assert_eq!(sc.goals, vec![[20.5, 20.5], [50.5, 20.5]]);
    assert_eq!(sc.size, heatplan::io::scenario::SizeSpec::Dims([73, 41]));
}

#[test]
fn a_pooling_that_erases_the_walls_says_so() {
    // maze512-4-0's walls are 1 px thick, 4 px apart: pooled by 4 under majority none is left,
    // and the maze would import as an open floor without a word.
    let dir = scratch("opened");
    let out = dir.join("maze.json");
    let maze = maps().join("maze512-4-0.map");
    let r = heatplan(&["import", s(&maze), "--size", "128", "--pool", "majority", "--out", s(&out), "--json"]);
    assert!(r.status.success(), "{}", stderr(&r));
    let rep: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(rep["obstaclesOpened"], 1.0, "{rep}");
    let warnings = rep["warnings"].to_string();
    assert!(warnings.contains("the resampling (pool majority) erased 100.0% of the source's obstacle pixels"), "{warnings}");
    assert!(warnings.contains("--pool any keeps every wall"), "{warnings}");
    // Any pooling erases none and says nothing of it (the default, on a map that keeps corridors).
    let r = heatplan(&["import", s(&maps().join("den101d.map")), "--size", "128", "--out", s(&out), "--json"]);
    let rep: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(rep["obstaclesOpened"], 0.0, "{rep}");
    assert!(!rep["warnings"].to_string().contains("erased"), "{rep}");
}

#[test]
fn routes_longer_than_the_levels_carry_say_how_many_iterations() {
    // The 4 px maze at its own 512 cells: routes of 2,778 px, 3.5 times the 800 px that a level's
    // 800 iterations carry at the 1 px drift clip (it plans 81% with them, 98-99% with
    // --iters-per-level 400: docs/method.md §7). The 8 px maze at 256 (1.8 times) is not warned.
    let (_, report) = import_sample("maze512-4-0.map", 512, &[]).unwrap();
    let warnings = report["warnings"].to_string();
    assert!(warnings.contains("routes from the starts to the goal are up to 2778 px, 3.5 times"), "{warnings}");
    assert!(warnings.contains("--iters-per-level 400"), "{warnings}");
    let (_, report) = import_sample("maze512-8-0.map", 256, &[]).unwrap();
    assert!(!report["warnings"].to_string().contains("routes from"), "{report}");
}

// ---------------------------------------------------------------------------------------------
// The sample maps plan

/// One planned scenario: the success rate, stranded particles, particles that ended at a goal
/// their start cannot reach, the exact solver's time.
#[derive(Debug)]
struct Planned {
    success: Option<f64>,
    stranded: usize,
    at_unreachable: usize,
    solve: Duration,
}

/// Plan a scene with the exact field and the robust recipe, `reject` (what `heatplan eval
/// --field exact --robust --on-collision reject` does).
fn plan(scene: &Scene, particles: usize, seed: u64) -> Planned {
    plan_on(FieldKind::Exact, scene, particles, seed)
}

/// [`plan`] on another field of the scene alone (exact or exact-neumann).
fn plan_on(kind: FieldKind, scene: &Scene, particles: usize, seed: u64) -> Planned {
    let t0 = Instant::now();
    let field = fields::analytic_field(kind, scene).expect("a field of the scene alone");
    let solve = t0.elapsed();
    let params = SamplerParams::robust(OnCollision::Reject);
    let pushed = heatplan::evaluation::eval::planning_field(&field, scene, &params);
    let mut sampler = Sampler::new(scene, particles, params, seed).unwrap();
    sampler.run(pushed.as_ref(), &scene.map);
    let m = heatplan::method::metrics::evaluate(scene, &sampler);
    let radius = scene.map.scale().success_radius_px();
    let at_unreachable = sampler
        .starts()
        .iter()
        .zip(sampler.positions())
        .filter(|(&st, &p)| {
            let reach = scene.reachable_goals(st);
            scene.goals.iter().enumerate().any(|(g, q)| !reach.contains(&g) && dist(*q, p) <= radius)
        })
        .count();
    Planned { success: m.success_rate, stranded: m.stranded, at_unreachable, solve }
}

/// Import a sample with the CLI at `--size size`, load the file written and plan it; the error
/// message when the import fails.
fn import_and_plan(file: &str, size: usize) -> Result<(Planned, serde_json::Value), String> {
    import_and_plan_on(FieldKind::Exact, file, size, &[])
}

/// [`import_and_plan`] on field `kind`, with more import options.
fn import_and_plan_on(kind: FieldKind, file: &str, size: usize, options: &[&str]) -> Result<(Planned, serde_json::Value), String> {
    let (loaded, report) = import_sample(file, size, options)?;
    Ok((plan_on(kind, &loaded.scene, loaded.scenario.particles(), loaded.scenario.seed()), report))
}

/// Import a sample with the CLI at `--size size` and more options, and load the file written
/// with the import's JSON report; the error message when the import fails (exit 2, no file).
fn import_sample(file: &str, size: usize, options: &[&str]) -> Result<(heatplan::io::scenario::Loaded, serde_json::Value), String> {
    let dir = scratch(&format!("sample-{}-{size}-{}", import::base_name(file), options.join("")));
    let out = dir.join("out.json");
    let (source, size_arg) = (maps().join(file), size.to_string());
    let mut args = vec!["import", s(&source), "--size", &size_arg, "--out", s(&out), "--json"];
    args.extend_from_slice(options);
    let r = heatplan(&args);
    if !r.status.success() {
        assert_eq!(r.status.code(), Some(2));
        assert!(!out.exists());
        return Err(stderr(&r));
    }
    let report: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    let loaded = heatplan::io::scenario::load(&std::fs::read(&out).unwrap()).unwrap_or_else(|e| panic!("{file} at {size}: {e}"));
    Ok((loaded, report))
}

const SAMPLES: [&str; 8] = [
    "den101d.map",
    "AR0204SR.map",
    "AR0307SR.map",
    "ros-small-warehouse/map.yaml",
    "16room_000.map",
    "maze512-4-0.map",
    "maze512-8-0.map",
    "random512-20-0.map",
];

/// The samples whose free space survives the resampling to 128 and 256 cells under radius 1.
const PLANNABLE: [&str; 4] = ["den101d.map", "AR0204SR.map", "AR0307SR.map", "ros-small-warehouse/map.yaml"];

/// Of those, the (map, size) that meet the bar with seed 0: all of them, as the rim passages
/// that join components are blocked (with them open, AR0204SR and AR0307SR at 256 plan 99%).
const MEET_THE_BAR: [(&str, usize); 8] = [
    ("den101d.map", 128),
    ("den101d.map", 256),
    ("AR0204SR.map", 128),
    ("AR0204SR.map", 256),
    ("AR0307SR.map", 128),
    ("AR0307SR.map", 256),
    ("ros-small-warehouse/map.yaml", 128),
    ("ros-small-warehouse/map.yaml", 256),
];

fn meets_the_bar(p: &Planned) -> bool {
    p.success.is_some_and(|s| s >= 0.995) && p.stranded == 0 && p.at_unreachable == 0
}

#[test]
fn the_plannable_samples_import_at_128_and_256_and_plan_with_the_exact_field() {
    for file in PLANNABLE {
        for size in [128, 256] {
            let (p, report) = import_and_plan(file, size).unwrap_or_else(|e| panic!("{file} at {size}: {e}"));
            println!("{file} at {size}: {p:?}");
            // Every particle can reach the goal and none ends at a goal it cannot reach.
            assert!(report["goals"][0]["reachable"].as_bool().unwrap(), "{file} at {size}: {report}");
            assert!(p.success.is_some() && p.stranded == 0 && p.at_unreachable == 0, "{file} at {size}: {p:?}");
            if MEET_THE_BAR.contains(&(file, size)) {
                assert!(meets_the_bar(&p), "{file} at {size}: {p:?}\n{report}");
            }
        }
    }
}

#[test]
fn the_other_samples_fail_as_documented() {
    // Under radius 1 (a 3 x 3 dilation) a corridor of w cells keeps w - 2 free; 4 px maze
    // corridors are 1 and 2 cells at 128 and 256, 8 px ones 2 and 4; the random map's 20%
    // single-pixel obstacles, pooled with `any`, cover 97% of the cells at 128.
    for (file, size) in [("maze512-4-0.map", 128), ("maze512-4-0.map", 256), ("maze512-8-0.map", 128), ("random512-20-0.map", 128)] {
        let e = import_and_plan(file, size).err().unwrap_or_else(|| panic!("{file} at {size} imported"));
        assert!(e.contains(&format!("at {size} x {size} cells with radius 1 the map has no free cell")), "{file} at {size}: {e}");
    }
    // These import, with the warnings that say why their scenarios say little: the 16 px rooms'
    // 1-cell doors close (every room is its own component), the random map keeps a handful of
    // free cells, the maze's corridors have no point 3 px from the walls.
    let warns = |file: &str, size: usize| -> Vec<String> {
        let (_, report) = import_and_plan(file, size).unwrap_or_else(|e| panic!("{file} at {size}: {e}"));
        report["warnings"].as_array().unwrap().iter().map(|w| w.as_str().unwrap().to_string()).collect()
    };
    for (file, size, want) in [
        ("16room_000.map", 128, "no free point is 3 px from the obstacles"),
        ("16room_000.map", 256, "the free space falls apart"),
        ("random512-20-0.map", 256, "the free space falls apart"),
        ("maze512-8-0.map", 256, "no free point is 3 px from the obstacles"),
    ] {
        let w = warns(file, size);
        assert!(w.iter().any(|w| w.contains(want)), "{file} at {size}: {w:?}");
    }
}

#[test]
fn the_8px_maze_at_256_plans_with_the_neumann_score_and_the_drift_clipped_per_axis() {
    // The import's scenario (seed 0, 100 particles): 100% (3 x 500 particles: 100, 100, 99.8%).
    let (loaded, _) = import_sample("maze512-8-0.map", 256, &[]).unwrap();
    let scene = &loaded.scene;
    let field = fields::exact_neumann_field(scene);
    let run = |per_axis| {
        let params = SamplerParams { drift_clip_per_axis: per_axis, ..SamplerParams::robust(OnCollision::Reject) };
        heatplan::evaluation::eval::run_scene(scene, &field, loaded.scenario.particles(), params, loaded.scenario.seed()).unwrap()
    };
    let (length, per_axis) = (run(false), run(true));
    println!("exact-neumann: drift clipped in length {length:?}, per axis {per_axis:?}");
    assert!(per_axis.success_rate.unwrap() >= 0.99 && per_axis.stranded == 0, "{per_axis:?}");
    assert!(length.success_rate.unwrap() < 0.9, "the clip of the length: {length:?}");
}

#[test]
fn the_neumann_score_plans_narrow_corridors_where_the_papers_does_not() {
    // Corridors of two free cells (the 8 px maze at 256, radius 1) and rooms joined by doors
    // of one cell (16room_000 at its own 512, radius 0): the paper's score shuttles the
    // particles across the corridors and into the mouths of dead ends (`docs/method.md` §4b).
    // Measured with the scenarios' seed 0: 0% and 12% with the paper's score, 77% and 100% with
    // the Neumann one.
    for (file, size, options, paper_below, neumann_above) in
        [("maze512-8-0.map", 256, &[][..], 0.05, 0.7), ("16room_000.map", 512, &["--radius", "0"][..], 0.3, 0.99)]
    {
        let run = |kind| import_and_plan_on(kind, file, size, options).unwrap_or_else(|e| panic!("{file} at {size}: {e}")).0;
        let (paper, neumann) = (run(FieldKind::Exact), run(FieldKind::ExactNeumann));
        println!("{file} at {size} {options:?}: exact {paper:?}, exact-neumann {neumann:?}");
        assert!(paper.success.unwrap() < paper_below, "{file} at {size}: the paper's score plans {paper:?}");
        assert!(neumann.success.unwrap() >= neumann_above, "{file} at {size}: the Neumann score plans {neumann:?}");
        assert_eq!((neumann.stranded, neumann.at_unreachable), (0, 0), "{file} at {size}: {neumann:?}");
    }
}

/// The full table, by hand: `cargo test --release --test import_cli -- --ignored --nocapture`.
/// Every sample at 128 and 256 must import and meet the bar; it does not today (see the
/// README's import section, [`MEET_THE_BAR`] and `the_other_samples_fail_as_documented`).
#[test]
#[ignore]
fn every_sample_imports_and_plans_at_128_and_256() {
    let mut failed = Vec::new();
    println!(
        "{:<30} {:>5} {:>9} {:>9} {:>12} {:>9} {:>16}",
        "map", "size", "success%", "stranded", "unreachable", "solve", "exact-neumann%"
    );
    let pct = |p: &Planned| p.success.map_or("n/a".to_string(), |s| format!("{:.1}", 100.0 * s));
    for file in SAMPLES {
        for size in [128, 256] {
            match import_and_plan(file, size) {
                Ok((p, _)) => {
                    let neumann = import_and_plan_on(FieldKind::ExactNeumann, file, size, &[]).expect("imported once").0;
                    let (exact, solve) = (pct(&p), p.solve.as_secs_f64());
                    println!(
                        "{file:<30} {size:>5} {exact:>9} {:>9} {:>12} {solve:>8.2}s {:>16}",
                        p.stranded,
                        p.at_unreachable,
                        pct(&neumann)
                    );
                    if !meets_the_bar(&p) {
                        failed.push(format!("{file} at {size}: {p:?}"));
                    }
                }
                Err(e) => {
                    println!("{file:<30} {size:>5} import fails: {}", e.trim());
                    failed.push(format!("{file} at {size}: {e}"));
                }
            }
        }
    }
    assert!(failed.is_empty(), "{failed:#?}");
}

// ---------------------------------------------------------------------------------------------
// The robot radius

/// 64 x 64: a 2-cell wall at x = 40, 41 with a 4-cell door at y = 30..34; room A (x < 40) is the
/// larger one.
fn two_rooms() -> Occupancy {
    let (w, h) = (64, 64);
    let obstacle = (0..w * h).map(|c| (c % w == 40 || c % w == 41) && !(30..34).contains(&(c / w))).collect();
    Occupancy { width: w, height: h, obstacle, cell_m: None }
}

#[test]
fn a_radius_2_robot_cannot_pass_a_4_cell_door_that_radius_1_passes() {
    let goal = [52.5, 32.5];
    let build = |radius: usize| {
        let opts = ScenarioOptions { radius, goals: vec![goal], ..ScenarioOptions::default() };
        let (sc, report) = import::to_scenario(&two_rooms(), &opts).unwrap();
        let (scene, _) = sc.to_scene().unwrap();
        (sc, report, scene)
    };
    // Radius 1: the door keeps 2 free cells; one component; the goal is reachable from room A.
    let (sc, report, scene) = build(1);
    assert_eq!(report.components, 1);
    assert!(report.goals[0].reachable, "{report:?}");
    assert!(scene.unreachable_goals().is_empty());
    let heatplan::method::map::Starts::Points(starts) = &scene.starts else { panic!("{:?}", scene.starts) };
    assert!(starts.iter().filter(|p| p[0] < 40.0).count() > 32, "{starts:?}");
    assert!(starts.iter().all(|&p| scene.reachable_goals(p) == [0]));
    let p = plan(&scene, sc.particles(), sc.seed());
    assert!(meets_the_bar(&p), "{p:?}");

    // Radius 2: the door's jambs dilated by 2 close it; room A is the starts' component, the
    // goal's room is another one.
    let (_, report, scene) = build(2);
    assert_eq!(report.components, 2);
    assert!(!report.goals[0].reachable, "{report:?}");
    assert!(report.goals[0].component.is_some(), "the goal still releases heat in its own room");
    assert!(report.warnings.iter().any(|w| w.contains("cannot reach any goal")), "{:?}", report.warnings);
    // Scene::unreachable_goals lists goals no particle can reach from anywhere (in an
    // insulator); this one is reachable from its own room, but not from any start.
    assert!(scene.unreachable_goals().is_empty());
    let heatplan::method::map::Starts::Points(starts) = &scene.starts else { panic!("{:?}", scene.starts) };
    assert!(starts.iter().all(|&p| p[0] < 40.0 && scene.reachable_goals(p).is_empty()), "{starts:?}");
    // The exact field: no heat crosses the door, and no particle does.
    let heat = heatplan::method::heat::solve(&scene.map, &scene.goals);
    let grid = scene.map.grid();
    for i in 0..LEVELS {
        let in_a: f32 = (0..grid.cells()).filter(|&c| grid.xy(c).0 < 40).map(|c| heat.raw(i)[c]).sum();
        assert_eq!(in_a, 0.0, "level {} heat in room A", i + 1);
    }
    let params = SamplerParams::robust(OnCollision::Reject);
    let field = fields::exact_field(&scene);
    let pushed = heatplan::evaluation::eval::planning_field(&field, &scene, &params);
    let mut sampler = Sampler::new(&scene, 500, params, 11).unwrap();
    sampler.run(pushed.as_ref(), &scene.map);
    assert!(sampler.positions().iter().all(|p| p[0] < 40.0), "a particle crossed the closed door");
    let m = heatplan::method::metrics::evaluate(&scene, &sampler);
    assert_eq!((m.success_rate, m.stranded), (None, 500));
}

#[test]
fn eval_radius_overrides_the_file() {
    // The same door map through the CLI: imported with radius 1 it plans; `eval --radius 2`
    // on the same file strands every particle.
    let dir = scratch("radius");
    let map = dir.join("rooms.map");
    let occ = two_rooms();
    let mut text = String::from("type octile\nheight 64\nwidth 64\nmap\n");
    for y in 0..64 {
        text.extend((0..64).map(|x| if occ.at(x, y) { '@' } else { '.' }));
        text.push('\n');
    }
    std::fs::write(&map, text).unwrap();
    let out = dir.join("rooms.json");
    let r = heatplan(&["import", s(&map), "--goal", "52.5,32.5", "--out", s(&out)]);
    assert!(r.status.success(), "{}", stderr(&r));
    let eval = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec!["eval", "--json", "--field", "exact", "--robust", "--on-collision", "reject"];
        args.extend_from_slice(extra);
        args.push(s(&out));
        let r = heatplan(&args);
        assert!(r.status.success(), "{}", stderr(&r));
        serde_json::from_slice::<serde_json::Value>(&r.stdout).unwrap()["scenarios"][0].clone()
    };
    let one = eval(&[]);
    assert!(one["success_rate"].as_f64().unwrap() >= 0.995, "{one}");
    // The starts were drawn in both rooms (one component under radius 1); with radius 2 the
    // particles of room A's starts are stranded, room B's reach the goal.
    let sc = heatplan::io::scenario::load(&std::fs::read(&out).unwrap()).unwrap().scenario;
    let Some(heatplan::io::scenario::StartsSpec::Points(points)) = &sc.starts else { panic!("{:?}", sc.starts) };
    let in_a = (0..sc.particles()).filter(|k| points[k % points.len()][0] < 40.0).count();
    assert!(in_a > 0 && in_a < sc.particles(), "{in_a}");
    let two = eval(&["--radius", "2"]);
    assert_eq!(two["stranded"], in_a, "{two}");
    assert!(two["success_rate"].as_f64().unwrap() >= 0.995, "{two}");
    // plan takes it too, and both refuse a radius past the limit.
    let png = dir.join("plan.png");
    let r = heatplan(&["plan", s(&out), "--radius", "2", "-o", s(&png), "--json"]);
    assert!(r.status.success(), "{}", stderr(&r));
    let m: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(m["stranded"], in_a);
    for cmd in ["plan", "eval"] {
        let r = heatplan(&[cmd, s(&out), "--radius", "9"]);
        assert_eq!(r.status.code(), Some(2));
        assert!(stderr(&r).contains("--radius: must be at most 8 cells, got 9"), "{}", stderr(&r));
    }
}

#[test]
fn the_output_is_never_an_input_a_link_or_a_device() {
    let dir = scratch("outputs");
    let map = dir.join("den101d.map");
    std::fs::copy(maps().join("den101d.map"), &map).unwrap();
    let original = std::fs::read(&map).unwrap();
    let r = heatplan(&["import", s(&map), "--out", s(&map)]);
    assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
    assert!(stderr(&r).contains("is also an input of this run"), "{}", stderr(&r));
    assert_eq!(std::fs::read(&map).unwrap(), original);
    // A ROS map's image is an input too.
    let ros = dir.join("ros");
    std::fs::create_dir_all(&ros).unwrap();
    for f in std::fs::read_dir(maps().join("ros-small-warehouse")).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, ros.join(f.file_name().unwrap())).unwrap();
    }
    let yaml = std::fs::read_dir(&ros).unwrap().map(|f| f.unwrap().path()).find(|p| p.extension().is_some_and(|e| e == "yaml")).unwrap();
    let image = ros.join(import::parse_ros_yaml("y", &std::fs::read(&yaml).unwrap()).unwrap().image);
    let pixels = std::fs::read(&image).unwrap();
    let r = heatplan(&["import", s(&yaml), "--out", s(&image)]);
    assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
    assert!(stderr(&r).contains("is also an input of this run"), "{}", stderr(&r));
    assert_eq!(std::fs::read(&image).unwrap(), pixels);
    #[cfg(unix)]
    {
        let kept = dir.join("kept.json");
        std::fs::write(&kept, b"keep").unwrap();
        let link = dir.join("link.json");
        std::os::unix::fs::symlink(&kept, &link).unwrap();
        let r = heatplan(&["import", s(&map), "--out", s(&link)]);
        assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
        assert!(stderr(&r).contains("symbolic link"), "{}", stderr(&r));
        assert_eq!(std::fs::read(&kept).unwrap(), b"keep");
        let r = heatplan(&["import", s(&map), "--out", "/dev/null"]);
        assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
        assert!(stderr(&r).contains("not a regular file"), "{}", stderr(&r));
    }
    // A good import replaces an existing scenario whole and leaves no temporary file.
    let out = dir.join("out.json");
    std::fs::write(&out, b"old").unwrap();
    let r = heatplan(&["import", s(&map), "--out", s(&out), "--size", "64"]);
    assert_eq!(r.status.code(), Some(0), "{}", stderr(&r));
    heatplan::io::scenario::load(&std::fs::read(&out).unwrap()).unwrap();
    let names: Vec<String> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
}

#[test]
fn text_from_files_is_printed_with_control_characters_escaped() {
    let dir = scratch("escapes");
    let map = dir.join("a\u{1b}[2Jb.map");
    std::fs::write(&map, b"type octile\nheight 2\nwidth 2\nmap\n..\n.\x1b\n").unwrap();
    let out = dir.join("out.json");
    let r = heatplan(&["import", s(&map), "--out", s(&out)]);
    assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
    let e = stderr(&r);
    assert!(!e.contains('\u{1b}'), "{e:?}");
    assert!(e.contains("a\\u{1b}[2Jb.map"), "{e:?}");
    let good = dir.join("n\u{7}.map");
    std::fs::copy(maps().join("den101d.map"), &good).unwrap();
    let r = heatplan(&["import", s(&good), "--out", s(&out), "--size", "64"]);
    assert_eq!(r.status.code(), Some(0), "{}", stderr(&r));
    let shown = String::from_utf8_lossy(&r.stdout);
    assert!(!shown.contains('\u{7}') && shown.contains("n\\u{7}.map"), "{shown:?}");
}
