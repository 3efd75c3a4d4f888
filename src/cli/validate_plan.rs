//! `momagraph validate-plan`: checks a plan (ours or another planner's, in
//! IPC format) against a PDDL domain and problem with the independent
//! validator.

use std::path::{Path, PathBuf};

use clap::Args;
use momagraph_compiler::pddl::{ParseError, parse_domain, parse_problem};
use momagraph_planner::{Plan, validate_plan};

use super::output::print_stdout;

/// Arguments of `momagraph validate-plan`.
#[derive(Debug, Args)]
pub struct ValidatePlanArgs {
    /// The PDDL domain file.
    #[arg(long, value_name = "D.pddl")]
    pub domain: PathBuf,
    /// The PDDL problem file.
    #[arg(long, value_name = "P.pddl")]
    pub problem: PathBuf,
    /// The plan in IPC format: one `(action arg...)` a line, `;` comments
    /// (Fast Downward's `sas_plan`, LAPKT's plan file, `momagraph plan` output).
    #[arg(long, value_name = "PLAN")]
    pub plan: PathBuf,
}

/// Validates the plan; returns 0 when it is valid, 1 when it is invalid or an
/// input cannot be read or parsed.
pub fn run(args: ValidatePlanArgs) -> u8 {
    match check(&args) {
        Ok(summary) => {
            if print_stdout(&format!("{summary}\n")).is_err() {
                return 1;
            }
            0
        }
        Err(message) => {
            eprintln!("{}", message.trim_end());
            1
        }
    }
}

fn check(args: &ValidatePlanArgs) -> Result<String, String> {
    let domain_src = read(&args.domain, "domain")?;
    let problem_src = read(&args.problem, "problem")?;
    let plan_src = read(&args.plan, "plan")?;
    let domain =
        parse_domain(&domain_src).map_err(|e| parse_error(&e, &domain_src, &args.domain))?;
    let problem =
        parse_problem(&problem_src).map_err(|e| parse_error(&e, &problem_src, &args.problem))?;
    let plan = Plan::parse_ipc(&plan_src)
        .map_err(|e| format!("error: {}:{}: {}", args.plan.display(), e.line, e.message))?;
    validate_plan(&domain, &problem, &plan)
        .map(|ok| ok.to_string())
        .map_err(|e| format!("error: plan invalid: {e}"))
}

fn read(path: &Path, what: &str) -> Result<String, String> {
    std::fs::read_to_string(path)
        .map_err(|e| format!("error: cannot read {what} file {}: {e}", path.display()))
}

fn parse_error(e: &ParseError, src: &str, path: &Path) -> String {
    e.render(src, &path.display().to_string())
}
