//! `momagraph pddl check|fmt`: the PDDL language layer on the command line.
//!
//! `check` parses each file (domain or problem, detected), runs the static
//! checks (a problem against its domain), prints the canonical form, parses
//! it again and compares. Per-file results go to stdout, rendered
//! diagnostics (with a source snippet) to stderr. Exit 0 when every file
//! passes (warnings allowed), 1 otherwise.

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};
use momagraph_pddl::{
    Diagnostic, Domain, ParseError, PddlFile, Problem, RoundTripError, check_domain, check_problem,
    parse_bytes,
};

use super::output::print_stdout;

/// Arguments of `momagraph pddl`.
#[derive(Debug, Args)]
pub struct PddlArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: PddlCommand,
}

/// The `pddl` sub-verbs.
#[derive(Debug, Subcommand)]
pub enum PddlCommand {
    /// Parse, statically check, print and re-parse PDDL domain/problem files.
    ///
    /// A problem is checked against `--domain`, else against a domain in the
    /// FILE list with the matching name, else against the domain file next to
    /// it (`domain.pddl`, `<stem>-domain.pddl`, `<3 chars>-domain.pddl`,
    /// `domain_<name>`, `domain-<name>`, as Fast Downward pairs them).
    Check {
        /// The PDDL files to check.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// The domain to check problems against.
        #[arg(long, value_name = "D.pddl")]
        domain: Option<PathBuf>,
        /// Do not print warnings.
        #[arg(long, short)]
        quiet: bool,
        /// Print one JSON object (a record per file with its diagnostics) instead; errors too.
        #[arg(long)]
        json: bool,
    },
    /// Print a PDDL file in canonical form to stdout.
    Fmt {
        /// The PDDL file.
        file: PathBuf,
    },
}

/// Runs `momagraph pddl ...` and returns the exit code.
pub fn run(args: PddlArgs) -> u8 {
    match args.command {
        PddlCommand::Check {
            files,
            domain,
            quiet,
            json,
        } => {
            let mut sink = Sink::new(json);
            let (code, out) = check_into(&files, domain.as_deref(), quiet, &mut sink);
            let text = if json {
                let ok = sink.records.iter().filter(|r| r["ok"] == true).count();
                format!(
                    "{}\n",
                    serde_json::json!({
                        "status": if code == 0 { "ok" } else { "failed" },
                        "checked": files.len(),
                        "ok": ok,
                        "failed": files.len().saturating_sub(ok),
                        "domain_error": sink.domain_error,
                        "files": sink.records,
                    })
                )
            } else {
                out
            };
            if let Err(e) = print_stdout(&text) {
                eprintln!("error: cannot write to stdout: {e}");
                return 1;
            }
            code
        }
        PddlCommand::Fmt { file } => fmt(&file),
    }
}

/// Where `check` reports: rendered text on stderr, or JSON records.
struct Sink {
    json: bool,
    records: Vec<serde_json::Value>,
    /// Why `--domain` could not be used (JSON mode).
    domain_error: Option<String>,
}

impl Sink {
    fn new(json: bool) -> Self {
        Sink {
            json,
            records: Vec::new(),
            domain_error: None,
        }
    }

    /// Prints `text` to stderr unless in JSON mode.
    fn say(&self, text: &str) {
        if !self.json {
            eprint!("{text}");
        }
    }

    /// Adds one file's record.
    fn record(
        &mut self,
        file: &Path,
        ok: bool,
        what: Option<&str>,
        reason: Option<&str>,
    ) -> &mut serde_json::Value {
        self.records.push(serde_json::json!({
            "file": show(file),
            "ok": ok,
            "what": what,
            "reason": reason,
            "errors": 0,
            "warnings": 0,
            "diagnostics": [],
        }));
        let n = self.records.len() - 1;
        &mut self.records[n]
    }
}

/// A diagnostic as JSON: severity, message, line and column.
fn diag_json(d: &Diagnostic) -> serde_json::Value {
    serde_json::json!({
        "severity": if d.is_error() { "error" } else { "warning" },
        "message": d.message,
        "line": d.span.is_known().then_some(d.span.line),
        "column": d.span.is_known().then_some(d.span.column),
    })
}

/// A file read and parsed (or the reason it could not be).
struct Loaded {
    path: PathBuf,
    src: String,
    parsed: Result<PddlFile, ParseError>,
}

fn load(path: &Path) -> Result<Loaded, String> {
    let bytes = if super::output::is_stdin(path) {
        let mut b = Vec::new();
        std::io::Read::read_to_end(&mut std::io::stdin(), &mut b).map(|_| b)
    } else {
        std::fs::read(path)
    }
    .map_err(|e| {
        format!(
            "error: cannot read {}: {e}",
            super::output::input_name(path)
        )
    })?;
    let parsed = parse_bytes(&bytes);
    let src = String::from_utf8_lossy(&bytes).into_owned();
    Ok(Loaded {
        path: path.to_path_buf(),
        src,
        parsed,
    })
}

fn show(path: &Path) -> String {
    super::output::input_name(path)
}

/// Candidate domain files next to a problem, in Fast Downward's order.
fn sibling_domains(problem: &Path) -> Vec<PathBuf> {
    let dir = problem.parent().unwrap_or(Path::new("."));
    let name = problem
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let stem = problem
        .file_stem()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let first3: String = name.chars().take(3).collect();
    vec![
        dir.join("domain.pddl"),
        dir.join(format!("{stem}-domain.pddl")),
        dir.join(format!("{first3}-domain.pddl")),
        dir.join(format!("domain_{name}")),
        dir.join(format!("domain-{name}")),
    ]
}

/// Prints diagnostics to stderr (text mode); returns (errors, warnings).
fn report(
    diags: &[Diagnostic],
    src: &str,
    path: &Path,
    quiet: bool,
    sink: &Sink,
) -> (usize, usize) {
    let mut errors = 0;
    let mut warnings = 0;
    for d in diags {
        if d.is_error() {
            errors += 1;
        } else {
            warnings += 1;
            if quiet {
                continue;
            }
        }
        sink.say(&d.render(src, &show(path)));
    }
    (errors, warnings)
}

/// The PDDL layer's round trip, with the printed form's error rendered.
fn round_trip(file: &PddlFile) -> Result<(), String> {
    momagraph_pddl::round_trip(file).map_err(|e| match e {
        RoundTripError::Differs => {
            "printing and re-parsing gives a different AST (printer bug)".into()
        }
        RoundTripError::Reparse { printed, error } => format!(
            "the printed form does not parse again (printer bug):\n{}",
            error.render(&printed, "<printed>")
        ),
    })
}

/// Checks the files; returns the exit code and the per-file report for stdout
/// (rendered diagnostics go to stderr as they are found).
#[cfg(test)]
fn check(files: &[PathBuf], domain_arg: Option<&Path>, quiet: bool) -> (u8, String) {
    check_into(files, domain_arg, quiet, &mut Sink::new(false))
}

/// [`check`], reporting through `sink` (stderr text, or JSON records).
fn check_into(
    files: &[PathBuf],
    domain_arg: Option<&Path>,
    quiet: bool,
    sink: &mut Sink,
) -> (u8, String) {
    let mut loaded = Vec::new();
    let mut failed = 0usize;
    let mut out = String::new();
    for f in files {
        match load(f) {
            Ok(l) => loaded.push(l),
            Err(msg) => {
                sink.say(&format!("{msg}\n"));
                out.push_str(&format!("{}: FAILED (cannot read)\n", show(f)));
                sink.record(f, false, None, Some(&msg));
                failed += 1;
            }
        }
    }
    let explicit: Option<(PathBuf, Domain)> = match domain_arg {
        None => None,
        Some(p) => {
            let bad = |sink: &mut Sink, text: String, msg: String| {
                sink.say(&text);
                sink.domain_error = Some(msg);
            };
            match load(p) {
                Err(msg) => {
                    bad(sink, format!("{msg}\n"), msg.clone());
                    return (1, out);
                }
                Ok(l) => match l.parsed {
                    Ok(PddlFile::Domain(d)) => Some((l.path, d)),
                    Ok(PddlFile::Problem(_)) => {
                        let msg = format!("error: --domain {} is a problem, not a domain", show(p));
                        bad(sink, format!("{msg}\n"), msg.clone());
                        return (1, out);
                    }
                    Err(e) => {
                        let msg = format!("error: --domain {} does not parse", show(p));
                        bad(
                            sink,
                            format!("{}{msg}\n", e.render(&l.src, &show(p))),
                            format!("{msg}: {}:{}: {e}", e.line(), e.column()),
                        );
                        return (1, out);
                    }
                },
            }
        }
    };
    let listed: Vec<(&Path, &Domain)> = loaded
        .iter()
        .filter_map(|l| match &l.parsed {
            Ok(PddlFile::Domain(d)) => Some((l.path.as_path(), d)),
            _ => None,
        })
        .collect();
    for l in &loaded {
        let path = l.path.as_path();
        let file = match &l.parsed {
            Ok(f) => f,
            Err(e) => {
                sink.say(&e.render(&l.src, &show(path)));
                out.push_str(&format!(
                    "{}: FAILED (parse error at {}:{})\n",
                    show(path),
                    e.line(),
                    e.column()
                ));
                let r = sink.record(path, false, None, Some("parse error"));
                r["diagnostics"] = serde_json::json!([{
                    "severity": "error",
                    "message": e.to_string(),
                    "line": e.line(),
                    "column": e.column(),
                }]);
                r["errors"] = serde_json::json!(1);
                failed += 1;
                continue;
            }
        };
        let (what, diags) = match file {
            PddlFile::Domain(d) => (format!("domain `{}`", d.name), check_domain(d)),
            PddlFile::Problem(p) => match find_domain(p, path, explicit.as_ref(), &listed) {
                Ok((dpath, d)) => (
                    format!("problem `{}` with {}", p.name, show(&dpath)),
                    check_problem(p, &d),
                ),
                Err(msg) => {
                    sink.say(&format!("error: {}: {msg}\n", show(path)));
                    out.push_str(&format!("{}: FAILED (no domain)\n", show(path)));
                    sink.record(path, false, None, Some(&msg));
                    failed += 1;
                    continue;
                }
            },
        };
        let (errors, warnings) = report(&diags, &l.src, path, quiet, sink);
        let rt = round_trip(file);
        if let Err(msg) = &rt {
            sink.say(&format!("error: {}: {msg}\n", show(path)));
        }
        let ok = errors == 0 && rt.is_ok();
        if ok {
            out.push_str(&format!(
                "{}: ok ({what}, {warnings} warning{})\n",
                show(path),
                if warnings == 1 { "" } else { "s" }
            ));
        } else {
            failed += 1;
            out.push_str(&format!(
                "{}: FAILED ({what}, {errors} error{}, {warnings} warning{}{})\n",
                show(path),
                if errors == 1 { "" } else { "s" },
                if warnings == 1 { "" } else { "s" },
                if rt.is_err() {
                    ", round trip failed"
                } else {
                    ""
                }
            ));
        }
        let reason = rt.as_ref().err().map(String::as_str);
        let r = sink.record(path, ok, Some(&what), reason);
        r["errors"] = serde_json::json!(errors);
        r["warnings"] = serde_json::json!(warnings);
        r["round_trip"] = serde_json::json!(rt.is_ok());
        r["diagnostics"] = serde_json::Value::Array(
            diags
                .iter()
                .filter(|d| d.is_error() || !quiet)
                .map(diag_json)
                .collect(),
        );
    }
    out.push_str(&format!(
        "{} file{} checked: {} ok, {failed} failed\n",
        files.len(),
        if files.len() == 1 { "" } else { "s" },
        files.len() - failed
    ));
    (u8::from(failed > 0), out)
}

/// The domain a problem is checked against (see [`PddlCommand::Check`]).
fn find_domain<'d>(
    p: &Problem,
    path: &Path,
    explicit: Option<&'d (PathBuf, Domain)>,
    listed: &[(&'d Path, &'d Domain)],
) -> Result<(PathBuf, Cow<'d, Domain>), String> {
    if let Some((dp, d)) = explicit {
        return Ok((dp.clone(), Cow::Borrowed(d)));
    }
    let siblings = sibling_domains(path);
    let matching: Vec<&(&Path, &Domain)> =
        listed.iter().filter(|(_, d)| d.name == p.domain).collect();
    if let Some((dp, d)) = matching
        .iter()
        .find(|(dp, _)| siblings.iter().any(|s| s == dp))
        .or(matching.first())
    {
        return Ok((dp.to_path_buf(), Cow::Borrowed(*d)));
    }
    for s in siblings {
        if !s.is_file() {
            continue;
        }
        let l = load(&s)?;
        return match l.parsed {
            Ok(PddlFile::Domain(d)) => Ok((s, Cow::Owned(d))),
            Ok(PddlFile::Problem(_)) => Err(format!("{} is not a domain", show(&s))),
            Err(e) => Err(format!(
                "its domain {} does not parse:\n{}",
                show(&s),
                e.render(&l.src, &show(&s))
            )),
        };
    }
    Err(format!(
        "no domain `{}` among the files and no domain.pddl next to it: pass --domain D.pddl",
        p.domain
    ))
}

fn fmt(path: &Path) -> u8 {
    let l = match load(path) {
        Ok(l) => l,
        Err(msg) => {
            eprintln!("{msg}");
            return 1;
        }
    };
    match l.parsed {
        Ok(f) => match print_stdout(&f.to_string()) {
            Ok(()) => 0,
            Err(e) => {
                eprintln!("error: cannot write to stdout: {e}");
                1
            }
        },
        Err(e) => {
            eprint!("{}", e.render(&l.src, &show(path)));
            1
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use momagraph_pddl::{parse_domain, parse_problem};

    fn data(rel: &str) -> PathBuf {
        std::path::PathBuf::from(
            std::env::var_os("CARGO_MANIFEST_DIR")
                .unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
        )
        .join("pddl/tests/data/pddl")
        .join(rel)
    }

    #[test]
    fn sibling_domains_follow_fast_downwards_order() {
        let s = sibling_domains(Path::new("d/p01-s2.pddl"));
        let names: Vec<String> = s.iter().map(|p| show(p)).collect();
        assert_eq!(
            names,
            [
                "d/domain.pddl",
                "d/p01-s2-domain.pddl",
                "d/p01-domain.pddl",
                "d/domain_p01-s2.pddl",
                "d/domain-p01-s2.pddl"
            ]
        );
    }

    #[test]
    fn domain_and_problem_pass_and_problem_alone_finds_its_domain() {
        let d = data("ok/blocks/domain.pddl");
        let p = data("ok/blocks/probBLOCKS-4-0.pddl");
        let (code, out) = check(&[d, p.clone()], None, true);
        assert_eq!(code, 0, "{out}");
        assert!(
            out.contains("domain.pddl: ok (domain `BLOCKS`, 0 warnings)"),
            "{out}"
        );
        assert!(out.ends_with("2 files checked: 2 ok, 0 failed\n"), "{out}");
        let (code, out) = check(&[p], None, true);
        assert_eq!(code, 0, "{out}");
        assert!(out.contains("problem `BLOCKS-4-0` with "), "{out}");
        // psr-small: the problem's own pNN-domain.pddl is found next to it.
        let (code, out) = check(&[data("ok/psr-small/p01-s2-n1-l2-f50.pddl")], None, true);
        assert_eq!(code, 0, "{out}");
        assert!(out.contains("p01-domain.pddl"), "{out}");
    }

    #[test]
    fn problem_against_the_wrong_domain_fails() {
        let p = data("ok/blocks/probBLOCKS-4-0.pddl");
        let wrong = data("ok/airport-adl/domain.pddl");
        let (code, out) = check(&[p], Some(&wrong), true);
        assert_eq!(code, 1);
        assert!(out.contains("FAILED (problem `BLOCKS-4-0`"), "{out}");
    }

    #[test]
    fn malformed_files_and_missing_files_fail() {
        let (code, out) = check(&[data("err/06_truncated.pddl")], None, true);
        assert_eq!(code, 1);
        assert!(out.contains("FAILED (parse error at 6:41)"), "{out}");
        let (code, out) = check(&[data("err/18_undeclared_predicate.pddl")], None, true);
        assert_eq!(code, 1);
        assert!(out.contains("1 error, 0 warnings"), "{out}");
        let (code, out) = check(&[data("no/such/file.pddl")], None, true);
        assert_eq!(code, 1);
        assert!(out.contains("FAILED (cannot read)"), "{out}");
        assert_eq!(fmt(&data("err/07_not_utf8.pddl")), 1);
        assert_eq!(fmt(&data("no/such/file.pddl")), 1);
    }

    #[test]
    fn problem_without_any_domain_fails_and_names_the_fix() {
        let dir = std::env::temp_dir().join(format!("momagraph-pddl-cli-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("lonely.pddl");
        std::fs::write(&p, "(define (problem x) (:domain nowhere) (:goal (and)))").unwrap();
        let found = find_domain(
            &parse_problem(&std::fs::read_to_string(&p).unwrap()).unwrap(),
            &p,
            None,
            &[],
        );
        assert!(found.unwrap_err().contains("pass --domain"));
        let (code, out) = check(std::slice::from_ref(&p), None, true);
        assert_eq!(code, 1);
        assert!(out.contains("FAILED (no domain)"), "{out}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn listed_domain_with_the_matching_name_is_used() {
        let d =
            parse_domain(&std::fs::read_to_string(data("ok/blocks/domain.pddl")).unwrap()).unwrap();
        let other =
            parse_domain(&std::fs::read_to_string(data("ok/airport-adl/domain.pddl")).unwrap())
                .unwrap();
        let p =
            parse_problem(&std::fs::read_to_string(data("ok/blocks/probBLOCKS-4-0.pddl")).unwrap())
                .unwrap();
        let listed = [
            (Path::new("x/airport.pddl"), &other),
            (Path::new("y/b.pddl"), &d),
        ];
        let (path, chosen) = find_domain(&p, Path::new("z/p.pddl"), None, &listed).unwrap();
        assert_eq!(path, Path::new("y/b.pddl"));
        assert!(chosen.name.is("blocks"));
    }
}
