//! What changed between two versions of a graph, as the code that changed
//! it knows: caches of work on a graph (incremental validation,
//! [`crate::validate::Revalidator`]; the compiler's re-planning cache) use
//! it to redo only what a change can affect.

/// What changed in a graph since the last version a cache was given.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Delta {
    /// Anything may have changed: a cache checks the graph itself (or does
    /// all its work again).
    #[default]
    Unknown,
    /// Only the `state` of these nodes (by id) and the top-level task fields
    /// (instruction, action and function types, goal, top-level `extra`)
    /// changed: every node and edge is otherwise the same, in the same
    /// order, and so are the reader's problems of the fields of other
    /// nodes and of the edges.
    States(Vec<String>),
}

impl Delta {
    /// No change at all.
    pub fn none() -> Delta {
        Delta::States(Vec::new())
    }

    /// The delta of this change followed by `next`.
    pub fn then(self, next: Delta) -> Delta {
        match (self, next) {
            (Delta::States(mut a), Delta::States(b)) => {
                for id in b {
                    if !a.contains(&id) {
                        a.push(id);
                    }
                }
                Delta::States(a)
            }
            _ => Delta::Unknown,
        }
    }

    /// The nodes whose states changed, when only states changed.
    pub fn states(&self) -> Option<&[String]> {
        match self {
            Delta::States(v) => Some(v),
            Delta::Unknown => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deltas_compose_to_the_union_of_states_or_unknown() {
        let a = Delta::States(vec!["lamp".into()]);
        let b = Delta::States(vec!["tv".into(), "lamp".into()]);
        assert_eq!(
            a.clone().then(b),
            Delta::States(vec!["lamp".into(), "tv".into()])
        );
        assert_eq!(a.clone().then(Delta::Unknown), Delta::Unknown);
        assert_eq!(Delta::Unknown.then(a.clone()), Delta::Unknown);
        assert_eq!(Delta::none().then(a.clone()), a);
    }
}
