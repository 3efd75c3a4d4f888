//! `momagraph validate-plan`: checks a plan (ours or another planner's, in
//! IPC format) against a PDDL domain and problem with the independent
//! validator.

use std::path::{Path, PathBuf};

use clap::Args;
use momagraph_pddl::{ParseError, parse_domain, parse_problem};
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

#[cfg(test)]
mod tests {
    use super::*;

    const DOMAIN: &str = "(define (domain lights)
  (:types switch)
  (:predicates (on ?s - switch))
  (:action turn-on :parameters (?s - switch)
    :precondition (not (on ?s)) :effect (on ?s)))";
    const PROBLEM: &str = "(define (problem two) (:domain lights)
  (:objects s1 s2 - switch) (:init) (:goal (and (on s1) (on s2))))";

    fn args(name: &str, domain: &str, problem: &str, plan: &str) -> ValidatePlanArgs {
        let dir = std::env::temp_dir().join(format!("momagraph-vp-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let write = |file: &str, text: &str| {
            let p = dir.join(file);
            std::fs::write(&p, text).unwrap();
            p
        };
        ValidatePlanArgs {
            domain: write("d.pddl", domain),
            problem: write("p.pddl", problem),
            plan: write("plan", plan),
        }
    }

    #[test]
    fn valid_plan_prints_steps_and_cost() {
        let a = args(
            "ok",
            DOMAIN,
            PROBLEM,
            "0: (turn-on s1)\n1: (turn-on s2)\n; cost = 2 (unit cost)\n",
        );
        assert_eq!(
            check(&a).unwrap(),
            "plan valid: 2 steps, cost 2 (unit cost)"
        );
        assert_eq!(run(a), 0);
    }

    #[test]
    fn invalid_plan_names_the_step_and_condition() {
        let a = args("bad", DOMAIN, PROBLEM, "(turn-on s1)\n(turn-on s1)\n");
        assert_eq!(
            check(&a).unwrap_err(),
            "error: plan invalid: step 2 (turn-on s1): precondition not satisfied: (not (on s1))"
        );
        assert_eq!(run(a), 1);
        let a = args("goal", DOMAIN, PROBLEM, "(turn-on s2)\n");
        assert_eq!(
            check(&a).unwrap_err(),
            "error: plan invalid: goal not satisfied after 1 steps: (on s1)"
        );
    }

    #[test]
    fn parse_errors_carry_file_and_position() {
        let broken = "(define (problem two) (:domain lights)\n  (:objects s1 s2 - switch)\n  (:init (on s1)\n";
        let a = args("parse", DOMAIN, broken, "");
        let msg = check(&a).unwrap_err();
        assert!(msg.contains(&format!("{}:", a.problem.display())), "{msg}");
        assert!(msg.starts_with("error: "), "{msg}");
        let a = args("plan", DOMAIN, PROBLEM, "(turn-on s1)\nturn-on s2\n");
        let msg = check(&a).unwrap_err();
        assert_eq!(
            msg,
            format!(
                "error: {}:2: expected '(' to start a step, found \"turn-on s2\"",
                a.plan.display()
            )
        );
        let mut a = args("missing", DOMAIN, PROBLEM, "");
        a.domain = a.domain.with_file_name("nope.pddl");
        assert!(
            check(&a)
                .unwrap_err()
                .starts_with("error: cannot read domain file")
        );
    }
}
