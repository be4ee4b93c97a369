//! Helpers of the tests that run the `heatplan` binary.
#![allow(dead_code)]

use std::process::Command;

/// Run `heatplan ARGS` in the crate's directory.
pub fn heatplan(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_heatplan")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().expect("run heatplan")
}

/// A path named `name` in this test binary's own temporary directory.
pub fn tmp(name: &str) -> String {
    let dir = std::env::temp_dir().join(format!("heatplan-{}-{}", env!("CARGO_CRATE_NAME"), std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name).to_string_lossy().into_owned()
}

/// `heatplan ARGS` fails with exit status 2 and a message holding `needle`, without a panic.
pub fn expect_error(args: &[&str], needle: &str) {
    let r = heatplan(args);
    assert_eq!(r.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&r.stderr));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains(needle), "{args:?}: expected '{needle}' in: {err}");
    assert!(!err.contains("panicked"), "{err}");
}
