//! Undo and redo per user over real sockets (docs/protocol.md section 6, "Undo and redo per user"): each
//! user undoes their own edits in their own order, beneath other users' later edits; an undo a later edit
//! makes impossible is refused with `undo_conflict` and changes nothing; the modification history names the
//! user and the states by name.

#![allow(clippy::unwrap_used)]

mod common;

use common::{Client, EDITOR, testdata};
use rafcon_server::{Role, ServeOptions, Tokens};
use serde_json::{Value as J, json};

const ADA: &str = "ada-token-0123456789abc";
const BOB: &str = "bob-token-0123456789abc";

/// A server with the counting loop open and two named editors, Ada and Bob, besides an unnamed editor token.
async fn server() -> rafcon_server::Running {
    let mut tokens = Tokens::new();
    tokens.add_user(ADA, Role::Editor, Some("Ada".into()));
    tokens.add_user(BOB, Role::Editor, Some("Bob".into()));
    tokens.add(EDITOR, Role::Editor);
    let opts = ServeOptions {
        bind: "127.0.0.1:0".parse().unwrap(),
        tokens,
        machines: vec![testdata("rafcon_saved/counting_loop")],
        workspaces: vec![],
        loader: rafcon_format::Loader::default(),
        save_options: Default::default(),
        execution: Box::new(rafcon_server::NoExecution),
    };
    rafcon_server::start(opts).await.unwrap().0
}

fn edit(e: J) -> J {
    json!({"cmd": "edit", "machine_id": "m1", "edit": e})
}

fn rename(path: &str, name: &str) -> J {
    edit(json!({"op": "set_name", "path": path, "name": name}))
}

fn add_state(id: &str, name: &str) -> J {
    let outcomes = json!({"0": {"id": 0, "name": "success"}, "-1": {"id": -1, "name": "aborted"}, "-2": {"id": -2, "name": "preempted"}});
    let state = json!({"id": id, "name": name, "description": null, "outcomes": outcomes, "input_data_ports": {},
        "output_data_ports": {}, "semantic_data": {}, "meta": {}, "kind": {"type": "execution", "script": ""}});
    edit(json!({"op": "add_state", "parent": "LOOPRT", "state": state}))
}

async fn undo(c: &mut Client) -> J {
    c.request(json!({"cmd": "undo", "machine_id": "m1"})).await
}

async fn redo(c: &mut Client) -> J {
    c.request(json!({"cmd": "redo", "machine_id": "m1"})).await
}

/// The server's model of m1 as JSON.
fn model(s: &rafcon_server::Running) -> J {
    serde_json::to_value(&*s.server.machines.get("m1").unwrap().lock().unwrap().snapshot().root).unwrap()
}

fn last_edit(c: &Client) -> J {
    c.events.iter().rev().find(|e| e["kind"] == "edit").cloned().expect("an edit event")
}

#[tokio::test]
async fn a_users_undo_takes_back_their_own_edit_and_keeps_another_users_later_one() {
    let s = server().await;
    let mut ada = Client::hello(s.addr, ADA, None).await;
    let mut bob = Client::hello(s.addr, BOB, None).await;
    assert_eq!(ada.request(rename("LOOPRT/INITST", "Start")).await["ok"], true);
    let r = bob.request(add_state("BOBSST", "Bob's state")).await;
    assert_eq!(r["ok"], true, "{r}");

    let r = undo(&mut ada).await;
    assert_eq!(r["result"]["description"], "rename \"counting loop/Init\" to \"Start\"", "{r}");
    let m = model(&s);
    assert_eq!(m["kind"]["states"]["INITST"]["name"], "Init", "Ada's rename is undone");
    assert_eq!(m["kind"]["states"]["BOBSST"]["name"], "Bob's state", "Bob's later state stays");
    let e = last_edit(&ada);
    assert_eq!(
        (&e["change"], &e["by"], &e["undo_count"], &e["redo_count"]),
        (&json!("undo"), &json!("Ada"), &json!(0), &json!(1))
    );
    // Every client's copy follows the server's model, also after an undo beneath a later edit.
    let seq = s.server.hub.seq();
    bob.wait_for(|c| c.last_seq >= seq).await;
    assert_eq!(common::model_after_events(&bob, "m1")["root"], m);

    let r = undo(&mut bob).await;
    assert_eq!(r["result"]["description"], "add ExecutionState \"Bob's state\" to \"counting loop\"", "{r}");
    assert!(model(&s)["kind"]["states"].get("BOBSST").is_none(), "Bob's undo removes Bob's state");
    assert_eq!(undo(&mut bob).await["error"]["code"], "nothing_to_undo", "Ada's edit is not Bob's to undo");

    assert_eq!(redo(&mut ada).await["ok"], true);
    assert_eq!(model(&s)["kind"]["states"]["INITST"]["name"], "Start", "Ada redoes her own edit");
    assert_eq!(redo(&mut ada).await["error"]["code"], "nothing_to_redo");
    s.shutdown().await;
}

#[tokio::test]
async fn an_undo_whose_state_another_user_removed_is_refused_naming_the_state_and_changes_nothing() {
    let s = server().await;
    let mut ada = Client::hello(s.addr, ADA, None).await;
    let mut bob = Client::hello(s.addr, BOB, None).await;
    assert_eq!(ada.request(rename("LOOPRT/COUNTU", "Count")).await["ok"], true);
    assert_eq!(bob.request(edit(json!({"op": "remove_state", "path": "LOOPRT/COUNTU"}))).await["ok"], true);
    let before = model(&s);
    let seq = s.server.hub.seq();

    let r = undo(&mut ada).await;
    assert_eq!(r["error"]["code"], "undo_conflict", "{r}");
    let message = r["error"]["message"].as_str().unwrap();
    assert!(message.contains("\"counting loop/Count up\"") && message.contains("Bob"), "{message}");
    assert_eq!(model(&s), before, "nothing is half-applied");
    assert_eq!(s.server.hub.seq(), seq, "and nothing is announced");

    // Once Bob takes his removal back, Ada's edit is hers to undo again.
    assert_eq!(undo(&mut bob).await["ok"], true);
    assert_eq!(undo(&mut ada).await["ok"], true);
    assert_eq!(model(&s)["kind"]["states"]["COUNTU"]["name"], "Count up");
    s.shutdown().await;
}

#[tokio::test]
async fn an_undo_a_later_edit_of_another_user_depends_on_is_refused() {
    let s = server().await;
    let mut ada = Client::hello(s.addr, ADA, None).await;
    let mut bob = Client::hello(s.addr, BOB, None).await;
    assert_eq!(ada.request(add_state("ADASST", "Ada's state")).await["ok"], true);
    assert_eq!(bob.request(rename("LOOPRT/ADASST", "renamed by Bob")).await["ok"], true);
    let before = model(&s);
    let r = undo(&mut ada).await;
    assert_eq!(r["error"]["code"], "undo_conflict", "{r}");
    let message = r["error"]["message"].as_str().unwrap();
    assert!(message.contains("Bob's later edit (rename \"counting loop/Ada's state\""), "{message}");
    assert_eq!(model(&s), before);
    s.shutdown().await;
}

#[tokio::test]
async fn a_new_edit_clears_only_its_own_users_redo_list() {
    let s = server().await;
    let mut ada = Client::hello(s.addr, ADA, None).await;
    let mut bob = Client::hello(s.addr, BOB, None).await;
    assert_eq!(ada.request(rename("LOOPRT/INITST", "Start")).await["ok"], true);
    assert_eq!(undo(&mut ada).await["ok"], true);
    assert_eq!(bob.request(rename("LOOPRT/COUNTU", "Count")).await["ok"], true);
    let e = last_edit(&bob);
    assert_eq!((&e["by"], &e["undo_count"], &e["redo_count"]), (&json!("Bob"), &json!(1), &json!(0)), "Bob's counts");
    assert_eq!(redo(&mut ada).await["ok"], true, "Bob's edit leaves Ada's redo list");
    assert_eq!(undo(&mut ada).await["ok"], true);
    assert_eq!(ada.request(rename("LOOPRT/CHECKS", "Done?")).await["ok"], true);
    assert_eq!(redo(&mut ada).await["error"]["code"], "nothing_to_redo", "her own new edit clears it");
    s.shutdown().await;
}

#[tokio::test]
async fn a_redo_that_no_longer_applies_is_refused_naming_the_edit() {
    let s = server().await;
    let mut ada = Client::hello(s.addr, ADA, None).await;
    let mut bob = Client::hello(s.addr, BOB, None).await;
    assert_eq!(ada.request(rename("LOOPRT/COUNTU", "Count")).await["ok"], true);
    assert_eq!(undo(&mut ada).await["ok"], true);
    assert_eq!(bob.request(edit(json!({"op": "remove_state", "path": "LOOPRT/COUNTU"}))).await["ok"], true);
    let before = model(&s);
    let r = redo(&mut ada).await;
    assert_eq!(r["error"]["code"], "edit_refused", "{r}");
    let message = r["error"]["message"].as_str().unwrap();
    assert!(message.starts_with("cannot redo rename \"counting loop/Count up\" to \"Count\""), "{message}");
    assert_eq!(model(&s), before);
    s.shutdown().await;
}

#[tokio::test]
async fn the_snapshot_carries_the_receivers_own_lists_and_everyones_modifications_by_name() {
    let s = server().await;
    let mut ada = Client::hello(s.addr, ADA, None).await;
    let mut bob = Client::hello(s.addr, BOB, None).await;
    assert_eq!(ada.request(rename("LOOPRT/INITST", "Start")).await["ok"], true);
    assert_eq!(bob.request(rename("LOOPRT/COUNTU", "Count")).await["ok"], true);
    assert_eq!(ada.request(rename("LOOPRT/CHECKS", "Done?")).await["ok"], true);
    assert_eq!(undo(&mut ada).await["ok"], true);

    let mut later = Client::connect(s.addr, ADA).await;
    let welcome = later.request(json!({"cmd": "hello", "protocol": 1, "client": "another tab"})).await;
    assert_eq!(welcome["result"]["user"], "Ada", "the token's user, not hello's client");
    later.wait_for(|c| !c.snapshots.is_empty()).await;
    let m = &later.snapshots[0]["machines"][0];
    assert_eq!(m["undo"], json!(["rename \"counting loop/Init\" to \"Start\""]));
    assert_eq!(m["redo"], json!(["rename \"counting loop/Done? (n ≥ limit)\" to \"Done?\""]));
    let by: Vec<(&str, &str)> = m["modifications"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| (x["by"].as_str().unwrap(), x["description"].as_str().unwrap()))
        .collect();
    assert_eq!(
        by,
        [
            ("Ada", "rename \"counting loop/Init\" to \"Start\""),
            ("Bob", "rename \"counting loop/Count up\" to \"Count\"")
        ]
    );
    // The undo event took out the entry the redo brings back, with its id.
    let undone = last_edit(&ada)["entry"].clone();
    assert_eq!(redo(&mut later).await["ok"], true, "another tab of Ada redoes Ada's edit");
    assert_eq!(last_edit(&later)["entry"], undone);
    s.shutdown().await;
}

#[tokio::test]
async fn a_session_of_a_token_without_a_user_is_the_user_its_hello_names() {
    let s = server().await;
    let hello = |name: &'static str| async move {
        let mut c = Client::connect(s.addr, EDITOR).await;
        let r = c.request(json!({"cmd": "hello", "protocol": 1, "client": name})).await;
        assert_eq!(r["result"]["user"], name);
        c.wait_for(|c| !c.snapshots.is_empty()).await;
        c
    };
    let mut one = hello("tab one").await;
    let mut two = hello("tab two").await;
    assert_eq!(one.request(rename("LOOPRT/INITST", "Start")).await["ok"], true);
    assert_eq!(undo(&mut two).await["error"]["code"], "nothing_to_undo");
    assert_eq!(last_edit(&one)["by"], "tab one");
    assert_eq!(undo(&mut one).await["ok"], true);
    s.shutdown().await;
}
