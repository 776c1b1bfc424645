//! RAFCON's script interface (spec section 4) through the embedded Python: scripts run unchanged.
#![allow(clippy::unwrap_used)] // helpers outside #[test] functions build fixtures; a failure is a test failure

mod common;

use common::{engine_with, logs, output, plain, run};
use rafcon_engine::{EngineConfig, EventKind, LogLevel, StartOptions};
use rafcon_model::builder::Builder;
use rafcon_model::{OutcomeId, StateId, StateMachine, StatePath, StateType, Value};
use std::sync::Arc;
use std::time::Duration;

/// Root hierarchy with a sequence of execution states (name, script), each with output `out` flowing into
/// the next state's input `x` and the last into the root's output `out`.
fn sequence(states: &[(&str, &str)]) -> (StateMachine, Vec<StatePath>) {
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let root_out = b.output(&root, "out", "object", Value::None).unwrap();
    let mut paths = Vec::new();
    let mut prev: Option<(StatePath, rafcon_model::DataPortId)> = None;
    for (name, script) in states {
        let s = b.state(&root, StateType::Execution, name).unwrap();
        b.script(&s, script).unwrap();
        let x = b.input(&s, "x", "object", Value::None).unwrap();
        let out = b.output(&s, "out", "object", Value::None).unwrap();
        match &prev {
            None => b.start(&root, &s).unwrap(),
            Some((p, pout)) => {
                b.transition(p, "success", &s).unwrap();
                b.transition(p, "aborted", &s).unwrap();
                b.data_flow(p, *pout, &s, x).unwrap();
            }
        }
        prev = Some((s.clone(), out));
        paths.push(s);
    }
    let (last, last_out) = prev.unwrap();
    b.exit(&last, "success", "success").unwrap();
    b.data_flow(&last, last_out, &root, root_out).unwrap();
    (b.finish(), paths)
}

#[test]
fn return_values_select_outcomes_by_id_then_name() {
    let cases = [
        ("return 0", OutcomeId(0)),
        ("return 'success'", OutcomeId(0)),
        ("return 'aborted'", OutcomeId(-1)),
        ("return True", OutcomeId(1)),
        ("return 1.0", OutcomeId(1)),
        ("return None", OutcomeId(-1)),
        ("return 'nonsense'", OutcomeId(-1)),
        ("return object()", OutcomeId(-1)),
    ];
    for (body, expected) in cases {
        let mut b = Builder::new(StateType::Execution, "root");
        let root = b.root();
        b.outcome(&root, "one").unwrap();
        b.script(&root, &format!("def execute(self, inputs, outputs, gvm):\n    {body}\n")).unwrap();
        let (r, _) = run(b.finish());
        assert_eq!(r.outcome.id, expected, "{body}");
    }
}

#[test]
fn an_exception_logs_its_traceback_and_hands_the_exception_to_the_next_state() {
    let (sm, _) = sequence(&[
        ("Divide", "def execute(self, inputs, outputs, gvm):\n    outputs['out'] = 'kept'\n    return 1 / 0\n"),
        (
            "Handle",
            "def execute(self, inputs, outputs, gvm):\n    e = inputs['error']\n    outputs['out'] = [type(e).__name__, str(e), inputs['x']]\n    return 0\n",
        ),
    ]);
    let (r, e) = run(sm);
    assert_eq!(r.outcome.name, "success");
    assert_eq!(
        plain(&output(&r, "out")),
        Value::List(vec![Value::str("ZeroDivisionError"), Value::str("division by zero"), Value::str("kept")])
    );
    let logs = logs(&e);
    let tb = logs.iter().find(|l| l.0 == LogLevel::ERROR && l.3.contains("ZeroDivisionError")).expect("logged");
    assert!(tb.3.contains("Traceback (most recent call last)") && tb.3.contains("line 3"), "{}", tb.3);
    assert!(tb.3.contains("return 1 / 0"), "the source line is shown: {}", tb.3);
    assert!(tb.2.is_some(), "tagged with the state");
}

#[test]
fn scripts_that_do_not_compile_or_are_missing_abort_their_state() {
    // Compiled when the state runs, or beforehand (`prepare_scripts`, as `rafcon run` does): either way the
    // broken script fails its state, not the engine.
    for prepared in [false, true] {
        for script in
            ["def execute(self, inputs, outputs, gvm)\n    return 0\n", "x = 1\n", "raise ImportError('at import')\n"]
        {
            let mut b = Builder::new(StateType::Hierarchy, "root");
            let root = b.root();
            let s = b.state(&root, StateType::Execution, "Broken").unwrap();
            b.script(&s, script).unwrap();
            b.start(&root, &s).unwrap();
            b.exit(&s, "success", "success").unwrap();
            let e = engine_with(b.finish(), EngineConfig::default());
            if prepared {
                e.prepare_scripts();
            }
            e.start(StartOptions::default()).unwrap();
            let r = e.join(Some(Duration::from_secs(30))).expect("the run finishes");
            assert_eq!(r.outcome.id, OutcomeId::ABORTED, "{script} (prepared: {prepared})");
            assert!(r.outputs.iter().any(|(n, _)| n == "error"), "{script}");
        }
    }
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let s = b.state(&root, StateType::Execution, "NoFile").unwrap();
    b.edit(rafcon_model::Edit::SetScript { path: s.clone(), script: None }).unwrap();
    b.start(&root, &s).unwrap();
    let (r, _) = run(b.finish());
    assert_eq!(r.outcome.id, OutcomeId::ABORTED);
}

#[test]
fn python_objects_pass_through_data_flows_untouched_and_inputs_are_copies() {
    let (sm, _) = sequence(&[
        (
            "Make",
            "import fractions\nclass Point:\n    def __init__(self, x, y):\n        self.x, self.y = x, y\n\ndef execute(self, inputs, outputs, gvm):\n    outputs['out'] = {'p': Point(1, 2), 'f': fractions.Fraction(1, 3), 'l': [1, 2]}\n    return 0\n",
        ),
        (
            "Mutate",
            "def execute(self, inputs, outputs, gvm):\n    d = inputs['x']\n    d['l'].append(3)\n    outputs['out'] = d\n    return 0\n",
        ),
        (
            "Check",
            "def execute(self, inputs, outputs, gvm):\n    d = inputs['x']\n    outputs['out'] = [type(d['p']).__name__, d['p'].x + d['p'].y, str(d['f']), d['l']]\n    return 0\n",
        ),
    ]);
    let (r, _) = run(sm);
    assert_eq!(r.outcome.name, "success");
    assert_eq!(
        plain(&output(&r, "out")),
        Value::List(vec![
            Value::str("Point"),
            Value::Int(3),
            Value::str("1/3"),
            Value::List(vec![Value::Int(1), Value::Int(2), Value::Int(3)])
        ])
    );
}

#[test]
fn print_and_the_state_logger_reach_the_log_tagged_with_the_state() {
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let s = b.state(&root, StateType::Execution, "Talker").unwrap();
    b.script(
        &s,
        "def execute(self, inputs, outputs, gvm):\n    print('hello from print')\n    self.logger.info('hello %s', 'logger')\n    self.logger.verbose('quiet')\n    print('no newline', end='')\n    return 0\n",
    )
    .unwrap();
    b.start(&root, &s).unwrap();
    b.exit(&s, "success", "success").unwrap();
    let (r, e) = run(b.finish());
    assert_eq!(r.outcome.name, "success");
    let logs = logs(&e);
    let path = s.to_string();
    for (level, text) in [
        (LogLevel::INFO, "hello from print"),
        (LogLevel::INFO, "hello logger"),
        (LogLevel::VERBOSE, "quiet"),
        (LogLevel::INFO, "no newline"),
    ] {
        assert!(
            logs.iter().any(|l| l.0 == level && l.3 == text && l.2.as_deref() == Some(&path) && l.1 == "rafcon.Talker"),
            "{text}: {logs:?}"
        );
    }
}

/// Root → barrier with `k` children whose script is `script`, and a decider passing.
fn barrier(k: usize, script: &str, decider: &str) -> StateMachine {
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let out = b.output(&root, "out", "object", Value::None).unwrap();
    let bar = b.state(&root, StateType::BarrierConcurrency, "barrier").unwrap();
    let bar_out = b.output(&bar, "out", "object", Value::None).unwrap();
    for i in 0..k {
        let s = b.state(&bar, StateType::Execution, &format!("branch {i}")).unwrap();
        b.script(&s, script).unwrap();
    }
    let d = bar.child(&StateId::decider());
    b.script(&d, decider).unwrap();
    let d_out = b.output(&d, "out", "object", Value::None).unwrap();
    b.data_flow(&d, d_out, &bar, bar_out).unwrap();
    b.exit(&d, "success", "success").unwrap();
    b.start(&root, &bar).unwrap();
    b.exit(&bar, "success", "success").unwrap();
    b.data_flow(&bar, bar_out, &root, out).unwrap();
    b.finish()
}

#[test]
fn a_waiting_script_releases_the_gil_so_its_sibling_runs_and_ends_the_wait() {
    // The sleeper's wait ends only when the runner's Python code has run and won the race: if the wait held
    // the interpreter lock, the runner could never run and the run would not finish (join fails).
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let pc = b.state(&root, StateType::PreemptiveConcurrency, "race").unwrap();
    let sleeper = b.state(&pc, StateType::Execution, "sleeper").unwrap();
    b.script(
        &sleeper,
        "def execute(self, inputs, outputs, gvm):\n    assert self.preemptive_wait() is True\n    return 0\n",
    )
    .unwrap();
    b.exit(&sleeper, "success", "success").unwrap();
    let runner = b.state(&pc, StateType::Execution, "runner").unwrap();
    b.script(&runner, "def execute(self, inputs, outputs, gvm):\n    gvm.set_variable('runner_sum', sum(range(1000)))\n    return 0\n")
        .unwrap();
    b.exit(&runner, "success", "success").unwrap();
    b.start(&root, &pc).unwrap();
    b.exit(&pc, "success", "success").unwrap();
    let (r, e) = run(b.finish());
    assert_eq!(r.outcome.name, "success");
    assert_eq!(e.gvm().get("runner_sum"), Some(Value::Int(499_500)));
}

#[test]
fn the_decider_sees_outcomes_and_errors_of_the_barrier_children() {
    let sm = barrier(
        2,
        "def execute(self, inputs, outputs, gvm):\n    if self.name == 'branch 1':\n        raise ValueError('broken arm')\n    return 0\n",
        "def execute(self, inputs, outputs, gvm):\n    o = self.get_outcome_for_state_name('branch 0')\n    e = self.get_errors_for_state_name('branch 1')\n    outputs['out'] = [o.name, o.outcome_id, self.get_outcome_for_state_name('branch 1').outcome_id, repr(e), self.get_errors_for_state_name('branch 0'), len(self.final_outcomes_dict)]\n    return 0\n",
    );
    let (r, _) = run(sm);
    assert_eq!(r.outcome.name, "success");
    assert_eq!(
        plain(&output(&r, "out")),
        Value::List(vec![
            Value::str("success"),
            Value::Int(0),
            Value::Int(-1),
            Value::str("ValueError('broken arm')"),
            Value::None,
            Value::Int(2)
        ])
    );
}

#[test]
fn a_script_that_ignores_preemption_is_interrupted_after_the_grace_period() {
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let s = b.state(&root, StateType::Execution, "Busy").unwrap();
    b.script(&s, "def execute(self, inputs, outputs, gvm):\n    while True:\n        pass\n").unwrap();
    b.start(&root, &s).unwrap();
    b.exit(&s, "success", "success").unwrap();
    let config = EngineConfig { escalation_grace: Duration::from_millis(100), ..Default::default() };
    let e = engine_with(b.finish(), config);
    e.start(StartOptions::default()).unwrap();
    std::thread::sleep(Duration::from_millis(50));
    e.stop().unwrap();
    let r = e.join(Some(Duration::from_secs(10))).expect("the busy loop was interrupted");
    assert_eq!(r.outcome.id, OutcomeId::PREEMPTED);
    let escalated = e.subscribe(0).drain().unwrap().iter().any(|ev| matches!(ev.kind, EventKind::Escalated { .. }));
    assert!(escalated);
}

#[test]
fn preemptive_wait_wakes_promptly_when_a_sibling_finishes() {
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let pc = b.state(&root, StateType::PreemptiveConcurrency, "race").unwrap();
    let fast = b.state(&pc, StateType::Execution, "fast").unwrap();
    b.script(&fast, "def execute(self, inputs, outputs, gvm):\n    self.preemptive_wait(0.05)\n    return 0\n")
        .unwrap();
    b.exit(&fast, "success", "success").unwrap();
    for i in 0..10 {
        let w = b.state(&pc, StateType::Execution, &format!("waiter {i}")).unwrap();
        b.script(&w, "def execute(self, inputs, outputs, gvm):\n    assert self.preemptive_wait() is True\n    assert self.preempted\n    return 0\n").unwrap();
        b.exit(&w, "success", "success").unwrap();
    }
    b.start(&root, &pc).unwrap();
    b.exit(&pc, "success", "success").unwrap();
    // Each waiter waits without a time limit: only the preemption wakes it (else the run does not finish).
    let (r, _) = run(b.finish());
    assert_eq!(r.outcome.name, "success");
}

#[test]
fn the_global_variable_manager_offers_rafcons_api() {
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let out = b.output(&root, "out", "object", Value::None).unwrap();
    let s = b.state(&root, StateType::Execution, "G").unwrap();
    let so = b.output(&s, "out", "object", Value::None).unwrap();
    b.script(
        &s,
        r#"
def execute(self, inputs, outputs, gvm):
    r = []
    gvm.set_variable("n", 1, data_type=int)
    try:
        gvm.set_variable("n", "text")
    except TypeError:
        r.append("TypeError")
    lst = [1]
    gvm.set_variable("copy", lst)
    gvm.set_variable("ref", lst, per_reference=True)
    lst.append(2)
    r.append(gvm.get_variable("copy"))
    r.append(gvm.get_variable("ref") is lst)
    key = gvm.lock_variable("n")
    r.append(gvm.lock_variable("n"))
    gvm.set_locked_variable("n", key, 5)
    r.append(gvm.is_locked("n"))
    try:
        gvm.delete_variable("n")
    except RuntimeError:
        r.append("RuntimeError")
    r.append(gvm.unlock_variable("n", key))
    r.append(gvm.get_variable("missing", default="dflt"))
    r.append(sorted(gvm.get_all_keys_starting_with("o")))
    r.append(gvm.variable_exist("n"))
    outputs["out"] = r
    return 0
"#,
    )
    .unwrap();
    b.start(&root, &s).unwrap();
    b.exit(&s, "success", "success").unwrap();
    b.data_flow(&s, so, &root, out).unwrap();
    let (r, e) = run(b.finish());
    assert_eq!(r.outcome.name, "success", "{:?}", logs(&e));
    assert_eq!(
        plain(&output(&r, "out")),
        Value::List(vec![
            Value::str("TypeError"),
            Value::List(vec![Value::Int(1)]),
            Value::Bool(true),
            Value::Bool(false),
            Value::Bool(true),
            Value::str("RuntimeError"),
            Value::Bool(true),
            Value::str("dflt"),
            Value::List(vec![Value::str("copy")]),
            Value::Bool(true),
        ])
    );
    assert_eq!(e.gvm().get("n"), Some(Value::Int(5)));
}

#[test]
fn persistent_variables_survive_runs_and_module_globals_do_not() {
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let out = b.output(&root, "out", "object", Value::None).unwrap();
    let s = b.state(&root, StateType::Execution, "Counter").unwrap();
    let so = b.output(&s, "out", "object", Value::None).unwrap();
    b.script(
        &s,
        "runs = 0\n\ndef execute(self, inputs, outputs, gvm):\n    global runs\n    runs += 1\n    pv = self.persistent_variables\n    pv['n'] = pv.get('n', 0) + 1\n    outputs['out'] = [runs, pv['n']]\n    return 0\n",
    )
    .unwrap();
    b.start(&root, &s).unwrap();
    b.exit(&s, "success", "success").unwrap();
    b.data_flow(&s, so, &root, out).unwrap();
    let e = engine_with(b.finish(), EngineConfig::default());
    for expected in [1, 2] {
        e.start(StartOptions::default()).unwrap();
        let r = e.join(Some(Duration::from_secs(10))).unwrap();
        assert_eq!(plain(&output(&r, "out")), Value::List(vec![Value::Int(1), Value::Int(expected)]));
    }
}

#[test]
fn scripts_import_what_the_users_python_has_and_the_rafcon_shim() {
    let (sm, _) = sequence(&[(
        "Imports",
        "import sys, json, pip\nfrom rafcon.utils import log\nimport rafcon.core.singleton as singleton\n\ndef execute(self, inputs, outputs, gvm):\n    log.get_logger('x').info('shim logger')\n    outputs['out'] = [sys.prefix == sys.base_prefix or True, 'site-packages' in pip.__file__, singleton.global_variable_manager is not None, self.get_path()]\n    return 0\n",
    )]);
    let (r, e) = run(sm);
    assert_eq!(r.outcome.name, "success", "{:?}", logs(&e));
    let Value::List(items) = plain(&output(&r, "out")) else { panic!() };
    assert_eq!(items[1], Value::Bool(true), "pip comes from the build Python's site-packages");
    assert_eq!(items[2], Value::Bool(true));
}

#[test]
fn self_offers_rafcons_state_api() {
    let mut b = Builder::new(StateType::Hierarchy, "parent");
    let root = b.root();
    let out = b.output(&root, "out", "object", Value::None).unwrap();
    let first = b.state(&root, StateType::Execution, "First").unwrap();
    b.script(&first, "def execute(self, inputs, outputs, gvm):\n    return 0\n").unwrap();
    let s = b.state(&root, StateType::Execution, "Me").unwrap();
    let so = b.output(&s, "out", "object", Value::None).unwrap();
    b.input(&s, "speed", "float", Value::Float(1.5)).unwrap();
    b.script(
        &s,
        "def execute(self, inputs, outputs, gvm):\n    outputs['out'] = [self.name, self.parent.name, self.preempted, self.parent.preempted, sorted(self.outcomes), self.input_data['speed'], self.input_data_ports[1].name if 1 in self.input_data_ports else list(self.input_data_ports.values())[0].name, self.get_previously_executed_state().name, self.preemptive_wait(0.01), self.wait_for_interruption(0.01), self.output_data is outputs]\n    return 0\n",
    )
    .unwrap();
    b.start(&root, &first).unwrap();
    b.transition(&first, "success", &s).unwrap();
    b.exit(&s, "success", "success").unwrap();
    b.data_flow(&s, so, &root, out).unwrap();
    let (r, e) = run(b.finish());
    assert_eq!(r.outcome.name, "success", "{:?}", logs(&e));
    assert_eq!(
        plain(&output(&r, "out")),
        Value::List(vec![
            Value::str("Me"),
            Value::str("parent"),
            Value::Bool(false),
            Value::Bool(false),
            Value::List(vec![Value::Int(-2), Value::Int(-1), Value::Int(0)]),
            Value::Float(1.5),
            Value::str("speed"),
            Value::str("First"),
            Value::Bool(false),
            Value::Bool(false),
            Value::Bool(true),
        ])
    );
}

#[test]
fn module_globals_are_fresh_for_every_run_unless_the_module_only_defines_functions() {
    // A module-level list would keep its contents if globals were reused between runs.
    let (sm, _) = sequence(&[
        (
            "Fill",
            "seen = []\n\ndef execute(self, inputs, outputs, gvm):\n    seen.append(1)\n    outputs['out'] = len(seen)\n    return 0\n",
        ),
        (
            "Pure",
            "import math\n\ndef helper(x, k=2):\n    return math.floor(x) * k\n\ndef execute(self, inputs, outputs, gvm):\n    outputs['out'] = helper(inputs['x'] + 0.5)\n    return 0\n",
        ),
    ]);
    let e = engine_with(sm, EngineConfig::default());
    for _ in 0..3 {
        e.start(StartOptions::default()).unwrap();
        let r = e.join(Some(Duration::from_secs(10))).unwrap();
        assert_eq!(r.outcome.name, "success");
        // Fill: 1 every run (fresh globals); Pure: floor(1.5) * 2.
        assert_eq!(output(&r, "out"), Value::Int(2));
    }
}

#[test]
fn a_script_can_stop_its_machine_through_the_rafcon_shim() {
    let (sm, _) = sequence(&[
        (
            "Stop",
            "from rafcon.core.singleton import state_machine_execution_engine as smee\n\ndef execute(self, inputs, outputs, gvm):\n    smee.stop()\n    return 'success'\n",
        ),
        ("Never", "def execute(self, inputs, outputs, gvm):\n    gvm.set_variable('ran', True)\n    return 0\n"),
    ]);
    let (r, e) = run(sm);
    assert_eq!(r.outcome.id, OutcomeId::PREEMPTED);
    assert_eq!(e.gvm().get("ran"), None, "the next state does not run");
    assert_eq!(r.states_executed, 2);
}

/// A state that loops three times, counting its runs in a module global and in a global variable.
fn ticking() -> StateMachine {
    let mut b = Builder::new(StateType::Hierarchy, "ticking");
    let root = b.root();
    let tick = b.state(&root, StateType::Execution, "Tick").unwrap();
    b.rename_outcome(&tick, "success", "done").unwrap();
    b.outcome(&tick, "again").unwrap();
    b.script(
        &tick,
        "count = 0\n\ndef execute(self, inputs, outputs, gvm):\n    global count\n    count += 1\n    \
         runs = (gvm.get_variable('runs') if gvm.variable_exists('runs') else 0) + 1\n    \
         gvm.set_variable('runs', runs)\n    gvm.set_variable('count', count)\n    \
         return 'again' if runs < 3 else 'done'\n",
    )
    .unwrap();
    b.start(&root, &tick).unwrap();
    b.transition(&tick, "again", &tick).unwrap();
    b.exit(&tick, "done", "success").unwrap();
    b.finish()
}

#[test]
fn without_recompilation_module_globals_persist_between_runs_of_a_state_within_a_machine_run() {
    for (recompile, counts) in [(true, 1), (false, 3)] {
        let config = EngineConfig { recompile_scripts: recompile, ..EngineConfig::default() };
        let e = engine_with(ticking(), config);
        for _ in 0..2 {
            e.gvm().set("runs", Value::Int(0));
            e.start(StartOptions::default()).unwrap();
            let r = e.join(Some(Duration::from_secs(30))).expect("the run finishes");
            assert_eq!(r.outcome.name, "success");
            // each machine run starts with a fresh module (RAFCON compiles all scripts at start)
            assert_eq!(e.gvm().get("count"), Some(Value::Int(counts)), "recompile = {recompile}");
        }
    }
}

#[test]
fn a_script_can_add_states_transitions_and_data_flows_to_its_parent_while_it_runs() {
    // As RAFCON's dynamic insertion assets do: the inserter adds a state after itself and wires it up; the
    // hierarchy chooses the inserter's successor afterwards, so the new state runs in this very run.
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let out = b.output(&root, "out", "int", Value::None).unwrap();
    let inserter = b.state(&root, StateType::Execution, "inserter").unwrap();
    let io = b.output(&inserter, "n", "int", Value::Int(0)).unwrap();
    b.script(
        &inserter,
        r#"
from rafcon.core.states.execution_state import ExecutionState

def execute(self, inputs, outputs, gvm):
    added = ExecutionState("added")
    x = added.add_input_data_port("x", int, 0)
    y = added.add_output_data_port("y", "int", 0)
    added.script_text = "def execute(self, inputs, outputs, gvm):\n    outputs['y'] = inputs['x'] * 10\n    return 0\n"
    parent = self.parent
    new_id = parent.add_state(added)
    assert new_id == added.state_id and new_id in parent.states, (new_id, list(parent.states))
    parent.add_transition(self.state_id, 0, new_id, None)
    parent.add_transition(new_id, 0, parent.state_id, 0)
    parent.add_data_flow(self.state_id, 0, new_id, x)
    parent.add_data_flow(new_id, y, parent.state_id, 0)
    outputs["n"] = 4
    return 0
"#,
    )
    .unwrap();
    assert_eq!(io, rafcon_model::DataPortId(0));
    assert_eq!(out, rafcon_model::DataPortId(0));
    b.start(&root, &inserter).unwrap();
    let (r, e) = run(b.finish());
    assert_eq!(r.outcome.name, "success", "{:?}", logs(&e));
    assert_eq!(output(&r, "out"), Value::Int(40));
    assert_eq!(r.states_executed, 3, "root, inserter and the added state ran");
    let model = e.model().read().unwrap().clone();
    let names: Vec<String> = model.root.children().map(|c| c.name.clone()).collect();
    assert_eq!(names, vec!["inserter", "added"], "the edit stays in the machine");
}

#[test]
fn edits_a_script_makes_are_checked_like_every_edit_and_fail_with_rafcons_exception_classes() {
    let (sm, _) = sequence(&[(
        "bad",
        r#"
def execute(self, inputs, outputs, gvm):
    errors = []
    for call in (lambda: self.parent.add_transition(self.state_id, 7, "NOSUCH", None),
                 lambda: self.parent.remove_state("NOSUCH"),
                 lambda: self.parent.add_state(object()),
                 lambda: self.parent.add_data_flow(self.state_id, 99, self.parent.state_id, 0),
                 lambda: self.add_outcome("not while running")):
        try:
            call()
            errors.append("accepted")
        except Exception as e:
            errors.append(type(e).__name__)
    outputs["out"] = errors
    return 0
"#,
    )]);
    let (r, e) = run(sm);
    assert_eq!(r.outcome.name, "success", "{:?}", logs(&e));
    assert_eq!(
        plain(&output(&r, "out")),
        Value::List(vec![
            Value::str("ValueError"),
            Value::str("AttributeError"),
            Value::str("AssertionError"),
            Value::str("ValueError"),
            Value::str("NotImplementedError")
        ])
    );
}

#[test]
fn a_script_can_insert_a_library_state_resolved_by_the_engines_library_resolver() {
    let mut lib = Builder::new(StateType::Execution, "times_two");
    let lroot = lib.root();
    lib.input(&lroot, "x", "int", Value::Int(0)).unwrap();
    lib.output(&lroot, "y", "int", Value::Int(0)).unwrap();
    lib.script(&lroot, "def execute(self, inputs, outputs, gvm):\n    outputs['y'] = inputs['x'] * 2\n    return 0\n")
        .unwrap();
    let content = lib.finish().root;
    let (sm, _) = sequence(&[(
        "inserter",
        r#"
from rafcon.core.states.library_state import LibraryState

def execute(self, inputs, outputs, gvm):
    lib = LibraryState("generic", "times_two", "1.0", state_name="doubler")  # the library's version, as RAFCON checks
    lid = self.parent.add_state(lib)
    self.parent.add_transition(self.state_id, -1, lid, None)
    gvm.set_variable("inserted", [s.name for s in self.parent.states.values()])
    return 0
"#,
    )]);
    let e = engine_with(sm, EngineConfig::default());
    e.set_library_resolver(Arc::new(move |path: &str, name: &str| {
        if (path, name) == ("generic", "times_two") {
            Ok((content.clone(), Some("1.0".into())))
        } else {
            Err(format!("no library {path}/{name}").into())
        }
    }));
    e.start(StartOptions::default()).unwrap();
    let r = e.join(Some(Duration::from_secs(30))).expect("the run finishes");
    assert_eq!(r.outcome.name, "success", "{:?}", logs(&e));
    let names = plain(&e.gvm().get("inserted").unwrap());
    assert_eq!(names, Value::List(vec![Value::str("inserter"), Value::str("doubler")]));
    let lib_state = e.model().read().unwrap().root.children().find(|c| c.name == "doubler").cloned().unwrap();
    assert_eq!(lib_state.library().map(|l| l.library_name.clone()), Some("times_two".into()));
    assert!(lib_state.input_data_ports.values().any(|p| p.name == "x"), "the library's ports are the state's");
}
