//! The remote skill protocol (feature `remote`): a robot's skills over TCP.
//!
//! The protocol is specified in `skills/PROTOCOL.md` (version
//! [`PROTOCOL_VERSION`]): newline-delimited JSON messages of at most
//! [`MAX_MESSAGE_BYTES`], a hello with a token, capabilities, requests with
//! unique increasing ids whose outcomes the server remembers, progress,
//! results, cancel, heartbeats, errors, and a query for the outcome of a
//! request after a lost connection.
//!
//! - [`client`]: [`RemoteAdapter`], the [`crate::SkillAdapter`] the executor
//!   drives a robot with;
//! - [`server`]: [`serve`], the server side over any adapter (the simulator
//!   for `momagraph skill-server`);
//! - [`wire`]: the messages and their lines; `lines`: the bounded line
//!   reader both sides use.

pub mod client;
mod lines;
pub mod server;
pub mod wire;

pub use client::{ClientStats, ConnectError, RemoteAdapter, RemoteConfig, parse_robot_address};
pub use lines::{Line, LineReader};
pub use server::{ExecRecord, Pace, ServeError, ServerConfig, ServerHandle, serve};
pub use wire::{MAX_MESSAGE_BYTES, MAX_REMEMBERED, PROTOCOL_VERSION, WireError};

/// Sets `flag` when the process gets Ctrl-C (SIGINT), so that a
/// [`RemoteAdapter`] with [`RemoteConfig::interrupt`] cancels its running
/// skill and the executor stops safely. A second Ctrl-C is left to the
/// handler too (the client gives up waiting after its cancel grace).
pub fn cancel_on_ctrl_c(
    flag: std::sync::Arc<std::sync::atomic::AtomicBool>,
) -> Result<(), ctrlc::Error> {
    ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::SeqCst))
}
