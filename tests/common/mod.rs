//! Helpers shared by the command-line test binaries (each declares `mod common;`).
// Every binary uses its own subset.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// The repository root (bundled cases are under `cases/`).
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs the softjet binary with `args` to completion.
pub fn softjet(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_softjet"))
        .args(args)
        .output()
        .expect("the softjet binary runs")
}

/// The standard error of a finished run, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh scratch folder unique to one test (`suite` names the test binary, so that binaries
/// running at the same time never share one).
pub fn scratch_in(suite: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("softjet-{suite}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
