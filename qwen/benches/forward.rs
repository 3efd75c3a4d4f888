//! Tokens per second of our Qwen2.5-VL against transformers on the CPU, in
//! the same run, and the memory the 7B checkpoint needs in bf16.
//!
//! ```text
//! cargo bench -p momagraph-qwen --bench forward
//! ```
//!
//! * the tiny fixture (qwen/tests/data/tiny), one image + prompt;
//! * a random checkpoint of realistic width (text 2048 wide with 16 heads
//!   and GQA 2, MLP 11008; the 7B's vision tower width 1280, 16 heads, MLP
//!   3420; 2 layers each to fit a shared CPU; a 336×224 view, 96 image
//!   tokens), made once into
//!   `$MOMAGRAPH_QWEN_BENCH_DIR` (default ~/.cache/momagraph-qwen-bench) by
//!   scripts/make_qwen_fixture.py --large;
//! * for both, prefill (prompt tokens/s) and greedy decode (new tokens/s),
//!   best of a few runs, ours and transformers' (scripts/qwen_bench_peer.py
//!   in the venv of scripts/qwen-fixture-venv.sh, f32, eager attention,
//!   the same thread count), and the ratio ours / theirs;
//! * the 7B's parameters from qwen/configs/qwen2.5-vl-7b-instruct/config.json:
//!   our tensor list (checked against real tensor sizes in tests/errors.rs)
//!   against transformers' model built on the meta device, and the bf16 bytes.
//!
//! Without the venv only our side and our parameter count are printed.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use momagraph_qwen::model::parameter_count;
use momagraph_qwen::{Checkpoint, DType, Device, GenerateOptions, ImageProcessor, generate};

const REPEATS: usize = 3;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn venv_python() -> Option<PathBuf> {
    let venv = std::env::var_os("MOMAGRAPH_QWEN_VENV")
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/momagraph-qwen-venv"))
        })?;
    let py = venv.join("bin/python");
    venv.join(".momagraph-qwen-v1").is_file().then_some(py)
}

/// The threads candle's CPU matmul and rayon use (`RAYON_NUM_THREADS`, else
/// the cores); transformers is given the same (`torch.set_num_threads`).
fn threads() -> usize {
    candle_core::utils::get_num_threads()
}

struct Timing {
    prompt_tokens: usize,
    new_tokens: usize,
    prefill_s: f64,
    decode_s: f64,
    /// The vision tower alone (part of prefill).
    vision_s: f64,
}

fn ours(dir: &Path, image: &Path, new_tokens: usize) -> (Timing, Vec<u32>) {
    let ckpt = Checkpoint::open(dir, DType::F32, &Device::Cpu).unwrap();
    let processed = ckpt.preprocess(&[&std::fs::read(image).unwrap()]).unwrap();
    let ids = ckpt
        .prompt_ids(
            "You are a helpful assistant.",
            "Describe the scene.",
            &processed,
        )
        .unwrap();
    let pixels = ImageProcessor::batch(&processed, &Device::Cpu).unwrap();
    let opts = GenerateOptions {
        max_new_tokens: new_tokens,
        ..GenerateOptions::default()
    };
    let (mut prefill, mut total, mut vision) = (f64::MAX, f64::MAX, f64::MAX);
    for _ in 0..REPEATS {
        let t = Instant::now();
        ckpt.model
            .vision()
            .forward(&pixels.pixel_values, &pixels.grids)
            .unwrap();
        vision = vision.min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        ckpt.model.prefill(&ids, Some(&pixels), 1).unwrap();
        prefill = prefill.min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let g = generate(&ckpt.model, &ids, Some(&pixels), &opts).unwrap();
        assert_eq!(g.tokens.len(), new_tokens);
        total = total.min(t.elapsed().as_secs_f64());
    }
    let timing = Timing {
        prompt_tokens: ids.len(),
        new_tokens,
        prefill_s: prefill,
        decode_s: (total - prefill).max(1e-9),
        vision_s: vision,
    };
    (timing, ids)
}

fn theirs(
    py: &Path,
    dir: &Path,
    image: &Path,
    ids: &[u32],
    new_tokens: usize,
) -> Option<(f64, f64, f64)> {
    let spec = serde_json::json!({
        "input_ids": ids, "images": [image], "new_tokens": new_tokens,
        "repeats": REPEATS, "threads": threads(),
    });
    let spec_path =
        std::env::temp_dir().join(format!("momagraph-qwen-bench-{}.json", std::process::id()));
    std::fs::write(&spec_path, spec.to_string()).unwrap();
    let out = Command::new(py)
        .arg(root().join("../scripts/qwen_bench_peer.py"))
        .args(["time".as_ref(), dir.as_os_str(), spec_path.as_os_str()])
        .output()
        .ok()?;
    let _ = std::fs::remove_file(&spec_path);
    if !out.status.success() {
        eprintln!(
            "transformers failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        return None;
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let v: serde_json::Value = serde_json::from_str(text.lines().last()?).ok()?;
    let torch_threads = v["torch_threads"].as_u64()?;
    if torch_threads as usize != threads() {
        eprintln!(
            "transformers ran on {torch_threads} threads, ours on {}",
            threads()
        );
    }
    Some((
        v["prefill_s"].as_f64()?,
        v["decode_s"].as_f64()?,
        v["vision_s"].as_f64()?,
    ))
}

fn report(name: &str, dir: &Path, image: &Path, new_tokens: usize, py: Option<&Path>) {
    let (t, ids) = ours(dir, image, new_tokens);
    let prefill_tps = t.prompt_tokens as f64 / t.prefill_s;
    let decode_tps = t.new_tokens as f64 / t.decode_s;
    println!(
        "{name}: {} prompt tokens, {} new; ours: prefill {prefill_tps:.1} tok/s, decode {decode_tps:.1} tok/s",
        t.prompt_tokens, t.new_tokens
    );
    println!(
        "{name}: ours: prefill {:.1} ms = vision tower {:.1} ms + decoder and head {:.1} ms",
        t.prefill_s * 1e3,
        t.vision_s * 1e3,
        (t.prefill_s - t.vision_s) * 1e3
    );
    if let Some((pp, pd, pv)) = py.and_then(|py| theirs(py, dir, image, &ids, new_tokens)) {
        let (their_prefill, their_decode) = (t.prompt_tokens as f64 / pp, t.new_tokens as f64 / pd);
        println!(
            "{name}: transformers: prefill {their_prefill:.1} tok/s, decode {their_decode:.1} tok/s; \
             ratio ours/transformers: prefill {:.2}, decode {:.2} (>= 1: not slower)",
            prefill_tps / their_prefill,
            decode_tps / their_decode
        );
        println!(
            "{name}: speed ratio ours/transformers by stage: vision tower {:.2}, decoder and head {:.2}",
            pv / t.vision_s,
            (pp - pv) / (t.prefill_s - t.vision_s)
        );
    }
}

fn large_dir(py: Option<&Path>) -> Option<PathBuf> {
    let dir = std::env::var_os("MOMAGRAPH_QWEN_BENCH_DIR")
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/momagraph-qwen-bench"))
        })?;
    let large = dir.join("large");
    if !large.join("model.safetensors").is_file() {
        let py = py?;
        let status = Command::new(py)
            .arg(root().join("../scripts/make_qwen_fixture.py"))
            .arg(dir.join("tiny"))
            .arg("--large")
            .arg(&large)
            .status()
            .ok()?;
        if !status.success() {
            return None;
        }
    }
    Some(large)
}

fn main() {
    let py = venv_python();
    if py.is_none() {
        println!("no venv (scripts/qwen-fixture-venv.sh): transformers not measured");
    }
    println!("threads: {} (ours and transformers)", threads());
    let tiny = root().join("tests/data/tiny");
    report("tiny", &tiny, &tiny.join("scene.png"), 32, py.as_deref());
    match large_dir(py.as_deref()) {
        Some(large) => report(
            "realistic width",
            &large,
            &large.join("view.png"),
            8,
            py.as_deref(),
        ),
        None => println!("realistic width: no checkpoint (needs the venv to make it)"),
    }
    let cfg_dir = root().join("configs/qwen2.5-vl-7b-instruct");
    let cfg = Checkpoint::read_config(&cfg_dir).unwrap();
    let params = parameter_count(&cfg);
    let gib = (params * 2) as f64 / (1u64 << 30) as f64;
    println!(
        "7B: {params} parameters, {gib:.2} GiB of weights in bf16 (plus the KV cache and activations)"
    );
    if let Some(py) = &py {
        let out = Command::new(py)
            .arg(root().join("../scripts/qwen_bench_peer.py"))
            .arg("params")
            .arg(&cfg_dir)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        match text
            .lines()
            .last()
            .and_then(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        {
            Some(v) => {
                let theirs = v["params"].as_u64().unwrap_or(0);
                println!(
                    "7B: transformers counts {theirs} parameters: {}",
                    if theirs == params {
                        "equal"
                    } else {
                        "DIFFERENT"
                    }
                );
            }
            None => println!(
                "7B: transformers failed: {}",
                String::from_utf8_lossy(&out.stderr)
            ),
        }
    }
}
