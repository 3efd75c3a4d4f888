//! Prompts in the MomaGraph format.
//!
//! The templates are text files in `vlm/prompts/`, compiled in with
//! `include_str!`; `{{name}}` placeholders are filled here. The vocabulary
//! lists come from the graph crate's enums, so the prompt cannot drift from
//! what the parser accepts.
//!
//! * [`graph_prompt`]: reasoning, then a last line `Answer: {json}` with
//!   `task_instruction`, `nodes`, `edges`, `action_type`, `function_type`;
//! * [`choice_prompt`]: a multiple-choice question that ends with
//!   `Final Choice: (X)`, optionally with a scene graph as context (the
//!   bench's graph-then-answer mode).
//!
//! Every prompt is for one or more views; the images travel beside the text
//! (see [`crate::backend::Request`]), the text says how many there are.

use momagraph_graph::model::{ActionType, FunctionType, FunctionalRelation, SpatialRelation};

const GRAPH_SYSTEM: &str = include_str!("../prompts/graph_system.txt");
const GRAPH_USER: &str = include_str!("../prompts/graph_user.txt");
const CHOICE_SYSTEM: &str = include_str!("../prompts/choice_system.txt");
const CHOICE_USER: &str = include_str!("../prompts/choice_user.txt");

/// The text of a request: a system prompt and a user message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PromptText {
    /// The system prompt.
    pub system: String,
    /// The user message (the images go before it).
    pub user: String,
}

/// The options of a multiple-choice question.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Options {
    /// One option per entry; lettered `(A)`, `(B)`, ... in order.
    List(Vec<String>),
    /// The options already written out as one string (kept as is).
    Text(String),
}

fn quoted_list(words: impl IntoIterator<Item = &'static str>) -> String {
    words
        .into_iter()
        .map(|w| format!("\"{w}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Fills `{{name}}` placeholders.
fn fill(template: &str, values: &[(&str, &str)]) -> String {
    let mut out = template.to_string();
    for (name, value) in values {
        out = out.replace(&format!("{{{{{name}}}}}"), value);
    }
    out
}

fn vocabulary() -> [(&'static str, String); 4] {
    [
        (
            "functional_relations",
            quoted_list(FunctionalRelation::ALL.iter().map(|r| r.as_str())),
        ),
        (
            "spatial_relations",
            quoted_list(SpatialRelation::ALL.iter().map(|r| r.as_str())),
        ),
        (
            "action_types",
            quoted_list(ActionType::ALL.iter().map(|r| r.as_str())),
        ),
        (
            "function_types",
            quoted_list(FunctionType::ALL.iter().map(|r| r.as_str())),
        ),
    ]
}

fn system(template: &str) -> String {
    let vocab = vocabulary();
    let values: Vec<(&str, &str)> = vocab.iter().map(|(k, v)| (*k, v.as_str())).collect();
    fill(template, &values).trim_end().to_string()
}

/// The sentence that says how many views there are.
fn views_line(views: usize) -> String {
    match views {
        0 => "No image is given; answer from the instruction alone.".to_string(),
        1 => "The image is one view of the scene.".to_string(),
        n => format!("The images are {n} views of the same scene, in order (view 1 to view {n})."),
    }
}

/// The system prompt of the graph task (the vocabulary filled in).
pub fn graph_system() -> String {
    system(GRAPH_SYSTEM)
}

/// The system prompt of the multiple-choice task.
pub fn choice_system() -> String {
    system(CHOICE_SYSTEM)
}

/// The prompt that asks for a task scene graph of `task` from `views` images.
pub fn graph_prompt(task: &str, views: usize) -> PromptText {
    let user = fill(
        GRAPH_USER,
        &[("views", &views_line(views)), ("task", task.trim())],
    );
    PromptText {
        system: graph_system(),
        user: user.trim_end().to_string(),
    }
}

/// Writes options as `(A) first`, one a line.
pub fn format_options(options: &Options) -> String {
    match options {
        Options::Text(s) => s.trim().to_string(),
        Options::List(items) => items
            .iter()
            .enumerate()
            .map(|(i, o)| {
                let letter = char::from(b'A' + (i % 26) as u8);
                format!("({letter}) {}", o.trim())
            })
            .collect::<Vec<_>>()
            .join("\n"),
    }
}

/// The multiple-choice prompt; with `graph` (a scene graph's JSON), the graph
/// is given as context before the question.
pub fn choice_prompt(
    task: &str,
    question: &str,
    options: &Options,
    views: usize,
    graph: Option<&str>,
) -> PromptText {
    let graph = match graph {
        Some(g) => format!(
            "Scene graph of the task, from a first look at the views:\n{}\n",
            g.trim()
        ),
        None => String::new(),
    };
    let user = fill(
        CHOICE_USER,
        &[
            ("views", &views_line(views)),
            ("task", task.trim()),
            ("graph", &graph),
            ("question", question.trim()),
            ("options", &format_options(options)),
        ],
    );
    PromptText {
        system: choice_system(),
        user: user.trim_end().to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_placeholder_is_filled() {
        let prompts = [
            graph_prompt("Power on the toaster.", 2),
            choice_prompt("t", "q", &Options::List(vec!["a".into()]), 1, Some("{}")),
            choice_prompt("t", "q", &Options::Text("(A) a".into()), 0, None),
        ];
        for p in prompts {
            assert!(!p.system.contains("{{") && !p.user.contains("{{"), "{p:?}");
        }
    }

    #[test]
    fn the_graph_prompt_names_every_word_and_the_answer_keys() {
        let s = graph_system();
        for r in FunctionalRelation::ALL {
            assert!(s.contains(r.as_str()), "{r:?}");
        }
        for r in SpatialRelation::ALL {
            assert!(s.contains(r.as_str()), "{r:?}");
        }
        for k in crate::parse::REQUIRED_KEYS {
            assert!(s.contains(&format!("\"{k}\"")), "{k}");
        }
        assert!(s.contains("\nAnswer: {"));
    }
}
