//! Attacks on the server (issue #11) over real sockets and real files: symbolic links out of the allowed
//! folders (plain, in a library root, a symlinked parent, a link made after the machine was opened),
//! resuming after a server restart, a mistyped run id, and a flood of log lines.

#![allow(clippy::unwrap_used)]

#[path = "common/chain.rs"]
mod chain;
mod common;

use common::*;
use serde_json::{Value as J, json};
use std::os::unix::fs::symlink;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A temporary folder with a workspace (allowed) and a folder outside it holding a "secret" state folder.
struct Places {
    _tmp: tempfile::TempDir,
    ws: PathBuf,
    outside: PathBuf,
}

fn places() -> Places {
    let tmp = tempfile::tempdir().unwrap();
    let base = std::fs::canonicalize(tmp.path()).unwrap();
    let ws = base.join("workspace");
    let outside = base.join("outside");
    std::fs::create_dir_all(&ws).unwrap();
    copy_dir(&testdata("rafcon_saved/counting_loop"), &outside.join("machine"));
    std::fs::write(outside.join("machine/Count_up_COUNTU/script.py"), "SECRET = 'outside'\n").unwrap();
    Places { _tmp: tmp, ws, outside }
}

fn counting_loop_in(dir: &Path) -> PathBuf {
    let m = dir.join("counting_loop");
    copy_dir(&testdata("rafcon_saved/counting_loop"), &m);
    m
}

async fn editor(s: &rafcon_server::Running) -> Client {
    Client::hello(s.addr, EDITOR, None).await
}

#[tokio::test]
async fn a_machine_whose_state_folder_links_outside_cannot_be_opened_nor_its_script_read() {
    let p = places();
    let m = counting_loop_in(&p.ws);
    std::fs::remove_dir_all(m.join("Count_up_COUNTU")).unwrap();
    symlink(p.outside.join("machine/Count_up_COUNTU"), m.join("Count_up_COUNTU")).unwrap();
    let s = server(vec![], vec![p.ws.clone()]).await;
    let mut c = editor(&s).await;
    let r = c.request(json!({"cmd": "open_machine", "path": m})).await;
    assert_eq!(r["error"]["code"], "forbidden_path", "{r}");
    assert!(r["error"]["message"].as_str().unwrap().contains("symbolic link"), "{r}");
    assert!(!r.to_string().contains("SECRET"), "nothing of the file outside is sent");
    s.shutdown().await;
}

#[tokio::test]
async fn a_script_file_that_links_outside_is_refused_and_one_that_links_inside_is_fine() {
    let p = places();
    let m = counting_loop_in(&p.ws);
    let script = m.join("Count_up_COUNTU/script.py");
    std::fs::rename(&script, p.ws.join("kept_script.py")).unwrap();
    symlink(p.ws.join("kept_script.py"), &script).unwrap();
    let s = server(vec![], vec![p.ws.clone()]).await;
    let mut c = editor(&s).await;
    let r = c.request(json!({"cmd": "open_machine", "path": m})).await;
    assert_eq!(r["ok"], true, "a link inside the allowed folders is followed: {r}");
    std::fs::remove_file(&script).unwrap();
    symlink(p.outside.join("machine/Count_up_COUNTU/script.py"), &script).unwrap();
    let r = c.request(json!({"cmd": "open_machine", "path": m})).await;
    assert_eq!(r["result"]["already_open"], true, "{r}");
    let r = c.request(json!({"cmd": "close_machine", "machine_id": "m1"})).await;
    assert_eq!(r["ok"], true, "{r}");
    let r = c.request(json!({"cmd": "open_machine", "path": m})).await;
    assert_eq!(r["error"]["code"], "forbidden_path", "{r}");
    s.shutdown().await;
}

#[tokio::test]
async fn a_machine_given_at_start_with_a_link_outside_is_refused() {
    let p = places();
    let m = counting_loop_in(&p.ws);
    symlink(&p.outside, m.join("Count_up_COUNTU/data")).unwrap();
    let mut tokens = rafcon_server::Tokens::new();
    tokens.add(EDITOR, rafcon_server::Role::Editor);
    let opts = rafcon_server::ServeOptions {
        bind: "127.0.0.1:0".parse().unwrap(),
        tokens,
        machines: vec![m.clone()],
        workspaces: vec![],
        loader: rafcon_format::Loader::default(),
        save_options: Default::default(),
        execution: Box::new(rafcon_server::NoExecution),
    };
    let err = rafcon_server::start(opts).await.map(|_| ()).unwrap_err();
    assert!(matches!(err, rafcon_server::ServeError::Forbidden(..)), "{err}");
    // The same folder allowed as a workspace: the link leads inside now.
    let opts = rafcon_server::ServeOptions {
        bind: "127.0.0.1:0".parse().unwrap(),
        tokens: rafcon_server::Tokens::new(),
        machines: vec![m],
        workspaces: vec![p.outside.clone()],
        loader: rafcon_format::Loader::default(),
        save_options: Default::default(),
        execution: Box::new(rafcon_server::NoExecution),
    };
    let (running, _) = rafcon_server::start(opts).await.unwrap();
    running.shutdown().await;
}

#[tokio::test]
async fn saving_never_writes_through_a_link_made_after_the_machine_was_opened() {
    let p = places();
    let m = counting_loop_in(&p.ws);
    let s = server(vec![], vec![p.ws.clone()]).await;
    let mut c = editor(&s).await;
    assert_eq!(c.request(json!({"cmd": "open_machine", "path": m})).await["ok"], true);
    // Between the checks of opening and the save, a state folder becomes a link to a folder outside.
    std::fs::remove_dir_all(m.join("Count_up_COUNTU")).unwrap();
    symlink(p.outside.join("machine/Count_up_COUNTU"), m.join("Count_up_COUNTU")).unwrap();
    let before = std::fs::read(p.outside.join("machine/Count_up_COUNTU/script.py")).unwrap();
    let r = c.request(json!({"cmd": "save_machine", "machine_id": "m1"})).await;
    assert_eq!(r["error"]["code"], "forbidden_path", "{r}");
    assert!(r["error"]["message"].as_str().unwrap().contains("symbolic link"), "{r}");
    assert_eq!(std::fs::read(p.outside.join("machine/Count_up_COUNTU/script.py")).unwrap(), before);
    // A file replaced by a link is refused as well.
    std::fs::remove_file(m.join("Count_up_COUNTU")).unwrap();
    copy_dir(&testdata("rafcon_saved/counting_loop/Count_up_COUNTU"), &m.join("Count_up_COUNTU"));
    std::fs::remove_file(m.join("core_data.json")).unwrap();
    symlink(p.outside.join("machine/core_data.json"), m.join("core_data.json")).unwrap();
    let outside_root = std::fs::read(p.outside.join("machine/core_data.json")).unwrap();
    let r = c.request(json!({"cmd": "save_machine", "machine_id": "m1"})).await;
    assert_eq!(r["error"]["code"], "forbidden_path", "{r}");
    assert_eq!(std::fs::read(p.outside.join("machine/core_data.json")).unwrap(), outside_root);
    // Without links it saves.
    std::fs::remove_file(m.join("core_data.json")).unwrap();
    let r = c.request(json!({"cmd": "save_machine", "machine_id": "m1"})).await;
    assert_eq!(r["ok"], true, "{r}");
    assert!(m.join("core_data.json").is_file());
    s.shutdown().await;
}

#[tokio::test]
async fn a_parent_folder_swapped_for_a_link_is_not_followed_when_saving() {
    let p = places();
    let sub = p.ws.join("project");
    std::fs::create_dir_all(&sub).unwrap();
    let m = counting_loop_in(&sub);
    let s = server(vec![], vec![p.ws.clone()]).await;
    let mut c = editor(&s).await;
    assert_eq!(c.request(json!({"cmd": "open_machine", "path": m})).await["ok"], true);
    // `project` now leads outside, where a machine of the same name waits to be overwritten.
    std::fs::rename(&sub, p.ws.join("project_moved")).unwrap();
    copy_dir(&testdata("rafcon_saved/counting_loop"), &p.outside.join("counting_loop"));
    symlink(&p.outside, &sub).unwrap();
    std::fs::write(p.outside.join("counting_loop/statemachine.json"), "precious").unwrap();
    let r = c.request(json!({"cmd": "save_machine", "machine_id": "m1"})).await;
    assert_eq!(r["error"]["code"], "forbidden_path", "{r}");
    assert_eq!(std::fs::read_to_string(p.outside.join("counting_loop/statemachine.json")).unwrap(), "precious");
    let r = c.request(json!({"cmd": "save_machine_as", "machine_id": "m1", "path": sub.join("elsewhere")})).await;
    assert_eq!(r["error"]["code"], "forbidden_path", "{r}");
    assert!(!p.outside.join("elsewhere").exists());
    s.shutdown().await;
}

#[tokio::test]
async fn list_folder_shows_no_folder_a_link_leads_out_to() {
    let p = places();
    let _m = counting_loop_in(&p.ws);
    symlink(&p.outside, p.ws.join("out")).unwrap();
    std::fs::create_dir(p.ws.join("inner")).unwrap();
    symlink(p.ws.join("inner"), p.ws.join("in")).unwrap();
    let s = server(vec![], vec![p.ws.clone()]).await;
    let mut c = editor(&s).await;
    let r = c.request(json!({"cmd": "list_folder", "path": p.ws})).await;
    let names: Vec<&str> =
        r["result"]["folders"].as_array().unwrap().iter().map(|f| f["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["counting_loop", "in", "inner"], "{r}");
    let r = c.request(json!({"cmd": "list_folder", "path": p.ws.join("out")})).await;
    assert_eq!(r["error"]["code"], "forbidden_path", "{r}");
    s.shutdown().await;
}

#[tokio::test]
async fn a_library_root_entry_that_links_outside_is_neither_listed_nor_loaded() {
    let p = places();
    let libs = p.ws.join("libs");
    std::fs::create_dir_all(&libs).unwrap();
    copy_dir(&testdata("rafcon_saved/counting_loop"), &libs.join("inside_lib"));
    symlink(p.outside.join("machine"), libs.join("outside_lib")).unwrap();
    let mut paths = rafcon_format::LibraryPaths::new();
    paths.mount("fixtures", libs.clone());
    let mut tokens = rafcon_server::Tokens::new();
    tokens.add(EDITOR, rafcon_server::Role::Editor);
    let opts = rafcon_server::ServeOptions {
        bind: "127.0.0.1:0".parse().unwrap(),
        tokens,
        machines: vec![],
        workspaces: vec![],
        loader: rafcon_format::Loader::new(paths),
        save_options: Default::default(),
        execution: Box::new(rafcon_server::NoExecution),
    };
    let s = rafcon_server::start(opts).await.unwrap().0;
    let mut c = editor(&s).await;
    let r = c.request(json!({"cmd": "list_libraries"})).await;
    let names: Vec<&str> =
        r["result"]["libraries"].as_array().unwrap().iter().map(|l| l["library_name"].as_str().unwrap()).collect();
    assert_eq!(names, ["inside_lib"], "{r}");
    let r = c
        .request(json!({"cmd": "get_library_content", "library_path": "fixtures", "library_name": "inside_lib"}))
        .await;
    assert_eq!(r["ok"], true, "{r}");
    let r = c
        .request(json!({"cmd": "get_library_content", "library_path": "fixtures", "library_name": "outside_lib"}))
        .await;
    assert_eq!(r["ok"], false, "{r}");
    assert!(!r.to_string().contains("SECRET"), "{r}");
    s.shutdown().await;
}

#[tokio::test]
async fn a_client_resuming_from_a_later_sequence_number_than_the_servers_gets_a_fresh_snapshot() {
    let s = server(vec![testdata("rafcon_saved/counting_loop")], vec![]).await;
    let seq = s.server.hub.seq();
    let mut c = Client::hello(s.addr, VIEWER, Some(seq + 1000)).await;
    c.wait_for(|c| !c.snapshots.is_empty()).await;
    assert_eq!(c.snapshots[0]["resync"], true);
    assert_eq!(c.snapshots[0]["machines"][0]["machine_id"], "m1");
    s.shutdown().await;
}

#[tokio::test]
async fn a_client_of_another_server_run_gets_a_fresh_snapshot_even_if_its_number_fits() {
    let s = server(vec![testdata("rafcon_saved/counting_loop")], vec![]).await;
    let mut first = Client::connect(s.addr, VIEWER).await;
    let r = first.request(json!({"cmd": "hello", "protocol": 1, "last_seq": null})).await;
    let instance = r["result"]["instance"].as_str().unwrap().to_string();
    first.wait_for(|c| !c.snapshots.is_empty()).await;
    assert_eq!(first.snapshots[0]["instance"], instance.as_str(), "the snapshot names the server run too");
    let mut c = Client::connect(s.addr, VIEWER).await;
    let r = c.request(json!({"cmd": "hello", "protocol": 1, "last_seq": 0, "instance": "not-this-server"})).await;
    assert_eq!(r["ok"], true);
    c.wait_for(|c| !c.snapshots.is_empty()).await;
    assert_eq!(c.snapshots[0]["resync"], true);
    s.shutdown().await;
}

#[tokio::test]
async fn get_history_of_a_run_that_is_not_the_machines_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let s = chain::serve_chain(dir.path(), 3, EDITOR, chain::execution(Duration::ZERO)).await;
    let mut c = Client::hello(s.addr, EDITOR, None).await;
    let run = c.request(json!({"cmd": "start", "machine_id": "m1"})).await["result"]["run_id"].clone();
    c.wait_for(|c| c.events.iter().any(|e| e["kind"] == "run_finished")).await;
    let r = c.request(json!({"cmd": "get_history", "machine_id": "m1", "run_id": run})).await;
    assert_eq!(r["ok"], true, "{r}");
    assert!(!r["result"]["items"].as_array().unwrap().is_empty());
    let r = c.request(json!({"cmd": "get_history", "machine_id": "m1", "run_id": "r999"})).await;
    assert_eq!(r["error"]["code"], "not_found", "{r}");
    let r = c.request(json!({"cmd": "get_history", "machine_id": "m1", "run_id": 1})).await;
    assert_eq!(r["error"]["code"], "bad_request", "{r}");
    s.shutdown().await;
}

/// Every execution state logs `LINES` lines at once.
struct Flood;
const LINES: usize = 50_000;

impl rafcon_engine::ScriptHost for Flood {
    fn name(&self) -> &str {
        "flood"
    }

    fn execute(&self, call: &mut rafcon_engine::ScriptCall<'_>) -> rafcon_engine::ScriptOutcome {
        for i in 0..LINES {
            call.context.log(rafcon_engine::LogLevel::INFO, format!("line {i}"));
        }
        rafcon_engine::ScriptOutcome::Returned(rafcon_model::Value::Int(0))
    }
}

#[tokio::test]
async fn a_flood_of_log_lines_is_sampled_for_clients_and_the_other_events_all_arrive() {
    let dir = tempfile::tempdir().unwrap();
    let execution = rafcon_server::engine_exec::EngineExecution::new(
        std::sync::Arc::new(Flood),
        std::sync::Arc::new(rafcon_engine::GlobalVariableManager::new()),
        rafcon_engine::EngineConfig::default(),
    );
    let s = chain::serve_chain(dir.path(), 1, EDITOR, execution).await;
    let mut c = Client::hello(s.addr, EDITOR, None).await;
    assert_eq!(c.request(json!({"cmd": "start", "machine_id": "m1"})).await["ok"], true);
    c.wait_for_within(Duration::from_secs(120), |c| c.events.iter().any(|e| e["kind"] == "run_finished")).await;
    let logs: Vec<&J> = c.events.iter().filter(|e| e["kind"] == "log").collect();
    let shown = logs.iter().filter(|e| e.get("skipped").is_none()).count();
    let skipped: u64 = logs.iter().filter_map(|e| e["skipped"].as_u64()).sum();
    assert_eq!(shown as u64 + skipped, LINES as u64, "each line is shown or counted");
    assert!(shown < LINES / 2, "most were held back from the ring ({shown} shown)");
    assert!(c.other.iter().all(|m| m["type"] != "lagged"), "the client never fell out of the ring");
    assert_eq!(c.snapshots.len(), 1, "no resynchronisation was needed");
    for kind in ["run_started", "state_entered", "state_left", "run_finished"] {
        assert!(c.events.iter().any(|e| e["kind"] == kind), "{kind} arrived");
    }
    s.shutdown().await;
}
