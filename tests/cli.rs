//! The `heatplan` binary end to end: plan, render and eval on the example scenarios, and clear
//! errors (exit status 2, the field named) on bad input.

use std::process::Command;

fn heatplan(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_heatplan")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().expect("run heatplan")
}

fn tmp(name: &str) -> String {
    let dir = std::env::temp_dir().join(format!("heatplan-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name).to_string_lossy().into_owned()
}

#[test]
fn plan_draws_a_picture_and_prints_metrics() {
    let out = tmp("plan.png");
    let r = heatplan(&["plan", "examples/uni.json", "-o", &out, "--on-collision", "reject", "--robust", "--json"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let m: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert!(m["success_rate"].as_f64().unwrap() >= 0.95, "{m}");
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (512, 512));
}

#[test]
fn render_writes_the_network_input() {
    let out = tmp("input.png");
    let r = heatplan(&["render", "examples/multi.json", "-o", &out]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (64, 64));
}

#[test]
fn eval_json_has_the_documented_shape() {
    let r = heatplan(&["eval", "--json", "--on-collision", "reject", "--robust", "examples/uni.json", "examples/goal-in-obstacle.json", "examples/sealed-room.json"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(v["field"], "exact");
    assert_eq!(v["on_collision"], "reject");
    let sc = v["scenarios"].as_array().unwrap();
    assert_eq!(sc.len(), 3);
    for s in sc {
        for k in ["name", "setting", "success_rate", "collision_rate", "stranded", "kl", "mode_shares"] {
            assert!(s.get(k).is_some(), "missing {k} in {s}");
        }
    }
    // goal-in-obstacle.json: goal 1 lies inside an obstacle, so no particle ends there
    let shares = sc[1]["mode_shares"].as_array().unwrap();
    assert_eq!(shares.len(), 2);
    assert_eq!(shares[0].as_f64().unwrap(), 0.0, "{shares:?}");
    assert!(sc[1]["success_rate"].as_f64().unwrap() >= 0.95);
    // sealed-room.json: every start lies outside the room of the only goal: all stranded
    assert!(sc[2]["success_rate"].is_null(), "{}", sc[2]);
    assert_eq!(sc[2]["stranded"], 100);
    for k in ["success_rate", "collision_rate", "kl"] {
        assert!(v["summary"].get(k).is_some());
    }
}

#[test]
fn eval_runs_the_random_protocol() {
    let r = heatplan(&["eval", "--json", "--episodes", "3", "--samples", "20", "--settings", "uni,unreachable"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(v["scenarios"].as_array().unwrap().len(), 6);
    assert_eq!(v["settings"].as_array().unwrap().len(), 2);
}

fn expect_error(args: &[&str], needle: &str) {
    let r = heatplan(args);
    assert_eq!(r.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&r.stderr));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains(needle), "{args:?}: expected '{needle}' in: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bad_input_gives_status_2_and_names_the_problem() {
    let bad = tmp("bad.json");
    std::fs::write(&bad, r#"{"name": "x", "size": 32, "obstacles": [], "goals": [[10, 10]]}"#).unwrap();
    expect_error(&["plan", &bad, "-o", &tmp("x.png")], "size");
    std::fs::write(&bad, "not json at all").unwrap();
    expect_error(&["eval", &bad], "JSON");
    std::fs::write(&bad, r#"{"name": "x", "size": 64, "obstacles": [], "goals": [[70, 10]]}"#).unwrap();
    expect_error(&["render", &bad, "-o", &tmp("y.png")], "goals[0]");
    expect_error(&["plan", "does-not-exist.json"], "does-not-exist.json");
    expect_error(&["plan", "examples/uni.json", "-o", &tmp("z.png"), "--eps=-1"], "eps");
}

#[test]
fn a_goal_inside_an_obstacle_is_a_warning_not_an_error() {
    let r = heatplan(&["plan", "examples/goal-in-obstacle.json", "-o", &tmp("g.png"), "--robust"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(String::from_utf8_lossy(&r.stderr).contains("unreachable"));
}

#[test]
fn eval_table_writes_the_report_and_keeps_the_reading() {
    let dir = tmp("table");
    let args = ["eval", "--table", "--episodes", "2", "--samples", "20", "--methods", "bc,gaussian-rrt,heat-exact-robust", "--out", &dir, "--json"];
    let r = heatplan(&args);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(v["cells"].as_array().unwrap().len(), 3 * 3, "three methods on three settings");
    let md_path = std::path::Path::new(&dir).join("results.md");
    let md = std::fs::read_to_string(&md_path).unwrap();
    assert!(md.contains("heatplan eval --table --episodes 2"), "the command is quoted");
    assert!(md.contains("| BC |") && md.contains("| 100 | 6.44 |"), "ours and the paper's rows");
    for f in ["img/fig4.png", "img/fig4.svg", "img/table/uni-bc.png", "img/table/unreachable-heat-exact-robust.png"] {
        assert!(std::path::Path::new(&dir).join(f).exists(), "{f} written");
    }
    // A reading written below the marker survives the next run.
    let marker = md.find("<!-- reading").expect("marker");
    std::fs::write(&md_path, format!("{}<!-- reading: everything below this line is kept when the table is made again -->\nMY READING\n", &md[..marker])).unwrap();
    assert!(heatplan(&args).status.success());
    assert!(std::fs::read_to_string(&md_path).unwrap().ends_with("MY READING\n"));
    // The paper's table has three settings only.
    let bad = heatplan(&["eval", "--table", "--settings", "rich", "--out", &dir]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("uni, multi and unreachable only"));
}
