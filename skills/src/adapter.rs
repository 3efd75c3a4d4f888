//! The skill adapter trait and its small types: a robot (or a simulator)
//! executes one [`SkillCall`] and reports an [`Outcome`].

use momagraph_graph::update::Observation;

use crate::skill::SkillCall;

/// Whether a skill call did what it was asked to.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Status {
    /// The skill ran to its end (its effect is for the observation to show).
    Success,
    /// The skill could not be carried out.
    Failure {
        /// Why, in words (`knob1 not found`, `the door is stuck`).
        reason: String,
    },
    /// The connection to the robot was lost and the outcome could not be
    /// learned: the skill may or may not have run (the executor stops).
    Unknown {
        /// Why, in words.
        reason: String,
    },
    /// The robot could not be reached; the skill was not sent (the
    /// executor stops).
    Unreachable {
        /// Why, in words.
        reason: String,
    },
    /// The skill was cancelled (Ctrl-C; the executor stops).
    Cancelled {
        /// Why, in words.
        reason: String,
    },
}

impl Status {
    /// Why the run must stop safely after this status: the robot's state
    /// is not known well enough to go on (`None` for success and failure).
    pub fn stop_reason(&self) -> Option<String> {
        match self {
            Status::Success | Status::Failure { .. } => None,
            Status::Unknown { reason } => Some(format!("the outcome is unknown: {reason}")),
            Status::Unreachable { reason } => Some(format!("the robot is unreachable: {reason}")),
            Status::Cancelled { reason } => Some(format!("cancelled: {reason}")),
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Status::Success => f.write_str("ok"),
            Status::Failure { reason } => write!(f, "FAILED: {reason}"),
            Status::Unknown { reason } => write!(f, "OUTCOME UNKNOWN: {reason}"),
            Status::Unreachable { reason } => write!(f, "NOT SENT: {reason}"),
            Status::Cancelled { reason } => write!(f, "CANCELLED: {reason}"),
        }
    }
}

/// What one skill call returned.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Success or failure.
    pub status: Status,
    /// What the robot saw afterwards.
    pub observation: Observation,
    /// How long the skill took, seconds.
    pub duration_s: f64,
}

impl Outcome {
    /// Whether the skill succeeded.
    pub fn succeeded(&self) -> bool {
        self.status == Status::Success
    }
}

/// Something that executes skills: a simulator, a remote robot.
pub trait SkillAdapter {
    /// Executes one skill call and reports what happened.
    fn execute(&mut self, call: &SkillCall) -> Outcome;
}
