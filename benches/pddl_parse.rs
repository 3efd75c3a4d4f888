//! Throughput of our PDDL parser against the Python `pddl` package (0.4.3,
//! lark-based), measured in the same run on the same files: all Taskography
//! v2 medium10 problems by default.
//!
//! ```text
//! benches/pddl_parse.sh                      # builds, gets the venv, runs this
//! cargo bench -p momagraph --bench pddl_parse -- [--python PY] [--python-files N] [DIR]
//! ```
//!
//! Both sides parse problem text already in memory (files are read before the
//! clock starts; the Python parser object is built before it too). Ours runs
//! as many passes over the set as fit in about two seconds; Python makes one
//! pass (it is slow). Throughput = bytes parsed / wall-clock seconds.

use std::path::PathBuf;
use std::process::{Command, ExitCode};
use std::time::{Duration, Instant};

use momagraph::compiler::pddl::parse_problem;

const PYTHON_BENCH: &str = r#"
import sys, time
from pddl.parser.problem import ProblemParser
paths = sys.argv[1:]
texts = [open(p, encoding="utf-8").read() for p in paths]
parser = ProblemParser()
failures = 0
t0 = time.perf_counter()
for t in texts:
    try:
        parser(t)
    except Exception:
        failures += 1
dt = time.perf_counter() - t0
print(sum(len(t.encode("utf-8")) for t in texts), dt, failures)
"#;

struct Opts {
    dir: PathBuf,
    python: Option<PathBuf>,
    python_files: Option<usize>,
}

fn opts() -> Result<Opts, String> {
    let mut dir = std::path::PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    )
    .join("../shared/benchmarks/taskography/v2/medium10");
    let mut python = None;
    let mut python_files = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--bench" => {}
            "--python" => python = Some(PathBuf::from(args.next().ok_or("--python needs a path")?)),
            "--python-files" => {
                let n = args.next().ok_or("--python-files needs a number")?;
                python_files = Some(n.parse().map_err(|_| format!("bad number {n:?}"))?);
            }
            _ => dir = PathBuf::from(a),
        }
    }
    Ok(Opts {
        dir,
        python,
        python_files,
    })
}

fn main() -> ExitCode {
    let o = match opts() {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let mut paths: Vec<PathBuf> = match std::fs::read_dir(&o.dir) {
        Ok(rd) => rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "pddl"))
            .collect(),
        Err(e) => {
            eprintln!("error: cannot read {}: {e}", o.dir.display());
            return ExitCode::from(1);
        }
    };
    paths.sort();
    let mut texts = Vec::new();
    for p in &paths {
        match std::fs::read_to_string(p) {
            Ok(t) => texts.push(t),
            Err(e) => {
                eprintln!("error: cannot read {}: {e}", p.display());
                return ExitCode::from(1);
            }
        }
    }
    let bytes: usize = texts.iter().map(String::len).sum();
    println!(
        "files: {} problems in {} ({:.2} MB)",
        texts.len(),
        o.dir.display(),
        bytes as f64 / 1e6
    );
    // Ours: all files must parse; repeat passes for about two seconds.
    let mut passes = 0u32;
    let start = Instant::now();
    while passes < 3 || start.elapsed() < Duration::from_secs(2) {
        for (t, p) in texts.iter().zip(&paths) {
            if let Err(e) = parse_problem(std::hint::black_box(t)) {
                eprint!("{}", e.render(t, &p.display().to_string()));
                return ExitCode::from(1);
            }
        }
        passes += 1;
    }
    let ours_s = start.elapsed().as_secs_f64();
    let ours = bytes as f64 * f64::from(passes) / ours_s / 1e6;
    println!("momagraph: {ours:10.2} MB/s  ({passes} passes, {ours_s:.2} s)");
    let Some(py) = o.python else {
        println!("python pddl: not measured (pass --python PATH)");
        return ExitCode::SUCCESS;
    };
    let n = o.python_files.unwrap_or(paths.len()).min(paths.len());
    let out = Command::new(&py)
        .arg("-c")
        .arg(PYTHON_BENCH)
        .args(&paths[..n])
        .output();
    let out = match out {
        Ok(out) if out.status.success() => String::from_utf8_lossy(&out.stdout).into_owned(),
        Ok(out) => {
            eprintln!(
                "error: python failed:\n{}",
                String::from_utf8_lossy(&out.stderr)
            );
            return ExitCode::from(1);
        }
        Err(e) => {
            eprintln!("error: cannot run {}: {e}", py.display());
            return ExitCode::from(1);
        }
    };
    let fields: Vec<f64> = out
        .split_whitespace()
        .filter_map(|x| x.parse().ok())
        .collect();
    let [py_bytes, py_s, failures] = fields[..] else {
        eprintln!("error: unexpected python output {out:?}");
        return ExitCode::from(1);
    };
    let theirs = py_bytes / py_s / 1e6;
    println!(
        "python pddl 0.4.3: {theirs:10.4} MB/s  ({n} files, {py_s:.2} s, {failures} failed to parse)"
    );
    println!(
        "ratio (ours / python pddl): {:.0}x  (target >= 50x)",
        ours / theirs
    );
    ExitCode::SUCCESS
}
