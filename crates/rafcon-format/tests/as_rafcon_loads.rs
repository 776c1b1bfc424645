//! What RAFCON 2.5.2 cannot load is an error, what it loads is not (spec 1.5, 2.4, 2.10, 3.3): class names,
//! required keys, versions, scoped variable defaults, LIBRARY_RECOVERY_MODE, broken data flows, files that
//! are no files, and huge values.

#![allow(clippy::unwrap_used)]

mod common;

use common::*;
use rafcon_format::Loader;
use rafcon_model::{Severity, Value};

const EXECUTION: &str = "rafcon.core.states.execution_state.ExecutionState";

fn errors(l: &rafcon_format::Loaded) -> Vec<&rafcon_model::Diagnostic> {
    l.diagnostics.iter().filter(|d| d.is_error()).collect()
}

#[test]
fn class_names_resolve_as_rafcon_resolves_them() {
    // Accepted: RAFCON's legacy names and the names its modules import.
    for ok in [
        "rafcon.statemachine.states.execution_state.ExecutionState",
        "rafcon.core.states.barrier_concurrency_state.ExecutionState",
    ] {
        let (_t, m) = counting_loop_copy();
        edit_file(&m.join("Init_INITST/core_data.json"), EXECUTION, ok);
        let l = rafcon_format::load(&m);
        assert!(errors(&l).is_empty(), "{ok}: {:#?}", l.diagnostics);
    }
    // Refused, each naming the file and the state.
    for bad in [
        "rafcon.core.states.no_such.State",
        "rafcon.core.states.hierarchy_state.ExecutionState",
        "rafcon.statemachine.states.foo.ExecutionState",
        "rafcon.core.states.state.State",
        "rafcon.core.states.concurrency_state.ConcurrencyState",
        "rafcon.core.states.container_state.ContainerState",
        "rafcon.core.state_elements.logical_port.Outcome",
    ] {
        let (_t, m) = counting_loop_copy();
        let file = m.join("Init_INITST/core_data.json");
        edit_file(&file, EXECUTION, bad);
        let l = rafcon_format::load(&m);
        let e = errors(&l);
        let d = e.iter().find(|d| d.file.as_deref() == Some(file.as_path())).unwrap_or_else(|| panic!("{bad}: {e:#?}"));
        assert_eq!(d.state_path.as_ref().unwrap().to_string(), "LOOPRT/INITST", "{bad}");
        assert!(d.message.contains(bad), "{bad}: {}", d.message);
    }
}

#[test]
fn a_root_of_the_abstract_container_state_is_an_error() {
    let (_t, m) = counting_loop_copy();
    edit_file(
        &m.join("core_data.json"),
        "rafcon.core.states.hierarchy_state.HierarchyState",
        "rafcon.core.states.container_state.ContainerState",
    );
    let l = rafcon_format::load(&m);
    let d = find(&l, "abstract-class");
    assert!(d.message.contains("root"), "{}", d.message);
    assert_eq!(d.state_path.as_ref().unwrap().to_string(), "LOOPRT");
}

#[test]
fn an_unknown_type_anywhere_in_the_file_is_an_error() {
    let (_t, m) = counting_loop_copy();
    // In a default value, not in a data type: RAFCON's decoder resolves it all the same.
    let file = m.join("Done_n__limit_CHECKS/core_data.json");
    edit_file(&file, "\"default_value\": 3", "\"default_value\": {\"__type__\": \"no_such_type\"}");
    let l = rafcon_format::load(&m);
    let d = find(&l, "data-type-invalid");
    assert_eq!(d.file.as_deref(), Some(file.as_path()));
    assert!(d.message.contains("no_such_type"), "{}", d.message);
}

#[test]
fn keys_rafcon_requires_are_required() {
    for (file, key) in [
        ("core_data.json", "\"transitions\""),
        ("core_data.json", "\"scoped_variables\""),
        ("Init_INITST/core_data.json", "\"output_data_ports\""),
    ] {
        let (_t, m) = counting_loop_copy();
        let path = m.join(file);
        edit_file(&path, key, "\"renamed_away\"");
        let l = rafcon_format::load(&m);
        let d = find(&l, "key-missing");
        assert!(d.message.contains(&key[1..key.len() - 1]), "{key}: {}", d.message);
        assert_eq!(d.file.as_deref(), Some(path.as_path()));
        assert!(d.state_path.is_some());
    }
    // A port without its default value.
    let (_t, m) = counting_loop_copy();
    edit_file(&m.join("Done_n__limit_CHECKS/core_data.json"), "\"default_value\": 3", "\"no_default\": 3");
    assert!(find(&rafcon_format::load(&m), "key-missing").message.contains("default_value"));
}

#[test]
fn the_header_needs_a_machine_version_and_a_parsable_rafcon_version() {
    let (_t, m) = counting_loop_copy();
    let header = m.join("statemachine.json");
    edit_file(&header, "\"2.5.2\"", "\"2.4.0a1+local.3\"");
    assert!(errors(&rafcon_format::load(&m)).is_empty(), "a PEP 440 version with pre-release and local parts");
    edit_file(&header, "\"2.4.0a1+local.3\"", "\"not a version\"");
    let l = rafcon_format::load(&m);
    let d = find(&l, "header-invalid");
    assert_eq!(d.file.as_deref(), Some(header.as_path()));
    assert!(d.message.contains("used_rafcon_version"), "{}", d.message);
    assert!(l.machine.as_ref().unwrap().used_rafcon_version.is_none(), "repaired: saving writes our version");
    let (_t, m) = counting_loop_copy();
    edit_file(&m.join("statemachine.json"), "\"state_machine_version\"", "\"other\"");
    assert!(find(&rafcon_format::load(&m), "header-invalid").message.contains("state_machine_version"));
}

#[test]
fn a_scoped_variable_of_another_type_than_its_default_is_an_error_except_in_recovery_mode() {
    let (_t, m) = counting_loop_copy();
    let root = m.join("core_data.json");
    let text = std::fs::read_to_string(&root).unwrap();
    // The scoped variable `count` (an int, default 0) gets `data_type: null`: RAFCON refuses 0 for NoneType.
    let at = text.find("\"scoped_variables\"").unwrap();
    let (head, tail) = text.split_at(at);
    let tail = tail.replacen("{\n                \"__type__\": \"__builtin__.int\"\n            }", "null", 1);
    assert_ne!(format!("{head}{tail}"), text);
    std::fs::write(&root, format!("{head}{tail}")).unwrap();
    let l = rafcon_format::load(&m);
    let d = find(&l, "default-type-mismatch");
    assert_eq!(d.severity, Severity::Error);
    assert_eq!(d.state_path.as_ref().unwrap().to_string(), "LOOPRT");
    assert!(d.message.contains("rafcon save --force writes None"), "{}", d.message);
    let l = Loader::default().with_recovery_mode(true).load(&m);
    assert!(errors(&l).is_empty(), "LIBRARY_RECOVERY_MODE keeps any default: {:#?}", l.diagnostics);
}

#[test]
fn library_recovery_mode_drops_invalid_transitions_with_a_warning() {
    let (_t, m) = counting_loop_copy();
    let root = m.join("core_data.json");
    edit_file(
        &root,
        "\"to_state\": \"CHECKS\", \n            \"transition_id\"",
        "\"to_state\": \"NOSUCH\", \n            \"transition_id\"",
    );
    let l = rafcon_format::load(&m);
    assert!(find(&l, "transition-target-missing").is_error());
    let l = Loader::default().with_recovery_mode(true).load(&m);
    assert!(errors(&l).is_empty(), "{:#?}", l.diagnostics);
    let d = find(&l, "transition-dropped");
    assert_eq!(d.severity, Severity::Warning);
    assert_eq!(d.file.as_deref(), Some(root.as_path()));
    let sm = l.machine.unwrap();
    let c = sm.root.container().unwrap();
    assert!(c.transitions.values().all(|t| t.to_state.as_ref().is_none_or(|s| s.as_str() != "NOSUCH")));
}

#[test]
fn broken_data_flows_are_warnings_and_saved_back_unchanged() {
    let (t, m) = counting_loop_copy();
    let root = m.join("core_data.json");
    edit_file(&root, "\"from_state\": \"INITST\"", "\"from_state\": \"NOSUCH\"");
    edit_file(
        &root,
        "\"to_key\": 1, \n            \"to_state\": \"CHECKS\"",
        "\"to_key\": 99, \n            \"to_state\": \"CHECKS\"",
    );
    let l = rafcon_format::load(&m);
    assert!(errors(&l).is_empty(), "{:#?}", l.diagnostics);
    let dangling: Vec<_> = l.diagnostics.iter().filter(|d| d.code == "data-flow-dangling").collect();
    assert_eq!(dangling.len(), 2, "{dangling:#?}");
    assert!(dangling.iter().all(|d| d.severity == Severity::Warning && d.message.ends_with("it delivers nothing")));
    let out = t.path().join("saved");
    rafcon_format::save(l.machine.as_ref().unwrap(), &out).unwrap();
    assert_same_tree(&m, &out);
}

#[test]
fn a_data_flow_into_an_output_from_a_state_that_is_no_child_is_a_warning_that_says_it_aborts() {
    let (_t, m) = counting_loop_copy();
    // Data flow 6 feeds the root's output `result` from its scoped variable; from a state that is no child
    // the root aborts with a KeyError when it computes its outputs.
    let root = m.join("core_data.json");
    let text = std::fs::read_to_string(&root).unwrap();
    let at = text.find("\"data_flow_id\": 6").unwrap();
    let (head, tail) = text.split_at(at);
    let tail = tail.replacen("\"from_state\": \"LOOPRT\"", "\"from_state\": \"NOSUCH\"", 1);
    std::fs::write(&root, format!("{head}{tail}")).unwrap();
    let l = rafcon_format::load(&m);
    let d = find(&l, "data-flow-dangling");
    assert_eq!(d.severity, Severity::Warning);
    assert!(d.message.contains("aborts with a KeyError"), "{}", d.message);
}

#[cfg(unix)]
#[test]
fn save_refuses_to_write_over_a_fifo() {
    let (t, m) = counting_loop_copy();
    let sm = rafcon_format::load(&m).machine.unwrap();
    let out = t.path().join("out");
    rafcon_format::save(&sm, &out).unwrap();
    let fifo = out.join("Init_INITST/script.py");
    std::fs::remove_file(&fifo).unwrap();
    assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let e = rafcon_format::save(&sm, &out).unwrap_err();
    assert_eq!(e.path, fifo);
    assert!(e.to_string().contains("not a regular file"), "{e}");
}

#[test]
fn a_huge_list_of_numbers_loads_packed_and_saves_byte_for_byte() {
    let (t, m) = counting_loop_copy();
    let file = m.join("Done_n__limit_CHECKS/core_data.json");
    let n = 20_000;
    let items: Vec<String> = (0..n).map(|i| format!("\n                {}", i * 3 - 7)).collect();
    let list = format!("[{}\n            ]", items.join(", "));
    edit_file(&file, "\"default_value\": 3", &format!("\"default_value\": {list}"));
    edit_file(&file, "\"__builtin__.int\"", "\"__builtin__.list\"");
    let l = rafcon_format::load(&m);
    assert!(errors(&l).is_empty(), "{:#?}", l.diagnostics);
    let sm = l.machine.unwrap();
    let check = sm.root.children().find(|c| c.id.as_str() == "CHECKS").unwrap();
    let limit = |s: &rafcon_model::State| s.input_data_ports.values().find(|p| p.name == "limit").unwrap().clone();
    let default = &limit(check).default_value;
    assert!(matches!(default, Value::Numbers(_)), "packed");
    assert_eq!(*default, Value::List((0..n).map(|i| Value::Int(i * 3 - 7)).collect()));
    let out = t.path().join("saved");
    rafcon_format::save(&sm, &out).unwrap();
    assert_same_tree(&m, &out);
    // A list that is not all numbers of one kind stays a list of values.
    edit_file(&file, "\n                59990\n", "\n                59990.5\n");
    let l = rafcon_format::load(&m);
    let check = l.machine.as_ref().unwrap().root.children().find(|c| c.id.as_str() == "CHECKS").unwrap().clone();
    let default = &limit(&check).default_value;
    assert!(
        matches!(default, Value::List(items) if items.len() == n as usize && items[19_999] == Value::Float(59990.5))
    );
}

#[test]
fn a_problem_inside_a_library_names_the_state_under_the_library_state() {
    let dir = tempfile::tempdir().unwrap();
    let libroot = dir.path().join("libs");
    copy_dir(&rafcon_saved("counting_loop"), &libroot.join("counting_loop"));
    let file = libroot.join("counting_loop/Init_INITST/core_data.json");
    edit_file(&file, EXECUTION, "rafcon.core.states.no_such.ExecutionState");
    let mut lp = rafcon_format::LibraryPaths::new();
    lp.mount("fixtures", std::fs::canonicalize(&libroot).unwrap());
    let l = Loader::new(lp).load(&rafcon_saved("library_user"));
    let d = l.diagnostics.iter().find(|d| d.code == "unknown-class").unwrap_or_else(|| panic!("{:#?}", l.diagnostics));
    let root = &l.machine.as_ref().unwrap().root.id;
    assert_eq!(d.state_path.as_ref().unwrap().to_string(), format!("{root}/LIBINS/LOOPRT/INITST"));
    assert!(d.file.as_ref().unwrap().ends_with("counting_loop/Init_INITST/core_data.json"));
    assert!(d.message.starts_with("in library fixtures/counting_loop"), "{}", d.message);
}
