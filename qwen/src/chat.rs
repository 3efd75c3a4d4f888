//! One chat turn with a loaded checkpoint: Qwen2.5-VL's chat template
//! (system, then the user's images before the text), image placeholders
//! expanded to one `<|image_pad|>` per merged patch group, tokenization,
//! generation and decoding.

use crate::checkpoint::Checkpoint;
use crate::error::{QwenError, Result};
use crate::generate::{Finish, GenerateOptions, generate};
use crate::processor::{ImageProcessor, ProcessedImage};

/// The model's answer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChatOutput {
    /// The decoded text (special tokens skipped).
    pub text: String,
    /// The generated token ids.
    pub tokens: Vec<u32>,
    /// Tokens in the prompt.
    pub prompt_tokens: usize,
    /// Why generation ended.
    pub finish: Finish,
}

/// The system prompt the chat template uses when none is given.
pub const DEFAULT_SYSTEM: &str = "You are a helpful assistant.";

/// The prompt text of one user turn with the placeholders already expanded
/// (`tokens_per_image[i]` pads for image `i`), ending where the assistant
/// answers.
pub fn chat_prompt(system: &str, user: &str, tokens_per_image: &[usize]) -> String {
    // As the released chat template: a default system turn when none is given.
    let system = if system.is_empty() {
        DEFAULT_SYSTEM
    } else {
        system
    };
    let mut s = String::from("<|im_start|>system\n");
    s.push_str(system);
    s.push_str("<|im_end|>\n");
    s.push_str("<|im_start|>user\n");
    for &n in tokens_per_image {
        s.push_str("<|vision_start|>");
        for _ in 0..n {
            s.push_str("<|image_pad|>");
        }
        s.push_str("<|vision_end|>");
    }
    s.push_str(user);
    s.push_str("<|im_end|>\n<|im_start|>assistant\n");
    s
}

impl Checkpoint {
    /// Tokenizes text (special tokens in the text are recognized; nothing added).
    pub fn encode(&self, text: &str) -> Result<Vec<u32>> {
        let enc = self
            .tokenizer
            .encode(text, false)
            .map_err(|e| QwenError::Tokenizer(e.to_string()))?;
        Ok(enc.get_ids().to_vec())
    }

    /// Decodes tokens, skipping special tokens.
    pub fn decode(&self, tokens: &[u32]) -> Result<String> {
        self.tokenizer
            .decode(tokens, true)
            .map_err(|e| QwenError::Tokenizer(e.to_string()))
    }

    /// Preprocesses encoded images.
    pub fn preprocess(&self, images: &[&[u8]]) -> Result<Vec<ProcessedImage>> {
        let processor = ImageProcessor::new(self.processor.clone());
        images
            .iter()
            .enumerate()
            .map(|(i, bytes)| {
                processor.preprocess_bytes(bytes).map_err(|e| match e {
                    QwenError::Image(m) => QwenError::Image(format!("image {}: {m}", i + 1)),
                    other => other,
                })
            })
            .collect()
    }

    /// The token ids of a chat prompt for already preprocessed images.
    pub fn prompt_ids(
        &self,
        system: &str,
        user: &str,
        images: &[ProcessedImage],
    ) -> Result<Vec<u32>> {
        let merge = self.config.vision.spatial_merge_size;
        let counts: Vec<usize> = images.iter().map(|i| i.num_tokens(merge)).collect();
        self.encode(&chat_prompt(system, user, &counts))
    }

    /// Answers one user turn with images (encoded PNG/JPEG bytes).
    pub fn chat(
        &self,
        system: &str,
        user: &str,
        images: &[&[u8]],
        opts: &GenerateOptions,
    ) -> Result<ChatOutput> {
        let processed = self.preprocess(images)?;
        let ids = self.prompt_ids(system, user, &processed)?;
        let pixels = if processed.is_empty() {
            None
        } else {
            Some(ImageProcessor::batch(&processed, &self.device)?)
        };
        let mut opts = opts.clone();
        for t in &self.stop_tokens {
            if !opts.stop_tokens.contains(t) {
                opts.stop_tokens.push(*t);
            }
        }
        let generation = generate(&self.model, &ids, pixels.as_ref(), &opts)?;
        Ok(ChatOutput {
            text: self.decode(&generation.tokens)?,
            tokens: generation.tokens,
            prompt_tokens: ids.len(),
            finish: generation.finish,
        })
    }
}
