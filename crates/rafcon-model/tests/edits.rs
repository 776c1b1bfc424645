//! Edits obey the rules of spec section 3: valid ones apply with RAFCON's side effects, invalid ones are
//! refused with a reason and leave the machine exactly as it was, and every inverse undoes exactly.

#![allow(clippy::unwrap_used)]

use rafcon_model::*;
use std::path::Path;

fn fixture(name: &str) -> StateMachine {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/rafcon_saved").join(name);
    let l = rafcon_format::load(&dir);
    assert!(!l.has_errors(), "{:#?}", l.diagnostics);
    l.machine.unwrap()
}

fn p(s: &str) -> StatePath {
    StatePath::parse(s).unwrap()
}

fn id(s: &str) -> StateId {
    StateId::new(s)
}

/// Applies an edit that must be refused, and checks that nothing changed.
fn refused(sm: &mut StateMachine, e: Edit) -> String {
    let before = sm.clone();
    let err = apply(sm, e).expect_err("the edit should be refused");
    assert_eq!(*sm, before, "a refused edit changes nothing");
    err.to_string()
}

/// Applies an edit that must succeed, then checks that its inverse restores the machine exactly and that
/// the normalised edit redoes it exactly.
fn applied(sm: &mut StateMachine, e: Edit) -> Applied {
    let before = sm.clone();
    let a = apply(sm, e).unwrap_or_else(|e| panic!("the edit should apply: {e}"));
    let after = sm.clone();
    let mut undo = sm.clone();
    apply(&mut undo, a.inverse.clone()).unwrap();
    assert_eq!(undo, before, "the inverse restores the machine");
    apply(&mut undo, a.edit.clone()).unwrap();
    assert_eq!(undo, after, "the normalised edit redoes it");
    a
}

fn transition(container: &str, from: Option<(&str, i64)>, to_state: &str, to_outcome: Option<i64>) -> Edit {
    Edit::AddTransition {
        container: p(container),
        id: None,
        from_state: from.map(|f| id(f.0)),
        from_outcome: from.map(|f| OutcomeId(f.1)),
        to_state: id(to_state),
        to_outcome: to_outcome.map(OutcomeId),
    }
}

fn rules_hold(sm: &StateMachine) {
    let mut out = Vec::new();
    rules::check_tree(&sm.root, &sm.root_path(), &mut out);
    assert!(out.iter().all(|d| !d.is_error()), "{out:#?}");
}

#[test]
fn transitions_follow_spec_3_2() {
    let mut sm = fixture("counting_loop");
    // Free the outcome `again` of CHECKS first: each outcome starts at most one transition.
    let again = sm.root.container().unwrap().transition_from(&id("CHECKS"), OutcomeId(1)).unwrap().id;
    applied(&mut sm, Edit::RemoveTransition { container: p("LOOPRT"), id: again });
    // A self loop is fine.
    applied(&mut sm, transition("LOOPRT", Some(("CHECKS", 1)), "CHECKS", None));
    let msg = refused(&mut sm, transition("LOOPRT", Some(("CHECKS", 1)), "INITST", None));
    assert!(msg.contains("already has transition"), "{msg}");
    // A transition to a child must not name an outcome.
    sm = fixture("counting_loop");
    applied(&mut sm, Edit::RemoveTransition { container: p("LOOPRT"), id: again });
    let msg = refused(&mut sm, transition("LOOPRT", Some(("CHECKS", 1)), "INITST", Some(0)));
    assert!(msg.contains("names an outcome"), "{msg}");
    // A second start transition is refused.
    let msg = refused(&mut sm, transition("LOOPRT", None, "COUNTU", None));
    assert!(msg.contains("start transition"), "{msg}");
    // Outcomes must exist; targets must be children.
    refused(&mut sm, transition("LOOPRT", Some(("CHECKS", 7)), "INITST", None));
    refused(&mut sm, transition("LOOPRT", Some(("CHECKS", 1)), "NOSUCH", None));
    refused(&mut sm, transition("LOOPRT", Some(("CHECKS", 1)), "LOOPRT", Some(5)));
    // The start transition may go straight to the container's outcome.
    let start = sm.root.container().unwrap().start_transition().unwrap().id;
    applied(&mut sm, Edit::RemoveTransition { container: p("LOOPRT"), id: start });
    applied(&mut sm, transition("LOOPRT", None, "LOOPRT", Some(0)));
}

#[test]
fn a_transition_from_the_container_without_outcome_is_the_start_transition() {
    let mut sm = fixture("counting_loop");
    let start = sm.root.container().unwrap().start_transition().unwrap().id;
    applied(&mut sm, Edit::RemoveTransition { container: p("LOOPRT"), id: start });
    // With an outcome it is a transition from the container itself, which is refused.
    refused(&mut sm, transition("LOOPRT", Some(("LOOPRT", 0)), "COUNTU", None));
    let e = Edit::AddTransition {
        container: p("LOOPRT"),
        id: None,
        from_state: Some(id("LOOPRT")),
        from_outcome: None,
        to_state: id("COUNTU"),
        to_outcome: None,
    };
    let a = applied(&mut sm, e);
    assert!(matches!(a.edit, Edit::AddTransition { from_state: None, from_outcome: None, .. }));
    assert_eq!(sm.root.container().unwrap().start_transition().unwrap().to_state, Some(id("COUNTU")));
}

fn flow(container: &str, from: (&str, i64), to: (&str, i64)) -> Edit {
    Edit::AddDataFlow {
        container: p(container),
        id: None,
        from_state: id(from.0),
        from_key: DataPortId(from.1),
        to_state: id(to.0),
        to_key: DataPortId(to.1),
    }
}

fn port(path: &str, kind: PortKind, name: &str, ty: &str) -> Edit {
    Edit::AddPort {
        path: p(path),
        kind,
        id: None,
        name: name.into(),
        data_type: DataType::new(ty),
        default_value: Value::None,
    }
}

#[test]
fn data_flow_types_follow_single_inheritance() {
    let mut sm = fixture("counting_loop");
    for (ty, name) in [("bool", "b"), ("float", "f"), ("object", "o"), ("str", "s")] {
        applied(&mut sm, port("LOOPRT/INITST", PortKind::Output, name, ty));
    }
    let out = |sm: &StateMachine, name: &str| {
        sm.state(&p("LOOPRT/INITST")).unwrap().output_data_ports.values().find(|x| x.name == name).unwrap().id.0
    };
    let (b, f, o, s) = (out(&sm, "b"), out(&sm, "f"), out(&sm, "o"), out(&sm, "s"));
    // COUNTU's input 0 is an int.
    applied(&mut sm, flow("LOOPRT", ("INITST", b), ("COUNTU", 0)));
    applied(&mut sm, flow("LOOPRT", ("INITST", o), ("COUNTU", 0)));
    let msg = refused(&mut sm, flow("LOOPRT", ("INITST", f), ("COUNTU", 0)));
    assert!(msg.contains("cannot match"), "{msg}");
    refused(&mut sm, flow("LOOPRT", ("INITST", s), ("COUNTU", 0)));
    // Source and target kinds: a child's input is no source, the container's input no target.
    refused(&mut sm, flow("LOOPRT", ("COUNTU", 0), ("CHECKS", 0)));
    refused(&mut sm, flow("LOOPRT", ("INITST", 0), ("LOOPRT", 0)));
    // Scoped variable to scoped variable is refused; an identical flow twice too.
    applied(&mut sm, port("LOOPRT", PortKind::Scoped, "other", "int"));
    let other = sm.root.scoped_variables().unwrap().values().find(|x| x.name == "other").unwrap().id.0;
    refused(&mut sm, flow("LOOPRT", ("LOOPRT", 2), ("LOOPRT", other)));
    refused(&mut sm, flow("LOOPRT", ("LOOPRT", 2), ("COUNTU", 0)));
}

#[test]
fn removing_a_state_removes_its_connections() {
    let mut sm = fixture("counting_loop");
    applied(&mut sm, Edit::RemoveState { path: p("LOOPRT/COUNTU") });
    let c = sm.root.container().unwrap();
    assert!(c.transitions.values().all(|t| t.from_state != Some(id("COUNTU")) && t.to_state != Some(id("COUNTU"))));
    assert!(c.data_flows.values().all(|f| f.from_state != id("COUNTU") && f.to_state != id("COUNTU")));
    rules_hold(&sm);
    refused(&mut sm, Edit::RemoveState { path: p("LOOPRT") });
    refused(&mut sm, Edit::RemoveState { path: p("LOOPRT/NOSUCH") });
}

#[test]
fn removing_an_outcome_removes_the_transitions_through_it() {
    let mut sm = fixture("counting_loop");
    applied(&mut sm, Edit::RemoveOutcome { path: p("LOOPRT/CHECKS"), id: OutcomeId(1) });
    assert!(sm.root.container().unwrap().transition_from(&id("CHECKS"), OutcomeId(1)).is_none());
    // The root's own outcome: internal transitions ending in it go too.
    applied(&mut sm, Edit::RemoveOutcome { path: p("LOOPRT"), id: OutcomeId(0) });
    assert!(sm.root.container().unwrap().transitions.values().all(|t| t.to_outcome != Some(OutcomeId(0))));
    let msg = refused(&mut sm, Edit::RemoveOutcome { path: p("LOOPRT/CHECKS"), id: OutcomeId::ABORTED });
    assert!(msg.contains("reserved"));
    refused(&mut sm, Edit::RenameOutcome { path: p("LOOPRT/CHECKS"), id: OutcomeId::PREEMPTED, name: "x".into() });
    refused(&mut sm, Edit::AddOutcome { path: p("LOOPRT/CHECKS"), id: Some(OutcomeId(0)), name: "again2".into() });
    refused(&mut sm, Edit::AddOutcome { path: p("LOOPRT/CHECKS"), id: None, name: "done".into() });
    let a = applied(&mut sm, Edit::AddOutcome { path: p("LOOPRT/CHECKS"), id: None, name: "maybe".into() });
    assert!(matches!(a.edit, Edit::AddOutcome { id: Some(OutcomeId(1)), .. }), "the smallest free id is used");
}

#[test]
fn removing_a_port_removes_its_data_flows() {
    let mut sm = fixture("counting_loop");
    applied(&mut sm, Edit::RemovePort { path: p("LOOPRT/COUNTU"), kind: PortKind::Output, id: DataPortId(1) });
    assert!(
        sm.root
            .container()
            .unwrap()
            .data_flows
            .values()
            .all(|f| !(f.from_state == id("COUNTU") && f.from_key == DataPortId(1)))
    );
    applied(&mut sm, Edit::RemovePort { path: p("LOOPRT"), kind: PortKind::Scoped, id: DataPortId(2) });
    assert!(
        sm.root
            .container()
            .unwrap()
            .data_flows
            .values()
            .all(|f| f.from_key != DataPortId(2) || f.from_state != id("LOOPRT"))
    );
    rules_hold(&sm);
}

#[test]
fn port_names_are_unique_per_group_and_defaults_fit_their_type() {
    let mut sm = fixture("counting_loop");
    // COUNTU has an input and an output both named n: allowed across groups, not within.
    refused(&mut sm, port("LOOPRT/COUNTU", PortKind::Input, "n", "int"));
    refused(
        &mut sm,
        Edit::RenamePort { path: p("LOOPRT/CHECKS"), kind: PortKind::Input, id: DataPortId(1), name: "n".into() },
    );
    refused(&mut sm, port("LOOPRT/COUNTU", PortKind::Input, "t", "no such type!"));
    let set = |v: Value| Edit::SetPortDefault {
        path: p("LOOPRT/CHECKS"),
        kind: PortKind::Input,
        id: DataPortId(1),
        default_value: v,
    };
    let a = applied(&mut sm, set(Value::str("12")));
    assert!(
        matches!(a.edit, Edit::SetPortDefault { default_value: Value::Int(12), .. }),
        "a string default is converted"
    );
    refused(&mut sm, set(Value::str("twelve")));
    refused(&mut sm, set(Value::Float(1.5)));
    applied(&mut sm, set(Value::None));
    // Changing the type of a connected port re-checks its data flows.
    let msg = refused(
        &mut sm,
        Edit::SetPortType {
            path: p("LOOPRT/CHECKS"),
            kind: PortKind::Input,
            id: DataPortId(1),
            data_type: DataType::new("str"),
            default_value: None,
            keep_default: false,
        },
    );
    assert!(msg.contains("cannot match"), "{msg}");
    let a = applied(
        &mut sm,
        Edit::SetPortType {
            path: p("LOOPRT/CHECKS"),
            kind: PortKind::Input,
            id: DataPortId(0),
            data_type: DataType::new("object"),
            default_value: None,
            keep_default: false,
        },
    );
    assert!(
        matches!(a.edit, Edit::SetPortType { default_value: Some(Value::Int(0)), .. }),
        "a default that fits is kept"
    );
    // RAFCON compat: the data_type setter changes only the type; a default that no longer fits stays.
    let added = applied(&mut sm, port("LOOPRT/CHECKS", PortKind::Input, "free", "int"));
    let Edit::AddPort { id: Some(free), .. } = added.edit else { panic!("the port gets an id") };
    let retype = |data_type: &str, keep_default: bool| Edit::SetPortType {
        path: p("LOOPRT/CHECKS"),
        kind: PortKind::Input,
        id: free,
        data_type: DataType::new(data_type),
        default_value: Some(Value::Float(2.5)),
        keep_default,
    };
    applied(&mut sm, retype("float", false));
    let a = applied(&mut sm, retype("str", true));
    assert!(matches!(a.edit, Edit::SetPortType { default_value: Some(Value::Float(f)), .. } if f == 2.5));
    let a = applied(&mut sm, retype("float", false));
    assert!(matches!(a.edit, Edit::SetPortType { default_value: Some(Value::Float(f)), .. } if f == 2.5));
    // RAFCON compat: change_data_type between int and float turns a None default into 0.
    let added = applied(&mut sm, port("LOOPRT/CHECKS", PortKind::Input, "empty", "int"));
    let Edit::AddPort { id: Some(empty), .. } = added.edit else { panic!("the port gets an id") };
    let a = applied(
        &mut sm,
        Edit::SetPortType {
            path: p("LOOPRT/CHECKS"),
            kind: PortKind::Input,
            id: empty,
            data_type: DataType::new("float"),
            default_value: None,
            keep_default: false,
        },
    );
    assert!(matches!(a.edit, Edit::SetPortType { default_value: Some(Value::Float(f)), .. } if f == 0.0));
}

#[test]
fn a_clashing_state_id_is_replaced() {
    let mut sm = fixture("counting_loop");
    let mut s = State::new(StateType::Execution, "clash");
    s.id = id("COUNTU");
    let a = applied(&mut sm, Edit::AddState { parent: p("LOOPRT"), state: Box::new(s), index: None });
    let Edit::AddState { state, .. } = &a.edit else { panic!() };
    assert_ne!(state.id, id("COUNTU"));
    assert_eq!(sm.root.container().unwrap().states.len(), 4);
    let mut s = State::new(StateType::Execution, "like the parent");
    s.id = id("LOOPRT");
    let a = applied(&mut sm, Edit::AddState { parent: p("LOOPRT"), state: Box::new(s), index: Some(0) });
    let Edit::AddState { state, index, .. } = &a.edit else { panic!() };
    assert_ne!(state.id, id("LOOPRT"));
    assert_eq!(*index, Some(0));
    assert_eq!(sm.root.container().unwrap().states.get_index(0).unwrap().0, &state.id);
    refused(
        &mut sm,
        Edit::AddState {
            parent: p("LOOPRT/COUNTU"),
            state: Box::new(State::new(StateType::Execution, "x")),
            index: None,
        },
    );
    let mut bad = State::new(StateType::Execution, "a/b");
    bad.id = id("SLASHY");
    refused(&mut sm, Edit::AddState { parent: p("LOOPRT"), state: Box::new(bad), index: None });
}

#[test]
fn barrier_states_keep_their_decider_and_connect_new_children_to_it() {
    let mut sm = fixture("all_types");
    let mut s = State::new(StateType::Execution, "branch 3");
    s.id = id("BRANC3");
    s.outcomes.insert(OutcomeId(1), Outcome { id: OutcomeId(1), name: "other".into() });
    applied(&mut sm, Edit::AddState { parent: p("ALLTYP/BARRIR"), state: Box::new(s), index: None });
    let c = sm.state(&p("ALLTYP/BARRIR")).unwrap().container().unwrap().clone();
    for o in [0, 1] {
        let t = c.transition_from(&id("BRANC3"), OutcomeId(o)).expect("connected to the decider");
        assert_eq!(t.to_state, Some(StateId::decider()));
    }
    assert!(c.transition_from(&id("BRANC3"), OutcomeId::ABORTED).is_none());
    let msg = refused(&mut sm, Edit::RemoveState { path: p("ALLTYP/BARRIR/unique_decider_state_id") });
    assert!(msg.contains("decider"));
    // Children of a barrier may only go to the decider (or aborted/preempted to the container's).
    refused(&mut sm, transition("ALLTYP/BARRIR", Some(("BRANC2", 3)), "BARRIR", Some(0)));
    // RAFCON compat: a DeciderState is an execution state with the decider's queries; only the barrier's
    // child `unique_decider_state_id` decides. Another one in a barrier is a child connected to the decider.
    let mut second = State::new_decider();
    second.id = id("DECID2");
    applied(&mut sm, Edit::AddState { parent: p("ALLTYP/BARRIR"), state: Box::new(second), index: None });
    let c = sm.state(&p("ALLTYP/BARRIR")).unwrap().container().unwrap().clone();
    let t = c.transition_from(&id("DECID2"), OutcomeId(0)).expect("a second decider is connected to the decider");
    assert_eq!(t.to_state, Some(StateId::decider()));
    applied(&mut sm, Edit::AddState { parent: p("ALLTYP"), state: Box::new(State::new_decider()), index: None });
    rules_hold(&sm);
}

#[test]
fn library_states_have_the_interface_of_their_library() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/rafcon_saved");
    let mut libs = rafcon_format::LibraryPaths::new();
    libs.mount("fixtures", std::fs::canonicalize(&dir).unwrap());
    let mut sm = rafcon_format::Loader::new(libs).load(&dir.join("library_user")).machine.unwrap();
    let lib = p("LIBUSR/LIBINS");
    refused(&mut sm, Edit::AddOutcome { path: lib.clone(), id: None, name: "x".into() });
    refused(&mut sm, port("LIBUSR/LIBINS", PortKind::Input, "x", "int"));
    refused(&mut sm, Edit::SetName { path: p("LIBUSR/LIBINS/LOOPRT/INITST"), name: "inside".into() });
    let a = applied(
        &mut sm,
        Edit::SetRuntimeValue {
            path: lib.clone(),
            kind: PortKind::Input,
            id: DataPortId(0),
            value: Value::str("9"),
            use_runtime_value: false,
        },
    );
    assert!(matches!(a.edit, Edit::SetRuntimeValue { value: Value::Int(9), .. }));
    applied(&mut sm, Edit::SetName { path: lib, name: "renamed".into() });
}

#[test]
fn changing_the_state_type_keeps_what_the_new_type_can_hold() {
    let mut sm = fixture("counting_loop");
    applied(&mut sm, Edit::ChangeStateType { path: p("LOOPRT"), state_type: StateType::BarrierConcurrency });
    let c = sm.root.container().unwrap();
    assert!(c.states.contains_key(&StateId::decider()));
    assert!(c.start_transition().is_none());
    assert!(
        c.transitions
            .values()
            .all(|t| t.to_state == Some(StateId::decider()) || t.from_outcome.is_some_and(|o| o.is_reserved()))
    );
    rules_hold(&sm);
    applied(&mut sm, Edit::ChangeStateType { path: p("LOOPRT"), state_type: StateType::PreemptiveConcurrency });
    assert!(!sm.root.container().unwrap().states.contains_key(&StateId::decider()));
    rules_hold(&sm);
    applied(&mut sm, Edit::ChangeStateType { path: p("LOOPRT/COUNTU"), state_type: StateType::Hierarchy });
    applied(&mut sm, Edit::ChangeStateType { path: p("LOOPRT"), state_type: StateType::Execution });
    assert!(sm.root.children().next().is_none());
    refused(&mut sm, Edit::ChangeStateType { path: p("LOOPRT"), state_type: StateType::Library });
}

#[test]
fn grouping_moves_states_and_reconnects_the_boundary() {
    let mut sm = fixture("counting_loop");
    let a = applied(
        &mut sm,
        Edit::Group {
            container: p("LOOPRT"),
            states: vec![id("COUNTU"), id("CHECKS")],
            scoped_variables: vec![],
            new_state_id: Some(id("GROUPD")),
            name: Some("counting".into()),
            counters: None,
            counters_after: None,
        },
    );
    assert!(matches!(a.edit, Edit::Group { .. }));
    rules_hold(&sm);
    let root = sm.root.container().unwrap();
    assert_eq!(root.states.len(), 2);
    let g = sm.state(&p("LOOPRT/GROUPD")).unwrap();
    let gc = g.container().unwrap();
    assert_eq!(gc.states.len(), 2);
    assert_eq!(gc.start_transition().unwrap().to_state, Some(id("COUNTU")), "entered where Init led");
    assert_eq!(root.transition_from(&id("INITST"), OutcomeId(0)).unwrap().to_state, Some(id("GROUPD")));
    // CHECKS.done left the group for the root's success: now through an outcome of the group.
    let inner = gc.transition_from(&id("CHECKS"), OutcomeId(0)).unwrap();
    assert_eq!(inner.to_state, Some(id("GROUPD")));
    let outer = root.transition_from(&id("GROUPD"), inner.to_outcome.unwrap()).unwrap();
    assert_eq!((outer.to_state.clone(), outer.to_outcome), (Some(id("LOOPRT")), Some(OutcomeId(0))));
    // Data: count and limit enter through inputs of the group, COUNTU.n leaves through an output.
    assert!(!g.input_data_ports.is_empty() && !g.output_data_ports.is_empty());
    refused(
        &mut sm,
        Edit::Group {
            container: p("LOOPRT"),
            states: vec![],
            scoped_variables: vec![],
            new_state_id: None,
            name: None,
            counters: None,
            counters_after: None,
        },
    );
    refused(
        &mut sm,
        Edit::Group {
            container: p("LOOPRT"),
            states: vec![id("NOSUCH")],
            scoped_variables: vec![],
            new_state_id: None,
            name: None,
            counters: None,
            counters_after: None,
        },
    );
}

#[test]
fn ungrouping_dissolves_a_hierarchy_into_its_parent() {
    let mut sm = fixture("counting_loop");
    let original_root = sm.root.clone();
    apply(
        &mut sm,
        Edit::Group {
            container: p("LOOPRT"),
            states: vec![id("COUNTU"), id("CHECKS")],
            scoped_variables: vec![],
            new_state_id: Some(id("GROUPD")),
            name: None,
            counters: None,
            counters_after: None,
        },
    )
    .unwrap();
    applied(&mut sm, Edit::Ungroup { path: p("LOOPRT/GROUPD"), counters: None, counters_after: None });
    rules_hold(&sm);
    let c = sm.root.container().unwrap();
    let orig = original_root.container().unwrap();
    assert_eq!(c.states.len(), 3);
    // The same control flow as before grouping.
    for (from, o) in [("INITST", 0), ("COUNTU", 0), ("CHECKS", 0), ("CHECKS", 1)] {
        let a = c.transition_from(&id(from), OutcomeId(o)).map(|t| (t.to_state.clone(), t.to_outcome));
        let b = orig.transition_from(&id(from), OutcomeId(o)).map(|t| (t.to_state.clone(), t.to_outcome));
        assert_eq!(a, b, "transition from {from}.{o}");
    }
    refused(&mut sm, Edit::Ungroup { path: p("LOOPRT/COUNTU"), counters: None, counters_after: None });
    refused(&mut sm, Edit::Ungroup { path: p("LOOPRT"), counters: None, counters_after: None });
}

#[test]
fn undo_and_redo_walk_the_history() {
    let mut sm = fixture("counting_loop");
    let original = sm.clone();
    let mut h = EditHistory::new();
    h.apply(&mut sm, Edit::SetName { path: p("LOOPRT/INITST"), name: "Start".into() }).unwrap();
    h.apply(&mut sm, Edit::RemoveState { path: p("LOOPRT/COUNTU") }).unwrap();
    let after_two = sm.clone();
    assert!(h.undo(&mut sm).unwrap().is_some());
    assert!(h.undo(&mut sm).unwrap().is_some());
    assert_eq!(sm, original);
    assert!(h.undo(&mut sm).unwrap().is_none(), "nothing more to undo");
    h.redo(&mut sm).unwrap();
    h.redo(&mut sm).unwrap();
    assert_eq!(sm, after_two);
    h.undo(&mut sm).unwrap();
    h.apply(&mut sm, Edit::SetDescription { path: p("LOOPRT"), description: Some("d".into()) }).unwrap();
    assert!(!h.can_redo(), "a new edit clears the redo list");
}

#[test]
fn a_failing_batch_changes_nothing() {
    let mut sm = fixture("counting_loop");
    let msg = refused(
        &mut sm,
        Edit::Batch {
            edits: vec![
                Edit::SetName { path: p("LOOPRT/INITST"), name: "ok".into() },
                Edit::RemoveState { path: p("LOOPRT/NOSUCH") },
            ],
        },
    );
    assert!(msg.contains("NOSUCH"));
    applied(
        &mut sm,
        Edit::Batch {
            edits: vec![
                Edit::SetName { path: p("LOOPRT/INITST"), name: "ok".into() },
                Edit::RemoveState { path: p("LOOPRT/COUNTU") },
            ],
        },
    );
}

#[test]
fn edits_round_trip_through_json() {
    let e = Edit::AddTransition {
        container: p("A/B"),
        id: None,
        from_state: Some(id("C")),
        from_outcome: Some(OutcomeId(0)),
        to_state: id("B"),
        to_outcome: Some(OutcomeId(-1)),
    };
    let text = serde_json::to_string(&e).unwrap();
    assert!(text.contains("\"op\":\"add_transition\""), "{text}");
    assert_eq!(serde_json::from_str::<Edit>(&text).unwrap(), e);
    let minimal: Edit =
        serde_json::from_str(r#"{"op":"add_port","path":"A","kind":"input","name":"x","data_type":"int"}"#).unwrap();
    assert!(matches!(minimal, Edit::AddPort { id: None, default_value: Value::None, .. }));
}

#[test]
fn states_round_trip_through_json_values_as_the_protocol_carries_them() {
    for name in ["counting_loop", "all_types"] {
        let sm = fixture(name);
        let v = serde_json::to_value(&*sm.root).unwrap();
        let back: State = serde_json::from_value(v).unwrap();
        assert_eq!(back, *sm.root, "{name}");
    }
}
