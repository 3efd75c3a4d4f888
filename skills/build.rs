//! Decides whether the Python reference-server tests run:
//! `cfg(momagraph_python)` when `python3` is on PATH or
//! `MOMAGRAPH_REQUIRE_PEERS=1` (then a missing python3 fails them);
//! otherwise they are reported as ignored. The library does not use it.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(momagraph_python)");
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-env-changed=PATH");
    println!("cargo::rerun-if-env-changed=MOMAGRAPH_REQUIRE_PEERS");
    let on_path = std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join("python3").is_file()));
    let required = std::env::var("MOMAGRAPH_REQUIRE_PEERS").is_ok_and(|v| v == "1");
    if on_path || required {
        println!("cargo::rustc-cfg=momagraph_python");
    }
}
