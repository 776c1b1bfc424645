//! Interrupting scripts and pacing their output through the embedded Python: `time.sleep` stays CPython's
//! `time.sleep` for everything a script can observe, except that a preempted script's sleep ends at its
//! interrupt; a script whose output its paced reader cannot keep up with waits and loses nothing.
#![allow(clippy::unwrap_used)] // helpers outside #[test] functions build fixtures; a failure is a test failure

use rafcon_engine::{Engine, EngineConfig, EventKind, GlobalVariableManager, OUTPUT_BACKLOG, StartOptions};
use rafcon_model::builder::Builder;
use rafcon_model::{OutcomeId, StateMachine, StateType, Value};
use rafcon_python::PythonHost;
use std::sync::Arc;
use std::time::Duration;

/// Root hierarchy with one execution state running `script`, its output `out` the root's.
fn one_state(script: &str) -> StateMachine {
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let root_out = b.output(&root, "out", "object", Value::None).unwrap();
    let s = b.state(&root, StateType::Execution, "Work").unwrap();
    b.script(&s, script).unwrap();
    let out = b.output(&s, "out", "object", Value::None).unwrap();
    b.start(&root, &s).unwrap();
    b.exit(&s, "success", "success").unwrap();
    b.data_flow(&s, out, &root, root_out).unwrap();
    b.finish()
}

fn engine(sm: StateMachine, grace: Duration) -> Engine {
    let host = PythonHost::shared().expect("the embedded Python starts");
    let config = EngineConfig { escalation_grace: grace, ..EngineConfig::default() };
    Engine::new(sm, host, Arc::new(GlobalVariableManager::new()), config)
}

fn out_of(e: &Engine) -> Value {
    let r = e.join(None).expect("the run finishes");
    match &r.outputs.iter().find(|(n, _)| n == "out").unwrap().1 {
        Value::Opaque(o) => o.0.to_value().unwrap_or_else(|| Value::Str(o.0.repr())),
        v => v.clone(),
    }
}

#[test]
fn time_sleep_keeps_cpythons_arguments_errors_and_results() {
    let script = r#"
import time
from time import sleep
def execute(self, inputs, outputs, gvm):
    seen = []
    for arg in (0, 0.001, True, -1, float("nan"), "1", None, 1e300):
        try:
            seen.append(repr(sleep(arg)))
        except Exception as e:
            seen.append(type(e).__name__)
    seen.append(time.sleep is sleep)
    outputs["out"] = seen
    return 0
"#;
    let e = engine(one_state(script), Duration::from_secs(2));
    e.start(StartOptions::default()).unwrap();
    let expected = ["None", "None", "None", "ValueError", "ValueError", "TypeError", "TypeError", "OverflowError"];
    let mut want: Vec<Value> = expected.iter().map(|s| Value::Str(s.to_string())).collect();
    want.push(Value::Bool(true));
    assert_eq!(out_of(&e), Value::List(want));
}

#[test]
fn a_thread_a_script_starts_sleeps_as_in_cpython() {
    let script = r#"
import threading, time
def execute(self, inputs, outputs, gvm):
    done = []
    t = threading.Thread(target=lambda: (time.sleep(0.01), done.append(1)))
    t.start()
    t.join()
    outputs["out"] = done
    return 0
"#;
    let e = engine(one_state(script), Duration::from_secs(2));
    e.start(StartOptions::default()).unwrap();
    assert_eq!(out_of(&e), Value::List(vec![Value::Int(1)]));
}

#[test]
fn a_preempted_script_asleep_is_woken_by_its_interrupt_with_preempted_error() {
    let script = r#"
import time
def execute(self, inputs, outputs, gvm):
    try:
        time.sleep(1000)
    except BaseException as e:
        gvm.set_variable("ended_by", type(e).__name__)
        raise
    return 0
"#;
    let e = engine(one_state(script), Duration::from_millis(50));
    let mut events = e.subscribe(0);
    e.start(StartOptions::default()).unwrap();
    // Stop once the script runs (its state was entered).
    loop {
        match events.next_timeout(Duration::from_secs(60)).unwrap() {
            Some(ev) if matches!(&ev.kind, EventKind::StateEntered { state, .. } if state.name == "Work") => break,
            Some(_) => {}
            None => panic!("the state never started"),
        }
    }
    e.stop().unwrap();
    let r = e.join(None).unwrap();
    assert_eq!(r.outcome.id, OutcomeId::PREEMPTED);
    assert_eq!(e.gvm().get("ended_by"), Some(Value::Str("PreemptedError".into())));
}

#[test]
fn output_waits_for_a_paced_reader_and_none_of_it_is_lost() {
    let lines = OUTPUT_BACKLOG * 5;
    let script = format!(
        "def execute(self, inputs, outputs, gvm):\n    for i in range({lines}):\n        print(i)\n    return 0\n"
    );
    let e = engine(one_state(&script), Duration::from_secs(2));
    let reader = e.subscribe_paced();
    e.start(StartOptions::default()).unwrap();
    // A slow reader: it pauses before reading on, and the script must wait for it.
    let mut printed = Vec::new();
    let mut most_behind = 0;
    while printed.len() < lines as usize {
        let ev = reader.recv().unwrap();
        most_behind = most_behind.max(e.events().backlog());
        if let EventKind::Log { message, .. } = &ev.kind {
            printed.push(message.parse::<u64>().unwrap());
            if printed.len() % 1000 == 0 {
                std::thread::sleep(Duration::from_millis(20));
            }
        }
    }
    assert_eq!(printed, (0..lines).collect::<Vec<_>>(), "every line, in order");
    assert!(most_behind <= OUTPUT_BACKLOG + 8, "the script waited for the reader (at most {most_behind} behind)");
    e.join(None).unwrap();
}
