//! Decides whether the recording read-back test runs:
//! `cfg(momagraph_rerun_peer)` when the pinned rerun venv
//! (`scripts/rerun-venv.sh`) is installed or `MOMAGRAPH_REQUIRE_PEERS=1`;
//! otherwise it is reported as ignored. The library does not use the flag.

#[path = "tests/peer/venv.rs"]
mod venv;

fn main() {
    venv::emit_build_directives("build.rs", "tests/peer/venv.rs");
}
