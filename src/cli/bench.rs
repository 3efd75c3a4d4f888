//! `momagraph bench`: MomaGraph-Bench-style multiple-choice items through a
//! VLM backend; accuracy per tier and capability (or, in graph-then-plan
//! mode, executable-plan success with the graph reward beside it); a
//! resumable results file.

use std::io::IsTerminal;
use std::path::PathBuf;

use clap::{Args, ValueEnum};
use momagraph::bench::{
    Mode, PlanStats, PlanSummary, Summary, load_items, run_bench, summarize, summarize_plan,
};

use crate::cli::output::{print_error, print_stdout};
use crate::cli::perceive::{BackendKind, BackendOptions, make_backend};

/// The modes of `bench`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModeArg {
    /// The question of the views directly.
    Direct,
    /// A scene graph first, then the question with the graph as context.
    GraphThenAnswer,
    /// A scene graph, compiled, planned and run in the item's world: success
    /// per tier, with the graph reward.
    GraphThenPlan,
}

/// Arguments of `momagraph bench`.
#[derive(Debug, Args)]
#[command(
    after_help = "Items are JSON lines with idx, images (or image), task_instruction, \
question, options (a list or one string), correct_answer ((C) or C), and optional tier and \
capability; graph-then-plan items also name a world file (`world`, whose `goal` is the true \
goal). Each finished item is appended to --results at once; a run with the same results \
file skips the items already there for its mode, so a killed run resumes where it stopped. \
The built-in set: examples/bench/items.jsonl with replays in examples/bench/replay/. \
Exit status: 0 done, 1 bad input."
)]
pub struct BenchArgs {
    /// The items (JSONL).
    #[arg(value_name = "ITEMS.jsonl")]
    pub items: PathBuf,
    /// How the question is asked.
    #[arg(long, value_enum, default_value = "direct")]
    pub mode: ModeArg,
    /// The results file (JSONL, appended; default: ITEMS.results-MODE.jsonl beside the items).
    #[arg(long, value_name = "RESULTS.jsonl")]
    pub results: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// The backend and its settings.
    #[command(flatten)]
    pub backend: BackendOptions,
}

/// Runs the verb; returns the exit code.
pub fn run(args: BenchArgs) -> u8 {
    match execute(&args) {
        Ok(code) => code,
        Err(message) => {
            eprintln!("error: {message}");
            1
        }
    }
}

fn table(
    title: &str,
    rows: &std::collections::BTreeMap<String, momagraph::bench::Accuracy>,
) -> String {
    let mut out = format!(
        "{title:<28} {:>6} {:>8} {:>9}\n",
        "items", "correct", "accuracy"
    );
    for (k, a) in rows {
        out.push_str(&format!(
            "{k:<28} {:>6} {:>8} {:>8.1}%\n",
            a.items,
            a.correct,
            100.0 * a.rate()
        ));
    }
    out
}

fn plan_table(title: &str, rows: &std::collections::BTreeMap<String, PlanStats>) -> String {
    let mut out = format!(
        "{title:<22} {:>5} {:>7} {:>8} {:>6} {:>6} {:>7} {:>6} {:>7}\n",
        "items", "success", "rate", "missed", "stop", "no-plan", "format", "reward"
    );
    for (k, a) in rows {
        out.push_str(&format!(
            "{k:<22} {:>5} {:>7} {:>7.1}% {:>6} {:>6} {:>7} {:>6} {:>7.3}\n",
            a.items,
            a.success,
            100.0 * a.rate(),
            a.goal_not_reached,
            a.safe_stop,
            a.not_planned,
            a.format_failure,
            a.mean_reward
        ));
    }
    out
}

fn render_plan(s: &PlanSummary, backend: &str) -> String {
    let o = &s.overall;
    let mut out = format!(
        "{backend}, graph-then-plan: {}/{} executed successfully ({:.1}%), mean graph reward {:.3}; \
{} goal not reached, {} safe stops, {} not planned, {} format failures, {} without a world\n\n",
        o.success,
        o.items - o.no_world,
        100.0 * o.rate(),
        o.mean_reward,
        o.goal_not_reached,
        o.safe_stop,
        o.not_planned,
        o.format_failure,
        o.no_world
    );
    out.push_str(&plan_table("tier", &s.tiers));
    out.push('\n');
    out.push_str(&plan_table("capability", &s.capabilities));
    out
}

fn render(s: &Summary, mode: Mode, backend: &str) -> String {
    let mut out = format!(
        "{backend}, {}: {}/{} correct ({:.1}%), {} without a readable choice\n\n",
        mode.as_str(),
        s.overall.correct,
        s.overall.items,
        100.0 * s.overall.rate(),
        s.overall.unanswered
    );
    out.push_str(&table("tier", &s.tiers));
    out.push('\n');
    out.push_str(&table("capability", &s.capabilities));
    out
}

fn execute(args: &BenchArgs) -> Result<u8, String> {
    let mode = match args.mode {
        ModeArg::Direct => Mode::Direct,
        ModeArg::GraphThenAnswer => Mode::GraphThenAnswer,
        ModeArg::GraphThenPlan => Mode::GraphThenPlan,
    };
    if args.backend.backend == BackendKind::Replay && args.backend.responses.is_none() {
        return Err("--backend replay needs --responses FILE".into());
    }
    let backend = make_backend(&args.backend)?;
    let items = load_items(&args.items).map_err(|e| e.to_string())?;
    let results = args.results.clone().unwrap_or_else(|| {
        let stem = args
            .items
            .file_stem()
            .map_or("items".into(), |s| s.to_string_lossy().into_owned());
        args.items
            .with_file_name(format!("{stem}.results-{}.jsonl", mode.as_str()))
    });
    let tty = std::io::stderr().is_terminal();
    let progress = |done: usize, total: usize| {
        if tty {
            let width = 30;
            let filled = (done * width)
                .checked_div(total)
                .unwrap_or(width)
                .min(width);
            eprint!(
                "\r[{}{}] {done}/{total}",
                "#".repeat(filled),
                " ".repeat(width - filled)
            );
            if done == total {
                eprintln!();
            }
        }
    };
    let report = match run_bench(backend.as_ref(), &items, mode, &results, progress) {
        Ok(r) => r,
        Err(e) => {
            print_error(&e);
            return Ok(1);
        }
    };
    eprintln!(
        "{} items: {} from {} (resumed), {} run now",
        items.len(),
        report.resumed,
        results.display(),
        report.ran
    );
    let errors = report.results.iter().filter(|r| r.error.is_some()).count();
    if errors > 0 {
        eprintln!(
            "warning: {errors} items have no answer because the backend failed (see the results file)"
        );
    }
    let summary = if mode == Mode::GraphThenPlan {
        serde_json::to_value(summarize_plan(&report.results))
    } else {
        serde_json::to_value(summarize(&report.results))
    }
    .map_err(|e| e.to_string())?;
    let text = if args.json {
        let v = serde_json::json!({
            "backend": backend.name(), "mode": mode.as_str(), "results": results.display().to_string(),
            "summary": summary,
        });
        format!("{v}\n")
    } else if mode == Mode::GraphThenPlan {
        render_plan(&summarize_plan(&report.results), &backend.name())
    } else {
        render(&summarize(&report.results), mode, &backend.name())
    };
    print_stdout(&text).map_err(|e| e.to_string())?;
    Ok(0)
}
