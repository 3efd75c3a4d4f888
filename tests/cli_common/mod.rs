//! Helpers shared by the command-line tests: repository paths and running
//! the built `momagraph` binary.

use std::path::PathBuf;
use std::process::Command;

/// A path in the repository, absolute.
pub fn p(rel: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join(rel)
        .display()
        .to_string()
}

/// Runs `momagraph ARGS`: exit code (-1 when killed by a signal), stdout, stderr.
pub fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_momagraph"))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot start momagraph: {e}"));
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
