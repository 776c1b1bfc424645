//! The protocol over real loopback sockets: authentication and roles, snapshots, edits seen by every
//! client, undo/redo, reconnecting without gaps, bad messages answered with errors, files confined.

#![allow(clippy::unwrap_used)]

mod common;

use common::*;
use serde_json::{Value as J, json};

#[tokio::test]
async fn requests_without_a_valid_token_are_refused() {
    let s = server(vec![testdata("rafcon_saved/counting_loop")], vec![]).await;
    let base = format!("http://{}", s.addr);
    let client = reqwest_like_get(&format!("{base}/api/snapshot")).await;
    assert_eq!(client, 401);
    assert_eq!(reqwest_like_get(&format!("{base}/api/snapshot?token=wrong-token-0000000")).await, 401);
    assert_eq!(reqwest_like_get(&format!("{base}/api/snapshot?token={VIEWER}")).await, 200);
    assert_eq!(reqwest_like_get(&format!("{base}/api/health")).await, 200);
    let ws = tokio_tungstenite::connect_async(format!("ws://{}/ws?token=nope", s.addr)).await;
    match ws {
        Err(tokio_tungstenite::tungstenite::Error::Http(resp)) => assert_eq!(resp.status(), 401),
        other => panic!("expected 401, got {:?}", other.map(|_| ())),
    }
    s.shutdown().await;
}

/// A GET over a raw TCP connection, returning the status code.
async fn reqwest_like_get(url: &str) -> u16 {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let rest = url.strip_prefix("http://").unwrap();
    let (host, path) = rest.split_once('/').map(|(h, p)| (h, format!("/{p}"))).unwrap();
    let mut s = tokio::net::TcpStream::connect(host).await.unwrap();
    s.write_all(format!("GET {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n").as_bytes()).await.unwrap();
    let mut buf = Vec::new();
    s.read_to_end(&mut buf).await.unwrap();
    let text = String::from_utf8_lossy(&buf);
    text.split_whitespace().nth(1).unwrap().parse().unwrap()
}

#[tokio::test]
async fn hello_is_answered_with_the_role_and_a_snapshot_of_the_open_machines() {
    let s = server(vec![testdata("rafcon_saved/counting_loop")], vec![]).await;
    let mut c = Client::connect(s.addr, VIEWER).await;
    let r = c.request(json!({"cmd": "ping"})).await;
    assert_eq!(r["error"]["code"], "hello_first");
    let r = c.request(json!({"cmd": "hello", "protocol": 1, "last_seq": null})).await;
    assert_eq!(r["result"]["role"], "viewer");
    c.wait_for(|c| !c.snapshots.is_empty()).await;
    let snap = &c.snapshots[0];
    assert_eq!(snap["resync"], false);
    let m = &snap["machines"][0];
    assert_eq!(m["machine_id"], "m1");
    assert_eq!(m["model"]["root"]["name"], "counting loop");
    assert_eq!(m["execution"]["mode"], "STOPPED");
    assert_eq!(m["execution"]["mode_number"], 2);
    let r = c.request(json!({"cmd": "get_script", "machine_id": "m1", "path": "LOOPRT/COUNTU"})).await;
    assert!(r["result"]["script"].as_str().unwrap().contains("def execute"));
    s.shutdown().await;
}

#[tokio::test]
async fn roles_limit_what_a_connection_may_do() {
    let s = server(vec![testdata("rafcon_saved/counting_loop")], vec![]).await;
    let edit =
        json!({"cmd": "edit", "machine_id": "m1", "edit": {"op": "set_name", "path": "LOOPRT/INITST", "name": "x"}});
    let mut viewer = Client::hello(s.addr, VIEWER, None).await;
    let r = viewer.request(edit.clone()).await;
    assert_eq!(r["error"]["code"], "forbidden", "{r}");
    let r = viewer.request(json!({"cmd": "pause", "machine_id": "m1"})).await;
    assert_eq!(r["error"]["code"], "forbidden");
    let mut operator = Client::hello(s.addr, OPERATOR, None).await;
    assert_eq!(operator.request(edit.clone()).await["error"]["code"], "forbidden");
    let r = operator.request(json!({"cmd": "pause", "machine_id": "m1"})).await;
    assert_ne!(r["error"]["code"], "forbidden", "operators may control execution");
    let mut editor = Client::hello(s.addr, EDITOR, None).await;
    assert_eq!(editor.request(edit).await["ok"], true);
    s.shutdown().await;
}

#[tokio::test]
async fn two_editors_editing_at_once_end_with_the_servers_model() {
    let s = server(vec![testdata("rafcon_saved/counting_loop")], vec![]).await;
    let mut a = Client::hello(s.addr, EDITOR, None).await;
    let mut b = Client::hello(s.addr, EDITOR, None).await;
    let edits_a = (0..10).map(|i| json!({"cmd": "edit", "machine_id": "m1", "edit": {"op": "add_outcome", "path": "LOOPRT/CHECKS", "name": format!("a{i}")}}));
    let edits_b = (0..10).map(|i| json!({"cmd": "edit", "machine_id": "m1", "edit": {"op": "set_name", "path": "LOOPRT/INITST", "name": format!("b{i}")}}));
    let fa = async {
        for e in edits_a {
            assert_eq!(a.request(e).await["ok"], true);
        }
    };
    let fb = async {
        for e in edits_b {
            assert_eq!(b.request(e).await["ok"], true);
        }
    };
    tokio::join!(fa, fb);
    let seq = s.server.hub.seq();
    a.wait_for(|c| c.last_seq >= seq).await;
    b.wait_for(|c| c.last_seq >= seq).await;
    let server_model =
        serde_json::to_value(&*s.server.machines.get("m1").unwrap().lock().unwrap().snapshot().root).unwrap();
    assert_eq!(model_after_events(&a, "m1")["root"], server_model);
    assert_eq!(model_after_events(&b, "m1")["root"], server_model);
    let outcomes = server_model["outcomes"].as_object().unwrap().len();
    assert_eq!(outcomes, 3, "the root untouched");
    assert_eq!(server_model["kind"]["states"]["CHECKS"]["outcomes"].as_object().unwrap().len(), 14);
    // One token without a user and one client name: both clients are one user, with one undo history.
    let r = a.request(json!({"cmd": "undo", "machine_id": "m1"})).await;
    assert_eq!(r["ok"], true, "{r}");
    let r = b.request(json!({"cmd": "undo", "machine_id": "m1"})).await;
    assert_eq!(r["ok"], true);
    let seq = s.server.hub.seq();
    a.wait_for(|c| c.last_seq >= seq).await;
    let server_model =
        serde_json::to_value(&*s.server.machines.get("m1").unwrap().lock().unwrap().snapshot().root).unwrap();
    assert_eq!(model_after_events(&a, "m1")["root"], server_model);
    let last = a.events.last().unwrap();
    assert_eq!(last["kind"], "edit");
    assert_eq!(last["change"], "undo");
    assert_eq!(last["redo_count"], 2);
    s.shutdown().await;
}

#[tokio::test]
async fn a_client_that_reconnects_gets_exactly_the_events_it_missed() {
    let s = server(vec![testdata("rafcon_saved/counting_loop")], vec![]).await;
    let mut watcher = Client::hello(s.addr, VIEWER, None).await;
    let mut editor = Client::hello(s.addr, EDITOR, None).await;
    editor.request(json!({"cmd": "edit", "machine_id": "m1", "edit": {"op": "set_name", "path": "LOOPRT/INITST", "name": "one"}})).await;
    watcher.wait_for(|c| c.events.len() == 1).await;
    let seen = watcher.last_seq;
    watcher.close().await;
    for n in ["two", "three", "four"] {
        editor.request(json!({"cmd": "edit", "machine_id": "m1", "edit": {"op": "set_name", "path": "LOOPRT/INITST", "name": n}})).await;
    }
    let mut back = Client::hello(s.addr, VIEWER, Some(seen)).await;
    back.last_seq = seen;
    back.wait_for(|c| c.events.len() == 3).await;
    assert!(back.snapshots.is_empty(), "no snapshot needed");
    let names: Vec<&str> = back.events.iter().map(|e| e["state"]["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["two", "three", "four"]);
    // Nothing twice: a ping after the replay brings no more events.
    back.request(json!({"cmd": "ping"})).await;
    assert_eq!(back.events.len(), 3);
    s.shutdown().await;
}

#[tokio::test]
async fn a_client_away_too_long_gets_a_flagged_snapshot() {
    let s = server(vec![testdata("rafcon_saved/counting_loop")], vec![]).await;
    for i in 0..(rafcon_server::hub::RING_CAPACITY + 5) {
        s.server.hub.publish(log_event(&i.to_string()), |_| {});
    }
    let mut c = Client::connect(s.addr, VIEWER).await;
    c.request(json!({"cmd": "hello", "protocol": 1, "last_seq": 2})).await;
    c.wait_for(|c| !c.snapshots.is_empty()).await;
    assert_eq!(c.snapshots[0]["resync"], true);
    s.shutdown().await;
}

#[tokio::test]
async fn bad_messages_get_error_replies_and_the_connection_stays_usable() {
    let s = server(vec![testdata("rafcon_saved/counting_loop")], vec![]).await;
    let mut c = Client::hello(s.addr, EDITOR, None).await;
    let cases = [
        ("{not json", "bad_request"),
        ("[1, 2]", "bad_request"),
        ("{\"id\": 5}", "bad_request"),
        ("{\"id\": 6, \"cmd\": \"format_disk\"}", "unknown_command"),
        ("{\"id\": 7, \"cmd\": \"edit\", \"machine_id\": \"m1\", \"edit\": {\"op\": \"explode\"}}", "bad_request"),
        (
            "{\"id\": 8, \"cmd\": \"edit\", \"machine_id\": \"m9\", \"edit\": {\"op\": \"remove_state\", \"path\": \"A/B\"}}",
            "not_found",
        ),
        (
            "{\"id\": 9, \"cmd\": \"edit\", \"machine_id\": \"m1\", \"edit\": {\"op\": \"remove_state\", \"path\": \"LOOPRT/NOPE\"}}",
            "edit_refused",
        ),
        ("{\"id\": 10, \"cmd\": \"get_script\", \"machine_id\": \"m1\", \"path\": \"//\"}", "bad_request"),
        ("{\"id\": {\"x\": 1}, \"cmd\": \"ping\"}", "bad_request"),
        ("{\"id\": 11, \"cmd\": \"hello\"}", "bad_request"),
    ];
    for (text, code) in cases {
        c.send_text(text).await;
        let reply = loop {
            let v = c.recv().await.expect("the connection stays open");
            if v["type"] == "reply" {
                break v;
            }
        };
        assert_eq!(reply["ok"], false, "{text}");
        assert_eq!(reply["error"]["code"], code, "{text}: {reply}");
    }
    let big = format!("{{\"id\": 12, \"cmd\": \"ping\", \"pad\": \"{}\"}}", "x".repeat(17 * 1024 * 1024));
    c.send_text(&big).await;
    let r = c.reply_for(J::Null).await;
    assert_eq!(r["error"]["code"], "too_large");
    assert_eq!(c.request(json!({"cmd": "ping"})).await["ok"], true, "still usable");
    s.shutdown().await;
}

#[tokio::test]
async fn machines_are_saved_opened_and_closed_inside_the_allowed_folders_only() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("counting_loop");
    copy_dir(&testdata("rafcon_saved/counting_loop"), &m);
    let ws = dir.path().join("workspace");
    std::fs::create_dir_all(&ws).unwrap();
    let s = server(vec![m.clone()], vec![ws.clone()]).await;
    let mut c = Client::hello(s.addr, EDITOR, None).await;
    c.request(json!({"cmd": "edit", "machine_id": "m1", "edit": {"op": "set_name", "path": "LOOPRT/INITST", "name": "Start here"}})).await;
    let r = c.request(json!({"cmd": "close_machine", "machine_id": "m1"})).await;
    assert_eq!(r["error"]["code"], "unsaved_changes");
    let r = c.request(json!({"cmd": "save_machine", "machine_id": "m1"})).await;
    assert_eq!(r["ok"], true, "{r}");
    assert!(m.join("Start_here_INITST/core_data.json").is_file(), "renamed folder written");
    assert!(!m.join("Init_INITST").exists(), "old folder removed");
    let copy = ws.join("copy");
    let r = c.request(json!({"cmd": "save_machine_as", "machine_id": "m1", "path": copy})).await;
    assert_eq!(r["ok"], true, "{r}");
    assert!(copy.join("statemachine.json").is_file());
    let r =
        c.request(json!({"cmd": "save_machine_as", "machine_id": "m1", "path": "/tmp/outside-of-everything"})).await;
    assert_eq!(r["error"]["code"], "forbidden_path");
    let r = c.request(json!({"cmd": "open_machine", "path": "/etc"})).await;
    assert_eq!(r["error"]["code"], "forbidden_path");
    // The folders a file dialog may show.
    let r = c.request(json!({"cmd": "list_folder"})).await;
    assert_eq!(r["result"]["roots"].as_array().map(Vec::len), Some(2), "{r}");
    let r = c.request(json!({"cmd": "list_folder", "path": ws})).await;
    let folders = r["result"]["folders"].as_array().unwrap();
    assert_eq!(folders.len(), 1);
    assert_eq!((folders[0]["name"].as_str(), folders[0]["is_machine"].as_bool()), (Some("copy"), Some(true)));
    assert_eq!(c.request(json!({"cmd": "list_folder", "path": "/"})).await["error"]["code"], "forbidden_path");
    let r = c.request(json!({"cmd": "open_machine", "path": copy})).await;
    assert_eq!(r["result"]["already_open"], true, "saving as moves the machine to its new folder: {r}");
    let r = c.request(json!({"cmd": "open_machine", "path": m})).await;
    assert_eq!(r["result"]["machine_id"], "m2", "{r}");
    let r = c.request(json!({"cmd": "new_machine", "name": "fresh"})).await;
    let id = r["result"]["machine_id"].as_str().unwrap().to_string();
    let r = c.request(json!({"cmd": "save_machine", "machine_id": id})).await;
    assert_eq!(r["ok"], false, "a new machine needs save_machine_as");
    c.wait_for(|c| c.events.iter().any(|e| e["kind"] == "machine_opened" && e["machine_id"] == id.as_str())).await;
    assert_eq!(c.request(json!({"cmd": "close_machine", "machine_id": "m2"})).await["ok"], true);
    c.wait_for(|c| c.events.iter().any(|e| e["kind"] == "machine_closed")).await;
    s.shutdown().await;
}

#[tokio::test]
async fn the_automatic_layout_of_a_machine_opened_without_one_keeps_it_saved() {
    let s = server(vec![testdata("rafcon_saved/counting_loop")], vec![]).await;
    let mut c = Client::hello(s.addr, EDITOR, None).await;
    let meta =
        json!({"gui": {"editor_gaphas": {"rel_pos": {"__jsonqualname__": "builtins.tuple", "items": [10.0, 20.0]}}}});
    let layout = json!({"cmd": "edit", "machine_id": "m1", "layout": true,
        "edit": {"op": "set_meta", "path": "LOOPRT/INITST", "meta": meta}});
    assert_eq!(c.request(layout.clone()).await["ok"], true);
    c.wait_for(|c| c.events.iter().any(|e| e["kind"] == "edit")).await;
    let last_edit = |c: &Client| c.events.iter().rev().find(|e| e["kind"] == "edit").cloned().unwrap();
    assert_eq!(last_edit(&c)["dirty"], false, "the layout alone leaves the machine saved");
    assert_eq!(last_edit(&c)["undo_count"], 1, "and it can be undone");
    // an ordinary edit makes it unsaved; a layout edit then does not make it saved again
    let rename =
        json!({"cmd": "edit", "machine_id": "m1", "edit": {"op": "set_name", "path": "LOOPRT/INITST", "name": "x"}});
    assert_eq!(c.request(rename).await["ok"], true);
    assert_eq!(c.request(layout).await["ok"], true);
    c.wait_for(|c| c.events.iter().filter(|e| e["kind"] == "edit").count() == 3).await;
    assert_eq!(last_edit(&c)["dirty"], true);
    s.shutdown().await;
}

#[tokio::test]
async fn the_snapshot_lists_each_machines_problems_and_edits_keep_them_current() {
    let s = server(vec![testdata("rafcon_saved/library_user"), testdata("rafcon_saved/counting_loop")], vec![]).await;
    let mut c = Client::hello(s.addr, EDITOR, None).await;
    let machines = c.snapshots[0]["machines"].as_array().unwrap().clone();
    let problems = |name: &str| {
        let m = machines.iter().find(|m| m["model"]["root"]["name"] == name).unwrap();
        (m["machine_id"].as_str().unwrap().to_string(), m["problems"].as_array().unwrap().clone())
    };
    // What the files showed: this server mounts no library roots.
    let (_, user) = problems("uses a library");
    assert_eq!(user.len(), 1, "{user:?}");
    assert_eq!(user[0]["code"], "library-missing");
    assert_eq!(user[0]["severity"], "error");
    assert_eq!(user[0]["state_path"], "LIBUSR/LIBINS");
    let (id, counting) = problems("counting loop");
    assert_eq!(counting, Vec::<J>::new());
    // A new outcome nothing leads on from: a warning, in a `problems` event.
    let add = json!({"cmd": "edit", "machine_id": id, "edit": {"op": "add_outcome", "path": "LOOPRT/CHECKS", "name": "later"}});
    assert_eq!(c.request(add).await["ok"], true);
    let last_problems =
        |c: &Client| c.events.iter().rev().find(|e| e["kind"] == "problems" && e["machine_id"] == id).cloned();
    c.wait_for(|c| last_problems(c).is_some()).await;
    let p = last_problems(&c).unwrap()["problems"].as_array().unwrap().clone();
    assert_eq!(p.len(), 1, "{p:?}");
    assert_eq!((p[0]["code"].as_str(), p[0]["severity"].as_str()), (Some("outcome-unconnected"), Some("warning")));
    assert_eq!(p[0]["state_path"], "LOOPRT/CHECKS");
    assert!(p[0]["message"].as_str().unwrap().contains("later"), "{}", p[0]["message"]);
    // Undone, the list is empty again; a client connecting now finds it so in its snapshot.
    assert_eq!(c.request(json!({"cmd": "undo", "machine_id": id})).await["ok"], true);
    c.wait_for(|c| last_problems(c).is_some_and(|e| e["problems"] == json!([]))).await;
    let late = Client::hello(s.addr, VIEWER, None).await;
    let m = late.snapshots[0]["machines"].as_array().unwrap().iter().find(|m| m["machine_id"] == id).unwrap().clone();
    assert_eq!(m["problems"], json!([]));
    s.shutdown().await;
}
