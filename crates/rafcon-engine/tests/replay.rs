//! Starting from a recorded history point (spec 5.10.2): the selected state gets the inputs it had, made
//! from scoped data that earlier siblings wrote, and those siblings do not run again.
#![allow(clippy::unwrap_used)] // helpers outside #[test] functions build fixtures; a failure is a test failure

use rafcon_engine::{
    CallType, Engine, EngineConfig, GlobalVariableManager, NativeHost, RecordKind, Replay, ReplayError, ScriptOutcome,
    StartOptions,
};
use rafcon_model::builder::Builder;
use rafcon_model::{StateMachine, StateType, Value};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Root (scoped `v`) → A (writes 41 into `v`) → H (input `n` from `v`; scoped `w`) → success.
/// Inside H: C (writes `n + 1` into `w`) → D (`w` → output, + 1) → H's output → the root's output `out`.
fn nested_scopes() -> StateMachine {
    let mut b = Builder::new(StateType::Hierarchy, "nested scopes");
    let root = b.root();
    let out = b.output(&root, "out", "int", Value::None).unwrap();
    let v = b.scoped_variable(&root, "v", "int", Value::Int(0)).unwrap();
    let a = b.state(&root, StateType::Execution, "A").unwrap();
    let a_x = b.output(&a, "x", "int", Value::Int(0)).unwrap();
    let h = b.state(&root, StateType::Hierarchy, "H").unwrap();
    let h_n = b.input(&h, "n", "int", Value::Int(0)).unwrap();
    let h_out = b.output(&h, "out", "int", Value::Int(0)).unwrap();
    let w = b.scoped_variable(&h, "w", "int", Value::Int(0)).unwrap();
    let c = b.state(&h, StateType::Execution, "C").unwrap();
    let c_n = b.input(&c, "n", "int", Value::Int(0)).unwrap();
    let c_m = b.output(&c, "m", "int", Value::Int(0)).unwrap();
    let d = b.state(&h, StateType::Execution, "D").unwrap();
    let d_in = b.input(&d, "w", "int", Value::Int(-100)).unwrap();
    let d_out = b.output(&d, "out", "int", Value::Int(0)).unwrap();
    b.start(&root, &a).unwrap();
    b.transition(&a, "success", &h).unwrap();
    b.exit(&h, "success", "success").unwrap();
    b.start(&h, &c).unwrap();
    b.transition(&c, "success", &d).unwrap();
    b.exit(&d, "success", "success").unwrap();
    b.data_flow(&a, a_x, &root, v).unwrap();
    b.data_flow(&root, v, &h, h_n).unwrap();
    b.data_flow(&h, h_n, &c, c_n).unwrap();
    b.data_flow(&c, c_m, &h, w).unwrap();
    b.data_flow(&h, w, &d, d_in).unwrap();
    b.data_flow(&d, d_out, &h, h_out).unwrap();
    b.data_flow(&h, h_out, &root, out).unwrap();
    b.finish()
}

/// The host; every state run is noted in `ran`, D's input in `d_saw`.
fn host(ran: Arc<Mutex<Vec<String>>>, d_saw: Arc<Mutex<Vec<Value>>>) -> NativeHost {
    let (r1, r2, r3) = (ran.clone(), ran.clone(), ran);
    NativeHost::new()
        .register("A", move |c| {
            r1.lock().unwrap().push("A".into());
            c.set_output("x", Value::Int(41));
            ScriptOutcome::Returned(Value::Int(0))
        })
        .register("C", move |c| {
            r2.lock().unwrap().push("C".into());
            let n = c.input("n").and_then(Value::as_i64).unwrap();
            c.set_output("m", Value::Int(n + 1));
            ScriptOutcome::Returned(Value::Int(0))
        })
        .register("D", move |c| {
            r3.lock().unwrap().push("D".into());
            let w = c.input("w").cloned().unwrap();
            d_saw.lock().unwrap().push(w.clone());
            c.set_output("out", Value::Int(w.as_i64().unwrap() + 1));
            ScriptOutcome::Returned(Value::Int(0))
        })
}

fn output(r: &rafcon_engine::RunResult) -> Value {
    r.outputs.iter().find(|(n, _)| n == "out").map(|(_, v)| v.clone()).unwrap()
}

#[test]
fn a_history_point_restores_the_scoped_data_of_every_container_on_the_path() {
    let ran = Arc::new(Mutex::new(Vec::new()));
    let d_saw = Arc::new(Mutex::new(Vec::new()));
    let e = Engine::new(
        nested_scopes(),
        Arc::new(host(ran.clone(), d_saw.clone())),
        Arc::new(GlobalVariableManager::new()),
        EngineConfig::default(),
    );
    e.start(StartOptions::default()).unwrap();
    let first = e.join(Some(Duration::from_secs(10))).unwrap();
    assert_eq!(output(&first), Value::Int(43));
    assert_eq!(*ran.lock().unwrap(), ["A", "C", "D"]);

    let history = e.history().unwrap();
    let records = history.records();
    let call_d =
        records.iter().find(|r| matches!(r.kind, RecordKind::Call(CallType::Execute)) && r.state.name == "D").unwrap();
    let (path, replay) = history.replay_point(call_d.id).unwrap();
    assert_eq!(path, *call_d.path);
    assert!(replay.hold, "RAFCON's start from here holds before the state");
    // The root's `v` was written by A, H's `w` by C: both as they were when D was called.
    let model = e.model().read().unwrap().clone();
    let root = &model.root;
    let h = root.children().find(|s| s.name == "H").unwrap();
    let v = root.scoped_variables().unwrap().values().next().unwrap().id;
    let w = h.scoped_variables().unwrap().values().next().unwrap().id;
    let value = |i: usize, key: &(rafcon_model::StateId, rafcon_model::DataPortId)| {
        replay.scoped[i].1.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone())
    };
    assert_eq!(replay.scoped.len(), 2, "{replay:?}");
    assert_eq!(replay.scoped[1].0, path.parent().unwrap());
    assert_eq!(value(0, &(root.id.clone(), v)), Some(Value::Int(41)));
    assert_eq!(value(1, &(h.id.clone(), w)), Some(Value::Int(42)));

    // Start there: A and C are skipped, D sees 42 again.
    ran.lock().unwrap().clear();
    d_saw.lock().unwrap().clear();
    let opts = StartOptions {
        start_from: Some(path.clone()),
        replay: Some(Replay { hold: false, ..replay }),
        ..Default::default()
    };
    e.start(opts).unwrap();
    let replayed = e.join(Some(Duration::from_secs(10))).unwrap();
    assert_eq!(*ran.lock().unwrap(), ["D"]);
    assert_eq!(*d_saw.lock().unwrap(), [Value::Int(42)]);
    assert_eq!(output(&replayed), Value::Int(43));

    // Without the recorded data, the same entry point sees the scoped variable's default (spec 5.10.1).
    d_saw.lock().unwrap().clear();
    e.start(StartOptions { start_from: Some(path), ..Default::default() }).unwrap();
    e.join(Some(Duration::from_secs(10))).unwrap();
    assert_eq!(*d_saw.lock().unwrap(), [Value::Int(0)]);
}

#[test]
fn only_a_call_execute_record_is_a_history_point() {
    let ran = Arc::new(Mutex::new(Vec::new()));
    let e = Engine::new(
        nested_scopes(),
        Arc::new(host(ran, Arc::new(Mutex::new(Vec::new())))),
        Arc::new(GlobalVariableManager::new()),
        EngineConfig::default(),
    );
    e.start(StartOptions::default()).unwrap();
    e.join(Some(Duration::from_secs(10))).unwrap();
    let history = e.history().unwrap();
    let records = history.records();
    let ret = records.iter().find(|r| matches!(r.kind, RecordKind::Return(CallType::Execute, _))).unwrap();
    let err = history.replay_point(ret.id).unwrap_err();
    assert_eq!(err, ReplayError::NotACallExecute { id: ret.id.0, what: "Return EXECUTE".into() });
    assert_eq!(history.replay_point(rafcon_engine::RecordId(10_000)).unwrap_err(), ReplayError::NoSuchRecord(10_000));
}

/// Root → barrier concurrency "Both" with the branches "Left" (a hierarchy: L1 writes 7 into its scoped
/// `w`, L2 reads it) and "Right" (an execution state); the decider ends the barrier with success.
fn branches() -> StateMachine {
    let mut b = Builder::new(StateType::Hierarchy, "branches");
    let root = b.root();
    let both = b.state(&root, StateType::BarrierConcurrency, "Both").unwrap();
    let left = b.state(&both, StateType::Hierarchy, "Left").unwrap();
    let w = b.scoped_variable(&left, "w", "int", Value::Int(0)).unwrap();
    let l1 = b.state(&left, StateType::Execution, "L1").unwrap();
    let l1_out = b.output(&l1, "w", "int", Value::Int(0)).unwrap();
    let l2 = b.state(&left, StateType::Execution, "L2").unwrap();
    let l2_in = b.input(&l2, "w", "int", Value::Int(-1)).unwrap();
    b.start(&left, &l1).unwrap();
    b.transition(&l1, "success", &l2).unwrap();
    b.exit(&l2, "success", "success").unwrap();
    b.data_flow(&l1, l1_out, &left, w).unwrap();
    b.data_flow(&left, w, &l2, l2_in).unwrap();
    b.state(&both, StateType::Execution, "Right").unwrap();
    let decider = both.child(&rafcon_model::StateId::decider());
    b.exit(&decider, "success", "success").unwrap();
    b.start(&root, &both).unwrap();
    b.exit(&both, "success", "success").unwrap();
    b.finish()
}

#[test]
fn a_history_point_inside_a_concurrency_branch_restores_its_branch_containers_data() {
    let l2_saw = Arc::new(Mutex::new(Vec::new()));
    let l1_runs = Arc::new(Mutex::new(0));
    let (saw, runs) = (l2_saw.clone(), l1_runs.clone());
    let ok = || ScriptOutcome::Returned(Value::Int(0));
    let host = NativeHost::new()
        .register("L1", move |c| {
            *runs.lock().unwrap() += 1;
            c.set_output("w", Value::Int(7));
            ok()
        })
        .register("L2", move |c| {
            saw.lock().unwrap().push(c.input("w").cloned().unwrap());
            ok()
        })
        .register("Right", move |_| ok())
        .register("Decider", move |_| ok());
    let e = Engine::new(branches(), Arc::new(host), Arc::new(GlobalVariableManager::new()), EngineConfig::default());
    e.start(StartOptions::default()).unwrap();
    assert_eq!(e.join(Some(Duration::from_secs(10))).unwrap().outcome.name, "success");
    let history = e.history().unwrap();
    let records = history.records();
    assert!(records.iter().any(|r| matches!(r.kind, RecordKind::Concurrency(_))));
    let call_l2 =
        records.iter().find(|r| matches!(r.kind, RecordKind::Call(CallType::Execute)) && r.state.name == "L2").unwrap();
    let (path, replay) = history.replay_point(call_l2.id).unwrap();
    // Root, the barrier and Left, each with the table it had when it called its child on the path.
    let containers: Vec<usize> = replay.scoped.iter().map(|(p, _)| p.len()).collect();
    assert_eq!(containers, [1, 2, 3]);
    assert!(replay.scoped[2].1.iter().any(|(_, v)| *v == Value::Int(7)), "{replay:?}");
    l2_saw.lock().unwrap().clear();
    e.start(StartOptions {
        start_from: Some(path),
        replay: Some(Replay { hold: false, ..replay }),
        ..Default::default()
    })
    .unwrap();
    assert_eq!(e.join(Some(Duration::from_secs(10))).unwrap().outcome.name, "success");
    assert_eq!(*l2_saw.lock().unwrap(), [Value::Int(7)]);
    assert_eq!(*l1_runs.lock().unwrap(), 1, "L1 ran in the first run only");
}
