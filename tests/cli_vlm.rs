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

/// A graph answer of the built-in scenes' shape, as a model prints it.
fn graph_answer(task: &str, nodes: &[&str], edges: &str, action: &str, function: &str) -> String {
    let nodes: Vec<String> = nodes.iter().map(|n| format!("\"{n}\"")).collect();
    format!(
        "Looking at the views.\nAnswer: {{\"task_instruction\": \"{task}\", \"nodes\": [{}], \
         \"edges\": [{edges}], \"action_type\": \"{action}\", \"function_type\": \"{function}\"}}",
        nodes.join(", ")
    )
}

#[test]
fn graph_then_plan_outcomes_per_item() {
    let worlds = root().join("examples/bench/worlds");
    let world = |name: &str| worlds.join(name).display().to_string();
    let toaster_edge = r#"{"functional_relationship": "power_by", "object1": "electric outlet", "object2": "toaster", "spatial_relations": ["higher_than", "close"]}"#;
    let toaster = graph_answer(
        "Power on the toaster.",
        &["electric outlet", "toaster"],
        toaster_edge,
        "insert",
        "power_supply",
    );
    let items = [
        // The right graph: plugging the toaster in reaches the true goal.
        (
            "good",
            "Power on the toaster.",
            Some("scene0_power_on_the_toaster.json"),
            toaster.clone(),
        ),
        // No edge from the remote to the TV: nothing in the graph can turn
        // the TV on, so there is no plan (or the run stops), never success.
        (
            "no-edge",
            "Turn on the TV.",
            Some("scene1_turn_on_the_tv.json"),
            graph_answer(
                "Turn on the TV.",
                &["remote control", "tv"],
                "",
                "press",
                "device_control",
            ),
        ),
        // Cut off inside the JSON: not well formed, a format failure.
        (
            "cut",
            "Power on the toaster.",
            Some("scene0_power_on_the_toaster.json"),
            toaster[..toaster.find("\"object2\"").unwrap()].to_string(),
        ),
        // The graph has no door state: the planner takes the door for not
        // open, i.e. done, and acts not at all; the world's door stays open.
        (
            "believed-done",
            "Close the microwave.",
            Some("scene8_close_the_microwave.json"),
            graph_answer(
                "Close the microwave.",
                &["microwave door", "microwave"],
                r#"{"functional_relationship": "open_or_close", "object1": "microwave door", "object2": "microwave", "spatial_relations": ["touching"]}"#,
                "push",
                "open_close_control",
            ),
        ),
        // The sofa the graph names as the TV's trigger is not in the world:
        // pressing it fails, and the loop stops safely.
        (
            "wrong-trigger",
            "Turn on the TV.",
            Some("scene1_turn_on_the_tv.json"),
            graph_answer(
                "Turn on the TV.",
                &["sofa", "tv"],
                r#"{"functional_relationship": "control", "object1": "sofa", "object2": "tv", "spatial_relations": ["far"]}"#,
                "press",
                "device_control",
            ),
        ),
        // No world to run in.
        (
            "nowhere",
            "Turn up the air conditioner.",
            None,
            toaster.clone(),
        ),
    ];
    let items_path = scratch("plan-items.jsonl");
    let replay_path = scratch("plan-replay.jsonl");
    let results = scratch("plan-results.jsonl");
    let _ = std::fs::remove_file(&results);
    let (mut it, mut rp) = (String::new(), String::new());
    for (idx, task, w, output) in &items {
        let mut item = serde_json::json!({"idx": idx, "images": [], "task_instruction": task,
            "question": "q", "options": ["a", "b"], "correct_answer": "A", "tier": "T1"});
        if let Some(w) = w {
            item["world"] = serde_json::json!(world(w));
        }
        it.push_str(&format!("{item}\n"));
        rp.push_str(&format!(
            "{}\n",
            serde_json::json!({"id": format!("{idx}:graph"), "output": output})
        ));
    }
    std::fs::write(&items_path, it).unwrap();
    std::fs::write(&replay_path, rp).unwrap();
    let args = [
        "bench",
        items_path.to_str().unwrap(),
        "--backend",
        "replay",
        "--responses",
        replay_path.to_str().unwrap(),
        "--mode",
        "graph-then-plan",
        "--results",
        results.to_str().unwrap(),
        "--json",
    ];
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&results)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let by = |idx: &str| lines.iter().find(|l| l["idx"] == idx).unwrap().clone();
    let outcome = |idx: &str| by(idx)["outcome"].as_str().unwrap().to_string();
    assert_eq!(outcome("good"), "success", "{:?}", by("good"));
    // Same nodes, edge and action as the world: every term 1, short output.
    assert_eq!(by("good")["reward"]["overall"], 1.0);
    assert_eq!(by("good")["is_correct"], true);
    let no_edge = outcome("no-edge");
    assert!(
        no_edge == "not-planned" || no_edge == "safe-stop",
        "{:?}",
        by("no-edge")
    );
    // R_nodes 1, R_action 1, R_edges 0 (the world has an edge): 0.8·2/3 + 0.2.
    let r = by("no-edge")["reward"]["overall"].as_f64().unwrap();
    assert!((r - (0.8 * 2.0 / 3.0 + 0.2)).abs() < 1e-9, "{r}");
    assert_eq!(outcome("cut"), "format-failure");
    assert_eq!(by("cut")["reward"]["format"], 0.0);
    assert_eq!(
        outcome("believed-done"),
        "goal-not-reached",
        "{:?}",
        by("believed-done")
    );
    assert_eq!(
        outcome("wrong-trigger"),
        "safe-stop",
        "{:?}",
        by("wrong-trigger")
    );
    assert_eq!(outcome("nowhere"), "no-world");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let o = &v["summary"]["overall"];
    assert_eq!(
        (
            o["items"].as_u64(),
            o["success"].as_u64(),
            o["no_world"].as_u64()
        ),
        (Some(6), Some(1), Some(1))
    );
    assert_eq!(o["format_failure"], 1);
    // A second run resumes every item.
    let (code, again, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("6 items: 6 from") && err.contains("0 run now"),
        "{err}"
    );
    let s = |o: &str| serde_json::from_str::<serde_json::Value>(o).unwrap()["summary"].clone();
    assert_eq!(s(&out), s(&again));
}

#[test]
fn bench_builtin_set_runs_graph_then_plan() {
    let mut successes = Vec::new();
    for q in ["good", "mixed", "poor"] {
        let results = scratch(&format!("bench-plan-{q}.jsonl"));
        let _ = std::fs::remove_file(&results);
        let (code, out, err) =
            run_strings(&bench_args(q, results.to_str().unwrap(), "graph-then-plan"));
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let o = &v["summary"]["overall"];
        assert_eq!(o["items"], 40);
        // The air conditioner's four items have no world.
        assert_eq!(o["no_world"], 4);
        assert_eq!(v["summary"]["tiers"].as_object().unwrap().len(), 4);
        successes.push((
            o["success"].as_u64().unwrap(),
            o["format_failure"].as_u64().unwrap(),
        ));
    }
    // Good: every graph right; only the four microwave items (believed
    // closed already) miss the goal. Mixed names wrong triggers now and
    // then; poor's truncated graphs fail format.
    assert_eq!(successes[0], (32, 0), "{successes:?}");
    assert_eq!(successes[1].1, 0, "{successes:?}");
    assert!(successes[2].1 > 0, "{successes:?}");
    assert!(
        successes[0].0 > successes[1].0 && successes[1].0 > successes[2].0,
        "{successes:?}"
    );
}

#[test]
fn bench_sends_the_builtin_views_to_an_openai_server() {
    // A server that records each request and answers with a choice.
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let url = format!("http://{}/v1", l.local_addr().unwrap());
    let (tx, rx) = std::sync::mpsc::channel::<Vec<u8>>();
    let body = serde_json::json!({"choices": [{"message": {"content": "Final Choice: (A)"}, "finish_reason": "stop"}]})
        .to_string();
    std::thread::spawn(move || {
        let Ok((mut s, _)) = l.accept() else { return };
        let mut buf = Vec::new();
        let mut tmp = [0u8; 65536];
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
            "HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
            body.len()
        );
        let _ = tx.send(buf);
    });
    // The first built-in item, its view resolved against the built-in folder.
    let builtin = root().join("examples/bench/items.jsonl");
    let first = std::fs::read_to_string(&builtin).unwrap();
    let mut item: serde_json::Value = serde_json::from_str(first.lines().next().unwrap()).unwrap();
    let image = root()
        .join("examples/bench")
        .join(item["images"][0].as_str().unwrap());
    assert!(
        std::fs::read(&image)
            .unwrap()
            .starts_with(b"\x89PNG\r\n\x1a\n")
    );
    item["images"] = serde_json::json!([image.display().to_string()]);
    item.as_object_mut().unwrap().remove("world");
    let items = scratch("openai-items.jsonl");
    std::fs::write(&items, format!("{item}\n")).unwrap();
    let results = scratch("openai-results.jsonl");
    let _ = std::fs::remove_file(&results);
    let (code, out, err) = run(&[
        "bench",
        items.to_str().unwrap(),
        "--backend",
        "openai",
        "--base-url",
        &url,
        "--model",
        "momagraph-r1",
        "--results",
        results.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let request = String::from_utf8(rx.recv().unwrap()).unwrap();
    // The view travels as a base64 PNG data URL ("iVBORw0KGgo" is the PNG signature).
    assert!(
        request.contains("data:image/png;base64,iVBORw0KGgo"),
        "{request}"
    );
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    // Item 0's answer is (A).
    assert_eq!(v["summary"]["overall"]["correct"], 1, "{out}");
}
