//! Qwen2.5-VL in candle, laid out as candle's own models: [`config`]
//! (both `config.json` layouts), [`processor`] (image preprocessing),
//! [`vision`] (the vision tower), [`text`] (the Qwen2 decoder with
//! multimodal RoPE), [`model`] (the two joined), [`generate`] (greedy and
//! sampled decoding). Model code takes a `VarBuilder` (`Model::load(vb,
//! &cfg)`) and does no file I/O; [`checkpoint`] reads a Hugging Face
//! checkpoint directory (memory-mapped safetensors) and [`chat`] runs one
//! chat turn.
//!
//! Checked token for token against transformers on a tiny random checkpoint
//! (tests/data, made by scripts/make_qwen_fixture.py).

pub mod chat;
pub mod checkpoint;
pub mod config;
pub mod error;
pub mod generate;
pub mod model;
pub mod processor;
pub mod text;
pub mod vision;
pub mod weights;

pub use candle_core::{DType, Device};
pub use chat::{ChatOutput, chat_prompt};
pub use checkpoint::Checkpoint;
pub use config::{Config, ProcessorConfig, TextConfig, VisionConfig};
pub use error::{QwenError, Result};
pub use generate::{Finish, GenerateOptions, Generation, Sampler, generate};
pub use model::Model;
pub use processor::{ImageProcessor, PixelBatch, ProcessedImage, smart_resize};

/// The device to run on: the first CUDA GPU when candle was built with CUDA
/// (`RUSTFLAGS="--cfg momagraph_cuda"`) and one is present, else the CPU.
pub fn default_device() -> Result<Device> {
    Ok(Device::cuda_if_available(0)?)
}
