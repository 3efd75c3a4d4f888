//! Decoding: greedy at temperature 0, otherwise sampling with temperature
//! and top-p from a seeded generator; stops at a stop token or after a
//! number of new tokens.

use rand::{Rng, SeedableRng, rngs::StdRng};

use crate::error::{QwenError, Result};
use crate::model::Model;
use crate::processor::PixelBatch;

/// How to decode.
#[derive(Debug, Clone, PartialEq)]
pub struct GenerateOptions {
    /// The most tokens to generate.
    pub max_new_tokens: usize,
    /// 0 for greedy; otherwise logits are divided by it before sampling.
    pub temperature: f64,
    /// Nucleus sampling: keep the most likely tokens whose probabilities
    /// sum to at least this (1 keeps all).
    pub top_p: f64,
    /// Seed of the sampler.
    pub seed: u64,
    /// Tokens that end generation (not included in the output).
    pub stop_tokens: Vec<u32>,
}

impl Default for GenerateOptions {
    fn default() -> GenerateOptions {
        GenerateOptions {
            max_new_tokens: 512,
            temperature: 0.0,
            top_p: 1.0,
            seed: 0,
            stop_tokens: Vec::new(),
        }
    }
}

/// Why generation ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Finish {
    /// A stop token came.
    Stop,
    /// `max_new_tokens` were generated.
    Length,
}

impl Finish {
    /// The OpenAI-style name (`stop`, `length`).
    pub fn as_str(self) -> &'static str {
        match self {
            Finish::Stop => "stop",
            Finish::Length => "length",
        }
    }
}

/// What generation produced.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Generation {
    /// The new tokens, without the stop token.
    pub tokens: Vec<u32>,
    /// Why it ended.
    pub finish: Finish,
}

/// Picks the next token from logits.
#[derive(Debug, Clone)]
pub struct Sampler {
    temperature: f64,
    top_p: f64,
    rng: StdRng,
}

impl Sampler {
    /// A sampler; checks the settings.
    pub fn new(temperature: f64, top_p: f64, seed: u64) -> Result<Sampler> {
        if !temperature.is_finite() || temperature < 0.0 {
            return Err(QwenError::Prompt(format!(
                "temperature {temperature} must be a number ≥ 0"
            )));
        }
        if !(top_p > 0.0 && top_p <= 1.0) {
            return Err(QwenError::Prompt(format!(
                "top-p {top_p} must be in (0, 1]"
            )));
        }
        Ok(Sampler {
            temperature,
            top_p,
            rng: StdRng::seed_from_u64(seed),
        })
    }

    /// The next token: the first largest logit when greedy, else a draw.
    pub fn sample(&mut self, logits: &[f32]) -> Result<u32> {
        if logits.is_empty() {
            return Err(QwenError::Prompt("no logits".into()));
        }
        if self.temperature == 0.0 {
            return Ok(argmax(logits));
        }
        let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let mut probs: Vec<(u32, f64)> = logits
            .iter()
            .enumerate()
            .map(|(i, &l)| {
                (
                    i as u32,
                    ((f64::from(l) - f64::from(max)) / self.temperature).exp(),
                )
            })
            .collect();
        let total: f64 = probs.iter().map(|p| p.1).sum();
        if !total.is_finite() || total <= 0.0 {
            return Ok(argmax(logits));
        }
        probs.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        let mut kept = 0;
        let mut mass = 0.0;
        for p in &probs {
            kept += 1;
            mass += p.1 / total;
            if mass >= self.top_p {
                break;
            }
        }
        probs.truncate(kept);
        let kept_total: f64 = probs.iter().map(|p| p.1).sum();
        let mut r = self.rng.random::<f64>() * kept_total;
        for &(id, p) in &probs {
            if r < p {
                return Ok(id);
            }
            r -= p;
        }
        Ok(probs.last().map_or(0, |p| p.0))
    }
}

/// The index of the first largest value (as torch's argmax).
pub fn argmax(xs: &[f32]) -> u32 {
    let mut best = 0;
    for (i, &x) in xs.iter().enumerate() {
        if x > xs[best] {
            best = i;
        }
    }
    best as u32
}

/// Generates after a prompt of token ids with its images.
pub fn generate(
    model: &Model,
    ids: &[u32],
    pixels: Option<&PixelBatch>,
    opts: &GenerateOptions,
) -> Result<Generation> {
    let mut sampler = Sampler::new(opts.temperature, opts.top_p, opts.seed)?;
    let mut tokens = Vec::new();
    if opts.max_new_tokens == 0 {
        return Ok(Generation {
            tokens,
            finish: Finish::Length,
        });
    }
    let (logits, mut prefix) = model.prefill(ids, pixels, 1)?;
    let mut logits = logits.squeeze(0)?.to_vec1::<f32>()?;
    loop {
        let next = sampler.sample(&logits)?;
        if opts.stop_tokens.contains(&next) {
            return Ok(Generation {
                tokens,
                finish: Finish::Stop,
            });
        }
        tokens.push(next);
        if tokens.len() >= opts.max_new_tokens {
            return Ok(Generation {
                tokens,
                finish: Finish::Length,
            });
        }
        logits = model.step(next, &mut prefix)?.to_vec1::<f32>()?;
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn greedy_takes_the_first_largest() {
        let mut s = Sampler::new(0.0, 1.0, 0).unwrap();
        assert_eq!(s.sample(&[0.1, 3.0, -1.0, 3.0]).unwrap(), 1);
        assert_eq!(argmax(&[f32::NEG_INFINITY, -5.0]), 1);
    }

    #[test]
    fn a_tiny_top_p_keeps_only_the_likeliest() {
        let mut s = Sampler::new(1.5, 1e-6, 3).unwrap();
        for _ in 0..50 {
            assert_eq!(s.sample(&[0.0, 1.0, 2.5, 2.4]).unwrap(), 2);
        }
    }

    #[test]
    fn sampling_follows_the_seed_and_the_distribution() {
        let logits = [0.0f32, (3.0f32).ln(), f32::NEG_INFINITY];
        let draw = |seed| {
            let mut s = Sampler::new(1.0, 1.0, seed).unwrap();
            (0..4000)
                .map(|_| s.sample(&logits).unwrap())
                .collect::<Vec<_>>()
        };
        let a = draw(11);
        assert_eq!(a, draw(11));
        assert_ne!(a, draw(12));
        // p = [0.25, 0.75, 0]: the impossible token never comes.
        assert!(!a.contains(&2));
        let ones = a.iter().filter(|&&t| t == 1).count() as f64 / a.len() as f64;
        assert!((ones - 0.75).abs() < 0.03, "{ones}");
    }

    #[test]
    fn top_p_cuts_the_tail() {
        // p ∝ [4, 3, 2, 1]/10: top-p 0.6 keeps tokens 0 and 1 (0.4 + 0.3 ≥ 0.6).
        let logits = [4f32.ln(), 3f32.ln(), 2f32.ln(), 1f32.ln()];
        let mut s = Sampler::new(1.0, 0.6, 5).unwrap();
        let draws: Vec<u32> = (0..2000).map(|_| s.sample(&logits).unwrap()).collect();
        assert!(draws.iter().all(|&t| t < 2));
        assert!(draws.contains(&0) && draws.contains(&1));
    }

    #[test]
    fn bad_settings_are_refused() {
        assert!(Sampler::new(-1.0, 1.0, 0).is_err());
        assert!(Sampler::new(f64::NAN, 1.0, 0).is_err());
        assert!(Sampler::new(1.0, 0.0, 0).is_err());
        assert!(Sampler::new(1.0, 1.5, 0).is_err());
    }
}
