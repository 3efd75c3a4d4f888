//! Snapshot tests of the prompts: each snapshot under `tests/snapshots/` was
//! read and reviewed; a change to a template shows up here as a diff.

use momagraph_vlm::prompt::{Options, choice_prompt, graph_prompt};

#[test]
fn graph_prompt_two_views() {
    let p = graph_prompt("Power on the toaster.", 2);
    insta::assert_snapshot!("graph_system", p.system);
    insta::assert_snapshot!("graph_user_two_views", p.user);
}

#[test]
fn graph_prompt_one_view() {
    insta::assert_snapshot!(
        "graph_user_one_view",
        graph_prompt("  Open the fridge. ", 1).user
    );
}

#[test]
fn choice_prompt_with_listed_options() {
    let p = choice_prompt(
        "Turn on the TV.",
        "Which object should the robot interact with first?",
        &Options::List(vec![
            "the remote control".into(),
            "the TV's power cable".into(),
            "the light switch".into(),
        ]),
        3,
        None,
    );
    insta::assert_snapshot!("choice_system", p.system);
    insta::assert_snapshot!("choice_user_list", p.user);
}

#[test]
fn choice_prompt_graph_then_answer() {
    let p = choice_prompt(
        "Turn on the TV.",
        "Which action comes first?",
        &Options::Text("(A) press the remote's power button (B) pull the TV".into()),
        1,
        Some(
            r#"{"task_instruction": "Turn on the TV.", "nodes": ["remote control", "tv"], "edges": []}"#,
        ),
    );
    insta::assert_snapshot!("choice_user_graph", p.user);
}
