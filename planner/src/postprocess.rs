//! Plan post-optimization for satisficing configurations: greedy action
//! elimination (Nakhost and Müller 2010). Each step is tried out: it is
//! removed together with every later step that then becomes inapplicable;
//! if the rest still reaches the goal at no higher cost, the removal is kept.

use crate::task::{OpId, Task};

fn run(task: &Task, ops: &[OpId], skip_from: usize) -> Option<Vec<OpId>> {
    let mut state = vec![false; task.num_facts()];
    for &f in &task.init {
        state[f.index()] = true;
    }
    let mut kept = Vec::with_capacity(ops.len());
    for (i, &o) in ops.iter().enumerate() {
        if i == skip_from {
            continue;
        }
        if task.op(o).pre.holds(|f| state[f.index()]) {
            task.apply_to_bools(o, &mut state);
            kept.push(o);
        } else if i < skip_from {
            return None;
        }
    }
    task.goal.holds(|f| state[f.index()]).then_some(kept)
}

/// Removes redundant steps; the result is a plan whose cost is not higher.
pub fn eliminate_actions(task: &Task, plan: &[OpId]) -> Vec<OpId> {
    let mut cur = plan.to_vec();
    let mut i = 0;
    while i < cur.len() {
        match run(task, &cur, i) {
            Some(shorter) if task.cost_of(&shorter) <= task.cost_of(&cur) => cur = shorter,
            _ => i += 1,
        }
    }
    cur
}
