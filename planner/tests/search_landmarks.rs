//! Landmarks, their orderings and the landmark-count heuristic, checked by
//! brute force on small tasks: a landmark must become true on every path to
//! the goal (searched exhaustively over the states where it never was), an
//! ordering must hold on every path (same kind of exhaustive search), h_LM
//! must be 0 exactly in goal states; and the landmark searches must give
//! validated plans on benchmark problems.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod peers;

use std::collections::{BTreeSet, VecDeque};
use std::time::Duration;

use momagraph_pddl::{Name, parse_domain, parse_problem};
use momagraph_planner::api::ops_of_plan;
use momagraph_planner::heuristic::{Landmark, LandmarkCount, LandmarkGraph, OrderingKind};
use momagraph_planner::task::{FactId, FactName, OpId, Task};
use momagraph_planner::{Estimate, Limits, Outcome, find_search, ground_task, plan, validate_plan};

fn task_of(domain: &str, problem: &str) -> Task {
    let (d, p) = peers::load_task(domain, problem);
    ground_task(&d, &p, None).expect("grounds").task
}

fn ipc(dir: &str, prob: &str) -> Task {
    task_of(
        &format!("ipc/{dir}/domain.pddl"),
        &format!("ipc/{dir}/{prob}"),
    )
}

fn init_bools(task: &Task) -> Vec<bool> {
    let mut s = vec![false; task.num_facts()];
    for &f in &task.init {
        s[f.index()] = true;
    }
    s
}

fn applicable(task: &Task, s: &[bool], o: usize) -> bool {
    task.ops[o].pre.holds(|f| s[f.index()])
}

/// Exhaustive breadth-first search from the initial state that never
/// expands a state where `stop` holds; calls `visit(state, successor)` on
/// every transition out of an expanded state and returns whether some
/// expanded state satisfies `bad`.
fn explore(
    task: &Task,
    stop: impl Fn(&[bool]) -> bool,
    bad: impl Fn(&[bool]) -> bool,
    mut visit: impl FnMut(&[bool], &[bool]),
) -> bool {
    let s0 = init_bools(task);
    let mut seen = BTreeSet::from([s0.clone()]);
    let mut queue = VecDeque::from([s0]);
    while let Some(s) = queue.pop_front() {
        if bad(&s) {
            return true;
        }
        for o in 0..task.num_ops() {
            if !applicable(task, &s, o) {
                continue;
            }
            let mut t = s.clone();
            task.apply_to_bools(OpId(o as u32), &mut t);
            visit(&s, &t);
            if !stop(&t) && seen.insert(t.clone()) {
                queue.push_back(t);
            }
        }
        assert!(seen.len() < 200_000, "task too large for brute force");
    }
    false
}

fn holds(lm: &Landmark, s: &[bool]) -> bool {
    lm.facts.iter().any(|f| s[f.index()])
}

fn show(task: &Task, lm: &Landmark) -> String {
    let names: Vec<String> = lm
        .facts
        .iter()
        .map(|f| task.facts[f.index()].to_string())
        .collect();
    names.join(" | ")
}

/// Checks every landmark and ordering of `task` by brute force; returns
/// the graph for further checks.
fn check_by_brute_force(task: &Task) -> LandmarkGraph {
    let g = LandmarkGraph::new(task, None);
    assert!(!g.truncated);
    let s0 = init_bools(task);
    let is_goal = |s: &[bool]| task.goal.holds(|f| s[f.index()]);
    for l in &g.landmarks {
        assert!(!l.facts.is_empty() && l.facts.len() <= 4);
        if holds(l, &s0) {
            continue;
        }
        // Over all paths on which l never becomes true, no goal state.
        let reaches_goal = explore(task, |s| holds(l, s), is_goal, |_, _| {});
        assert!(
            !reaches_goal,
            "{} is not a landmark: the goal is reachable without it",
            show(task, l)
        );
    }
    for o in &g.orderings {
        let (a, b) = (&g.landmarks[o.from], &g.landmarks[o.to]);
        let (an, bn) = (show(task, a), show(task, b));
        match o.kind {
            OrderingKind::Natural => {
                assert!(!holds(a, &s0));
                // Over the paths on which a is never true, b never is.
                let b_first = explore(task, |s| holds(a, s), |s| holds(b, s), |_, _| {});
                assert!(!b_first, "natural {an} -> {bn}: {bn} can come first");
            }
            OrderingKind::GreedyNecessary => {
                assert!(!holds(b, &s0));
                // Every transition that first makes b true starts where a holds.
                let mut ok = true;
                explore(
                    task,
                    |s| holds(b, s),
                    |_| false,
                    |s, t| ok &= !holds(b, t) || holds(a, s),
                );
                assert!(
                    ok,
                    "greedy-necessary {an} -> {bn}: {bn} first true without {an}"
                );
            }
        }
    }
    g
}

fn fact(task: &Task, pred: &str, args: &[&str]) -> FactId {
    task.find_fact(&FactName {
        predicate: Name::new(pred),
        args: args.iter().map(|a| Name::new(*a)).collect(),
    })
    .unwrap_or_else(|| panic!("no fact ({pred} {})", args.join(" ")))
}

fn lm_index(g: &LandmarkGraph, f: FactId) -> usize {
    g.landmarks
        .iter()
        .position(|x| x.facts == [f])
        .unwrap_or_else(|| panic!("fact {f:?} is not a landmark"))
}

fn has_ordering(g: &LandmarkGraph, from: FactId, to: FactId, kind: OrderingKind) -> bool {
    let (a, b) = (lm_index(g, from), lm_index(g, to));
    g.orderings
        .iter()
        .any(|o| o.from == a && o.to == b && o.kind == kind)
}

#[test]
fn blocks_landmarks_are_real_and_ordered_as_known() {
    let task = ipc("blocks", "probBLOCKS-4-0.pddl");
    let g = check_by_brute_force(&task);
    // Goal: (on d c) (on c b) (on b a), all blocks on the table. Stacking x
    // on y needs x held and y clear just before.
    for (x, y) in [("d", "c"), ("c", "b"), ("b", "a")] {
        let on = fact(&task, "on", &[x, y]);
        let holding = fact(&task, "holding", &[x]);
        let clear = fact(&task, "clear", &[y]);
        assert!(has_ordering(&g, holding, on, OrderingKind::GreedyNecessary));
        assert!(has_ordering(&g, clear, on, OrderingKind::GreedyNecessary));
    }
    // The three goals, three held blocks, clear a/b/c at least.
    assert!(g.len() >= 9, "{} landmarks", g.len());
}

#[test]
fn gripper_landmarks_are_real_and_ordered_as_known() {
    let task = ipc("gripper", "prob01.pddl");
    let g = check_by_brute_force(&task);
    // Every ball is dropped in room b: the robot must be there first.
    let robby_b = fact(&task, "at-robby", &["roomb"]);
    for ball in ["ball1", "ball2", "ball3", "ball4"] {
        let at = fact(&task, "at", &[ball, "roomb"]);
        assert!(has_ordering(&g, robby_b, at, OrderingKind::GreedyNecessary));
    }
    // Which gripper carries a ball is a choice: no carry fact is a landmark.
    // The disjunction of the two grippers is found instead.
    for l in &g.landmarks {
        if l.facts.len() == 1 {
            assert_ne!(task.facts[l.facts[0].index()].predicate, Name::new("carry"));
        }
    }
    for ball in ["ball1", "ball2", "ball3", "ball4"] {
        let carry = [
            fact(&task, "carry", &[ball, "left"]),
            fact(&task, "carry", &[ball, "right"]),
        ];
        let mut both = carry.to_vec();
        both.sort();
        assert!(
            g.landmarks.iter().any(|l| l.facts == both),
            "carry {ball} left | right"
        );
    }
}

#[test]
fn landmarks_with_negative_and_conditional_conditions_are_real() {
    // A lamp needs its switch off before it can be wired, and pressing the
    // switch powers the lamp only when wired (a conditional effect).
    let d = parse_domain(
        "(define (domain lamp) (:requirements :strips :negative-preconditions :conditional-effects)
           (:predicates (on) (wired) (lit) (have-wire) (tools))
           (:action fetch-tools :parameters () :precondition (and) :effect (tools))
           (:action fetch-wire :parameters () :precondition (tools) :effect (have-wire))
           (:action wire :parameters () :precondition (and (have-wire) (not (on))) :effect (wired))
           (:action toggle :parameters () :precondition (and)
              :effect (and (when (on) (not (on))) (when (not (on)) (on))
                           (when (and (wired) (not (on))) (lit)))))",
    )
    .expect("domain parses");
    let p = parse_problem("(define (problem p) (:domain lamp) (:init (on)) (:goal (lit)))")
        .expect("problem parses");
    let task = ground_task(&d, &p, None).expect("grounds").task;
    let g = check_by_brute_force(&task);
    let lit = fact(&task, "lit", &[]);
    let wired = fact(&task, "wired", &[]);
    let wire = fact(&task, "have-wire", &[]);
    let tools = fact(&task, "tools", &[]);
    assert!(has_ordering(&g, wired, lit, OrderingKind::GreedyNecessary));
    assert!(has_ordering(&g, wire, wired, OrderingKind::GreedyNecessary));
    assert!(has_ordering(&g, tools, wire, OrderingKind::GreedyNecessary));
    // tools before lit: natural (or greedy-necessary) in some form.
    let (a, b) = (lm_index(&g, tools), lm_index(&g, lit));
    assert!(g.orderings.iter().any(|o| o.from == a && o.to == b));
}

/// A deterministic pseudo-random sequence (no dependency needed).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self, n: usize) -> usize {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 33) as usize) % n
    }
}

fn pack(s: &[bool]) -> Vec<u64> {
    let mut v = vec![0u64; s.len().div_ceil(64).max(1)];
    for (i, _) in s.iter().enumerate().filter(|(_, b)| **b) {
        v[i >> 6] |= 1 << (i & 63);
    }
    v
}

#[test]
fn landmark_count_is_zero_exactly_in_goal_states() {
    for task in [
        ipc("gripper", "prob01.pddl"),
        ipc("blocks", "probBLOCKS-4-0.pddl"),
        ipc("logistics00", "probLOGISTICS-4-0.pddl"),
    ] {
        let lm = LandmarkCount::new(&task, None);
        let mut rng = Lcg(7);
        let mut pref = Vec::new();
        for _walk in 0..40 {
            let mut s = init_bools(&task);
            let mut acc = Vec::new();
            lm.initial_accepted(&pack(&s), &mut acc);
            for _step in 0..60 {
                let packed = pack(&s);
                let goal = task.goal.holds(|f| s[f.index()]);
                let h = lm.evaluate(&task, &acc, &packed, &mut pref);
                assert_eq!(h == Estimate::Value(0.0), goal, "h = {h:?}, goal = {goal}");
                for &o in &pref {
                    assert!(
                        applicable(&task, &s, o.index()),
                        "preferred but inapplicable"
                    );
                }
                let apps: Vec<usize> = (0..task.num_ops())
                    .filter(|&o| applicable(&task, &s, o))
                    .collect();
                if apps.is_empty() {
                    break;
                }
                // Prefer preferred operators half of the time to reach goals.
                let o = if !pref.is_empty() && rng.next(2) == 0 {
                    pref[rng.next(pref.len())].index()
                } else {
                    apps[rng.next(apps.len())]
                };
                task.apply_to_bools(OpId(o as u32), &mut s);
                let parent = acc.clone();
                lm.progress(&parent, &pack(&s), &mut acc);
                // Acceptance only grows along a path.
                assert!(parent.iter().zip(&acc).all(|(p, a)| p & !a == 0));
            }
        }
        // Along a plan h_LM reaches 0 at the end only.
        let plan = momagraph_planner::search::alternation_search(
            &task,
            momagraph_planner::search::AlternationParams {
                ff: true,
                landmarks: true,
                preferred: true,
                landmark_preferred: false,
            },
            &momagraph_planner::Budget::default(),
        )
        .0;
        let momagraph_planner::search::SearchResult::Solved(ops) = plan else {
            panic!("lazy-ff-lm solves a task of {} facts", task.facts.len());
        };
        let mut s = init_bools(&task);
        let mut acc = Vec::new();
        lm.initial_accepted(&pack(&s), &mut acc);
        for (i, &o) in ops.iter().enumerate() {
            task.apply_to_bools(o, &mut s);
            let parent = acc.clone();
            lm.progress(&parent, &pack(&s), &mut acc);
            let h = lm.evaluate(&task, &acc, &pack(&s), &mut pref);
            assert_eq!(h == Estimate::Value(0.0), i + 1 == ops.len());
        }
    }
}

/// Solves with a generous limit (a hang guard: timing belongs to benches/),
/// then checks the plan with the lifted validator and by simulation.
fn solve_and_check(dir: &str, prob: &str, search: &str, secs: u64) {
    let limits = Limits {
        time: Some(Duration::from_secs(secs)),
        memory_bytes: Some(1 << 30),
    };
    let (domain, problem) = peers::load_task(
        &format!("ipc/{dir}/domain.pddl"),
        &format!("ipc/{dir}/{prob}"),
    );
    let config = find_search(search).expect("registered");
    let outcome = plan(&domain, &problem, config, limits).expect("plans");
    let Outcome::Solved { plan, cost, .. } = outcome else {
        panic!("{search} did not solve {dir}/{prob}: {outcome:?}");
    };
    let valid = validate_plan(&domain, &problem, &plan)
        .unwrap_or_else(|e| panic!("{search} on {dir}/{prob}: invalid plan: {e}"));
    assert!((valid.cost - cost).abs() < 1e-6);
    let task = ground_task(&domain, &problem, None).expect("grounds").task;
    let ops = ops_of_plan(&task, &plan).expect("ground operators");
    assert_eq!(task.simulate(&ops), Ok(()));
}

#[test]
fn landmark_searches_give_validated_plans() {
    for (dir, prob) in [
        ("gripper", "prob01.pddl"),
        ("blocks", "probBLOCKS-5-0.pddl"),
        ("logistics00", "probLOGISTICS-4-0.pddl"),
        ("visitall-sat11-strips", "problem12.pddl"),
        ("openstacks-sat08-adl", "p01.pddl"),
        ("miconic-fulladl", "f1-0.pddl"),
    ] {
        for search in ["lama", "lazy-ff-lm", "lazy-lm"] {
            solve_and_check(dir, prob, search, 120);
        }
    }
}

#[test]
fn lama_solves_the_ipc_problems_it_used_to_miss() {
    // Issue 5: the old lama (EHC, then lazy h_FF) timed out at 30 s on
    // these; lama-first with landmarks solves them in seconds (release:
    // barman 0.7 s, childsnack 0.1 s of search, visitall 0.3 s).
    for (dir, prob) in [
        ("barman-sat11-strips", "pfile06-021.pddl"),
        ("childsnack-sat14-strips", "child-snack_pfile05-2.pddl"),
        ("visitall-sat11-strips", "problem12.pddl"),
    ] {
        solve_and_check(dir, prob, "lama", 120);
    }
}

#[test]
fn portfolio_resumes_its_searches_where_they_stopped() {
    use momagraph_planner::search::{
        AlternationParams, Budget, SearchResult, alternation_search, portfolio_search,
    };
    // depot p03: lazy-lm needs a tenth of lazy-ff-lm's evaluations.
    let task = ipc("depot", "p03.pddl");
    let ff_lm = AlternationParams::FF_LANDMARKS;
    let lm_only = AlternationParams::LANDMARKS;
    let unlimited = Budget::default();
    let (r_ff, s_ff) = alternation_search(&task, ff_lm, &unlimited);
    let (r_lm, s_lm) = alternation_search(&task, lm_only, &unlimited);
    assert!(matches!(r_ff, SearchResult::Solved(_)), "{r_ff:?}");
    assert!(matches!(r_lm, SearchResult::Solved(_)), "{r_lm:?}");
    assert!(
        s_lm.evaluated * 4 < s_ff.evaluated,
        "lazy-lm {} vs lazy-ff-lm {} evaluations",
        s_lm.evaluated,
        s_ff.evaluated
    );
    // Slices of an eighth of lazy-lm's evaluations: both members run in
    // turns with the same cumulative budgets s, 3s, 7s, 15s, ...; lazy-lm,
    // stopped and resumed three times, must find exactly the plan of its
    // uninterrupted run with the same evaluations, after lazy-ff-lm used
    // its whole budget of the same turn.
    let slice = (s_lm.evaluated / 8).max(1);
    let members = [ff_lm, lm_only];
    let (r, s) = portfolio_search(&task, &members, slice, &unlimited);
    assert_eq!(r, r_lm);
    let mut budget = slice;
    let mut turn = slice;
    while budget < s_lm.evaluated {
        turn *= 2;
        budget += turn;
    }
    assert!(budget < s_ff.evaluated);
    assert_eq!(s.evaluated, budget + s_lm.evaluated);
    // A first slice that lazy-ff-lm needs no more than: its own plan.
    let (r, s) = portfolio_search(&task, &members, s_ff.evaluated, &unlimited);
    assert_eq!(r, r_ff);
    assert_eq!(s.evaluated, s_ff.evaluated);
}

#[test]
fn hill_climbing_that_gets_stuck_runs_its_fallback_on_the_same_budget() {
    use momagraph_planner::Search;
    use momagraph_planner::heuristic::{RelaxedHeuristic, RelaxedKind};
    use momagraph_planner::search::{
        Budget, EagerParams, EhcResult, HeuristicKind, LimitKind, SearchResult, ehc_search,
    };
    const GBFS_FF: Search = Search::Eager {
        heuristic: HeuristicKind::FF,
        params: EagerParams::greedy(true),
    };
    // openstacks p04: hill-climbing gets stuck, which proves nothing.
    let mut task = ipc("openstacks-sat08-adl", "p04.pddl");
    let unlimited = Budget::default();
    let mut h = RelaxedHeuristic::new(&task, RelaxedKind::FF);
    let (r, climb) = ehc_search(&task, &mut h, &unlimited);
    assert_eq!(r, EhcResult::Stuck);
    let (alone, fallback) = GBFS_FF.run(&mut task, &unlimited);
    assert!(matches!(alone, SearchResult::Solved(_)), "{alone:?}");
    let ehc_then_gbfs = Search::HillClimbing {
        heuristic: HeuristicKind::FF,
        then: &GBFS_FF,
    };
    let (r, s) = ehc_then_gbfs.run(&mut task, &unlimited);
    assert_eq!(r, alone);
    assert_eq!(s.evaluated, climb.evaluated + fallback.evaluated);
    assert_eq!(s.expanded, climb.expanded + fallback.expanded);
    // One budget for both: the fallback gets the evaluations the climb left.
    let few = unlimited.with_evaluations(climb.evaluated + 5);
    let (r, s) = ehc_then_gbfs.run(&mut task, &few);
    assert_eq!(r, SearchResult::Limit(LimitKind::Evaluations));
    assert!(fallback.evaluated > climb.evaluated + 5, "{fallback:?}");
    assert!(
        s.evaluated > climb.evaluated + 5 && s.evaluated < 2 * climb.evaluated,
        "{} evaluations",
        s.evaluated
    );
}

#[test]
fn hill_climbing_gives_up_within_its_budgets() {
    use momagraph_planner::heuristic::{RelaxedHeuristic, RelaxedKind};
    use momagraph_planner::search::{
        Budget, EHC_MAX_EVALUATIONS, EHC_MAX_STEP_STATES, EhcResult, ehc_search,
    };
    // openstacks p04: one step, then a plateau that no helpful action
    // leaves (2003 evaluations with the earlier limit of 2000 states).
    let task = ipc("openstacks-sat08-adl", "p04.pddl");
    let mut h = RelaxedHeuristic::new(&task, RelaxedKind::FF);
    let (r, s) = ehc_search(&task, &mut h, &Budget::default());
    assert_eq!(r, EhcResult::Stuck);
    assert!(
        s.evaluated <= EHC_MAX_STEP_STATES as u64 + 50,
        "{} evaluations",
        s.evaluated
    );
    // visitall problem16: many steps through plateaus of up to 1.9k states
    // (11.7k evaluations with the earlier limits) before it is stuck.
    let task = ipc("visitall-sat11-strips", "problem16.pddl");
    let mut h = RelaxedHeuristic::new(&task, RelaxedKind::FF);
    let (r, s) = ehc_search(&task, &mut h, &Budget::default());
    assert_eq!(r, EhcResult::Stuck);
    assert!(
        s.evaluated <= EHC_MAX_EVALUATIONS + 50,
        "{} evaluations",
        s.evaluated
    );
}
