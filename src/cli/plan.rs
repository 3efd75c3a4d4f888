//! `momagraph plan`: grounds a PDDL task, searches with a named
//! configuration, validates the plan with the independent lifted validator
//! and prints it in IPC form.
//!
//! Exit codes: 0 plan found and valid; 1 bad input, planner error or a plan
//! the validator rejects; 3 task proven unsolvable; 4 time or memory limit
//! reached (statistics so far on stderr).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use clap::Args;
use momagraph_pddl::format_cost;
use momagraph_pddl::{parse_domain, parse_problem};
use momagraph_planner::api::Stats;
use momagraph_planner::{
    Limits, Outcome, SEARCHES, default_search, find_search, plan, validate_plan,
};

use super::output::print_stdout;
use super::pipeline::{explain_plan, load_and_compile, meanings_as_comments};
use momagraph_compiler::compile::StepMeaning;

/// Arguments of `momagraph plan`.
#[derive(Debug, Args)]
#[command(
    long_about = "Plan for a task scene graph (compiled and verified first) or for a PDDL \
domain and problem.\n\n\
Prints the plan in IPC form, one `(action arg...)` a line, then `; cost = N (unit cost)` \
or `(general cost)`; for a graph, each step is then explained as a comment naming the \
graph nodes and the Q5 skill that executes it. Every printed plan has passed the \
independent lifted plan validator. Exit status: 0 plan found and valid, 1 bad input, \
3 task proven unsolvable, 4 time or memory limit reached."
)]
pub struct PlanArgs {
    /// A task scene graph (JSON) to compile and plan for.
    #[arg(value_name = "GRAPH.json", conflicts_with_all = ["domain", "problem"])]
    pub graph: Option<PathBuf>,
    /// The PDDL domain file.
    #[arg(long, value_name = "D.pddl", required_unless_present_any = ["list_searches", "graph"], requires = "problem")]
    pub domain: Option<PathBuf>,
    /// The PDDL problem file.
    #[arg(long, value_name = "P.pddl", required_unless_present_any = ["list_searches", "graph"], requires = "domain")]
    pub problem: Option<PathBuf>,
    /// The search configuration (see --list-searches; default: the first one listed).
    #[arg(long, value_name = "NAME")]
    pub search: Option<String>,
    /// List the search configurations and exit.
    #[arg(long)]
    pub list_searches: bool,
    /// Wall-clock limit in seconds for grounding and search.
    #[arg(long, value_name = "SECS")]
    pub time_limit: Option<f64>,
    /// Approximate memory limit in MB for the search.
    #[arg(long, value_name = "MB")]
    pub memory_limit: Option<u64>,
    /// Print one JSON object (plan, cost, statistics, timings) instead.
    #[arg(long)]
    pub json: bool,
}

/// Runs the verb; returns the exit code.
pub fn run(args: PlanArgs) -> u8 {
    if args.list_searches {
        let mut out = String::new();
        for c in SEARCHES {
            let adm = if c.admissible {
                "optimal"
            } else {
                "satisficing"
            };
            out.push_str(&format!("{:<16} {:<12} {}\n", c.name, adm, c.doc));
        }
        out.push_str(
            "\nSatisficing plans are post-optimized before they are printed: \
             plan-neighbourhood shortcuts, action elimination, and a goal agenda \
             (the goal facts reached one at a time in the first plan's order, on a \
             budget of the first search's evaluations), each kept only when cheaper.\n",
        );
        return if print_stdout(&out).is_ok() { 0 } else { 1 };
    }
    match execute(&args) {
        Ok(code) => code,
        Err(message) => {
            // An empty message means the problem was already reported.
            if !message.is_empty() {
                eprintln!("{}", message.trim_end());
            }
            1
        }
    }
}

fn read(path: &Path, what: &str) -> Result<String, String> {
    std::fs::read_to_string(path)
        .map_err(|e| format!("error: cannot read {what} file {}: {e}", path.display()))
}

fn execute(args: &PlanArgs) -> Result<u8, String> {
    let start = Instant::now();
    let config = match &args.search {
        Some(name) => find_search(name).map_err(|e| format!("error: {e}"))?,
        None => default_search(),
    };
    let (domain, problem, graph_task, task_name) = if let Some(gpath) = &args.graph {
        let t = load_and_compile(gpath).map_err(|_| String::new())?;
        let (d, p) = (t.compiled.domain.clone(), t.compiled.problem.clone());
        (d, p, Some(t), gpath.display().to_string())
    } else {
        let (Some(dpath), Some(ppath)) = (&args.domain, &args.problem) else {
            return Err("error: give a GRAPH.json or both --domain and --problem".to_string());
        };
        let dsrc = read(dpath, "domain")?;
        let psrc = read(ppath, "problem")?;
        let domain =
            parse_domain(&dsrc).map_err(|e| e.render(&dsrc, &dpath.display().to_string()))?;
        let problem =
            parse_problem(&psrc).map_err(|e| e.render(&psrc, &ppath.display().to_string()))?;
        (domain, problem, None, ppath.display().to_string())
    };
    let parse_s = start.elapsed().as_secs_f64();
    if let Some(t) = args.time_limit
        && !(t.is_finite() && t >= 0.0)
    {
        return Err(format!(
            "error: --time-limit must be a non-negative number, got {t}"
        ));
    }
    let limits = Limits {
        time: args
            .time_limit
            .map(|t| Duration::from_secs_f64(t).saturating_sub(start.elapsed())),
        memory_bytes: args
            .memory_limit
            .map(|mb| (mb as usize).saturating_mul(1 << 20)),
    };
    let outcome =
        plan(&domain, &problem, config, limits).map_err(|e| format!("error: {task_name}: {e}"))?;
    let total_s = start.elapsed().as_secs_f64();
    match &outcome {
        Outcome::Solved { plan, cost, stats } => {
            let valid = validate_plan(&domain, &problem, plan).map_err(|e| {
                format!("error: internal: the planner's plan does not validate: {e}")
            })?;
            let unit = problem.metric.is_none();
            let cost = if unit { plan.steps.len() as f64 } else { *cost };
            if (valid.cost - cost).abs() > 1e-6 {
                return Err(format!(
                    "error: internal: validator cost {} differs from planner cost {}",
                    format_cost(valid.cost),
                    format_cost(cost)
                ));
            }
            print_stats(stats, parse_s, total_s, config.name);
            let meanings = match &graph_task {
                Some(t) => {
                    Some(explain_plan(&t.compiled, plan).map_err(|e| format!("error: {e}"))?)
                }
                None => None,
            };
            let text = if args.json {
                let mut line = json_line(
                    "solved",
                    Some((plan, cost, unit)),
                    stats,
                    parse_s,
                    total_s,
                    config.name,
                );
                if let Some(m) = &meanings {
                    line = with_meanings(&line, m);
                }
                line
            } else {
                let mut text = plan.to_ipc(cost, unit);
                if let Some(m) = &meanings {
                    text.push_str(&meanings_as_comments(m));
                }
                text
            };
            print_stdout(&text).map_err(|e| format!("error: {e}"))?;
            Ok(0)
        }
        Outcome::Unsolvable { stats } => {
            print_stats(stats, parse_s, total_s, config.name);
            eprintln!("task proven unsolvable");
            if args.json {
                let _ = print_stdout(&json_line(
                    "unsolvable",
                    None,
                    stats,
                    parse_s,
                    total_s,
                    config.name,
                ));
            }
            Ok(3)
        }
        Outcome::LimitReached { which, stats } => {
            print_stats(stats, parse_s, total_s, config.name);
            eprintln!("{which} limit reached before a plan was found");
            if args.json {
                let status = format!("{which}-limit");
                let _ = print_stdout(&json_line(
                    &status,
                    None,
                    stats,
                    parse_s,
                    total_s,
                    config.name,
                ));
            }
            Ok(4)
        }
    }
}

fn print_stats(s: &Stats, parse_s: f64, total_s: f64, search: &str) {
    eprintln!(
        "search {search}: facts {} ops {} (relevant {}), focus levels {}, expanded {}, evaluated {}, generated {}, states {}, memory {:.1} MB; parse {:.3}s ground {:.3}s search {:.3}s total {:.3}s",
        s.ground.facts,
        s.ground.ops,
        s.relevance.ops_after,
        s.focus_levels,
        s.search.expanded,
        s.search.evaluated,
        s.search.generated,
        s.search.states,
        s.search.memory_bytes as f64 / 1e6,
        parse_s,
        s.ground_time_s,
        s.search_time_s,
        total_s
    );
}

fn json_line(
    status: &str,
    solved: Option<(&momagraph_planner::Plan, f64, bool)>,
    s: &Stats,
    parse_s: f64,
    total_s: f64,
    search: &str,
) -> String {
    let mut v = serde_json::json!({
        "status": status,
        "search": search,
        "statistics": {
            "facts": s.ground.facts,
            "operators": s.ground.ops,
            "relevant_operators": s.relevance.ops_after,
            "focus_levels": s.focus_levels,
            "expanded": s.search.expanded,
            "evaluated": s.search.evaluated,
            "generated": s.search.generated,
            "dead_ends": s.search.dead_ends,
            "states": s.search.states,
            "memory_bytes": s.search.memory_bytes,
        },
        "timings": {
            "parse_s": parse_s,
            "ground_s": s.ground_time_s,
            "search_s": s.search_time_s,
            "total_s": total_s,
        },
    });
    if let Some((plan, cost, unit)) = solved {
        v["plan"] = serde_json::Value::Array(
            plan.steps
                .iter()
                .map(|st| serde_json::Value::String(st.to_string()))
                .collect(),
        );
        v["cost"] = serde_json::json!(cost);
        v["unit_cost"] = serde_json::json!(unit);
    }
    format!("{v}\n")
}

/// Adds a `steps` array (skill, target, part, edge, text per plan step) to a JSON line.
fn with_meanings(line: &str, meanings: &[StepMeaning]) -> String {
    let Ok(mut v) = serde_json::from_str::<serde_json::Value>(line) else {
        return line.to_string();
    };
    v["steps"] = serde_json::Value::Array(
        meanings
            .iter()
            .map(|m| {
                serde_json::json!({
                    "action": m.action,
                    "skill": m.skill,
                    "target": m.target,
                    "part": m.part,
                    "edge": m.edge,
                    "hypothesis_confidence": m.hypothesis_confidence,
                    "text": m.text,
                })
            })
            .collect(),
    );
    format!("{v}\n")
}
