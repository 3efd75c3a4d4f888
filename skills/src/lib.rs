//! momagraph-skills: closing the loop between plans and the world.
//!
//! - [`adapter`]: the [`SkillAdapter`] trait (execute one skill call, return
//!   an [`Outcome`]: success or failure with a reason, the observation, the
//!   duration) and its small types;
//! - [`skill`]: the Q5 primitive skills ([`Primitive`]) and [`SkillCall`],
//!   built from a plan step's meaning (target node, part, box pose from the
//!   compiler's trace and `domains/skills.json`);
//! - [`effects`]: what each action schema is meant to do to its target node;
//! - [`sim`]: the household simulator over world files ([`World`],
//!   [`Simulator`]) with seeded failure injection;
//! - [`executor`]: the loop that executes, observes, updates the belief
//!   graph, detects divergence, re-plans with bounded retries per edge and
//!   stops safely, keeping a timeline ([`run`], [`Report`]);
//! - [`remote`] (feature `remote`, on by default): the remote skill protocol
//!   of `skills/PROTOCOL.md`, its client adapter ([`remote::RemoteAdapter`])
//!   and its server over any adapter ([`remote::serve`]).
//!
//! The world-file format is documented in `skills/README.md`.

pub mod adapter;
pub mod effects;
pub mod executor;
#[cfg(feature = "remote")]
pub mod remote;
pub mod sim;
pub mod skill;

pub use adapter::{Outcome, SkillAdapter, Status};
pub use executor::{ExecError, Report, RunConfig, TimelineEntry, run};
pub use sim::{SimConfig, Simulator, World, WorldError};
pub use skill::{Direction, Primitive, SkillCall};
