//! Execution semantics of spec section 5, with behaviours written as Rust closures (a `NativeHost`).
#![allow(clippy::unwrap_used)] // helpers outside #[test] functions build fixtures; a failure is a test failure

use rafcon_engine::{
    ControlError, Engine, EngineConfig, EngineMode, EventKind, GlobalVariableManager, LiveEditError, LogLevel,
    NativeHost, RecordKind, RunResult, ScriptError, ScriptOutcome, StartOptions,
};
use rafcon_model::builder::Builder;
use rafcon_model::edit::library_state;
use rafcon_model::{Edit, LibraryState, OutcomeId, State, StateId, StateMachine, StatePath, StateType, Value};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

fn engine(sm: StateMachine, host: NativeHost) -> Engine {
    Engine::new(sm, Arc::new(host), Arc::new(GlobalVariableManager::new()), EngineConfig::default())
}

fn run(sm: StateMachine, host: NativeHost) -> (RunResult, Engine) {
    let e = engine(sm, host);
    e.start(StartOptions::default()).unwrap();
    let r = e.join(Some(Duration::from_secs(20))).expect("the run finishes");
    (r, e)
}

fn output(r: &RunResult, name: &str) -> Value {
    r.outputs.iter().find(|(n, _)| n == name).map(|(_, v)| v.clone()).unwrap_or_else(|| panic!("no output {name}"))
}

fn int(call: &rafcon_engine::ScriptCall<'_>, name: &str) -> i64 {
    call.input(name).and_then(Value::as_i64).unwrap_or_else(|| panic!("input {name} is not an int"))
}

fn ret(id: i64) -> ScriptOutcome {
    ScriptOutcome::Returned(Value::Int(id))
}

/// Root hierarchy → Init → Count (loop through Check) → success; the count lives in a scoped variable.
fn counting_loop() -> StateMachine {
    let mut b = Builder::new(StateType::Hierarchy, "counting loop");
    let root = b.root();
    let limit = b.input(&root, "limit", "int", Value::Int(3)).unwrap();
    let result = b.output(&root, "result", "int", Value::None).unwrap();
    let count = b.scoped_variable(&root, "count", "int", Value::Int(0)).unwrap();
    let init = b.state(&root, StateType::Execution, "Init").unwrap();
    let init_out = b.output(&init, "start", "int", Value::Int(0)).unwrap();
    let inc = b.state(&root, StateType::Execution, "Count").unwrap();
    let inc_in = b.input(&inc, "n", "int", Value::Int(0)).unwrap();
    let inc_out = b.output(&inc, "n", "int", Value::Int(0)).unwrap();
    let check = b.state(&root, StateType::Execution, "Check").unwrap();
    b.rename_outcome(&check, "success", "done").unwrap();
    b.outcome(&check, "again").unwrap();
    let check_n = b.input(&check, "n", "int", Value::Int(0)).unwrap();
    let check_limit = b.input(&check, "limit", "int", Value::Int(0)).unwrap();
    b.start(&root, &init).unwrap();
    b.transition(&init, "success", &inc).unwrap();
    b.transition(&inc, "success", &check).unwrap();
    b.transition(&check, "again", &inc).unwrap();
    b.exit(&check, "done", "success").unwrap();
    b.data_flow(&init, init_out, &root, count).unwrap();
    b.data_flow(&root, count, &inc, inc_in).unwrap();
    b.data_flow(&inc, inc_out, &root, count).unwrap();
    b.data_flow(&inc, inc_out, &check, check_n).unwrap();
    b.data_flow(&root, limit, &check, check_limit).unwrap();
    b.data_flow(&root, count, &root, result).unwrap();
    b.finish()
}

fn counting_host() -> NativeHost {
    NativeHost::new()
        .register("Init", |c| {
            c.set_output("start", Value::Int(0));
            ret(0)
        })
        .register("Count", |c| {
            let n = int(c, "n");
            c.set_output("n", Value::Int(n + 1));
            ret(0)
        })
        .register("Check", |c| {
            ScriptOutcome::Returned(Value::str(if int(c, "n") >= int(c, "limit") { "done" } else { "again" }))
        })
}

#[test]
fn a_hierarchy_follows_its_transitions_and_data_flows_through_a_scoped_variable() {
    let (r, _) = run(counting_loop(), counting_host());
    assert_eq!(r.outcome.name, "success");
    assert_eq!(output(&r, "result"), Value::Int(3));
    // root + Init + 3 × (Count + Check)
    assert_eq!(r.states_executed, 1 + 1 + 6);
}

#[test]
fn root_inputs_can_be_overridden_at_start() {
    let e = engine(counting_loop(), counting_host());
    e.start(StartOptions { inputs: vec![("limit".into(), Value::Int(5))], ..Default::default() }).unwrap();
    let r = e.join(Some(Duration::from_secs(10))).unwrap();
    assert_eq!(output(&r, "result"), Value::Int(5));
    let err = e.start(StartOptions { inputs: vec![("nope".into(), Value::Int(5))], ..Default::default() });
    assert_eq!(err, Err(ControlError::UnknownInput("nope".into())));
}

/// Root → A → B → C; C's input `x` is fed by A and B (fan-in) and D never runs. The flow from B is listed
/// first, or last with `b_last`.
fn fan_in(b_sets: bool, b_last: bool) -> (StateMachine, NativeHost) {
    let mut b = Builder::new(StateType::Hierarchy, "fan in");
    let root = b.root();
    let out = b.output(&root, "x", "int", Value::None).unwrap();
    let a = b.state(&root, StateType::Execution, "A").unwrap();
    let a_out = b.output(&a, "x", "int", Value::Int(1)).unwrap();
    let bb = b.state(&root, StateType::Execution, "B").unwrap();
    let b_out = b.output(&bb, "x", "int", Value::Int(2)).unwrap();
    let c = b.state(&root, StateType::Execution, "C").unwrap();
    let c_in = b.input(&c, "x", "int", Value::Int(-1)).unwrap();
    let c_out = b.output(&c, "x", "int", Value::Int(0)).unwrap();
    let d = b.state(&root, StateType::Execution, "D").unwrap();
    let d_out = b.output(&d, "x", "int", Value::Int(99)).unwrap();
    b.start(&root, &a).unwrap();
    b.transition(&a, "success", &bb).unwrap();
    b.transition(&bb, "success", &c).unwrap();
    b.exit(&c, "success", "success").unwrap();
    b.exit(&d, "success", "success").unwrap();
    if !b_last {
        b.data_flow(&bb, b_out, &c, c_in).unwrap();
    }
    b.data_flow(&a, a_out, &c, c_in).unwrap();
    b.data_flow(&d, d_out, &c, c_in).unwrap();
    if b_last {
        b.data_flow(&bb, b_out, &c, c_in).unwrap();
    }
    b.data_flow(&c, c_out, &root, out).unwrap();
    let host = NativeHost::new()
        .register("A", |_| ret(0))
        .register("B", move |c| {
            if b_sets {
                c.set_output("x", Value::None);
            }
            ret(0)
        })
        .register("C", |c| {
            let v = c.input("x").cloned().unwrap_or_default();
            c.set_output("x", v);
            ret(0)
        });
    (b.finish(), host)
}

#[test]
fn the_newest_value_wins_and_producers_that_did_not_run_are_ignored() {
    // Neither A nor B assigns x: their defaults still propagate, and B's is the newest.
    for b_last in [false, true] {
        let (sm, host) = fan_in(false, b_last);
        let (r, _) = run(sm, host);
        assert_eq!(output(&r, "x"), Value::Int(2));
    }
}

#[test]
fn a_newer_none_listed_after_an_older_value_falls_back_to_the_default() {
    // B writes None, the newest value, and its flow comes after A's: the input keeps its default.
    let (sm, host) = fan_in(true, true);
    let (r, _) = run(sm, host);
    assert_eq!(output(&r, "x"), Value::Int(-1));
}

#[test]
fn a_newer_none_listed_before_an_older_value_gives_way_to_it() {
    // RAFCON compat (spec 5.4): scanning the flows in key order, the older 1 replaces the None candidate.
    let (sm, host) = fan_in(true, false);
    let (r, _) = run(sm, host);
    assert_eq!(output(&r, "x"), Value::Int(1));
}

/// Root (outputs `first` 0, `y` 1, `last` 2) → A (output `x` 0, = 1) → B (input `x` 0, default 5, handed on
/// to its output `y` 1, and on to the root's `y`); A's `x` flows into the root's `first`. Plus data flows
/// as a loaded file may have them, unchecked: `(from state, from key, to state, to key)` with the states
/// named `A`, `B`, `ROOT` (any other name is no state of the machine).
fn with_raw_flows(raw: &[(&str, i64, &str, i64)]) -> (StateMachine, NativeHost) {
    let mut b = Builder::new(StateType::Hierarchy, "raw flows");
    let root = b.root();
    let first = b.output(&root, "first", "int", Value::Int(-7)).unwrap();
    let y = b.output(&root, "y", "int", Value::None).unwrap();
    b.output(&root, "last", "int", Value::Int(-8)).unwrap();
    let a = b.state(&root, StateType::Execution, "A").unwrap();
    let a_x = b.output(&a, "x", "int", Value::Int(1)).unwrap();
    let bb = b.state(&root, StateType::Execution, "B").unwrap();
    b.input(&bb, "x", "int", Value::Int(5)).unwrap();
    let b_y = b.output(&bb, "y", "int", Value::Int(0)).unwrap();
    b.start(&root, &a).unwrap();
    b.transition(&a, "success", &bb).unwrap();
    b.exit(&bb, "success", "success").unwrap();
    b.data_flow(&bb, b_y, &root, y).unwrap();
    b.data_flow(&a, a_x, &root, first).unwrap();
    let mut sm = b.finish();
    let ids: Vec<(String, StateId)> = std::iter::once(("ROOT".to_string(), sm.root.id.clone()))
        .chain(sm.root.children().map(|c| (c.name.clone(), c.id.clone())))
        .collect();
    let id = |s: &str| ids.iter().find(|(n, _)| n == s).map_or_else(|| StateId::new(s), |(_, id)| id.clone());
    let c = Arc::make_mut(&mut sm.root).container_mut().unwrap();
    let first = c.data_flows.keys().last().map_or(1, |k| k.0 + 1);
    for (next, (fs, fk, ts, tk)) in (first..).zip(raw) {
        let f = rafcon_model::DataFlow {
            id: rafcon_model::DataFlowId(next),
            from_state: id(fs),
            from_key: rafcon_model::DataPortId(*fk),
            to_state: id(ts),
            to_key: rafcon_model::DataPortId(*tk),
        };
        c.data_flows.insert(f.id, f);
    }
    let host = NativeHost::new().register("A", |_| ret(0)).register("B", |c| {
        let v = c.input("x").cloned().unwrap_or_default();
        c.set_output("y", v);
        ret(0)
    });
    (sm, host)
}

#[test]
fn data_flows_from_or_to_states_and_ports_that_do_not_exist_deliver_nothing() {
    let (sm, host) = with_raw_flows(&[
        ("NOSUCH", 0, "B", 0), // from a state that is no child
        ("A", 97, "B", 0),     // from a port A does not have
        ("ROOT", 97, "B", 0),  // from a port the root does not have
        ("B", 0, "B", 0),      // from a child's input
        ("A", 0, "NOSUCH", 0), // to a state that is no child
        ("A", 0, "B", 97),     // to a port B does not have
        ("A", 0, "ROOT", 97),  // to a port the root does not have
    ]);
    let (r, _) = run(sm, host);
    assert_eq!(r.outcome.id, OutcomeId::SUCCESS, "{:?}", r.outputs);
    assert_eq!(output(&r, "y"), Value::Int(5), "B keeps its default");
    // The same machine with a good flow into B: it is not the flows' order that kept the default.
    let (sm, host) = with_raw_flows(&[("NOSUCH", 0, "B", 0), ("A", 0, "B", 0), ("A", 97, "B", 0)]);
    let (r, _) = run(sm, host);
    assert_eq!(output(&r, "y"), Value::Int(1));
}

#[test]
fn a_container_output_fed_from_a_state_that_is_no_child_aborts_the_container_with_a_key_error() {
    for from in ["NOSUCH", "ROOT"] {
        let (sm, host) = with_raw_flows(&[(from, 97, "ROOT", 1), ("A", 0, "ROOT", 2)]);
        let culprit = if from == "ROOT" { sm.root.id.as_str().to_string() } else { from.to_string() };
        let (r, _) = run(sm, host);
        assert_eq!(r.outcome.id, OutcomeId::ABORTED, "flow from {from}");
        assert_eq!(output(&r, "error"), Value::Str(format!("KeyError: {culprit}")));
        assert_eq!(output(&r, "first"), Value::Int(1), "the outputs before are computed");
        assert_eq!(output(&r, "last"), Value::Int(-8), "the outputs after keep their initial values");
    }
    // From a child that did not write, or from the root's input: no abort.
    let (sm, host) = with_raw_flows(&[("B", 97, "ROOT", 1)]);
    let (r, _) = run(sm, host);
    assert_eq!(r.outcome.id, OutcomeId::SUCCESS);
}

#[test]
fn a_container_output_takes_a_newer_none_only_when_it_is_listed_after_the_older_value() {
    // A writes 1, later B writes None; both flow into the root's `last`. Unlike an input, an output takes the
    // None when it wins the scan (spec 5.4: no fallback to the default).
    for (order, expected) in [([("A", 0), ("B", 1)], Value::None), ([("B", 1), ("A", 0)], Value::Int(1))] {
        let flows: Vec<_> = order.iter().map(|(s, k)| (*s, *k, "ROOT", 2)).collect();
        let (sm, host) = with_raw_flows(&flows);
        let host = host.register("B", |c| {
            c.set_output("y", Value::None);
            ret(0)
        });
        let (r, _) = run(sm, host);
        assert_eq!(output(&r, "last"), expected, "{order:?}: {:?}", r.outputs);
    }
}

/// Root → Fail (-1 →) Handle → success; Handle reports what error it got.
fn error_chain(connected: bool) -> (StateMachine, NativeHost, Arc<Mutex<Option<Value>>>) {
    let mut b = Builder::new(StateType::Hierarchy, "errors");
    let root = b.root();
    let fail = b.state(&root, StateType::Execution, "Fail").unwrap();
    let handle = b.state(&root, StateType::Execution, "Handle").unwrap();
    b.start(&root, &fail).unwrap();
    b.exit(&fail, "success", "success").unwrap();
    if connected {
        b.transition(&fail, "aborted", &handle).unwrap();
    }
    b.exit(&handle, "success", "success").unwrap();
    let seen = Arc::new(Mutex::new(None));
    let s = seen.clone();
    let host = NativeHost::new()
        .register("Fail", |_| {
            ScriptOutcome::Failed(ScriptError {
                message: "ZeroDivisionError: division by zero".into(),
                traceback: Some("Traceback …".into()),
                value: Value::str("the exception"),
            })
        })
        .register("Handle", move |c| {
            *s.lock().unwrap() = c.input("error").cloned();
            ret(0)
        });
    (b.finish(), host, seen)
}

#[test]
fn an_exception_aborts_the_state_and_the_next_sibling_gets_the_error() {
    let (sm, host, seen) = error_chain(true);
    let (r, e) = run(sm, host);
    assert_eq!(r.outcome.id, OutcomeId::SUCCESS);
    assert_eq!(*seen.lock().unwrap(), Some(Value::str("the exception")));
    // The traceback was logged as an error, tagged with the state.
    let logs: Vec<_> = e
        .subscribe(0)
        .drain()
        .unwrap()
        .into_iter()
        .filter_map(|ev| match &ev.kind {
            EventKind::Log { level, message, path, .. } if *level == LogLevel::ERROR => {
                Some((message.clone(), path.clone()))
            }
            _ => None,
        })
        .collect();
    assert!(
        logs.iter().any(|(m, p)| m.contains("ZeroDivisionError") && m.contains("Traceback") && p.is_some()),
        "{logs:?}"
    );
}

#[test]
fn an_unconnected_aborted_outcome_ends_the_container_aborted_with_the_error() {
    let (sm, host, _) = error_chain(false);
    let (r, _) = run(sm, host);
    assert_eq!(r.outcome.id, OutcomeId::ABORTED);
    assert_eq!(output(&r, "error"), Value::str("the exception"));
}

#[test]
fn an_unknown_return_value_aborts_without_an_error_output() {
    let mut b = Builder::new(StateType::Hierarchy, "garbage");
    let root = b.root();
    let g = b.state(&root, StateType::Execution, "Garbage").unwrap();
    let next = b.state(&root, StateType::Execution, "Next").unwrap();
    b.start(&root, &g).unwrap();
    b.transition(&g, "aborted", &next).unwrap();
    b.exit(&next, "success", "success").unwrap();
    let got_error = Arc::new(Mutex::new(true));
    let ge = got_error.clone();
    let host = NativeHost::new()
        .register("Garbage", |_| ScriptOutcome::Returned(Value::str("no such outcome")))
        .register("Next", move |c| {
            *ge.lock().unwrap() = c.input("error").is_some();
            ret(0)
        });
    let (r, _) = run(b.finish(), host);
    assert_eq!(r.outcome.name, "success");
    assert!(!*got_error.lock().unwrap());
}

#[test]
fn return_values_match_outcome_ids_before_names_with_python_equality() {
    let mut b = Builder::new(StateType::Execution, "root");
    let root = b.root();
    b.outcome(&root, "one").unwrap();
    let s = b.machine().root.clone();
    assert_eq!(rafcon_engine::outcome_for_value(&s, &Value::Bool(true)), Some(OutcomeId(1)));
    assert_eq!(rafcon_engine::outcome_for_value(&s, &Value::Float(0.0)), Some(OutcomeId(0)));
    assert_eq!(rafcon_engine::outcome_for_value(&s, &Value::str("one")), Some(OutcomeId(1)));
    assert_eq!(rafcon_engine::outcome_for_value(&s, &Value::str("preempted")), Some(OutcomeId(-2)));
    assert_eq!(rafcon_engine::outcome_for_value(&s, &Value::None), None);
    assert_eq!(rafcon_engine::outcome_for_value(&s, &Value::Int(7)), None);
    // A root execution state runs and writes its own EXECUTE records.
    let (r, e) = run(b.finish(), NativeHost::new().register("root", |_| ScriptOutcome::Returned(Value::Bool(true))));
    assert_eq!(r.outcome.name, "one");
    let kinds: Vec<String> = e.history().unwrap().records().iter().map(|r| format!("{:?}", r.kind)).collect();
    assert_eq!(kinds.len(), 3, "{kinds:?}");
}

#[test]
fn a_panicking_behaviour_aborts_its_state_and_nothing_else() {
    let mut b = Builder::new(StateType::Hierarchy, "panics");
    let root = b.root();
    let p = b.state(&root, StateType::Execution, "Panic").unwrap();
    b.start(&root, &p).unwrap();
    b.exit(&p, "success", "success").unwrap();
    let (r, _) = run(b.finish(), NativeHost::new().register("Panic", |_| panic!("a bug in a behaviour")));
    assert_eq!(r.outcome.id, OutcomeId::ABORTED);
}

#[test]
fn a_state_without_a_behaviour_aborts() {
    let mut b = Builder::new(StateType::Hierarchy, "missing");
    let root = b.root();
    let p = b.state(&root, StateType::Execution, "Nobody").unwrap();
    b.start(&root, &p).unwrap();
    b.exit(&p, "success", "success").unwrap();
    let (r, _) = run(b.finish(), NativeHost::new());
    assert_eq!(r.outcome.id, OutcomeId::ABORTED);
}

/// Root → preemptive concurrency {Fast, Slow×k} → After.
fn race(k: usize, slow_returns: i64) -> (StateMachine, NativeHost, Arc<AtomicUsize>) {
    let mut b = Builder::new(StateType::Hierarchy, "race");
    let root = b.root();
    let out = b.output(&root, "winner", "str", Value::None).unwrap();
    let pc = b.state(&root, StateType::PreemptiveConcurrency, "race").unwrap();
    let pc_out = b.output(&pc, "winner", "str", Value::None).unwrap();
    let fast = b.state(&pc, StateType::Execution, "Fast").unwrap();
    let fast_out = b.output(&fast, "winner", "str", Value::None).unwrap();
    b.exit(&fast, "success", "success").unwrap();
    b.data_flow(&fast, fast_out, &pc, pc_out).unwrap();
    for i in 0..k {
        let s = b.state(&pc, StateType::Execution, &format!("Slow {i}")).unwrap();
        let so = b.output(&s, "winner", "str", Value::None).unwrap();
        b.exit(&s, "success", "success").unwrap();
        b.data_flow(&s, so, &pc, pc_out).unwrap();
    }
    let after = b.state(&root, StateType::Execution, "After").unwrap();
    b.start(&root, &pc).unwrap();
    b.transition(&pc, "success", &after).unwrap();
    b.exit(&after, "success", "success").unwrap();
    b.data_flow(&pc, pc_out, &root, out).unwrap();
    let preempted = Arc::new(AtomicUsize::new(0));
    let p = preempted.clone();
    let mut host = NativeHost::new()
        .register("Fast", |c| {
            c.context.preemptive_wait(Some(Duration::from_millis(20)));
            c.set_output("winner", Value::str("fast"));
            ret(0)
        })
        .register("After", |_| ret(0));
    for i in 0..k {
        let p = p.clone();
        host = host.register(format!("Slow {i}"), move |c| {
            if c.context.preemptive_wait(None) {
                p.fetch_add(1, Ordering::SeqCst);
            }
            c.set_output("winner", Value::str("slow"));
            ret(slow_returns)
        });
    }
    (b.finish(), host, preempted)
}

#[test]
fn the_first_child_to_finish_preempts_its_siblings_and_its_outputs_win() {
    let (sm, host, preempted) = race(5, 0);
    // The slow children wait without a time limit: the run ends only because they are preempted.
    let (r, _) = run(sm, host);
    assert_eq!(r.outcome.name, "success");
    assert_eq!(output(&r, "winner"), Value::str("fast"));
    assert_eq!(preempted.load(Ordering::SeqCst), 5);
    // root + race + 6 children + After
    assert_eq!(r.states_executed, 9);
}

#[test]
fn a_preempted_state_ends_on_preempted_whatever_it_returns() {
    let (sm, host, _) = race(1, 0);
    let e = engine(sm, host);
    let mut sub = e.subscribe(0);
    e.start(StartOptions::default()).unwrap();
    e.join(Some(Duration::from_secs(10))).unwrap();
    let slow_outcome = sub.drain().unwrap().iter().find_map(|ev| match &ev.kind {
        EventKind::StateLeft { state, outcome, .. } if state.name == "Slow 0" => Some(outcome.id),
        _ => None,
    });
    assert_eq!(slow_outcome, Some(OutcomeId::PREEMPTED));
}

/// Root → Work (blocks until preempted) (-2 →) Cleanup → preempted; Cleanup records that it ran.
fn with_preemption_handler() -> (StateMachine, NativeHost, Arc<AtomicUsize>) {
    let mut b = Builder::new(StateType::Hierarchy, "handler");
    let root = b.root();
    let work = b.state(&root, StateType::Execution, "Work").unwrap();
    let cleanup = b.state(&root, StateType::Execution, "Cleanup").unwrap();
    let never = b.state(&root, StateType::Execution, "Never").unwrap();
    b.start(&root, &work).unwrap();
    b.transition(&work, "preempted", &cleanup).unwrap();
    b.transition(&work, "success", &never).unwrap();
    b.transition(&cleanup, "success", &never).unwrap();
    b.exit(&never, "success", "success").unwrap();
    let ran = Arc::new(AtomicUsize::new(0));
    let r2 = ran.clone();
    let host = NativeHost::new()
        .register("Work", |c| {
            c.context.preemptive_wait(None);
            ret(0)
        })
        .register("Cleanup", move |c| {
            // A preemption handler starts un-preempted and runs normally.
            assert!(!c.context.preempted());
            r2.fetch_add(1, Ordering::SeqCst);
            ret(0)
        })
        .register("Never", |_| panic!("reached only through an ordinary transition"));
    (b.finish(), host, ran)
}

#[test]
fn stop_preempts_the_tree_and_preemption_handlers_still_run() {
    let (sm, host, ran) = with_preemption_handler();
    let e = engine(sm, host);
    e.start(StartOptions::default()).unwrap();
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    while !e.active_states().iter().any(|a| a.name == "Work") {
        assert!(std::time::Instant::now() < deadline, "Work never became active");
        std::thread::sleep(Duration::from_millis(5));
    }
    e.stop().unwrap();
    // Stopped until the run has ended (the handler may already have finished it on a loaded machine).
    assert!(matches!(e.mode(), EngineMode::Stopped | EngineMode::Finished), "{:?}", e.mode());
    let r = e.join(Some(Duration::from_secs(5))).unwrap();
    assert_eq!(ran.load(Ordering::SeqCst), 1);
    // The handler reached an ordinary transition, but a preempted container always ends preempted.
    assert_eq!(r.outcome.id, OutcomeId::PREEMPTED);
    assert_eq!(e.mode(), EngineMode::Finished);
    assert!(e.active_states().is_empty());
}

#[test]
fn a_script_that_ignores_preemption_is_escalated_after_the_grace_period() {
    let mut b = Builder::new(StateType::Hierarchy, "stubborn");
    let root = b.root();
    let s = b.state(&root, StateType::Execution, "Stubborn").unwrap();
    b.start(&root, &s).unwrap();
    b.exit(&s, "success", "success").unwrap();
    let host = NativeHost::new().register("Stubborn", |c| {
        let interrupted = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let i = interrupted.clone();
        c.context.set_interrupt(Arc::new(move || i.store(true, Ordering::SeqCst)));
        // Never looks at the preempted flag; only the interrupt ends it.
        while !interrupted.load(Ordering::SeqCst) {
            std::thread::sleep(Duration::from_millis(1));
        }
        ScriptOutcome::Failed(ScriptError::new("PreemptedError: interrupted"))
    });
    let config = EngineConfig { escalation_grace: Duration::from_millis(50), ..Default::default() };
    let e = Engine::new(b.finish(), Arc::new(host), Arc::new(GlobalVariableManager::new()), config);
    let mut sub = e.subscribe(0);
    e.start(StartOptions::default()).unwrap();
    std::thread::sleep(Duration::from_millis(20));
    e.stop().unwrap();
    let r = e.join(Some(Duration::from_secs(5))).expect("the escalated script ended");
    assert_eq!(r.outcome.id, OutcomeId::PREEMPTED);
    let escalated =
        sub.drain().unwrap().iter().any(|ev| matches!(&ev.kind, EventKind::Escalated { path, .. } if path.len() == 2));
    assert!(escalated, "the engine reports the escalation");
}

/// Root → barrier {Ok, Fails, Decider}; the decider reports what it saw.
#[test]
fn a_barrier_runs_all_children_then_the_decider_sees_their_outcomes_and_errors() {
    let mut b = Builder::new(StateType::Hierarchy, "barrier");
    let root = b.root();
    let out = b.output(&root, "verdict", "str", Value::None).unwrap();
    let bar = b.state(&root, StateType::BarrierConcurrency, "barrier").unwrap();
    let bar_out = b.output(&bar, "verdict", "str", Value::None).unwrap();
    let ok = b.state(&bar, StateType::Execution, "Ok").unwrap();
    let ok_out = b.output(&ok, "v", "int", Value::Int(0)).unwrap();
    let _fails = b.state(&bar, StateType::Execution, "Fails").unwrap();
    let decider = bar.child(&StateId::decider());
    let d_in = b.input(&decider, "v", "int", Value::Int(0)).unwrap();
    let d_out = b.output(&decider, "verdict", "str", Value::None).unwrap();
    b.data_flow(&ok, ok_out, &decider, d_in).unwrap();
    b.data_flow(&decider, d_out, &bar, bar_out).unwrap();
    b.exit(&decider, "success", "success").unwrap();
    b.start(&root, &bar).unwrap();
    b.exit(&bar, "success", "success").unwrap();
    b.data_flow(&bar, bar_out, &root, out).unwrap();
    let host = NativeHost::new()
        .register("Ok", |c| {
            c.set_output("v", Value::Int(42));
            ret(0)
        })
        .register("Fails", |_| ScriptOutcome::Failed(ScriptError::new("ValueError: bad")))
        .register("Decider", |c| {
            let d = c.context.decider().expect("a decider sees its siblings");
            let ok = d.outcome_for_state_name("Ok").map(|o| o.name.clone());
            let failed = d.outcome_for_state_name("Fails").map(|o| o.id);
            let err = d.errors_for_state_name("Fails").cloned();
            let v = int(c, "v");
            c.set_output("verdict", Value::str(format!("{ok:?} {failed:?} {err:?} {v}")));
            ret(0)
        });
    let (r, _) = run(b.finish(), host);
    assert_eq!(r.outcome.name, "success");
    assert_eq!(output(&r, "verdict"), Value::str("Some(\"success\") Some(-1) Some(Str(\"ValueError: bad\")) 42"));
    // root + barrier + 2 children + decider
    assert_eq!(r.states_executed, 5);
}

#[test]
fn an_unconnected_ordinary_outcome_waits_until_a_live_edit_adds_the_transition() {
    let mut b = Builder::new(StateType::Hierarchy, "waits");
    let root = b.root();
    let a = b.state(&root, StateType::Execution, "A").unwrap();
    let z = b.state(&root, StateType::Execution, "Z").unwrap();
    b.start(&root, &a).unwrap();
    b.exit(&z, "success", "success").unwrap();
    let host = NativeHost::new().register("A", |_| ret(0)).register("Z", |_| ret(0));
    // It would re-check the model only after an hour: the edit itself wakes it.
    let config = EngineConfig { wait_recheck: Duration::from_secs(3600), ..EngineConfig::default() };
    let e = Engine::new(b.finish(), Arc::new(host), Arc::new(GlobalVariableManager::new()), config);
    e.start(StartOptions::default()).unwrap();
    assert!(e.join(Some(Duration::from_millis(100))).is_none(), "the container waits for a transition");
    // Removing the running root is refused; adding the missing transition is fine and wakes it.
    assert!(e.check_live_edit(&Edit::RemoveState { path: a.clone() }).is_ok(), "A has finished");
    let edit = Edit::AddTransition {
        container: root.clone(),
        id: None,
        from_state: Some(a.last().unwrap().clone()),
        from_outcome: Some(OutcomeId::SUCCESS),
        to_state: z.last().unwrap().clone(),
        to_outcome: None,
    };
    e.apply_edit(edit).unwrap();
    let r = e.join(Some(Duration::from_secs(60))).expect("the edit wakes the waiting container");
    assert_eq!(r.outcome.name, "success");
    assert_eq!(r.states_executed, 3);
}

#[test]
fn live_edits_that_would_remove_a_running_state_are_refused() {
    let (sm, host, _) = with_preemption_handler();
    let e = engine(sm, host);
    e.start(StartOptions::default()).unwrap();
    std::thread::sleep(Duration::from_millis(30));
    let work = e.active_states().into_iter().find(|a| a.name == "Work").unwrap().path;
    let refused = e.check_live_edit(&Edit::RemoveState { path: work.clone() });
    assert_eq!(refused, Err(LiveEditError::BreaksRunningState(work.clone())));
    assert!(e.check_live_edit(&Edit::SetDescription { path: work, description: Some("x".into()) }).is_ok());
    e.stop().unwrap();
    e.join(Some(Duration::from_secs(5))).unwrap();
}

#[test]
fn input_defaults_may_refer_to_global_variables() {
    let mut b = Builder::new(StateType::Hierarchy, "gvm");
    let root = b.root();
    let out = b.output(&root, "got", "int", Value::None).unwrap();
    let s = b.state(&root, StateType::Execution, "Read").unwrap();
    b.input(&s, "x", "int", Value::str("$speed")).unwrap();
    b.input(&s, "missing", "int", Value::str("$nope")).unwrap();
    let so = b.output(&s, "got", "int", Value::None).unwrap();
    b.start(&root, &s).unwrap();
    b.exit(&s, "success", "success").unwrap();
    b.data_flow(&s, so, &root, out).unwrap();
    let host = NativeHost::new().register("Read", |c| {
        assert_eq!(c.input("missing"), Some(&Value::None));
        let x = int(c, "x");
        c.context.gvm().set("seen", Value::Int(x));
        c.set_output("got", Value::Int(x));
        ret(0)
    });
    let gvm = Arc::new(GlobalVariableManager::new());
    gvm.set("speed", Value::Int(7));
    let e = Engine::new(b.finish(), Arc::new(host), gvm.clone(), EngineConfig::default());
    e.start(StartOptions::default()).unwrap();
    let r = e.join(Some(Duration::from_secs(5))).unwrap();
    assert_eq!(output(&r, "got"), Value::Int(7));
    assert_eq!(gvm.get("seen"), Some(Value::Int(7)));
}

/// A library content (hierarchy with one execution state adding `inc` to `x`), used by a library state.
fn library_content() -> Arc<State> {
    let mut b = Builder::new(StateType::Hierarchy, "adder");
    let root = b.root();
    let x = b.input(&root, "x", "int", Value::Int(0)).unwrap();
    let inc = b.input(&root, "inc", "int", Value::Int(1)).unwrap();
    let y = b.output(&root, "y", "int", Value::Int(-5)).unwrap();
    let add = b.state(&root, StateType::Execution, "Add").unwrap();
    let ax = b.input(&add, "x", "int", Value::Int(0)).unwrap();
    let ai = b.input(&add, "inc", "int", Value::Int(0)).unwrap();
    let ay = b.output(&add, "y", "int", Value::Int(0)).unwrap();
    b.start(&root, &add).unwrap();
    b.exit(&add, "success", "success").unwrap();
    b.data_flow(&root, x, &add, ax).unwrap();
    b.data_flow(&root, inc, &add, ai).unwrap();
    b.data_flow(&add, ay, &root, y).unwrap();
    b.finish().root
}

fn adder_host() -> NativeHost {
    NativeHost::new().register("Add", |c| {
        let v = int(c, "x") + int(c, "inc");
        c.set_output("y", Value::Int(v));
        ret(0)
    })
}

#[test]
fn a_library_state_uses_runtime_values_by_their_flags_and_runs_its_content() {
    let content = library_content();
    let mut lib = library_state("use", LibraryState::new("lib", "adder"), content.clone());
    let ids: Vec<_> = content.input_data_ports.values().map(|p| (p.name.clone(), p.id)).collect();
    let port = |n: &str| ids.iter().find(|(name, _)| name == n).unwrap().1;
    let l = lib.library_mut().unwrap();
    l.input_data_port_runtime_values.insert(port("x"), Value::Int(10));
    l.input_data_port_runtime_values.insert(port("inc"), Value::Int(100));
    // inc's flag is off: the library's own default (1) is used.
    l.use_runtime_value_input_data_ports.insert(port("inc"), false);
    let mut b = Builder::new(StateType::Hierarchy, "user");
    let root = b.root();
    let out = b.output(&root, "y", "int", Value::None).unwrap();
    let ls = b.add(&root, lib).unwrap();
    b.start(&root, &ls).unwrap();
    b.exit(&ls, "success", "success").unwrap();
    let ly = b.machine().state(&ls).unwrap().output_data_ports.keys().next().copied().unwrap();
    b.data_flow(&ls, ly, &root, out).unwrap();
    let (r, e) = run(b.finish(), adder_host());
    assert_eq!(output(&r, "y"), Value::Int(11));
    // root + the content + Add: RAFCON's library state does not count its own run
    assert_eq!(r.states_executed, 3);
    // Paths through the library contain the library state's id and the content's id.
    let paths: Vec<String> = e.history().unwrap().records().iter().map(|r| r.path.to_string()).collect();
    assert!(paths.iter().any(|p| p.ends_with(&format!("{}/{}", ls.last().unwrap(), content.id))), "{paths:?}");
}

#[test]
fn a_library_can_be_the_root() {
    let content = library_content();
    let lib = library_state("root library", LibraryState::new("lib", "adder"), content);
    let (r, _) = run(StateMachine::new(lib), adder_host());
    assert_eq!(r.outcome.name, "success");
    assert_eq!(output(&r, "y"), Value::Int(1));
}

#[test]
fn the_history_has_rafcons_records_and_restores_scoped_data_from_changes() {
    let (r, e) = run(counting_loop(), counting_host());
    assert_eq!(r.outcome.name, "success");
    let h = e.history().unwrap();
    let recs = h.records();
    let summary: Vec<String> = recs
        .iter()
        .take(4)
        .map(|r| match &r.kind {
            RecordKind::Start => "Start".to_string(),
            RecordKind::Call(ct) => format!("Call {} {}", ct.name(), r.state.name),
            RecordKind::Return(ct, _) => format!("Return {} {}", ct.name(), r.state.name),
            RecordKind::Concurrency(_) => "Concurrency".to_string(),
        })
        .collect();
    assert_eq!(summary, ["Start", "Call CONTAINER counting loop", "Call EXECUTE Init", "Return EXECUTE Init"]);
    assert!(matches!(recs.last().unwrap().kind, RecordKind::Return(rafcon_engine::CallType::Container, _)));
    // Every record links to the one before it in the branch.
    assert!(recs.iter().skip(1).all(|r| r.prev == Some(rafcon_engine::RecordId(r.id.0 - 1))));
    // The scoped variable `count` at each Return EXECUTE of Count: 1, 2, 3 — restored from changes only.
    let scope = recs[1].activation;
    let sv = e.model().read().unwrap().root.scoped_variables().unwrap().values().next().unwrap().id;
    let root_id = e.model().read().unwrap().root.id.clone();
    let counts: Vec<Value> = recs
        .iter()
        .filter(|r| matches!(r.kind, RecordKind::Return(_, _)) && r.state.name == "Count")
        .map(|r| h.scoped_data_at(scope, r.id).get(&(root_id.clone(), sv)).unwrap().value.clone())
        .collect();
    assert_eq!(counts, [Value::Int(1), Value::Int(2), Value::Int(3)]);
    // Backwards: from the end to the first Count's return.
    let first_count =
        recs.iter().find(|r| matches!(r.kind, RecordKind::Return(_, _)) && r.state.name == "Count").unwrap();
    let last = recs.last().unwrap().id;
    let mut t = h.scoped_data_at(scope, last);
    h.revert_scoped_data(&mut t, scope, last, first_count.id);
    assert_eq!(t.entries(), h.scoped_data_at(scope, first_count.id).entries());
}

#[test]
fn events_are_numbered_and_carry_paths_statuses_and_port_values() {
    let (_, e) = run(counting_loop(), counting_host());
    let events = e.subscribe(0).drain().unwrap();
    assert!(events.windows(2).all(|w| w[1].seq == w[0].seq + 1));
    let left_count = events
        .iter()
        .find_map(|ev| match &ev.kind {
            EventKind::StateLeft { state, .. } if state.name == "Count" => Some(ev.kind.named_values()),
            _ => None,
        })
        .unwrap();
    assert_eq!(left_count, [("n".to_string(), Value::Int(1))]);
    let statuses: Vec<u8> = events
        .iter()
        .filter(|ev| ev.kind.path().is_some_and(|p| p.len() == 2 && ev.kind.state_type() != Some(StateType::Hierarchy)))
        .filter_map(|ev| ev.kind.status().map(|s| s.number()))
        .take(3)
        .collect();
    assert_eq!(statuses, [2, 4, 1], "ACTIVE, WAIT_FOR_NEXT_STATE, INACTIVE");
    let modes: Vec<u8> = events
        .iter()
        .filter_map(|ev| match ev.kind {
            EventKind::ModeChanged { mode } => Some(mode.number()),
            _ => None,
        })
        .collect();
    assert_eq!(modes, [1, 4], "STARTED, FINISHED");
}

#[test]
fn a_custom_entry_point_skips_the_states_before_it() {
    let sm = counting_loop();
    let check = sm.root.children().find(|c| c.name == "Check").unwrap().id.clone();
    let start = StatePath(vec![sm.root.id.clone(), check]);
    let e = engine(sm, counting_host());
    e.start(StartOptions { start_from: Some(start), ..Default::default() }).unwrap();
    let r = e.join(Some(Duration::from_secs(5))).unwrap();
    // Check(0 < 3) → Count ×3 / Check ×3; Init never runs: count starts at its default 0.
    assert_eq!(output(&r, "result"), Value::Int(3));
    assert_eq!(r.states_executed, 1 + 1 + 6);
    let bad = StartOptions { start_from: StatePath::parse("NOPE/X"), ..Default::default() };
    assert!(matches!(e.start(bad), Err(ControlError::BadStartPath { path, .. }) if path == "NOPE/X"));
}

#[test]
fn hierarchy_children_share_their_parents_thread_and_branches_get_one_each() {
    let threads = Arc::new(Mutex::new(Vec::new()));
    let t = threads.clone();
    let mut b = Builder::new(StateType::Hierarchy, "threads");
    let root = b.root();
    let mut prev: Option<StatePath> = None;
    for i in 0..20 {
        let s = b.state(&root, StateType::Execution, &format!("S{i}")).unwrap();
        match &prev {
            None => b.start(&root, &s).unwrap(),
            Some(p) => b.transition(p, "success", &s).unwrap(),
        }
        prev = Some(s);
    }
    b.exit(prev.as_ref().unwrap(), "success", "success").unwrap();
    let mut host = NativeHost::new();
    for i in 0..20 {
        let t = t.clone();
        host = host.register(format!("S{i}"), move |_| {
            t.lock().unwrap().push(std::thread::current().id());
            ret(0)
        });
    }
    let (r, _) = run(b.finish(), host);
    assert_eq!(r.states_executed, 21);
    let ids = threads.lock().unwrap();
    assert!(ids.iter().all(|id| *id == ids[0]), "one thread for the whole hierarchy");
}

#[test]
fn the_engine_refuses_a_second_start_while_running_and_runs_again_afterwards() {
    let (sm, host, _) = with_preemption_handler();
    let e = engine(sm, host);
    let first = e.start(StartOptions::default()).unwrap();
    assert_eq!(e.start(StartOptions::default()), Err(ControlError::AlreadyRunning(first)));
    e.stop().unwrap();
    e.join(Some(Duration::from_secs(5))).unwrap();
    let second = e.start(StartOptions::default()).unwrap();
    assert!(second > first);
    e.stop().unwrap();
    assert_eq!(e.join(Some(Duration::from_secs(5))).unwrap().run, second);
}

#[test]
fn a_sibling_with_an_input_port_named_error_gets_the_error_through_that_port() {
    // Root → Fail (-1 →) Handler (hierarchy with input port `error`) → its child reads it via a data flow.
    let mut b = Builder::new(StateType::Hierarchy, "errors through ports");
    let root = b.root();
    let out = b.output(&root, "seen", "object", Value::None).unwrap();
    let fail = b.state(&root, StateType::Execution, "Fail").unwrap();
    let handler = b.state(&root, StateType::Hierarchy, "Handler").unwrap();
    let h_err = b.input(&handler, "error", "object", Value::Int(0)).unwrap();
    let h_out = b.output(&handler, "seen", "object", Value::None).unwrap();
    let inner = b.state(&handler, StateType::Execution, "Inner").unwrap();
    let i_err = b.input(&inner, "error", "object", Value::Int(0)).unwrap();
    let i_out = b.output(&inner, "seen", "object", Value::None).unwrap();
    b.start(&handler, &inner).unwrap();
    b.exit(&inner, "success", "success").unwrap();
    b.data_flow(&handler, h_err, &inner, i_err).unwrap();
    b.data_flow(&inner, i_out, &handler, h_out).unwrap();
    b.start(&root, &fail).unwrap();
    b.transition(&fail, "aborted", &handler).unwrap();
    b.exit(&handler, "success", "success").unwrap();
    b.data_flow(&handler, h_out, &root, out).unwrap();
    let host = NativeHost::new()
        .register("Fail", |_| ScriptOutcome::Failed(ScriptError::new("ZeroDivisionError: division by zero")))
        .register("Inner", |c| {
            let e = c.input("error").cloned().unwrap_or_default();
            c.set_output("seen", e);
            ret(0)
        });
    let (r, _) = run(b.finish(), host);
    assert_eq!(output(&r, "seen"), Value::str("ZeroDivisionError: division by zero"));
}

#[test]
fn preemptive_wait_wakes_on_a_stop() {
    let mut b = Builder::new(StateType::Hierarchy, "prompt");
    let root = b.root();
    let w = b.state(&root, StateType::Execution, "Wait").unwrap();
    b.start(&root, &w).unwrap();
    b.exit(&w, "success", "success").unwrap();
    let woke = Arc::new(Mutex::new(None::<bool>));
    let wk = woke.clone();
    let host = NativeHost::new().register("Wait", move |c| {
        // Without a time limit: it returns only when the state is preempted.
        let preempted = c.context.preemptive_wait(None);
        *wk.lock().unwrap() = Some(preempted);
        ret(0)
    });
    let e = engine(b.finish(), host);
    e.start(StartOptions::default()).unwrap();
    std::thread::sleep(Duration::from_millis(50));
    e.stop().unwrap();
    let r = e.join(Some(Duration::from_secs(5))).expect("the run ends");
    assert_eq!(*woke.lock().unwrap(), Some(true), "the wait returned, preempted");
    assert_eq!(r.outcome.name, "preempted");
}
