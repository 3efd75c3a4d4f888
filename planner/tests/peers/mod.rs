//! Test support: the benchmark folder and the pinned peer planners of
//! `scripts/peers.sh` (Fast Downward from PyPI `up-fast-downward`).
//!
//! A test that needs a peer is marked
//! `#[cfg_attr(not(momagraph_peers), ignore = "needs the peer venv ...")]`:
//! the package's build script sets the flag when the venv of
//! `scripts/peers.sh` is found (`$MOMAGRAPH_VENV`, else
//! `~/.cache/momagraph-venv`, any Python version) or when
//! `MOMAGRAPH_REQUIRE_PEERS=1` (as `.ci/run` sets). Without it the test is
//! reported as ignored in the run's summary; with it, a missing peer fails
//! the test.

#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The benchmark tasks the tests use: `tests/data/benchmarks` of the
/// repository (a documented subset of the full collection, same relative
/// paths). Tests never read outside the repository.
pub fn benchmarks() -> PathBuf {
    let dir = PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    )
    .join("../tests/data/benchmarks");
    assert!(
        dir.join("README.md").is_file(),
        "the repository's benchmark subset is missing at {}",
        dir.display()
    );
    dir
}

/// Small IPC tasks (domain, problem relative to [`benchmarks`]) of five
/// domains, solved in well under a second: for tests of plan improvement.
pub const SMALL_IPC_TASKS: &[(&str, &str)] = &[
    ("ipc/gripper/domain.pddl", "ipc/gripper/prob02.pddl"),
    ("ipc/blocks/domain.pddl", "ipc/blocks/probBLOCKS-5-1.pddl"),
    (
        "ipc/logistics00/domain.pddl",
        "ipc/logistics00/probLOGISTICS-4-1.pddl",
    ),
    ("ipc/depot/domain.pddl", "ipc/depot/p02.pddl"),
    ("ipc/miconic/domain.pddl", "ipc/miconic/s2-0.pddl"),
];

/// Reads and parses a domain and a problem given relative to [`benchmarks`].
pub fn load_task(domain: &str, problem: &str) -> (momagraph_pddl::Domain, momagraph_pddl::Problem) {
    let root = benchmarks();
    let d = std::fs::read_to_string(root.join(domain)).expect("domain file");
    let p = std::fs::read_to_string(root.join(problem)).expect("problem file");
    (
        momagraph_pddl::parse_domain(&d).expect("domain parses"),
        momagraph_pddl::parse_problem(&p).expect("problem parses"),
    )
}

#[path = "venv.rs"]
pub mod venv;

/// The Fast Downward driver of the peer venv. Tests that call this carry
/// `#[cfg_attr(not(momagraph_peers), ignore = ...)]`, so they run only when
/// the build script found the venv or `MOMAGRAPH_REQUIRE_PEERS=1`; a peer
/// missing then is a failure naming where it was looked for.
pub fn fast_downward(test: &str) -> FastDownward {
    match venv::venv_dir().and_then(|v| venv::fast_downward_in(&v)) {
        Some((python, driver)) => FastDownward { python, driver },
        None => panic!(
            "{test}: Fast Downward not found at {} (run scripts/peers.sh and set MOMAGRAPH_VENV)",
            venv::where_looked()
        ),
    }
}

/// How to run the Fast Downward driver.
pub struct FastDownward {
    python: PathBuf,
    driver: PathBuf,
}

/// What one Fast Downward run produced.
#[derive(Debug)]
pub struct FdRun {
    /// The `sas_plan` text, when a plan was found.
    pub plan: Option<String>,
    /// `Plan cost: N` from the search output.
    pub cost: Option<f64>,
    /// `Expanded N state(s).` (the last one printed).
    pub expansions: Option<u64>,
    /// The driver's exit code.
    pub exit_code: Option<i32>,
    /// stdout and stderr, for failure messages.
    pub output: String,
}

static SCRATCH: AtomicUsize = AtomicUsize::new(0);

impl FastDownward {
    /// Runs the driver on `domain`/`problem` with `options` (e.g.
    /// `["--alias", "lama-first"]` or `["--search", "astar(lmcut())"]`) in a
    /// fresh scratch folder, with an overall time limit.
    pub fn run(&self, domain: &Path, problem: &Path, options: &[&str], limit_s: u32) -> FdRun {
        let n = SCRATCH.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("momagraph-fd-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let limit = format!("{limit_s}s");
        let mut args: Vec<&str> = vec!["--overall-time-limit", &limit, "--plan-file", "sas_plan"];
        // The driver wants component options (--alias) before the files and
        // --search after them.
        let (alias, search): (Vec<&str>, Vec<&str>) = match options.first() {
            Some(&"--alias") => (options.to_vec(), Vec::new()),
            _ => (Vec::new(), options.to_vec()),
        };
        args.extend(alias);
        let out = Command::new(&self.python)
            .arg(&self.driver)
            .args(&args)
            .arg(domain)
            .arg(problem)
            .args(&search)
            .current_dir(&dir)
            .output()
            .unwrap();
        let output = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let plan = std::fs::read_to_string(dir.join("sas_plan")).ok();
        let _ = std::fs::remove_dir_all(&dir);
        let cost = last_number_after(&output, "Plan cost: ");
        let expansions = last_number_after(&output, "Expanded ").map(|x| x as u64);
        FdRun {
            plan,
            cost,
            expansions,
            exit_code: out.status.code(),
            output,
        }
    }
}

impl FastDownward {
    /// Runs `script` with the venv's Python, `stdin` on its standard input,
    /// killed after `limit_s` seconds (a hang guard); returns its stdout and
    /// panics with its stderr when it fails.
    pub fn run_python(&self, script: &Path, stdin: &str, limit_s: u64) -> String {
        use std::io::Write;
        use std::process::Stdio;
        let mut child = Command::new(&self.python)
            .arg(script)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut input = child.stdin.take().unwrap();
        input.write_all(stdin.as_bytes()).unwrap();
        drop(input);
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(limit_s);
        while child.try_wait().unwrap().is_none() {
            if std::time::Instant::now() > deadline {
                let _ = child.kill();
                panic!("{} ran past {limit_s} s", script.display());
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{} failed: {}",
            script.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    }
}

fn last_number_after(text: &str, marker: &str) -> Option<f64> {
    text.lines()
        .rev()
        .filter_map(|l| l.split_once(marker).map(|(_, rest)| rest))
        .find_map(|rest| rest.split_whitespace().next()?.parse::<f64>().ok())
}
