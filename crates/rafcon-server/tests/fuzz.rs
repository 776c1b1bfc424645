//! Arbitrary messages thrown at the server: every one is answered, the server and the other clients go on,
//! and the model stays valid.

#![allow(clippy::unwrap_used)]

mod common;

use common::*;
use serde_json::{Value as J, json};

/// A random JSON value; biased towards the shapes the protocol uses.
fn value(rng: &mut fastrand::Rng, depth: u32) -> J {
    let words = [
        "m1",
        "m2",
        "LOOPRT",
        "LOOPRT/COUNTU",
        "LOOPRT/CHECKS",
        "COUNTU",
        "CHECKS",
        "INITST",
        "input",
        "output",
        "scoped",
        "int",
        "",
        "x",
        "/",
        "a/b",
        "success",
        "aborted",
    ];
    match rng.u32(0..if depth > 2 { 5 } else { 8 }) {
        0 => J::Null,
        1 => json!(rng.bool()),
        2 => json!(rng.i64(-3..5)),
        3 => json!(rng.f64() * 1e6),
        4 => json!(words[rng.usize(..words.len())]),
        5 => J::Array((0..rng.usize(0..4)).map(|_| value(rng, depth + 1)).collect()),
        _ => {
            let keys = [
                "op",
                "path",
                "parent",
                "container",
                "id",
                "name",
                "kind",
                "data_type",
                "default_value",
                "from_state",
                "from_outcome",
                "to_state",
                "to_outcome",
                "from_key",
                "to_key",
                "state",
                "edits",
                "machine_id",
            ];
            let mut m = serde_json::Map::new();
            for _ in 0..rng.usize(0..6) {
                m.insert(keys[rng.usize(..keys.len())].to_string(), value(rng, depth + 1));
            }
            J::Object(m)
        }
    }
}

const KINDS: [&str; 3] = ["input", "output", "scoped"];

fn command(rng: &mut fastrand::Rng, i: usize) -> String {
    let cmds = [
        "edit",
        "undo",
        "redo",
        "get_script",
        "ping",
        "set_script",
        "pause",
        "list_libraries",
        "insert_library",
        "open_machine",
        "new_machine",
        "bogus",
    ];
    let ops = [
        "add_state",
        "remove_state",
        "set_name",
        "add_outcome",
        "remove_outcome",
        "add_port",
        "remove_port",
        "add_transition",
        "remove_transition",
        "add_data_flow",
        "set_port_default",
        "group",
        "ungroup",
        "change_state_type",
        "batch",
        "set_meta",
    ];
    let paths = ["LOOPRT", "LOOPRT/COUNTU", "LOOPRT/CHECKS", "LOOPRT/INITST"];
    let path = paths[rng.usize(..paths.len())];
    match rng.u32(0..10) {
        // Plausible edits, so that many apply and later garbage meets a changed model.
        7 => json!({"id": i, "cmd": "edit", "machine_id": "m1", "edit": {"op": "set_name", "path": path, "name": format!("n{}", rng.u8(..))}}).to_string(),
        8 => json!({"id": i, "cmd": "edit", "machine_id": "m1", "edit": {"op": "add_outcome", "path": path, "name": format!("o{}", rng.u8(..))}}).to_string(),
        9 => json!({"id": i, "cmd": "edit", "machine_id": "m1", "edit": {"op": "add_port", "path": path, "kind": KINDS[rng.usize(..3)], "name": format!("p{}", rng.u8(..)), "data_type": "int", "default_value": rng.i64(-2..3)}}).to_string(),
        0 => String::from_utf8_lossy(&(0..rng.usize(0..40)).map(|_| rng.u8(..)).collect::<Vec<_>>()).to_string(),
        1 => value(rng, 0).to_string(),
        _ => {
            let mut m = value(rng, 1);
            if !m.is_object() {
                m = json!({});
            }
            m["id"] = json!(i);
            m["cmd"] = json!(cmds[rng.usize(..cmds.len())]);
            if rng.bool() {
                m["machine_id"] = json!("m1");
            }
            if m["cmd"] == "edit" {
                let mut e = value(rng, 1);
                if !e.is_object() {
                    e = json!({});
                }
                e["op"] = json!(ops[rng.usize(..ops.len())]);
                m["edit"] = e;
            }
            m.to_string()
        }
    }
}

#[tokio::test]
async fn arbitrary_messages_never_break_the_server() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("counting_loop");
    copy_dir(&testdata("rafcon_saved/counting_loop"), &m);
    let s = server(vec![m], vec![]).await;
    let mut attacker = Client::hello(s.addr, EDITOR, None).await;
    let mut bystander = Client::hello(s.addr, VIEWER, None).await;
    // Another seed explores other sequences: RAFCON_FUZZ_SEED=N cargo test -p rafcon-server --test fuzz
    let seed = std::env::var("RAFCON_FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(7);
    let mut rng = fastrand::Rng::with_seed(seed);
    let mut applied = 0;
    for i in 0..1500 {
        let text = command(&mut rng, i);
        attacker.send_text(&text).await;
        // Every message is answered (garbage with id null).
        let reply = loop {
            let v = attacker.recv().await.expect("the server answers and stays up");
            if v["type"] == "reply" {
                break v;
            }
        };
        if reply["ok"] == true && text.contains("\"edit\"") {
            applied += 1;
        }
    }
    assert!(applied > 10, "some random edits apply ({applied})");
    let mut rules = Vec::new();
    let sm = s.server.machines.get("m1").map(|e| e.lock().unwrap().snapshot());
    if let Some(sm) = sm {
        rafcon_model::rules::check_tree(&sm.root, &sm.root_path(), &mut rules);
        assert!(rules.is_empty(), "the model stays valid: {rules:#?}");
    }
    assert_eq!(bystander.request(json!({"cmd": "ping"})).await["ok"], true, "other clients are unaffected");
    let fresh = Client::hello(s.addr, VIEWER, None).await;
    assert_eq!(fresh.snapshots.len(), 1);
    s.shutdown().await;
}
