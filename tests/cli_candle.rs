//! End to end: `momagraph perceive --backend candle` on the tiny random
//! Qwen2.5-VL checkpoint in qwen/tests/data/tiny. Random weights say
//! nonsense, so the run must load, generate, report the raw text and the
//! parse failure, and exit 1 cleanly (no panic, no partial JSON).

#![cfg(feature = "candle")]
#![allow(clippy::unwrap_used)] // helpers of a test binary: a failure should panic

use std::path::PathBuf;
use std::process::Command;

fn tiny() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("qwen/tests/data/tiny")
}

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_momagraph"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

#[test]
fn perceive_candle_runs_the_fixture_and_reports_the_parse_failure() {
    let ckpt = tiny().display().to_string();
    let img = tiny().join("scene.png").display().to_string();
    let (code, out, err) = run(&[
        "perceive",
        "--backend",
        "candle",
        "--checkpoint",
        &ckpt,
        "--images",
        &img,
        "--task",
        "open the drawer",
        "--max-new-tokens",
        "6",
        "--raw",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(out.is_empty(), "{out}");
    assert!(err.contains("candle:tiny: raw output"), "{err}");
    assert!(
        err.contains("the model stopped at the token limit"),
        "{err}"
    );
    assert!(err.contains("no task scene graph could be read"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn perceive_candle_json_holds_the_decoded_output() {
    let ckpt = tiny().display().to_string();
    let img = tiny().join("small.png").display().to_string();
    let args = [
        "perceive",
        "--backend",
        "candle",
        "--checkpoint",
        &ckpt,
        "--images",
        &img,
        &img,
        "--task",
        "t",
        "--max-new-tokens",
        "5",
        "--temperature",
        "0.8",
        "--seed",
        "7",
        "--json",
    ];
    let (code, out, _) = run(&args);
    assert_eq!(code, 1);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["backend"], "candle:tiny");
    assert!(v["graph"].is_null());
    assert!(v["output"].is_string());
    // Same seed, same sample.
    let (_, again, _) = run(&args);
    assert_eq!(out, again);
}

#[test]
fn perceive_candle_reports_a_bad_checkpoint() {
    let (code, _, err) = run(&[
        "perceive",
        "--backend",
        "candle",
        "--checkpoint",
        "/nonexistent/ckpt",
        "--task",
        "t",
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("/nonexistent/ckpt") && err.contains("not a directory"),
        "{err}"
    );
    let (code, _, err) = run(&["perceive", "--backend", "candle", "--task", "t"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--checkpoint"), "{err}");
}
