//! Schema patching: the transformations that turn a template schema into
//! the one a task needs (filling, pairing needs, setting levels, power
//! chains, costs, predicates that are always true), and the queries over
//! schemas the other phases use.

use indexmap::IndexSet;

use crate::pddl::*;

/// `(p ?v1 ?v2 ...)`.
pub(crate) fn var_atom(p: &str, vars: &[&str]) -> Atom {
    Atom {
        predicate: Name::new(p),
        args: vars.iter().map(|v| Term::Var(Name::new(*v))).collect(),
    }
}

fn item() -> Type {
    Type::Named(Name::new("item"))
}

/// Conjoins preconditions to a schema's precondition (a lone one stays bare).
pub(crate) fn push_preconditions<const N: usize>(a: &mut Action, extra: [Formula; N]) {
    a.precondition = match a.precondition.take() {
        Some(Formula::And(mut v)) => {
            v.extend(extra);
            Some(Formula::And(v))
        }
        Some(f) => {
            let mut v = vec![f];
            v.extend(extra);
            Some(Formula::And(v))
        }
        None if N == 1 => extra.into_iter().next(),
        None => Some(Formula::And(extra.into())),
    };
}

/// Conjoins an effect to a schema's effect.
pub(crate) fn push_effect(a: &mut Action, e: Effect) {
    a.effect = Some(match a.effect.take() {
        Some(Effect::And(mut v)) => {
            v.push(e);
            Effect::And(v)
        }
        Some(x) => Effect::And(vec![x, e]),
        None => e,
    });
}

/// Removes atoms of `pred` from a formula (a predicate that is always true
/// in this task and only clutters the schemas).
pub(crate) fn strip_formula(f: Formula, pred: &str) -> Option<Formula> {
    match f {
        Formula::Atom(a) if a.predicate.is(pred) => None,
        Formula::And(v) => {
            let mut v: Vec<Formula> = v
                .into_iter()
                .filter_map(|x| strip_formula(x, pred))
                .collect();
            if v.len() == 1 {
                v.pop()
            } else {
                Some(Formula::And(v))
            }
        }
        other => Some(other),
    }
}

/// Removes atoms of `pred` from an effect.
pub(crate) fn strip_effect(e: Effect, pred: &str) -> Option<Effect> {
    match e {
        Effect::Add(a) | Effect::Del(a) if a.predicate.is(pred) => None,
        Effect::And(v) => {
            let mut v: Vec<Effect> = v
                .into_iter()
                .filter_map(|x| strip_effect(x, pred))
                .collect();
            if v.len() == 1 {
                v.pop()
            } else {
                Some(Effect::And(v))
            }
        }
        other => Some(other),
    }
}

/// Removes `pred` from a schema's precondition and effect.
pub(crate) fn strip(a: &mut Action, pred: &str) {
    a.precondition = a.precondition.take().and_then(|f| strip_formula(f, pred));
    a.effect = a.effect.take().and_then(|e| strip_effect(e, pred));
}

/// Turns `turn-on-water` into its filling form: it takes the drain `?d` of
/// the basin the water fills, needs `(fills ?w ?d)` and `(drain-closed ?d)`,
/// and adds `(filled ?d)`.
pub(crate) fn fill_schema(a: &mut Action) {
    // Before the place, which stays last like in every other schema.
    let at = a.params.len().saturating_sub(1);
    a.params.insert(at, Typed::new("d", item()));
    let extra = [
        Formula::Atom(var_atom("fills", &["w", "d"])),
        Formula::Atom(var_atom("drain-closed", &["d"])),
    ];
    push_preconditions(a, extra);
    push_effect(a, Effect::Add(var_atom("filled", &["d"])));
}

/// Gives a start schema (`press-start`, `switch-on`, `remote-on`) the
/// pairings its device needs, per device: every static
/// `(needs-paired ?d ?x ?y)` must hold as `(paired ?x ?y)`.
pub(crate) fn needs_schema(a: &mut Action) {
    let need = Formula::Forall(
        vec![Typed::new("x", item()), Typed::new("y", item())],
        Box::new(Formula::Imply(
            Box::new(Formula::Atom(var_atom("needs-paired", &["d", "x", "y"]))),
            Box::new(Formula::Atom(var_atom("paired", &["x", "y"]))),
        )),
    );
    push_preconditions(a, [need]);
}

/// A knob schema (`rotate-knob`, `remote-adjust`) that turns `?x` from one
/// level to another: `(setting ?x ?from)` becomes `(setting ?x ?to)` for a
/// level `(level-of ?x ?to)`; `(adjusted ?x)` stays when the goal asks for
/// it (`keep`).
pub(crate) fn level_schema(a: &mut Action, keep: bool) {
    let at = a.params.len().saturating_sub(1);
    let level = || Type::Named(Name::new("level"));
    a.params.insert(at, Typed::new("to", level()));
    a.params.insert(at, Typed::new("from", level()));
    let extra = [
        Formula::Atom(var_atom("setting", &["x", "from"])),
        Formula::Atom(var_atom("level-of", &["x", "to"])),
    ];
    push_preconditions(a, extra);
    if !keep {
        a.effect = a.effect.take().and_then(|e| strip_effect(e, "adjusted"));
    }
    push_effect(a, Effect::Del(var_atom("setting", &["x", "from"])));
    push_effect(a, Effect::Add(var_atom("setting", &["x", "to"])));
}

/// `plug-in` when some outlet can be without power (a power strip that is
/// switched off or not plugged in): plugging in needs no live outlet, the
/// device is powered when the outlet is, and with `chain` (an outlet that
/// is itself plugged in) what is already plugged into the device gets power
/// too when the device is on.
pub(crate) fn live_plug_schema(a: &mut Action, chain: bool) {
    for pred in ["powered", "on"] {
        a.precondition = a.precondition.take().and_then(|f| strip_formula(f, pred));
    }
    a.effect = a.effect.take().and_then(|e| strip_effect(e, "powered"));
    let live = || {
        vec![
            Formula::Atom(var_atom("powered", &["o"])),
            Formula::Atom(var_atom("on", &["o"])),
        ]
    };
    push_effect(
        a,
        Effect::When(
            Formula::And(live()),
            Box::new(Effect::Add(var_atom("powered", &["d"]))),
        ),
    );
    if chain {
        let mut cond = live();
        cond.extend([
            Formula::Atom(var_atom("on", &["d"])),
            Formula::Atom(var_atom("powers", &["d", "x"])),
            Formula::Atom(var_atom("plugged", &["x"])),
        ]);
        push_effect(
            a,
            Effect::Forall(
                vec![Typed::new("x", item())],
                Box::new(Effect::When(
                    Formula::And(cond),
                    Box::new(Effect::Add(var_atom("powered", &["x"]))),
                )),
            ),
        );
    }
}

/// A schema that switches an outlet on (`on`) or off passes the power on
/// to what is plugged into it, or takes it away.
pub(crate) fn propagate_schema(a: &mut Action, on: bool) {
    let (cond, eff) = if on {
        (
            Formula::And(vec![
                Formula::Atom(var_atom("powers", &["d", "x"])),
                Formula::Atom(var_atom("plugged", &["x"])),
            ]),
            Effect::Add(var_atom("powered", &["x"])),
        )
    } else {
        (
            Formula::Atom(var_atom("powers", &["d", "x"])),
            Effect::Del(var_atom("powered", &["x"])),
        )
    };
    push_effect(
        a,
        Effect::Forall(
            vec![Typed::new("x", item())],
            Box::new(Effect::When(cond, Box::new(eff))),
        ),
    );
}

/// Gives a schema its cost in a task with `:action-costs`: `navigate` the
/// `(distance ?from ?to)` (and `?from` differs from `?to`; with `links`, it
/// also needs `(adjacent ?from ?to)`: the task drives over the place
/// graph's links), a schema over a relation in `hyp_preds` its
/// `(edge-cost ...)`, every other 1.
pub(crate) fn cost_schema(a: &mut Action, hyp_preds: &IndexSet<&'static str>, links: bool) {
    let navigate = a.name.is("navigate");
    let amount = if navigate {
        NumExpr::Function(FunctionTerm {
            function: Name::new("distance"),
            args: vec![Term::Var(Name::new("from")), Term::Var(Name::new("to"))],
        })
    } else if let Some((_, args)) =
        relation_of(a).filter(|(p, _)| hyp_preds.iter().any(|h| p.eq_ignore_ascii_case(h)))
    {
        NumExpr::Function(FunctionTerm {
            function: Name::new("edge-cost"),
            args: args
                .iter()
                .map(|v| Term::Var(Name::new(v.as_str())))
                .collect(),
        })
    } else {
        NumExpr::Number(1.0)
    };
    let inc = Effect::Increase(
        FunctionTerm {
            function: Name::new("total-cost"),
            args: vec![],
        },
        amount,
    );
    push_effect(a, inc);
    if navigate {
        let ne = Formula::Not(Box::new(Formula::Eq(
            Term::Var(Name::new("from")),
            Term::Var(Name::new("to")),
        )));
        push_preconditions(a, [ne]);
        if links {
            let adjacent = Formula::Atom(var_atom("adjacent", &["from", "to"]));
            push_preconditions(a, [adjacent]);
        }
    }
}

/// Adds the predicates a formula mentions (lowercase keys) to `out`.
pub(crate) fn formula_preds(f: &Formula, out: &mut IndexSet<String>) {
    match f {
        Formula::Atom(a) => {
            out.insert(a.predicate.key());
        }
        Formula::Not(x) => formula_preds(x, out),
        Formula::And(v) | Formula::Or(v) => v.iter().for_each(|x| formula_preds(x, out)),
        Formula::Imply(a, b) => {
            formula_preds(a, out);
            formula_preds(b, out);
        }
        Formula::Exists(_, x) | Formula::Forall(_, x) => formula_preds(x, out),
        Formula::Eq(..) => {}
    }
}

/// Adds the predicates an effect mentions (conditions too) to `out`.
pub(crate) fn effect_preds(e: &Effect, out: &mut IndexSet<String>) {
    match e {
        Effect::Add(a) | Effect::Del(a) => {
            out.insert(a.predicate.key());
        }
        Effect::And(v) => v.iter().for_each(|x| effect_preds(x, out)),
        Effect::Forall(_, x) => effect_preds(x, out),
        Effect::When(c, x) => {
            formula_preds(c, out);
            effect_preds(x, out);
        }
        Effect::Increase(..) => {}
    }
}

/// The static relation atom of a schema: its precondition atom over one of
/// the relation predicates, as (predicate, parameter names).
pub(crate) fn relation_of(a: &Action) -> Option<(String, Vec<String>)> {
    const RELS: [&str; 6] = [
        "controls",
        "opens",
        "adjusts",
        "activates",
        "powers",
        "pairs",
    ];
    let mut found = None;
    fn walk(f: &Formula, found: &mut Option<(String, Vec<String>)>) {
        match f {
            Formula::Atom(a) if RELS.iter().any(|r| a.predicate.is(r)) => {
                *found = Some((
                    a.predicate.as_str().to_string(),
                    a.args
                        .iter()
                        .map(|t| t.name().as_str().to_string())
                        .collect(),
                ));
            }
            Formula::And(v) => v.iter().for_each(|x| walk(x, found)),
            _ => {}
        }
    }
    if let Some(p) = &a.precondition {
        walk(p, &mut found);
    }
    found
}

#[cfg(test)]
mod tests {
    use super::super::super::knowledge::Knowledge;
    use super::*;

    fn template(t: &str, name: &str) -> Action {
        Knowledge::get().unwrap().action(t, name).unwrap().clone()
    }

    fn params(a: &Action) -> Vec<&str> {
        a.params.iter().map(|p| p.name.as_str()).collect()
    }

    fn pre(a: &Action) -> IndexSet<String> {
        let mut s = IndexSet::new();
        if let Some(f) = &a.precondition {
            formula_preds(f, &mut s);
        }
        s
    }

    fn eff(a: &Action) -> IndexSet<String> {
        let mut s = IndexSet::new();
        if let Some(e) = &a.effect {
            effect_preds(e, &mut s);
        }
        s
    }

    #[test]
    fn filling_takes_the_drain_before_the_place() {
        let mut a = template("activate", "turn-on-water");
        fill_schema(&mut a);
        assert_eq!(params(&a), ["h", "w", "d", "p"]);
        assert!(pre(&a).contains("fills") && pre(&a).contains("drain-closed"));
        assert!(eff(&a).contains("filled"));
        assert!(a.to_string().contains("(filled ?d)"), "{a}");
    }

    #[test]
    fn levels_replace_adjusted_unless_the_goal_keeps_it() {
        let mut a = template("adjust", "rotate-knob");
        assert!(eff(&a).contains("adjusted"));
        level_schema(&mut a, false);
        assert_eq!(params(&a), ["k", "x", "from", "to", "p"]);
        assert!(!eff(&a).contains("adjusted"));
        assert!(
            a.to_string()
                .contains("(not (setting ?x ?from)) (setting ?x ?to)"),
            "{a}"
        );
        let mut kept = template("adjust", "rotate-knob");
        level_schema(&mut kept, true);
        assert!(eff(&kept).contains("adjusted"));
    }

    #[test]
    fn needs_and_power_chains_are_adl() {
        let mut a = template("activate", "press-start");
        needs_schema(&mut a);
        assert!(a.to_string().contains("(forall (?x ?y - item)"), "{a}");
        assert!(pre(&a).contains("needs-paired") && pre(&a).contains("paired"));

        let mut plug = template("power_by", "plug-in");
        assert!(pre(&plug).contains("powered"));
        live_plug_schema(&mut plug, true);
        assert!(!pre(&plug).contains("powered") && !pre(&plug).contains("on"));
        let text = plug.to_string();
        assert!(
            text.contains("(when (and (powered ?o) (on ?o)) (powered ?d))"),
            "{text}"
        );
        assert!(text.contains("(forall (?x - item)"), "{text}");

        let mut off = template("control", "switch-off");
        propagate_schema(&mut off, false);
        let text = off.to_string();
        assert!(
            text.contains("(when (powers ?d ?x) (not (powered ?x)))"),
            "{text}"
        );
    }

    #[test]
    fn costs_strip_and_relations() {
        let mut nav = template("base", "navigate");
        cost_schema(&mut nav, &IndexSet::new(), false);
        let text = nav.to_string();
        assert!(
            text.contains("(increase (total-cost) (distance ?from ?to))"),
            "{text}"
        );
        assert!(text.contains("(not (= ?from ?to))"), "{text}");

        let mut burner = template("adjust", "light-burner");
        assert_eq!(
            relation_of(&burner),
            Some((
                "adjusts".to_string(),
                vec!["k".to_string(), "b".to_string()]
            ))
        );
        cost_schema(&mut burner, &["adjusts"].into_iter().collect(), false);
        assert!(
            burner
                .to_string()
                .contains("(increase (total-cost) (edge-cost ?k ?b))")
        );
        let mut on = template("control", "switch-on");
        cost_schema(&mut on, &["adjusts"].into_iter().collect(), false);
        assert!(on.to_string().contains("(increase (total-cost) 1)"));

        assert!(pre(&on).contains("powered"));
        strip(&mut on, "powered");
        assert!(!pre(&on).contains("powered"));
        assert_eq!(relation_of(&template("base", "navigate")), None);
    }
}
