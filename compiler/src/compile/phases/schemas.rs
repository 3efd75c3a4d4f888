//! Schemas: which template schemas the task needs (the families of its used
//! edges, navigation, grasping), and each schema patched for this task with
//! its trace entry.

use indexmap::IndexSet;
use momagraph_graph::ActionType;

use super::super::CompileError;
use super::super::goal::GoalPlan;
use super::super::knowledge::KnowledgeError;
use super::super::trace::{Rule, TraceAction};
use super::Cx;
use super::costs::Costs;
use super::edges::{Edges, Group};
use super::levels::Levels;
use super::pairings::StartNeeds;
use super::patch;
use super::power::PowerChains;
use crate::pddl::Action;

/// The schema selection phase's result.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Selection {
    /// (template, schema) pairs: navigation, grasping, then template order.
    pub schemas: Vec<(&'static str, &'static str)>,
    /// The door variant that opens (`pull-open` or `push-open`).
    pub open: &'static str,
    /// The door variant that closes (`push-close` or `pull-close`).
    pub close: &'static str,
    /// The task has something to grasp (`hand-free` stays).
    pub grasp: bool,
    /// The task has a `power_by` edge (`powered` stays).
    pub power: bool,
}

impl Selection {
    /// Whether schema `name` of `template` is one of `group`'s.
    fn feeds(&self, group: Group, template: &str, name: &Action) -> bool {
        let (gt, names) = group.schemas(self.open, self.close);
        gt == template && names.iter().any(|n| name.name.is(n))
    }
}

/// Picks the schemas: those of every used family (a burner asked for a
/// setting also gets the knob), the door variants for the goal's direction
/// by the action type ("push the door open", "pull the drawer shut").
pub(crate) fn select(cx: &Cx<'_>, edges: &Edges, goal: &GoalPlan, levels: &Levels) -> Selection {
    let goal_has = |p: &str| goal.atoms.iter().any(|a| a.predicate == p);
    let open = if cx.graph.action_type == Some(ActionType::Push) && goal_has("open") {
        "push-open"
    } else {
        "pull-open"
    };
    let close = if cx.graph.action_type == Some(ActionType::Pull) && goal_has("closed") {
        "pull-close"
    } else {
        "push-close"
    };
    let mut groups: IndexSet<Group> = edges.uses.iter().map(|u| u.group).collect();
    if levels.goal_needs_setting && groups.contains(&Group::Burner) {
        groups.insert(Group::Knob);
    }
    let grasp = groups.contains(&Group::Remote)
        || groups.contains(&Group::RemoteKnob)
        || groups.contains(&Group::Pair);
    let power = groups.contains(&Group::Power);
    let mut schemas: Vec<(&'static str, &'static str)> = vec![("base", "navigate")];
    if grasp {
        schemas.push(("grasp", "pick-up"));
        schemas.push(("grasp", "put-down"));
    }
    // Template order, then schema order within each template.
    for (t, d) in &cx.k.templates {
        for a in &d.actions {
            let wanted = groups.iter().any(|g| {
                let (gt, names) = g.schemas(open, close);
                gt == *t && names.iter().any(|n| a.name.is(n))
            });
            if wanted && !schemas.iter().any(|(_, n)| a.name.is(n)) {
                schemas.push((t, a.name.as_str()));
            }
        }
    }
    Selection {
        schemas,
        open,
        close,
        grasp,
        power,
    }
}

/// What the schema patching reads besides the selection.
pub(crate) struct PatchInput<'a> {
    /// The used edges.
    pub edges: &'a Edges,
    /// The (water outlet, drain) pairs the goal fills.
    pub fills: &'a [(usize, usize)],
    /// The start schemas that need pairings.
    pub start_needs: &'a [StartNeeds],
    /// The setting levels.
    pub levels: &'a Levels,
    /// The outlets that can be dead.
    pub power: &'a PowerChains,
    /// The cost model.
    pub costs: &'a Costs,
}

/// The schema patching phase's result.
#[derive(Debug, Clone)]
pub(crate) struct Schemas {
    /// The action schemas, in selection order.
    pub actions: Vec<Action>,
    /// Their trace entries.
    pub trace: Vec<TraceAction>,
    /// Some schema has conditional effects.
    pub adl_effects: bool,
}

/// Copies each selected template schema and patches it for the task.
pub(crate) fn instantiate(
    cx: &Cx<'_>,
    sel: &Selection,
    inp: &PatchInput<'_>,
) -> Result<Schemas, CompileError> {
    let mut out = Schemas {
        actions: Vec::new(),
        trace: Vec::new(),
        adl_effects: false,
    };
    for &(t, name) in &sel.schemas {
        let Some(tmpl) = cx.k.action(t, name) else {
            continue;
        };
        let mut a = tmpl.clone();
        out.adl_effects |= patch_one(&mut a, sel, inp);
        out.trace.push(trace_entry(cx, sel, inp.edges, t, &a)?);
        out.actions.push(a);
    }
    Ok(out)
}

/// Patches one schema; true when it got conditional effects.
fn patch_one(a: &mut Action, sel: &Selection, inp: &PatchInput<'_>) -> bool {
    let mut adl_effects = false;
    for pred in [
        (!sel.grasp).then_some("hand-free"),
        (!sel.power).then_some("powered"),
    ]
    .into_iter()
    .flatten()
    {
        patch::strip(a, pred);
    }
    if !inp.fills.is_empty() && a.name.is("turn-on-water") {
        patch::fill_schema(a);
    }
    if inp.start_needs.iter().any(|n| a.name.is(n.schema)) {
        patch::needs_schema(a);
    }
    if !inp.levels.of.is_empty() && (a.name.is("rotate-knob") || a.name.is("remote-adjust")) {
        patch::level_schema(a, inp.levels.keep_adjusted);
    }
    if a.name.is("plug-in") && !inp.power.dead_outlets.is_empty() {
        patch::live_plug_schema(a, inp.power.chained);
        adl_effects = true;
    }
    for (on, names) in [
        (true, ["switch-on", "remote-on", "press-start"]),
        (false, ["switch-off", "remote-off", "press-stop"]),
    ] {
        if let Some(j) = names.iter().position(|n| a.name.is(n)) {
            if inp.power.propagates(j) {
                patch::propagate_schema(a, on);
                adl_effects = true;
            }
        }
    }
    if inp.costs.on {
        patch::cost_schema(a, &inp.costs.hyp_preds, inp.costs.links);
    }
    adl_effects
}

/// The trace entry of a patched schema: its rule, relation, edges and skill.
fn trace_entry(
    cx: &Cx<'_>,
    sel: &Selection,
    edges: &Edges,
    template: &'static str,
    a: &Action,
) -> Result<TraceAction, CompileError> {
    let broken = |message: String| {
        CompileError::Knowledge(KnowledgeError {
            file: "skills.json".into(),
            message,
        })
    };
    let rule = Rule::of_template(template).ok_or_else(|| {
        CompileError::Knowledge(KnowledgeError {
            file: format!("templates/{template}.pddl"),
            message: "no compilation rule has this template".into(),
        })
    })?;
    let edge_ids: Vec<String> = edges
        .uses
        .iter()
        .filter(|u| sel.feeds(u.group, template, a))
        .map(|u| cx.graph.edges[u.edge].relation_id.clone())
        .collect();
    let skill =
        cx.k.skill_map
            .get(a.name.as_str())
            .cloned()
            .ok_or_else(|| broken(format!("no skill for {}", a.name)))?;
    Ok(TraceAction {
        name: a.name.as_str().to_string(),
        template: template.to_string(),
        rule,
        params: a
            .params
            .iter()
            .map(|p| p.name.as_str().to_string())
            .collect(),
        relation: patch::relation_of(a),
        edges: edge_ids,
        skill,
    })
}

#[cfg(test)]
mod tests {

    use super::super::super::knowledge::Skill;
    use super::super::testing::{self, STRIP, TV};
    use super::super::{costs, edges, fluents, pairings, power};
    use super::*;

    fn compile_schemas(json: &str) -> (Selection, Schemas) {
        let g = testing::graph(json);
        let cx = Cx::new(&g, testing::opts()).unwrap();
        let e = edges::classify(&cx);
        let fl = fluents::collect(&e.uses);
        let goal = testing::derived_goal(&cx, &e);
        let levels = super::super::levels::levels(&g, &goal);
        let sel = select(&cx, &e, &goal, &levels);
        let needs = pairings::start_needs(&g, &e, &goal);
        let chains = power::chains(&e.uses, &fl);
        let c = costs::costs(&cx, &e.uses);
        let s = instantiate(
            &cx,
            &sel,
            &PatchInput {
                edges: &e,
                fills: &[],
                start_needs: &needs,
                levels: &levels,
                power: &chains,
                costs: &c,
            },
        )
        .unwrap();
        (sel, s)
    }

    #[test]
    fn a_remote_needs_grasping_and_its_schemas_trace_to_the_edge() {
        let (sel, s) = compile_schemas(TV);
        assert!(sel.grasp && !sel.power);
        let names: Vec<&str> = s.trace.iter().map(|a| a.name.as_str()).collect();
        assert_eq!(
            names,
            ["navigate", "pick-up", "put-down", "remote-on", "remote-off"]
        );
        let on = &s.trace[3];
        assert_eq!((on.rule, &on.skill.skill), (Rule::Control, &Skill::Press));
        assert_eq!(on.edges, ["e1"]);
        assert_eq!(
            on.relation,
            Some((
                "controls".to_string(),
                vec!["r".to_string(), "d".to_string()]
            ))
        );
        assert_eq!(s.trace[0].rule, Rule::Navigation);
        assert!(!s.adl_effects);
        // No power_by edge: `powered` is dropped from every schema.
        assert!(s.actions.iter().all(|a| !a.to_string().contains("powered")));
    }

    #[test]
    fn a_dead_strip_makes_plugging_and_switching_conditional() {
        let (sel, s) = compile_schemas(STRIP);
        assert!(sel.power && !sel.grasp);
        assert!(s.adl_effects);
        let text = |n: &str| {
            s.actions
                .iter()
                .find(|a| a.name.is(n))
                .map(ToString::to_string)
                .unwrap_or_default()
        };
        assert!(text("plug-in").contains("when"), "{}", text("plug-in"));
        assert!(
            text("switch-on").contains("forall"),
            "{}",
            text("switch-on")
        );
        assert!(!text("switch-on").contains("hand-free"));
    }
}
