//! `heatplan train` from the command line: a run directory that holds a run is refused without
//! --resume, sizes and counts past their bounds are refused before any work, the flags' values
//! and warm starts are checked, a fine-tune keeps its network's goal layer, and the help names
//! what a retraining needs.

#[path = "common/cli.rs"]
mod cli_common;
use cli_common::{expect_error, heatplan, tmp};

/// A run of `steps` steps of a width-8 network (fast) in `run`, with `extra` flags; its weights
/// at `run/w.bpk`.
fn tiny_run(run: &str, steps: &str, extra: &[&str]) -> std::process::Output {
    let out = format!("{run}/w.bpk");
    let args = ["train", "--steps", steps, "--batch", "1", "--width", "8", "--val-maps", "1", "--quiet", "--run-dir", run, "--out", &out];
    heatplan(&[&args[..], extra].concat())
}

#[test]
fn a_run_directory_that_holds_a_run_is_resumed_or_refused_never_replaced() {
    let run = tmp("held");
    let _ = std::fs::remove_dir_all(&run);
    let r = tiny_run(&run, "1", &[]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let state = std::fs::read(format!("{run}/state.json")).unwrap();
    let r = tiny_run(&run, "1", &[]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("holds a run (a checkpoint at step 1)") && err.contains(&format!("--resume {run}")), "{err}");
    assert_eq!(std::fs::read(format!("{run}/state.json")).unwrap(), state, "the run is left as it was");
    // With --resume the same command continues it (extended by a step).
    let r = tiny_run(&run, "2", &["--resume", &run]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(String::from_utf8_lossy(&r.stderr).contains("finished 2 / 2 steps"));
    // --run-dir and --resume must name one directory.
    expect_error(&["train", "--run-dir", &tmp("other"), "--resume", &run], "name different run directories");
}

#[test]
fn sizes_and_counts_past_their_bounds_are_refused_before_any_work() {
    let run = tmp("bounds");
    let _ = std::fs::remove_dir_all(&run);
    let out = format!("{run}/w.bpk");
    let train = ["train", "--quiet", "--run-dir", &run, "--out", &out];
    for (flags, needle) in [
        (&["--width", "0"][..], "--width 0: expected 1 to 64"),
        (&["--width", "3"], "--width 3: must be a multiple of 8"),
        (&["--width", "12"], "--width 12: must be a multiple of 8"),
        (&["--width", "100000"], "--width 100000: expected 1 to 64"),
        (&["--batch", "100000"], "--batch 100000: expected 1 to 64"),
        (&["--batch", "0"], "--batch 0: expected 1 to 64"),
        (&["--width", "64", "--batch", "64"], "width x batch is at most 1024"),
        (&["--steps", "0"], "--steps 0"),
        (&["--val-maps", "0"], "--val-maps 0: validation needs at least 1 held-out map"),
        (&["--val-maps", "5000"], "--val-maps 5000: expected 1 to 1024"),
        (&["--mirror-equivariant", "--width", "8"], "--mirror-equivariant: width 8 with 8 groups"),
        (&["--minutes=-1"], "--minutes -1"),
        (&["--ckpt-minutes", "0"], "--ckpt-minutes 0"),
    ] {
        expect_error(&[&train[..], flags].concat(), needle);
    }
    assert!(!std::path::Path::new(&run).exists(), "nothing is created");
}

#[test]
fn warm_starts_and_loss_flags_are_checked() {
    // A network with 3 x 3 down-sampling (not mirror-equivariant) to warm-start from.
    let plain = tmp("plain-run");
    let _ = std::fs::remove_dir_all(&plain);
    let r = tiny_run(&plain, "1", &[]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let plain_weights = format!("{plain}/w.bpk");
    let (run, out) = (tmp("init-run"), tmp("init-run/w.bpk"));
    let _ = std::fs::remove_dir_all(&run);
    let train = ["train", "--steps", "1", "--quiet", "--run-dir", &run, "--out", &out, "--init"];
    expect_error(&[&train[..], &[plain_weights.as_str(), "--mirror-equivariant", "--width", "16"]].concat(), "drop --mirror-equivariant");
    // The output may not be the warm start's file.
    let onto_init = ["train", "--steps", "1", "--quiet", "--run-dir", &run, "--mirror-equivariant", "--far-head"];
    expect_error(&[&onto_init[..], &["--init", "pretrained/heat.bpk", "--out", "pretrained/heat.bpk"]].concat(), "is also an input");
    // A warm start whose down-sampling does not fit the run's network says which flag fits it.
    let (run, out) = (tmp("init-run"), tmp("init-run/w.bpk"));
    let train = ["train", "--steps", "1", "--quiet", "--run-dir", &run, "--out", &out, "--init"];
    expect_error(&[&train[..], &["pretrained/heat.bpk"]].concat(), "add --mirror-equivariant");
    expect_error(&[&train[..], &["does-not-exist.bpk", "--mirror-equivariant"]].concat(), "--init does-not-exist.bpk");
    // The shipped file has a far-field head: a run from it must have one too, and a head trained
    // alone needs the network it reads.
    expect_error(&[&train[..], &["pretrained/heat.bpk", "--mirror-equivariant"]].concat(), "(give --far-head)");
    expect_error(&["train", "--freeze-fields", "--steps", "1"], "--far-head");
    expect_error(&["train", "--far-head", "--freeze-fields", "--steps", "1"], "--init");
    expect_error(
        &[&train[..], &["pretrained/heat.bpk", "--mirror-equivariant", "--direction-weight", "0"]].concat(),
        "--direction-weight 0",
    );
    expect_error(&["train", "--close-goals", "0", "--direction-weight", "1", "--steps", "1"], "--close-goals 0");
    expect_error(&["train", "--close-goals", "14", "--steps", "1"], "only with --direction-weight or --close-goal-weight");
    expect_error(&["train", "--close-goal-weight", "1", "--steps", "1"], "--close-goals");
    expect_error(&["train", "--close-goals", "14", "--close-goal-weight", "-1", "--steps", "1"], "--close-goal-weight -1");
    expect_error(&[&train[..], &["pretrained/heat.bpk", "--mirror-equivariant", "--far-field-cap", "0"]].concat(), "--far-field-cap 0");
    expect_error(&["train", "--target", "gaussian", "--far-field-cap", "3", "--steps", "1"], "only the heat target has a far field");
    expect_error(&["train", "--shift-share", "1.5", "--steps", "1"], "--shift-share 1.5");
    expect_error(&["train", "--shift-max", "0", "--steps", "1"], "--shift-max 0");
    assert!(!std::path::Path::new(&out).exists(), "nothing is written");
}

#[test]
fn a_fine_tune_keeps_its_networks_goal_layer_unless_told() {
    // The shipped network sees walls over its goal markers; a fine-tune of it without
    // --goal-layer trains on such images too, and the flag overrides it.
    let layer_of = |name: &str, extra: &[&str]| {
        let (run, out) = (tmp(name), tmp(&format!("{name}/w.bpk")));
        let args = [
            "train",
            "--steps",
            "1",
            "--batch",
            "1",
            "--val-maps",
            "1",
            "--quiet",
            "--mirror-equivariant",
            "--far-head",
            "--init",
            "pretrained/heat.bpk",
            "--run-dir",
            &run,
            "--out",
            &out,
        ];
        let _ = std::fs::remove_dir_all(&run);
        let r = heatplan(&[&args[..], extra].concat());
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        let state: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(format!("{run}/state.json")).unwrap()).unwrap();
        state["config"]["unet"]["goal_layer"].as_str().unwrap().to_string()
    };
    assert_eq!(layer_of("ft-layer-kept", &[]), "under-walls");
    assert_eq!(layer_of("ft-layer-given", &["--goal-layer", "on-top"]), "on-top");
}

#[test]
fn the_help_names_what_a_retraining_needs() {
    let r = heatplan(&["train", "--help"]);
    assert!(r.status.success());
    let help = String::from_utf8_lossy(&r.stdout);
    for needle in [
        "scripts/train-heat.sh",
        "--resume",
        "--run-dir",
        "--init",
        "--mirror-equivariant",
        "--far-field-cap",
        "--far-head",
        "--freeze-fields",
        "--goal-layer",
        "--direction-weight",
        "--close-goals",
        "--target",
        "--export",
    ] {
        assert!(help.contains(needle), "train --help lacks {needle}:\n{help}");
    }
    for gone in ["--recur", "--reach", "--average", "--snapshots", "--door-weight", "--goal-ring-weight", "--mirror-share"] {
        assert!(!help.contains(gone), "train --help still offers {gone}");
    }
}
