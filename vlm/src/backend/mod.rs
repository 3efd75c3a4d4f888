//! Model backends behind one trait: a request (system prompt, user text,
//! images) goes in, the model's text comes out.
//!
//! * [`replay::Replay`]: recorded outputs from files, for evaluation without
//!   a model;
//! * [`openai::OpenAi`] (feature `http`): an OpenAI-compatible
//!   chat-completions server (vLLM, SGLang, Ollama, llama.cpp server);
//! * [`candle::Candle`] (feature `candle`): Qwen2.5-VL run locally from a
//!   checkpoint directory.

use std::path::{Path, PathBuf};

#[cfg(feature = "candle")]
pub mod candle;
#[cfg(feature = "http")]
pub mod openai;
pub mod replay;

/// One image of a request.
#[derive(Clone, PartialEq, Eq)]
pub struct Image {
    /// The MIME type (`image/png`, `image/jpeg`, ...).
    pub mime: String,
    /// The encoded image bytes.
    pub bytes: Vec<u8>,
}

impl std::fmt::Debug for Image {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Image({}, {} bytes)", self.mime, self.bytes.len())
    }
}

/// The largest image file read (32 MiB).
pub const MAX_IMAGE_BYTES: u64 = 32 * 1024 * 1024;

impl Image {
    /// Reads an image file; the MIME type comes from the extension.
    pub fn load(path: &Path) -> Result<Image, BackendError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        let mime = match ext.as_str() {
            "png" => "image/png",
            "jpg" | "jpeg" => "image/jpeg",
            "webp" => "image/webp",
            "gif" => "image/gif",
            "bmp" => "image/bmp",
            _ => {
                return Err(BackendError::Image {
                    path: path.to_path_buf(),
                    message: format!(
                        "unknown image type '{ext}' (expected png, jpg, jpeg, webp, gif or bmp)"
                    ),
                });
            }
        };
        let io = |e: std::io::Error| BackendError::Image {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let len = std::fs::metadata(path).map_err(io)?.len();
        if len > MAX_IMAGE_BYTES {
            return Err(BackendError::Image {
                path: path.to_path_buf(),
                message: format!("{len} bytes, over the limit of {MAX_IMAGE_BYTES}"),
            });
        }
        Ok(Image {
            mime: mime.to_string(),
            bytes: std::fs::read(path).map_err(io)?,
        })
    }
}

/// A request to a model.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Request {
    /// The item this request is for (a replay backend looks outputs up by it).
    pub id: Option<String>,
    /// The system prompt.
    pub system: String,
    /// The user message; the images go before it, in order.
    pub user: String,
    /// The views.
    pub images: Vec<Image>,
}

/// What a model answered.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Completion {
    /// The text.
    pub text: String,
    /// Why generation stopped, as the server said (`stop`, `length`).
    pub finish_reason: Option<String>,
    /// Tokens generated, when the server said.
    pub completion_tokens: Option<u64>,
}

impl Completion {
    /// A completion with only a text.
    pub fn text(text: impl Into<String>) -> Completion {
        Completion {
            text: text.into(),
            finish_reason: None,
            completion_tokens: None,
        }
    }

    /// Whether generation stopped at the token limit.
    pub fn hit_length_limit(&self) -> bool {
        self.finish_reason.as_deref() == Some("length")
    }
}

/// Why a backend gave no completion. Messages never hold an API key.
#[derive(Debug, thiserror::Error)]
pub enum BackendError {
    /// An image could not be read.
    #[error("image {}: {message}", path.display())]
    Image {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The backend is misconfigured (bad URL, missing key variable, ...).
    #[error("{0}")]
    Config(String),
    /// Replay files could not be read.
    #[error("replay {}: {message}", path.display())]
    Replay {
        /// The file or directory.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The replay has no output for this request.
    #[error("replay has no output for {0}")]
    NoReplay(String),
    /// The server did not answer in time (after all retries).
    #[error("no answer from {url} within {seconds:.1} s (after {attempts} attempts)")]
    Timeout {
        /// The endpoint.
        url: String,
        /// The per-attempt limit.
        seconds: f64,
        /// Attempts made.
        attempts: u32,
    },
    /// The server could not be reached or the connection broke.
    #[error("cannot reach {url} (after {attempts} attempts): {message}")]
    Transport {
        /// The endpoint.
        url: String,
        /// Attempts made.
        attempts: u32,
        /// What went wrong.
        message: String,
    },
    /// The server answered with an error status.
    #[error("{url} answered {status} (after {attempts} attempts): {body}")]
    Status {
        /// The endpoint.
        url: String,
        /// The HTTP status.
        status: u16,
        /// Attempts made.
        attempts: u32,
        /// The start of the response body.
        body: String,
    },
    /// The local model could not be loaded or run.
    #[error("checkpoint {}: {message}", checkpoint.display())]
    Model {
        /// The checkpoint directory.
        checkpoint: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The server's answer is not a chat completion.
    #[error("malformed answer from {url}: {message}")]
    Malformed {
        /// The endpoint.
        url: String,
        /// What is wrong, with the start of the body.
        message: String,
    },
}

/// A model that turns requests into completions.
pub trait Backend {
    /// A short name for reports (`openai:MODEL`, `replay:FILE`).
    fn name(&self) -> String;
    /// Asks the model.
    fn complete(&self, request: &Request) -> Result<Completion, BackendError>;
    /// Whether the backend looks at images (a replay does not, so a harness
    /// need not read them).
    fn uses_images(&self) -> bool {
        true
    }
}
