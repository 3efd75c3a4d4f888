//! `momagraph plan`: grounds a PDDL task (or compiles a task scene graph
//! first), searches with a named configuration, validates the plan with the
//! independent lifted validator and prints it in IPC form.
//!
//! Exit codes: 0 plan found and valid; 1 bad input, planner error or a plan
//! the validator rejects; 2 usage error; 3 task proven unsolvable; 4 time or
//! memory limit reached (statistics so far on stderr).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use clap::Args;
use clap::builder::PossibleValuesParser;
use momagraph::pipeline::{Solution, Solved, solve_pddl, solve_pddl_observed};
use momagraph_compiler::compile::StepMeaning;
use momagraph_pddl::{parse_domain, parse_problem};
use momagraph_planner::api::Stats;
use momagraph_planner::{
    Limits, Phase, Progress, ProgressSnapshot, SEARCHES, SearchConfig, default_search, find_search,
};
use serde_json::{Value, json};

use super::compile::pddl_texts;
use super::output::{Failure, emit, input_name, is_stdin, print_stdout, read_input};
use super::pipeline::{failure, load_and_compile};
use momagraph::pipeline::meanings_as_comments;

/// Arguments of `momagraph plan`.
#[derive(Debug, Args)]
#[command(
    long_about = "Plan for a task scene graph (compiled and verified first) or for a PDDL \
domain and problem:\n\n  momagraph plan GRAPH.json [OPTIONS]\n  momagraph plan --domain D.pddl \
--problem P.pddl [OPTIONS]\n\n\
GRAPH.json (or one of the PDDL files) may be `-` for standard input. \
Prints the plan in IPC form, one `(action arg...)` a line, then `; cost = N (unit cost)` \
or `(general cost)`; for a graph, each step is then explained as a comment naming the \
graph nodes and the Q5 skill that executes it. Every printed plan has passed the \
independent lifted plan validator. Statistics go to stderr; a run longer than a second \
prints a progress line there each second (phase, states expanded, best heuristic value). \
--quiet silences both.",
    after_help = "Exit status: 0 plan found and valid, 1 bad input (or an internal error), \
2 usage error, 3 task proven unsolvable, 4 time or memory limit reached."
)]
pub struct PlanArgs {
    /// A task scene graph (JSON) to compile and plan for; `-` reads standard input.
    #[arg(value_name = "GRAPH.json", conflicts_with_all = ["domain", "problem"])]
    pub graph: Option<PathBuf>,
    /// The PDDL domain file (`-`: standard input).
    #[arg(long, value_name = "D.pddl", requires = "problem")]
    pub domain: Option<PathBuf>,
    /// The PDDL problem file (`-`: standard input).
    #[arg(long, value_name = "P.pddl", requires = "domain")]
    pub problem: Option<PathBuf>,
    /// The search configuration (see --list-searches; default: the first one listed).
    #[arg(
        long,
        value_name = "NAME",
        value_parser = PossibleValuesParser::new(SEARCHES.iter().map(|c| c.name)),
        ignore_case = true,
        hide_possible_values = true
    )]
    pub search: Option<String>,
    /// List the search configurations and exit.
    #[arg(long)]
    pub list_searches: bool,
    /// Wall-clock limit in seconds for grounding and search (a positive number).
    #[arg(long, value_name = "SECS", value_parser = positive_seconds, allow_hyphen_values = true)]
    pub time_limit: Option<f64>,
    /// Approximate memory limit in MB for the search (at least 1).
    #[arg(long, value_name = "MB", value_parser = clap::value_parser!(u64).range(1..))]
    pub memory_limit: Option<u64>,
    /// Print the compiled (or parsed) PDDL domain and problem before the plan.
    #[arg(long)]
    pub show_pddl: bool,
    /// Print one JSON object (plan, cost, statistics, timings) instead; errors too.
    #[arg(long)]
    pub json: bool,
    /// Print no statistics and no progress lines on stderr.
    #[arg(long, short)]
    pub quiet: bool,
    /// A rerun recording of the graph and the plan step by step (graphs only).
    #[command(flatten)]
    pub record: super::viz::RecordArgs,
}

/// Parses a positive, finite number of seconds.
pub fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(t) if t.is_finite() && t > 0.0 => Ok(t),
        Ok(t) => Err(format!("must be a positive number of seconds, got {t}")),
        Err(_) => Err(format!("`{s}` is not a number of seconds")),
    }
}

/// Runs the verb; returns the exit code.
pub fn run(args: PlanArgs) -> u8 {
    if args.list_searches {
        return list_searches(args.json);
    }
    match execute(&args) {
        Ok(code) => code,
        Err(f) => f.report(args.json),
    }
}

fn list_searches(json: bool) -> u8 {
    emit(
        json,
        || {
            json!({"searches": SEARCHES.iter().map(|c| json!({
                "name": c.name,
                "optimal": c.admissible,
                "doc": c.doc,
            })).collect::<Vec<_>>()})
        },
        || {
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
            out
        },
    )
}

/// The task to plan for, with its printed name and, for a graph, what the
/// plan steps mean.
struct Input {
    domain: momagraph_compiler::pddl::Domain,
    problem: momagraph_compiler::pddl::Problem,
    prepared: Option<momagraph::pipeline::Prepared>,
    name: String,
}

fn read_task(args: &PlanArgs) -> Result<Input, Failure> {
    if let Some(gpath) = &args.graph {
        let t = load_and_compile(gpath)?;
        return Ok(Input {
            domain: t.compiled.domain.clone(),
            problem: t.compiled.problem.clone(),
            name: input_name(gpath),
            prepared: Some(t),
        });
    }
    let (Some(dpath), Some(ppath)) = (&args.domain, &args.problem) else {
        return Err(Failure::usage(
            "nothing to plan for: give a task scene graph (`momagraph plan GRAPH.json`) \
             or a PDDL task (`momagraph plan --domain D.pddl --problem P.pddl`)",
        ));
    };
    if is_stdin(dpath) && is_stdin(ppath) {
        return Err(Failure::usage(
            "--domain and --problem cannot both be `-` (standard input)",
        ));
    }
    let dsrc = read_input(dpath, "domain")?;
    let psrc = read_input(ppath, "problem")?;
    let domain =
        parse_domain(&dsrc).map_err(|e| Failure::pddl_parse(&e, &dsrc, &input_name(dpath)))?;
    let problem =
        parse_problem(&psrc).map_err(|e| Failure::pddl_parse(&e, &psrc, &input_name(ppath)))?;
    Ok(Input {
        domain,
        problem,
        prepared: None,
        name: input_name(ppath),
    })
}

fn execute(args: &PlanArgs) -> Result<u8, Failure> {
    let start = Instant::now();
    let config: &SearchConfig = match &args.search {
        // The parser accepted only registered names.
        Some(name) => find_search(name).map_err(|e| Failure::usage(e.to_string()))?,
        None => default_search(),
    };
    if args.record.wanted() && args.graph.is_none() {
        return Err(Failure::usage(
            "--rrd and --spawn need a task scene graph: a PDDL task has no graph to draw",
        ));
    }
    let mut input = read_task(args)?;
    let parse_s = start.elapsed().as_secs_f64();
    if args.show_pddl && !args.json {
        let text = match &input.prepared {
            Some(p) => pddl_texts(&p.compiled),
            None => format!(
                "; domain\n{}\n; problem\n{}\n",
                input.domain.to_string().trim_end(),
                input.problem.to_string().trim_end()
            ),
        };
        print_stdout(&text).map_err(|e| Failure::from_error("write", &e))?;
    }
    let limits = Limits {
        time: args
            .time_limit
            .map(|t| Duration::from_secs_f64(t).saturating_sub(start.elapsed())),
        memory_bytes: args
            .memory_limit
            .map(|mb| (mb as usize).saturating_mul(1 << 20)),
    };
    let solution = match &mut input.prepared {
        // A graph: the pipeline's solve (a focused task proven unsolvable,
        // or an optimal plan that needs a place outside the focus, is
        // planned for on the whole graph).
        Some(p) => {
            let s = if args.quiet {
                p.solve(config, limits)
            } else {
                with_progress_lines(start, |board| p.solve_observed(config, limits, Some(board)))
            };
            let s = s.map_err(|e| failure(&e))?;
            if !args.quiet && !args.json {
                for n in &p.notes {
                    eprintln!("note: {n}");
                }
            }
            input.domain = p.compiled.domain.clone();
            input.problem = p.compiled.problem.clone();
            Ok(s)
        }
        None if args.quiet => {
            solve_pddl(&input.domain, &input.problem, config, limits, &input.name)
        }
        None => with_progress_lines(start, |board| {
            solve_pddl_observed(
                &input.domain,
                &input.problem,
                config,
                limits,
                &input.name,
                Some(board),
            )
        }),
    };
    let mut solution = match solution {
        Ok(s) => s,
        Err(e) => return Err(failure(&e)),
    };
    if let (Solution::Solved(s), Some(p)) = (&mut solution, &input.prepared) {
        s.steps =
            momagraph::pipeline::explain_plan(&p.compiled, &s.plan).map_err(|e| failure(&e))?;
        if args.record.wanted() {
            let texts: Vec<String> = s.plan.steps.iter().map(ToString::to_string).collect();
            let story = momagraph_viz::plan_story(&p.graph, &p.compiled.trace, &s.steps, &texts);
            let done = super::viz::write(&args.record, &[story], "plan")?;
            if !args.quiet && !args.json {
                eprint!("{}", done.text());
            }
        }
    }
    let total_s = start.elapsed().as_secs_f64();
    let timings = Timings {
        parse_s,
        total_s,
        search: config.name,
    };
    if !args.quiet {
        print_stats(solution.stats(), &timings);
    }
    let is_graph = input.prepared.is_some();
    let pddl = || {
        args.show_pddl.then(|| match &input.prepared {
            Some(p) => (p.compiled.domain_text(), p.compiled.problem_text()),
            None => (input.domain.to_string(), input.problem.to_string()),
        })
    };
    let notes: &[String] = input.prepared.as_ref().map_or(&[], |p| &p.notes);
    match &solution {
        Solution::Solved(s) => {
            if s.plan.steps.is_empty() && !args.quiet {
                eprintln!("the goal already holds in the initial state: the plan is empty");
            }
            Ok(emit(
                args.json,
                || {
                    let mut v = json_report("solved", Some(s), s.stats.clone(), &timings, is_graph);
                    // The goal and how each phrase of the instruction was grounded.
                    if let Some(p) = &input.prepared {
                        v["goal"] =
                            serde_json::to_value(&p.compiled.trace.goal).unwrap_or(Value::Null);
                    }
                    with_pddl(v, pddl(), notes)
                },
                || {
                    let mut text = s.plan.to_ipc(s.cost, s.unit_cost);
                    text.push_str(&meanings_as_comments(&s.steps));
                    if let Some(p) = &input.prepared {
                        let g = &p.compiled.trace.goal;
                        text.push_str(&format!("; goal: {}\n", g.text()));
                        for line in &g.groundings {
                            text.push_str(&format!("; grounded {}\n", line.line()));
                        }
                    }
                    text
                },
            ))
        }
        Solution::Unsolvable { stats } => {
            if args.json {
                let v = with_pddl(
                    json_report("unsolvable", None, stats.clone(), &timings, is_graph),
                    pddl(),
                    notes,
                );
                let _ = emit(true, || v, String::new);
            } else {
                eprintln!("task proven unsolvable");
            }
            Ok(3)
        }
        Solution::LimitReached { which, stats } => {
            if args.json {
                let status = format!("{which}-limit");
                let v = with_pddl(
                    json_report(&status, None, stats.clone(), &timings, is_graph),
                    pddl(),
                    notes,
                );
                let _ = emit(true, || v, String::new);
            } else {
                eprintln!("{which} limit reached before a plan was found");
            }
            Ok(4)
        }
    }
}

/// Runs `work` with a progress board; a reporter thread prints a progress
/// line on stderr each second once the run has taken longer than a second
/// (`[t=2.0s] searching: 1234 expanded, 2345 evaluated, 3456 states, best h 7`),
/// as Fast Downward prints its progress.
fn with_progress_lines<T>(start: Instant, work: impl FnOnce(&'static Progress) -> T) -> T {
    // One board per command: leaked so the planner may hold it as 'static.
    let board: &'static Progress = Box::leak(Box::new(Progress::new()));
    let done = std::sync::atomic::AtomicBool::new(false);
    std::thread::scope(|scope| {
        scope.spawn(|| {
            let mut next = 1.0;
            while !done.load(std::sync::atomic::Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(20));
                let t = start.elapsed().as_secs_f64();
                if t < next {
                    continue;
                }
                next = t.floor() + 1.0;
                eprintln!("{}", progress_line(t, &board.snapshot()));
            }
        });
        let out = work(board);
        done.store(true, std::sync::atomic::Ordering::Relaxed);
        out
    })
}

/// One progress line for a snapshot taken `t` seconds into the run.
pub fn progress_line(t: f64, p: &ProgressSnapshot) -> String {
    match p.phase {
        Phase::Grounding => format!("[t={t:.1}s] grounding"),
        Phase::Idle => format!("[t={t:.1}s] parsing"),
        Phase::Searching => {
            let h = p.best_h.map_or("-".to_string(), |h| format!("{h}"));
            format!(
                "[t={t:.1}s] searching: {} expanded, {} evaluated, {} states, best h {h}",
                p.expanded, p.evaluated, p.states
            )
        }
    }
}

/// What the statistics line and the JSON report say about time.
struct Timings {
    parse_s: f64,
    total_s: f64,
    search: &'static str,
}

fn print_stats(s: &Stats, t: &Timings) {
    eprintln!(
        "search {}: facts {} ops {} (relevant {}), focus levels {}, expanded {}, evaluated {}, generated {}, states {}, memory {:.1} MB; parse {:.3}s ground {:.3}s search {:.3}s total {:.3}s",
        t.search,
        s.ground.facts,
        s.ground.ops,
        s.relevance.ops_after,
        s.focus_levels,
        s.search.expanded,
        s.search.evaluated,
        s.search.generated,
        s.search.states,
        s.search.memory_bytes as f64 / 1e6,
        t.parse_s,
        s.ground_time_s,
        s.search_time_s,
        t.total_s
    );
}

/// The `--json` report of a planner run.
fn json_report(status: &str, solved: Option<&Solved>, s: Stats, t: &Timings, graph: bool) -> Value {
    let mut v = json!({
        "status": status,
        "search": t.search,
        // Derived from the planner's serializable statistics.
        "statistics": serde_json::to_value(&s).unwrap_or(Value::Null),
        "timings": {
            "parse_s": t.parse_s,
            "ground_s": s.ground_time_s,
            "search_s": s.search_time_s,
            "total_s": t.total_s,
        },
    });
    if let Some(sol) = solved {
        v["plan"] = Value::Array(
            sol.plan
                .steps
                .iter()
                .map(|st| Value::String(st.to_string()))
                .collect(),
        );
        v["cost"] = json!(sol.cost);
        v["unit_cost"] = json!(sol.unit_cost);
        if graph {
            v["steps"] = steps_json(&sol.steps);
        }
    }
    v
}

/// The report with the PDDL texts (`--show-pddl`) and the pipeline's notes
/// (a fallback to the whole graph and why), where there are any.
fn with_pddl(mut v: Value, pddl: Option<(String, String)>, notes: &[String]) -> Value {
    if !notes.is_empty() {
        v["notes"] = json!(notes);
    }
    if let Some((d, p)) = pddl {
        v["domain_pddl"] = json!(d);
        v["problem_pddl"] = json!(p);
    }
    v
}

/// The `steps` array: skill, target, part, edge, text per plan step.
pub fn steps_json(meanings: &[StepMeaning]) -> Value {
    Value::Array(
        meanings
            .iter()
            .map(|m| {
                json!({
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
    )
}
