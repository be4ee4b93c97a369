//! `Session::import_files`, under the page's `Planner.import_map`: dropped files (a ROS YAML with
//! its image, a `.map`) become the session's scenario through the same path as
//! `load_scenario`; on error the current map is kept and the message names the file or option.

use std::path::{Path, PathBuf};

use heatplan::app::session::{import_options, Session, StartRegion};
use heatplan::io::import::Target;

fn maps() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/maps")
}

/// A dropped file: its name and bytes.
type Dropped = (String, Vec<u8>);

fn file(rel: &str, name: &str) -> Dropped {
    (name.to_string(), std::fs::read(maps().join(rel)).unwrap())
}

fn warehouse() -> Vec<Dropped> {
    // As a page gets them: base names only, the image first.
    vec![file("ros-small-warehouse/map.pgm", "map.pgm"), file("ros-small-warehouse/map.yaml", "map.yaml")]
}

#[test]
fn a_ros_yaml_and_its_image_import_into_the_session() {
    let mut s = Session::new();
    let report = s.import_files(&warehouse(), r#"{"size": 128, "seed": "7", "radius": 1}"#).unwrap();
    assert_eq!(report.file.as_deref(), Some("map.yaml"));
    assert_eq!(report.image.as_deref(), Some("map.pgm"));
    assert_eq!(report.format, Some("ros"));
    assert_eq!((report.source_size, report.output_size), ([1536, 1504], [128, 125]));
    assert!(report.goals[0].automatic && report.goals[0].reachable, "{report:?}");
    assert_eq!(report.seed, "7");
    // The session holds the scenario: its size, name, seed, goal and starts.
    let g = s.geometry();
    assert_eq!((g.width, g.height, g.radius), (128, 125, 1));
    let info = s.scenario_info();
    assert_eq!((info.name.as_str(), info.seed.as_str(), info.particles), ("map", "7", 100));
    assert_eq!(info.goals, vec![report.goals[0].at]);
    let StartRegion::Points(p) = &info.starts else { panic!("{:?}", info.starts) };
    assert_eq!(p.len(), report.starts);
    // And it plans like any loaded scenario.
    s.compute().unwrap();
    s.reset(200, 7).unwrap();
    s.step(s.total_iterations()).unwrap();
    let m = s.metrics().unwrap();
    assert!(m.success_rate.unwrap() >= 0.995 && m.stranded == 0, "{m:?}");
    // The same report as JSON, in the page's names.
    let v = serde_json::to_value(&report).unwrap();
    for k in ["sourceSize", "outputSize", "cellM", "freeClosed", "obstaclesOpened", "components", "goals", "starts", "warnings"] {
        assert!(v.get(k).is_some(), "no {k} in {v}");
    }
}

#[test]
fn an_import_error_keeps_the_current_map() {
    let mut s = Session::new();
    s.import_files(&[file("den101d.map", "den101d.map")], "{}").unwrap();
    let before = (s.geometry(), s.scenario_info());
    assert_eq!((before.0.width, before.0.height), (73, 41));
    let cases: Vec<(Vec<Dropped>, &str, &str)> = vec![
        (warehouse(), r#"{"threshold": 0.3}"#, "--threshold: applies to plain images only; map.yaml is a ROS map"),
        (warehouse(), r#"{"negate": true}"#, "--negate: applies to plain images only"),
        (
            vec![file("ros-small-warehouse/map.yaml", "map.yaml")],
            "{}",
            "map.yaml: field \"image\": points to \"map.pgm\", which is not among the files given (no other file)",
        ),
        (
            vec![file("ros-small-warehouse/map_rotated.yaml", "map_rotated.yaml"), file("ros-small-warehouse/map.pgm", "map.pgm")],
            "{}",
            "points to \"map_rotated.png\", which is not among the files given (only map.pgm)",
        ),
        (
            vec![file("den101d.map", "a.map"), file("AR0204SR.map", "b.map")],
            "{}",
            "files: 2 files given (\"a.map\", \"b.map\") and none is a ROS map YAML",
        ),
        (vec![], "{}", "files: no file given"),
        (vec![("bad.pgm".into(), b"P5\n12 abc\n255\n\0".to_vec())], "{}", "bad.pgm: not a PGM/PNG/JPEG image"),
        (vec![file("den101d.map", "den101d.map")], r#"{"size": 8}"#, "--size: the map would be 8 x 4 cells"),
        (
            vec![file("den101d.map", "den101d.map")],
            r#"{"radius": 8}"#,
            "den101d.map: at 73 x 41 cells with radius 8 the map has no free cell",
        ),
        (vec![file("den101d.map", "den101d.map")], r#"{"colour": 1}"#, "options.colour: unknown option"),
        (vec![file("den101d.map", "den101d.map")], r#"{"size": "big"}"#, "options.size: expected a number of cells or [width, height]"),
        (vec![file("den101d.map", "den101d.map")], r#"{"pool": "max"}"#, "options.pool: expected any, majority or nearest"),
        (vec![file("den101d.map", "den101d.map")], r#"{"seed": "x"}"#, "options.seed: expected an integer"),
        (vec![file("den101d.map", "den101d.map")], r#"{"size": 64, "cellM": 0.1}"#, "options.cellM: give size or cellM, not both"),
        (vec![file("den101d.map", "den101d.map")], "[1]", "options: expected an object"),
    ];
    for (files, options, want) in cases {
        let e = s.import_files(&files, options).unwrap_err();
        assert!(e.contains(want), "{options}: {e:?} does not say {want:?}");
        assert_eq!((s.geometry(), s.scenario_info()), before, "{options}: the map changed");
    }
}

#[test]
fn the_options_of_the_page() {
    let o = import_options(
        r#"{"size": [100, 60], "pool": "nearest", "unknown": "free", "threshold": 0.4, "negate": false, "radius": 2,
            "crop": [1, 2, 30, 40], "seed": "18446744073709551615", "goals": [[5.5, 6.5]], "particles": 300, "name": "x", "format": "image"}"#,
    )
    .unwrap();
    assert_eq!(o.size, Some(Target::Cells(100, 60)));
    assert_eq!(
        (o.pool.name(), o.unknown, o.threshold, o.negate),
        ("nearest", Some(heatplan::io::import::Unknown::Free), Some(0.4), Some(false))
    );
    assert_eq!((o.radius, o.crop, o.seed, o.particles), (2, Some([1, 2, 30, 40]), u64::MAX, 300));
    assert_eq!((o.goals, o.name.as_deref(), o.format), (vec![[5.5, 6.5]], Some("x"), heatplan::io::import::Format::Image));
    assert_eq!(import_options(r#"{"size": 128, "seed": 5, "cellM": null}"#).unwrap().size, Some(Target::Longest(128)));
    assert_eq!(import_options(r#"{"cellM": 0.1}"#).unwrap().size, Some(Target::CellM(0.1)));
    assert_eq!(import_options("").unwrap(), heatplan::io::import::ScenarioOptions::default());
    assert_eq!(import_options("null").unwrap(), heatplan::io::import::ScenarioOptions::default());
}

#[test]
fn unused_files_and_ignored_options_warn() {
    let mut s = Session::new();
    let mut files = warehouse();
    files.push(file("den101d.map", "notes.map"));
    let r = s.import_files(&files, r#"{"size": 64}"#).unwrap();
    assert!(r.warnings.iter().any(|w| w == "notes.map: not used (the map is map.yaml)"), "{:?}", r.warnings);
    let r = s.import_files(&[file("den101d.map", "den101d.map")], r#"{"unknown": "free"}"#).unwrap();
    assert!(r.warnings.iter().any(|w| w.starts_with("--unknown: ignored, den101d.map is not a ROS map")), "{:?}", r.warnings);
}
