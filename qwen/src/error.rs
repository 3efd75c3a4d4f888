//! The crate's error type.

/// Why a checkpoint could not be loaded or run.
#[derive(Debug, thiserror::Error)]
pub enum QwenError {
    /// A config key is missing or has the wrong type or value.
    #[error("config key '{key}': {message}")]
    Config {
        /// The key, dotted from the root (`text_config.hidden_size`).
        key: String,
        /// What is wrong.
        message: String,
    },
    /// The config is in neither known layout.
    #[error("unknown config layout: {0}")]
    UnknownLayout(String),
    /// The checkpoint lacks a tensor the model needs.
    #[error("tensor '{name}' is missing from the checkpoint")]
    MissingTensor {
        /// The full tensor name.
        name: String,
    },
    /// A tensor has another shape than the config implies.
    #[error("tensor '{name}' has shape {found:?}, the config implies {expected:?}")]
    WrongShape {
        /// The full tensor name.
        name: String,
        /// The shape the config implies.
        expected: Vec<usize>,
        /// The shape in the checkpoint.
        found: Vec<usize>,
    },
    /// An image could not be decoded or has an unusable size.
    #[error("image: {0}")]
    Image(String),
    /// The prompt does not fit the images (placeholder counts differ).
    #[error("prompt: {0}")]
    Prompt(String),
    /// The tokenizer could not be loaded or failed.
    #[error("tokenizer: {0}")]
    Tokenizer(String),
    /// A checkpoint file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A tensor operation failed.
    #[error("tensor operation: {0}")]
    Candle(#[from] candle_core::Error),
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, QwenError>;
