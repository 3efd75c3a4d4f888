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
