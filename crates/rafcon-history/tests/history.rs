//! The history file through its public surface: what an engine run writes, what reading gives back, start
//! points, and files that are not histories.
#![allow(clippy::unwrap_used)] // helpers outside #[test] functions build fixtures; a failure is a test failure

use rafcon_engine::{Engine, EngineConfig, GlobalVariableManager, NativeHost, ScriptOutcome, StartOptions};
use rafcon_history::{HistoryError, HistoryFile, HistoryPoint, HistoryWriter, ItemType};
use rafcon_model::builder::Builder;
use rafcon_model::{StateMachine, StateType, Value};
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Root "relay" (scoped `carry`) → Produce (writes 5 into `carry`) → Consume (input `x` from `carry`).
fn relay() -> StateMachine {
    let mut b = Builder::new(StateType::Hierarchy, "relay");
    let root = b.root();
    let carry = b.scoped_variable(&root, "carry", "int", Value::Int(0)).unwrap();
    let p = b.state(&root, StateType::Execution, "Produce").unwrap();
    let p_out = b.output(&p, "y", "int", Value::Int(0)).unwrap();
    let c = b.state(&root, StateType::Execution, "Consume").unwrap();
    let c_in = b.input(&c, "x", "int", Value::Int(-1)).unwrap();
    b.start(&root, &p).unwrap();
    b.transition(&p, "success", &c).unwrap();
    b.exit(&c, "success", "success").unwrap();
    b.data_flow(&p, p_out, &root, carry).unwrap();
    b.data_flow(&root, carry, &c, c_in).unwrap();
    b.finish()
}

fn host() -> NativeHost {
    NativeHost::new()
        .register("Produce", |c| {
            c.set_output("y", Value::Int(5));
            ScriptOutcome::Returned(Value::Int(0))
        })
        .register("Consume", |_| ScriptOutcome::Returned(Value::Int(0)))
}

/// Runs `relay` once with a writer on `file`; returns the engine (its in-memory history for comparison).
fn run_into(file: &Path) -> Engine {
    let writer = HistoryWriter::create(file, "machines/relay", "relay").unwrap();
    let config = EngineConfig { record_consumer: Some(writer.consumer()), ..EngineConfig::default() };
    let e = Engine::new(relay(), Arc::new(host()), Arc::new(GlobalVariableManager::new()), config);
    e.start(StartOptions::default()).unwrap();
    e.join(Some(Duration::from_secs(10))).unwrap();
    let stats = writer.finish().unwrap();
    assert_eq!(stats.records, e.history().unwrap().len() as u64);
    e
}

#[test]
fn a_run_is_written_in_rafcons_recording_order_with_names_data_and_outcomes() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("logs/h.sqlite");
    let e = run_into(&file);
    let h = HistoryFile::open(&file).unwrap();
    assert_eq!(h.runs().len(), 1);
    assert_eq!(h.runs()[0].root_name, "relay");
    assert_eq!(h.runs()[0].machine_path, "machines/relay");
    let kinds: Vec<String> = h.records().iter().map(|r| format!("{} {}", r.kind_name(), r.state_name)).collect();
    assert_eq!(
        kinds,
        [
            "StateMachineStartItem StateMachineStartItem",
            "Call CONTAINER relay",
            "Call EXECUTE Produce",
            "Return EXECUTE Produce",
            "Call EXECUTE Consume",
            "Return EXECUTE Consume",
            "Return CONTAINER relay",
        ]
    );
    let memory = e.history().unwrap().records();
    for (f, m) in h.records().iter().zip(&memory) {
        assert_eq!(f.id, m.id.0);
        assert_eq!(f.prev, m.prev.map(|p| p.0));
        assert_eq!(f.activation, m.activation);
        assert_eq!(f.scope, m.scope);
        assert_eq!(f.changes, m.changes, "scoped data changes are kept exactly");
        assert_eq!(f.timestamp, m.time);
    }
    let start = &h.records()[0];
    assert_eq!(
        (start.item_type, start.path.to_string(), start.state_type.as_str()),
        (ItemType::StateMachineStart, String::new(), "StateMachine")
    );
    let call_consume = &h.records()[4];
    assert_eq!(call_consume.data, [("x".to_string(), Value::Int(5))]);
    assert_eq!(call_consume.path_by_name, "relay/Consume");
    assert_eq!(call_consume.state_type, "ExecutionState");
    let ret_produce = &h.records()[3];
    assert_eq!(ret_produce.outcome, Some((0, "success".to_string())));
    // RAFCON's scoped data holds the child's output and the scoped variable it flows into.
    assert_eq!(
        ret_produce.named_changes(),
        [("Produce.y".to_string(), &Value::Int(5)), ("carry".to_string(), &Value::Int(5))]
    );
    // Filters: by id path and by name path, the state and everything below it.
    let consume_path = call_consume.path.to_string();
    assert_eq!(h.records_under(&consume_path).count(), 2);
    assert_eq!(h.records_under("relay/Produce").count(), 2);
    assert_eq!(h.records_under("relay").count(), 6, "all but the start record");
}

#[test]
fn a_start_point_from_the_file_equals_the_one_from_memory() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("h.sqlite");
    let e = run_into(&file);
    let h = HistoryFile::open(&file).unwrap();
    let memory = e.history().unwrap();
    let (path, from_memory) = memory.replay_point(rafcon_engine::RecordId(4)).unwrap();
    let (file_path, from_file) = h.replay_point(HistoryPoint { run: None, id: 4 }).unwrap();
    assert_eq!(file_path, path);
    assert_eq!(from_file.scoped, from_memory.scoped);
    let root_id = e.model().read().unwrap().root.id.clone();
    assert!(from_file.scoped[0].1.iter().any(|((owner, _), v)| *owner == root_id && *v == Value::Int(5)));
    // Not a call: refused with the reason.
    let err = h.replay_point(HistoryPoint { run: None, id: 3 }).unwrap_err();
    let not_a_call = rafcon_engine::ReplayError::NotACallExecute { id: 3, what: "Return EXECUTE".into() };
    assert!(matches!(&err, HistoryError::Replay { source, .. } if *source == not_a_call), "{err}");
    assert!(matches!(h.replay_point(HistoryPoint { run: None, id: 99 }), Err(HistoryError::NoSuchPoint { .. })));
}

#[test]
fn a_file_given_again_gets_further_runs_and_points_then_name_their_run() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("h.sqlite");
    run_into(&file);
    run_into(&file);
    let h = HistoryFile::open(&file).unwrap();
    assert_eq!(h.runs().iter().map(|r| r.run).collect::<Vec<_>>(), [1, 2]);
    assert_eq!(h.records().len(), 14);
    let err = h.find(HistoryPoint::parse("4").unwrap()).unwrap_err().to_string();
    assert!(err.contains("RUN.ITEM"), "{err}");
    let second = h.find(HistoryPoint::parse("2.4").unwrap()).unwrap();
    assert_eq!((second.run, second.kind_name().as_str()), (2, "Call EXECUTE"));
    assert!(matches!(h.records()[7].item_type, ItemType::StateMachineStart));
    assert_eq!(HistoryPoint::parse("x"), None);
}

#[test]
fn files_that_are_not_histories_are_refused_with_their_name_and_left_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let text = tmp.path().join("notes.sqlite");
    std::fs::write(&text, "this is not a database, just some text that is long enough to have a header").unwrap();
    let err = HistoryFile::open(&text).unwrap_err();
    assert!(matches!(err, HistoryError::NotAHistory { .. }), "{err:?}");
    assert!(err.to_string().contains("notes.sqlite"), "{err}");
    let refused = HistoryWriter::create(&text, "m", "r");
    assert!(matches!(refused, Err(HistoryError::NotAHistory { .. })), "a writer does not overwrite it");
    assert!(std::fs::read_to_string(&text).unwrap().starts_with("this is not"));

    let missing = tmp.path().join("missing.sqlite");
    let err = HistoryFile::open(&missing).unwrap_err();
    assert!(matches!(err, HistoryError::Open { .. }) && err.to_string().contains("missing.sqlite"), "{err}");
    assert!(!missing.exists(), "reading does not create a file");

    let other = tmp.path().join("other.sqlite");
    rusqlite::Connection::open(&other).unwrap().execute_batch("CREATE TABLE robots (name TEXT)").unwrap();
    assert!(matches!(HistoryFile::open(&other), Err(HistoryError::NotAHistory { .. })));
    assert!(matches!(HistoryWriter::create(&other, "m", "r"), Err(HistoryError::NotAHistory { .. })));

    // A history whose pages were overwritten in the middle.
    let damaged = tmp.path().join("damaged.sqlite");
    run_into(&damaged);
    let mut bytes = std::fs::read(&damaged).unwrap();
    for b in bytes.iter_mut().skip(100) {
        *b = 0xA5;
    }
    std::fs::write(&damaged, bytes).unwrap();
    let err = HistoryFile::open(&damaged).unwrap_err();
    assert!(err.to_string().contains("damaged.sqlite"), "{err}");
}

#[test]
fn records_are_committed_while_the_run_goes_on() {
    // Consume waits until the file shows the records before it: they are readable before `finish`.
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("live.sqlite");
    let writer = HistoryWriter::create(&file, "m", "relay").unwrap();
    let seen = Arc::new(Mutex::new(Vec::new()));
    let (f, s) = (file.clone(), seen.clone());
    let host = host().register("Consume", move |_| {
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            let kinds: Vec<String> = HistoryFile::open(&f)
                .map(|h| h.records().iter().map(|r| format!("{} {}", r.kind_name(), r.state_name)).collect())
                .unwrap_or_default();
            if kinds.len() >= 5 || Instant::now() > deadline {
                *s.lock().unwrap() = kinds;
                return ScriptOutcome::Returned(Value::Int(0));
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    });
    let config = EngineConfig { record_consumer: Some(writer.consumer()), ..EngineConfig::default() };
    let e = Engine::new(relay(), Arc::new(host), Arc::new(GlobalVariableManager::new()), config);
    e.start(StartOptions::default()).unwrap();
    e.join(Some(Duration::from_secs(20))).unwrap();
    assert_eq!(seen.lock().unwrap().last().map(String::as_str), Some("Call EXECUTE Consume"));
    assert_eq!(seen.lock().unwrap().len(), 5);
    writer.finish().unwrap();
    assert_eq!(HistoryFile::open(&file).unwrap().records().len(), 7);
}
