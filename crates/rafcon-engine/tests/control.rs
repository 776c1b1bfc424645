//! Execution control of spec 5.10–5.11 and 5.15: pause, step into / over / out, run to, run (only) the
//! selected state, breakpoints keyed by folder name, and edits while execution holds.
#![allow(clippy::unwrap_used)] // helpers outside #[test] functions build fixtures; a failure is a test failure

use rafcon_engine::{
    CallType, Engine, EngineConfig, EngineMode, EventKind, GlobalVariableManager, NativeHost, RecordKind,
    ScriptOutcome, StartOptions, Subscription,
};
use rafcon_model::builder::Builder;
use rafcon_model::{Edit, OutcomeId, StateMachine, StatePath, StateType, Value};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Root → A → H (X → Y) → B → success; every state an execution state except the hierarchy H.
fn nested() -> StateMachine {
    let mut b = Builder::new(StateType::Hierarchy, "nested");
    let root = b.root();
    let a = b.state(&root, StateType::Execution, "A").unwrap();
    let h = b.state(&root, StateType::Hierarchy, "H").unwrap();
    let x = b.state(&h, StateType::Execution, "X").unwrap();
    let y = b.state(&h, StateType::Execution, "Y").unwrap();
    let bb = b.state(&root, StateType::Execution, "B").unwrap();
    b.start(&root, &a).unwrap();
    b.transition(&a, "success", &h).unwrap();
    b.start(&h, &x).unwrap();
    b.transition(&x, "success", &y).unwrap();
    b.exit(&y, "success", "success").unwrap();
    b.transition(&h, "success", &bb).unwrap();
    b.exit(&bb, "success", "success").unwrap();
    b.finish()
}

fn host() -> NativeHost {
    let ok = |_: &mut rafcon_engine::ScriptCall<'_>| ScriptOutcome::Returned(Value::Int(0));
    NativeHost::new().register("A", ok).register("X", ok).register("Y", ok).register("B", ok)
}

/// The path of the state named `name` (unique in the fixtures).
fn path_of(sm: &StateMachine, name: &str) -> StatePath {
    fn find(s: &rafcon_model::State, at: StatePath, name: &str) -> Option<StatePath> {
        if s.name == name {
            return Some(at);
        }
        s.children().find_map(|c| find(c, at.child(&c.id), name))
    }
    find(&sm.root, StatePath::root(sm.root.id.clone()), name).unwrap()
}

struct Session {
    engine: Engine,
    events: Subscription<rafcon_engine::Event>,
    sm: StateMachine,
}

impl Session {
    fn new(sm: StateMachine) -> Session {
        Session::with(sm, host(), EngineConfig::default())
    }

    fn with(sm: StateMachine, host: NativeHost, config: EngineConfig) -> Session {
        let engine = Engine::new(sm.clone(), Arc::new(host), Arc::new(GlobalVariableManager::new()), config);
        let events = engine.subscribe(0);
        Session { engine, events, sm }
    }

    fn path(&self, name: &str) -> StatePath {
        path_of(&self.sm, name)
    }

    /// Waits until execution holds before the state named `name`; returns the names of the states
    /// entered meanwhile.
    fn held_before(&mut self, name: &str) -> Vec<String> {
        let want = self.path(name);
        let deadline = Instant::now() + Duration::from_secs(10);
        let mut entered = Vec::new();
        loop {
            assert!(Instant::now() < deadline, "no hold before {name}; entered meanwhile: {entered:?}");
            let Ok(Some(ev)) = self.events.next_timeout(Duration::from_millis(50)) else { continue };
            match &ev.kind {
                EventKind::StateEntered { state, .. } => entered.push(state.name.clone()),
                EventKind::Held { path, .. } if **path == want => return entered,
                EventKind::RunFinished { .. } => panic!("the run finished instead of holding before {name}"),
                _ => {}
            }
        }
    }

    /// Waits for the end of the run (mode `FINISHED`); returns the names of the states entered meanwhile.
    fn finished(&mut self) -> Vec<String> {
        let deadline = Instant::now() + Duration::from_secs(10);
        let mut entered = Vec::new();
        loop {
            assert!(Instant::now() < deadline, "the run did not finish; entered meanwhile: {entered:?}");
            let Ok(Some(ev)) = self.events.next_timeout(Duration::from_millis(50)) else { continue };
            match &ev.kind {
                EventKind::StateEntered { state, .. } => entered.push(state.name.clone()),
                EventKind::ModeChanged { mode: EngineMode::Finished } => return entered,
                _ => {}
            }
        }
    }
}

#[test]
fn step_into_on_a_stopped_machine_holds_before_the_first_state_and_each_step_into_runs_one_more() {
    let mut s = Session::new(nested());
    s.engine.step_into().unwrap();
    assert_eq!(s.held_before("A"), ["nested"]);
    // RAFCON's step_into() on a stopped machine starts it in its own mode
    assert_eq!(s.engine.mode(), EngineMode::ForwardInto);
    s.engine.step_into().unwrap();
    assert_eq!(s.held_before("H"), ["A"]);
    assert_eq!(s.engine.mode(), EngineMode::ForwardInto);
    // entering a container is the step; it then holds before its first child
    s.engine.step_into().unwrap();
    assert_eq!(s.held_before("X"), ["H"]);
    s.engine.step_into().unwrap();
    assert_eq!(s.held_before("Y"), ["X"]);
    s.engine.resume().unwrap();
    assert_eq!(s.finished(), ["Y", "B"]);
    assert_eq!(s.engine.join(Some(Duration::from_secs(5))).unwrap().outcome.name, "success");
}

#[test]
fn step_over_runs_a_container_whole_and_step_out_leaves_the_current_one() {
    let mut s = Session::new(nested());
    s.engine.step_into().unwrap();
    s.held_before("A");
    s.engine.step_into().unwrap();
    s.held_before("H");
    s.engine.step_over().unwrap();
    assert_eq!(s.held_before("B"), ["H", "X", "Y"]);
    s.engine.stop().unwrap();
    s.finished();

    let mut s = Session::new(nested());
    s.engine.step_into().unwrap();
    for next in ["A", "H", "X"] {
        s.held_before(next);
        s.engine.step_into().unwrap();
    }
    assert_eq!(s.held_before("Y"), ["X"]);
    s.engine.step_out().unwrap();
    assert_eq!(s.engine.mode(), EngineMode::ForwardOut);
    assert_eq!(s.held_before("B"), ["Y"]);
    // at the root, step out runs to the end, as a start does
    s.engine.step_out().unwrap();
    assert!(matches!(s.engine.mode(), EngineMode::Started | EngineMode::Finished), "{}", s.engine.mode());
    assert_eq!(s.finished(), ["B"]);
}

#[test]
fn step_over_at_the_last_child_holds_in_the_parent() {
    let mut s = Session::new(nested());
    s.engine.run_to(s.path("Y")).unwrap();
    s.held_before("Y");
    s.engine.step_over().unwrap();
    assert_eq!(s.held_before("B"), ["Y"]);
    s.engine.resume().unwrap();
    assert_eq!(s.finished(), ["B"]);
}

#[test]
fn run_to_holds_before_the_selected_state_and_keeps_its_mode() {
    let mut s = Session::new(nested());
    let run = s.engine.run_to(s.path("Y")).unwrap();
    assert!(run.is_some(), "a stopped machine starts");
    assert_eq!(s.held_before("Y"), ["nested", "A", "H", "X"]);
    assert_eq!(s.engine.mode(), EngineMode::RunToSelectedState);
    let holds = s.engine.holds();
    assert_eq!(holds.len(), 1);
    assert_eq!(*holds[0].before, s.path("Y"));
    s.engine.resume().unwrap();
    assert_eq!(s.finished(), ["Y", "B"]);
    assert_eq!(s.engine.mode(), EngineMode::Finished);
}

#[test]
fn pause_holds_at_the_next_decision_point_and_resume_goes_on() {
    let mut s = Session::new(nested());
    s.engine.step_into().unwrap();
    s.held_before("A");
    // from step mode to paused and back to running
    s.engine.pause().unwrap();
    assert_eq!(s.engine.mode(), EngineMode::Paused);
    s.engine.resume().unwrap();
    assert_eq!(s.finished(), ["A", "H", "X", "Y", "B"]);
    assert_eq!(s.engine.pause(), Err(rafcon_engine::ControlError::NotRunning));
}

#[test]
fn stop_ends_a_holding_run_at_once() {
    let mut s = Session::new(nested());
    s.engine.run_to(s.path("X")).unwrap();
    s.held_before("X");
    s.engine.stop().unwrap();
    // Held without a time limit: only the stop can end the run.
    let r = s.engine.join(Some(Duration::from_secs(5))).expect("the run ends");
    assert_eq!(r.outcome.name, "preempted");
}

#[test]
fn run_only_runs_just_the_selected_state_and_stops() {
    let mut s = Session::new(nested());
    s.engine.run_selected(s.path("X"), true).unwrap();
    let entered = s.finished();
    assert_eq!(entered, ["nested", "H", "X"]);
}

#[test]
fn run_selected_runs_the_state_then_holds_before_the_next_sibling() {
    let mut s = Session::new(nested());
    s.engine.run_selected(s.path("A"), false).unwrap();
    assert_eq!(s.held_before("H"), ["nested", "A"]);
    // after the selected state RAFCON steps over it
    assert_eq!(s.engine.mode(), EngineMode::ForwardOver);
    s.engine.resume().unwrap();
    assert_eq!(s.finished(), ["H", "X", "Y", "B"]);
}

/// Folders as the loader reports them: X and B share a folder name, as two uses of one library do.
fn folders(s: &Session) -> Vec<(StatePath, PathBuf)> {
    ["A", "H", "X", "Y", "B"]
        .iter()
        .map(|n| {
            let folder = if matches!(*n, "X" | "B") { "X_SHARED".to_string() } else { format!("{n}_F") };
            (s.path(n), PathBuf::from("machine").join(folder))
        })
        .collect()
}

#[test]
fn a_breakpoint_pauses_before_its_state_wherever_its_folder_is_used() {
    let mut s = Session::new(nested());
    s.engine.set_state_folders(folders(&s));
    let bp = s.engine.add_breakpoint(&s.path("X")).unwrap();
    assert_eq!(bp.key, "X_SHARED");
    let mut shared = vec![s.path("X"), s.path("B")];
    shared.sort();
    assert_eq!(s.engine.breakpoint_paths("X_SHARED"), shared);
    s.engine.start(StartOptions::default()).unwrap();
    assert_eq!(s.held_before("X"), ["nested", "A", "H"]);
    assert_eq!(s.engine.mode(), EngineMode::Paused);
    assert!(s.engine.holds()[0].breakpoint);
    s.engine.resume().unwrap();
    // X itself runs now; the same key holds again before B
    assert_eq!(s.held_before("B"), ["X", "Y"]);
    s.engine.enable_breakpoint(&s.path("B"), false).unwrap();
    s.engine.resume().unwrap();
    assert_eq!(s.finished(), ["B"]);
    // a disabled breakpoint does not fire
    s.engine.start(StartOptions::default()).unwrap();
    assert_eq!(s.finished(), ["nested", "A", "H", "X", "Y", "B"]);
    s.engine.remove_breakpoint(&s.path("X")).unwrap();
    assert!(s.engine.breakpoints().is_empty());
}

#[test]
fn breakpoints_need_a_folder_and_an_existing_state() {
    let s = Session::new(nested());
    assert!(matches!(s.engine.add_breakpoint(&s.path("X")), Err(rafcon_engine::ControlError::NoBreakpointKey(_))));
    let bad = StatePath::parse("NOPE/X").unwrap();
    assert!(matches!(s.engine.add_breakpoint(&bad), Err(rafcon_engine::ControlError::UnknownState(_))));
    assert!(matches!(s.engine.run_to(bad), Err(rafcon_engine::ControlError::UnknownState(_))));
}

#[test]
fn an_edit_while_execution_holds_decides_the_next_state() {
    let mut s = Session::new(nested());
    s.engine.run_to(s.path("H")).unwrap();
    s.held_before("H");
    // A now leaves the root directly: the held choice of H is made anew
    let root = StatePath::root(s.sm.root.id.clone());
    let a = s.path("A");
    let a_id = a.last().unwrap().clone();
    let container = s.sm.state(&root).unwrap().container().unwrap();
    let (tid, _) = container.transitions.iter().find(|(_, t)| t.from_state.as_ref() == Some(&a_id)).unwrap();
    let edit = Edit::ModifyTransition {
        container: root.clone(),
        id: *tid,
        from_state: Some(a_id),
        from_outcome: Some(OutcomeId(0)),
        to_state: root.last().unwrap().clone(),
        to_outcome: Some(OutcomeId(0)),
    };
    s.engine.apply_edit(edit).unwrap();
    s.engine.resume().unwrap();
    assert_eq!(s.finished(), Vec::<String>::new());
    assert_eq!(s.engine.join(Some(Duration::from_secs(5))).unwrap().outcome.name, "success");
}

/// Root (scoped `count` = 0) → Inc1 → Inc2 → Inc3 → success; each adds one to `count`, and its
/// `backward_execute` records the input it gets.
/// What the `backward_execute` behaviours saw: state name and input `n`.
type BackwardCalls = Arc<std::sync::Mutex<Vec<(String, Value)>>>;

fn increments() -> (StateMachine, NativeHost, BackwardCalls) {
    let mut b = Builder::new(StateType::Hierarchy, "increments");
    let root = b.root();
    let count = b.scoped_variable(&root, "count", "int", Value::Int(0)).unwrap();
    let mut prev: Option<StatePath> = None;
    for name in ["Inc1", "Inc2", "Inc3"] {
        let s = b.state(&root, StateType::Execution, name).unwrap();
        let n_in = b.input(&s, "n", "int", Value::Int(-1)).unwrap();
        let n_out = b.output(&s, "n", "int", Value::Int(-1)).unwrap();
        b.data_flow(&root, count, &s, n_in).unwrap();
        b.data_flow(&s, n_out, &root, count).unwrap();
        match &prev {
            None => b.start(&root, &s).unwrap(),
            Some(p) => b.transition(p, "success", &s).unwrap(),
        }
        prev = Some(s);
    }
    b.exit(prev.as_ref().unwrap(), "success", "success").unwrap();
    let seen = Arc::new(std::sync::Mutex::new(Vec::new()));
    let mut host = NativeHost::new();
    for name in ["Inc1", "Inc2", "Inc3"] {
        let log = seen.clone();
        host = host
            .register(name, |c| {
                let n = c.input("n").and_then(Value::as_i64).unwrap();
                c.set_output("n", Value::Int(n + 1));
                ScriptOutcome::Returned(Value::Int(0))
            })
            .register_backward(name, move |c| {
                log.lock().unwrap().push((c.state.name.clone(), c.input("n").cloned().unwrap_or(Value::None)));
                ScriptOutcome::Returned(Value::None)
            });
    }
    (b.finish(), host, seen)
}

/// Waits for the next hold; returns the states stepped back meanwhile.
fn stepped_back_until_held(events: &mut Subscription<rafcon_engine::Event>) -> Vec<String> {
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut back = Vec::new();
    loop {
        assert!(Instant::now() < deadline, "no hold; stepped back meanwhile: {back:?}");
        let Ok(Some(ev)) = events.next_timeout(Duration::from_millis(50)) else { continue };
        match &ev.kind {
            EventKind::SteppedBack { state, .. } => back.push(state.name.clone()),
            EventKind::Held { .. } => return back,
            EventKind::ModeChanged { mode: EngineMode::Finished } => return back,
            _ => {}
        }
    }
}

#[test]
fn a_backward_step_runs_backward_execute_with_the_inputs_restored_from_the_scoped_data() {
    let (sm, host, seen) = increments();
    let Session { engine, mut events, sm } = Session::with(sm, host, EngineConfig::default());
    engine.run_to(path_of(&sm, "Inc3")).unwrap();
    stepped_back_until_held(&mut events);
    engine.step_back().unwrap();
    assert_eq!(engine.mode(), EngineMode::Backward);
    assert_eq!(stepped_back_until_held(&mut events), ["Inc2"]);
    // RAFCON compat: backward_execute gets its inputs from the scoped data as it was after the state ran
    // (count == 2 after Inc2); then the data is restored to before it
    assert_eq!(seen.lock().unwrap().as_slice(), [("Inc2".to_string(), Value::Int(2))]);
    // RAFCON compat (spec 5.12): forward again from here, Inc2 (taken back) is skipped: Inc3 runs on the
    // data restored to before Inc2
    engine.resume().unwrap();
    let r = engine.join(Some(Duration::from_secs(5))).unwrap();
    assert_eq!(r.outcome.name, "success");
    let history = engine.history().unwrap();
    let inc3_input = history
        .records()
        .into_iter()
        .filter(|r| r.state.name == "Inc3" && matches!(r.kind, rafcon_engine::RecordKind::Call(_)))
        .map(|r| r.data.named_inputs(&r.state))
        .next_back()
        .unwrap();
    assert_eq!(inc3_input, [("n".to_string(), Value::Int(1))]);
}

#[test]
fn stepping_back_past_the_first_state_ends_the_run_with_the_scoped_data_at_its_start() {
    let (sm, host, seen) = increments();
    let Session { engine, mut events, sm } = Session::with(sm, host, EngineConfig::default());
    engine.run_to(path_of(&sm, "Inc3")).unwrap();
    stepped_back_until_held(&mut events);
    engine.step_back().unwrap();
    stepped_back_until_held(&mut events);
    engine.step_back().unwrap();
    assert_eq!(stepped_back_until_held(&mut events), ["Inc1", "increments"]);
    let r = engine.join(Some(Duration::from_secs(5))).expect("the run ends");
    assert_eq!(r.outcome.name, "preempted");
    let got: Vec<(String, Value)> = seen.lock().unwrap().clone();
    assert_eq!(got, [("Inc2".to_string(), Value::Int(2)), ("Inc1".to_string(), Value::Int(1))]);
}

#[test]
fn a_backward_step_into_a_container_re_enters_it_and_steps_through_its_children() {
    let mut s = Session::new(nested());
    s.engine.run_to(s.path("B")).unwrap();
    s.held_before("B");
    s.engine.step_back().unwrap();
    assert_eq!(stepped_back_until_held(&mut s.events), ["H"]);
    let active: Vec<String> = s.engine.active_states().into_iter().map(|a| a.name).collect();
    assert!(active.contains(&"H".to_string()), "H is active again: {active:?}");
    s.engine.step_back().unwrap();
    assert_eq!(stepped_back_until_held(&mut s.events), ["Y"]);
    // forward from inside H: Y runs again, then B
    s.engine.resume().unwrap();
    assert_eq!(s.finished(), ["Y", "B"]);

    // and backwards out of H: the root holds before H again; forward, H (taken back) is skipped and the
    // root goes on with B (RAFCON compat, spec 5.12)
    let mut s = Session::new(nested());
    s.engine.run_to(s.path("B")).unwrap();
    s.held_before("B");
    for expected in [vec!["H"], vec!["Y"], vec!["X", "H"]] {
        s.engine.step_back().unwrap();
        assert_eq!(stepped_back_until_held(&mut s.events), expected);
    }
    s.engine.step_into().unwrap();
    assert_eq!(s.finished(), ["B"]);
}

#[test]
fn stepping_back_needs_the_in_memory_history() {
    let config = EngineConfig { in_memory_history: false, ..EngineConfig::default() };
    let engine = Session::with(nested(), host(), config).engine;
    engine.step_into().unwrap();
    assert!(matches!(engine.step_back(), Err(rafcon_engine::ControlError::Unsupported(_))));
    engine.stop().unwrap();
}

// ------------------------------------------------------------------------------------------------------------
// Concurrent branches, breakpoints and run-only as RAFCON's engine does them (spec 5.10–5.12)

/// What the behaviours did: `X` for a run of X, `~X` for its `backward_execute`.
type Log = Arc<std::sync::Mutex<Vec<String>>>;

/// A host whose every state records its runs and backward runs in `log`; states named `Wait…` wait until
/// they are preempted.
fn logging_host(sm: &StateMachine, log: &Log) -> NativeHost {
    let mut names = Vec::new();
    sm.walk(true, &mut |_, s| names.push(s.name.clone()));
    let mut host = NativeHost::new();
    for name in names {
        let (run, back) = (log.clone(), log.clone());
        let waits = name.starts_with("Wait");
        host = host
            .register(name.clone(), move |c| {
                run.lock().unwrap().push(c.state.name.clone());
                if waits {
                    c.context.preemptive_wait(None);
                }
                ScriptOutcome::Returned(Value::Int(0))
            })
            .register_backward(name, move |c| {
                back.lock().unwrap().push(format!("~{}", c.state.name));
                ScriptOutcome::Returned(Value::None)
            });
    }
    host
}

/// Children of `parent` run one after the other and lead to its `success`.
fn chain(b: &mut Builder, parent: &StatePath, names: &[&str]) -> Vec<StatePath> {
    let kids: Vec<StatePath> = names.iter().map(|n| b.state(parent, StateType::Execution, n).unwrap()).collect();
    b.start(parent, &kids[0]).unwrap();
    for pair in kids.windows(2) {
        b.transition(&pair[0], "success", &pair[1]).unwrap();
    }
    b.exit(kids.last().unwrap(), "success", "success").unwrap();
    kids
}

/// Root → A → C → B; C is a barrier with the branches H1 (X1, Y1), H2 (X2, Y2, Z2) and E3, or (`preemptive`)
/// a preemptive concurrency state whose branch F1 finishes at once while H2 (Wait2, Y2) and Wait3 wait to
/// be preempted.
fn concurrent(preemptive: bool) -> StateMachine {
    let mut b = Builder::new(StateType::Hierarchy, "concurrent");
    let root = b.root();
    let a = b.state(&root, StateType::Execution, "A").unwrap();
    let kind = if preemptive { StateType::PreemptiveConcurrency } else { StateType::BarrierConcurrency };
    let c = b.state(&root, kind, "C").unwrap();
    let bb = b.state(&root, StateType::Execution, "B").unwrap();
    b.start(&root, &a).unwrap();
    b.transition(&a, "success", &c).unwrap();
    b.transition(&c, "success", &bb).unwrap();
    b.exit(&bb, "success", "success").unwrap();
    if preemptive {
        let f1 = b.state(&c, StateType::Execution, "F1").unwrap();
        let h2 = b.state(&c, StateType::Hierarchy, "H2").unwrap();
        chain(&mut b, &h2, &["Wait2", "Y2"]);
        b.state(&c, StateType::Execution, "Wait3").unwrap();
        b.exit(&f1, "success", "success").unwrap();
    } else {
        let h1 = b.state(&c, StateType::Hierarchy, "H1").unwrap();
        chain(&mut b, &h1, &["X1", "Y1"]);
        let h2 = b.state(&c, StateType::Hierarchy, "H2").unwrap();
        chain(&mut b, &h2, &["X2", "Y2", "Z2"]);
        b.state(&c, StateType::Execution, "E3").unwrap();
        b.exit(&c.child(&rafcon_model::StateId::decider()), "success", "success").unwrap();
    }
    b.finish()
}

fn logged(sm: StateMachine) -> (Session, Log) {
    let log: Log = Arc::default();
    let host = logging_host(&sm, &log);
    (Session::with(sm, host, EngineConfig::default()), log)
}

impl Session {
    /// Waits until execution comes to rest (every branch holds or has ended) or the run ends; the names of
    /// the states it holds before (a container held at its own end: its name), sorted.
    fn rest(&mut self) -> Vec<String> {
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            if self.engine.at_rest() {
                let mut names: Vec<String> =
                    self.engine.holds().iter().map(|h| self.sm.state(&h.before).unwrap().name.clone()).collect();
                names.sort();
                return names;
            }
            if self.engine.join(Some(Duration::from_millis(5))).is_some() {
                return Vec::new();
            }
            assert!(Instant::now() < deadline, "execution came neither to rest nor to an end");
        }
    }
}

fn taken(log: &Log) -> Vec<String> {
    std::mem::take(&mut *log.lock().unwrap())
}

/// Sorted, for branches that run in parallel.
fn sorted(mut v: Vec<String>) -> Vec<String> {
    v.sort();
    v
}

#[test]
fn step_over_with_concurrent_branches_runs_the_next_child_of_every_holding_branch() {
    let (mut s, log) = logged(concurrent(false));
    s.engine.run_to(s.path("C")).unwrap();
    assert_eq!(s.rest(), ["C"]);
    s.engine.step_into().unwrap();
    // entering C is the step: each hierarchy branch holds before its first child, E3 has run
    assert_eq!(s.rest(), ["X1", "X2"]);
    assert_eq!(taken(&log), ["A", "E3"]);
    s.engine.step_over().unwrap();
    assert_eq!(s.rest(), ["Y1", "Y2"], "every branch stepped over its child and holds again");
    assert_eq!(sorted(taken(&log)), ["X1", "X2"]);
    assert_eq!(s.engine.mode(), EngineMode::ForwardOver);
    s.engine.step_over().unwrap();
    // H1 has ended; H2 holds before its last child
    assert_eq!(s.rest(), ["Z2"]);
    s.engine.step_over().unwrap();
    // the target passes from H2 to C to the root, which holds before B
    assert_eq!(s.rest(), ["B"]);
    assert_eq!(sorted(taken(&log)), ["Decider", "Y1", "Y2", "Z2"]);
    s.engine.resume().unwrap();
    assert_eq!(s.engine.join(Some(Duration::from_secs(5))).unwrap().outcome.name, "success");
}

#[test]
fn step_out_of_concurrent_branches_holds_in_the_parent_of_the_concurrency_state() {
    let (mut s, log) = logged(concurrent(false));
    s.engine.run_to(s.path("C")).unwrap();
    s.rest();
    s.engine.step_into().unwrap();
    assert_eq!(s.rest(), ["X1", "X2"]);
    s.engine.step_out().unwrap();
    assert_eq!(s.engine.mode(), EngineMode::ForwardOut);
    assert_eq!(s.rest(), ["B"]);
    assert_eq!(sorted(taken(&log)), ["A", "Decider", "E3", "X1", "X2", "Y1", "Y2", "Z2"]);
    s.engine.stop().unwrap();
}

#[test]
fn stepping_back_into_a_finished_concurrency_state_takes_back_one_state_per_branch_and_every_branch_holds() {
    let (mut s, log) = logged(concurrent(false));
    s.engine.run_to(s.path("B")).unwrap();
    assert_eq!(s.rest(), ["B"]);
    taken(&log);
    s.engine.step_back().unwrap();
    // C is re-entered: its execution branch is taken back at once, each hierarchy branch holds at its end
    assert_eq!(s.rest(), ["H1", "H2"]);
    assert_eq!(taken(&log), ["~E3"]);
    s.engine.step_back().unwrap();
    assert_eq!(s.rest(), ["Y1", "Z2"]);
    assert_eq!(sorted(taken(&log)), ["~Y1", "~Z2"]);
    s.engine.step_back().unwrap();
    // H1 took back its first child and left; H2 holds before Y2
    assert_eq!(s.rest(), ["Y2"]);
    assert_eq!(sorted(taken(&log)), ["~X1", "~Y2"]);
    s.engine.step_back().unwrap();
    // the last branch left: so does C, and the root holds before it
    assert_eq!(s.rest(), ["C"]);
    assert_eq!(taken(&log), ["~X2"]);
    let history = s.engine.history().unwrap();
    let live: Vec<String> = history
        .records()
        .into_iter()
        .filter(|r| !r.undone && !matches!(r.kind, rafcon_engine::RecordKind::Start))
        .map(|r| r.state.name.clone())
        .collect();
    assert_eq!(live, ["concurrent", "A", "A"], "what is left: the root's call and A's call and return");
    // RAFCON compat (spec 5.12): forward again, C (taken back) is skipped: the root goes on with B and ends
    s.engine.step_into().unwrap();
    assert_eq!(s.rest(), Vec::<String>::new());
    assert_eq!(taken(&log), ["B"]);
}

#[test]
fn a_forward_command_in_a_re_entered_concurrency_state_runs_it_to_its_end() {
    let (mut s, log) = logged(concurrent(false));
    s.engine.run_to(s.path("B")).unwrap();
    s.rest();
    s.engine.step_back().unwrap();
    s.rest();
    s.engine.step_back().unwrap();
    assert_eq!(s.rest(), ["Y1", "Z2"]);
    taken(&log);
    s.engine.resume().unwrap();
    let r = s.engine.join(Some(Duration::from_secs(5))).unwrap();
    assert_eq!(r.outcome.name, "success");
    // the branches go on from where they held; E3, taken back, runs again
    assert_eq!(sorted(taken(&log)), ["B", "Decider", "E3", "Y1", "Z2"]);
}

#[test]
fn a_branch_its_sibling_preempts_while_execution_holds_keeps_holding_until_the_next_command() {
    let (mut s, log) = logged(concurrent(true));
    s.engine.run_to(s.path("C")).unwrap();
    s.rest();
    s.engine.step_into().unwrap();
    // F1 has finished and preempted its siblings: H2, preempted while it holds before its first child,
    // holds on
    assert_eq!(s.rest(), ["Wait2"]);
    assert!(s.engine.join(Some(Duration::ZERO)).is_none(), "the run waits for the held branch");
    s.engine.step_into().unwrap();
    // released, the preempted branch ends without starting Wait2; C ends, the root holds before B
    assert_eq!(s.rest(), ["B"]);
    assert_eq!(sorted(taken(&log)), ["A", "F1", "Wait3"], "Wait2 never started");
    s.engine.resume().unwrap();
    assert_eq!(s.engine.join(Some(Duration::from_secs(5))).unwrap().outcome.name, "success");
}

#[test]
fn a_stop_at_a_breakpoint_never_starts_the_held_state_and_its_container_ends_preempted() {
    let (mut s, log) = logged(nested());
    s.engine.set_state_folders(folders(&s));
    s.engine.add_breakpoint(&s.path("Y")).unwrap();
    s.engine.start(StartOptions::default()).unwrap();
    assert_eq!(s.held_before("Y"), ["nested", "A", "H", "X"]);
    assert!(s.engine.holds()[0].breakpoint);
    s.engine.stop().unwrap();
    let entered = s.finished();
    assert!(entered.is_empty(), "nothing starts after the stop: {entered:?}");
    let r = s.engine.join(Some(Duration::from_secs(5))).unwrap();
    assert_eq!(r.outcome.name, "preempted");
    assert_eq!(r.states_executed, 4, "Y is not counted");
    assert_eq!(taken(&log), ["A", "X"]);
    let records = s.engine.history().unwrap().records();
    assert!(records.iter().all(|r| r.state.name != "Y"), "Y has no history record");
    let h_end = records
        .iter()
        .rfind(|r| r.state.name == "H" && matches!(r.kind, RecordKind::Return(CallType::Container, _)))
        .unwrap();
    let h_return = records.iter().rfind(|r| r.state.name == "H").unwrap();
    assert_eq!(h_return.outcome().unwrap().id, OutcomeId::PREEMPTED, "its container ends preempted");
    // RAFCON compat: H ends preempted, but its Return CONTAINER shows the outcome it had chosen: none
    assert!(h_end.outcome().is_none(), "H's return record has no outcome: {:?}", h_end.kind);
}

#[test]
fn a_backward_step_at_a_breakpoint_takes_back_the_state_before_the_held_one() {
    let (mut s, log) = logged(nested());
    s.engine.set_state_folders(folders(&s));
    s.engine.add_breakpoint(&s.path("Y")).unwrap();
    s.engine.start(StartOptions::default()).unwrap();
    s.held_before("Y");
    taken(&log);
    s.engine.step_back().unwrap();
    // X is taken back, Y never ran (RAFCON would run Y first); X was H's first child, so H leaves too and
    // the root holds before it
    assert_eq!(s.rest(), ["H"]);
    assert_eq!(taken(&log), ["~X"]);
    s.engine.stop().unwrap();
}

#[test]
fn a_step_over_at_a_breakpoint_runs_the_held_container_whole() {
    let (mut s, log) = logged(nested());
    s.engine.set_state_folders(folders(&s));
    s.engine.add_breakpoint(&s.path("H")).unwrap();
    s.engine.start(StartOptions::default()).unwrap();
    s.held_before("H");
    s.engine.step_over().unwrap();
    assert_eq!(s.rest(), ["B"]);
    assert_eq!(taken(&log), ["A", "X", "Y"]);
    s.engine.stop().unwrap();
}

#[test]
fn run_only_stops_before_the_next_sibling_but_a_state_leading_to_the_root_outcome_ends_the_run_on_it() {
    let (mut s, log) = logged(nested());
    s.engine.run_selected(s.path("A"), true).unwrap();
    assert_eq!(s.finished(), ["nested", "A"]);
    assert_eq!(s.engine.join(Some(Duration::from_secs(5))).unwrap().outcome.name, "preempted");
    assert_eq!(taken(&log), ["A"]);
    // RAFCON stops at the next decision point of the selected state's container: after the root's last
    // state there is none, and the run ends normally
    s.engine.run_selected(s.path("B"), true).unwrap();
    assert_eq!(s.finished(), ["nested", "B"]);
    assert_eq!(s.engine.join(Some(Duration::from_secs(5))).unwrap().outcome.name, "success");
}

#[test]
fn step_commands_on_a_stopped_machine_start_it_in_their_own_mode() {
    let mut s = Session::new(nested());
    s.engine.step_over().unwrap();
    assert_eq!(s.held_before("A"), ["nested"]);
    assert_eq!(s.engine.mode(), EngineMode::ForwardOver);
    s.engine.step_over().unwrap();
    assert_eq!(s.held_before("H"), ["A"]);
    s.engine.stop().unwrap();
    s.finished();
    s.engine.step_out().unwrap();
    assert_eq!(s.held_before("A"), ["nested"]);
    assert_eq!(s.engine.mode(), EngineMode::ForwardOut);
    s.engine.stop().unwrap();
}
