//! Plans as sequences of ground action instances, with the IPC text format:
//! one `(action arg1 arg2)` per line, `;` starts a comment.

use std::fmt;

use crate::Name;

/// One step of a plan: an action schema name and its object arguments.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct PlanStep {
    /// The action schema's name.
    pub action: Name,
    /// The objects bound to the schema's parameters, in order.
    pub args: Vec<Name>,
}

impl fmt::Display for PlanStep {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}", self.action)?;
        for a in &self.args {
            write!(f, " {a}")?;
        }
        write!(f, ")")
    }
}

/// A sequential plan.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Plan {
    /// The steps in execution order.
    pub steps: Vec<PlanStep>,
}

/// A plan file that is not in IPC format.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("plan line {line}: {message}")]
pub struct PlanParseError {
    /// 1-based line number.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

impl Plan {
    /// Parses an IPC-format plan: `(name arg...)` per line; blank lines and
    /// `;` comments are ignored; an optional `N:` step prefix and a trailing
    /// `[duration]` are accepted as other planners write them.
    pub fn parse_ipc(text: &str) -> Result<Plan, PlanParseError> {
        let mut steps = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let line_no = i + 1;
            let line = raw.split(';').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let err = |message: String| PlanParseError {
                line: line_no,
                message,
            };
            // Optional "12:" or "12.000:" step/time prefix.
            let line = match line.split_once(':') {
                Some((prefix, rest))
                    if !prefix.trim().is_empty()
                        && prefix
                            .trim()
                            .chars()
                            .all(|c| c.is_ascii_digit() || c == '.') =>
                {
                    rest.trim()
                }
                _ => line,
            };
            let open = line
                .strip_prefix('(')
                .ok_or_else(|| err(format!("expected '(' to start a step, found {line:?}")))?;
            let close = open
                .find(')')
                .ok_or_else(|| err("missing ')' closing the step".to_string()))?;
            let rest = open[close + 1..].trim();
            if !(rest.is_empty() || rest.starts_with('[') && rest.ends_with(']')) {
                return Err(err(format!("unexpected text after the step: {rest:?}")));
            }
            let mut words = open[..close].split_whitespace();
            let action = words
                .next()
                .ok_or_else(|| err("empty step '()'".to_string()))?;
            steps.push(PlanStep {
                action: Name::new(action),
                args: words.map(Name::new).collect(),
            });
        }
        Ok(Plan { steps })
    }

    /// Writes the plan in IPC form, one step a line, with a cost comment.
    pub fn to_ipc(&self, cost: f64, unit_cost: bool) -> String {
        let mut out = String::new();
        for s in &self.steps {
            out.push_str(&s.to_string());
            out.push('\n');
        }
        let kind = if unit_cost {
            "unit cost"
        } else {
            "general cost"
        };
        out.push_str(&format!("; cost = {} ({kind})\n", format_cost(cost)));
        out
    }
}

/// Formats a plan cost without a trailing `.0` for integral values.
pub fn format_cost(cost: f64) -> String {
    if cost.fract() == 0.0 && cost.abs() < 1e15 {
        format!("{}", cost as i64)
    } else {
        format!("{cost}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_ipc_plans_from_other_planners() {
        let text = "; a comment\n(pick-up A)\n\n0: (stack a b) ; trailing\n1.000: (move x y) [1]\n";
        let plan = Plan::parse_ipc(text).unwrap();
        assert_eq!(plan.steps.len(), 3);
        assert_eq!(plan.steps[0].action, Name::new("PICK-UP"));
        assert_eq!(plan.steps[1].args, vec![Name::new("a"), Name::new("b")]);
        assert_eq!(plan.steps[2].to_string(), "(move x y)");
    }

    #[test]
    fn rejects_malformed_lines_with_their_number() {
        let e = Plan::parse_ipc("(a b)\npick-up a\n").unwrap_err();
        assert_eq!(e.line, 2);
        let e = Plan::parse_ipc("(a b\n").unwrap_err();
        assert!(e.message.contains("missing ')'"), "{e}");
        let e = Plan::parse_ipc("()\n").unwrap_err();
        assert!(e.message.contains("empty step"), "{e}");
    }

    #[test]
    fn prints_cost_line() {
        let plan = Plan::parse_ipc("(a b)").unwrap();
        assert_eq!(plan.to_ipc(1.0, true), "(a b)\n; cost = 1 (unit cost)\n");
        assert_eq!(
            plan.to_ipc(2.5, false),
            "(a b)\n; cost = 2.5 (general cost)\n"
        );
    }
}
