//! Execution control over the protocol (docs/protocol.md "Execution"): breakpoints, holds, steps forward
//! and back, run to, run only, with the events every client sees.
#![allow(clippy::unwrap_used)]

#[path = "common/chain.rs"]
mod chain;
mod common;

use common::{Client, EDITOR};
use serde_json::{Value as J, json};
use std::time::Duration;

fn last_kind(c: &Client, kind: &str) -> Option<J> {
    c.events.iter().rev().find(|e| e["kind"] == kind).cloned()
}

fn mode_is(c: &Client, mode: &str) -> bool {
    last_kind(c, "execution_mode").is_some_and(|e| e["mode"] == mode)
}

/// Waits for a `held` event after the `n`-th one; returns the path it holds before.
async fn next_hold(c: &mut Client, n: usize) -> String {
    c.wait_for(|c| c.events.iter().filter(|e| e["kind"] == "held").count() > n).await;
    c.events.iter().filter(|e| e["kind"] == "held").nth(n).unwrap()["path"].as_str().unwrap().to_string()
}

#[tokio::test]
async fn a_breakpoint_holds_the_run_and_steps_go_forward_and_back() {
    let dir = tempfile::tempdir().unwrap();
    let s = chain::serve_chain(dir.path(), 5, EDITOR, chain::execution(Duration::ZERO)).await;
    let mut c = Client::hello(s.addr, EDITOR, None).await;

    let r = c.request(json!({"cmd": "add_breakpoint", "machine_id": "m1", "path": "CHAINR/S00002"})).await;
    assert_eq!(r["ok"], true, "{r}");
    c.wait_for(|c| last_kind(c, "breakpoints").is_some()).await;
    assert_eq!(
        last_kind(&c, "breakpoints").unwrap()["breakpoints"],
        json!([{"path": "CHAINR/S00002", "enabled": true}])
    );

    assert_eq!(c.request(json!({"cmd": "start", "machine_id": "m1"})).await["ok"], true);
    c.wait_for(|c| last_kind(c, "breakpoint_hit").is_some() && mode_is(c, "PAUSED")).await;
    assert_eq!(last_kind(&c, "breakpoint_hit").unwrap()["path"], "CHAINR/S00002");
    assert_eq!(next_hold(&mut c, 0).await, "CHAINR/S00002");
    let entered = |c: &Client| -> Vec<String> {
        c.events
            .iter()
            .filter(|e| e["kind"] == "state_entered")
            .map(|e| e["path"].as_str().unwrap().to_string())
            .collect()
    };
    assert!(!entered(&c).contains(&"CHAINR/S00002".to_string()), "the state did not start");

    // one step: the state at the breakpoint runs, the run holds before the next one
    assert_eq!(c.request(json!({"cmd": "step_into", "machine_id": "m1"})).await["ok"], true);
    assert_eq!(next_hold(&mut c, 1).await, "CHAINR/S00003");
    assert_eq!(entered(&c).last().unwrap(), "CHAINR/S00002");

    // one step back: it is taken back
    assert_eq!(c.request(json!({"cmd": "step_back", "machine_id": "m1"})).await["ok"], true);
    assert_eq!(next_hold(&mut c, 2).await, "CHAINR/S00002");
    assert_eq!(last_kind(&c, "stepped_back").unwrap()["path"], "CHAINR/S00002");

    // disabled, the breakpoint no longer holds; resume runs to the end. RAFCON compat (spec 5.12): it goes on
    // with the successor of the state taken back, on the data from before that state: S00003 gets its
    // default (0), and y is 2
    let r = c
        .request(json!({"cmd": "enable_breakpoint", "machine_id": "m1", "path": "CHAINR/S00002", "enabled": false}))
        .await;
    assert_eq!(r["ok"], true, "{r}");
    assert_eq!(c.request(json!({"cmd": "resume", "machine_id": "m1"})).await["ok"], true);
    c.wait_for(|c| mode_is(c, "FINISHED")).await;
    let finished = last_kind(&c, "run_finished").unwrap();
    assert_eq!(finished["outcome"]["name"], "success");
    assert_eq!(finished["outputs"]["y"], 2);
    assert_eq!(entered(&c).iter().filter(|p| *p == "CHAINR/S00002").count(), 1, "S00002 ran once");
    s.shutdown().await;
}

#[tokio::test]
async fn run_to_holds_before_a_state_and_run_only_runs_just_one() {
    let dir = tempfile::tempdir().unwrap();
    let s = chain::serve_chain(dir.path(), 5, EDITOR, chain::execution(Duration::ZERO)).await;
    let mut c = Client::hello(s.addr, EDITOR, None).await;

    let r = c.request(json!({"cmd": "run_to", "machine_id": "m1", "path": "CHAINR/S00003"})).await;
    assert_eq!(r["ok"], true, "{r}");
    assert_eq!(next_hold(&mut c, 0).await, "CHAINR/S00003");
    c.wait_for(|c| mode_is(c, "RUN_TO_SELECTED_STATE")).await;
    // a client connecting now learns from its snapshot where execution holds
    let late = Client::hello(s.addr, EDITOR, None).await;
    let m = &late.snapshots[0]["machines"][0];
    assert_eq!(m["execution"]["held"], json!({"path": "CHAINR/S00003", "breakpoint": false}), "{m}");
    assert_eq!(c.request(json!({"cmd": "stop", "machine_id": "m1"})).await["ok"], true);
    c.wait_for(|c| mode_is(c, "FINISHED")).await;

    let from = c.events.len();
    let r = c.request(json!({"cmd": "run_only", "machine_id": "m1", "path": "CHAINR/S00001"})).await;
    assert_eq!(r["ok"], true, "{r}");
    c.wait_for(|c| c.events[from..].iter().any(|e| e["kind"] == "run_finished")).await;
    let ran: Vec<&str> =
        c.events[from..].iter().filter(|e| e["kind"] == "state_entered").map(|e| e["path"].as_str().unwrap()).collect();
    assert_eq!(ran, ["CHAINR", "CHAINR/S00001"]);

    // run selected: the state runs, then execution holds before its next sibling
    let from = c.events.len();
    let r = c.request(json!({"cmd": "run_selected", "machine_id": "m1", "path": "CHAINR/S00001"})).await;
    assert_eq!(r["ok"], true, "{r}");
    c.wait_for(|c| c.events[from..].iter().any(|e| e["kind"] == "held")).await;
    let held = c.events[from..].iter().find(|e| e["kind"] == "held").unwrap();
    assert_eq!(held["path"], "CHAINR/S00002");
    // after the selected state RAFCON steps over it
    assert!(mode_is(&c, "FORWARD_OVER"));
    assert_eq!(c.request(json!({"cmd": "stop", "machine_id": "m1"})).await["ok"], true);
    s.shutdown().await;
}

#[tokio::test]
async fn control_commands_name_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let s = chain::serve_chain(dir.path(), 3, EDITOR, chain::execution(Duration::ZERO)).await;
    let mut c = Client::hello(s.addr, EDITOR, None).await;
    let r = c.request(json!({"cmd": "pause", "machine_id": "m1"})).await;
    assert_eq!(r["error"]["code"], "not_running", "{r}");
    let r = c.request(json!({"cmd": "run_to", "machine_id": "m1", "path": "CHAINR/NOPE"})).await;
    assert_eq!(r["error"]["code"], "not_found", "{r}");
    let r = c.request(json!({"cmd": "run_to", "machine_id": "m1"})).await;
    assert_eq!(r["error"]["code"], "bad_request", "{r}");
    let r = c.request(json!({"cmd": "add_breakpoint", "machine_id": "m1", "path": 7})).await;
    assert_eq!(r["error"]["code"], "bad_request", "{r}");
    let r = c.request(json!({"cmd": "remove_breakpoint", "machine_id": "m1", "path": "CHAINR/S00001"})).await;
    assert_eq!(r["error"]["code"], "not_found", "{r}");
    let r = c.request(json!({"cmd": "step_into", "machine_id": "nope"})).await;
    assert_eq!(r["error"]["code"], "not_found", "{r}");
    // a step on a stopped machine starts it in the step's mode (as RAFCON), holding before the first state
    let r = c.request(json!({"cmd": "step_over", "machine_id": "m1"})).await;
    assert_eq!(r["ok"], true, "{r}");
    assert_eq!(next_hold(&mut c, 0).await, "CHAINR/S00000");
    c.wait_for(|c| mode_is(c, "FORWARD_OVER")).await;
    let r = c.request(json!({"cmd": "run_only", "machine_id": "m1", "path": "CHAINR/S00001"})).await;
    assert_eq!(r["error"]["code"], "refused", "run only needs a stopped machine: {r}");
    let r = c.request(json!({"cmd": "run_selected", "machine_id": "m1", "path": "CHAINR/S00001"})).await;
    assert_eq!(r["error"]["code"], "refused", "and so does run selected: {r}");
    assert_eq!(c.request(json!({"cmd": "stop", "machine_id": "m1"})).await["ok"], true);
    s.shutdown().await;
}

#[tokio::test]
async fn start_from_history_replays_the_data_of_that_moment_and_holds_before_the_state() {
    let dir = tempfile::tempdir().unwrap();
    let s = chain::serve_chain(dir.path(), 5, EDITOR, chain::execution(Duration::ZERO)).await;
    let mut c = Client::hello(s.addr, EDITOR, None).await;
    let run = c.request(json!({"cmd": "start", "machine_id": "m1"})).await["result"]["run_id"].clone();
    c.wait_for(|c| mode_is(c, "FINISHED")).await;
    let h = c.request(json!({"cmd": "get_history", "machine_id": "m1"})).await;
    let items = h["result"]["items"].as_array().unwrap().clone();
    let call = items
        .iter()
        .find(|it| it["kind"] == "call" && it["call_type"] == "EXECUTE" && it["path"] == "CHAINR/S00003")
        .unwrap();
    assert_eq!(call["inputs"]["x"], 3);

    let from = c.events.len();
    let r =
        c.request(json!({"cmd": "start_from_history", "machine_id": "m1", "run_id": run, "item": call["id"]})).await;
    assert_eq!(r["ok"], true, "{r}");
    c.wait_for(|c| c.events[from..].iter().any(|e| e["kind"] == "held")).await;
    let held = c.events[from..].iter().find(|e| e["kind"] == "held").unwrap().clone();
    assert_eq!(held["path"], "CHAINR/S00003");
    assert_eq!(c.request(json!({"cmd": "resume", "machine_id": "m1"})).await["ok"], true);
    c.wait_for(|c| c.events[from..].iter().any(|e| e["kind"] == "run_finished")).await;
    let entered: Vec<(String, J)> = c.events[from..]
        .iter()
        .filter(|e| e["kind"] == "state_entered")
        .map(|e| (e["path"].as_str().unwrap().to_string(), e["inputs"]["x"].clone()))
        .collect();
    assert_eq!(entered[1..], [("CHAINR/S00003".to_string(), json!(3)), ("CHAINR/S00004".to_string(), json!(4))]);
    assert_eq!(last_kind(&c, "run_finished").unwrap()["outputs"]["y"], 5);

    // only a call of the last run can be started from
    let r = c.request(json!({"cmd": "start_from_history", "machine_id": "m1", "run_id": "r99", "item": 3})).await;
    assert_eq!(r["error"]["code"], "not_found", "{r}");
    let r = c.request(json!({"cmd": "start_from_history", "machine_id": "m1", "item": 0})).await;
    assert_eq!(r["error"]["code"], "bad_request", "the start record is no call: {r}");
    s.shutdown().await;
}

/// Random control commands, in any order and with any fields, while the machine runs and holds.
fn random_control(rng: &mut fastrand::Rng, i: usize) -> J {
    const CMDS: [&str; 16] = [
        "start",
        "stop",
        "pause",
        "resume",
        "step_into",
        "step_over",
        "step_out",
        "step_back",
        "run_to",
        "run_only",
        "run_selected",
        "start_from_history",
        "add_breakpoint",
        "remove_breakpoint",
        "enable_breakpoint",
        "get_history",
    ];
    let paths = [
        json!("CHAINR"),
        json!("CHAINR/S00001"),
        json!("CHAINR/S00003"),
        json!("CHAINR/NOPE"),
        json!(""),
        json!(7),
        J::Null,
    ];
    let mut m = json!({"id": i, "cmd": CMDS[rng.usize(..CMDS.len())], "machine_id": "m1"});
    if rng.bool() {
        m["path"] = paths[rng.usize(..paths.len())].clone();
    }
    if rng.u8(..4) == 0 {
        m["machine_id"] = json!(["m2", "", "m1"][rng.usize(..3)]);
    }
    m["enabled"] = json!(rng.bool());
    m["item"] = [json!(rng.u64(..40)), json!(-1), json!("x"), json!(u64::MAX)][rng.usize(..4)].clone();
    m
}

#[tokio::test]
async fn random_control_commands_never_break_the_server_or_the_engine() {
    let dir = tempfile::tempdir().unwrap();
    let s = chain::serve_chain(dir.path(), 20, EDITOR, chain::execution(Duration::from_millis(1))).await;
    let mut c = Client::hello(s.addr, EDITOR, None).await;
    let mut rng = fastrand::Rng::with_seed(4);
    for i in 0..400 {
        let r = c.request(random_control(&mut rng, i)).await;
        assert!(r["ok"] == true || r["error"]["code"].is_string(), "every command gets a result or an error: {r}");
        if i % 50 == 0 {
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }
    // afterwards the machine still stops, and a fresh run goes to its end with the right result
    for p in ["CHAINR", "CHAINR/S00001", "CHAINR/S00003"] {
        let _ = c.request(json!({"cmd": "remove_breakpoint", "machine_id": "m1", "path": p})).await;
    }
    let mut run = None;
    for _ in 0..100 {
        let _ = c.request(json!({"cmd": "stop", "machine_id": "m1"})).await;
        tokio::time::sleep(Duration::from_millis(50)).await;
        let r = c.request(json!({"cmd": "start", "machine_id": "m1"})).await;
        if r["ok"] == true && r["result"]["run_id"].is_string() {
            run = Some(r["result"]["run_id"].clone());
            break;
        }
    }
    let run = run.expect("a fresh run starts once the old one has ended");
    let finished =
        move |c: &Client| c.events.iter().find(|e| e["kind"] == "run_finished" && e["run_id"] == run).cloned();
    c.wait_for_within(Duration::from_secs(20), |c| finished(c).is_some()).await;
    let done = finished(&c).unwrap();
    assert_eq!(done["outputs"]["y"], 20, "{done}");
    assert_eq!(done["outcome"]["name"], "success", "{done}");
    s.shutdown().await;
}

/// The first state of the chain adds a state to its parent while it runs (as `self.parent.add_state`).
struct Inserter;

impl rafcon_engine::ScriptHost for Inserter {
    fn name(&self) -> &str {
        "inserter"
    }

    fn execute(&self, call: &mut rafcon_engine::ScriptCall<'_>) -> rafcon_engine::ScriptOutcome {
        if call.state.name == "step 0" {
            let mut added = rafcon_model::State::new(rafcon_model::StateType::Execution, "added by a script");
            added.id = rafcon_model::StateId::new("ADDED1");
            let parent = call.path.parent().unwrap();
            let r =
                call.context.edit_machine(rafcon_model::Edit::AddState { parent, state: Box::new(added), index: None });
            call.context
                .log(rafcon_engine::LogLevel::INFO, format!("insert: {}", r.map(|_| "ok").unwrap_or("refused")));
        }
        let x = call.input("x").and_then(rafcon_model::Value::as_i64).unwrap_or(0);
        call.set_output("y", rafcon_model::Value::Int(x + 1));
        rafcon_engine::ScriptOutcome::Returned(rafcon_model::Value::Int(0))
    }
}

#[tokio::test]
async fn edits_made_by_a_running_script_reach_every_client_and_are_nobodys_to_undo() {
    let dir = tempfile::tempdir().unwrap();
    let execution = rafcon_server::engine_exec::EngineExecution::new(
        std::sync::Arc::new(Inserter),
        std::sync::Arc::new(rafcon_engine::GlobalVariableManager::new()),
        rafcon_engine::EngineConfig::default(),
    );
    let s = chain::serve_chain(dir.path(), 3, EDITOR, execution).await;
    let mut c = Client::hello(s.addr, EDITOR, None).await;
    assert_eq!(c.request(json!({"cmd": "start", "machine_id": "m1"})).await["ok"], true);
    c.wait_for(|c| mode_is(c, "FINISHED")).await;
    c.wait_for(|c| last_kind(c, "edit").is_some()).await;
    let edit = last_kind(&c, "edit").unwrap();
    assert_eq!(edit["by"], "script", "{edit}");
    assert_eq!(edit["dirty"], true);
    assert_eq!(last_kind(&c, "run_finished").unwrap()["outputs"]["y"], 3, "the run went on as before");
    let snap = c.request(json!({"cmd": "get_script", "machine_id": "m1", "path": "CHAINR/ADDED1"})).await;
    assert_eq!(snap["ok"], true, "the added state is in the server's machine: {snap}");
    assert_eq!((&edit["undo_count"], &edit["redo_count"]), (&json!(0), &json!(0)), "{edit}");
    let undo = c.request(json!({"cmd": "undo", "machine_id": "m1"})).await;
    assert_eq!(undo["error"]["code"], "nothing_to_undo", "{undo}");
    let kept = c.request(json!({"cmd": "get_script", "machine_id": "m1", "path": "CHAINR/ADDED1"})).await;
    assert_eq!(kept["ok"], true, "the script's edit stays: {kept}");
    s.shutdown().await;
}

#[tokio::test]
async fn a_machine_whose_library_is_not_mounted_is_refused_at_start_as_rafcon_run_refuses_it() {
    let mut tokens = rafcon_server::Tokens::new();
    tokens.add(EDITOR, rafcon_server::Role::Editor);
    let opts = rafcon_server::ServeOptions {
        bind: "127.0.0.1:0".parse().unwrap(),
        tokens,
        machines: vec![common::testdata("rafcon_saved/library_user")],
        workspaces: vec![],
        loader: rafcon_format::Loader::default(),
        save_options: Default::default(),
        execution: Box::new(chain::execution(Duration::ZERO)),
    };
    let s = rafcon_server::start(opts).await.unwrap().0;
    let mut c = Client::hello(s.addr, EDITOR, None).await;
    let r = c.request(json!({"cmd": "start", "machine_id": "m1"})).await;
    assert_eq!(r["error"]["code"], "invalid_machine", "{r}");
    assert!(r["error"]["message"].as_str().unwrap().contains("fixtures/counting_loop"), "{r}");
    assert_eq!(r["error"]["diagnostics"][0]["code"], "library-missing", "{r}");
    assert!(!c.events.iter().any(|e| e["kind"] == "run_started"), "nothing ran");
    // Without the library state the machine is fine again.
    let edit = json!({"cmd": "edit", "machine_id": "m1", "edit": {"op": "remove_state", "path": "LIBUSR/LIBINS"}});
    assert_eq!(c.request(edit).await["ok"], true);
    let r = c.request(json!({"cmd": "start", "machine_id": "m1"})).await;
    assert_eq!(r["error"]["code"], J::Null, "{r}");
    s.shutdown().await;
}
