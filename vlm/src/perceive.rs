//! Perception: images and an instruction in, a task scene graph out.
//!
//! Builds the graph prompt for the views, asks the backend, and parses the
//! answer ([`crate::parse::parse_output`]); validation of the graph is left to
//! the caller (`momagraph_graph::validate`), which reports it with paths.

use crate::backend::{Backend, BackendError, Completion, Image, Request};
use crate::parse::{ParsedOutput, parse_output};
use crate::prompt::graph_prompt;

/// The result of one perception request.
#[derive(Debug, Clone)]
pub struct Perception {
    /// What the model said.
    pub completion: Completion,
    /// The graph read from it, with notes.
    pub parsed: ParsedOutput,
}

/// Asks `backend` for the task scene graph of `task` from the views `images`;
/// `id` names the item (replay backends look outputs up by it).
pub fn perceive(
    backend: &dyn Backend,
    task: &str,
    images: Vec<Image>,
    id: Option<String>,
) -> Result<Perception, BackendError> {
    let prompt = graph_prompt(task, images.len());
    let completion = backend.complete(&Request {
        id,
        system: prompt.system,
        user: prompt.user,
        images,
    })?;
    let parsed = parse_output(&completion.text);
    Ok(Perception { completion, parsed })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::backend::replay::Replay;

    #[test]
    fn replayed_answer_becomes_a_graph() {
        let r = Replay::from_outputs([(
            "1".to_string(),
            "Answer: {\"task_instruction\": \"t\", \"nodes\": [\"lamp\"], \"edges\": [], \
             \"action_type\": \"press\", \"function_type\": \"device_control\"}"
                .to_string(),
        )]);
        let p = perceive(&r, "t", Vec::new(), Some("1".into())).unwrap();
        assert!(p.parsed.well_formed());
        assert_eq!(p.parsed.graph.unwrap().nodes[0].id, "lamp");
    }
}
