//! Goals: the graph's explicit `goal`, or one derived from the instruction,
//! the action type, the function type and the edges.

use momagraph_graph::{ActionType, FunctionType, OnOff, OpenClosed, TaskGraph};
use rustc_hash::FxHashMap;

use super::categories::{Categorized, normalize};
use super::knowledge::CategoryTable;
use super::trace::GoalSource;

/// A state variable the compiler gives a node because of its edges.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Fluent {
    /// `(on X)` / `(off X)`: a device switched by control or activate.
    OnOff,
    /// `(open X)` / `(closed X)`: opened by open_or_close.
    Door,
    /// `(water-on X)` / `(water-off X)`: a water outlet activated.
    Water,
    /// `(drain-open X)` / `(drain-closed X)`.
    Drain,
    /// `(lit X)` / `(unlit X)`: a burner adjusted by a knob.
    Burner,
    /// `(adjusted X)`, or `(setting X L)` with levels: anything a knob adjusts.
    Setting,
    /// `(plugged X)` / `(powered X)`: a device with a power_by edge.
    Power,
}

str_enum! {
    /// What the task asks for (`trace.json`, `goal.intent`, in words).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
    pub enum Intent {
        /// Switch on, start, light, turn water on.
        On = "switch on",
        /// Switch off, stop, put out, turn water off.
        Off = "switch off",
        /// Open (a container, door, window; a tap; a drain).
        Open = "open",
        /// Close or shut.
        Close = "close",
        /// Fill: water on, drains closed.
        Fill = "fill",
        /// Set or change a parameter.
        Adjust = "adjust",
        /// Plug in, connect, charge.
        Plug = "plug in",
        /// Put A on or into B.
        Pair = "put together",
    }
}

impl Intent {
    fn missing(self) -> &'static str {
        match self {
            Intent::On => {
                "no node can be switched on: no control, activate or power_by edge ends at a device"
            }
            Intent::Off => {
                "no node can be switched off: no control, activate or adjust edge ends at a device"
            }
            Intent::Open => {
                "no node can be opened: no open_or_close edge ends at a container, door or window"
            }
            Intent::Close => {
                "no node can be closed: no open_or_close edge ends at a container, door or window"
            }
            Intent::Fill => "nothing can be filled: no activate edge ends at a water outlet",
            Intent::Adjust => "nothing can be adjusted: no adjust edge ends at a node",
            Intent::Plug => "nothing can be plugged in: no power_by edge ends at a device",
            Intent::Pair => {
                "nothing can be put together: no pair_with edge starts at a portable node"
            }
        }
    }
}

/// A goal atom over node indices.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct GoalAtom {
    /// The predicate.
    pub predicate: &'static str,
    /// Node indices.
    pub args: Vec<usize>,
    /// A setting level, the last argument after the nodes.
    pub level: Option<String>,
}

/// The goal before naming.
#[derive(Debug, Clone)]
pub struct GoalPlan {
    /// Atoms.
    pub atoms: Vec<GoalAtom>,
    /// `explicit` or `derived`.
    pub source: GoalSource,
    /// The intent, for derived goals.
    pub intent: Option<Intent>,
    /// In words.
    pub derivation: String,
}

/// Why no goal could be found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GoalError {
    /// The explicit goal names a node the graph does not have.
    #[error("goal[{index}] names unknown node {node:?}")]
    UnknownNode {
        /// Index in the goal list.
        index: usize,
        /// The id.
        node: String,
    },
    /// The explicit goal asks for a state field the compiler cannot express.
    #[error("goal[{index}].state.{field} of node {node:?} is not supported: {reason}")]
    Unsupported {
        /// Index in the goal list.
        index: usize,
        /// The node.
        node: String,
        /// The field.
        field: String,
        /// Why.
        reason: String,
    },
    /// The explicit goal is empty.
    #[error("the goal list is empty")]
    Empty,
    /// The instruction asks for something no edge supports.
    #[error("cannot ground the instruction {instruction:?} ({intent}): {missing}")]
    Ungroundable {
        /// The instruction.
        instruction: String,
        /// What it asks for.
        intent: String,
        /// What is missing.
        missing: String,
    },
    /// Neither the instruction nor the action or function type says what to do.
    #[error(
        "cannot derive a goal from the instruction {instruction:?}: no verb, action type or function type names what to do; give an explicit goal"
    )]
    NoIntent {
        /// The instruction.
        instruction: String,
    },
}

/// Everything goal derivation needs to know about the compiled graph.
pub struct GoalInput<'a> {
    /// The graph.
    pub graph: &'a TaskGraph,
    /// Node categories.
    pub cats: &'a [Categorized],
    /// The category table.
    pub table: &'a CategoryTable,
    /// The fluents of each node (node index → fluents, in node order).
    pub fluents: &'a FxHashMap<usize, Vec<Fluent>>,
    /// Used pair_with edges as (A, B) node indices.
    pub pairs: &'a [(usize, usize)],
    /// Node id → index.
    pub index: &'a FxHashMap<&'a str, usize>,
}

fn has(inp: &GoalInput<'_>, node: usize, f: Fluent) -> bool {
    inp.fluents.get(&node).is_some_and(|v| v.contains(&f))
}

/// A setting level as the compiler keys it: trimmed, lowercase.
pub fn level_key(s: &str) -> String {
    s.trim().to_ascii_lowercase()
}

/// The explicit goal, translated.
fn explicit(
    inp: &GoalInput<'_>,
    specs: &[momagraph_graph::GoalSpec],
) -> Result<GoalPlan, GoalError> {
    if specs.is_empty() {
        return Err(GoalError::Empty);
    }
    let mut atoms = Vec::new();
    for (index, g) in specs.iter().enumerate() {
        let node = *inp
            .index
            .get(g.node.as_str())
            .ok_or_else(|| GoalError::UnknownNode {
                index,
                node: g.node.clone(),
            })?;
        let burner = has(inp, node, Fluent::Burner);
        let drain = has(inp, node, Fluent::Drain);
        if let Some(p) = g.state.power {
            let pred = match (p, burner) {
                (OnOff::On, true) => "lit",
                (OnOff::Off, true) => "unlit",
                (OnOff::On, false) => "on",
                (OnOff::Off, false) => "off",
            };
            atoms.push(GoalAtom {
                level: None,
                predicate: pred,
                args: vec![node],
            });
        }
        if let Some(d) = g.state.door {
            let pred = match (d, drain) {
                (OpenClosed::Open, false) => "open",
                (OpenClosed::Closed, false) => "closed",
                (OpenClosed::Open, true) => "drain-open",
                (OpenClosed::Closed, true) => "drain-closed",
            };
            atoms.push(GoalAtom {
                level: None,
                predicate: pred,
                args: vec![node],
            });
        }
        if let Some(w) = g.state.water {
            let pred = match (w, drain) {
                (OnOff::On, false) => "water-on",
                (OnOff::Off, false) => "water-off",
                // A drain "water on" lets water through: open.
                (OnOff::On, true) => "drain-open",
                (OnOff::Off, true) => "drain-closed",
            };
            atoms.push(GoalAtom {
                level: None,
                predicate: pred,
                args: vec![node],
            });
        }
        if let Some(s) = &g.state.setting {
            let off = s.eq_ignore_ascii_case("off");
            if burner {
                atoms.push(GoalAtom {
                    level: None,
                    predicate: if off { "unlit" } else { "lit" },
                    args: vec![node],
                });
            }
            // The level itself, `(setting X L)`: the knob turns X to it
            // (a burner asked for "off" is only put out).
            if !(burner && off) {
                atoms.push(GoalAtom {
                    level: Some(level_key(s)),
                    predicate: "setting",
                    args: vec![node],
                });
            }
        }
        match g.state.plugged {
            Some(true) => atoms.push(GoalAtom {
                level: None,
                predicate: "plugged",
                args: vec![node],
            }),
            Some(false) => {
                return Err(GoalError::Unsupported {
                    index,
                    node: g.node.clone(),
                    field: "plugged".into(),
                    reason: "there is no unplug action".into(),
                });
            }
            None => {}
        }
        for (k, v) in &g.state.extra {
            let partner = v.as_str().and_then(|s| inp.index.get(s)).copied();
            match (k.as_str(), partner) {
                ("paired" | "paired_with" | "on" | "in" | "into" | "inside" | "under", Some(b)) => {
                    // The pair_with edge may name the two the other way round
                    // ("the pot pairs with its lid"): the portable one goes first.
                    let args = if !inp.pairs.contains(&(node, b)) && inp.pairs.contains(&(b, node))
                    {
                        vec![b, node]
                    } else {
                        vec![node, b]
                    };
                    atoms.push(GoalAtom {
                        level: None,
                        predicate: "paired",
                        args,
                    });
                }
                _ => {
                    return Err(GoalError::Unsupported {
                        index,
                        node: g.node.clone(),
                        field: k.clone(),
                        reason: "known fields are power, door, water, setting, plugged and paired (also paired_with, on, in, into, inside, under: a node id)".into(),
                    });
                }
            }
        }
    }
    atoms.dedup();
    Ok(GoalPlan {
        atoms,
        source: GoalSource::Explicit,
        intent: None,
        derivation: "the graph's goal field".into(),
    })
}

/// The instruction's words, lowercase, with singular forms added.
fn words(instruction: &str) -> Vec<String> {
    normalize(instruction)
        .split('_')
        .filter(|w| !w.is_empty())
        .map(str::to_string)
        .collect()
}

const ON_WORDS: &[&str] = &[
    "start",
    "activate",
    "run",
    "play",
    "boil",
    "brew",
    "watch",
    "light",
    "ignite",
    "heat",
    "cook",
    "warm",
    "toast",
    "wash",
    "blend",
    "make",
    "print",
    "dry",
    "microwave",
    "illuminate",
    "enable",
];
const OFF_WORDS: &[&str] = &["stop", "extinguish", "deactivate", "disable", "halt"];
const ADJUST_WORDS: &[&str] = &[
    "set", "adjust", "change", "increase", "decrease", "raise", "lower", "dim", "tune", "reduce",
];
const PAIR_WORDS: &[&str] = &[
    "put", "place", "cover", "attach", "mount", "assemble", "fit", "insert",
];
const PLUG_WORDS: &[&str] = &["plug", "connect", "charge"];

/// The intent named by the instruction's verbs: the first verb wins.
fn intent_from_words(w: &[String]) -> Option<(Intent, String)> {
    for (i, word) in w.iter().enumerate() {
        let rest = &w[i + 1..];
        let s = word.as_str();
        if matches!(s, "turn" | "switch" | "power" | "shut") {
            // "turn on", "turn the tv on", "shut off"; "turn up" adjusts.
            for r in rest.iter().take(4) {
                match r.as_str() {
                    "on" => return Some((Intent::On, format!("{s} ... on"))),
                    "off" | "down" if s == "shut" => {
                        return Some((Intent::Off, format!("{s} {r}")));
                    }
                    "off" => return Some((Intent::Off, format!("{s} ... off"))),
                    "up" | "down" => return Some((Intent::Adjust, format!("{s} ... {r}"))),
                    _ => {}
                }
            }
            if s == "shut" {
                return Some((Intent::Close, "shut".into()));
            }
            if s == "power" {
                return Some((Intent::Plug, "power".into()));
            }
            continue;
        }
        if (s == "drain" && i == 0) || s == "empty" {
            return Some((Intent::Open, format!("{s} (let the water out)")));
        }
        if s == "let" && rest.iter().take(4).any(|r| r == "out") {
            return Some((Intent::Open, "let ... out".into()));
        }
        if (s == "plug" || s == "stop" || s == "close") && rest.iter().take(3).any(|r| r == "drain")
        {
            return Some((Intent::Close, format!("{s} the drain")));
        }
        if s == "fill" {
            return Some((Intent::Fill, "fill".into()));
        }
        if s == "open" || s == "unlock" {
            return Some((Intent::Open, s.into()));
        }
        if s == "close" {
            return Some((Intent::Close, s.into()));
        }
        if PLUG_WORDS.contains(&s) {
            return Some((Intent::Plug, s.into()));
        }
        if ON_WORDS.contains(&s) {
            return Some((Intent::On, s.into()));
        }
        if OFF_WORDS.contains(&s) {
            return Some((Intent::Off, s.into()));
        }
        if ADJUST_WORDS.contains(&s) {
            return Some((Intent::Adjust, s.into()));
        }
        if PAIR_WORDS.contains(&s) {
            return Some((Intent::Pair, s.into()));
        }
    }
    None
}

fn intent_from_types(graph: &TaskGraph) -> Option<(Intent, String)> {
    let by_function = graph.function_type.map(|f| {
        let i = match f {
            FunctionType::DeviceControl | FunctionType::SpecialFunction => Intent::On,
            FunctionType::OpenCloseControl => match graph.action_type {
                Some(ActionType::Close) => Intent::Close,
                _ => Intent::Open,
            },
            FunctionType::WaterFlowControl => Intent::On,
            FunctionType::PowerSupply => Intent::Plug,
            FunctionType::ParameterAdjustment => Intent::Adjust,
            FunctionType::Assembly => Intent::Pair,
        };
        (i, format!("function type {}", f.as_str()))
    });
    by_function.or_else(|| {
        graph.action_type.map(|a| {
            let i = match a {
                ActionType::Press => Intent::On,
                ActionType::Rotate => Intent::Adjust,
                ActionType::Pull | ActionType::Open => Intent::Open,
                ActionType::Push | ActionType::Close => Intent::Close,
                ActionType::Insert => Intent::Plug,
            };
            (i, format!("action type {}", a.as_str()))
        })
    })
}

/// The goal atoms an intent gives for a node, primary ones first.
fn atoms_for(inp: &GoalInput<'_>, intent: Intent, node: usize) -> Vec<(GoalAtom, bool)> {
    let mut v = Vec::new();
    let mut push = |p: &'static str, primary: bool| {
        v.push((
            GoalAtom {
                level: None,
                predicate: p,
                args: vec![node],
            },
            primary,
        ));
    };
    let f = |x| has(inp, node, x);
    match intent {
        Intent::On => {
            if f(Fluent::OnOff) {
                push("on", true);
            } else if f(Fluent::Power) {
                push("plugged", true);
            }
            if f(Fluent::Water) {
                push("water-on", false);
            }
            if f(Fluent::Burner) {
                push("lit", false);
            }
        }
        Intent::Off => {
            if f(Fluent::OnOff) {
                push("off", true);
            }
            if f(Fluent::Water) {
                push("water-off", false);
            }
            if f(Fluent::Burner) {
                push("unlit", false);
            }
        }
        Intent::Open => {
            if f(Fluent::Door) {
                push("open", true);
            }
            if f(Fluent::Water) {
                push("water-on", false);
            }
            if f(Fluent::Drain) {
                push("drain-open", false);
            }
        }
        Intent::Close => {
            if f(Fluent::Door) {
                push("closed", true);
            }
            if f(Fluent::Drain) {
                push("drain-closed", false);
            }
            if f(Fluent::Water) {
                push("water-off", false);
            }
        }
        Intent::Fill => {
            if f(Fluent::Water) {
                push("water-on", true);
            }
        }
        Intent::Adjust => {
            if f(Fluent::Burner) {
                push("lit", true);
            }
            if f(Fluent::Setting) {
                push("adjusted", true);
            }
        }
        Intent::Plug => {
            if f(Fluent::Power) {
                push("plugged", true);
            }
        }
        Intent::Pair => {}
    }
    v
}

/// Whether the instruction mentions a node (label, numbered/plural form,
/// canonical label, a synonym or the head noun).
fn mentions(inp: &GoalInput<'_>, w: &[String], node: usize) -> bool {
    let mut phrases: Vec<String> = Vec::new();
    for n in 1..=3usize {
        for win in w.windows(n) {
            let p = win.join("_");
            phrases.push(p.clone());
            if let Some(s) = p.strip_suffix('s') {
                phrases.push(s.to_string());
            }
        }
    }
    let nd = &inp.graph.nodes[node];
    let mut spellings = vec![normalize(&nd.label), normalize(&nd.id)];
    let stripped: Vec<String> = spellings
        .iter()
        .map(|s| {
            s.trim_end_matches(|c: char| c.is_ascii_digit() || c == '_')
                .to_string()
        })
        .collect();
    spellings.extend(stripped);
    if let Some(c) = &inp.cats[node].canonical {
        spellings.extend(inp.table.spellings(c));
    }
    spellings.retain(|s| !s.is_empty());
    spellings.iter().any(|s| phrases.contains(s))
}

/// Splits an instruction into clauses at "and", "then", commas and semicolons.
fn split_clauses(instruction: &str) -> Vec<String> {
    let lower = instruction.to_lowercase();
    let mut out = Vec::new();
    for part in lower.split([';', ',', '.']) {
        let mut cur: Vec<&str> = Vec::new();
        for w in part.split_whitespace() {
            if w == "and" || w == "then" {
                if !cur.is_empty() {
                    out.push(cur.join(" "));
                }
                cur.clear();
            } else {
                cur.push(w);
            }
        }
        if !cur.is_empty() {
            out.push(cur.join(" "));
        }
    }
    out
}

/// The goal for a graph: explicit when given, else derived.
pub fn derive(inp: &GoalInput<'_>) -> Result<GoalPlan, GoalError> {
    if let Some(specs) = &inp.graph.goal {
        return explicit(inp, specs);
    }
    let instruction = inp.graph.task_instruction.clone();
    let w = words(&instruction);
    let (intent, why) = intent_from_words(&w)
        .map(|(i, v)| (i, format!("instruction verb '{v}'")))
        .or_else(|| intent_from_types(inp.graph))
        .ok_or_else(|| GoalError::NoIntent {
            instruction: instruction.clone(),
        })?;
    let ungroundable = || GoalError::Ungroundable {
        instruction: instruction.clone(),
        intent: intent.as_str().into(),
        missing: intent.missing().into(),
    };
    // Compound instructions ("close the curtains and switch on the lamp"):
    // each clause with a verb contributes the nodes it names.
    let clauses = split_clauses(&instruction);
    if clauses.len() > 1 {
        let mut atoms: Vec<GoalAtom> = Vec::new();
        let mut parts = Vec::new();
        for c in &clauses {
            let cw = words(c);
            let Some((ci, verb)) = intent_from_words(&cw) else {
                continue;
            };
            let mut named_nodes = Vec::new();
            if ci == Intent::Pair {
                // "cover the pot", "put the cup under the spout": the
                // pair_with edges whose nodes the clause names.
                for &(a, b) in inp.pairs {
                    if !(mentions(inp, &cw, a) || mentions(inp, &cw, b)) {
                        continue;
                    }
                    let g = GoalAtom {
                        level: None,
                        predicate: "paired",
                        args: vec![a, b],
                    };
                    if !atoms.contains(&g) {
                        atoms.push(g);
                        named_nodes.push(format!(
                            "{} with {}",
                            inp.graph.nodes[a].id, inp.graph.nodes[b].id
                        ));
                    }
                }
                if !named_nodes.is_empty() {
                    parts.push(format!(
                        "'{verb}' → {} {}",
                        ci.as_str(),
                        named_nodes.join(", ")
                    ));
                }
                continue;
            }
            for node in 0..inp.graph.nodes.len() {
                if !mentions(inp, &cw, node) {
                    continue;
                }
                let opts = atoms_for(inp, ci, node);
                if let Some((a, _)) = opts.iter().find(|x| x.1).or(opts.first()) {
                    if !atoms.contains(a) {
                        atoms.push(a.clone());
                        named_nodes.push(inp.graph.nodes[node].id.clone());
                    }
                }
            }
            if !named_nodes.is_empty() {
                parts.push(format!(
                    "'{verb}' → {} {}",
                    ci.as_str(),
                    named_nodes.join(", ")
                ));
            }
        }
        if parts.len() > 1 {
            return Ok(GoalPlan {
                atoms,
                source: GoalSource::Derived,
                intent: Some(intent),
                derivation: format!("compound instruction, per clause: {}", parts.join("; ")),
            });
        }
    }
    if intent == Intent::Pair {
        if inp.pairs.is_empty() {
            return Err(ungroundable());
        }
        let mentioned: Vec<&(usize, usize)> = inp
            .pairs
            .iter()
            .filter(|(a, b)| mentions(inp, &w, *a) || mentions(inp, &w, *b))
            .collect();
        let (chosen, how) = if mentioned.is_empty() {
            (
                vec![&inp.pairs[0]],
                "the first pair_with edge (none is named)".to_string(),
            )
        } else {
            (
                mentioned,
                "the pair_with edges whose nodes it names".to_string(),
            )
        };
        let atoms = chosen
            .into_iter()
            .map(|(a, b)| GoalAtom {
                level: None,
                predicate: "paired",
                args: vec![*a, *b],
            })
            .collect();
        return Ok(GoalPlan {
            atoms,
            source: GoalSource::Derived,
            intent: Some(intent),
            derivation: format!("{why} → {}; target: {how}", intent.as_str()),
        });
    }
    // Candidates in node order.
    let mut cands: Vec<(usize, GoalAtom, bool)> = Vec::new();
    for node in 0..inp.graph.nodes.len() {
        for (a, primary) in atoms_for(inp, intent, node) {
            cands.push((node, a, primary));
        }
    }
    if cands.is_empty() {
        return Err(ungroundable());
    }
    let named: Vec<&(usize, GoalAtom, bool)> =
        cands.iter().filter(|c| mentions(inp, &w, c.0)).collect();
    let mut atoms: Vec<GoalAtom> = Vec::new();
    let how = if !named.is_empty() {
        // Per named node, its primary atom (or its first one).
        let mut nodes: Vec<usize> = named.iter().map(|c| c.0).collect();
        nodes.dedup();
        for n in nodes {
            let mine: Vec<&&(usize, GoalAtom, bool)> = named.iter().filter(|c| c.0 == n).collect();
            let pick = mine.iter().find(|c| c.2).unwrap_or(&mine[0]);
            atoms.push(pick.1.clone());
        }
        "the nodes the instruction names".to_string()
    } else {
        let primary: Vec<&(usize, GoalAtom, bool)> = cands.iter().filter(|c| c.2).collect();
        let pool = if primary.is_empty() {
            cands.iter().collect()
        } else {
            primary
        };
        let first = pool[0];
        atoms.push(first.1.clone());
        let others = pool.iter().filter(|c| c.0 != first.0).count();
        if others == 0 {
            format!("the only candidate, {}", inp.graph.nodes[first.0].id)
        } else {
            format!(
                "{} (first of {} candidates; the instruction names none)",
                inp.graph.nodes[first.0].id,
                others + 1
            )
        }
    };
    if intent == Intent::Fill {
        for node in 0..inp.graph.nodes.len() {
            if has(inp, node, Fluent::Drain) {
                atoms.push(GoalAtom {
                    level: None,
                    predicate: "drain-closed",
                    args: vec![node],
                });
            }
        }
    }
    Ok(GoalPlan {
        atoms,
        source: GoalSource::Derived,
        intent: Some(intent),
        derivation: format!("{why} → {}; target: {how}", intent.as_str()),
    })
}
