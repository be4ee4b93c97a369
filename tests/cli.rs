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
    // By default the image is the shipped network's input: its goal layer (under-walls), which
    // hides a goal drawn inside an obstacle where on-top shows its marker.
    let layer = |name: &str, extra: &[&str]| {
        let out = tmp(&format!("layer-{name}.png"));
        let r = heatplan(&[&["render", "examples/goal-in-obstacle.json", "-o", &out][..], extra].concat());
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        image::open(&out).unwrap().to_rgb8()
    };
    let (default, under, on_top) =
        (layer("default", &[]), layer("under", &["--goal-layer", "under-walls"]), layer("on-top", &["--goal-layer", "on-top"]));
    assert!(default == under && default != on_top, "the default render is not the shipped network's layer");
}

#[test]
fn eval_json_has_the_documented_shape() {
    let r = heatplan(&[
        "eval",
        "--json",
        "--on-collision",
        "reject",
        "--robust",
        "examples/uni.json",
        "examples/goal-in-obstacle.json",
        "examples/sealed-room.json",
    ]);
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
    assert!(v.get("network").is_none(), "the exact field has no network: {}", v["network"]);
}

#[test]
fn an_eval_report_names_the_network_and_the_diagnostics_applied_to_it() {
    let args = ["eval", "--json", "--episodes", "1", "--samples", "10", "--settings", "uni", "--field", "learned"];
    let network = |extra: &[&str]| {
        let r = heatplan(&[&args[..], extra].concat());
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        serde_json::from_slice::<serde_json::Value>(&r.stdout).unwrap()["network"].clone()
    };
    let shipped = network(&[]);
    assert_eq!(shipped["weights"], serde_json::Value::Null);
    assert_eq!(shipped["goal_layer"], "under-walls", "the shipped network sees walls over its goal markers");
    assert_eq!(shipped["exact_levels"], serde_json::Value::Null);
    let probed =
        network(&["--weights", "pretrained/heat-v1.bpk", "--exact-levels", "0,2", "--exact-direction-only", "--goal-layer", "under-walls"]);
    assert_eq!(probed["weights"], "pretrained/heat-v1.bpk");
    assert_eq!(probed["goal_layer"], "under-walls");
    assert_eq!(probed["exact_levels"], serde_json::json!([0, 2]));
    assert_eq!(probed["exact_direction_only"], true);
    assert_eq!(network(&["--weights", "pretrained/heat-v1.bpk"])["goal_layer"], "on-top", "the older networks' files say nothing: on top");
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
    let args = [
        "eval",
        "--table",
        "--episodes",
        "2",
        "--samples",
        "20",
        "--methods",
        "bc,gaussian-rrt,heat-exact-robust",
        "--out",
        &dir,
        "--json",
    ];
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
    std::fs::write(
        &md_path,
        format!("{}<!-- reading: everything below this line is kept when the table is made again -->\nMY READING\n", &md[..marker]),
    )
    .unwrap();
    assert!(heatplan(&args).status.success());
    assert!(std::fs::read_to_string(&md_path).unwrap().ends_with("MY READING\n"));
    // The paper's table has three settings only.
    let bad = heatplan(&["eval", "--table", "--settings", "rich", "--out", &dir]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("uni, multi and unreachable only"));
}

// ---------------------------------------------------------------------------------------------
// Issue 10: every flag read or refused, one validation path, nothing that hangs
// ---------------------------------------------------------------------------------------------

fn plan_json(extra: &[&str]) -> serde_json::Value {
    let out = tmp("bound.png");
    let mut args = vec!["plan", "examples/uni.json", "-o", &out, "--json", "--particles", "40"];
    args.extend_from_slice(extra);
    let r = heatplan(&args);
    assert!(r.status.success(), "{args:?}: {}", String::from_utf8_lossy(&r.stderr));
    serde_json::from_slice(&r.stdout).unwrap()
}

#[test]
fn bound_is_read_and_checked() {
    // uni.json starts anywhere: a smaller box changes the starts and so the result.
    let paper = plan_json(&[]);
    assert_eq!(plan_json(&["--bound", "0.99"]), paper, "0.99 is the default");
    let small = plan_json(&["--bound", "0.5"]);
    assert_ne!(small["kl"], paper["kl"], "--bound 0.5 changed nothing: {small}");
    for bad in ["0", "2", "-7", "NaN"] {
        expect_error(&["plan", "examples/uni.json", "-o", &tmp("b.png"), "--bound", bad], "--bound: must be in (0, 1]");
        expect_error(&["eval", "examples/uni.json", "--bound", bad], "--bound");
    }
}

#[test]
fn out_of_range_flags_are_refused_naming_the_flag() {
    let png = tmp("r.png");
    expect_error(&["plan", "examples/uni.json", "-o", &png, "--particles", "1000000000"], "--particles: must be in 1..=100000");
    expect_error(&["plan", "examples/uni.json", "-o", &png, "--particles", "0"], "--particles");
    expect_error(&["eval", "examples/uni.json", "--samples", "1000000000"], "--samples: must be in 1..=100000");
    expect_error(&["eval", "--episodes", "1", "--samples", "100001"], "--samples");
    expect_error(&["eval", "--table", "--episodes", "1", "--samples", "1000000000"], "--samples");
    expect_error(&["plan", "examples/uni.json", "-o", &png, "--iters-per-level", "0"], "--iters-per-level");
    expect_error(&["plan", "examples/uni.json", "-o", &png, "--iters-per-level", "100000000"], "--iters-per-level: must be in 1..=10000");
    expect_error(&["plan", "examples/uni.json", "-o", &png, "--drift-clip", "0"], "--drift-clip");
    expect_error(&["plan", "examples/uni.json", "-o", &png, "--drift-clip-per-axis"], "--drift-clip-per-axis: needs a drift clip");
    expect_error(&["plan", "examples/uni.json", "-o", &png, "--k2", "inf"], "--k2");
    expect_error(&["bench", "--runs", "0"], "--runs");
    expect_error(&["bench", "--weights", "no-such.bpk"], "--weights no-such.bpk");
    // The U-net alone: only for a network with a far-field head.
    expect_error(
        &[
            "plan",
            "examples/uni.json",
            "-o",
            &png,
            "--field",
            "learned",
            "--weights",
            "checkpoints/heat-under-walls-direction-close-long/final.bpk",
            "--no-far-head",
        ],
        "--no-far-head: this network has no far-field head",
    );
    expect_error(&["plan", "examples/uni.json", "-o", &png, "--no-far-head"], "--no-far-head: the exact field has no network");
    expect_error(&["eval", "--table", "--episodes", "1", "--no-far-head"], "--no-far-head");
    // The levels of a learned field from the exact one: levels that exist, of a learned field.
    expect_error(
        &["plan", "examples/uni.json", "-o", &png, "--field", "learned", "--exact-levels", "0,10"],
        "--exact-levels: level 10 does not exist",
    );
    expect_error(&["plan", "examples/uni.json", "-o", &png, "--exact-levels", "0"], "--exact-levels: the exact field is not a learned one");
    expect_error(
        &["eval", "examples/uni.json", "--field", "learned", "--exact-direction-only"],
        "--exact-direction-only: needs --exact-levels",
    );
    expect_error(&["eval", "--table", "--episodes", "1", "--exact-levels", "0"], "--exact-levels");
    expect_error(&["plan", "examples/uni.json", "-o", &png, "--goal-layer", "under-walls"], "--goal-layer: the exact field has no network");
}

#[test]
fn flags_a_mode_does_not_read_are_refused() {
    expect_error(&["eval", "--table", "--episodes", "1", "--robust"], "--robust: not used with --table");
    expect_error(&["eval", "--table", "--episodes", "1", "--bound", "0.5"], "--bound");
    expect_error(&["eval", "--table", "--episodes", "1", "--field", "learned"], "--field");
    expect_error(&["eval", "examples/uni.json", "--episodes", "3"], "--episodes: not used with scenario files");
    expect_error(&["eval", "examples/uni.json", "--seed", "1", "--settings", "uni"], "--seed, --settings: not used");
    expect_error(&["eval", "--episodes", "1", "--methods", "bc"], "--methods: not used without --table");
    expect_error(&["eval", "--episodes", "1", "--picture-episode", "0"], "--picture-episode");
}

/// Write `bytes` to a temporary scenario file and return its path.
fn scenario_file(name: &str, bytes: &[u8]) -> String {
    let path = tmp(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

#[test]
fn a_file_with_a_utf8_bom_loads() {
    let mut bytes = b"\xEF\xBB\xBF".to_vec();
    bytes.extend_from_slice(&std::fs::read("examples/uni.json").unwrap());
    let path = scenario_file("bom.json", &bytes);
    let r = heatplan(&["plan", &path, "-o", &tmp("bom.png"), "--json"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

#[test]
fn scenario_errors_name_the_file_and_match_the_library() {
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("utf8.json", b"{\"name\": \"\xFF\"}".to_vec(), "offset 10"),
        ("shape.json", br#"{"name": "t", "size": 64, "goals": [[1, 2, 3]]}"#.to_vec(), "goals[0]"),
        ("key.json", br#"{"name": "t", "size": 64, "goals": [[32, 32]], "a.b[3]": 1}"#.to_vec(), "unknown field \"a.b[3]\""),
        (
            "goals.json",
            format!(r#"{{"name": "t", "size": 64, "goals": [{}]}}"#, vec!["[32, 32]"; 17].join(", ")).into_bytes(),
            "goals: at most 16 goals, got 17",
        ),
    ];
    for (name, bytes, needle) in cases {
        let path = scenario_file(name, &bytes);
        let lib = heatplan::scenario::load(&bytes).unwrap_err().to_string();
        assert!(lib.contains(needle), "{name}: library says {lib}");
        for args in [
            vec!["plan", path.as_str(), "-o", "unused.png"],
            vec!["eval", path.as_str()],
            vec!["render", path.as_str(), "-o", "unused.png"],
        ] {
            let r = heatplan(&args);
            assert_eq!(r.status.code(), Some(2), "{args:?}");
            let err = String::from_utf8_lossy(&r.stderr);
            assert!(err.contains(&format!("{path}: {lib}")), "{args:?}: expected '{path}: {lib}' in {err}");
            assert!(!err.contains("not JSON") && !err.contains("a.b.a.b") && !err.contains("panicked"), "{err}");
        }
    }
}

#[test]
fn a_start_rect_over_a_6px_corridor_plans_or_exits_2_within_a_second() {
    let mask: Vec<String> = (0..64).map(|y| if (29..35).contains(&y) { ".".repeat(64) } else { "#".repeat(64) }).collect();
    for (width_name, starts) in [("corridor-6.json", r#"{"rect": [10, 20, 40, 24]}"#), ("corridor-6-points.json", "[[20, 32], [40, 32]]")] {
        let json = format!(
            r#"{{"name": "c", "size": 64, "mask": {}, "goals": [[50, 32]], "starts": {starts}}}"#,
            serde_json::to_string(&mask).unwrap()
        );
        let path = scenario_file(width_name, json.as_bytes());
        let t = std::time::Instant::now();
        let r = heatplan(&["plan", &path, "-o", &tmp("corridor.png"), "--json"]);
        let secs = t.elapsed().as_secs_f64();
        assert!(matches!(r.status.code(), Some(0) | Some(2)), "{}", String::from_utf8_lossy(&r.stderr));
        assert!(secs < 1.0, "{width_name}: took {secs:.2} s");
        assert!(r.status.success(), "{width_name}: {}", String::from_utf8_lossy(&r.stderr));
    }
}

/// A reader that stops early (`heatplan eval | head`): the process ends as other Unix tools do,
/// by SIGPIPE, not with a panic in `println!`.
#[cfg(unix)]
#[test]
fn a_closed_stdout_ends_the_process_without_a_panic() {
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_heatplan"))
        .args(["eval", "examples/uni.json", "--field", "exact"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run heatplan");
    drop(child.stdout.take()); // closed before the evaluation prints its first line
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(out.status.signal(), Some(libc::SIGPIPE), "status {:?}: {stderr}", out.status);
}
