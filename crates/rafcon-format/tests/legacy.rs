//! Older layouts and spellings RAFCON still reads (spec 2.1, 2.3, 2.10) load, and save in the current form.

#![allow(clippy::unwrap_used)]

mod common;

use rafcon_model::{DataPortId, OutcomeId, PortKind, StateId, StatePath, StateType, Value};
use std::path::Path;

fn write(dir: &Path, rel: &str, text: &str) {
    let p = dir.join(rel);
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    std::fs::write(p, text).unwrap();
}

/// A 0.x–2.1 machine: the root lives in the folder named by `root_state_storage_id`; classes are spelled
/// `rafcon.statemachine.*`; `income` and `description` are missing; scoped variables use
/// `scoped_variable_id`; the header uses `version`.
fn nested_machine(dir: &Path) {
    write(
        dir,
        "statemachine.json",
        r#"{"creation_time": "2016-01-01 00:00:00", "version": "None", "used_rafcon_version": "0.9.0", "root_state_storage_id": "root_ROOTAA"}"#,
    );
    write(dir, "meta_data.json", "{}");
    write(
        dir,
        "root_ROOTAA/meta.json",
        r#"{"__jsonqualname__": "rafcon.statemachine.states.hierarchy_state.HierarchyState", "state_id": "ROOTAA", "name": "root",
            "outcomes": {"0": {"__jsonqualname__": "rafcon.statemachine.outcome.Outcome", "outcome_id": 0, "name": "success"}},
            "input_data_ports": {"0": {"__jsonqualname__": "rafcon.statemachine.data_port.DataPort", "data_port_id": 0, "name": "n", "data_type": {"__type__": "__builtin__.int"}, "default_value": "7"}},
            "output_data_ports": {},
            "scoped_variables": {"1": {"__jsonqualname__": "rafcon.statemachine.scope.ScopedVariable", "scoped_variable_id": 1, "name": "acc", "data_type": {"__type__": "__builtin__.float"}, "default_value": 0.0}},
            "transitions": {"1": {"__jsonqualname__": "rafcon.statemachine.transition.Transition", "transition_id": 1, "from_state": "ROOTAA", "from_outcome": null, "to_state": "CHILDA", "to_outcome": null},
                            "2": {"__jsonqualname__": "rafcon.statemachine.state_elements.transition.Transition", "transition_id": 2, "from_state": "CHILDA", "from_outcome": 0, "to_state": "ROOTAA", "to_outcome": 0}},
            "data_flows": {}}"#,
    );
    write(
        dir,
        "root_ROOTAA/meta_data.json",
        r#"{"gui": {"editor_gaphas": {"size": {"__jsonqualname__": "__builtin__.tuple", "items": [100, 50]}}}}"#,
    );
    write(
        dir,
        "root_ROOTAA/child$CHILDA/core_data.json",
        r#"{"__jsonqualname__": "rafcon.statemachine.states.execution_state.ExecutionState", "state_id": "CHILDA", "name": "child",
            "outcomes": {"0": {"__jsonqualname__": "rafcon.core.state_elements.outcome.Outcome", "outcome_id": 0, "name": "success"}},
            "input_data_ports": {}, "output_data_ports": {}}"#,
    );
    write(dir, "root_ROOTAA/child$CHILDA/script.py", "def execute(self, inputs, outputs, gvm):\n    return 0\n");
}

#[test]
fn a_machine_with_root_state_storage_id_and_old_class_names_loads() {
    let dir = tempfile::tempdir().unwrap();
    nested_machine(dir.path());
    let loaded = rafcon_format::load(dir.path());
    assert!(!loaded.has_errors(), "{:#?}", loaded.diagnostics);
    assert_eq!(loaded.layout, rafcon_format::Layout::RootStateStorageId);
    let sm = loaded.machine.unwrap();
    assert_eq!(sm.version.as_deref(), Some("None"), "the legacy `version` key is read");
    assert_eq!(sm.root.state_type(), StateType::Hierarchy);
    assert!(sm.root.outcomes.contains_key(&OutcomeId::ABORTED), "reserved outcomes are added");
    assert_eq!(
        sm.root.input_data_ports.get(&DataPortId(0)).unwrap().default_value,
        Value::Int(7),
        "string defaults are converted"
    );
    assert_eq!(sm.root.port(DataPortId(1)).map(|(k, p)| (k, p.name.as_str())), Some((PortKind::Scoped, "acc")));
    let c = sm.root.container().unwrap();
    assert!(
        c.start_transition().is_some(),
        "a transition from the container itself without outcome is the start transition"
    );
    let child = sm.state(&StatePath(vec![StateId::new("ROOTAA"), StateId::new("CHILDA")])).unwrap();
    assert_eq!(child.state_type(), StateType::Execution);
    assert!(!sm.root.meta.is_none(), "the root's layout comes from its own folder, not the machine folder");
}

#[test]
fn saving_a_nested_machine_writes_the_flat_layout() {
    let dir = tempfile::tempdir().unwrap();
    nested_machine(dir.path());
    let sm = rafcon_format::load(dir.path()).machine.unwrap();
    let out = tempfile::tempdir().unwrap();
    rafcon_format::save(&sm, out.path()).unwrap();
    let core = std::fs::read_to_string(out.path().join("core_data.json")).unwrap();
    assert!(core.starts_with("{\n    \"__jsonqualname__\": \"rafcon.core.states.hierarchy_state.HierarchyState\", \n"));
    assert!(core.contains(
        "\"income\": {\n        \"__jsonqualname__\": \"rafcon.core.state_elements.logical_port.Income\"\n    }"
    ));
    assert!(out.path().join("child_CHILDA/script.py").is_file(), "children get NAME_ID folders");
    let header = std::fs::read_to_string(out.path().join("statemachine.json")).unwrap();
    assert!(!header.contains("root_state_storage_id"));
    let again = rafcon_format::load(out.path());
    assert!(!again.has_errors(), "{:#?}", again.diagnostics);
    assert_eq!(again.machine.unwrap().root, sm.root);
}

#[test]
fn a_very_old_machine_with_root_state_id_loads() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(
        d,
        "statemachine.json",
        r#"{"creation_time": "2015-01-01 00:00:00", "root_state_id": "OLDROO", "version": null}"#,
    );
    write(
        d,
        "OLDROO/core_data.json",
        r#"{"__jsonqualname__": "rafcon.statemachine.states.execution_state.ExecutionState", "state_id": "OLDROO", "name": "old",
            "outcomes": {}, "input_data_ports": {}, "output_data_ports": {}, "description": ""}"#,
    );
    write(d, "OLDROO/script.py", "def execute(self, inputs, outputs, gvm):\n    return 'aborted'\n");
    let loaded = rafcon_format::load(d);
    assert!(!loaded.has_errors(), "{:#?}", loaded.diagnostics);
    assert_eq!(loaded.layout, rafcon_format::Layout::RootStateId);
    let sm = loaded.machine.unwrap();
    assert_eq!(sm.root.outcomes.len(), 2, "an empty outcome map still gets aborted and preempted");
    assert_eq!(sm.root.description, None, "an empty description is null");
}

#[test]
fn a_library_state_listing_ports_the_old_way_gets_runtime_values() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(
        d,
        "statemachine.json",
        r#"{"creation_time": "2017-01-01 00:00:00", "state_machine_version": null, "used_rafcon_version": "0.12.0"}"#,
    );
    write(
        d,
        "core_data.json",
        r#"{"__jsonqualname__": "rafcon.core.states.library_state.LibraryState", "state_id": "LIBOLD", "name": "old lib",
            "library_path": "nowhere", "library_name": "gone", "version": "0.1", "outcomes": {},
            "input_data_ports": {"3": {"__jsonqualname__": "rafcon.core.state_elements.data_port.InputDataPort", "data_port_id": 3, "name": "t", "data_type": {"__type__": "__builtin__.float"}, "default_value": 2.5}},
            "output_data_ports": {}}"#,
    );
    let loaded = rafcon_format::load(d);
    let sm = loaded.machine.as_ref().unwrap();
    let lib = sm.root.library().unwrap();
    assert_eq!(lib.input_data_port_runtime_values.get(&DataPortId(3)), Some(&Value::Float(2.5)));
    assert_eq!(lib.use_runtime_value_input_data_ports.get(&DataPortId(3)), Some(&true));
    assert!(common::codes(&loaded).contains(&"library-missing".to_string()));
}
