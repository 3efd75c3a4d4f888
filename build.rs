//! Decides whether the peer tests run: `cfg(momagraph_peers)` when the
//! pinned peer venv (`scripts/peers.sh`) is installed or
//! `MOMAGRAPH_REQUIRE_PEERS=1`; otherwise those tests are reported as
//! ignored. The binary itself does not use the flag.

#[path = "planner/tests/peers/venv.rs"]
mod venv;

fn main() {
    venv::emit_build_directives("build.rs", "planner/tests/peers/venv.rs");
}
