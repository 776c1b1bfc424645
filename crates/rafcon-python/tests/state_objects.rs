//! What a script sees (spec 4.2–4.5) through the real embedded Python: `self` and the states around it are
//! instances of RAFCON's classes, `get_previously_executed_state()` finds what RAFCON's history finds (each
//! placement checked against RAFCON 2.5.2 with machines made by its API), return values and output dicts
//! behave as in RAFCON, and the `rafcon.*` modules scripts import are rafcon-rs's own.
#![allow(clippy::unwrap_used)] // helpers outside #[test] functions build fixtures; a failure is a test failure

mod common;

use common::{engine_with, global, list, logs, output, plain, run, s, script};
use rafcon_engine::{EngineConfig, EngineMode, LogLevel, StartOptions};
use rafcon_model::builder::Builder;
use rafcon_model::{LibraryState, OutcomeId, StatePath, StateType, Value};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Records what `get_previously_executed_state()` gives: (class name, name, final outcome (id, name) or
/// None) in the global variable `prev_<state name>`.
const RECORD: &str = "p = self.get_previously_executed_state()\nfo = p.final_outcome\n\
gvm.set_variable('prev_' + self.name, (type(p).__name__, p.name, None if fo is None else (fo.outcome_id, fo.name)))";

fn prev(kind: &str, name: &str, outcome: Option<(i64, &str)>) -> Value {
    let o = outcome.map_or(Value::None, |(id, n)| Value::Tuple(vec![Value::Int(id), s(n)]));
    Value::Tuple(vec![s(kind), s(name), o])
}

fn recorder(b: &mut Builder, parent: &StatePath, name: &str, tail: &str) -> StatePath {
    let st = b.state(parent, StateType::Execution, name).unwrap();
    b.script(&st, &script(&format!("{RECORD}\n{tail}"))).unwrap();
    st
}

#[test]
fn self_and_the_states_around_it_are_instances_of_rafcons_classes() {
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    b.input(&root, "speed", "float", Value::Float(0.5)).unwrap();
    b.scoped_variable(&root, "counter", "int", Value::Int(3)).unwrap();
    let me = b.state(&root, StateType::Execution, "Me").unwrap();
    b.script(
        &me,
        &script(
            "from rafcon.core.states.state import State\n\
             from rafcon.core.states.execution_state import ExecutionState\n\
             from rafcon.core.states.container_state import ContainerState\n\
             from rafcon.core.states.hierarchy_state import HierarchyState\n\
             from rafcon.core.state_machine import StateMachine\n\
             from rafcon.core.state_elements.logical_port import Outcome\n\
             p = self.parent\n\
             sm = p.parent\n\
             r = [type(self).__name__, isinstance(self, ExecutionState), isinstance(self, State),\n\
                  not isinstance(self, ContainerState), self.is_root_state,\n\
                  type(p).__name__, isinstance(p, HierarchyState), isinstance(p, ContainerState), p.is_root_state,\n\
                  type(sm).__name__, isinstance(sm, StateMachine), sm.root_state.state_id == p.state_id,\n\
                  self.get_state_machine().root_state.name, p.input_data, [v.name for v in p.scoped_variables.values()],\n\
                  sorted(d.name for d in p.scoped_data.values()), sorted(p.outcomes), isinstance(p.outcomes[0], Outcome),\n\
                  p.final_outcome, self.final_outcome, list(p.states) == [self.state_id], p.states[self.state_id].name,\n\
                  self._preempted.is_set(), self._interrupted.is_set(), self._unpaused.is_set(), self.paused,\n\
                  self.get_path(by_name=True), str(self), self.output_data is outputs, self.input_data is inputs]\n\
             self.note = 'attributes can be set'\n\
             r.append(self.note)\n\
             gvm.set_variable('r', r)\n\
             return 0",
        ),
    )
    .unwrap();
    b.start(&root, &me).unwrap();
    b.exit(&me, "success", "success").unwrap();
    let (r, e) = run(b.finish());
    assert_eq!(r.outcome.name, "success", "{:?}", logs(&e));
    let expected = vec![
        s("ExecutionState"),
        Value::Bool(true),
        Value::Bool(true),
        Value::Bool(true),
        Value::Bool(false),
        s("HierarchyState"),
        Value::Bool(true),
        Value::Bool(true),
        Value::Bool(true),
        s("StateMachine"),
        Value::Bool(true),
        Value::Bool(true),
        s("root"),
        Value::Dict(rafcon_model::Dict::from_entries(vec![(
            rafcon_model::Key::Str("speed".into()),
            Value::Float(0.5),
        )])),
        list(vec![s("counter")]),
        list(vec![s("counter"), s("speed")]),
        list(vec![Value::Int(-2), Value::Int(-1), Value::Int(0)]),
        Value::Bool(true),
        Value::None,
        Value::None,
        Value::Bool(true),
        s("Me"),
        Value::Bool(false),
        Value::Bool(false),
        Value::Bool(false),
        Value::Bool(false),
        s("root/Me"),
        s(&format!("ExecutionState with name 'Me' and id '{}'", me.ids()[1])),
        // RAFCON 2.5.2: a state without ports gets fresh dicts as `inputs` and `outputs`
        Value::Bool(false),
        Value::Bool(false),
        s("attributes can be set"),
    ];
    assert_eq!(global(&e, "r"), list(expected));
}

#[test]
fn a_root_execution_state_has_the_state_machine_as_parent_and_is_its_own_predecessor() {
    let mut b = Builder::new(StateType::Execution, "alone");
    let root = b.root();
    b.script(
        &root,
        &script(&format!(
            "{RECORD}\ngvm.set_variable('r', [type(self.parent).__name__, self.is_root_state, self.parent.root_state is self])\nreturn 0"
        )),
    )
    .unwrap();
    let (r, e) = run(b.finish());
    assert_eq!(r.outcome.name, "success", "{:?}", logs(&e));
    assert_eq!(global(&e, "prev_alone"), prev("ExecutionState", "alone", None));
    assert_eq!(global(&e, "r"), list(vec![s("StateMachine"), Value::Bool(true), Value::Bool(true)]));
}

/// The error-handler pattern: a handler behind the `-1` (and `0`) outcome of a failing state reads the
/// outcome it ended on and routes on it; the same inside a nested hierarchy, as its first child.
#[test]
fn an_error_handler_routes_on_the_outcome_the_state_before_it_ended_on() {
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let inner = b.state(&root, StateType::Hierarchy, "inner").unwrap();
    let fail = b.state(&inner, StateType::Execution, "fail").unwrap();
    b.script(&fail, &script("raise ValueError('planned')")).unwrap();
    let handler = b.state(&inner, StateType::Execution, "handler").unwrap();
    b.outcome(&handler, "recovered").unwrap();
    b.script(
        &handler,
        &script(&format!(
            "{RECORD}\nif self.get_previously_executed_state().final_outcome.outcome_id == -1:\n    return 'recovered'\nreturn 'success'"
        )),
    )
    .unwrap();
    b.start(&root, &inner).unwrap();
    b.start(&inner, &fail).unwrap();
    b.transition(&fail, "aborted", &handler).unwrap();
    b.transition(&fail, "success", &handler).unwrap();
    b.exit(&handler, "recovered", "success").unwrap();
    b.exit(&handler, "success", "aborted").unwrap();
    b.exit(&inner, "success", "success").unwrap();
    b.exit(&inner, "aborted", "aborted").unwrap();
    let (r, e) = run(b.finish());
    assert_eq!(r.outcome.name, "success", "the handler saw -1: {:?}", logs(&e));
    assert_eq!(global(&e, "prev_handler"), prev("ExecutionState", "fail", Some((-1, "aborted"))));
}

#[test]
fn a_first_child_finds_its_container_with_the_outcome_of_the_containers_previous_run() {
    // root → inner (looped twice through its outcome "again") → after
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let first = recorder(&mut b, &root, "first", "return 0");
    let inner = b.state(&root, StateType::Hierarchy, "inner").unwrap();
    b.outcome(&inner, "again").unwrap();
    let child = recorder(
        &mut b,
        &inner,
        "child",
        "n = gvm.get_variable('n', default=0)\ngvm.set_variable('n', n + 1)\n\
         gvm.set_variable('seen%d' % n, gvm.get_variable('prev_child'))\nreturn 0 if n == 0 else 1",
    );
    b.outcome(&child, "two").unwrap();
    b.start(&inner, &child).unwrap();
    b.exit(&child, "success", "again").unwrap();
    b.exit(&child, "two", "success").unwrap();
    let after = recorder(&mut b, &root, "after", "return 0");
    b.start(&root, &first).unwrap();
    b.transition(&first, "success", &inner).unwrap();
    b.transition(&inner, "again", &inner).unwrap();
    b.transition(&inner, "success", &after).unwrap();
    b.exit(&after, "success", "success").unwrap();
    let (r, e) = run(b.finish());
    assert_eq!(r.outcome.name, "success", "{:?}", logs(&e));
    assert_eq!(global(&e, "prev_first"), prev("HierarchyState", "root", None));
    assert_eq!(global(&e, "seen0"), prev("HierarchyState", "inner", None));
    assert_eq!(global(&e, "seen1"), prev("HierarchyState", "inner", Some((1, "again"))));
    assert_eq!(global(&e, "prev_after"), prev("HierarchyState", "inner", Some((0, "success"))));
}

#[test]
fn concurrency_branches_and_the_decider_find_their_concurrency_state_and_a_handler_the_preempted_state() {
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let bar = b.state(&root, StateType::BarrierConcurrency, "bar").unwrap();
    recorder(&mut b, &bar, "barchild", "return 0");
    let decider = bar.child(&rafcon_model::StateId::decider());
    b.script(
        &decider,
        &script(&format!(
            "{RECORD}\ngvm.set_variable('decider', [type(self).__name__, type(self.parent).__name__])\nreturn 0"
        )),
    )
    .unwrap();
    b.exit(&decider, "success", "success").unwrap();
    // a preemptive state: one branch finishes, the other (a hierarchy) is preempted and handles it
    let pre = b.state(&root, StateType::PreemptiveConcurrency, "pre").unwrap();
    let fast = b.state(&pre, StateType::Execution, "fast").unwrap();
    b.script(&fast, &script("self.preemptive_wait(0.2)\nreturn 0")).unwrap();
    b.exit(&fast, "success", "success").unwrap();
    let hh = b.state(&pre, StateType::Hierarchy, "hh").unwrap();
    let waiter = recorder(&mut b, &hh, "waiter", "self.preemptive_wait()\nreturn 0");
    let handler = recorder(&mut b, &hh, "handler", "return 0");
    b.start(&hh, &waiter).unwrap();
    b.transition(&waiter, "preempted", &handler).unwrap();
    b.exit(&handler, "success", "success").unwrap();
    let after = recorder(&mut b, &root, "after", "return 0");
    b.start(&root, &bar).unwrap();
    b.transition(&bar, "success", &pre).unwrap();
    b.transition(&pre, "success", &after).unwrap();
    b.exit(&after, "success", "success").unwrap();
    let (r, e) = run(b.finish());
    assert_eq!(r.outcome.name, "success", "{:?}", logs(&e));
    assert_eq!(global(&e, "prev_barchild"), prev("BarrierConcurrencyState", "bar", None));
    assert_eq!(global(&e, "prev_Decider"), prev("BarrierConcurrencyState", "bar", None));
    assert_eq!(global(&e, "decider"), list(vec![s("DeciderState"), s("BarrierConcurrencyState")]));
    assert_eq!(global(&e, "prev_waiter"), prev("HierarchyState", "hh", None));
    assert_eq!(global(&e, "prev_handler"), prev("ExecutionState", "waiter", Some((-2, "preempted"))));
    assert_eq!(global(&e, "prev_after"), prev("PreemptiveConcurrencyState", "pre", Some((0, "success"))));
}

fn library(name: &str) -> Arc<rafcon_model::State> {
    let mut lib = Builder::new(StateType::Execution, name);
    let lroot = lib.root();
    lib.script(
        &lroot,
        &script(&format!(
            "{RECORD}\ngvm.set_variable('parent_' + self.parent.name, type(self.parent).__name__)\nreturn 0"
        )),
    )
    .unwrap();
    lib.finish().root
}

fn library_state(b: &mut Builder, parent: &StatePath, name: &str, content: Arc<rafcon_model::State>) -> StatePath {
    let state = rafcon_model::edit::library_state(name, LibraryState::new("tests", "rec"), content);
    b.add(parent, state).unwrap()
}

#[test]
fn an_execution_state_as_a_librarys_content_finds_what_preceded_the_library_state() {
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let first_lib = library_state(&mut b, &root, "L1", library("libexec1"));
    let one = b.state(&root, StateType::Execution, "one").unwrap();
    b.outcome(&one, "one").unwrap();
    b.script(&one, &script("return 1")).unwrap();
    let second_lib = library_state(&mut b, &root, "L2", library("libexec2"));
    let after = recorder(&mut b, &root, "after", "return 0");
    b.start(&root, &first_lib).unwrap();
    b.transition(&first_lib, "success", &one).unwrap();
    b.transition(&one, "one", &second_lib).unwrap();
    b.transition(&second_lib, "success", &after).unwrap();
    b.exit(&after, "success", "success").unwrap();
    let (r, e) = run(b.finish());
    assert_eq!(r.outcome.name, "success", "{:?}", logs(&e));
    assert_eq!(global(&e, "prev_libexec1"), prev("HierarchyState", "root", None));
    assert_eq!(global(&e, "prev_libexec2"), prev("ExecutionState", "one", Some((1, "one"))));
    assert_eq!(global(&e, "parent_L2"), s("LibraryState"));
    assert_eq!(global(&e, "prev_after"), prev("LibraryState", "L2", Some((0, "success"))));
}

#[test]
fn a_root_library_states_execution_content_finds_no_predecessor_as_in_rafcon() {
    let mut b = Builder::new(StateType::Hierarchy, "placeholder");
    let root = b.root();
    let lib = library_state(&mut b, &root, "RL", library("libexec"));
    let lib_state = b.machine().state(&lib).unwrap().clone();
    let sm = rafcon_model::StateMachine::new((*lib_state).clone());
    let (r, e) = run(sm);
    assert_eq!(r.outcome.id, OutcomeId::ABORTED);
    let error = plain(&output(&r, "error"));
    assert_eq!(error, s("AttributeError(\"'NoneType' object has no attribute 'state_reference'\")"), "{:?}", logs(&e));
}

/// A root hierarchy whose first child returns `value` and whose second records the `error` it got.
fn returns(value: &str) -> rafcon_model::StateMachine {
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let a = b.state(&root, StateType::Execution, "a").unwrap();
    b.output(&a, "y", "int", Value::Int(0)).unwrap();
    b.script(&a, &script(&format!("return {value}"))).unwrap();
    let next = b.state(&root, StateType::Execution, "next").unwrap();
    b.script(&next, &script("gvm.set_variable('error', repr(inputs.get('error')))\nreturn 0")).unwrap();
    b.start(&root, &a).unwrap();
    b.transition(&a, "aborted", &next).unwrap();
    b.transition(&a, "success", &next).unwrap();
    b.exit(&next, "success", "success").unwrap();
    b.finish()
}

#[test]
fn an_unhashable_return_value_is_a_script_error_while_tuples_and_outcomes_are_merely_unknown() {
    for (value, error) in [
        ("[1]", "TypeError(\"unhashable type: 'list'\")"),
        ("{1: 2}", "TypeError(\"unhashable type: 'dict'\")"),
        ("{1}", "TypeError(\"unhashable type: 'set'\")"),
        ("(1, [2])", "TypeError(\"unhashable type: 'list'\")"),
        ("(1, 2)", "None"),
        ("self.outcomes[0]", "None"),
    ] {
        let (r, e) = run(returns(value));
        assert_eq!(r.outcome.name, "success", "{value}: {:?}", logs(&e));
        assert_eq!(global(&e, "error"), s(error), "return {value}");
        let unknown = logs(&e).iter().any(|l| l.0 == LogLevel::ERROR && l.3.contains("not existing"));
        assert_eq!(unknown, error == "None", "return {value}: 'not existing' logged only for unknown values");
    }
}

#[test]
fn a_state_without_output_ports_writes_into_a_dict_that_goes_nowhere() {
    // RAFCON 2.5.2: a hand-set `error` of a state without output ports does not reach the next state; with
    // an output port it does.
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let bare = b.state(&root, StateType::Execution, "bare").unwrap();
    b.script(&bare, &script("outputs['error'] = 'hand'\noutputs['x'] = 1\nreturn 'aborted'")).unwrap();
    let b_in = b.state(&root, StateType::Execution, "b_in").unwrap();
    b.script(&b_in, &script("gvm.set_variable('b_in', dict(inputs))\nreturn 0")).unwrap();
    let ported = b.state(&root, StateType::Execution, "ported").unwrap();
    b.output(&ported, "y", "int", Value::Int(0)).unwrap();
    b.script(&ported, &script("outputs['error'] = 'hand2'\nreturn 'aborted'")).unwrap();
    let d_in = b.state(&root, StateType::Execution, "d_in").unwrap();
    b.script(&d_in, &script("gvm.set_variable('d_in', dict(inputs))\nreturn 0")).unwrap();
    b.start(&root, &bare).unwrap();
    b.transition(&bare, "aborted", &b_in).unwrap();
    b.transition(&b_in, "success", &ported).unwrap();
    b.transition(&ported, "aborted", &d_in).unwrap();
    b.exit(&d_in, "success", "success").unwrap();
    let (r, e) = run(b.finish());
    assert_eq!(r.outcome.name, "success", "{:?}", logs(&e));
    assert_eq!(global(&e, "b_in"), Value::empty_dict());
    assert_eq!(
        global(&e, "d_in"),
        Value::Dict(rafcon_model::Dict::from_entries(vec![(rafcon_model::Key::Str("error".into()), s("hand2"))]))
    );
}

#[test]
fn a_root_execution_states_outputs_are_its_scripts_whole_dict() {
    let one = |ported: bool| {
        let mut b = Builder::new(StateType::Execution, "root");
        let root = b.root();
        if ported {
            b.output(&root, "y", "int", Value::Int(0)).unwrap();
        }
        b.script(&root, &script("outputs['y'] = 1\noutputs['extra'] = 5\nreturn 0")).unwrap();
        run(b.finish()).0
    };
    let ported = one(true);
    assert_eq!(ported.outputs, vec![("y".to_string(), Value::Int(1)), ("extra".to_string(), Value::Int(5))]);
    assert_eq!(one(false).outputs, vec![], "without output ports the dict goes nowhere");
}

#[test]
fn global_variables_keep_creation_order_and_unlocking_checks_as_rafcon_does() {
    let mut b = Builder::new(StateType::Execution, "root");
    let root = b.root();
    b.script(
        &root,
        &script(
            "r = []\n\
             for k in ('zeta', 'alpha', 'mid'):\n    gvm.set_variable(k, 1)\n\
             gvm.set_variable('zeta', 2)\n\
             r.append(gvm.get_all_keys())\n\
             obj = [1, 2]\n\
             gvm.set_variable('obj', obj, per_reference=True)\n\
             r.append(gvm.get_representation('obj') is obj)\n\
             gvm.set_variable('copied', obj)\n\
             r.append(gvm.get_representation('copied') == obj and gvm.get_representation('copied') is not obj)\n\
             try:\n    gvm.unlock_variable('never', 'KEY')\nexcept KeyError:\n    r.append('KeyError')\n\
             try:\n    gvm.unlock_variable('mid', 'WRONGWRONG')\nexcept RuntimeError:\n    r.append('RuntimeError')\n\
             key = gvm.lock_variable('mid')\n\
             r.append(gvm.unlock_variable('mid', key))\n\
             r.append(gvm.unlock_variable('mid', key))\n\
             gvm.set_variable('r', r)\n\
             return 0",
        ),
    )
    .unwrap();
    let (r, e) = run(b.finish());
    assert_eq!(r.outcome.name, "success", "{:?}", logs(&e));
    assert_eq!(
        global(&e, "r"),
        list(vec![
            list(vec![s("zeta"), s("alpha"), s("mid")]),
            Value::Bool(true),
            Value::Bool(true),
            s("KeyError"),
            s("RuntimeError"),
            Value::Bool(true),
            Value::Bool(false),
        ])
    );
    assert!(logs(&e).iter().any(|l| l.0 == LogLevel::ERROR && l.3.contains("not locked")), "{:?}", logs(&e));
}

#[test]
fn rafcon_modules_are_rafcon_rss_own_even_with_another_rafcon_first_on_sys_path() {
    // A package named rafcon that breaks when imported, as the real RAFCON's logging set-up clashes.
    let other = tempfile::tempdir().unwrap();
    let pkg = other.path().join("rafcon");
    std::fs::create_dir_all(pkg.join("utils")).unwrap();
    std::fs::write(pkg.join("__init__.py"), "").unwrap();
    std::fs::write(pkg.join("utils/__init__.py"), "").unwrap();
    std::fs::write(pkg.join("utils/log.py"), "raise AttributeError('VERBOSE already defined in logging module')\n")
        .unwrap();
    let mut b = Builder::new(StateType::Execution, "root");
    let root = b.root();
    b.script(
        &root,
        &format!(
            "import sys\nsys.path.insert(0, {:?})\nfrom rafcon.utils import log\nimport rafcon\n\n{}",
            other.path().display().to_string(),
            script(
                "log.get_logger(__name__).info('hello at info')\n\
                 log.get_logger(__name__).debug('not shown at info')\n\
                 gvm.set_variable('file', rafcon.__file__)\nreturn 0"
            )
        ),
    )
    .unwrap();
    let config = EngineConfig { log_level: LogLevel::INFO, ..EngineConfig::default() };
    let e = engine_with(b.finish(), config);
    e.start(StartOptions::default()).unwrap();
    let r = e.join(Some(Duration::from_secs(30))).unwrap();
    assert_eq!(r.outcome.name, "success", "{:?}", logs(&e));
    let Value::Str(file) = global(&e, "file") else { panic!() };
    assert!(file.starts_with("<rafcon-rs>/"), "{file}");
    let lines = logs(&e);
    let info = lines.iter().find(|l| l.3 == "hello at info").expect("the INFO line is in the log");
    assert_eq!((info.0, info.1.as_str()), (LogLevel::INFO, "rafcon.rafcon_script"));
    assert!(info.2.is_some(), "tagged with the state");
    assert!(!lines.iter().any(|l| l.3 == "not shown at info"));
}

#[test]
fn gui_modules_and_modules_rafcon_rs_lacks_fail_with_an_import_error_naming_them() {
    let mut b = Builder::new(StateType::Execution, "root");
    let root = b.root();
    b.script(
        &root,
        &script(
            "r = []\n\
             for name in ('rafcon.gui.utils.dialog', 'rafcon.core.execution.consumers'):\n\
             \x20   try:\n\
             \x20       __import__(name)\n\
             \x20   except ImportError as e:\n\
             \x20       r.append([type(e).__name__, e.name, 'GTK' in str(e), name in str(e)])\n\
             gvm.set_variable('r', r)\n\
             return 0",
        ),
    )
    .unwrap();
    let (r, e) = run(b.finish());
    assert_eq!(r.outcome.name, "success", "{:?}", logs(&e));
    assert_eq!(
        global(&e, "r"),
        list(vec![
            // named as the script wrote it, though the import stops at the package `rafcon.gui`
            list(vec![s("ModuleNotFoundError"), s("rafcon.gui.utils.dialog"), Value::Bool(true), Value::Bool(true)]),
            list(vec![
                s("ModuleNotFoundError"),
                s("rafcon.core.execution.consumers"),
                Value::Bool(false),
                Value::Bool(true)
            ]),
        ])
    );
}

#[test]
fn a_script_pauses_its_machine_and_a_resume_continues_it() {
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let pauser = b.state(&root, StateType::Execution, "pauser").unwrap();
    b.script(
        &pauser,
        "from rafcon.core.singleton import state_machine_execution_engine as smee\n\
         from rafcon.core.execution.execution_status import StateMachineExecutionStatus\n\n\
         def execute(self, inputs, outputs, gvm):\n    smee.pause()\n    \
         gvm.set_variable('mode', smee.status.execution_mode.name)\n    return 0\n",
    )
    .unwrap();
    let after = b.state(&root, StateType::Execution, "after").unwrap();
    b.script(&after, &script("gvm.set_variable('after', True)\nreturn 0")).unwrap();
    b.start(&root, &pauser).unwrap();
    b.transition(&pauser, "success", &after).unwrap();
    b.exit(&after, "success", "success").unwrap();
    let e = engine_with(b.finish(), EngineConfig::default());
    e.start(StartOptions::default()).unwrap();
    let deadline = Instant::now() + Duration::from_secs(20);
    while e.holds().is_empty() {
        assert!(Instant::now() < deadline, "the machine holds after the script paused it");
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(e.mode(), EngineMode::Paused);
    assert_eq!(e.gvm().get("after"), None, "the next state waits");
    assert_eq!(global(&e, "mode"), s("PAUSED"));
    e.resume().unwrap();
    let r = e.join(Some(Duration::from_secs(20))).expect("the resumed run finishes");
    assert_eq!(r.outcome.name, "success");
    assert_eq!(global(&e, "after"), Value::Bool(true));
}

#[test]
fn a_script_adds_a_state_made_with_rafcons_constructor_that_runs_next() {
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let maker = b.state(&root, StateType::Execution, "maker").unwrap();
    b.script(
        &maker,
        "from rafcon.core.states.execution_state import ExecutionState\n\
         from rafcon.core.state_elements.logical_port import Outcome\n\n\
         def execute(self, inputs, outputs, gvm):\n    \
         made = ExecutionState('made', outcomes={0: Outcome(0, 'done')})\n    \
         made.script_text = 'def execute(self, inputs, outputs, gvm):\\n    gvm.set_variable(\"made\", [type(self).__name__, sorted(self.outcomes)])\\n    return \"done\"\\n'\n    \
         gvm.set_variable('detached', [made.is_root_state, made.parent, type(made).__name__])\n    \
         sid = self.parent.add_state(made)\n    \
         self.parent.add_transition(self.state_id, 0, sid, None)\n    \
         self.parent.add_transition(sid, 0, self.parent.state_id, 0)\n    \
         return 0\n",
    )
    .unwrap();
    b.start(&root, &maker).unwrap();
    let (r, e) = run(b.finish());
    assert_eq!(r.outcome.name, "success", "{:?}", logs(&e));
    assert_eq!(global(&e, "detached"), list(vec![Value::Bool(true), Value::None, s("ExecutionState")]));
    assert_eq!(
        global(&e, "made"),
        list(vec![s("ExecutionState"), list(vec![Value::Int(-2), Value::Int(-1), Value::Int(0)])])
    );
}

#[test]
fn a_self_kept_by_a_script_stays_the_state_it_was() {
    // `self` objects nobody keeps are reused for later runs; one a script keeps must not change.
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let keeper = b.state(&root, StateType::Execution, "keeper").unwrap();
    b.script(&keeper, &script("gvm.set_variable('kept', self, per_reference=True)\nreturn 0")).unwrap();
    let marked = b.state(&root, StateType::Execution, "marked").unwrap();
    b.script(&marked, &script("self.mark = 'mine'\nreturn 0")).unwrap();
    let others: Vec<StatePath> = (0..3)
        .map(|i| {
            let o = b.state(&root, StateType::Execution, &format!("other{i}")).unwrap();
            b.script(
                &o,
                &script("gvm.set_variable('seen_' + self.name, [hasattr(self, 'mark'), self.name])\nreturn 0"),
            )
            .unwrap();
            o
        })
        .collect();
    let check = b.state(&root, StateType::Execution, "check").unwrap();
    b.script(
        &check,
        &script("k = gvm.get_variable('kept')\ngvm.set_variable('r', [k.name, k.state_id == self.state_id, k is self])\nreturn 0"),
    )
    .unwrap();
    b.start(&root, &keeper).unwrap();
    b.transition(&keeper, "success", &marked).unwrap();
    b.transition(&marked, "success", &others[0]).unwrap();
    b.transition(&others[0], "success", &others[1]).unwrap();
    b.transition(&others[1], "success", &others[2]).unwrap();
    b.transition(&others[2], "success", &check).unwrap();
    b.exit(&check, "success", "success").unwrap();
    let (r, e) = run(b.finish());
    assert_eq!(r.outcome.name, "success", "{:?}", logs(&e));
    assert_eq!(global(&e, "r"), list(vec![s("keeper"), Value::Bool(false), Value::Bool(false)]));
    for i in 0..3 {
        let name = format!("other{i}");
        assert_eq!(global(&e, &format!("seen_{name}")), list(vec![Value::Bool(false), s(&name)]));
    }
}

/// `add_state` of a state that holds a data flow RAFCON's loader keeps (spec 2.10, attached as the loader
/// attaches it) brings the flow along, as RAFCON does not check the content of an added state again; edits
/// of the added state are checked as before (a transition from a state that is no child is refused).
#[test]
fn an_added_state_keeps_the_data_flows_it_holds_and_its_later_edits_are_still_checked() {
    let body = r#"from rafcon.core.states.hierarchy_state import HierarchyState
from rafcon.core.states.execution_state import ExecutionState
h = HierarchyState('h', state_id='HHHHHH')
c = ExecutionState('c', state_id='CCCCCC')
x = c.add_input_data_port('x', 'int', 0)
h.add_state(c)
h._attach_data_flow('NOSUCH', 0, 'CCCCCC', x, 1)
top = HierarchyState('top', state_id='TOPTOP')
added = top.add_state(h)
flows = [(f.from_state, f.to_state) for f in top.states['HHHHHH'].data_flows.values()]
try:
    top.states['HHHHHH'].add_transition('NOSUCH', 0, 'HHHHHH', 0)
    later = 'added'
except ValueError as e:
    later = type(e).__name__
gvm.set_variable('r', [added, flows, later])
return 0"#;
    let mut b = Builder::new(StateType::Execution, "builder");
    let root = b.root();
    b.script(&root, &script(body)).unwrap();
    let (r, e) = run(b.finish());
    assert_eq!(r.outcome.name, "success", "{:?}", logs(&e));
    let flow = Value::Tuple(vec![s("NOSUCH"), s("CCCCCC")]);
    assert_eq!(global(&e, "r"), list(vec![s("HHHHHH"), list(vec![flow]), s("ValueError")]));
}
