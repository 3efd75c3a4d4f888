//! Reading a Hugging Face checkpoint directory: `config.json`,
//! `preprocessor_config.json`, `tokenizer.json`, optional
//! `generation_config.json`, and memory-mapped `*.safetensors` (one file or
//! shards listed by `model.safetensors.index.json`). The only file I/O of
//! the crate; the model code takes a `VarBuilder`.

use std::path::{Path, PathBuf};

use candle_core::{DType, Device};
use candle_nn::VarBuilder;
use serde_json::Value;
use tokenizers::Tokenizer;

use crate::config::{Config, ProcessorConfig};
use crate::error::{QwenError, Result};
use crate::model::Model;

/// The largest JSON file read from a checkpoint (64 MiB; tokenizers are ~10).
const MAX_JSON_BYTES: u64 = 64 * 1024 * 1024;

/// A loaded checkpoint.
pub struct Checkpoint {
    /// The directory.
    pub dir: PathBuf,
    /// The model config.
    pub config: Config,
    /// The image processor settings.
    pub processor: ProcessorConfig,
    /// The tokenizer.
    pub tokenizer: Tokenizer,
    /// Tokens that end generation: the configs' `eos_token_id`s and the
    /// tokenizer's `<|im_end|>` and `<|endoftext|>`.
    pub stop_tokens: Vec<u32>,
    /// The weights.
    pub model: Model,
    /// Where the model runs.
    pub device: Device,
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> QwenError {
    QwenError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn read_json_text(path: &Path) -> Result<String> {
    let len = std::fs::metadata(path).map_err(|e| io_err(path, e))?.len();
    if len > MAX_JSON_BYTES {
        return Err(io_err(
            path,
            format!("{len} bytes, over the limit of {MAX_JSON_BYTES}"),
        ));
    }
    std::fs::read_to_string(path).map_err(|e| io_err(path, e))
}

/// Wraps a config error with the file it came from.
fn in_file(path: &Path, e: QwenError) -> QwenError {
    match e {
        QwenError::Config { key, message } => QwenError::Config {
            key: format!("{}: {key}", path.display()),
            message,
        },
        QwenError::UnknownLayout(m) => QwenError::UnknownLayout(format!("{}: {m}", path.display())),
        other => other,
    }
}

/// The safetensors files of a checkpoint, sorted.
pub fn safetensors_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let index = dir.join("model.safetensors.index.json");
    if index.is_file() {
        let value: Value = serde_json::from_str(&read_json_text(&index)?)
            .map_err(|e| io_err(&index, format!("not JSON: {e}")))?;
        let map = value
            .get("weight_map")
            .and_then(Value::as_object)
            .ok_or_else(|| io_err(&index, "no 'weight_map' object"))?;
        let mut files: Vec<PathBuf> = Vec::new();
        for (tensor, file) in map {
            let file = file
                .as_str()
                .filter(|f| !f.contains('/') && !f.contains('\\') && !f.starts_with('.'))
                .ok_or_else(|| io_err(&index, format!("weight_map.{tensor}: not a file name")))?;
            let path = dir.join(file);
            if !files.contains(&path) {
                files.push(path);
            }
        }
        files.sort();
        return Ok(files);
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| io_err(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "safetensors"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(io_err(dir, "no *.safetensors files"));
    }
    Ok(files)
}

/// Memory-maps safetensors files into a var builder.
pub fn mmap_weights(
    files: &[PathBuf],
    dtype: DType,
    device: &Device,
) -> Result<VarBuilder<'static>> {
    for f in files {
        if !f.is_file() {
            return Err(io_err(f, "missing (named by the checkpoint)"));
        }
    }
    // SAFETY: the files are mapped read-only; candle requires that they are
    // not modified while mapped, which holds for a checkpoint directory that
    // nothing writes to while the model runs (a truncated file is detected
    // by the safetensors header check).
    #[allow(unsafe_code)]
    let vb = unsafe { VarBuilder::from_mmaped_safetensors(files, dtype, device) };
    vb.map_err(|e| io_err(files.first().map_or(Path::new("?"), |p| p), e))
}

/// Stop tokens: config and generation config `eos_token_id`s plus the chat
/// end tokens the tokenizer knows.
fn stop_tokens(dir: &Path, config: &Config, tokenizer: &Tokenizer) -> Result<Vec<u32>> {
    let mut stops = config.eos_token_ids.clone();
    let gen_path = dir.join("generation_config.json");
    if gen_path.is_file() {
        let value: Value = serde_json::from_str(&read_json_text(&gen_path)?)
            .map_err(|e| io_err(&gen_path, format!("not JSON: {e}")))?;
        let ids: Vec<&Value> = match value.get("eos_token_id") {
            None | Some(Value::Null) => Vec::new(),
            Some(Value::Array(items)) => items.iter().collect(),
            Some(v) => vec![v],
        };
        for v in ids {
            let id = v
                .as_u64()
                .and_then(|n| u32::try_from(n).ok())
                .ok_or_else(|| io_err(&gen_path, format!("eos_token_id: {v} is not a token id")))?;
            stops.push(id);
        }
    }
    for t in ["<|im_end|>", "<|endoftext|>"] {
        if let Some(id) = tokenizer.token_to_id(t) {
            stops.push(id);
        }
    }
    stops.sort_unstable();
    stops.dedup();
    Ok(stops)
}

/// Checks that the tokenizer's special tokens have the config's ids.
fn check_tokenizer(path: &Path, config: &Config, tokenizer: &Tokenizer) -> Result<()> {
    for (token, id) in [
        ("<|image_pad|>", config.image_token_id),
        ("<|vision_start|>", config.vision_start_token_id),
        ("<|vision_end|>", config.vision_end_token_id),
    ] {
        match tokenizer.token_to_id(token) {
            Some(t) if t == id => {}
            Some(t) => {
                return Err(QwenError::Tokenizer(format!(
                    "{}: {token} is token {t}, config.json says {id}",
                    path.display()
                )));
            }
            None => {
                return Err(QwenError::Tokenizer(format!(
                    "{}: has no {token} token",
                    path.display()
                )));
            }
        }
    }
    for token in ["<|im_start|>", "<|im_end|>"] {
        if tokenizer.token_to_id(token).is_none() {
            return Err(QwenError::Tokenizer(format!(
                "{}: has no {token} token (the chat template needs it)",
                path.display()
            )));
        }
    }
    Ok(())
}

impl Checkpoint {
    /// Reads the model config of a checkpoint directory.
    pub fn read_config(dir: &Path) -> Result<Config> {
        let path = dir.join("config.json");
        Config::from_json_str(&read_json_text(&path)?).map_err(|e| in_file(&path, e))
    }

    /// Loads a checkpoint directory with weights in `dtype` on `device`.
    pub fn open(dir: &Path, dtype: DType, device: &Device) -> Result<Checkpoint> {
        if !dir.is_dir() {
            return Err(io_err(dir, "not a directory"));
        }
        let config = Checkpoint::read_config(dir)?;
        let pre_path = dir.join("preprocessor_config.json");
        let processor = ProcessorConfig::from_json_str(&read_json_text(&pre_path)?)
            .map_err(|e| in_file(&pre_path, e))?;
        if processor.patch_size != config.vision.patch_size
            || processor.merge_size != config.vision.spatial_merge_size
            || processor.temporal_patch_size != config.vision.temporal_patch_size
        {
            return Err(QwenError::Config {
                key: format!(
                    "{}: patch_size/merge_size/temporal_patch_size",
                    pre_path.display()
                ),
                message: "differ from config.json's vision_config".into(),
            });
        }
        let tok_path = dir.join("tokenizer.json");
        let len = std::fs::metadata(&tok_path)
            .map_err(|e| io_err(&tok_path, e))?
            .len();
        if len > MAX_JSON_BYTES {
            return Err(io_err(&tok_path, format!("{len} bytes, over the limit")));
        }
        let tokenizer = Tokenizer::from_file(&tok_path)
            .map_err(|e| QwenError::Tokenizer(format!("{}: {e}", tok_path.display())))?;
        check_tokenizer(&tok_path, &config, &tokenizer)?;
        let stop_tokens = stop_tokens(dir, &config, &tokenizer)?;
        let files = safetensors_files(dir)?;
        let vb = mmap_weights(&files, dtype, device)?;
        let model = Model::load(vb, &config)?;
        Ok(Checkpoint {
            dir: dir.to_path_buf(),
            config,
            processor,
            tokenizer,
            stop_tokens,
            model,
            device: device.clone(),
        })
    }
}
