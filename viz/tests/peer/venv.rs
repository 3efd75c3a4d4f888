//! Finding the pinned rerun venv of `scripts/rerun-venv.sh` (PyPI
//! `rerun-sdk==0.36.3`: the `rerun` command and the Python SDK).
//!
//! One implementation, included by `viz/build.rs` (which sets
//! `cfg(momagraph_rerun_peer)`) and by the test that reads a recording back.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The venv folder: `$MOMAGRAPH_RERUN_VENV`, else
/// `$HOME/.cache/momagraph-rerun-venv`; `None` when neither is set.
pub fn venv_dir() -> Option<PathBuf> {
    std::env::var_os("MOMAGRAPH_RERUN_VENV")
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/momagraph-rerun-venv"))
        })
}

/// The venv's Python and `rerun` command, when both are there.
pub fn rerun_in(venv: &Path) -> Option<(PathBuf, PathBuf)> {
    let python = venv.join("bin/python");
    let rerun = venv.join("bin/rerun");
    (python.is_file() && rerun.is_file()).then_some((python, rerun))
}

/// Whether a missing venv must fail the tests (`MOMAGRAPH_REQUIRE_PEERS=1`,
/// as `.ci/run` sets) instead of leaving them ignored.
pub fn peers_required() -> bool {
    std::env::var("MOMAGRAPH_REQUIRE_PEERS").is_ok_and(|v| v == "1")
}

/// Where the venv was looked for, for error messages.
pub fn where_looked() -> String {
    match venv_dir() {
        Some(v) => format!("{}/bin/{{python,rerun}}", v.display()),
        None => "nowhere: neither MOMAGRAPH_RERUN_VENV nor HOME is set".to_string(),
    }
}

/// Build-script part: `cfg(momagraph_rerun_peer)` when the venv is
/// installed or required, so the test is `ignored` otherwise.
pub fn emit_build_directives(script: &str, finder: &str) {
    println!("cargo::rustc-check-cfg=cfg(momagraph_rerun_peer)");
    println!("cargo::rerun-if-changed={script}");
    println!("cargo::rerun-if-changed={finder}");
    for var in ["MOMAGRAPH_RERUN_VENV", "HOME", "MOMAGRAPH_REQUIRE_PEERS"] {
        println!("cargo::rerun-if-env-changed={var}");
    }
    let found = venv_dir().and_then(|v| rerun_in(&v));
    if let Some((_, rerun)) = &found {
        println!("cargo::rerun-if-changed={}", rerun.display());
    }
    if found.is_some() || peers_required() {
        println!("cargo::rustc-cfg=momagraph_rerun_peer");
    }
}
