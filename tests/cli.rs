//! The `heatplan` binary end to end: plan, render and eval on the example scenarios, and clear
//! errors (exit status 2, the field named) on bad input.

#[path = "common/cli.rs"]
mod cli_common;
use cli_common::{expect_error, heatplan, tmp};
use std::process::Command;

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
fn an_eval_report_names_the_network() {
    let args = ["eval", "--json", "--episodes", "1", "--samples", "10", "--settings", "uni", "--field", "learned"];
    let network = |extra: &[&str]| {
        let r = heatplan(&[&args[..], extra].concat());
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        serde_json::from_slice::<serde_json::Value>(&r.stdout).unwrap()["network"].clone()
    };
    let shipped = network(&[]);
    assert_eq!(shipped["weights"], serde_json::Value::Null);
    assert_eq!(shipped["goal_layer"], "under-walls", "the shipped network sees walls over its goal markers");
    assert_eq!(shipped["far_head"], true);
    let given = network(&["--weights", "pretrained/heat.bpk"]);
    assert_eq!(given["weights"], "pretrained/heat.bpk");
    assert_eq!(given["goal_layer"], "under-walls");
    let headless = network(&["--weights", "pretrained/heat.bpk", "--no-far-head"]);
    assert_eq!(headless["far_head"], false);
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
// Every flag read or refused, one validation path, nothing that hangs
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
    let headless = edited_weights("headless.bpk", |t| (!t.name.starts_with("far.")).then_some(t));
    expect_error(
        &["plan", "examples/uni.json", "-o", &png, "--field", "learned", "--weights", &headless, "--no-far-head"],
        "--no-far-head: this network has no far-field head",
    );
    expect_error(&["plan", "examples/uni.json", "-o", &png, "--no-far-head"], "--no-far-head: the exact field has no network");
    expect_error(&["eval", "--table", "--episodes", "1", "--no-far-head"], "--no-far-head");
    // The diagnostics of the learned field's experiments are not flags of plan and eval.
    for flag in ["--exact-levels", "--exact-direction-only", "--goal-layer", "--recur-iters", "--reach-iters"] {
        expect_error(&["plan", "examples/uni.json", "-o", &png, "--field", "learned", flag, "0"], &format!("unexpected argument '{flag}'"));
        expect_error(&["eval", "examples/uni.json", "--field", "learned", flag, "0"], &format!("unexpected argument '{flag}'"));
    }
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
        let lib = heatplan::io::scenario::load(&bytes).unwrap_err().to_string();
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

// ---------------------------------------------------------------------------------------------
// Weights checked before use, every count bounded, output files checked before the run and
// written whole or not at all

/// `pretrained/heat.bpk` with its tensors passed through `edit` (None drops one) and its
/// metadata kept, written to a temporary file.
fn edited_weights(name: &str, edit: impl Fn(burn_pack::Tensor) -> Option<burn_pack::Tensor>) -> String {
    let bytes = std::fs::read("pretrained/heat.bpk").unwrap();
    let reader = burn_pack::Reader::from_bytes(burn_pack::Bytes::from_bytes_vec(bytes)).unwrap();
    let metadata = reader.metadata().clone();
    let tensors: Vec<burn_pack::Tensor> = reader.into_tensors().unwrap().into_iter().filter_map(edit).collect();
    let mut writer = burn_pack::Writer::new(tensors);
    for (k, v) in &metadata {
        writer = writer.with_metadata(k, v);
    }
    let path = tmp(name);
    std::fs::write(&path, &writer.into_bytes().unwrap()[..]).unwrap();
    path
}

/// `pretrained/heat.bpk` with one byte string of its metadata replaced by another of the same
/// length.
fn patched_weights(name: &str, from: &[u8], to: &[u8]) -> String {
    let mut bytes = std::fs::read("pretrained/heat.bpk").unwrap();
    let at = bytes.windows(from.len()).position(|w| w == from).expect("the metadata holds the key");
    bytes[at..at + to.len()].copy_from_slice(to);
    let path = tmp(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

#[test]
fn a_baseline_weight_file_is_refused_as_another_field() {
    let png = tmp("kind.png");
    let plan = |field: &str, weights: &str| {
        let args = ["plan", "examples/uni.json", "-o", &png, "--particles", "10", "--field", field, "--weights", weights];
        args.map(String::from).to_vec()
    };
    let refused = |field: &str, weights: &str, needle: &str| {
        let args = plan(field, weights);
        expect_error(&args.iter().map(String::as_str).collect::<Vec<_>>(), needle);
    };
    refused(
        "learned",
        "pretrained/bc.bpk",
        "the weights of the behaviour-cloning baseline's policy (bc.bpk), not of the heat kernel's score field",
    );
    refused(
        "learned",
        "pretrained/gaussian.bpk",
        "the weights of the Gaussian-diffusion baseline's field (gaussian.bpk), not of the heat kernel's",
    );
    refused("learned-gaussian", "pretrained/heat.bpk", "the weights of the heat kernel's score field (heat.bpk), not of the Gaussian");
    expect_error(&["eval", "examples/uni.json", "--field", "learned", "--weights", "pretrained/bc.bpk"], "behaviour-cloning");
    // Each file is accepted as its own field.
    for (field, weights) in [("learned", "pretrained/heat.bpk"), ("learned-gaussian", "pretrained/gaussian.bpk")] {
        let args = plan(field, weights);
        let r = heatplan(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(r.status.success(), "{field} {weights}: {}", String::from_utf8_lossy(&r.stderr));
    }
    // The table's weight directory: a BC file under the heat field's name is refused before the run.
    let dir = tmp("kind-weights");
    std::fs::create_dir_all(&dir).unwrap();
    for (name, from) in [("heat.bpk", "bc.bpk"), ("gaussian.bpk", "gaussian.bpk"), ("bc.bpk", "bc.bpk")] {
        std::fs::copy(format!("pretrained/{from}"), format!("{dir}/{name}")).unwrap();
    }
    let out = tmp("kind-table");
    expect_error(&["eval", "--table", "--episodes", "1", "--samples", "5", "--weights-dir", &dir, "--out", &out], "behaviour-cloning");
    assert!(!std::path::Path::new(&out).join("results.md").exists(), "nothing is written");
}

#[test]
fn weights_that_do_not_fit_the_network_are_exit_2_not_a_panic() {
    let png = tmp("fit.png");
    let run = |weights: &str, needle: &str| {
        expect_error(&["plan", "examples/uni.json", "-o", &png, "--field", "learned", "--weights", weights], needle);
        expect_error(&["eval", "examples/uni.json", "--field", "learned", "--weights", weights], needle);
    };
    // A GroupNorm group count that does not divide the width 16, and one that is no count.
    run(&patched_weights("groups-5.bpk", b"fgroupsa8", b"fgroupsa5"), "groups = 5, which does not divide the network's width 16");
    run(&patched_weights("groups-0.bpk", b"fgroupsa8", b"fgroupsa0"), "groups = \"0\", not a positive count");
    // A tensor of another shape than the network's.
    let shape = edited_weights("shape.bpk", |t| {
        if t.name != "enc0.conv1.weight" {
            return Some(t);
        }
        let (name, dtype, _, id, bytes) = t.into_parts().unwrap();
        Some(burn_pack::Tensor::new(name, dtype, vec![16, 16, 1, 1], id, burn_pack::Bytes::from_bytes_vec(bytes[..16 * 16 * 2].to_vec())))
    });
    run(&shape, "cannot load the weights");
    // A missing tensor, a truncated file, and a file that is not weights at all.
    run(&edited_weights("missing.bpk", |t| (t.name != "out_conv.bias").then_some(t)), "missing");
    let bytes = std::fs::read("pretrained/heat.bpk").unwrap();
    let half = tmp("half.bpk");
    std::fs::write(&half, &bytes[..bytes.len() / 2]).unwrap();
    run(&half, "cannot read the weights");
    run("examples/uni.json", "cannot read the weights");
}

#[cfg(unix)]
#[test]
fn weights_from_an_endless_file_fail_fast() {
    let t = std::time::Instant::now();
    expect_error(
        &["plan", "examples/uni.json", "-o", &tmp("zero.png"), "--field", "learned", "--weights", "/dev/zero"],
        "--weights /dev/zero: larger than 67108864 bytes (params::MAX_WEIGHTS_BYTES)",
    );
    assert!(t.elapsed().as_secs_f64() < 5.0, "took {:?}", t.elapsed());
    expect_error(&["bench", "--runs", "1", "--weights", "/dev/zero"], "params::MAX_WEIGHTS_BYTES");
}

#[test]
fn the_work_of_a_run_is_bounded_before_it_starts() {
    let png = tmp("work.png");
    let t = std::time::Instant::now();
    expect_error(
        &["plan", "examples/uni.json", "-o", &png, "--particles", "100000", "--iters-per-level", "10000"],
        "--particles 100000 x 100000 iterations = 10000000000 particle-iterations; at most 100000000 (params::MAX_PARTICLE_ITERS)",
    );
    expect_error(&["eval", "examples/uni.json", "--samples", "100000", "--iters-per-level", "1000"], "params::MAX_PARTICLE_ITERS");
    expect_error(
        &["eval", "--episodes", "1", "--samples", "100000", "--iters-per-level", "1000"],
        "--settings uni,multi,unreachable: --samples 100000",
    );
    expect_error(&["eval", "--episodes", "100001"], "--episodes: must be in 1..=100000 (params::MAX_EPISODES)");
    // On a 512 x 512 map the iterations per level grow 8 times with the size: the cap holds after that.
    let big = scenario_file("big.json", br#"{"version": 2, "name": "big", "size": 512, "obstacles": [], "goals": [[100, 100]]}"#);
    expect_error(
        &["plan", &big, "-o", &png, "--iters-per-level", "2000"],
        "--iters-per-level 2000 runs 16000 iterations per level on this 512 x 512 map (8.00 x for its size); at most 10000",
    );
    expect_error(&["eval", &big, "--samples", "20000"], "--samples 20000 x 8000 iterations");
    assert!(t.elapsed().as_secs_f64() < 10.0, "the refusals took {:?}", t.elapsed());
    // Just under the bounds, a run goes ahead.
    let r = heatplan(&["plan", "examples/uni.json", "-o", &png, "--particles", "10", "--iters-per-level", "10000", "--json"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

#[test]
fn negative_values_are_refused_naming_the_flag() {
    let png = tmp("neg.png");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["plan", "examples/uni.json", "-o", &png, "--particles", "-1"], "--particles"),
        (vec!["plan", "examples/uni.json", "-o", &png, "--seed", "-1"], "--seed"),
        (vec!["plan", "examples/uni.json", "-o", &png, "--radius", "-2"], "--radius"),
        (vec!["plan", "examples/uni.json", "-o", &png, "--iters-per-level", "-5"], "--iters-per-level"),
        (vec!["eval", "--episodes", "-1"], "--episodes"),
        (vec!["eval", "--samples", "-10"], "--samples"),
        (vec!["eval", "--table", "--picture-episode", "-1"], "--picture-episode"),
        (vec!["render", "examples/uni.json", "-o", &png, "--scale", "-2"], "--scale"),
    ];
    for (args, flag) in cases {
        let r = heatplan(&args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("invalid value '-") && err.contains(flag) && err.contains("must not be negative"), "{args:?}: {err}");
        assert!(!err.contains("unexpected argument"), "{args:?}: {err}");
    }
    // Real-valued flags take the negative value and their range check names them.
    for (flag, value) in
        [("--eps", "-1"), ("--k1", "-0.6"), ("--k2", "-0.4"), ("--drift-clip", "-1"), ("--wall-push", "-0.5"), ("--wall-margin", "-3")]
    {
        expect_error(&["plan", "examples/uni.json", "-o", &png, flag, value], &format!("{flag}: "));
    }
    expect_error(&["plan", "examples/uni.json", "-o", &png, "--particles", "1.5"], "not a whole number");
}

#[cfg(unix)]
#[test]
fn outputs_are_checked_before_the_run() {
    let dir = tmp("outputs");
    std::fs::create_dir_all(&dir).unwrap();
    // A link as the picture: refused, and the file it points to is untouched.
    let target = format!("{dir}/target.png");
    std::fs::write(&target, b"keep").unwrap();
    let link = format!("{dir}/link.png");
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink(&target, &link).unwrap();
    expect_error(&["plan", "examples/uni.json", "-o", &link], "-o: ");
    expect_error(&["render", "examples/uni.json", "-o", &link], "symbolic link");
    assert_eq!(std::fs::read(&target).unwrap(), b"keep");
    // The scenario itself (a JSON file named .png) as the output.
    let scene = format!("{dir}/scene.png");
    std::fs::copy("examples/uni.json", &scene).unwrap();
    expect_error(&["plan", &scene, "-o", &scene], "is also an input of this run");
    expect_error(&["render", &scene, "-o", &scene], "is also an input of this run");
    assert_eq!(std::fs::read(&scene).unwrap(), std::fs::read("examples/uni.json").unwrap());
    // A picture format the build does not write, and a missing directory, before any work.
    expect_error(&["plan", "examples/uni.json", "-o", &format!("{dir}/plan.txt")], "not a picture file");
    expect_error(&["plan", "examples/uni.json", "-o", &format!("{dir}/no-such-dir/plan.png")], "no-such-dir");
    // An exported episode's file that is a link: refused before the first episode runs.
    let export = format!("{dir}/export");
    std::fs::create_dir_all(&export).unwrap();
    let episode_link = format!("{export}/multi-001.json");
    let _ = std::fs::remove_file(&episode_link);
    std::os::unix::fs::symlink(&target, &episode_link).unwrap();
    expect_error(&["eval", "--episodes", "2", "--samples", "5", "--export-episodes", &export], "--export-episodes: ");
    assert!(!std::path::Path::new(&format!("{export}/uni-000.json")).exists(), "no episode ran");
    // The table's report file as a link.
    let report = format!("{dir}/report");
    std::fs::create_dir_all(&report).unwrap();
    let results = format!("{report}/results.md");
    let _ = std::fs::remove_file(&results);
    std::os::unix::fs::symlink(&target, &results).unwrap();
    expect_error(&["eval", "--table", "--episodes", "1", "--samples", "5", "--methods", "bc", "--out", &report], "--out: ");
    assert_eq!(std::fs::read(&target).unwrap(), b"keep");
}

/// Run heatplan with a file-size limit of `bytes` (heatplan ignores SIGXFSZ, so a write past it
/// fails with EFBIG instead of killing the process).
#[cfg(unix)]
fn heatplan_with_file_limit(args: &[&str], bytes: u64) -> std::process::Output {
    use std::os::unix::process::CommandExt;
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_heatplan"));
    cmd.args(args).current_dir(env!("CARGO_MANIFEST_DIR"));
    // SAFETY: only async-signal-safe calls between fork and exec.
    unsafe {
        cmd.pre_exec(move || {
            let limit = libc::rlimit { rlim_cur: bytes as libc::rlim_t, rlim_max: bytes as libc::rlim_t };
            libc::setrlimit(libc::RLIMIT_FSIZE, &limit);
            Ok(())
        });
    }
    cmd.output().expect("run heatplan")
}

#[cfg(unix)]
#[test]
fn a_failed_write_leaves_the_old_file() {
    let dir = tmp("failed-write");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let entries = || {
        let mut v: Vec<String> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    };
    let png = format!("{dir}/plan.png");
    std::fs::write(&png, b"the old picture").unwrap();
    let r = heatplan_with_file_limit(&["plan", "examples/uni.json", "-o", &png, "--particles", "10"], 1000);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains("cannot write") && !err.contains("panicked"), "{err}");
    assert_eq!(std::fs::read(&png).unwrap(), b"the old picture");
    assert_eq!(entries(), vec!["plan.png"], "no temporary file is left");
    // An exported episode likewise.
    let export = format!("{dir}/export");
    std::fs::create_dir_all(&export).unwrap();
    let old = format!("{export}/uni-000.json");
    std::fs::write(&old, b"{}").unwrap();
    let r =
        heatplan_with_file_limit(&["eval", "--episodes", "1", "--samples", "5", "--settings", "uni", "--export-episodes", &export], 1000);
    assert_eq!(r.status.code(), Some(2), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(std::fs::read(&old).unwrap(), b"{}");
    // Without the limit the same runs write their files.
    let r = heatplan(&["plan", "examples/uni.json", "-o", &png, "--particles", "10"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(image::open(&png).is_ok());
}

#[test]
fn a_scenario_name_is_printed_with_its_control_characters_escaped() {
    let path = scenario_file(
        "escape.json",
        br#"{"name": "red\u001b[31m\u0007bell", "size": 64, "obstacles": [], "goals": [[30, 30]], "particles": 10}"#,
    );
    let r = heatplan(&["plan", &path, "-o", &tmp("escape.png")]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let out = String::from_utf8_lossy(&r.stdout);
    assert!(out.contains(r"scenario      red\u{1b}[31m\u{7}bell"), "{out}");
    assert!(!out.contains('\u{1b}') && !out.contains('\u{7}'), "{out}");
}
