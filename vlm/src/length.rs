//! How long a model output is, for the length reward: tokens of a Hugging
//! Face `tokenizer.json` (feature `tokenizer`), else characters / 4.

use std::path::{Path, PathBuf};

/// Why a tokenizer could not be loaded or used.
#[derive(Debug, thiserror::Error)]
pub enum LengthError {
    /// The tokenizer file could not be read or understood.
    #[error("cannot load tokenizer {}: {message}", path.display())]
    Load {
        /// The file.
        path: PathBuf,
        /// What the tokenizers crate said.
        message: String,
    },
    /// The text could not be encoded.
    #[error("cannot tokenize the output: {0}")]
    Encode(String),
    /// Token counts were asked for but the crate was built without them.
    #[error("token counts need the `tokenizer` feature of momagraph-vlm")]
    NoTokenizerSupport,
}

/// A way to measure output length.
#[derive(Debug, Clone, Default)]
pub enum LengthMeasure {
    /// Unicode scalar values divided by 4 (a fraction is kept).
    #[default]
    CharsOver4,
    /// Tokens of a Hugging Face tokenizer (special tokens not added).
    #[cfg(feature = "tokenizer")]
    Tokens(Box<tokenizers::Tokenizer>),
}

impl LengthMeasure {
    /// Loads a `tokenizer.json`.
    pub fn from_tokenizer_file(path: &Path) -> Result<LengthMeasure, LengthError> {
        #[cfg(feature = "tokenizer")]
        {
            tokenizers::Tokenizer::from_file(path)
                .map(|t| LengthMeasure::Tokens(Box::new(t)))
                .map_err(|e| LengthError::Load {
                    path: path.to_path_buf(),
                    message: e.to_string(),
                })
        }
        #[cfg(not(feature = "tokenizer"))]
        {
            let _ = path;
            Err(LengthError::NoTokenizerSupport)
        }
    }

    /// The length of `text` in this measure's unit.
    pub fn measure(&self, text: &str) -> Result<f64, LengthError> {
        match self {
            LengthMeasure::CharsOver4 => Ok(text.chars().count() as f64 / 4.0),
            #[cfg(feature = "tokenizer")]
            LengthMeasure::Tokens(t) => t
                .encode(text, false)
                .map(|enc| enc.len() as f64)
                .map_err(|e| LengthError::Encode(e.to_string())),
        }
    }

    /// The unit, for reports (`tokens` or `chars/4`).
    pub fn unit(&self) -> &'static str {
        match self {
            LengthMeasure::CharsOver4 => "chars/4",
            #[cfg(feature = "tokenizer")]
            LengthMeasure::Tokens(_) => "tokens",
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn chars_over_four_counts_characters_not_bytes() {
        let m = LengthMeasure::CharsOver4;
        assert_eq!(m.measure("abcdef").unwrap(), 1.5);
        assert_eq!(m.measure("éééé").unwrap(), 1.0);
        assert_eq!(m.measure("").unwrap(), 0.0);
    }

    #[cfg(feature = "tokenizer")]
    #[test]
    fn word_level_tokenizer_counts_words_and_punctuation() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/tokenizer.json");
        let m = LengthMeasure::from_tokenizer_file(&path).unwrap();
        assert_eq!(m.unit(), "tokens");
        // "Answer", ":", "{", "}" are in the vocabulary; "zebra" is [UNK]:
        // the pre-tokenizer splits on white space and punctuation, so five tokens.
        assert_eq!(m.measure("Answer: {zebra}").unwrap(), 5.0);
        assert_eq!(m.measure("").unwrap(), 0.0);
    }

    #[cfg(feature = "tokenizer")]
    #[test]
    fn a_missing_tokenizer_is_an_error_naming_the_file() {
        let e = LengthMeasure::from_tokenizer_file(Path::new("/nonexistent/tok.json")).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/tok.json"), "{e}");
    }
}
