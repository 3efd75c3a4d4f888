//! Plan post-optimization for satisficing configurations: greedy action
//! elimination (Nakhost and Müller 2010). Each step is tried out: it is
//! removed together with every later step that then becomes inapplicable;
//! if the rest still reaches the goal at no higher cost, the removal is kept.

use std::time::Instant;

use crate::task::{OpId, Task};

fn expired(deadline: Option<Instant>) -> bool {
    deadline.is_some_and(|d| Instant::now() >= d)
}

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
/// Once `deadline` has passed it stops and returns the plan so far.
pub fn eliminate_actions(task: &Task, plan: &[OpId], deadline: Option<Instant>) -> Vec<OpId> {
    let mut cur = plan.to_vec();
    let mut i = 0;
    while i < cur.len() {
        if expired(deadline) {
            break;
        }
        match run(task, &cur, i) {
            Some(shorter) if task.cost_of(&shorter) <= task.cost_of(&cur) => cur = shorter,
            _ => i += 1,
        }
    }
    cur
}

/// Plan neighbourhood shortcuts: from every state of the plan's trajectory,
/// a breadth-first search of at most `depth` steps looks for a later state
/// of the same trajectory; a cheaper path to it replaces the steps between.
/// Loops (a state visited twice) are cut the same way. Once `deadline` has
/// passed it stops and returns the plan so far (always a valid plan).
pub fn shortcut(task: &Task, plan: &[OpId], depth: usize, deadline: Option<Instant>) -> Vec<OpId> {
    use crate::state::{SuccessorGenerator, apply, initial_state};
    use rustc_hash::FxHashMap;

    let succ = SuccessorGenerator::new(task);
    let mut cur = plan.to_vec();
    let mut i = 0;
    let mut ops = Vec::new();
    let mut next = Vec::new();
    'outer: while i < cur.len() {
        // Trajectory and the last index of each state on it.
        let mut traj = vec![initial_state(task)];
        for &o in &cur {
            let mut s = Vec::new();
            apply(task.op(o), &traj[traj.len() - 1], &mut s);
            traj.push(s);
        }
        let mut last: FxHashMap<&[u64], usize> = FxHashMap::default();
        for (k, s) in traj.iter().enumerate() {
            last.insert(s.as_slice(), k);
        }
        while i < cur.len() {
            let prefix_cost = |j: usize| task.cost_of(&cur[i..j]);
            if let Some(&j) = last.get(traj[i].as_slice())
                && j > i
            {
                cur.drain(i..j);
                continue 'outer;
            }
            if expired(deadline) {
                break 'outer;
            }
            let mut frontier: Vec<(Vec<u64>, Vec<OpId>)> = vec![(traj[i].clone(), Vec::new())];
            for d in 0..depth {
                let last_layer = d + 1 == depth;
                let mut layer = Vec::new();
                for (s, path) in &frontier {
                    if expired(deadline) {
                        break 'outer;
                    }
                    succ.applicable(task, s, &mut ops);
                    for &o in &ops {
                        apply(task.op(o), s, &mut next);
                        let mut p = path.clone();
                        p.push(o);
                        if let Some(&j) = last.get(next.as_slice())
                            && j > i + p.len()
                            && task.cost_of(&p) < prefix_cost(j)
                        {
                            cur.splice(i..j, p);
                            continue 'outer;
                        }
                        if !last_layer {
                            // The last layer is only compared, never expanded.
                            layer.push((next.clone(), p));
                        }
                    }
                }
                frontier = layer;
            }
            i += 1;
        }
    }
    cur
}
