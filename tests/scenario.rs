//! Scenario format v1: parsing, every error naming its field, round trips, rasterisation, and
//! the example files.

use heatplan::io::scenario::{parse, Scenario, ScenarioError, Shape, StartsSpec};
use heatplan::learned::fields;
use heatplan::method::map::{Grid, Starts};
use heatplan::params::SIZE;

/// The example of `docs/method.md` §10.
const FORMAT_EXAMPLE: &str = r#"{
  "name": "two-goals-one-sealed",
  "size": 64,
  "obstacles": [ {"rect": [20, 8, 6, 40]}, {"disc": [44, 44, 5]} ],
  "mask": null,
  "goals": [[10.5, 10.5], [54.5, 50.0]],
  "starts": {"rect": [40, 4, 20, 20]},
  "particles": 100,
  "seed": 7
}"#;

/// A minimal valid scenario with `extra` spliced in as further fields.
fn with(extra: &str) -> String {
    let sep = if extra.is_empty() { "" } else { ", " };
    format!(r#"{{"name": "t", "size": 64, "obstacles": [], "goals": [[32, 32]]{sep}{extra}}}"#)
}

/// Replace one top-level field of the minimal scenario.
fn replacing(field: &str, value: &str) -> String {
    let mut v: serde_json::Value = serde_json::from_str(&with("")).unwrap();
    v[field] = serde_json::from_str(value).unwrap();
    v.to_string()
}

/// The error of `parse` followed by `validate`, as text.
fn error_of(json: &str) -> String {
    match parse(json).and_then(|s| s.validate().map(|_| s)) {
        Ok(_) => panic!("expected an error for {json}"),
        Err(e) => e.to_string(),
    }
}

fn assert_err(json: &str, needles: &[&str]) {
    let msg = error_of(json);
    for n in needles {
        assert!(msg.contains(n), "error {msg:?} should contain {n:?} (input {json})");
    }
}

#[test]
fn spec_example_parses_and_validates() {
    let s = parse(FORMAT_EXAMPLE).unwrap();
    assert_eq!(s.name, "two-goals-one-sealed");
    assert_eq!(s.obstacles, vec![Shape::Rect([20.0, 8.0, 6.0, 40.0]), Shape::Disc([44.0, 44.0, 5.0])]);
    assert_eq!(s.starts, Some(StartsSpec::Rect([40.0, 4.0, 20.0, 20.0])));
    assert_eq!((s.particles(), s.seed()), (100, 7));
    let (scene, _warnings) = s.to_scene().unwrap();
    assert_eq!(scene.goals.len(), 2);
    assert_eq!(scene.starts, Starts::Rect([40.0, 4.0, 20.0, 20.0]));
}

#[test]
fn defaults() {
    let s = parse(&with("")).unwrap();
    assert_eq!((s.particles(), s.seed()), (100, 0));
    assert_eq!(s.starts, None);
    assert_eq!(s.mask, None);
    assert_eq!(s.to_scene().unwrap().0.starts, Starts::Anywhere);
    // obstacles may be omitted
    let s = parse(r#"{"name": "t", "size": 64, "goals": [[32, 32]]}"#).unwrap();
    assert!(s.obstacles.is_empty());
}

#[test]
fn starts_as_points() {
    let s = parse(&with(r#""starts": [[10, 10], [50.5, 20]]"#)).unwrap();
    assert_eq!(s.starts, Some(StartsSpec::Points(vec![[10.0, 10.0], [50.5, 20.0]])));
    assert_eq!(s.to_scene().unwrap().0.starts, Starts::Points(vec![[10.0, 10.0], [50.5, 20.0]]));
}

#[test]
fn round_trip_json() {
    for json in [FORMAT_EXAMPLE.to_string(), with(r#""starts": [[10, 10]], "mask": null"#)] {
        let s = parse(&json).unwrap();
        let again = parse(&s.to_json()).unwrap();
        assert_eq!(s, again);
    }
}

#[test]
fn round_trip_scene_via_mask() {
    let s = parse(FORMAT_EXAMPLE).unwrap();
    let (scene, _) = s.to_scene().unwrap();
    let back = Scenario::from_scene("copy", &scene, 50, 3);
    assert!(back.obstacles.is_empty());
    assert!(matches!(back.mask.as_ref().unwrap(), heatplan::io::scenario::MaskSpec::Rows(rows) if rows.len() == SIZE));
    assert_eq!(back.version, None, "a paper-size scene is written as version 1");
    let reparsed = parse(&back.to_json()).unwrap();
    let (scene2, _) = reparsed.to_scene().unwrap();
    assert_eq!(scene2, scene);
    assert_eq!((reparsed.particles(), reparsed.seed(), reparsed.name.as_str()), (50, 3, "copy"));
}

#[test]
fn rasterise_rect_by_cell_centres() {
    let s = parse(&with("").replace(r#""obstacles": []"#, r#""obstacles": [{"rect": [10, 20, 5, 3]}]"#)).unwrap();
    let cells = s.rasterise().unwrap();
    assert_eq!(cells.iter().filter(|&&b| b).count(), 15);
    assert!(cells[G.idx(10, 20)] && cells[G.idx(14, 22)]);
    assert!(!cells[G.idx(15, 20)] && !cells[G.idx(9, 20)] && !cells[G.idx(10, 23)]);
    // Fractional edges: a cell is in when its centre is.
    let s = parse(&with("").replace(r#""obstacles": []"#, r#""obstacles": [{"rect": [10.6, 20, 0.5, 1]}]"#)).unwrap();
    assert!(s.rasterise().unwrap().iter().all(|&b| !b), "no centre in [10.6, 11.1)");
    let s = parse(&with("").replace(r#""obstacles": []"#, r#""obstacles": [{"rect": [10.5, 20, 0.5, 1]}]"#)).unwrap();
    let cells = s.rasterise().unwrap();
    assert!(cells[G.idx(10, 20)] && cells.iter().filter(|&&b| b).count() == 1, "half-open includes x");
}

#[test]
fn rasterise_disc_and_mask() {
    let s = parse(&with("").replace(r#""obstacles": []"#, r#""obstacles": [{"disc": [20, 20, 3]}]"#)).unwrap();
    let cells = s.rasterise().unwrap();
    // Cells whose centre is within 3 of (20, 20).
    let expected = (0..SIZE * SIZE)
        .filter(|&c| {
            let (x, y) = ((c % SIZE) as f32 + 0.5, (c / SIZE) as f32 + 0.5);
            (x - 20.0).powi(2) + (y - 20.0).powi(2) <= 9.0
        })
        .count();
    assert_eq!(cells.iter().filter(|&&b| b).count(), expected);
    assert!(cells[G.idx(19, 19)] && cells[G.idx(20, 20)] && !cells[G.idx(23, 20)]);

    let mut rows = vec![".".repeat(64); 64];
    rows[5] = format!("{}{}", "#".repeat(3), ".".repeat(61));
    let mask = serde_json::to_string(&rows).unwrap();
    let s = parse(&with(&format!(r#""mask": {mask}"#))).unwrap();
    let cells = s.rasterise().unwrap();
    assert!(cells[G.idx(0, 5)] && cells[G.idx(2, 5)] && !cells[G.idx(3, 5)]);
    assert_eq!(cells.iter().filter(|&&b| b).count(), 3);
}

#[test]
fn error_not_json() {
    assert_err("{\"name\": ", &["not JSON"]);
    assert_err("", &["not JSON"]);
    assert_eq!(
        error_of(r#"{"name": "t", "size": 64, "goals": [[1, 2] [3, 4]]}"#),
        "not JSON: expected `,` or `]` at line 1 column 44 (in goals[0])"
    );
}

#[test]
fn error_unknown_field() {
    let json = "{\n  \"name\": \"t\",\n  \"colour\": \"red\",\n  \"size\": 64, \"goals\": [[32, 32]]\n}";
    let msg = error_of(json);
    assert!(msg.contains("unknown field \"colour\"") && msg.contains("line 3 column"), "{msg}");
    assert_err(&with(r#""starts": {"rect": [1, 1, 10, 10], "w": 3}"#), &["unknown field", "starts.w"]);
    assert_err(&with("").replace(r#""obstacles": []"#, r#""obstacles": [{"box": [1, 1, 2, 2]}]"#), &["obstacles[0]", "box"]);
}

#[test]
fn error_size() {
    assert_err(&replacing("size", "32"), &["size: must be 64 in version 1, got 32"]);
    assert_err(&replacing("size", "64.5"), &["size"]);
}

#[test]
fn error_missing_fields() {
    assert_err(r#"{"name": "t", "size": 64}"#, &["goals", "missing"]);
    assert_err(r#"{"size": 64, "goals": [[3, 3]]}"#, &["name", "missing"]);
    assert_err(&with(r#""starts": {}"#), &["starts.rect", "missing"]);
}

#[test]
fn error_goals() {
    assert_err(&replacing("goals", "[]"), &["goals: at least one goal is required"]);
    assert_err(&replacing("goals", "[[10, 10], [70, 5]]"), &["goals[1]: x = 70 is outside the map (0..64)"]);
    assert_err(&replacing("goals", "[[10, -1]]"), &["goals[0]: y = -1 is outside the map"]);
    assert_err(&replacing("goals", "[[10, 64]]"), &["goals[0]: y = 64 is outside"]);
    assert_err(&replacing("goals", "[[10, 10], [20, \"a\"]]"), &["goals[1]", "invalid type"]);
    assert_err(&replacing("goals", "[[10, 10], [20]]"), &["goals[1]"]);
    assert_err(&replacing("goals", "{\"x\": 1}"), &["goals"]);
}

#[test]
fn error_non_finite() {
    // Beyond f64: serde_json refuses the literal; we still name the field.
    assert_err(&with("").replace("[[32, 32]]", "[[32, 32], [10, 1e999]]"), &["goals[1]", "non-finite"]);
    // Beyond f32 but finite in f64: parses as inf, caught by validation.
    let json = with("").replace(r#""obstacles": []"#, r#""obstacles": [{"rect": [1, 1, 1e39, 2]}]"#);
    assert_err(&json, &["obstacles[0].rect: non-finite number"]);
    let json = with("").replace(r#""obstacles": []"#, r#""obstacles": [{"disc": [1e999, 1, 2]}]"#);
    assert_err(&json, &["obstacles[0].disc", "non-finite"]);
    assert_err(&with(r#""starts": [[1e40, 3]]"#), &["starts[0]: non-finite number"]);
}

#[test]
fn error_shapes_outside_or_degenerate() {
    let obst = |o: &str| with("").replace(r#""obstacles": []"#, &format!(r#""obstacles": [{o}]"#));
    assert_err(&obst(r#"{"rect": [-1, 0, 5, 5]}"#), &["obstacles[0].rect: x = -1 is outside the map (0..64)"]);
    assert_err(&obst(r#"{"rect": [60, 0, 5, 5]}"#), &["obstacles[0].rect: x + w = 65 is outside the map"]);
    assert_err(&obst(r#"{"rect": [0, 60, 5, 5]}"#), &["obstacles[0].rect: y + h = 65"]);
    assert_err(&obst(r#"{"rect": [0, 0, 0, 5]}"#), &["obstacles[0].rect: w must be positive"]);
    assert_err(&obst(r#"{"rect": [0, 0, 5, -2]}"#), &["obstacles[0].rect: h must be positive"]);
    assert_err(&obst(r#"{"rect": [0, 0, 5]}"#), &["obstacles[0]", "length"]);
    assert_err(&obst(r#"{"disc": [10, 10, 0]}"#), &["obstacles[0].disc: r must be positive"]);
    assert_err(&obst(r#"{"disc": [70, 10, 3]}"#), &["obstacles[0].disc: cx = 70 is outside"]);
    assert_err(&obst(r#"{"rect": [0, 0, 64, 64]}, {"disc": [0, 0, 1]}"#), &["the map has no free cell"]);
    // Touching the far edge is fine.
    parse(&obst(r#"{"rect": [54, 0, 10, 5]}"#)).unwrap().validate().unwrap();
}

#[test]
fn error_mask() {
    let rows = serde_json::to_string(&vec![".".repeat(64); 10]).unwrap();
    assert_err(&with(&format!(r#""mask": {rows}"#)), &["mask: expected 64 rows, got 10"]);
    let mut rows = vec![".".repeat(64); 64];
    rows[3] = ".".repeat(12);
    let rows = serde_json::to_string(&rows).unwrap();
    assert_err(&with(&format!(r#""mask": {rows}"#)), &["mask[3]: expected 64 characters, got 12"]);
    assert_err(&with("\"mask\": \"####\""), &["mask"]);
}

#[test]
fn error_particles_and_seed() {
    assert_err(&with(r#""particles": 0"#), &["particles: must be at least 1"]);
    assert_err(&with(r#""particles": -3"#), &["particles"]);
    assert_err(&with(r#""seed": -1"#), &["seed"]);
    assert_err(&with(r#""seed": "x""#), &["seed"]);
}

#[test]
fn error_starts() {
    // The start region lies entirely inside an obstacle.
    let json = with(r#""starts": {"rect": [0, 0, 20, 20]}"#).replace(r#""obstacles": []"#, r#""obstacles": [{"rect": [0, 0, 30, 30]}]"#);
    assert_err(&json, &["starts: no free point at least 3 px from obstacles in the start region"]);
    assert_err(&with(r#""starts": {"rect": [50, 50, 20, 5]}"#), &["starts.rect: x + w = 70 is outside"]);
    assert_err(&with(r#""starts": []"#), &["starts: the list of start points is empty"]);
    assert_err(&with(r#""starts": [[3, 3], [65, 3]]"#), &["starts[1]: x = 65 is outside"]);
    assert_err(&with(r#""starts": 5"#), &["starts"]);
    let json = with(r#""starts": [[40, 40], [5, 5]]"#).replace(r#""obstacles": []"#, r#""obstacles": [{"rect": [0, 0, 10, 10]}]"#);
    assert_err(&json, &["starts[1]", "inside an obstacle"]);
}

#[test]
fn warnings_for_unreachable_goals() {
    let json = replacing("goals", "[[32, 32], [10, 12]]").replace(r#""obstacles":[]"#, r#""obstacles":[{"rect":[5,5,10,10]}]"#);
    let s = parse(&json).unwrap();
    let w = s.validate().unwrap();
    assert!(w.iter().any(|m| m.contains("goals[1] at (10.0, 12.0) lies inside an obstacle: it is unreachable")), "{w:?}");
    // In the dilation rim.
    let json = replacing("goals", "[[32, 32], [15.5, 10]]").replace(r#""obstacles":[]"#, r#""obstacles":[{"rect":[5,5,10,10]}]"#);
    let w = parse(&json).unwrap().validate().unwrap();
    assert!(w.iter().any(|m| m.contains("goals[1]") && m.contains("insulator")), "{w:?}");
    // Free but close.
    let json = replacing("goals", "[[32, 32], [17, 10]]").replace(r#""obstacles":[]"#, r#""obstacles":[{"rect":[5,5,10,10]}]"#);
    let w = parse(&json).unwrap().validate().unwrap();
    assert!(w.iter().any(|m| m.contains("goals[1]") && m.contains("closer than 3")), "{w:?}");
    // A clean scenario has no warnings.
    assert!(parse(&with("")).unwrap().validate().unwrap().is_empty());
}

#[test]
fn goals_too_close_to_tell_apart_are_warned_about_and_do_plan_badly() {
    // 11 px apart in the open: the warning, and the plan shows why (particles between them).
    let close = replacing("goals", "[[30.5, 32.5], [41.5, 32.5]]");
    let w = parse(&close).unwrap().validate().unwrap();
    assert!(w.iter().any(|m| m.contains("goals[0] and goals[1] are 11.0 px apart") && m.contains("keep goals 14 px apart")), "{w:?}");
    let loaded = heatplan::io::scenario::load(close.as_bytes()).unwrap();
    let params = heatplan::params::SamplerParams::robust(heatplan::params::OnCollision::Reject);
    let field = fields::exact_field(&loaded.scene);
    let m = heatplan::evaluation::eval::run_scene(&loaded.scene, &field, 200, params, 1).unwrap();
    assert!(m.success_rate.unwrap() < 0.9, "two goals 11 px apart plan {:?}", m.success_rate);
    // 20 px apart: no warning, and they plan.
    let apart = replacing("goals", "[[26.5, 32.5], [46.5, 32.5]]");
    assert!(parse(&apart).unwrap().validate().unwrap().is_empty());
    let loaded = heatplan::io::scenario::load(apart.as_bytes()).unwrap();
    let field = fields::exact_field(&loaded.scene);
    let m = heatplan::evaluation::eval::run_scene(&loaded.scene, &field, 200, params, 1).unwrap();
    assert!(m.success_rate.unwrap() > 0.99, "two goals 20 px apart plan {:?}", m.success_rate);
    // 11 px apart with a wall between them (open at both ends): their heat does not merge.
    let walled = close.replace(r#""obstacles":[]"#, r#""obstacles":[{"rect":[35,10,1,44]}]"#);
    let w = parse(&walled).unwrap().validate().unwrap();
    assert!(!w.iter().any(|m| m.contains("px apart")), "{w:?}");
}

#[test]
fn start_points_with_a_problem_are_listed_one_by_one_up_to_three_then_in_one_line() {
    // A box from (5, 5) to (15, 15), a sealed room in the corner (x, y >= 50) and the goal at (32, 32).
    let obstacles = r#""obstacles":[{"rect":[5,5,10,10]},{"rect":[48,48,2,16]},{"rect":[48,48,16,2]}]"#;
    let scenario = |starts: &str| replacing("starts", starts).replace(r#""obstacles":[]"#, obstacles);
    // Two near the box (1 px from it), one in the sealed room: a line each.
    let w = parse(&scenario("[[16, 10], [10, 16], [56, 56], [30, 30]]")).unwrap().validate().unwrap();
    assert!(w.iter().any(|m| m == "starts[0] at (16.0, 10.0) is closer than 3 px to an obstacle"), "{w:?}");
    assert!(w.iter().any(|m| m == "starts[1] at (10.0, 16.0) is closer than 3 px to an obstacle"), "{w:?}");
    assert!(w.iter().any(|m| m == "starts[2] at (56.0, 56.0) cannot reach any goal"), "{w:?}");
    assert_eq!(w.iter().filter(|m| m.starts_with("starts")).count(), 3, "{w:?}");
    // Five near the box and five sealed off: one line each, with the first three and a count.
    let near = "[16, 6], [16, 8], [16, 10], [16, 12], [16, 14]";
    let sealed = "[54, 54], [56, 54], [58, 54], [60, 54], [54, 58]";
    let w = parse(&scenario(&format!("[[30, 30], {near}, {sealed}]"))).unwrap().validate().unwrap();
    let lines: Vec<&String> = w.iter().filter(|m| m.starts_with("starts")).collect();
    assert_eq!(
        lines,
        [
            "starts: 5 of the 11 start points are closer than 3 px to an obstacle: starts[1] at (16.0, 6.0), \
             starts[2] at (16.0, 8.0), starts[3] at (16.0, 10.0), and 2 more",
            "starts: 5 of the 11 start points cannot reach any goal: starts[6] at (54.0, 54.0), starts[7] at (56.0, 54.0), \
             starts[8] at (58.0, 54.0), and 2 more",
        ],
        "{w:?}"
    );
}

#[test]
fn error_type_names_field() {
    assert_err(&replacing("name", "5"), &["name"]);
    assert_err("[1, 2]", &["scenario: expected a JSON object"]);
    assert_err(r#"["t", 64, [], null, [[32, 32]], null, null, null]"#, &["scenario: expected a JSON object"]);
    assert_err("[1, 2", &["not JSON"]);
    assert_err("5", &["scenario: expected a JSON object"]);
    let e = parse(&replacing("size", "32")).unwrap_err();
    assert_eq!(e.field_name(), Some("size"));
    assert!(matches!(e, ScenarioError::Field { .. }));
}

#[test]
fn every_example_file_parses_and_validates() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let s = parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let (scene, warnings) = s.to_scene().unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(!scene.goals.is_empty());
        let name = path.file_stem().unwrap().to_str().unwrap().to_string();
        let reachable = scene.goal_components().iter().filter(|c| c.is_some()).count();
        match name.as_str() {
            "uni" => assert_eq!((scene.goals.len(), reachable), (1, 1)),
            "multi" => assert_eq!((scene.goals.len(), reachable), (2, 2)),
            "unreachable" => {
                // two goals, one sealed in a room: they lie in different free components
                let comps = scene.goal_components();
                assert_eq!(scene.goals.len(), 2);
                assert!(comps[0].is_some() && comps[1].is_some() && comps[0] != comps[1], "{name}: {comps:?}");
            }
            "goal-in-obstacle" => {
                assert_eq!((scene.goals.len(), reachable), (2, 1), "{name}");
                assert!(warnings.iter().any(|w| w.contains("unreachable")), "{name}: {warnings:?}");
            }
            "sealed-room" => {
                assert!(matches!(scene.starts, Starts::Rect(_)));
                // The goal is in a component no start point reaches.
                let Starts::Rect(r) = scene.starts else { unreachable!() };
                let c = scene.map.goal_component(scene.goals[0]).expect("the goal is free inside its room");
                let start = [r[0] + r[2] / 2.0, r[1] + r[3] / 2.0];
                assert_ne!(scene.map.component_at(start), Some(c), "{name}");
            }
            _ => {}
        }
        n += 1;
    }
    assert!(n >= 7, "expected at least 7 example scenarios, found {n}");
}

// ---------------------------------------------------------------------------------------------
// The one validation path: bytes in, the same errors for the CLI and the page
// ---------------------------------------------------------------------------------------------

use heatplan::io::scenario::{load, parse_bytes, MAX_GOALS, MAX_OBSTACLES, MAX_SCENARIO_BYTES};
use heatplan::method::sampler::Sampler;
use heatplan::params::SamplerParams;

const G: Grid = Grid::PAPER;

#[test]
fn a_utf8_bom_is_skipped() {
    let plain = with("");
    let mut bytes = b"\xEF\xBB\xBF".to_vec();
    bytes.extend_from_slice(plain.as_bytes());
    assert_eq!(parse_bytes(&bytes).unwrap(), parse(&plain).unwrap());
    // Only one, at the start: a BOM inside the text is not JSON.
    let mut twice = b"\xEF\xBB\xBF".to_vec();
    twice.extend_from_slice(&bytes);
    assert!(matches!(parse_bytes(&twice), Err(ScenarioError::NotJson(_))));
}

#[test]
fn invalid_utf8_names_its_byte_offset() {
    let mut bytes = br#"{"name": ""#.to_vec();
    bytes.push(0xFF);
    bytes.extend_from_slice(br#"", "size": 64, "goals": [[32, 32]]}"#);
    let e = parse_bytes(&bytes).unwrap_err();
    assert_eq!(e, ScenarioError::InvalidUtf8 { offset: 10, byte: 0xFF, line: 1 });
    assert_eq!(e.to_string(), "not UTF-8: byte 0xFF at offset 10 (line 1) is not valid UTF-8");
    // The offset counts the BOM; the line counts newlines.
    let mut with_bom = b"\xEF\xBB\xBF{\n\n".to_vec();
    with_bom.extend_from_slice(&[b'"', 0xC3, b'"']);
    assert_eq!(parse_bytes(&with_bom).unwrap_err(), ScenarioError::InvalidUtf8 { offset: 7, byte: 0xC3, line: 3 });
}

#[test]
fn json_of_the_wrong_shape_is_not_called_not_json() {
    for (json, field) in [
        (replacing("goals", "[[1, 2, 3]]"), "goals[0]"),
        (with("").replace(r#""obstacles": []"#, r#""obstacles": [{"rect": [1, 2, 3, 4, 5]}]"#), "obstacles[0].rect"),
        (replacing("obstacles", r#"{"rect": [1, 2, 3, 4]}"#), "obstacles"),
        (format!("{}1{}", "[".repeat(200), "]".repeat(200)), "scenario"),
        (r#"{"name": "t", "size": 64, "goals": [[[[[[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]]]]]}"#.to_string(), "goals"),
    ] {
        let e = parse(&json).unwrap_err();
        assert!(!matches!(e, ScenarioError::NotJson(_)), "{json}: {e}");
        assert!(e.field_name().is_some_and(|f| f.starts_with(field)), "{json}: {e} should name {field}");
    }
    let e = parse(&replacing("goals", "[[1, 2, 3]]")).unwrap_err().to_string();
    assert!(e.contains("too many values"), "{e}");
}

#[test]
fn an_unknown_key_with_dots_and_brackets_is_named_as_written() {
    let e = parse(&with(r#""a.b[3]": 1"#)).unwrap_err();
    assert!(matches!(&e, ScenarioError::UnknownField { field, .. } if field == "a.b[3]"), "{e}");
    let e = parse(&with(r#""starts": {"rect": [1, 1, 10, 10], "a.b[3]": 1}"#)).unwrap_err();
    assert_eq!(e.field_name(), Some("starts.a.b[3]"), "{e}");
    // Escapes in keys are decoded.
    let e = parse(&with(r#""x\"y": 1"#)).unwrap_err();
    assert_eq!(e.field_name(), Some("x\"y"), "{e}");
}

#[test]
fn goal_count_limits() {
    let goals = |n: usize| format!("[{}]", (0..n).map(|k| format!("[{}, 32]", 4 + 3 * k)).collect::<Vec<_>>().join(", "));
    let e = parse(&replacing("goals", &goals(MAX_GOALS + 1))).unwrap_err();
    assert_eq!(e.to_string(), "goals: at most 16 goals, got 17");
    let l = load(replacing("goals", &goals(MAX_GOALS)).as_bytes()).unwrap();
    assert!(l.warnings.iter().any(|w| w.contains("trained with at most 4")), "{:?}", l.warnings);
    let l = load(replacing("goals", &goals(4)).as_bytes()).unwrap();
    assert!(!l.warnings.iter().any(|w| w.contains("trained with")), "{:?}", l.warnings);
}

#[test]
fn size_limits() {
    let big = vec![b' '; MAX_SCENARIO_BYTES + 1];
    assert_eq!(parse_bytes(&big).unwrap_err(), ScenarioError::TooLarge { bytes: MAX_SCENARIO_BYTES + 1 });
    let shapes = vec![r#"{"disc": [10, 10, 1]}"#; MAX_OBSTACLES + 1].join(", ");
    let e = parse(&replacing("obstacles", &format!("[{shapes}]"))).unwrap_err();
    assert_eq!(e.field_name(), Some("obstacles"), "{e}");
    assert_err(&with(r#""particles": 100001"#), &["particles: must be at most 100000"]);
}

/// A 64-px wide corridor of `width` px (rows `y0..y0 + width` free), walls above and below.
fn corridor(width: usize, y0: usize, starts: &str) -> String {
    let mask: Vec<String> = (0..SIZE).map(|y| if (y0..y0 + width).contains(&y) { ".".repeat(64) } else { "#".repeat(64) }).collect();
    format!(
        r#"{{"name": "corridor", "size": 64, "mask": {}, "goals": [[32, {}]], "starts": {starts}}}"#,
        serde_json::to_string(&mask).unwrap(),
        y0 as f32 + width as f32 / 2.0
    )
}

#[test]
fn a_start_rect_over_a_6px_corridor_validates_and_samples() {
    // Only the centre line y = 32 is 3 px from both walls.
    let l = load(corridor(6, 29, r#"{"rect": [10, 20, 40, 24]}"#).as_bytes()).unwrap();
    let t = std::time::Instant::now();
    let s = Sampler::new(&l.scene, 1000, SamplerParams::default(), 1).unwrap();
    assert!(t.elapsed().as_secs_f64() < 1.0, "placement took {:?}", t.elapsed());
    assert!(s.starts().iter().all(|p| l.scene.map.has_clearance(*p)));
    // 5 px: no valid start at all: an error at validation, naming starts.
    let e = load(corridor(5, 29, r#"{"rect": [10, 20, 40, 24]}"#).as_bytes()).unwrap_err();
    assert_eq!(e.field_name(), Some("starts"), "{e}");
}

#[test]
fn what_the_sampler_needs_is_checked_at_validation() {
    // Free space everywhere narrower than the clearance: valid cells, but no start point.
    let e = load(corridor(4, 30, "null").as_bytes()).unwrap_err();
    assert_eq!(e.field_name(), Some("starts"), "{e}");
    // A start point on the map but outside the sampler's bound (|x| <= 0.99: x >= 0.32 px).
    let e = load(with(r#""starts": [[0.1, 32]]"#).as_bytes()).unwrap_err();
    assert_eq!(e.field_name(), Some("starts[0]"), "{e}");
    assert!(e.to_string().contains("bound"), "{e}");
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]
    /// Whatever the corridor and the start rect, a scenario that loads gets its particles.
    #[test]
    fn a_scenario_that_loads_always_samples(width in 3usize..12, y0 in 2usize..50, x in 0.0f32..50.0, y in 0.0f32..50.0, w in 0.1f32..14.0, h in 0.1f32..14.0) {
        let json = corridor(width, y0, &format!(r#"{{"rect": [{x}, {y}, {w}, {h}]}}"#));
        if let Ok(l) = load(json.as_bytes()) {
            let s = Sampler::new(&l.scene, 64, SamplerParams::default(), 3);
            proptest::prop_assert!(s.is_ok(), "{json}: {:?}", s.err());
        }
    }
}

/// The fuzz target's checks (`fuzz/fuzz_targets/scenario.rs`): no panic, `to_json` parses back,
/// and a scenario that validates gets its particles.
fn check_any_bytes(bytes: &[u8]) -> Result<(), String> {
    let Ok(s) = parse_bytes(bytes) else { return Ok(()) };
    let again = parse_bytes(s.to_json().as_bytes()).map_err(|e| format!("to_json does not parse back: {e}"))?;
    if again.to_json() != s.to_json() {
        return Err("to_json round trip changed the scenario".into());
    }
    let Ok((scene, _)) = s.to_scene() else { return Ok(()) };
    Sampler::new(&scene, s.particles().min(200), SamplerParams::default(), s.seed())
        .map(|_| ())
        .map_err(|e| format!("validated but did not sample: {e}"))
}

proptest::proptest! {
    // SCENARIO_MUTATIONS=N runs N cases (a short fuzz run without the nightly toolchain).
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(std::env::var("SCENARIO_MUTATIONS").ok().and_then(|v| v.parse().ok()).unwrap_or(400)))]
    /// Byte-level mutations of the fuzz corpus: overwrite, insert, delete, truncate.
    #[test]
    fn mutated_scenarios_never_panic(file in 0usize..64, edits in proptest::collection::vec((0usize..6000, 0u8..=255, 0u8..4), 1..8)) {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus/scenario");
        let mut files: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
        files.sort();
        let mut bytes = std::fs::read(&files[file % files.len()]).unwrap();
        for (pos, byte, op) in edits {
            let at = if bytes.is_empty() { 0 } else { pos % bytes.len() };
            match op {
                0 if !bytes.is_empty() => bytes[at] = byte,
                1 => bytes.insert(at, byte),
                2 if !bytes.is_empty() => { bytes.remove(at); }
                _ => bytes.truncate(at),
            }
        }
        let r = check_any_bytes(&bytes);
        proptest::prop_assert!(r.is_ok(), "{:?}: {}", String::from_utf8_lossy(&bytes), r.unwrap_err());
    }
}

#[test]
fn the_fuzz_corpus_passes_the_fuzz_checks() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus/scenario");
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        check_any_bytes(&std::fs::read(&path).unwrap()).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
}

#[test]
fn an_unknown_key_inside_a_shape_is_named() {
    let shapes = |list: &str| format!(r#"{{"name": "t", "size": 64, "obstacles": {list}, "goals": [[32, 32]]}}"#);
    let after = shapes(r#"[{"rect": [1, 2, 3, 4], "colour": "red"}]"#);
    assert_eq!(parse(&after).unwrap_err().field_name(), Some("obstacles[0].colour"));
    assert!(error_of(&after).starts_with("unknown field \"obstacles[0].colour\""), "{}", error_of(&after));
    let before = shapes(r#"[{"rect": [1, 2, 3, 4]}, {"colour": "red", "disc": [5, 5, 2]}]"#);
    assert_eq!(parse(&before).unwrap_err().field_name(), Some("obstacles[1].colour"));
    let two = shapes(r#"[{"rect": [1, 2, 3, 4], "disc": [5, 5, 2]}]"#);
    assert!(error_of(&two).contains("a shape has one key, rect or disc; \"disc\" is a second one"), "{}", error_of(&two));
    let none = shapes("[{}]");
    assert!(error_of(&none).contains("a shape needs a key, rect or disc"), "{}", error_of(&none));
    let ok = shapes(r#"[{"rect": [1, 2, 3, 4]}, {"disc": [30, 30, 2]}]"#);
    assert_eq!(parse(&ok).unwrap().obstacles, vec![Shape::Rect([1.0, 2.0, 3.0, 4.0]), Shape::Disc([30.0, 30.0, 2.0])]);
}

#[test]
fn a_png_mask_in_base64_wrapped_in_lines_reads_as_the_same_mask() {
    use heatplan::io::scenario::{decode_mask_png, mask_png};
    use heatplan::method::map::Grid;
    let grid = Grid::new(32, 24).unwrap();
    let cells: Vec<bool> = (0..grid.cells()).map(|c| c % 7 == 0 || c % 11 == 3).collect();
    let data = mask_png(grid, &cells);
    let wrapped: String = data.as_bytes().chunks(76).map(|l| std::str::from_utf8(l).unwrap().to_string() + "\r\n").collect();
    assert!(wrapped.lines().count() > 1);
    assert_eq!(decode_mask_png(grid, &wrapped).unwrap(), cells);
    assert_eq!(decode_mask_png(grid, &format!(" \t{}\n", data.replace('A', "A\n"))).unwrap(), cells);
    let e = decode_mask_png(grid, &format!("{data}%")).unwrap_err().to_string();
    assert!(e.starts_with("mask.png: not base64"), "{e}");
}

#[test]
fn names_from_files_print_with_their_control_characters_escaped() {
    use heatplan::io::scenario::escape_controls;
    let json = replacing("name", "\"evil\\u001b]0;owned\\u0007\\u001b[2J\"");
    let s = parse(&json).unwrap();
    assert_eq!(s.name, "evil\u{1b}]0;owned\u{7}\u{1b}[2J");
    let shown = escape_controls(&s.name);
    assert_eq!(shown, "evil\\u{1b}]0;owned\\u{7}\\u{1b}[2J");
    assert!(!shown.chars().any(char::is_control));
    assert_eq!(escape_controls("plain name, caf\u{e9}"), "plain name, caf\u{e9}");
}
