//! `momagraph score`: the graph reward of a model output against a ground
//! truth, or of every line of a JSONL batch.

use std::io::{BufReader, BufWriter};
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use momagraph_graph::json::load_graph;
use momagraph_vlm::batch::{BatchError, score_jsonl};
use momagraph_vlm::length::LengthMeasure;
use momagraph_vlm::parse::parse_output;
use momagraph_vlm::reward::{LengthPenalty, RewardConfig, ScoreGraph, Weights, reward};
use serde_json::json;

use crate::cli::output::{print_error, print_stdout};

/// The largest prediction file read (64 MiB).
const MAX_PRED_BYTES: u64 = 64 * 1024 * 1024;

/// Arguments of `momagraph score`.
#[derive(Debug, Args)]
#[command(
    after_help = "overall = w_a·(R_action + R_edges + R_nodes)/3 + w_f·R_format + w_l·R_length \
(defaults 0.8, 0.2, 0.5). PRED is a raw model output (reasoning, then `Answer: {json}`) or a \
graph file; GT is a graph file in either JSON form. Lengths are tokens with --tokenizer, else \
characters / 4. With --batch, each line of FILE.jsonl is {\"id\", \"pred\", \"gt\", \"length\"?} \
and one JSON line of scores (or an error) is written per input line (format: vlm/README.md). \
Exit status: 0 scored, 1 unreadable input (with --batch: any line that could not be scored)."
)]
pub struct ScoreArgs {
    /// The model output (or graph) to score.
    #[arg(
        long,
        value_name = "PRED",
        required_unless_present = "batch",
        requires = "gt"
    )]
    pub pred: Option<PathBuf>,
    /// The ground-truth graph.
    #[arg(long, value_name = "GT", requires = "pred")]
    pub gt: Option<PathBuf>,
    /// Score every line of a JSONL file (`-` for stdin) instead.
    #[arg(long, value_name = "FILE.jsonl", conflicts_with_all = ["pred", "gt"])]
    pub batch: Option<PathBuf>,
    /// With --batch: write the scores here instead of stdout.
    #[arg(long, value_name = "OUT.jsonl", requires = "batch")]
    pub out: Option<PathBuf>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Count lengths in tokens of this Hugging Face tokenizer.json.
    #[arg(long, value_name = "tokenizer.json")]
    pub tokenizer: Option<PathBuf>,
    /// The output's length, when it was counted elsewhere (overrides measuring).
    #[arg(long, value_name = "N")]
    pub length: Option<f64>,
    /// Weight of the accuracy terms (w_a).
    #[arg(long, default_value_t = 0.8)]
    pub w_accuracy: f64,
    /// Weight of the format term (w_f).
    #[arg(long, default_value_t = 0.2)]
    pub w_format: f64,
    /// Weight of the length penalty (w_l).
    #[arg(long, default_value_t = 0.5)]
    pub w_length: f64,
    /// L_max of the soft overlong penalty.
    #[arg(long, default_value_t = 2048.0)]
    pub max_len: f64,
    /// L_buffer of the soft overlong penalty.
    #[arg(long, default_value_t = 512.0)]
    pub len_buffer: f64,
}

/// Runs the verb; returns the exit code.
pub fn run(args: ScoreArgs) -> u8 {
    match execute(&args) {
        Ok(code) => code,
        Err(message) => {
            eprintln!("error: {message}");
            1
        }
    }
}

fn read_pred(path: &Path) -> Result<String, String> {
    let err = |e: std::io::Error| format!("cannot read {}: {e}", path.display());
    let len = std::fs::metadata(path).map_err(err)?.len();
    if len > MAX_PRED_BYTES {
        return Err(format!(
            "{} is {len} bytes, over the limit of {MAX_PRED_BYTES}",
            path.display()
        ));
    }
    let bytes = std::fs::read(path).map_err(err)?;
    // A model output with stray bytes is still scored (lossily), not refused.
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

fn execute(args: &ScoreArgs) -> Result<u8, String> {
    let cfg = RewardConfig {
        weights: Weights {
            accuracy: args.w_accuracy,
            format: args.w_format,
            length: args.w_length,
        },
        length: LengthPenalty {
            max_len: args.max_len,
            buffer: args.len_buffer,
        },
    };
    let measure = match &args.tokenizer {
        Some(p) => LengthMeasure::from_tokenizer_file(p).map_err(|e| e.to_string())?,
        None => LengthMeasure::CharsOver4,
    };
    if let Some(batch) = &args.batch {
        return run_batch(batch, args.out.as_deref(), &measure, &cfg);
    }
    let (Some(pred_path), Some(gt_path)) = (&args.pred, &args.gt) else {
        return Err("give --pred PRED and --gt GT, or --batch FILE.jsonl".into());
    };
    let gt = load_graph(gt_path).map_err(|e| format!("ground truth {}: {e}", gt_path.display()))?;
    let text = read_pred(pred_path)?;
    let len = match args.length {
        Some(n) => n,
        None => measure.measure(&text).map_err(|e| e.to_string())?,
    };
    let parsed = parse_output(&text);
    let r = reward(&parsed, &ScoreGraph::from_graph(&gt), len, &cfg);
    let notes: Vec<String> = parsed.notes.iter().map(ToString::to_string).collect();
    let out = if args.json {
        let mut v = serde_json::to_value(r).map_err(|e| e.to_string())?;
        if let Some(m) = v.as_object_mut() {
            m.insert("output_length".into(), json!(len));
            m.insert("length_unit".into(), json!(measure.unit()));
            m.insert("notes".into(), json!(notes));
        }
        format!("{v}\n")
    } else {
        for n in &notes {
            eprintln!("note: {}: {n}", pred_path.display());
        }
        format!(
            "action   {:.4}\nnodes    {:.4}\nedges    {:.4}\nformat   {:.4}\nlength   {:.4}  ({len} {})\noverall  {:.4}\n",
            r.action,
            r.nodes,
            r.edges,
            r.format,
            r.length,
            measure.unit(),
            r.overall
        )
    };
    print_stdout(&out).map_err(|e| e.to_string())?;
    Ok(0)
}

fn run_batch(
    input: &Path,
    out: Option<&Path>,
    measure: &LengthMeasure,
    cfg: &RewardConfig,
) -> Result<u8, String> {
    let start = Instant::now();
    let reader: Box<dyn std::io::BufRead> = if input == Path::new("-") {
        Box::new(std::io::stdin().lock())
    } else {
        let f = std::fs::File::open(input)
            .map_err(|e| format!("cannot read {}: {e}", input.display()))?;
        Box::new(BufReader::new(f))
    };
    let summary = match out {
        Some(p) => {
            let f = std::fs::File::create(p)
                .map_err(|e| format!("cannot write {}: {e}", p.display()))?;
            score_jsonl(reader, BufWriter::new(f), measure, cfg)
        }
        None => score_jsonl(
            reader,
            BufWriter::new(std::io::stdout().lock()),
            measure,
            cfg,
        ),
    };
    let summary = match summary {
        Ok(s) => s,
        // A closed pipe (`| head`) is not an error.
        Err(BatchError::Write(e)) if e.kind() == std::io::ErrorKind::BrokenPipe => return Ok(0),
        Err(e) => {
            print_error(&e);
            return Ok(1);
        }
    };
    let secs = start.elapsed().as_secs_f64();
    eprintln!(
        "scored {} lines ({} could not be scored), mean overall {:.4}, in {secs:.3} s",
        summary.scored, summary.errors, summary.mean_overall
    );
    Ok(if summary.errors == 0 { 0 } else { 1 })
}
