//! Finding the pinned peer venv of `scripts/peers.sh` (Fast Downward from
//! PyPI `up-fast-downward`), whatever Python version it was made with.
//!
//! One implementation, included by the build scripts that decide whether the
//! peer tests run (`cfg(momagraph_peers)`) and by the tests that run a peer.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The venv folder: `$MOMAGRAPH_VENV`, else `$HOME/.cache/momagraph-venv`;
/// `None` when neither variable is set.
pub fn venv_dir() -> Option<PathBuf> {
    std::env::var_os("MOMAGRAPH_VENV")
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/momagraph-venv"))
        })
}

/// The venv's Python and the Fast Downward driver in its
/// `lib/python3.*/site-packages` (the newest Python when there are several).
pub fn fast_downward_in(venv: &Path) -> Option<(PathBuf, PathBuf)> {
    let python = venv.join("bin/python");
    if !python.is_file() {
        return None;
    }
    let mut drivers: Vec<PathBuf> = std::fs::read_dir(venv.join("lib"))
        .ok()?
        .filter_map(|e| e.ok())
        .map(|e| {
            e.path()
                .join("site-packages/up_fast_downward/downward/fast-downward.py")
        })
        .filter(|d| d.is_file())
        .collect();
    drivers.sort();
    drivers.pop().map(|d| (python, d))
}

/// Whether a missing peer must fail the tests (`MOMAGRAPH_REQUIRE_PEERS=1`,
/// as `.ci/run` sets) instead of leaving them ignored.
pub fn peers_required() -> bool {
    std::env::var("MOMAGRAPH_REQUIRE_PEERS").is_ok_and(|v| v == "1")
}

/// A description of where the driver was looked for, for error messages.
pub fn where_looked() -> String {
    match venv_dir() {
        Some(v) => format!(
            "{}/lib/python3.*/site-packages/up_fast_downward/downward/fast-downward.py",
            v.display()
        ),
        None => "nowhere: neither MOMAGRAPH_VENV nor HOME is set".to_string(),
    }
}

/// Build-script part: prints the cargo directives that set
/// `cfg(momagraph_peers)` when the peers are installed or required, so the
/// peer tests are `ignored` (and counted so in the test summary) otherwise.
/// `script` and `finder` are the paths of the build script and this file.
pub fn emit_build_directives(script: &str, finder: &str) {
    println!("cargo::rustc-check-cfg=cfg(momagraph_peers)");
    println!("cargo::rerun-if-changed={script}");
    println!("cargo::rerun-if-changed={finder}");
    for var in ["MOMAGRAPH_VENV", "HOME", "MOMAGRAPH_REQUIRE_PEERS"] {
        println!("cargo::rerun-if-env-changed={var}");
    }
    let found = venv_dir().and_then(|v| fast_downward_in(&v));
    if let Some((_, driver)) = &found {
        // A venv removed later makes the tests ignored again.
        println!("cargo::rerun-if-changed={}", driver.display());
    }
    if found.is_some() || peers_required() {
        println!("cargo::rustc-cfg=momagraph_peers");
    }
}
