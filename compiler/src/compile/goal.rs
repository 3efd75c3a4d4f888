//! Goals: the graph's explicit `goal`, or one derived from the instruction,
//! the action type, the function type and the edges.

use momagraph_graph::{ActionType, FunctionType, OnOff, OpenClosed, TaskGraph};
use rustc_hash::FxHashMap;

use super::categories::{Categorized, normalize};
use super::knowledge::CategoryTable;
use super::refer::{self, Grounding, Phrase, Prep, Scene};
use super::trace::GoalSource;

pub use momagraph_household::{Fluent, Intent, Predicate};

/// Why nothing in the graph can be given an intent.
fn missing(intent: Intent) -> &'static str {
    match intent {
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
        Intent::Pair => "nothing can be put together: no pair_with edge starts at a portable node",
    }
}

/// A goal atom over node indices.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct GoalAtom {
    /// The predicate.
    pub predicate: Predicate,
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
    /// How each noun phrase was grounded, in clause order.
    pub groundings: Vec<Grounding>,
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
    /// A clause of the instruction cannot be grounded.
    #[error("cannot ground the clause {clause:?} of {instruction:?} ({intent}): {reason}")]
    UngroundedClause {
        /// The instruction.
        instruction: String,
        /// The clause.
        clause: String,
        /// What it asks for.
        intent: String,
        /// Why.
        reason: String,
    },
    /// A clause names no node of the graph it can act on (never the first
    /// candidate instead).
    #[error(
        "cannot ground the clause {clause:?} of {instruction:?}: {reason}; nearest labels in the graph: {}",
        if .nearest.is_empty() { "none".to_string() } else { .nearest.join(", ") }
    )]
    NamesNothing {
        /// The instruction.
        instruction: String,
        /// The clause.
        clause: String,
        /// Which phrase names nothing, or what it names that cannot be acted on.
        reason: String,
        /// The labels of the graph nearest to the clause's words, those the
        /// intent can act on first: `label (id, ...)`.
        nearest: Box<[String]>,
    },
    /// Two clauses ask for states of one node that cannot both hold at the
    /// end (open, then close): a goal is one final state.
    #[error("the clauses {clauses} ask for {atoms}: {reason}")]
    ConflictingClauses {
        /// The two clauses, quoted, earlier first: `"open the m" and "close it"`.
        clauses: String,
        /// The two atoms, earlier first: `(open m1) and (closed m1)`.
        atoms: String,
        /// Why that cannot be one goal.
        reason: String,
    },
    /// A noun phrase names no node, or several where it names one.
    #[error("cannot ground the clause {clause:?} of {instruction:?}: {error}")]
    Refer {
        /// The instruction.
        instruction: String,
        /// The clause.
        clause: String,
        /// What is wrong with the phrase.
        #[source]
        error: Box<refer::ReferError>,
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
    pub index: &'a super::NodeIndex,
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
                (OnOff::On, true) => Predicate::Lit,
                (OnOff::Off, true) => Predicate::Unlit,
                (OnOff::On, false) => Predicate::On,
                (OnOff::Off, false) => Predicate::Off,
            };
            atoms.push(GoalAtom {
                level: None,
                predicate: pred,
                args: vec![node],
            });
        }
        if let Some(d) = g.state.door {
            let pred = match (d, drain) {
                (OpenClosed::Open, false) => Predicate::Open,
                (OpenClosed::Closed, false) => Predicate::Closed,
                (OpenClosed::Open, true) => Predicate::DrainOpen,
                (OpenClosed::Closed, true) => Predicate::DrainClosed,
            };
            atoms.push(GoalAtom {
                level: None,
                predicate: pred,
                args: vec![node],
            });
        }
        if let Some(w) = g.state.water {
            let pred = match (w, drain) {
                (OnOff::On, false) => Predicate::WaterOn,
                (OnOff::Off, false) => Predicate::WaterOff,
                // A drain "water on" lets water through: open.
                (OnOff::On, true) => Predicate::DrainOpen,
                (OnOff::Off, true) => Predicate::DrainClosed,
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
                    predicate: if off {
                        Predicate::Unlit
                    } else {
                        Predicate::Lit
                    },
                    args: vec![node],
                });
            }
            // The level itself, `(setting X L)`: the knob turns X to it
            // (a burner asked for "off" is only put out).
            if !(burner && off) {
                atoms.push(GoalAtom {
                    level: Some(level_key(s)),
                    predicate: Predicate::Setting,
                    args: vec![node],
                });
            }
        }
        match g.state.plugged {
            Some(true) => atoms.push(GoalAtom {
                level: None,
                predicate: Predicate::Plugged,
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
                        predicate: Predicate::Paired,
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
        groundings: Vec::new(),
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
    "preheat", "set", "adjust", "change", "increase", "decrease", "raise", "lower", "dim", "tune",
    "reduce",
];
const PAIR_WORDS: &[&str] = &[
    "put", "place", "cover", "attach", "mount", "assemble", "fit", "insert",
];
const PLUG_WORDS: &[&str] = &["plug", "connect", "charge"];

/// Words that open a noun phrase.
fn is_determiner(w: &str) -> bool {
    matches!(
        w,
        "the"
            | "a"
            | "an"
            | "both"
            | "all"
            | "every"
            | "each"
            | "my"
            | "your"
            | "its"
            | "this"
            | "these"
            | "those"
    )
}

/// The intent named by the instruction's verbs: the first verb wins.
fn intent_from_words(w: &[String]) -> Option<(Intent, String)> {
    // After a determiner, a word of the one-word verb lists is a noun of
    // the phrase ("the ceiling light", "the dryer"), until "and" or "then".
    let mut in_np = false;
    for (i, word) in w.iter().enumerate() {
        let rest = &w[i + 1..];
        let s = base_verb(word.as_str());
        if matches!(s, "and" | "then") {
            in_np = false;
            continue;
        }
        if is_determiner(s) {
            in_np = true;
            continue;
        }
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
        if !in_np && PLUG_WORDS.contains(&s) {
            return Some((Intent::Plug, s.into()));
        }
        if !in_np && ON_WORDS.contains(&s) {
            return Some((Intent::On, s.into()));
        }
        if !in_np && OFF_WORDS.contains(&s) {
            return Some((Intent::Off, s.into()));
        }
        if !in_np && ADJUST_WORDS.contains(&s) {
            return Some((Intent::Adjust, s.into()));
        }
        if !in_np && PAIR_WORDS.contains(&s) {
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
    let mut push = |p: Predicate, primary: bool| {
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
                push(Predicate::On, true);
            } else if f(Fluent::Power) {
                push(Predicate::Plugged, true);
            }
            if f(Fluent::Water) {
                push(Predicate::WaterOn, false);
            }
            if f(Fluent::Burner) {
                push(Predicate::Lit, false);
            }
        }
        Intent::Off => {
            if f(Fluent::OnOff) {
                push(Predicate::Off, true);
            }
            if f(Fluent::Water) {
                push(Predicate::WaterOff, false);
            }
            if f(Fluent::Burner) {
                push(Predicate::Unlit, false);
            }
        }
        Intent::Open => {
            if f(Fluent::Door) {
                push(Predicate::Open, true);
            }
            if f(Fluent::Water) {
                push(Predicate::WaterOn, false);
            }
            if f(Fluent::Drain) {
                push(Predicate::DrainOpen, false);
            }
        }
        Intent::Close => {
            if f(Fluent::Door) {
                push(Predicate::Closed, true);
            }
            if f(Fluent::Drain) {
                push(Predicate::DrainClosed, false);
            }
            if f(Fluent::Water) {
                push(Predicate::WaterOff, false);
            }
        }
        Intent::Fill => {
            if f(Fluent::Water) {
                push(Predicate::WaterOn, true);
            }
        }
        Intent::Adjust => {
            if f(Fluent::Burner) {
                push(Predicate::Lit, true);
            }
            if f(Fluent::Setting) {
                push(Predicate::Adjusted, true);
            }
        }
        Intent::Plug => {
            if f(Fluent::Power) {
                push(Predicate::Plugged, true);
            }
        }
        Intent::Pair => {}
    }
    v
}

/// Where the clause's words name a node: the longest window `[start, end)`
/// that spells its label, canonical label or a synonym (numbered or plural),
/// the last one when several do; with whether the plural form matched.
/// Node ids are not spellings: renaming them changes nothing.
fn mention_span(inp: &GoalInput<'_>, w: &[String], node: usize) -> Option<(usize, usize, bool)> {
    let nd = &inp.graph.nodes[node];
    let label = normalize(&nd.label);
    let mut spellings = vec![
        label
            .trim_end_matches(|c: char| c.is_ascii_digit() || c == '_')
            .to_string(),
        label.clone(),
    ];
    if let Some(c) = &inp.cats[node].canonical {
        spellings.extend(inp.table.spellings(c));
    }
    spellings.retain(|s| !s.is_empty());
    let mut best: Option<(usize, usize, bool)> = None;
    for n in (1..=3usize).rev() {
        for (start, win) in w.windows(n).enumerate() {
            let p = win.join("_");
            let plural = singular_forms(&p).iter().any(|s| spellings.contains(s));
            if spellings.contains(&p) || plural {
                let plural = plural && !spellings.contains(&p);
                if best.is_none_or(|b| b.1 - b.0 == n) {
                    best = Some((start, start + n, plural));
                }
            }
        }
        if best.is_some() {
            break;
        }
    }
    best
}

fn singular_forms(p: &str) -> Vec<String> {
    let mut v = Vec::new();
    if let Some(s) = p.strip_suffix("ies") {
        v.push(format!("{s}y"));
    }
    if let Some(s) = p.strip_suffix("es") {
        v.push(s.to_string());
    }
    if let Some(s) = p.strip_suffix('s') {
        v.push(s.to_string());
    }
    v
}

/// How a clause's connective orders it against the clause it qualifies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Tie {
    /// The written order: no connective, or one that keeps it ("then",
    /// "next", "after that").
    Written,
    /// "after X", "once X": X is done before the clause it qualifies.
    After,
    /// "before X": X is done after the clause it qualifies.
    Before,
    /// "before that", "but first": done before the clause written just
    /// before it.
    BeforePrevious,
}

/// One clause as written, with its connective.
struct Piece {
    /// The clause without its connective.
    text: String,
    /// How the connective orders it.
    tie: Tie,
    /// The connective's words ("after", "before that").
    connective: String,
    /// Whether it begins a part of the sentence (the instruction's start,
    /// after punctuation, "and" or "then") rather than being split off
    /// inside one ("turn on the stove after opening the window").
    leads: bool,
}

/// Gerunds of the verbs the compiler reads ("after opening the fridge"),
/// with their base forms.
const GERUNDS: &[(&str, &str)] = &[
    ("opening", "open"),
    ("closing", "close"),
    ("shutting", "shut"),
    ("turning", "turn"),
    ("switching", "switch"),
    ("powering", "power"),
    ("filling", "fill"),
    ("draining", "drain"),
    ("emptying", "empty"),
    ("plugging", "plug"),
    ("connecting", "connect"),
    ("charging", "charge"),
    ("putting", "put"),
    ("placing", "place"),
    ("covering", "cover"),
    ("inserting", "insert"),
    ("lighting", "light"),
    ("starting", "start"),
    ("stopping", "stop"),
    ("setting", "set"),
    ("adjusting", "adjust"),
    ("running", "run"),
    ("boiling", "boil"),
    ("heating", "heat"),
    ("unlocking", "unlock"),
    ("activating", "activate"),
    ("taking", "take"),
    ("picking", "pick"),
    ("grabbing", "grab"),
    ("bringing", "bring"),
    ("moving", "move"),
    ("pouring", "pour"),
    ("removing", "remove"),
];

/// A verb's base form: a known gerund's base, else the word itself.
fn base_verb(w: &str) -> &str {
    GERUNDS.iter().find(|(g, _)| *g == w).map_or(w, |(_, b)| b)
}

/// Whether `w` (lowercase) reads as a verb the compiler knows, or one of
/// the manipulations it has no action for: what may follow "after",
/// "before" or "once" for them to start a clause.
fn starts_clause(w: &str) -> bool {
    let b = base_verb(w);
    matches!(b, "turn" | "switch" | "power" | "shut" | "drain" | "let")
        || UNSUPPORTED_VERBS.contains(&b)
        || intent_from_words(&[b.to_string()]).is_some()
}

/// Splits an instruction into clauses at "and", "then", commas and
/// semicolons, and before an "after", "before" or "once" that leads a
/// clause inside a sentence ("turn on the stove after opening the window").
fn split_pieces(instruction: &str) -> Vec<Piece> {
    let lower = instruction.to_lowercase();
    let mut raw: Vec<(Vec<&str>, bool)> = Vec::new();
    for part in lower.split([';', ',', '.', ':']) {
        let ws: Vec<&str> = part.split_whitespace().collect();
        let mut cur: Vec<&str> = Vec::new();
        let mut leads = true;
        for (i, &w) in ws.iter().enumerate() {
            if w == "and" || w == "then" {
                if !cur.is_empty() {
                    raw.push((std::mem::take(&mut cur), leads));
                }
                leads = true;
                continue;
            }
            let verb_next = ws[i + 1..]
                .iter()
                .find(|x| !matches!(**x, "you" | "we" | "i"))
                .is_some_and(|x| starts_clause(x));
            if matches!(w, "after" | "before" | "once") && !cur.is_empty() && verb_next {
                raw.push((std::mem::take(&mut cur), leads));
                leads = false;
            }
            cur.push(w);
        }
        if !cur.is_empty() {
            raw.push((cur, leads));
        }
    }
    // A connective alone ("before that, open the drawer"; "first, ...")
    // belongs to the clause after it.
    let mut merged: Vec<(Vec<&str>, bool)> = Vec::new();
    let mut carry: Option<(Vec<&str>, bool)> = None;
    for (ws, leads) in raw {
        let (mut ws, leads) = match carry.take() {
            Some((mut c, l)) => {
                c.extend(ws);
                (c, l)
            }
            None => (ws, leads),
        };
        let only_connective = ws.iter().all(|w| {
            matches!(
                *w,
                "first"
                    | "but"
                    | "before"
                    | "after"
                    | "once"
                    | "that"
                    | "this"
                    | "next"
                    | "finally"
            )
        });
        if only_connective {
            carry = Some((std::mem::take(&mut ws), leads));
        } else {
            merged.push((ws, leads));
        }
    }
    merged.extend(carry);
    merged
        .into_iter()
        .enumerate()
        .map(|(k, (ws, leads))| {
            let second = ws.get(1).copied().unwrap_or("");
            let demonstrative = matches!(second, "that" | "this" | "which");
            let (tie, skip) = match ws[0] {
                "after" | "once" if demonstrative => (Tie::Written, 0),
                "after" | "once" if ws.len() > 1 => (Tie::After, 1),
                "before" if demonstrative => (Tie::BeforePrevious, 2),
                "before" if ws.len() > 1 => (Tie::Before, 1),
                "first" if k > 0 => (Tie::BeforePrevious, 1),
                "but" if second == "first" && k > 0 => (Tie::BeforePrevious, 2),
                _ => (Tie::Written, 0),
            };
            // A connective with no clause after it orders nothing.
            let (tie, skip) = if skip >= ws.len() {
                (Tie::Written, 0)
            } else {
                (tie, skip)
            };
            let mut skip = skip;
            // "before you turn on the stove": the clause is the verb's.
            if skip > 0 && ws.len() > skip + 1 && matches!(ws[skip], "you" | "we" | "i") {
                skip += 1;
            }
            Piece {
                text: ws[skip..].join(" "),
                tie,
                connective: ws[..skip]
                    .iter()
                    .filter(|w| !matches!(**w, "you" | "we" | "i"))
                    .copied()
                    .collect::<Vec<_>>()
                    .join(" "),
                leads,
            }
        })
        .collect()
}

/// The clauses in the order the instruction performs them, with a note
/// for each connective that orders one ("after X, Y", "Y after X",
/// "before Y, X", "once X, Y", "Y; before that, X", "Y, but first X").
/// An "after"/"once"/"before" clause that leads its sentence part
/// qualifies the clause after it, else the one before it.
fn split_clauses(instruction: &str) -> (Vec<String>, Vec<String>) {
    let pieces = split_pieces(instruction);
    let n = pieces.len();
    let mut order: Vec<usize> = (0..n).collect();
    let mut notes = Vec::new();
    for (i, p) in pieces.iter().enumerate() {
        let main = match p.tie {
            Tie::Written => continue,
            Tie::BeforePrevious => i.checked_sub(1),
            Tie::After | Tie::Before => {
                if p.leads && i + 1 < n && pieces[i + 1].tie == Tie::Written {
                    Some(i + 1)
                } else if i > 0 {
                    Some(i - 1)
                } else if i + 1 < n {
                    Some(i + 1)
                } else {
                    None
                }
            }
        };
        let Some(m) = main else { continue };
        let first = p.tie != Tie::Before;
        let at = |order: &[usize], x: usize| order.iter().position(|&y| y == x).unwrap_or(0);
        let (ps, pm) = (at(&order, i), at(&order, m));
        let moved = if first { ps > pm } else { ps < pm };
        if moved {
            order.remove(ps);
            let pm = at(&order, m);
            order.insert(if first { pm } else { pm + 1 }, i);
        }
        let (a, b) = if first { (i, m) } else { (m, i) };
        notes.push(format!(
            "clause order by '{}': '{}' before '{}' ({})",
            p.connective,
            pieces[a].text,
            pieces[b].text,
            if moved {
                "not the written order"
            } else {
                "as written"
            }
        ));
    }
    (
        order.into_iter().map(|i| pieces[i].text.clone()).collect(),
        notes,
    )
}

/// One noun phrase of a clause with the nodes its head noun spells.
struct Np {
    phrase: Phrase,
    nodes: Vec<usize>,
}

/// The clause's noun phrases, in order of their head nouns.
fn noun_phrases(inp: &GoalInput<'_>, cw: &[String]) -> Vec<Np> {
    let mut by_end: std::collections::BTreeMap<usize, (usize, bool, Vec<usize>)> =
        std::collections::BTreeMap::new();
    for node in 0..inp.graph.nodes.len() {
        if let Some((s, e, pl)) = mention_span(inp, cw, node) {
            // The shortest spelling is the head; words before it in a
            // longer label ("red" of "red kettle") are modifiers.
            let g = by_end.entry(e).or_insert((s, false, Vec::new()));
            g.0 = g.0.max(s);
            g.1 |= pl;
            g.2.push(node);
        }
    }
    by_end
        .into_iter()
        .map(|(e, (s, pl, nodes))| Np {
            phrase: refer::parse(cw, s, e, pl),
            nodes,
        })
        .collect()
}

/// Resolves a phrase among `cands`, its relation's reference first.
fn resolve_np(
    scene: &Scene<'_>,
    nps: &[Np],
    np: &Np,
    cands: &[usize],
    adjunct: Option<usize>,
) -> Result<(Vec<usize>, Vec<String>), refer::ReferError> {
    let mut phrase = np.phrase.clone();
    let reference = match phrase.relation {
        Some((_, (rs, re))) => nps
            .iter()
            .rev()
            .find(|o| o.phrase.head.1 > rs && o.phrase.head.1 <= re)
            .map(|o| resolve_np(scene, nps, o, &o.nodes, None))
            .transpose()?,
        None => match adjunct {
            // "the nightstand drawer": the drawer of the nightstand.
            Some(k) => {
                phrase.relation = Some((Prep::Of, nps[k].phrase.head));
                // "both wardrobe doors": the quantifier is the head's.
                let mut adj = Np {
                    phrase: nps[k].phrase.clone(),
                    nodes: nps[k].nodes.clone(),
                };
                adj.phrase.quantifier = None;
                adj.phrase.plural = false;
                Some(resolve_np(scene, nps, &adj, &adj.nodes, None)?)
            }
            None => None,
        },
    };
    if reference.is_none() {
        phrase.relation = None;
    }
    let (set, mut evidence) =
        scene.resolve(&phrase, cands, reference.as_ref().map(|r| r.0.as_slice()))?;
    if let Some((_, rev)) = reference {
        evidence.extend(rev.into_iter().map(|e| format!("(reference) {e}")));
    }
    Ok((set, evidence))
}

/// The atoms, groundings and words of one clause.
struct ClauseGoal {
    atoms: Vec<GoalAtom>,
    groundings: Vec<Grounding>,
    picked: Vec<usize>,
    words: String,
}

fn primary_atom(inp: &GoalInput<'_>, intent: Intent, node: usize) -> Option<GoalAtom> {
    let opts = atoms_for(inp, intent, node);
    opts.iter()
        .find(|x| x.1)
        .or(opts.first())
        .map(|x| x.0.clone())
}

fn ids(inp: &GoalInput<'_>, v: &[usize]) -> Vec<String> {
    v.iter().map(|&i| inp.graph.nodes[i].id.clone()).collect()
}

#[allow(clippy::too_many_arguments)]
fn ground_clause(
    inp: &GoalInput<'_>,
    scene: &Scene<'_>,
    instruction: &str,
    clause: &str,
    intent: Intent,
    verb: &str,
    prev: Option<&ClauseGoal>,
) -> Result<ClauseGoal, GoalError> {
    let mut out = ground_targets(inp, scene, instruction, clause, intent, verb, prev)?;
    if intent == Intent::Fill && !out.atoms.iter().any(|a| a.predicate == "drain-closed") {
        // "Fill the tub" where the tub is the outlet: its own drain closed.
        let outlets = out.picked.clone();
        let mut notes = Vec::new();
        for o in outlets {
            let found =
                fill_drains(inp, scene, o, &[]).map_err(|reason| GoalError::UngroundedClause {
                    instruction: instruction.to_string(),
                    clause: clause.to_string(),
                    intent: intent.as_str().into(),
                    reason,
                })?;
            if found.is_empty() && !has(inp, o, Fluent::Drain) {
                if let Some(by) = drain_edges_into(inp, o).first() {
                    // The edges phase left the stopper's edge out: it would
                    // read as running the water the handle runs.
                    return Err(GoalError::UngroundedClause {
                        instruction: instruction.to_string(),
                        clause: clause.to_string(),
                        intent: intent.as_str().into(),
                        reason: format!(
                            "{}'s drain is worked by {by}, but {} also runs its water, and one node cannot tell the drain's trigger from the water's: never pressed to fill; write the drain as its own node (stopper → drain, drain part_of {})",
                            inp.graph.nodes[o].id, inp.graph.nodes[o].id, inp.graph.nodes[o].id
                        ),
                    });
                }
            }
            for (d, why) in found {
                let a = GoalAtom {
                    predicate: Predicate::DrainClosed,
                    args: vec![d],
                    level: None,
                };
                if !out.atoms.contains(&a) {
                    out.atoms.push(a);
                    out.picked.push(d);
                    notes.push(format!("drain: {why}"));
                }
            }
        }
        if let Some(g) = out.groundings.last_mut() {
            g.evidence.extend(notes);
        }
    }
    if intent != Intent::Pair {
        let notes = task_semantics(inp, intent, verb, &words(clause), &mut out);
        if !notes.is_empty() {
            out.words.push_str(&format!(" ({})", notes.join("; ")));
            if let Some(g) = out.groundings.last_mut() {
                g.evidence.extend(notes);
            }
        }
    }
    Ok(out)
}

/// Devices that words imply when no phrase names a node (reviewed list):
/// the words, then the canonical labels to look for, in order of preference.
const IMPLIED: &[(&[&str], &[&str])] = &[
    (&["boil", "boiled", "boiling"], &["kettle", "burner"]),
    (&["coffee", "espresso"], &["coffee_machine"]),
    (&["laundry", "clothes"], &["washing_machine"]),
    (&["dishes"], &["dishwasher"]),
    (&["toast", "bread"], &["toaster"]),
];

/// The targets the clause's words imply when no phrase names a node the
/// clause can act on ("make coffee": the coffee machine; "boil water": the
/// kettle, else a burner), resolved as a singular phrase (two kettles are
/// ambiguous). `None` when the words imply nothing the graph has.
fn implied_targets(
    inp: &GoalInput<'_>,
    scene: &Scene<'_>,
    instruction: &str,
    clause: &str,
    intent: Intent,
    cw: &[String],
) -> Result<Option<Filled>, GoalError> {
    for (trigger, canon) in IMPLIED {
        let Some(w) = cw.iter().find(|x| trigger.contains(&x.as_str())) else {
            continue;
        };
        for c in *canon {
            let nodes: Vec<usize> = (0..inp.graph.nodes.len())
                .filter(|&n| {
                    inp.cats[n].canonical.as_deref() == Some(*c)
                        || inp.cats[n].categories.iter().any(|x| x == c)
                })
                .collect();
            let mut cands: Vec<usize> = nodes
                .iter()
                .copied()
                .filter(|&n| primary_atom(inp, intent, n).is_some())
                .collect();
            if cands.is_empty() {
                cands = (0..inp.graph.nodes.len())
                    .filter(|&n| {
                        scene.whole_of(n).is_some_and(|x| nodes.contains(&x))
                            && primary_atom(inp, intent, n).is_some()
                    })
                    .collect();
            }
            if cands.is_empty() {
                continue;
            }
            let phrase = Phrase {
                text: format!("(a {}, implied by '{w}')", c.replace('_', " ")),
                head: (0, 0),
                plural: false,
                quantifier: None,
                sides: Vec::new(),
                ordinal: None,
                attributes: Vec::new(),
                relation: None,
            };
            let (set, mut evidence) =
                scene
                    .resolve(&phrase, &cands, None)
                    .map_err(|error| GoalError::Refer {
                        instruction: instruction.to_string(),
                        clause: clause.to_string(),
                        error: Box::new(error),
                    })?;
            evidence.insert(
                0,
                format!(
                    "no phrase names a node; '{w}' implies a {}: {}",
                    c.replace('_', " "),
                    ids(inp, &nodes).join(", ")
                ),
            );
            let atoms: Vec<GoalAtom> = set
                .iter()
                .filter_map(|&n| primary_atom(inp, intent, n))
                .collect();
            let g = Grounding {
                clause: clause.to_string(),
                phrase: phrase.text.clone(),
                intent: intent.as_str().into(),
                plural: false,
                candidates: ids(inp, &cands),
                picked: ids(inp, &set),
                evidence,
            };
            return Ok(Some((set, atoms, g)));
        }
    }
    Ok(None)
}

/// Words that carry no noun: determiners, particles, prepositions.
fn is_function_word(w: &str) -> bool {
    matches!(
        w,
        "the"
            | "a"
            | "an"
            | "some"
            | "please"
            | "on"
            | "off"
            | "up"
            | "down"
            | "out"
            | "in"
            | "of"
            | "to"
            | "with"
            | "using"
            | "for"
            | "it"
            | "them"
            | "and"
            | "then"
            | "first"
            | "my"
            | "this"
            | "that"
    )
}

/// The clause's object words after its verb, quoted ("the oven"), for an
/// error; `it` when there are none.
fn phrase_words(cw: &[String], verb_at: Option<usize>) -> String {
    let from = verb_at.map_or(0, |k| k + 1);
    let mut v: Vec<&str> = cw
        .iter()
        .skip(from)
        .map(String::as_str)
        .skip_while(|w| matches!(*w, "on" | "off" | "up" | "down" | "out" | "please"))
        .take_while(|w| !matches!(*w, "with" | "using" | "for" | "so" | "until" | "because"))
        .collect();
    while v
        .last()
        .is_some_and(|w| matches!(*w, "on" | "off" | "up" | "down" | "out"))
    {
        v.pop();
    }
    if v.is_empty() || v.iter().all(|w| is_function_word(w)) {
        "it".into()
    } else {
        format!("{:?}", v.join(" "))
    }
}

/// Edit distance of two words (for the nearest labels of an error).
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

/// Up to three labels of the graph nearest to the clause's content words
/// (edit distance over label words, relative to length), the nodes in
/// `pool` (those the intent can act on) first: `label (id, ...)`.
fn nearest_labels(inp: &GoalInput<'_>, cw: &[String], pool: &[usize]) -> Vec<String> {
    let content: Vec<&str> = cw
        .iter()
        .map(String::as_str)
        .filter(|w| !is_function_word(w) && w.len() > 1)
        .collect();
    let score = |n: usize| -> f64 {
        let label = normalize(&inp.graph.nodes[n].label);
        label
            .split('_')
            .filter(|l| !l.is_empty())
            .flat_map(|l| {
                content.iter().map(move |w| {
                    edit_distance(w, l) as f64 / w.chars().count().max(l.chars().count()) as f64
                })
            })
            .fold(1.0, f64::min)
    };
    let mut order: Vec<(bool, f64, usize)> = (0..inp.graph.nodes.len())
        .map(|n| (!pool.contains(&n), score(n), n))
        .collect();
    order.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut out: Vec<(String, Vec<String>)> = Vec::new();
    for (_, _, n) in order {
        let nd = &inp.graph.nodes[n];
        if let Some((_, v)) = out.iter_mut().find(|(l, _)| *l == nd.label) {
            v.push(nd.id.clone());
        } else if out.len() < 3 {
            out.push((nd.label.clone(), vec![nd.id.clone()]));
        }
    }
    out.into_iter()
        .map(|(l, v)| format!("{l} ({})", v.join(", ")))
        .collect()
}

/// The error of a clause that names no node it can act on.
fn names_nothing(
    inp: &GoalInput<'_>,
    instruction: &str,
    clause: &str,
    intent: Intent,
    cw: &[String],
    verb_at: Option<usize>,
    inert: &[(String, Vec<usize>)],
) -> GoalError {
    let acting: Vec<usize> = (0..inp.graph.nodes.len())
        .filter(|&n| !atoms_for(inp, intent, n).is_empty())
        .collect();
    let reason = match inert.first() {
        Some((p, nodes)) => format!(
            "{p:?} names {}, but no edge lets the robot {} it",
            ids(inp, nodes).join(", "),
            intent.as_str()
        ),
        None => format!("{} names no node of the graph", phrase_words(cw, verb_at)),
    };
    GoalError::NamesNothing {
        instruction: instruction.to_string(),
        clause: clause.to_string(),
        reason,
        nearest: nearest_labels(inp, cw, &acting).into_boxed_slice(),
    }
}

/// The nodes a fill picks, its atoms and its grounding.
type Filled = (Vec<usize>, Vec<GoalAtom>, Grounding);

/// "Fill the sink": the basin the clause names (resolved as a phrase), the
/// water outlets that flow into it (edges, part_of, or inferred from boxes:
/// above and close to it) turned on, and its drains closed. `None` when the
/// clause names no basin that an outlet feeds.
fn fill_basin(
    inp: &GoalInput<'_>,
    scene: &Scene<'_>,
    instruction: &str,
    clause: &str,
    nps: &[Np],
) -> Result<Option<Filled>, GoalError> {
    let outlets: Vec<usize> = (0..inp.graph.nodes.len())
        .filter(|&n| has(inp, n, Fluent::Water))
        .collect();
    for np in nps {
        let basins: Vec<usize> = np
            .nodes
            .iter()
            .copied()
            .filter(|&n| !has(inp, n, Fluent::Water) || has(inp, n, Fluent::Drain))
            .collect();
        if basins.is_empty() {
            continue;
        }
        let (set, mut evidence) =
            scene
                .resolve(&np.phrase, &basins, None)
                .map_err(|error| GoalError::Refer {
                    instruction: instruction.to_string(),
                    clause: clause.to_string(),
                    error: Box::new(error),
                })?;
        let mut picked = Vec::new();
        let mut atoms = Vec::new();
        for &b in &set {
            for &o in &outlets {
                let why = if o == b {
                    Some(format!(
                        "{} is itself a water outlet",
                        inp.graph.nodes[b].id
                    ))
                } else {
                    scene.feeds(o, b)
                };
                if let Some(why) = why {
                    evidence.push(format!("water: {why}"));
                    picked.push(o);
                    atoms.push(GoalAtom {
                        predicate: Predicate::WaterOn,
                        args: vec![o],
                        level: None,
                    });
                }
            }
            if !atoms.iter().any(|a| a.predicate == "water-on") && outlets.len() == 1 {
                // No edge, part_of or box says which outlet feeds the basin,
                // but the graph has only one: recorded, never a first of many.
                let o = outlets[0];
                evidence.push(format!(
                    "water: {} is the only water outlet of the graph (no edge, part_of or box says it flows into {})",
                    inp.graph.nodes[o].id, inp.graph.nodes[b].id
                ));
                picked.push(o);
                atoms.push(GoalAtom {
                    predicate: Predicate::WaterOn,
                    args: vec![o],
                    level: None,
                });
            }
            if !atoms.iter().any(|a| a.predicate == "water-on") && outlets.len() > 1 {
                return Err(GoalError::Refer {
                    instruction: instruction.to_string(),
                    clause: clause.to_string(),
                    error: Box::new(refer::ReferError::Ambiguous {
                        phrase: format!("the water that flows into {}", inp.graph.nodes[b].id),
                        candidates: ids(inp, &outlets),
                        distinguish: "no edge, part_of or box says which flows into it: add an edge from the outlet to the basin, part_of, or boxes".into(),
                    }),
                });
            }
            let fed: Vec<usize> = picked.clone();
            for (d, why) in
                fill_drains(inp, scene, b, &fed).map_err(|reason| GoalError::UngroundedClause {
                    instruction: instruction.to_string(),
                    clause: clause.to_string(),
                    intent: Intent::Fill.as_str().into(),
                    reason,
                })?
            {
                evidence.push(format!("drain: {why}"));
                picked.push(d);
                atoms.push(GoalAtom {
                    predicate: Predicate::DrainClosed,
                    args: vec![d],
                    level: None,
                });
            }
        }
        if !atoms.iter().any(|a| a.predicate == "water-on") {
            continue;
        }
        let g = Grounding {
            clause: clause.to_string(),
            phrase: np.phrase.text.clone(),
            intent: Intent::Fill.as_str().into(),
            plural: np.phrase.plural,
            candidates: ids(inp, &basins),
            picked: ids(inp, &picked),
            evidence,
        };
        return Ok(Some((picked, atoms, g)));
    }
    Ok(None)
}

/// Why a basin is its own drain: the edges that close it (a stopper's or a
/// drain button's activate edge into the basin itself, as the edges phase
/// reads it).
fn own_drain(inp: &GoalInput<'_>, basin: usize) -> String {
    let id = &inp.graph.nodes[basin].id;
    let by = drain_edges_into(inp, basin);
    format!(
        "{id}'s own drain, closed by {}",
        if by.is_empty() {
            "its drain edge".to_string()
        } else {
            by.join(", ")
        }
    )
}

/// The activate edges from a drain's trigger (a stopper, drain button or
/// plug) into `basin`, as `trigger (edge id)`.
fn drain_edges_into(inp: &GoalInput<'_>, basin: usize) -> Vec<String> {
    let id = &inp.graph.nodes[basin].id;
    inp.graph
        .edges
        .iter()
        .filter(|e| {
            e.functional == Some(momagraph_graph::FunctionalRelation::Activate)
                && &e.object2.id == id
                && inp.index.get(e.object1.id.as_str()).is_some_and(|&t| {
                    inp.cats[t]
                        .categories
                        .iter()
                        .any(|c| c == "drain" || c == "plug")
                })
        })
        .map(|e| format!("{} (edge {})", e.object1.id, e.relation_id))
        .collect()
}

/// The drains to close to fill `basin`, fed by `outlets`: those of the
/// basin (part_of, an edge, a box inside it) or of an outlet; else the only
/// drain of the graph (recorded); none when the graph has no drain. Several
/// drains none of which is known to be the basin's: an error, never all.
fn fill_drains(
    inp: &GoalInput<'_>,
    scene: &Scene<'_>,
    basin: usize,
    outlets: &[usize],
) -> Result<Vec<(usize, String)>, String> {
    let drains: Vec<usize> = (0..inp.graph.nodes.len())
        .filter(|&d| has(inp, d, Fluent::Drain))
        .collect();
    let mut out = Vec::new();
    for &d in &drains {
        if d == basin {
            out.push((d, own_drain(inp, d)));
            continue;
        }
        let why = std::iter::once(basin)
            .chain(outlets.iter().copied())
            .find_map(|x| scene.drains(d, x));
        if let Some(why) = why {
            out.push((d, why));
        }
    }
    if out.is_empty() {
        match drains.as_slice() {
            [] => {}
            [d] => out.push((
                *d,
                format!(
                    "{} is the only drain of the graph (no edge, part_of or box says it drains {})",
                    inp.graph.nodes[*d].id, inp.graph.nodes[basin].id
                ),
            )),
            _ => {
                return Err(format!(
                    "the graph has drains {} and none is known to drain {} (no edge, part_of or box): say which, or add part_of",
                    ids(inp, &drains).join(", "),
                    inp.graph.nodes[basin].id
                ));
            }
        }
    }
    Ok(out)
}

/// "Boil water", whatever the graph's edges allow: a kettle on its base
/// (a pair_with edge to a `base`) with the base plugged in when it is
/// powered; a pot on the burner that is lit (its pair_with edge). Filling
/// needs no atom: a pair_with edge into the kettle (the pitcher's water) is
/// a precondition of switching it on (`needs-paired`); the notes say which,
/// or that no edge fills it.
fn boil(inp: &GoalInput<'_>, out: &mut ClauseGoal) -> Vec<String> {
    let cat = |n: usize, c: &str| inp.cats[n].categories.iter().any(|x| x == c);
    let atom = |p: Predicate, args: Vec<usize>| GoalAtom {
        predicate: p,
        args,
        level: None,
    };
    let id = |n: usize| inp.graph.nodes[n].id.clone();
    let mut notes = Vec::new();
    let mut also: Vec<usize> = Vec::new();
    for n in out.picked.clone() {
        if cat(n, "kettle") {
            for &(k, b) in inp.pairs.iter().filter(|p| p.0 == n && cat(p.1, "base")) {
                let a = atom(Predicate::Paired, vec![k, b]);
                if !out.atoms.contains(&a) {
                    out.atoms.push(a);
                    also.push(b);
                    notes.push(format!("boil: {} on its base {}", id(k), id(b)));
                }
                let p = atom(Predicate::Plugged, vec![b]);
                if has(inp, b, Fluent::Power) && !out.atoms.contains(&p) {
                    out.atoms.push(p);
                    notes.push(format!("boil: the base {} plugged in", id(b)));
                }
            }
            let sources: Vec<usize> = inp.pairs.iter().filter(|p| p.1 == n).map(|p| p.0).collect();
            also.extend(&sources);
            let fill: Vec<String> = sources.iter().map(|&x| id(x)).collect();
            notes.push(if fill.is_empty() {
                format!(
                    "boil: no pair_with edge fills {}: the plan does not fill it",
                    id(n)
                )
            } else {
                format!(
                    "boil: {} filled from {} first (a precondition of switching it on)",
                    id(n),
                    fill.join(", ")
                )
            });
        }
        if cat(n, "burner") {
            for &(pot, b) in inp.pairs.iter().filter(|p| p.1 == n) {
                let a = atom(Predicate::Paired, vec![pot, b]);
                if !out.atoms.contains(&a) {
                    out.atoms.insert(0, a);
                    also.push(pot);
                    notes.push(format!(
                        "boil: {} on the burner {} before it is lit",
                        id(pot),
                        id(b)
                    ));
                }
            }
        }
    }
    // The nodes boiling acts on besides the one picked: picked too.
    for x in also {
        if !out.picked.contains(&x) {
            out.picked.push(x);
            if let Some(g) = out.groundings.last_mut() {
                g.picked.push(id(x));
            }
        }
    }
    notes
}

/// Levels a clause can name without "to": "a warm shower", "on high".
const LEVEL_WORDS: &[&str] = &[
    "high", "low", "medium", "max", "maximum", "min", "minimum", "warm", "hot", "cold", "cool",
    "eco",
];

/// The setting level a clause names: "to 22 degrees" (`22c`), "to high",
/// "on the cotton 40 program" (`cotton_40`), "a warm shower" (`warm`).
fn clause_level(cw: &[String]) -> Option<String> {
    for (i, w) in cw.iter().enumerate() {
        if w == "to" {
            let next = cw.get(i + 1).map(String::as_str);
            let next = if next == Some("the") {
                cw.get(i + 2).map(String::as_str)
            } else {
                next
            };
            if let Some(n) = next {
                if n.chars().all(|c| c.is_ascii_digit()) && !n.is_empty() {
                    let unit = cw.get(i + 2).map(String::as_str);
                    let c = matches!(unit, Some("degrees" | "degree" | "c" | "celsius"));
                    return Some(if c { format!("{n}c") } else { n.to_string() });
                }
                if LEVEL_WORDS.contains(&n) {
                    return Some(n.to_string());
                }
            }
        }
        if matches!(
            w.as_str(),
            "program" | "programme" | "mode" | "cycle" | "setting"
        ) {
            let start = cw[..i].iter().rposition(|x| x == "the" || x == "a")?;
            if start + 1 < i {
                return Some(cw[start + 1..i].join("_"));
            }
        }
    }
    cw.iter()
        .find(|w| LEVEL_WORDS.contains(&w.as_str()))
        .cloned()
}

/// What a task needs beyond one edge, per picked node: the level the clause
/// names; a closed door for a device that runs (washing machine, oven);
/// "power on" plugs in too; "charge"/"plug in" plugs in what powers the
/// device when that needs power itself (the charger into the wall).
fn task_semantics(
    inp: &GoalInput<'_>,
    intent: Intent,
    verb: &str,
    cw: &[String],
    out: &mut ClauseGoal,
) -> Vec<String> {
    let mut notes = Vec::new();
    let level = clause_level(cw);
    let atom = |p: Predicate, n: usize, level: Option<String>| GoalAtom {
        predicate: p,
        args: vec![n],
        level,
    };
    let picked = out.picked.clone();
    for &n in &picked {
        let id = &inp.graph.nodes[n].id;
        if let Some(l) = &level {
            if has(inp, n, Fluent::Setting) {
                out.atoms
                    .retain(|a| !(a.predicate == "adjusted" && a.args == [n]));
                let a = atom(Predicate::Setting, n, Some(level_key(l)));
                if !out.atoms.contains(&a) {
                    out.atoms.push(a);
                    notes.push(format!("level '{l}' named: {id} set to it"));
                }
            }
        }
        if intent == Intent::On && has(inp, n, Fluent::Door) && has(inp, n, Fluent::OnOff) {
            let a = atom(Predicate::Closed, n, None);
            if !out.atoms.contains(&a) {
                out.atoms.insert(0, a);
                notes.push(format!("{id} runs with its door closed"));
            }
        }
        if intent == Intent::On && verb.contains("'power") && has(inp, n, Fluent::Power) {
            let a = atom(Predicate::Plugged, n, None);
            if !out.atoms.contains(&a) {
                out.atoms.push(a);
                notes.push(format!("'power on': {id} plugged in"));
            }
        }
    }
    if intent == Intent::On
        && cw
            .iter()
            .any(|w| matches!(w.as_str(), "boil" | "boiled" | "boiling"))
    {
        notes.extend(boil(inp, out));
    }
    if intent == Intent::Plug {
        // Follow power_by back: what powers a plugged node and needs power.
        let mut i = 0;
        while i < out.atoms.len() {
            let a = out.atoms[i].clone();
            i += 1;
            if a.predicate != "plugged" {
                continue;
            }
            let dev = &inp.graph.nodes[a.args[0]].id;
            for e in &inp.graph.edges {
                if e.functional != Some(momagraph_graph::FunctionalRelation::PowerBy)
                    || &e.object2.id != dev
                {
                    continue;
                }
                let Some(&p) = inp.index.get(e.object1.id.as_str()) else {
                    continue;
                };
                let b = atom(Predicate::Plugged, p, None);
                if has(inp, p, Fluent::Power) && !out.atoms.contains(&b) {
                    notes.push(format!(
                        "{dev} is powered by {} (edge {}), which needs power itself: plugged in too",
                        e.object1.id, e.relation_id
                    ));
                    out.atoms.push(b);
                }
            }
        }
    }
    notes
}

#[allow(clippy::too_many_arguments)]
fn ground_targets(
    inp: &GoalInput<'_>,
    scene: &Scene<'_>,
    instruction: &str,
    clause: &str,
    intent: Intent,
    verb: &str,
    prev: Option<&ClauseGoal>,
) -> Result<ClauseGoal, GoalError> {
    let cw = words(clause);
    let mut out = ClauseGoal {
        atoms: Vec::new(),
        groundings: Vec::new(),
        picked: Vec::new(),
        words: String::new(),
    };
    let ungrounded = |reason: String| GoalError::UngroundedClause {
        instruction: instruction.to_string(),
        clause: clause.to_string(),
        intent: intent.as_str().into(),
        reason,
    };
    // The verb's own word is no noun ("switch on the lamp", "light the burner").
    let verb_at = verb
        .split('\'')
        .nth(1)
        .unwrap_or("")
        .split_whitespace()
        .next()
        .and_then(|v| cw.iter().position(|x| x == v));
    if intent == Intent::Pair {
        if inp.pairs.is_empty() {
            return Err(ungrounded(missing(intent).into()));
        }
        let chosen: Vec<(usize, usize)> = inp
            .pairs
            .iter()
            .copied()
            .filter(|&(a, b)| {
                mention_span(inp, &cw, a).is_some() || mention_span(inp, &cw, b).is_some()
            })
            .collect();
        if chosen.is_empty() {
            // No node of a pairing is named: never the first pair_with edge.
            let pair_nodes: Vec<usize> = inp.pairs.iter().flat_map(|&(a, b)| [a, b]).collect();
            return Err(GoalError::NamesNothing {
                instruction: instruction.to_string(),
                clause: clause.to_string(),
                reason: format!(
                    "{} names no node of a pair_with edge",
                    phrase_words(&cw, verb_at)
                ),
                nearest: nearest_labels(inp, &cw, &pair_nodes).into_boxed_slice(),
            });
        }
        let how = "the pair_with edges whose nodes it names";
        for (a, b) in chosen {
            out.atoms.push(GoalAtom {
                level: None,
                predicate: Predicate::Paired,
                args: vec![a, b],
            });
            out.picked.extend([a, b]);
            out.groundings.push(Grounding {
                clause: clause.to_string(),
                phrase: clause.to_string(),
                intent: intent.as_str().into(),
                plural: false,
                candidates: ids(inp, &[a, b]),
                picked: ids(inp, &[a, b]),
                evidence: vec![how.to_string()],
            });
        }
        let named: Vec<String> = out
            .picked
            .chunks(2)
            .map(|p| ids(inp, p).join(" with "))
            .collect();
        out.words = format!("{verb} → {} {} ({how})", intent.as_str(), named.join(", "));
        return Ok(out);
    }
    let nps: Vec<Np> = noun_phrases(inp, &cw)
        .into_iter()
        .filter(|np| verb_at.is_none_or(|k| !(np.phrase.head.0 <= k && k < np.phrase.head.1)))
        .collect();
    // Instruments ("with the remote") and references ("on the nightstand")
    // are not targets; neither is a noun before another noun ("sink faucet").
    let instrument_from = cw.iter().position(|x| x == "with" || x == "using");
    let in_relation = |np: &Np| {
        nps.iter().any(|o| {
            o.phrase
                .relation
                .is_some_and(|(_, (s, e))| np.phrase.head.1 > s && np.phrase.head.1 <= e)
        })
    };
    let mut adjunct_of: Vec<Option<usize>> = vec![None; nps.len()];
    let mut is_adjunct = vec![false; nps.len()];
    for (i, np) in nps.iter().enumerate() {
        if let Some(j) = nps.iter().position(|o| o.phrase.head.0 == np.phrase.head.1) {
            is_adjunct[i] = true;
            adjunct_of[j] = Some(i);
        }
    }
    if intent == Intent::Fill {
        if let Some(g) = fill_basin(inp, scene, instruction, clause, &nps)? {
            out.picked = g.0;
            out.atoms = g.1;
            out.groundings.push(g.2);
            out.words = format!(
                "{verb} → {} {}",
                intent.as_str(),
                ids(inp, &out.picked).join(", ")
            );
            return Ok(out);
        }
    }
    // Phrases that name nodes this clause cannot act on, for the error.
    let mut inert: Vec<(String, Vec<usize>)> = Vec::new();
    for (i, np) in nps.iter().enumerate() {
        if is_adjunct[i] || in_relation(np) || instrument_from.is_some_and(|k| np.phrase.head.0 > k)
        {
            continue;
        }
        let mut cands: Vec<usize> = np
            .nodes
            .iter()
            .copied()
            .filter(|&n| primary_atom(inp, intent, n).is_some())
            .collect();
        let mut via_parts = false;
        if cands.is_empty() {
            // "turn on the stove": the parts of the stove that can be.
            cands = (0..inp.graph.nodes.len())
                .filter(|&n| {
                    scene.whole_of(n).is_some_and(|w| np.nodes.contains(&w))
                        && primary_atom(inp, intent, n).is_some()
                })
                .collect();
            via_parts = true;
        }
        let mut via_trigger = Vec::new();
        if cands.is_empty() && matches!(intent, Intent::Open | Intent::Close) {
            // "plug the drain" where the stopper's edge ends at the basin:
            // the basin's own drain.
            for e in &inp.graph.edges {
                let (Some(&t), Some(&b)) = (
                    inp.index.get(e.object1.id.as_str()),
                    inp.index.get(e.object2.id.as_str()),
                ) else {
                    continue;
                };
                if e.functional == Some(momagraph_graph::FunctionalRelation::Activate)
                    && np.nodes.contains(&t)
                    && has(inp, b, Fluent::Drain)
                    && !cands.contains(&b)
                {
                    cands.push(b);
                    via_trigger.push(format!(
                        "{} works {}'s own drain (edge {})",
                        inp.graph.nodes[t].id, inp.graph.nodes[b].id, e.relation_id
                    ));
                }
            }
            cands.sort_unstable();
        }
        if cands.is_empty() {
            inert.push((np.phrase.text.clone(), np.nodes.clone()));
            continue;
        }
        let (set, mut evidence) =
            resolve_np(scene, &nps, np, &cands, adjunct_of[i]).map_err(|error| {
                GoalError::Refer {
                    instruction: instruction.to_string(),
                    clause: clause.to_string(),
                    error: Box::new(error),
                }
            })?;
        if !via_trigger.is_empty() {
            via_trigger.extend(evidence);
            evidence = via_trigger;
        } else if via_parts {
            evidence.insert(
                0,
                format!(
                    "nothing of {} itself to {}: its parts",
                    ids(inp, &np.nodes).join(", "),
                    intent.as_str()
                ),
            );
        }
        for &n in &set {
            if let Some(a) = primary_atom(inp, intent, n) {
                if !out.atoms.contains(&a) {
                    out.atoms.push(a);
                }
            }
        }
        out.groundings.push(Grounding {
            clause: clause.to_string(),
            phrase: np.phrase.text.clone(),
            intent: intent.as_str().into(),
            plural: np.phrase.plural,
            candidates: ids(inp, &cands),
            picked: ids(inp, &set),
            evidence,
        });
        out.picked.extend(set);
    }
    if out.atoms.is_empty() {
        let pronoun = cw.iter().any(|x| matches!(x.as_str(), "it" | "them"));
        if let (true, Some(p)) = (pronoun, prev) {
            let set: Vec<usize> = p
                .picked
                .iter()
                .copied()
                .filter(|&n| primary_atom(inp, intent, n).is_some())
                .collect();
            for &n in &set {
                if let Some(a) = primary_atom(inp, intent, n) {
                    out.atoms.push(a);
                }
            }
            if !set.is_empty() {
                out.groundings.push(Grounding {
                    clause: clause.to_string(),
                    phrase: "it".into(),
                    intent: intent.as_str().into(),
                    plural: false,
                    candidates: ids(inp, &p.picked),
                    picked: ids(inp, &set),
                    evidence: vec!["the pronoun names what the previous clause picked".into()],
                });
                out.picked = set;
            }
        }
    }
    if out.atoms.is_empty() {
        // No phrase spells a node this clause can act on: a word of a
        // label ("coffee" of "coffee machine") or a device the words imply
        // ("boil water": a kettle), resolved like any phrase. Never the
        // first candidate: an instruction about the oven on a graph with
        // only a microwave fails.
        if let Some((set, atoms, g)) =
            implied_targets(inp, scene, instruction, clause, intent, &cw)?
        {
            out.atoms = atoms;
            out.picked = set;
            out.groundings.push(g);
        }
    }
    if out.atoms.is_empty() {
        if (0..inp.graph.nodes.len()).all(|n| atoms_for(inp, intent, n).is_empty()) {
            return Err(GoalError::Ungroundable {
                instruction: instruction.to_string(),
                intent: intent.as_str().into(),
                missing: missing(intent).into(),
            });
        }
        return Err(names_nothing(
            inp,
            instruction,
            clause,
            intent,
            &cw,
            verb_at,
            &inert,
        ));
    }
    out.words = format!(
        "{verb} → {} {}",
        intent.as_str(),
        ids(inp, &out.picked).join(", ")
    );
    Ok(out)
}

/// The goal for a graph: explicit when given, else derived clause by clause.
pub fn derive(inp: &GoalInput<'_>) -> Result<GoalPlan, GoalError> {
    derive_staged(inp).map(|(g, _)| g)
}

/// The atoms one clause asks for, in the order the instruction performs
/// its clauses.
#[derive(Debug, Clone)]
pub(crate) struct Stage {
    /// The clause.
    pub clause: String,
    /// Its atoms.
    pub atoms: Vec<GoalAtom>,
}

/// Verbs of manipulations the compiler has no action for: a clause led by
/// one is an error, never dropped ("then take out the milk").
const UNSUPPORTED_VERBS: &[&str] = &[
    "take", "pick", "grab", "bring", "fetch", "carry", "move", "pour", "wipe", "remove", "hand",
    "give", "throw", "hang", "fold", "water", "feed",
];

/// Words that lead an ordered clause ("first", "then", "after that").
fn is_order_word(w: &str) -> bool {
    matches!(
        w,
        "first" | "then" | "next" | "finally" | "afterwards" | "after" | "that" | "please" | "now"
    )
}

/// Whether the instruction orders its clauses.
fn orders_clauses(instruction: &str) -> bool {
    let w = words(instruction);
    w.iter().any(|x| {
        matches!(
            x.as_str(),
            "then" | "first" | "afterwards" | "next" | "finally" | "before" | "after"
        )
    })
}

/// The two atoms' states of one node that cannot both hold.
fn conflicts(a: &GoalAtom, b: &GoalAtom) -> bool {
    if a.args != b.args {
        return false;
    }
    use Predicate as P;
    let pair = |x: P, y: P| {
        (a.predicate == x && b.predicate == y) || (a.predicate == y && b.predicate == x)
    };
    pair(P::Open, P::Closed)
        || pair(P::On, P::Off)
        || pair(P::WaterOn, P::WaterOff)
        || pair(P::DrainOpen, P::DrainClosed)
        || pair(P::Lit, P::Unlit)
        || (a.predicate == P::Setting && b.predicate == P::Setting && a.level != b.level)
}

/// Whether every action that makes `later` true needs `earlier` (same
/// node, first argument) in its precondition: the order is then implied.
pub(crate) fn implied_by_preconditions(
    actions: &[crate::pddl::Action],
    later: Predicate,
    earlier: Predicate,
) -> bool {
    let (later, earlier) = (later.as_str(), earlier.as_str());
    use crate::pddl::{Effect, Formula, Term};
    fn adds<'e>(e: &'e Effect, p: &str, out: &mut Vec<&'e crate::pddl::Atom>) {
        match e {
            Effect::Add(a) if a.predicate.as_str() == p => out.push(a),
            Effect::And(v) => v.iter().for_each(|x| adds(x, p, out)),
            Effect::Forall(_, x) | Effect::When(_, x) => adds(x, p, out),
            _ => {}
        }
    }
    fn needs(f: &Formula, ok: &dyn Fn(&str) -> bool, var: &Term) -> bool {
        match f {
            Formula::Atom(a) => ok(a.predicate.as_str()) && a.args.first() == Some(var),
            Formula::And(v) => v.iter().any(|x| needs(x, ok, var)),
            _ => false,
        }
    }
    // A fact only the actions that make `earlier` true produce (plug-in
    // makes `powered` with `plugged`) stands for `earlier`.
    let only_with_earlier = |q: &str| -> bool {
        if q == earlier {
            return true;
        }
        let mut any = false;
        for act in actions {
            let Some(e) = &act.effect else { continue };
            let mut v = Vec::new();
            adds(e, q, &mut v);
            if v.is_empty() {
                continue;
            }
            any = true;
            let mut w = Vec::new();
            adds(e, earlier, &mut w);
            if w.is_empty() {
                return false;
            }
        }
        any
    };
    let mut any = false;
    for act in actions {
        let Some(e) = &act.effect else { continue };
        let mut v = Vec::new();
        adds(e, later, &mut v);
        for a in v {
            any = true;
            let Some(var) = a.args.first() else {
                return false;
            };
            if !act
                .precondition
                .as_ref()
                .is_some_and(|f| needs(f, &only_with_earlier, var))
            {
                return false;
            }
        }
    }
    any
}

/// What the trace says about the order of ordered clauses: for each
/// clause and the one before it, whether the domain's preconditions imply
/// the order, or why a goal of final states does not carry it.
pub(crate) fn order_notes(
    stages: &[Stage],
    actions: &[crate::pddl::Action],
    id: &dyn Fn(usize) -> String,
) -> Vec<String> {
    let mut notes = Vec::new();
    for w in stages.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let implied = b.atoms.iter().find_map(|lb| {
            a.atoms
                .iter()
                .find(|ea| {
                    ea.args.first() == lb.args.first()
                        && implied_by_preconditions(actions, lb.predicate, ea.predicate)
                })
                .map(|ea| (ea, lb))
        });
        notes.push(match implied {
            Some((ea, lb)) => {
                let n = lb.args.first().map_or(String::new(), |&n| id(n));
                format!(
                    "order '{}' before '{}': implied by preconditions: every action that makes ({} {n}) true needs ({} {n}) or what only reaching it gives",
                    a.clause, b.clause, lb.predicate, ea.predicate
                )
            }
            None => format!(
                "order '{}' before '{}': not carried: no precondition orders them and a goal is a conjunction of final states, which both hold at the end whichever is reached first",
                a.clause, b.clause
            ),
        });
    }
    notes
}

/// The goal and, for a derived goal, its atoms per clause in the order
/// the instruction performs them.
pub(crate) fn derive_staged(inp: &GoalInput<'_>) -> Result<(GoalPlan, Vec<Stage>), GoalError> {
    if let Some(specs) = &inp.graph.goal {
        return explicit(inp, specs).map(|g| (g, Vec::new()));
    }
    let instruction = inp.graph.task_instruction.clone();
    let w = words(&instruction);
    let (intent, why) = intent_from_words(&w)
        .map(|(i, v)| (i, format!("instruction verb '{v}'")))
        .or_else(|| intent_from_types(inp.graph))
        .ok_or_else(|| GoalError::NoIntent {
            instruction: instruction.clone(),
        })?;
    let scene = Scene::new(inp.graph, inp.index);
    let (mut clauses, order_notes) = split_clauses(&instruction);
    if clauses.is_empty() {
        clauses.push(instruction.to_lowercase());
    }
    // Clauses that ask for something: a verb, or a noun phrase continuing
    // the previous verb ("turn on the lamp and the fan").
    let mut asks: Vec<(String, Intent, String)> = Vec::new();
    let mut ignored = Vec::new();
    for c in &clauses {
        let cw = words(c);
        match intent_from_words(&cw) {
            Some((i, v)) => asks.push((
                c.clone(),
                i,
                format!(
                    "{}'{v}'",
                    if clauses.len() == 1 {
                        "instruction verb "
                    } else {
                        ""
                    }
                ),
            )),
            None => {
                let lead = cw
                    .iter()
                    .find(|w| !is_order_word(w))
                    .map(|w| base_verb(w).to_string());
                if let Some(v) = lead.filter(|v| UNSUPPORTED_VERBS.contains(&v.as_str())) {
                    return Err(GoalError::UngroundedClause {
                        instruction: instruction.clone(),
                        clause: c.clone(),
                        intent: "unknown".into(),
                        reason: format!(
                            "the compiler has no action for '{v}' (it knows turn on/off, open, close, fill, put on/in, plug in, set), and a clause is never dropped"
                        ),
                    });
                }
                let names = (0..inp.graph.nodes.len()).any(|n| mention_span(inp, &cw, n).is_some());
                let det = cw
                    .first()
                    .is_some_and(|f| matches!(f.as_str(), "the" | "a" | "an" | "both" | "all"));
                match asks.last().cloned() {
                    Some((_, i, v)) if names && det => asks.push((c.clone(), i, v)),
                    _ if names && clauses.len() > 1 => {
                        return Err(GoalError::UngroundedClause {
                            instruction: instruction.clone(),
                            clause: c.clone(),
                            intent: "unknown".into(),
                            reason: "it names a node but no verb the compiler knows (e.g. turn on, open, close, fill, put, plug in, set)".into(),
                        });
                    }
                    _ => ignored.push(c.clone()),
                }
            }
        }
    }
    if asks.is_empty() {
        // No verb in any clause: the action or function type says what.
        ignored.clear();
        asks.push((instruction.to_lowercase(), intent, why.clone()));
    }
    let single = asks.len() == 1;
    let mut atoms: Vec<GoalAtom> = Vec::new();
    let mut groundings = Vec::new();
    let mut parts = Vec::new();
    let mut prev: Option<ClauseGoal> = None;
    let mut stages: Vec<Stage> = Vec::new();
    for (c, ci, verb) in &asks {
        let g = ground_clause(inp, &scene, &instruction, c, *ci, verb, prev.as_ref())?;
        for a in &g.atoms {
            if !atoms.contains(a) {
                atoms.push(a.clone());
            }
        }
        parts.push(g.words.clone());
        groundings.extend(g.groundings.iter().cloned());
        stages.push(Stage {
            clause: c.clone(),
            atoms: g.atoms.clone(),
        });
        prev = Some(g);
    }
    // States of one node that cannot both hold: an error naming the two
    // clauses, whatever their order (a goal is one final state).
    let ordered = !single && (orders_clauses(&instruction) || !order_notes.is_empty());
    for (i, si) in stages.iter().enumerate() {
        for sj in &stages[i..] {
            for a in &si.atoms {
                if let Some(b) = sj.atoms.iter().find(|b| conflicts(a, b)) {
                    let node = a
                        .args
                        .first()
                        .map_or(String::new(), |&n| inp.graph.nodes[n].id.clone());
                    let show = |x: &GoalAtom| match &x.level {
                        Some(l) => format!("({} {node} {l})", x.predicate),
                        None => format!("({} {node})", x.predicate),
                    };
                    let reason = if std::ptr::eq(si, sj) {
                        "the clause asks for both (the device runs with its door closed)"
                            .to_string()
                    } else if ordered {
                        "in that order, the first is a state the plan must pass through, and a goal of final states cannot carry it; give them as two tasks".to_string()
                    } else {
                        "both cannot hold at the end, and a goal is one final state".to_string()
                    };
                    return Err(GoalError::ConflictingClauses {
                        clauses: format!("{:?} and {:?}", si.clause, sj.clause),
                        atoms: format!("{} and {}", show(a), show(b)),
                        reason,
                    });
                }
            }
        }
    }
    let mut derivation = if single {
        parts.join("")
    } else {
        format!(
            "compound instruction, per clause, in order: {}",
            parts.join("; ")
        )
    };
    if !single {
        for n in &order_notes {
            derivation.push_str("; ");
            derivation.push_str(n);
        }
    }
    if !ignored.is_empty() {
        derivation.push_str(&format!(
            "; ignored (no verb, names no node): {}",
            ignored
                .iter()
                .map(|c| format!("'{c}'"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let plan = GoalPlan {
        atoms,
        source: GoalSource::Derived,
        intent: Some(asks.first().map_or(intent, |a| a.1)),
        derivation,
        groundings,
    };
    Ok((plan, if ordered { stages } else { Vec::new() }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn order(instruction: &str) -> Vec<String> {
        split_clauses(instruction).0
    }

    #[test]
    fn after_before_and_once_put_the_clauses_in_the_performed_order() {
        for (text, want) in [
            (
                "Open the fridge, then turn on the lamp.",
                ["open the fridge", "turn on the lamp"],
            ),
            (
                "Turn on the lamp after you open the fridge.",
                ["open the fridge", "turn on the lamp"],
            ),
            (
                "Turn on the lamp. Before that, open the fridge.",
                ["open the fridge", "turn on the lamp"],
            ),
            (
                "Turn on the lamp, but first open the fridge.",
                ["open the fridge", "turn on the lamp"],
            ),
            (
                "Before turning on the lamp, open the fridge.",
                ["open the fridge", "turning on the lamp"],
            ),
            (
                "Open the fridge before you turn on the lamp.",
                ["open the fridge", "turn on the lamp"],
            ),
        ] {
            assert_eq!(order(text), want, "{text}");
        }
        assert_eq!(
            order("After opening the fridge, turn on the lamp."),
            ["opening the fridge", "turn on the lamp"]
        );
        assert_eq!(
            order("Once the fridge is open, turn on the lamp."),
            ["the fridge is open", "turn on the lamp"]
        );
        let (_, notes) = split_clauses("Turn on the lamp after you open the fridge.");
        assert_eq!(
            notes,
            [
                "clause order by 'after': 'open the fridge' before 'turn on the lamp' (not the written order)"
            ]
        );
    }

    #[test]
    fn a_connective_without_a_verb_after_it_splits_nothing() {
        // "before the window" is where, not when; "after that" keeps the
        // written order.
        assert_eq!(
            order("Turn on the lamp before the window."),
            ["turn on the lamp before the window"]
        );
        let (c, notes) = split_clauses("Open the fridge. After that, turn on the lamp.");
        assert_eq!(c, ["open the fridge", "after that turn on the lamp"]);
        assert!(notes.is_empty());
        let (c, notes) = split_clauses("Turn on the lamp, first.");
        assert_eq!(c, ["turn on the lamp", "first"]);
        assert!(notes.is_empty());
    }

    #[test]
    fn gerunds_are_verbs_and_verb_words_after_a_determiner_are_nouns() {
        let w = |s: &str| words(s);
        assert_eq!(
            intent_from_words(&w("opening the fridge")).map(|x| x.0),
            Some(Intent::Open)
        );
        assert_eq!(intent_from_words(&w("the ceiling light")), None);
        assert_eq!(
            intent_from_words(&w("light the burner")).map(|x| x.0),
            Some(Intent::On)
        );
    }
}
