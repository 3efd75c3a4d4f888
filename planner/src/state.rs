//! Packed states (one bit per fact in `u64` words) and the registry of
//! visited states: every state is stored once in one contiguous arena and
//! found again through an open-addressing table of 32-bit state ids, so a
//! stored state costs its words plus about 8 bytes.

use std::hash::Hasher;

use rustc_hash::FxHasher;

use crate::task::{FactId, Operator, Task};

/// The id of a state in a [`StateRegistry`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct StateId(pub u32);

/// Whether `fact` is true in a packed state.
#[inline]
pub fn test(state: &[u64], fact: FactId) -> bool {
    let i = fact.index();
    state[i >> 6] >> (i & 63) & 1 == 1
}

/// Makes `fact` true in a packed state.
#[inline]
pub fn set(state: &mut [u64], fact: FactId) {
    let i = fact.index();
    state[i >> 6] |= 1 << (i & 63);
}

/// Makes `fact` false in a packed state.
#[inline]
pub fn clear(state: &mut [u64], fact: FactId) {
    let i = fact.index();
    state[i >> 6] &= !(1 << (i & 63));
}

/// The number of words a state of `num_facts` facts takes.
pub fn words_for(num_facts: usize) -> usize {
    num_facts.div_ceil(64).max(1)
}

/// Iterates over the true facts of a packed state.
pub fn true_facts(state: &[u64]) -> impl Iterator<Item = FactId> + '_ {
    state.iter().enumerate().flat_map(|(w, &bits)| {
        let mut b = bits;
        std::iter::from_fn(move || {
            if b == 0 {
                return None;
            }
            let t = b.trailing_zeros();
            b &= b - 1;
            Some(FactId((w as u32) * 64 + t))
        })
    })
}

/// The packed initial state of a task.
pub fn initial_state(task: &Task) -> Vec<u64> {
    let mut s = vec![0; words_for(task.num_facts())];
    for &f in &task.init {
        set(&mut s, f);
    }
    task.axioms.evaluate(&mut s);
    s
}

/// Whether an operator is applicable in a packed state.
#[inline]
pub fn applicable(op: &Operator, state: &[u64]) -> bool {
    op.pre.pos.iter().all(|&f| test(state, f)) && op.pre.neg.iter().all(|&f| !test(state, f))
}

/// Applies an operator of `task` to `state`, writing the successor into
/// `out`; the task's derived facts are recomputed in it.
#[inline]
pub fn apply(task: &Task, op: &Operator, state: &[u64], out: &mut Vec<u64>) {
    apply_effects(op, state, out);
    task.axioms.evaluate(out);
}

/// Applies an operator's effects to `state`, writing the result into `out`
/// (derived facts are left as they were: see [`apply`]).
pub fn apply_effects(op: &Operator, state: &[u64], out: &mut Vec<u64>) {
    out.clear();
    out.extend_from_slice(state);
    for &d in &op.del {
        clear(out, d);
    }
    for c in &op.cond {
        if c.condition.holds(|f| test(state, f)) {
            for &d in &c.del {
                clear(out, d);
            }
        }
    }
    for &a in &op.add {
        set(out, a);
    }
    for c in &op.cond {
        if c.condition.holds(|f| test(state, f)) {
            for &a in &c.add {
                set(out, a);
            }
        }
    }
}

const EMPTY: u32 = u32::MAX;

/// Visited states, stored once each.
#[derive(Debug, Clone)]
pub struct StateRegistry {
    words: usize,
    arena: Vec<u64>,
    table: Vec<u32>,
    len: usize,
}

fn hash_words(s: &[u64]) -> u64 {
    let mut h = FxHasher::default();
    for &w in s {
        h.write_u64(w);
    }
    h.finish()
}

impl StateRegistry {
    /// An empty registry for states of `words` words.
    pub fn new(words: usize) -> Self {
        StateRegistry {
            words,
            arena: Vec::new(),
            table: vec![EMPTY; 1024],
            len: 0,
        }
    }

    /// The number of stored states.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no state is stored.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The packed state with id `id`.
    pub fn get(&self, id: StateId) -> &[u64] {
        let i = id.0 as usize * self.words;
        &self.arena[i..i + self.words]
    }

    /// Approximate bytes used.
    pub fn bytes(&self) -> usize {
        self.arena.capacity() * 8 + self.table.len() * 4
    }

    fn slot_of(&self, s: &[u64]) -> (usize, Option<StateId>) {
        let mask = self.table.len() - 1;
        let mut i = hash_words(s) as usize & mask;
        loop {
            let id = self.table[i];
            if id == EMPTY {
                return (i, None);
            }
            if self.get(StateId(id)) == s {
                return (i, Some(StateId(id)));
            }
            i = (i + 1) & mask;
        }
    }

    /// Looks a state up without inserting it.
    pub fn lookup(&self, s: &[u64]) -> Option<StateId> {
        self.slot_of(s).1
    }

    /// Inserts a state; returns its id and whether it is new.
    pub fn insert(&mut self, s: &[u64]) -> (StateId, bool) {
        let (slot, found) = self.slot_of(s);
        if let Some(id) = found {
            return (id, false);
        }
        let id = StateId(self.len as u32);
        self.arena.extend_from_slice(s);
        self.table[slot] = id.0;
        self.len += 1;
        if self.len * 2 > self.table.len() {
            self.grow();
        }
        (id, true)
    }

    fn grow(&mut self) {
        let n = self.table.len() * 2;
        self.table = vec![EMPTY; n];
        let mask = n - 1;
        for id in 0..self.len {
            let s = &self.arena[id * self.words..(id + 1) * self.words];
            let mut i = hash_words(s) as usize & mask;
            while self.table[i] != EMPTY {
                i = (i + 1) & mask;
            }
            self.table[i] = id as u32;
        }
    }
}

/// Finds the applicable operators of a state without scanning every
/// operator: each operator is filed under its rarest positive precondition
/// fact, and only the lists of the facts true in the state are checked.
#[derive(Debug, Clone)]
pub struct SuccessorGenerator {
    by_fact: Vec<Vec<u32>>,
    no_pre: Vec<u32>,
}

impl SuccessorGenerator {
    /// Builds the index for a task.
    pub fn new(task: &Task) -> Self {
        let mut freq = vec![0u32; task.num_facts()];
        for o in &task.ops {
            for &f in &o.pre.pos {
                freq[f.index()] += 1;
            }
        }
        let mut by_fact = vec![Vec::new(); task.num_facts()];
        let mut no_pre = Vec::new();
        for (i, o) in task.ops.iter().enumerate() {
            match o.pre.pos.iter().min_by_key(|f| freq[f.index()]) {
                Some(f) => by_fact[f.index()].push(i as u32),
                None => no_pre.push(i as u32),
            }
        }
        SuccessorGenerator { by_fact, no_pre }
    }

    /// Appends the applicable operators of `state` to `out` (sorted by id).
    pub fn applicable(&self, task: &Task, state: &[u64], out: &mut Vec<crate::task::OpId>) {
        out.clear();
        for &o in &self.no_pre {
            if applicable(&task.ops[o as usize], state) {
                out.push(crate::task::OpId(o));
            }
        }
        for f in true_facts(state) {
            for &o in &self.by_fact[f.index()] {
                if applicable(&task.ops[o as usize], state) {
                    out.push(crate::task::OpId(o));
                }
            }
        }
        out.sort_unstable();
    }
}
