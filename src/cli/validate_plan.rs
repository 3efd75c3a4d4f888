//! `momagraph validate-plan`: checks a plan (ours or another planner's, in
//! IPC format) against a PDDL domain and problem with the independent
//! validator.

use std::path::PathBuf;

use clap::Args;
use momagraph_pddl::format_cost;
use momagraph_pddl::{parse_domain, parse_problem};
use momagraph_planner::{Plan, ValidPlan, validate_plan};
use serde_json::json;

use super::output::{Failure, emit, input_name, read_input};

/// Arguments of `momagraph validate-plan`.
#[derive(Debug, Args)]
#[command(
    after_help = "Prints the plan's steps and cost. When the plan file states its cost \
(a `; cost = N` comment, as Fast Downward and `momagraph plan` write), the validated cost \
must equal it. Any one of the files may be `-` (standard input). Exit status: 0 the plan \
is valid (and its stated cost right), 1 it is not, or an input cannot be read or parsed."
)]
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
    /// Print one JSON object (valid, steps, cost, stated cost) instead; errors too.
    #[arg(long)]
    pub json: bool,
}

/// Validates the plan; returns 0 when it is valid, 1 when it is invalid or an
/// input cannot be read or parsed.
pub fn run(args: ValidatePlanArgs) -> u8 {
    match check(&args) {
        Ok((valid, stated)) => emit(
            args.json,
            || {
                json!({
                    "status": "valid",
                    "valid": true,
                    "steps": valid.steps,
                    "cost": valid.cost,
                    "unit_cost": valid.unit_cost,
                    "stated_cost": stated,
                })
            },
            || format!("{valid}\n"),
        ),
        Err(f) => f.report(args.json),
    }
}

/// The cost a plan file states in its last `; cost = N` comment, if any.
pub fn stated_cost(plan_text: &str) -> Option<f64> {
    plan_text
        .lines()
        .rev()
        .filter_map(|l| l.trim().strip_prefix(';'))
        .filter_map(|c| c.trim().strip_prefix("cost"))
        .filter_map(|c| c.trim().strip_prefix('='))
        .find_map(|c| c.split_whitespace().next()?.parse::<f64>().ok())
}

fn check(args: &ValidatePlanArgs) -> Result<(ValidPlan, Option<f64>), Failure> {
    let names = [&args.domain, &args.problem, &args.plan]
        .iter()
        .filter(|p| super::output::is_stdin(p))
        .count();
    if names > 1 {
        return Err(Failure::usage("only one input can be `-` (standard input)"));
    }
    let domain_src = read_input(&args.domain, "domain")?;
    let problem_src = read_input(&args.problem, "problem")?;
    let plan_src = read_input(&args.plan, "plan")?;
    let domain = parse_domain(&domain_src)
        .map_err(|e| Failure::pddl_parse(&e, &domain_src, &input_name(&args.domain)))?;
    let problem = parse_problem(&problem_src)
        .map_err(|e| Failure::pddl_parse(&e, &problem_src, &input_name(&args.problem)))?;
    let plan_name = input_name(&args.plan);
    let plan = Plan::parse_ipc(&plan_src).map_err(|e| {
        let mut f = Failure::new(1, "parse", format!("{plan_name}:{}: {}", e.line, e.message))
            .at(plan_name.clone());
        f.location = Some((u32::try_from(e.line).unwrap_or(u32::MAX), 1));
        f
    })?;
    let valid = validate_plan(&domain, &problem, &plan).map_err(|e| {
        Failure::new(1, "invalid-plan", format!("plan invalid: {e}")).at(plan_name.clone())
    })?;
    let stated = stated_cost(&plan_src);
    if let Some(c) = stated
        && (c - valid.cost).abs() > 1e-6
    {
        return Err(Failure::new(
            1,
            "cost-mismatch",
            format!(
                "plan valid but its stated cost {} is wrong: the validated cost is {} ({} steps)",
                format_cost(c),
                format_cost(valid.cost),
                valid.steps
            ),
        )
        .at(plan_name));
    }
    Ok((valid, stated))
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
            json: false,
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
        let (valid, stated) = check(&a).unwrap();
        assert_eq!(valid.to_string(), "plan valid: 2 steps, cost 2 (unit cost)");
        assert_eq!(stated, Some(2.0));
        assert_eq!(run(a), 0);
    }

    #[test]
    fn invalid_plan_names_the_step_and_condition() {
        let a = args("bad", DOMAIN, PROBLEM, "(turn-on s1)\n(turn-on s1)\n");
        assert_eq!(
            check(&a).unwrap_err().to_text(),
            "error: plan invalid: step 2 (turn-on s1): precondition not satisfied: (not (on s1))\n"
        );
        assert_eq!(run(a), 1);
        let a = args("goal", DOMAIN, PROBLEM, "(turn-on s2)\n");
        assert_eq!(
            check(&a).unwrap_err().to_text(),
            "error: plan invalid: goal not satisfied after 1 steps: (on s1)\n"
        );
    }

    #[test]
    fn parse_errors_carry_file_and_position() {
        let broken = "(define (problem two) (:domain lights)\n  (:objects s1 s2 - switch)\n  (:init (on s1)\n";
        let a = args("parse", DOMAIN, broken, "");
        let msg = check(&a).unwrap_err().to_text();
        assert!(msg.contains(&format!("{}:", a.problem.display())), "{msg}");
        assert!(msg.contains("error: "), "{msg}");
        let a = args("plan", DOMAIN, PROBLEM, "(turn-on s1)\nturn-on s2\n");
        let msg = check(&a).unwrap_err().to_text();
        assert_eq!(
            msg,
            format!(
                "error: {}:2: expected '(' to start a step, found \"turn-on s2\"\n",
                a.plan.display()
            )
        );
        let mut a = args("missing", DOMAIN, PROBLEM, "");
        a.domain = a.domain.with_file_name("nope.pddl");
        assert!(
            check(&a)
                .unwrap_err()
                .to_text()
                .starts_with("error: cannot read domain file")
        );
    }

    #[test]
    fn a_wrong_stated_cost_fails_and_a_right_one_passes() {
        let a = args(
            "cost-wrong",
            DOMAIN,
            PROBLEM,
            "(turn-on s1)\n(turn-on s2)\n; cost = 3 (unit cost)\n",
        );
        let f = check(&a).unwrap_err();
        assert_eq!(f.code, "cost-mismatch");
        assert!(
            f.message.contains("stated cost 3 is wrong"),
            "{}",
            f.message
        );
        assert!(f.message.contains("validated cost is 2"), "{}", f.message);
        assert_eq!(run(a), 1);
        let a = args("cost-none", DOMAIN, PROBLEM, "(turn-on s2)\n(turn-on s1)\n");
        assert_eq!(check(&a).unwrap().1, None);
    }

    #[test]
    fn stated_costs_are_read_from_the_last_cost_comment() {
        assert_eq!(stated_cost("(a)\n; cost = 12 (unit cost)\n"), Some(12.0));
        assert_eq!(stated_cost(";cost=4.5\n"), Some(4.5));
        assert_eq!(stated_cost("; costs 3\n(a)\n"), None);
        assert_eq!(
            stated_cost("; cost = 1\n; cost = 7 (general cost)"),
            Some(7.0)
        );
    }
}
