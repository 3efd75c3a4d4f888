//! `momagraph viz`, `--rrd` on `plan`, `run` and `demo`, and `momagraph
//! stats` (issue 18): recordings written where asked (and not where they
//! cannot be), and the statistics of examples/graphs checked against the
//! files, counted here from the raw JSON without the graph reader.

#![allow(clippy::unwrap_used, clippy::expect_used)] // a failure should panic

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

mod cli_common;
use cli_common::p;
use cli_common::run;

fn scratch(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("momagraph-cli-viz-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[cfg(feature = "rerun")]
const KNOBS: &str = "examples/worlds/beliefs/kitchen_t4_light_burner_four_knobs.json";
#[cfg(feature = "rerun")]
const KNOBS_WORLD: &str = "examples/worlds/kitchen_t4_true_knob_third.json";
const THREE_KNOBS: &str = "examples/graphs/kitchen_t4_light_burner_three_knobs.json";

fn is_rrd(path: &Path) -> bool {
    std::fs::read(path).is_ok_and(|b| b.len() > 200 && &b[..4] == b"RRF2")
}

#[cfg(feature = "rerun")]
#[test]
fn issue18_recordings_of_a_graph_a_plan_a_run_and_the_demo() {
    let d = scratch("rrd");
    let graph = d.join("graph.rrd");
    let (code, out, err) = run(&[
        "viz",
        &p(THREE_KNOBS),
        "--rrd",
        graph.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "written");
    assert_eq!(
        v["bytes"].as_u64().unwrap(),
        std::fs::metadata(&graph).unwrap().len()
    );
    assert!(is_rrd(&graph));

    let plan = d.join("plan.rrd");
    let (code, out, err) = run(&["plan", &p(THREE_KNOBS), "--rrd", plan.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(
        out.contains("(light-burner"),
        "the plan is still printed: {out}"
    );
    assert!(err.contains("recording written to"), "{err}");
    assert!(is_rrd(&plan));

    let runf = d.join("run.rrd");
    let (code, out, err) = run(&[
        "run",
        &p(KNOBS),
        "--world",
        &p(KNOBS_WORLD),
        "--rrd",
        runf.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    // --json output stays one JSON object.
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "success");
    assert!(is_rrd(&runf));
    // The run has more to show than the graph alone.
    assert!(std::fs::metadata(&runf).unwrap().len() > std::fs::metadata(&graph).unwrap().len());

    let demo = d.join("demo.rrd");
    let (code, out, err) = run(&["demo", "--rrd", demo.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("recording written to"), "{out}");
    assert!(is_rrd(&demo));
}

#[test]
fn issue18_recording_errors_are_clear() {
    let d = scratch("rrd-errors");
    // Nowhere to write: exit 1, the message names the folder.
    let bad = d.join("no/such/folder/out.rrd");
    let (code, out, err) = run(&["viz", &p(THREE_KNOBS), "--rrd", bad.to_str().unwrap()]);
    assert_eq!(
        code,
        if cfg!(feature = "rerun") { 1 } else { 2 },
        "{out}{err}"
    );
    if cfg!(feature = "rerun") {
        assert!(err.contains("does not exist"), "{err}");
    }
    assert!(!bad.exists());
    // --spawn with no viewer anywhere: the recording is written, the error
    // says how to get a viewer.
    if cfg!(feature = "rerun") {
        let out = d.join("spawned.rrd");
        let res = Command::new(env!("CARGO_BIN_EXE_momagraph"))
            .args([
                "viz",
                &p(THREE_KNOBS),
                "--spawn",
                "--rrd",
                out.to_str().unwrap(),
            ])
            .env("PATH", "")
            .env("HOME", &d)
            .env_remove("MOMAGRAPH_RERUN_VENV")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&res.stderr);
        assert_eq!(res.status.code(), Some(1), "{err}");
        assert!(
            err.contains("no rerun viewer found") && err.contains("rerun-sdk==0.36.3"),
            "{err}"
        );
        assert!(is_rrd(&out), "the recording is kept");
    }
    // Nothing asked for.
    let (code, _, err) = run(&["viz", &p(THREE_KNOBS)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--rrd"), "{err}");
    // A PDDL task has no graph to draw.
    let (code, _, err) = run(&[
        "plan",
        "--domain",
        &p("tests/data/benchmarks/ipc/gripper/domain.pddl"),
        "--problem",
        &p("tests/data/benchmarks/ipc/gripper/prob01.pddl"),
        "--rrd",
        d.join("x.rrd").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("need a task scene graph"), "{err}");
    // A graph that cannot be read: exit 1, nothing written.
    let broken = d.join("broken.json");
    std::fs::write(&broken, "{\"nodes\": [").unwrap();
    let (code, out, _) = run(&[
        "viz",
        broken.to_str().unwrap(),
        "--rrd",
        d.join("y.rrd").to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 1);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "error");
    assert!(!d.join("y.rrd").exists());
}

/// The canonical functional relation of a raw spelling, as DESIGN.md lists
/// them (`providepower`, `OPEN OR CLOSE`, ...).
fn functional(raw: &str) -> Option<&'static str> {
    let k: String = raw
        .chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .collect::<String>()
        .to_ascii_lowercase();
    Some(match k.as_str() {
        "openorclose" => "open_or_close",
        "adjust" => "adjust",
        "control" => "control",
        "activate" => "activate",
        "powerby" | "providepower" => "power_by",
        "pairwith" => "pair_with",
        _ => return None,
    })
}

#[derive(Default)]
struct Counted {
    graphs: usize,
    nodes: usize,
    edges: usize,
    rooms: BTreeMap<String, usize>,
    tiers: BTreeMap<String, usize>,
    functional: BTreeMap<String, usize>,
    spatial: BTreeMap<String, usize>,
    labels: BTreeMap<String, usize>,
    action_function: BTreeMap<(String, String), usize>,
}

/// Counts examples/graphs/*.json from the raw JSON and the file names.
fn count_examples() -> Counted {
    let mut c = Counted::default();
    let mut files: Vec<PathBuf> = std::fs::read_dir(p("examples/graphs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|f| f.is_file() && f.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    for f in files {
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&f).unwrap()).unwrap();
        c.graphs += 1;
        let name = f.file_stem().unwrap().to_str().unwrap();
        let name = name.strip_prefix("model_output_").unwrap_or(name);
        // `<room>_t<N>_<task>`: the room may itself contain `_`.
        let (room, rest) = name.split_once("_t").unwrap();
        let tier = format!("t{}", &rest[..1]);
        *c.rooms.entry(room.to_string()).or_default() += 1;
        *c.tiers.entry(tier).or_default() += 1;
        let nodes = v["nodes"].as_array().unwrap();
        c.nodes += nodes.len();
        for n in nodes {
            let label = n.as_str().or_else(|| n["label"].as_str()).unwrap();
            *c.labels.entry(label.trim().to_lowercase()).or_default() += 1;
        }
        let edges = v["edges"].as_array().unwrap();
        c.edges += edges.len();
        for e in edges {
            let f = e["functional_relationship"]
                .as_str()
                .and_then(functional)
                .unwrap_or("none");
            *c.functional.entry(f.to_string()).or_default() += 1;
            let mut seen = Vec::new();
            for s in e["spatial_relations"].as_array().into_iter().flatten() {
                let s = s.as_str().unwrap().to_ascii_lowercase().replace(' ', "_");
                if !seen.contains(&s) {
                    *c.spatial.entry(s.clone()).or_default() += 1;
                    seen.push(s);
                }
            }
        }
        let norm = |k: &str| {
            v[k].as_str().map_or("none".to_string(), |s| {
                s.to_ascii_lowercase().replace(' ', "_")
            })
        };
        *c.action_function
            .entry((norm("action_type"), norm("function_type")))
            .or_default() += 1;
    }
    c
}

fn as_map(v: &Value) -> BTreeMap<String, usize> {
    v.as_object()
        .unwrap()
        .iter()
        .filter(|(_, n)| n.as_u64() != Some(0))
        .map(|(k, n)| (k.clone(), n.as_u64().unwrap() as usize))
        .collect()
}

#[test]
fn issue18_stats_of_examples_match_the_files_and_write_the_plots() {
    let want = count_examples();
    assert!(want.graphs >= 60, "{}", want.graphs);
    let d = scratch("stats");
    let out_dir = d.join("plots");
    let (code, out, err) = run(&[
        "stats",
        &p("examples/graphs"),
        "--out",
        out_dir.to_str().unwrap(),
        "--top",
        "15",
        "--json",
    ]);
    assert_eq!(
        code,
        if cfg!(feature = "plots") { 0 } else { 2 },
        "{out}{err}"
    );
    if !cfg!(feature = "plots") {
        return;
    }
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["graphs"], want.graphs);
    assert_eq!(v["nodes"], want.nodes);
    assert_eq!(v["edges"], want.edges);
    assert_eq!(as_map(&v["rooms"]), want.rooms);
    assert_eq!(as_map(&v["tiers"]), want.tiers);
    assert_eq!(as_map(&v["functional"]), want.functional);
    assert_eq!(as_map(&v["spatial"]), want.spatial);
    assert_eq!(as_map(&v["labels"]), want.labels);
    // The heat map, cell by cell.
    let actions: Vec<String> = serde_json::from_value(v["action_types"].clone()).unwrap();
    let functions: Vec<String> = serde_json::from_value(v["function_types"].clone()).unwrap();
    let mut got = BTreeMap::new();
    for (a, row) in actions.iter().zip(v["action_function"].as_array().unwrap()) {
        for (f, n) in functions.iter().zip(row.as_array().unwrap()) {
            let n = n.as_u64().unwrap() as usize;
            if n > 0 {
                got.insert((a.clone(), f.clone()), n);
            }
        }
    }
    assert_eq!(got, want.action_function);
    // Sizes per graph sum to the totals.
    let sizes = v["sizes"].as_array().unwrap();
    assert_eq!(sizes.len(), want.graphs);
    let sum = |k: &str| sizes.iter().map(|s| s[k].as_u64().unwrap()).sum::<u64>();
    assert_eq!(sum("nodes") as usize, want.nodes);
    assert_eq!(sum("edges") as usize, want.edges);
    // Every plot as SVG and PNG, with its text.
    let plots: Vec<String> = serde_json::from_value(v["plots"].clone()).unwrap();
    assert_eq!(plots.len(), 14, "{plots:?}");
    for name in [
        "rooms",
        "tiers",
        "action_function",
        "functional_relations",
        "spatial_relations",
        "labels",
        "graph_sizes",
    ] {
        let png = std::fs::read(out_dir.join(format!("{name}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG", "{name}.png");
        let svg = std::fs::read_to_string(out_dir.join(format!("{name}.svg"))).unwrap();
        assert!(svg.starts_with("<svg"), "{name}.svg");
        assert!(svg.contains("<text"), "{name}.svg has no text");
    }
    let rooms_svg = std::fs::read_to_string(out_dir.join("rooms.svg")).unwrap();
    assert!(rooms_svg.contains("living_room") && rooms_svg.contains("graphs per room type"));

    // The table says the same as the JSON.
    let (code, table, err) = run(&["stats", &p("examples/graphs"), "--no-plots"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        table.starts_with(&format!("graphs {}\n", want.graphs)),
        "{table}"
    );
    assert!(
        table.contains(&format!("\nnodes {} (", want.nodes)),
        "{table}"
    );
    assert!(
        table.contains(&format!("\nedges {} (", want.edges)),
        "{table}"
    );
    let row = |section: &str, key: &str| -> usize {
        let body = table.split(&format!("\n{section}")).nth(1).unwrap();
        let line = body
            .lines()
            .skip(1)
            .take_while(|l| l.starts_with("  "))
            .find(|l| l.split_whitespace().next() == Some(key))
            .unwrap_or_else(|| panic!("no {key} in {section}: {table}"));
        line.split_whitespace().last().unwrap().parse().unwrap()
    };
    for (room, n) in &want.rooms {
        assert_eq!(row("room types", room), *n, "{room}");
    }
    for (tier, n) in &want.tiers {
        assert_eq!(row("tiers", tier), *n, "{tier}");
    }
    for (f, n) in &want.functional {
        assert_eq!(row("functional relations", f), *n, "{f}");
    }
    for (s, n) in &want.spatial {
        assert_eq!(row("spatial relations", s), *n, "{s}");
    }
    let (top_label, top_n) = want.labels.iter().max_by_key(|(_, n)| **n).unwrap();
    assert_eq!(row("object labels", top_label), *top_n, "{top_label}");
}

#[test]
fn issue18_stats_errors_name_the_file() {
    let d = scratch("stats-errors");
    std::fs::write(
        d.join("a_t1_ok.json"),
        std::fs::read(p(THREE_KNOBS)).unwrap(),
    )
    .unwrap();
    std::fs::write(d.join("b_t1_bad.json"), "{\"nodes\": 3}").unwrap();
    let (code, _, err) = run(&["stats", d.to_str().unwrap(), "--no-plots"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("b_t1_bad.json"), "{err}");
    let (code, out, err) = run(&[
        "stats",
        d.to_str().unwrap(),
        "--no-plots",
        "--skip-unreadable",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("graphs 1\n"), "{out}");
    assert!(
        err.contains("skipped") && err.contains("b_t1_bad.json"),
        "{err}"
    );
    let empty = d.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let (code, _, err) = run(&["stats", empty.to_str().unwrap(), "--no-plots"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("no graph files"), "{err}");
}
