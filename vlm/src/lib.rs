//! momagraph-vlm: the vision-language side of momagraph.
//!
//! * [`backend`]: the backend trait, replay, and OpenAI-compatible HTTP (feature `http`);
//! * [`parse`]: reading a model's output (the graph after the last
//!   `Answer:`, repaired leniently, with notes; multiple-choice letters);
//! * [`perceive`]: images and an instruction through a backend to a graph;
//! * [`prompt`]: the MomaGraph prompts (graph with `Answer:`, multiple choice);
//! * [`reward`]: the graph reward of MomaGraph-R1 (Eq. 2), term by term;
//! * [`batch`]: the reward over JSONL lines, for RL loops;
//! * [`fast`]: the reward's fast path (an answer read straight into its reduced form);
//! * [`length`]: output length in tokens (feature `tokenizer`) or characters / 4.

pub mod backend;
pub mod batch;
pub mod fast;
pub mod length;
pub mod parse;
pub mod perceive;
pub mod prompt;
pub mod repair;
pub mod reward;

pub use length::LengthMeasure;
pub use parse::{Note, ParsedOutput, extract_choice, parse_output};
pub use reward::{Reward, RewardConfig, ScoreGraph, normalize_label};
