//! Dialogs of running states over the protocol (docs/protocol.md `dialog`, `answer_dialog`): the question
//! reaches every client (also one that connects later, through its snapshot), the first answer decides,
//! and a stop withdraws an unanswered question.
#![allow(clippy::unwrap_used)]

#[path = "common/chain.rs"]
mod chain;
mod common;

use common::{Client, EDITOR};
use rafcon_engine::{DialogRequest, ScriptCall, ScriptHost, ScriptOutcome};
use rafcon_model::Value;
use serde_json::{Value as J, json};
use std::sync::Arc;

/// Every execution state asks which way to go and ends on the chosen option's index (`x + 10` for the
/// entered text's length, so the test sees the text arrive); closed without an answer: aborted.
struct Ask;

impl ScriptHost for Ask {
    fn name(&self) -> &str {
        "ask"
    }

    fn execute(&self, call: &mut ScriptCall<'_>) -> ScriptOutcome {
        let request = DialogRequest {
            id: 0,
            state_path: String::new(),
            state_name: String::new(),
            title: "Which way?".into(),
            text: "pick one".into(),
            options: vec!["left".into(), "right".into()],
            entry: Some("hello".into()),
            checkboxes: vec!["careful".into()],
        };
        match call.context.ask(request) {
            None => ScriptOutcome::Returned(Value::Str("preempted".into())),
            Some(a) => {
                let len = a.text.map_or(0, |t| t.len() as i64);
                call.set_output("y", Value::Int(len + if a.checked == [true] { 100 } else { 0 }));
                match a.option {
                    Some(_) => ScriptOutcome::Returned(Value::Int(0)),
                    None => ScriptOutcome::Returned(Value::Str("aborted".into())),
                }
            }
        }
    }
}

fn last_kind(c: &Client, kind: &str) -> Option<J> {
    c.events.iter().rev().find(|e| e["kind"] == kind).cloned()
}

fn execution() -> rafcon_server::engine_exec::EngineExecution {
    rafcon_server::engine_exec::EngineExecution::new(
        Arc::new(Ask),
        Arc::new(rafcon_engine::GlobalVariableManager::new()),
        rafcon_engine::EngineConfig::default(),
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_dialog_reaches_every_client_and_the_first_answer_decides_the_run() {
    assert_eq!(rafcon_server::commands::required_role("answer_dialog"), Some(rafcon_server::Role::Operator));
    let dir = tempfile::tempdir().unwrap();
    let s = chain::serve_chain(dir.path(), 1, EDITOR, execution()).await;
    let mut a = Client::hello(s.addr, EDITOR, None).await;
    let r = a.request(json!({"cmd": "start", "machine_id": "m1"})).await;
    assert_eq!(r["ok"], true, "{r}");
    a.wait_for(|c| last_kind(c, "dialog").is_some()).await;
    let d = last_kind(&a, "dialog").unwrap()["dialog"].clone();
    assert_eq!((d["title"].as_str(), d["state_path"].as_str()), (Some("Which way?"), Some("CHAINR/S00000")), "{d}");
    assert_eq!(d["options"], json!(["left", "right"]));
    assert_eq!((d["entry"].as_str(), d["checkboxes"].clone()), (Some("hello"), json!(["careful"])));

    // a client connecting now finds the open question in its snapshot
    let mut b = Client::hello(s.addr, EDITOR, None).await;
    assert_eq!(b.snapshots[0]["dialogs"][0]["id"], d["id"], "{}", b.snapshots[0]["dialogs"]);

    let r = b.request(json!({"cmd": "answer_dialog", "dialog_id": d["id"], "option": 2})).await;
    assert_eq!(r["error"]["code"], "bad_request", "an option out of range: {r}");
    let r = b
        .request(json!({"cmd": "answer_dialog", "dialog_id": d["id"], "option": 1, "text": "abc", "checked": [true]}))
        .await;
    assert_eq!(r["ok"], true, "{r}");
    let r = a.request(json!({"cmd": "answer_dialog", "dialog_id": d["id"], "option": 0})).await;
    assert_eq!(r["error"]["code"], "not_found", "a second answer: {r}");
    a.wait_for(|c| last_kind(c, "run_finished").is_some()).await;
    let closed = last_kind(&a, "dialog_closed").unwrap();
    assert_eq!((closed["reason"].as_str(), closed["id"].clone()), (Some("answered"), d["id"].clone()), "{closed}");
    let fin = last_kind(&a, "run_finished").unwrap();
    assert_eq!(fin["outcome"]["id"], 0, "{fin}");
    assert_eq!(fin["outputs"]["y"], 103, "the text and the checkbox arrived: {fin}");
    a.close().await;
    b.close().await;
    s.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stop_withdraws_an_unanswered_dialog() {
    let dir = tempfile::tempdir().unwrap();
    let s = chain::serve_chain(dir.path(), 1, EDITOR, execution()).await;
    let mut a = Client::hello(s.addr, EDITOR, None).await;
    a.request(json!({"cmd": "start", "machine_id": "m1"})).await;
    a.wait_for(|c| last_kind(c, "dialog").is_some()).await;
    let id = last_kind(&a, "dialog").unwrap()["dialog"]["id"].clone();
    let r = a.request(json!({"cmd": "stop", "machine_id": "m1"})).await;
    assert_eq!(r["ok"], true, "{r}");
    a.wait_for(|c| last_kind(c, "dialog_closed").is_some() && last_kind(c, "run_finished").is_some()).await;
    let closed = last_kind(&a, "dialog_closed").unwrap();
    assert_eq!((closed["reason"].as_str(), closed["id"].clone()), (Some("withdrawn"), id), "{closed}");
    assert_eq!(last_kind(&a, "run_finished").unwrap()["outcome"]["id"], -2);
    let b = Client::hello(s.addr, EDITOR, None).await;
    assert_eq!(b.snapshots[0]["dialogs"], json!([]), "no open dialog is left in the view");
    a.close().await;
    b.close().await;
    s.shutdown().await;
}
