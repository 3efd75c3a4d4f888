//! `momagraph perceive`: images and an instruction through a VLM backend to
//! a task scene graph, its validation report, and with `--plan` a plan.

use std::path::{Path, PathBuf};
use std::time::Duration;

use clap::{Args, ValueEnum};
use momagraph_graph::json::to_canonical_json;
use momagraph_graph::validate::{Severity, has_errors, validate};
use momagraph_vlm::backend::replay::Replay;
use momagraph_vlm::backend::{Backend, Image};
use momagraph_vlm::perceive::perceive;
use serde_json::json;

use crate::cli::output::{print_error, print_stdout};

/// The backends `perceive` can use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BackendKind {
    /// An OpenAI-compatible chat-completions server (vLLM, SGLang, Ollama, llama.cpp).
    Openai,
    /// Recorded model outputs (--responses).
    Replay,
    /// Qwen2.5-VL run locally with candle from a checkpoint directory (--checkpoint).
    Candle,
}

/// The weight type of the candle backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DtypeArg {
    /// 32-bit floats.
    F32,
    /// bfloat16 (half the memory).
    Bf16,
}

/// Which backend answers, and its settings (shared by `perceive` and `bench`).
#[derive(Debug, Args)]
pub struct BackendOptions {
    /// Which backend answers.
    #[arg(long, value_enum)]
    pub backend: BackendKind,
    /// Base URL of the server (openai).
    #[arg(long, value_name = "URL", default_value = "http://127.0.0.1:8000/v1")]
    pub base_url: String,
    /// Served model name (openai).
    #[arg(long, value_name = "NAME", required_if_eq("backend", "openai"))]
    pub model: Option<String>,
    /// Environment variable holding the API key (openai; unset means no key).
    #[arg(long, value_name = "VAR", default_value = "OPENAI_API_KEY")]
    pub api_key_env: String,
    /// Sampling temperature; 0 is greedy (openai, candle).
    #[arg(long, default_value_t = 0.0)]
    pub temperature: f64,
    /// Most tokens to generate (openai, candle).
    #[arg(long, visible_alias = "max-new-tokens", default_value_t = 2048)]
    pub max_tokens: u32,
    /// A Hugging Face Qwen2.5-VL checkpoint directory: config.json,
    /// *.safetensors, tokenizer.json, preprocessor_config.json (candle).
    #[arg(long, value_name = "DIR", required_if_eq("backend", "candle"))]
    pub checkpoint: Option<PathBuf>,
    /// Seed of the sampler when --temperature is above 0 (candle).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Nucleus sampling: keep the likeliest tokens up to this mass (candle).
    #[arg(long, value_name = "P", default_value_t = 1.0)]
    pub top_p: f64,
    /// Weight type (candle).
    #[arg(long, value_enum, default_value = "f32")]
    pub dtype: DtypeArg,
    /// Seconds per attempt (openai).
    #[arg(long, value_name = "SECS", default_value_t = 120.0)]
    pub timeout: f64,
    /// Attempts after the first on time-outs and server errors (openai).
    #[arg(long, default_value_t = 2)]
    pub retries: u32,
    /// Recorded outputs: a file, a JSONL of {"id", "output"}, or a directory (replay).
    #[arg(long, value_name = "FILE", required_if_eq("backend", "replay"))]
    pub responses: Option<PathBuf>,
}

/// Arguments of `momagraph perceive`.
#[derive(Debug, Args)]
#[command(
    after_help = "Prints the graph in canonical JSON on stdout and the parse notes and \
validation report on stderr. With --plan, the graph is compiled and planned for as `momagraph \
plan` does, and the plan goes to stdout instead (save the graph with --out). The API key is read \
from the environment variable named by --api-key-env and never printed. Exit status: 0 a valid \
graph (and with --plan a plan), 1 no graph, an invalid graph or a backend error, 3/4 as for plan. \
The candle backend runs Qwen2.5-VL (MomaGraph-R1's architecture) in-process from --checkpoint: \
greedy at --temperature 0, else sampled with --seed and --top-p; on the CPU unless built with CUDA."
)]
pub struct PerceiveArgs {
    /// The backend and its settings.
    #[command(flatten)]
    pub backend: BackendOptions,
    /// The item's id, to pick its output from a replay JSONL or directory.
    #[arg(long)]
    pub id: Option<String>,
    /// The views (png, jpg, webp, gif, bmp), in order.
    #[arg(long, value_name = "IMG", num_args = 1..)]
    pub images: Vec<PathBuf>,
    /// The task instruction.
    #[arg(long)]
    pub task: String,
    /// Compile the graph and plan for it.
    #[arg(long)]
    pub plan: bool,
    /// Also write the graph (canonical JSON) to this file.
    #[arg(long, value_name = "GRAPH.json")]
    pub out: Option<PathBuf>,
    /// Print one JSON object (graph, notes, diagnostics, raw output) instead.
    #[arg(long, conflicts_with = "plan")]
    pub json: bool,
    /// Also print the model's text as decoded, on stderr (any backend).
    #[arg(long)]
    pub raw: bool,
}

/// Builds the backend the options name.
pub fn make_backend(args: &BackendOptions) -> Result<Box<dyn Backend>, String> {
    match args.backend {
        BackendKind::Replay => {
            let path = args
                .responses
                .as_ref()
                .ok_or("--backend replay needs --responses FILE")?;
            Ok(Box::new(Replay::load(path).map_err(|e| e.to_string())?))
        }
        BackendKind::Openai => {
            use momagraph_vlm::backend::openai::{OpenAi, OpenAiConfig};
            let model = args
                .model
                .as_ref()
                .ok_or("--backend openai needs --model NAME")?;
            if !(args.timeout.is_finite() && args.timeout > 0.0) {
                return Err(format!(
                    "--timeout must be a positive number, got {}",
                    args.timeout
                ));
            }
            let mut cfg =
                OpenAiConfig::new(&args.base_url, model).with_key_from_env(&args.api_key_env);
            cfg.temperature = args.temperature;
            cfg.max_tokens = args.max_tokens;
            cfg.timeout = Duration::from_secs_f64(args.timeout);
            cfg.retries = args.retries;
            Ok(Box::new(OpenAi::new(cfg).map_err(|e| e.to_string())?))
        }
        #[cfg(feature = "candle")]
        BackendKind::Candle => {
            use momagraph_vlm::backend::candle::{Candle, CandleConfig, WeightType};
            let dir = args
                .checkpoint
                .as_ref()
                .ok_or("--backend candle needs --checkpoint DIR")?;
            let mut cfg = CandleConfig::new(dir);
            cfg.temperature = args.temperature;
            cfg.max_new_tokens = args.max_tokens as usize;
            cfg.top_p = args.top_p;
            cfg.seed = args.seed;
            cfg.dtype = match args.dtype {
                DtypeArg::F32 => WeightType::F32,
                DtypeArg::Bf16 => WeightType::Bf16,
            };
            Ok(Box::new(Candle::load(cfg).map_err(|e| e.to_string())?))
        }
        #[cfg(not(feature = "candle"))]
        BackendKind::Candle => Err("this build has no candle backend (feature `candle`)".into()),
    }
}

/// Runs the verb; returns the exit code.
pub fn run(args: PerceiveArgs) -> u8 {
    match execute(&args) {
        Ok(code) => code,
        Err(message) => {
            eprintln!("error: {message}");
            1
        }
    }
}

fn execute(args: &PerceiveArgs) -> Result<u8, String> {
    let backend = make_backend(&args.backend)?;
    let images = args
        .images
        .iter()
        .map(|p| Image::load(p))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let p = match perceive(backend.as_ref(), &args.task, images, args.id.clone()) {
        Ok(p) => p,
        Err(e) => {
            print_error(&e);
            return Ok(1);
        }
    };
    let source = backend.name();
    if args.raw {
        eprintln!("{source}: raw output ({} bytes):", p.completion.text.len());
        eprintln!("{}", p.completion.text);
    }
    if p.completion.hit_length_limit() {
        eprintln!("note: {source}: the model stopped at the token limit");
    }
    let Some(graph) = &p.parsed.graph else {
        if args.json {
            let v = json!({"backend": source, "graph": null, "valid": false,
                "notes": p.parsed.notes.iter().map(ToString::to_string).collect::<Vec<_>>(),
                "output": p.completion.text});
            print_stdout(&format!("{v}\n")).map_err(|e| e.to_string())?;
        } else {
            for n in &p.parsed.notes {
                eprintln!("error: {source}: {n}");
            }
        }
        eprintln!("error: no task scene graph could be read from the model's output");
        return Ok(1);
    };
    let diags = validate(graph);
    let valid = !has_errors(&diags);
    let canonical = to_canonical_json(graph);
    if let Some(out) = &args.out {
        std::fs::write(out, &canonical)
            .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    }
    if args.json {
        let graph_value: serde_json::Value =
            serde_json::from_str(&canonical).map_err(|e| e.to_string())?;
        let v = json!({
            "backend": source,
            "graph": graph_value,
            "valid": valid,
            "well_formed": p.parsed.well_formed(),
            "notes": p.parsed.notes.iter().map(ToString::to_string).collect::<Vec<_>>(),
            "diagnostics": diags.iter().map(|d| json!({
                "severity": if d.severity == Severity::Error { "error" } else { "warning" },
                "message": d.to_string(),
            })).collect::<Vec<_>>(),
            "output": p.completion.text,
        });
        print_stdout(&format!("{v}\n")).map_err(|e| e.to_string())?;
        return Ok(if valid { 0 } else { 1 });
    }
    for n in &p.parsed.notes {
        eprintln!("note: {source}: {n}");
    }
    for d in &diags {
        eprintln!("{source}: {d}");
    }
    eprintln!(
        "{}: {} nodes, {} edges, {}",
        source,
        graph.nodes.len(),
        graph.edges.len(),
        if valid { "valid" } else { "invalid" }
    );
    if !args.plan {
        print_stdout(&canonical).map_err(|e| e.to_string())?;
        return Ok(if valid { 0 } else { 1 });
    }
    if !valid {
        eprintln!("error: the perceived graph is invalid; nothing planned");
        return Ok(1);
    }
    plan_graph(&canonical, args.out.as_deref())
}

/// Plans for the perceived graph exactly as `momagraph plan GRAPH.json` does.
fn plan_graph(canonical: &str, saved: Option<&Path>) -> Result<u8, String> {
    let (path, temporary) = match saved {
        Some(p) => (p.to_path_buf(), false),
        None => {
            let p = std::env::temp_dir()
                .join(format!("momagraph-perceived-{}.json", std::process::id()));
            std::fs::write(&p, canonical)
                .map_err(|e| format!("cannot write {}: {e}", p.display()))?;
            (p, true)
        }
    };
    let code = crate::cli::plan::run(crate::cli::plan::PlanArgs {
        graph: Some(path.clone()),
        domain: None,
        problem: None,
        search: None,
        list_searches: false,
        time_limit: None,
        memory_limit: None,
        show_pddl: false,
        json: false,
        quiet: false,
        record: crate::cli::viz::RecordArgs {
            rrd: None,
            spawn: false,
        },
    });
    if temporary {
        let _ = std::fs::remove_file(&path);
    }
    Ok(code)
}
