//! A local backend: Qwen2.5-VL (MomaGraph-R1's architecture) run in-process
//! with candle from a Hugging Face checkpoint directory (`config.json`,
//! `*.safetensors`, `tokenizer.json`, `preprocessor_config.json`); see the
//! `momagraph-qwen` crate. CPU by default, the first CUDA GPU when built
//! with the `cuda` feature. Greedy at temperature 0, else seeded sampling.

use std::path::PathBuf;

use momagraph_qwen::{Checkpoint, DType, GenerateOptions};

use super::{Backend, BackendError, Completion, Request};

/// The weight type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WeightType {
    /// 32-bit floats (the reference precision).
    #[default]
    F32,
    /// bfloat16 (half the memory; the released checkpoints' type).
    Bf16,
}

/// Settings of the backend.
#[derive(Debug, Clone)]
pub struct CandleConfig {
    /// The checkpoint directory.
    pub checkpoint: PathBuf,
    /// The weight type.
    pub dtype: WeightType,
    /// Most tokens to generate.
    pub max_new_tokens: usize,
    /// 0 for greedy decoding; otherwise the sampling temperature.
    pub temperature: f64,
    /// Nucleus sampling mass (1 keeps every token).
    pub top_p: f64,
    /// Seed of the sampler.
    pub seed: u64,
}

impl CandleConfig {
    /// Greedy decoding of up to 2048 tokens in f32 from `checkpoint`.
    pub fn new(checkpoint: impl Into<PathBuf>) -> CandleConfig {
        CandleConfig {
            checkpoint: checkpoint.into(),
            dtype: WeightType::F32,
            max_new_tokens: 2048,
            temperature: 0.0,
            top_p: 1.0,
            seed: 0,
        }
    }
}

/// A loaded local model.
pub struct Candle {
    ckpt: Checkpoint,
    cfg: CandleConfig,
}

impl Candle {
    /// Loads the checkpoint (weights memory-mapped).
    pub fn load(cfg: CandleConfig) -> Result<Candle, BackendError> {
        let err = |e: momagraph_qwen::QwenError| BackendError::Model {
            checkpoint: cfg.checkpoint.clone(),
            message: e.to_string(),
        };
        // Checked here so that a bad setting fails before the weights load.
        momagraph_qwen::Sampler::new(cfg.temperature, cfg.top_p, cfg.seed).map_err(err)?;
        let device = momagraph_qwen::default_device().map_err(err)?;
        let dtype = match cfg.dtype {
            WeightType::F32 => DType::F32,
            WeightType::Bf16 => DType::BF16,
        };
        let ckpt = Checkpoint::open(&cfg.checkpoint, dtype, &device).map_err(err)?;
        Ok(Candle { ckpt, cfg })
    }
}

impl Backend for Candle {
    fn name(&self) -> String {
        let dir = self.cfg.checkpoint.file_name().map_or_else(
            || self.cfg.checkpoint.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        format!("candle:{dir}")
    }

    fn complete(&self, request: &Request) -> Result<Completion, BackendError> {
        let images: Vec<&[u8]> = request.images.iter().map(|i| i.bytes.as_slice()).collect();
        let opts = GenerateOptions {
            max_new_tokens: self.cfg.max_new_tokens,
            temperature: self.cfg.temperature,
            top_p: self.cfg.top_p,
            seed: self.cfg.seed,
            stop_tokens: Vec::new(),
        };
        let out = self
            .ckpt
            .chat(&request.system, &request.user, &images, &opts)
            .map_err(|e| BackendError::Model {
                checkpoint: self.cfg.checkpoint.clone(),
                message: e.to_string(),
            })?;
        Ok(Completion {
            text: out.text,
            finish_reason: Some(out.finish.as_str().to_string()),
            completion_tokens: Some(out.tokens.len() as u64),
        })
    }
}
