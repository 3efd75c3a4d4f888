//! `momagraph skill-server`: the robot side of the remote skill protocol
//! (`skills/PROTOCOL.md`) backed by the household simulator, so that
//! `momagraph run GRAPH --robot tcp://HOST:PORT` can be tried end to end
//! over a real socket. Also the shared pieces of `run --robot`: reading a
//! token file and connecting to a robot.
//!
//! Exit codes: 1 bad input (world file, token file, an address other hosts
//! can reach without a token, a port in use); 2 usage error. It serves
//! until it is stopped (Ctrl-C).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use clap::Args;
use momagraph::skills::remote::{
    ConnectError, RemoteAdapter, RemoteConfig, ServeError, ServerConfig, cancel_on_ctrl_c, serve,
};
use momagraph::skills::{SimConfig, Simulator, World};
use serde_json::json;

use super::output::{EXIT_BAD_INPUT, Failure, print_json, print_stdout};
use super::run::world_failure;

/// Arguments of `momagraph skill-server`.
#[derive(Debug, Args)]
#[command(
    long_about = "Serve the remote skill protocol (skills/PROTOCOL.md) on a TCP port, backed by \
the household simulator over a world file: the robot side of `momagraph run GRAPH --robot \
tcp://HOST:PORT`. One controlling client at a time; clients must send the token of \
--token-file (a server bound to an address other hosts can reach requires one). Refused \
clients, sessions and every request are logged on standard error (never a token). The first \
line on standard output is `listening on ADDR` (or, with --json, {\"listening\": ADDR}).",
    after_help = "Exit status: 1 bad input (world or token file, an address other hosts can \
reach without a token, the port in use), 2 usage error. It serves until stopped (Ctrl-C).\n\n\
Example:\n  momagraph skill-server --world examples/worlds/kitchen_t1_open_microwave.json \
--token-file robot.token --bind 127.0.0.1:7878"
)]
pub struct SkillServerArgs {
    /// The world file: the truth the simulator runs on.
    #[arg(long, value_name = "WORLD.json")]
    pub world: PathBuf,
    /// A file holding the token clients must send (its first line, trimmed).
    #[arg(long, value_name = "F")]
    pub token_file: Option<PathBuf>,
    /// The address to listen on (port 0: any free port).
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1:7878")]
    pub bind: String,
    /// Seed of the simulator's failure injection.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Probability that a skill fails without effect (0 to 1).
    #[arg(long, value_name = "P", default_value_t = 0.0, value_parser = super::run::probability)]
    pub fail_rate: f64,
    /// Wall seconds each skill takes per simulated second before its effect
    /// (0: at once); cancel and time-outs apply during that time.
    #[arg(long, value_name = "X", default_value_t = 0.0)]
    pub time_scale: f64,
    /// Seconds of silence after which a client is disconnected.
    #[arg(long, value_name = "SECS", default_value_t = 15.0)]
    pub idle_timeout: f64,
    /// Print the listening address and errors as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Reads a token file: its first line, trimmed; empty is an error.
pub fn read_token(path: &Path) -> Result<String, Failure> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| {
        Failure::new(
            EXIT_BAD_INPUT,
            "token-file",
            format!("cannot read the token file: {e}"),
        )
        .at(name.clone())
    })?;
    let token = text.lines().next().unwrap_or("").trim().to_string();
    if token.is_empty() {
        return Err(
            Failure::new(EXIT_BAD_INPUT, "token-file", "the token file is empty").at(name.clone()),
        );
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        if let Ok(m) = std::fs::metadata(path) {
            if m.permissions().mode() & 0o077 != 0 {
                eprintln!("warning: {name}: the token file is readable by other users (chmod 600)");
            }
        }
    }
    Ok(token)
}

/// Connects to a robot for `run --robot`, with Ctrl-C cancelling the
/// running skill.
pub fn connect_robot(url: &str, token_file: Option<&Path>) -> Result<RemoteAdapter, Failure> {
    let token = token_file.map(read_token).transpose()?;
    let interrupt = Arc::new(AtomicBool::new(false));
    if let Err(e) = cancel_on_ctrl_c(Arc::clone(&interrupt)) {
        eprintln!("warning: Ctrl-C will not cancel the running skill: {e}");
    }
    let cfg = RemoteConfig {
        interrupt: Some(interrupt),
        ..RemoteConfig::default()
    };
    RemoteAdapter::connect(url, token, cfg).map_err(|e| {
        let code = match &e {
            ConnectError::BadAddress { .. } => "bad-robot-address",
            ConnectError::Refused { .. } => "robot-refused",
            _ => "robot-unreachable",
        };
        Failure::new(EXIT_BAD_INPUT, code, e.to_string()).at(url.to_string())
    })
}

/// Runs the verb and returns the exit code.
pub fn run(args: SkillServerArgs) -> u8 {
    match serve_world(&args) {
        Ok(()) => 0,
        Err(f) => f.report(args.json),
    }
}

fn serve_world(args: &SkillServerArgs) -> Result<(), Failure> {
    let world_name = args.world.display().to_string();
    let world = World::load(&args.world).map_err(|e| world_failure(&e, &world_name))?;
    let token = args.token_file.as_deref().map(read_token).transpose()?;
    if !(args.time_scale.is_finite() && args.time_scale >= 0.0) {
        return Err(Failure::usage("--time-scale must be a number ≥ 0"));
    }
    if !(args.idle_timeout.is_finite() && args.idle_timeout > 0.0) {
        return Err(Failure::usage(
            "--idle-timeout must be a number of seconds > 0",
        ));
    }
    let listener = std::net::TcpListener::bind(&args.bind).map_err(|e| {
        Failure::new(
            EXIT_BAD_INPUT,
            "bind",
            format!("cannot listen on {}: {e}", args.bind),
        )
    })?;
    let sim = Simulator::new(
        world,
        SimConfig {
            seed: args.seed,
            fail_rate: args.fail_rate,
            ..SimConfig::default()
        },
    );
    let cfg = ServerConfig {
        token,
        idle_timeout: Duration::from_secs_f64(args.idle_timeout),
        pace: ServerConfig::scaled(args.time_scale),
        echo_log: true,
        ..ServerConfig::default()
    };
    let handle = serve(listener, sim, cfg).map_err(|e| {
        let code = match e {
            ServeError::TokenRequired { .. } => "token-required",
            _ => "serve",
        };
        Failure::new(EXIT_BAD_INPUT, code, e.to_string())
    })?;
    let addr = handle.addr().to_string();
    let printed = if args.json {
        print_json(&json!({"listening": addr}))
    } else {
        print_stdout(&format!("listening on {addr}\n"))
    };
    if printed.is_err() {
        return Err(Failure::new(
            EXIT_BAD_INPUT,
            "output",
            "cannot write to standard output",
        ));
    }
    loop {
        std::thread::park();
    }
}
