//! End-to-end tests of `momagraph score` and `momagraph perceive`: exit codes
//! and output, with the replay backend and an OpenAI-compatible server on
//! 127.0.0.1.

#![allow(clippy::unwrap_used)] // helpers of a test binary: a failure should panic

use std::io::{Read, Write};
use std::net::TcpListener;
use std::path::PathBuf;
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn data(name: &str) -> String {
    root()
        .join("tests/data/vlm")
        .join(name)
        .display()
        .to_string()
}

fn run_env(args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_momagraph"));
    cmd.args(args);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let Output {
        status,
        stdout,
        stderr,
    } = cmd.output().unwrap();
    (
        status.code().unwrap_or(-1),
        String::from_utf8(stdout).unwrap(),
        String::from_utf8(stderr).unwrap(),
    )
}

fn run(args: &[&str]) -> (i32, String, String) {
    run_env(args, &[])
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("momagraph-cli-vlm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn score_reproduces_the_worked_example() {
    let (code, out, err) = run(&[
        "score",
        "--pred",
        &data("toaster_pred.txt"),
        "--gt",
        &data("toaster_gt.json"),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("action   0.0000"), "{out}");
    assert!(out.contains("nodes    0.6667"), "{out}");
    assert!(out.contains("edges    0.7500"), "{out}");
    assert!(out.contains("format   1.0000"), "{out}");
    assert!(out.contains("overall  0.5778"), "{out}");
}

#[test]
fn score_json() {
    let (code, out, _) = run(&[
        "score",
        "--pred",
        &data("toaster_pred.txt"),
        "--gt",
        &data("toaster_gt.json"),
        "--json",
        "--length",
        "1792",
    ]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    // Length 1792 is halfway through the buffer: −0.5, so 0.5778 − 0.25.
    assert_eq!(v["length"], -0.5);
    assert!(
        (v["overall"].as_f64().unwrap() - 0.327778).abs() < 1e-5,
        "{v}"
    );
    assert_eq!(v["length_unit"], "chars/4");
}

#[test]
fn score_batch_writes_one_line_per_input_line() {
    let gt: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(data("toaster_gt.json")).unwrap()).unwrap();
    let pred = std::fs::read_to_string(data("toaster_pred.txt")).unwrap();
    let input = scratch("batch.jsonl");
    std::fs::write(
        &input,
        format!(
            "{}\n{}\n",
            serde_json::json!({"id": "a", "pred": pred, "gt": gt}),
            serde_json::json!({"id": "b", "pred": "no answer", "gt": gt})
        ),
    )
    .unwrap();
    let out = scratch("scores.jsonl");
    let (code, stdout, err) = run(&[
        "score",
        "--batch",
        input.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.is_empty());
    assert!(
        err.contains("scored 2 lines (0 could not be scored)"),
        "{err}"
    );
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2);
    assert_eq!(lines[0]["id"], "a");
    assert!((lines[0]["overall"].as_f64().unwrap() - 0.577778).abs() < 1e-5);
    assert_eq!(lines[1]["overall"], 0.0);
}

#[test]
fn score_missing_file_exits_one_with_the_name() {
    let (code, _, err) = run(&[
        "score",
        "--pred",
        "/nonexistent/pred.txt",
        "--gt",
        &data("toaster_gt.json"),
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("/nonexistent/pred.txt"), "{err}");
    let (code, _, _) = run(&["score", "--pred", "x"]);
    assert_eq!(code, 2, "usage error without --gt");
}

#[test]
fn perceive_replay_prints_the_graph_and_plans() {
    let args = [
        "perceive",
        "--backend",
        "replay",
        "--responses",
        &data("toaster_pred.txt"),
        "--task",
        "Power on the toaster.",
    ];
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    let g: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(g["nodes"].as_array().unwrap().len(), 3);
    assert!(err.contains("3 nodes, 1 edges, valid"), "{err}");
    let mut with_plan = args.to_vec();
    with_plan.push("--plan");
    let (code, out, err) = run(&with_plan);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("(plug-in toaster electric-outlet"), "{out}");
    assert!(out.contains("; cost = "), "{out}");
}

#[test]
fn perceive_replay_without_a_graph_exits_one() {
    let f = scratch("garbage.txt");
    std::fs::write(&f, "I do not know.").unwrap();
    let (code, _, err) = run(&[
        "perceive",
        "--backend",
        "replay",
        "--responses",
        f.to_str().unwrap(),
        "--task",
        "t",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("no task scene graph"), "{err}");
}

/// One-shot server: answers every connection with `status` and `body`.
fn serve(status: u16, body: String, connections: usize) -> String {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let url = format!("http://{}/v1", l.local_addr().unwrap());
    std::thread::spawn(move || {
        for _ in 0..connections {
            let Ok((mut s, _)) = l.accept() else { return };
            let mut buf = Vec::new();
            let mut tmp = [0u8; 65536];
            // Read until the JSON body's closing brace arrived (bounded by the client's time-out).
            while let Ok(n) = s.read(&mut tmp) {
                if n == 0 {
                    break;
                }
                buf.extend_from_slice(&tmp[..n]);
                if buf.ends_with(b"}") {
                    break;
                }
            }
            let _ = write!(
                s,
                "HTTP/1.1 {status} X\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
                body.len()
            );
        }
    });
    url
}

#[test]
fn perceive_openai_over_loopback() {
    let answer = std::fs::read_to_string(data("toaster_pred.txt")).unwrap();
    let body =
        serde_json::json!({"choices": [{"message": {"content": answer}, "finish_reason": "stop"}]})
            .to_string();
    let url = serve(200, body, 1);
    let img = scratch("view.png");
    std::fs::write(&img, [137u8, 80, 78, 71]).unwrap();
    let (code, out, err) = run(&[
        "perceive",
        "--backend",
        "openai",
        "--base-url",
        &url,
        "--model",
        "momagraph-r1",
        "--images",
        img.to_str().unwrap(),
        "--task",
        "Power on the toaster.",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["valid"], true);
    assert_eq!(v["backend"], "openai:momagraph-r1");
}

#[test]
fn perceive_openai_error_never_shows_the_key() {
    let key = "sk-live-DO-NOT-PRINT-42";
    // The server echoes the key in its error body; two attempts (one retry).
    let url = serve(500, format!("{{\"error\": \"rejected {key}\"}}"), 2);
    let (code, out, err) = run_env(
        &[
            "perceive",
            "--backend",
            "openai",
            "--base-url",
            &url,
            "--model",
            "m",
            "--api-key-env",
            "MG_TEST_KEY",
            "--retries",
            "1",
            "--timeout",
            "5",
            "--task",
            "t",
        ],
        &[("MG_TEST_KEY", key)],
    );
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("answered 500 (after 2 attempts)"), "{err}");
    assert!(err.contains("rejected ***"), "{err}");
    assert!(!err.contains(key) && !out.contains(key), "{err}");
}

fn bench_args(quality: &str, results: &str, mode: &str) -> Vec<String> {
    let root = root();
    vec![
        "bench".into(),
        root.join("examples/bench/items.jsonl")
            .display()
            .to_string(),
        "--backend".into(),
        "replay".into(),
        "--responses".into(),
        root.join(format!("examples/bench/replay/{quality}.jsonl"))
            .display()
            .to_string(),
        "--results".into(),
        results.into(),
        "--mode".into(),
        mode.into(),
        "--json".into(),
    ]
}

fn run_strings(args: &[String]) -> (i32, String, String) {
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    run(&refs)
}

#[test]
fn bench_builtin_set_orders_the_replay_qualities() {
    let mut rates = Vec::new();
    for q in ["good", "mixed", "poor"] {
        let results = scratch(&format!("bench-{q}.jsonl"));
        let _ = std::fs::remove_file(&results);
        let (code, out, err) = run_strings(&bench_args(
            q,
            results.to_str().unwrap(),
            "graph-then-answer",
        ));
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["summary"]["overall"]["items"], 40);
        assert_eq!(v["summary"]["tiers"].as_object().unwrap().len(), 4);
        assert_eq!(v["summary"]["capabilities"].as_object().unwrap().len(), 4);
        let correct = v["summary"]["overall"]["correct"].as_u64().unwrap();
        rates.push(correct);
    }
    // The good replay is right on every item; the others are worse, in order.
    assert_eq!(rates[0], 40, "{rates:?}");
    assert!(rates[0] > rates[1] && rates[1] > rates[2], "{rates:?}");
}

#[test]
fn a_killed_bench_resumes_without_redoing_items() {
    let results = scratch("bench-resume.jsonl");
    let _ = std::fs::remove_file(&results);
    let args = bench_args("mixed", results.to_str().unwrap(), "direct");
    let (code, full, err) = run_strings(&args);
    assert_eq!(code, 0, "{err}");
    // Simulate a kill after 10 items, in the middle of writing the 11th line.
    let text = std::fs::read_to_string(&results).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 40);
    let cut = format!(
        "{}\n{}",
        lines[..10].join("\n"),
        &lines[10][..lines[10].len() / 2]
    );
    std::fs::write(&results, cut).unwrap();
    // The 10 complete lines must survive unchanged; the cut one is redone.
    let (code, again, err) = run_strings(&args);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("40 items: 10 from"), "{err}");
    assert!(err.contains("30 run now"), "{err}");
    let after = std::fs::read_to_string(&results).unwrap();
    assert_eq!(after.lines().count(), 40);
    assert_eq!(
        after.lines().take(10).collect::<Vec<_>>(),
        lines[..10].to_vec()
    );
    // Same summary as the uninterrupted run.
    let s = |o: &str| serde_json::from_str::<serde_json::Value>(o).unwrap()["summary"].clone();
    assert_eq!(s(&full), s(&again));
    // A third run has nothing left to do.
    let (_, _, err) = run_strings(&args);
    assert!(
        err.contains("40 items: 40 from") && err.contains("0 run now"),
        "{err}"
    );
}
