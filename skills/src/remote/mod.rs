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
/// skill and the executor stops safely with its report. A second Ctrl-C
/// ends the process at once (exit status 130); the robot's server still
/// remembers the outcome of the request.
pub fn cancel_on_ctrl_c(
    flag: std::sync::Arc<std::sync::atomic::AtomicBool>,
) -> Result<(), ctrlc::Error> {
    ctrlc::set_handler(move || {
        if flag.swap(true, std::sync::atomic::Ordering::SeqCst) {
            eprintln!("interrupted again: stopping without waiting for the robot");
            std::process::exit(130);
        }
        eprintln!("interrupted: cancelling the running skill (Ctrl-C again to quit at once)");
    })
}
