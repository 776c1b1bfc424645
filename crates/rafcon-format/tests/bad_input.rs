//! Broken machines give diagnostics that name the file and the state path — never a panic.

#![allow(clippy::unwrap_used)]

mod common;

use common::*;
use rafcon_model::Severity;

#[test]
fn malformed_json_names_file_line_and_column_and_the_rest_still_loads() {
    let (_t, m) = counting_loop_copy();
    let file = m.join("Count_up_COUNTU/core_data.json");
    edit_file(&file, "\"name\": \"Count up\"", "\"name\" \"Count up\"");
    let l = rafcon_format::load(&m);
    let d = find(&l, "json-syntax");
    assert_eq!(d.severity, Severity::Error);
    assert_eq!(d.file.as_deref(), Some(file.as_path()));
    assert!(d.message.contains("line "), "{}", d.message);
    assert!(l.machine.is_some(), "the other states are still loaded and checked");
    assert!(codes(&l).contains(&"transition-target-missing".to_string()), "{:?}", codes(&l));
}

#[test]
fn malformed_or_missing_statemachine_json() {
    let (_t, m) = counting_loop_copy();
    std::fs::write(m.join("statemachine.json"), "{\"creation_time\": ").unwrap();
    let l = rafcon_format::load(&m);
    assert!(l.machine.is_none());
    find(&l, "json-syntax");
    std::fs::remove_file(m.join("statemachine.json")).unwrap();
    let l = rafcon_format::load(&m);
    find(&l, "not-a-state-machine");
    let l = rafcon_format::load(&m.join("does-not-exist"));
    find(&l, "folder-unreadable");
}

#[test]
fn a_missing_root_core_data_json_leaves_no_machine() {
    let (_t, m) = counting_loop_copy();
    std::fs::remove_file(m.join("core_data.json")).unwrap();
    let l = rafcon_format::load(&m);
    assert!(l.machine.is_none());
    find(&l, "core-data-missing");
}

#[test]
fn missing_and_extra_files() {
    let (_t, m) = counting_loop_copy();
    std::fs::remove_file(m.join("Init_INITST/script.py")).unwrap();
    std::fs::write(m.join("notes.txt"), "not part of the format").unwrap();
    std::fs::create_dir_all(m.join("__pycache__")).unwrap();
    std::fs::create_dir_all(m.join("Init_INITST/Nested_NESTED")).unwrap();
    copy_dir(&m.join("Count_up_COUNTU"), &m.join("Init_INITST/Nested_NESTED"));
    let l = rafcon_format::load(&m);
    let d = find(&l, "script-missing");
    assert_eq!(d.file.as_deref(), Some(m.join("Init_INITST/script.py").as_path()));
    assert_eq!(d.state_path.as_ref().unwrap().to_string(), "LOOPRT/INITST");
    assert_eq!(d.state_names.as_deref(), Some("counting loop/Init"));
    let w = find(&l, "children-ignored");
    assert_eq!(w.severity, Severity::Warning);
    assert_eq!(l.diagnostics.len(), 2, "extra files and folders without core data are ignored: {:#?}", l.diagnostics);
}

#[test]
fn unknown_jsonqualname_of_a_state_or_an_element() {
    let (_t, m) = counting_loop_copy();
    edit_file(
        &m.join("Init_INITST/core_data.json"),
        "rafcon.core.states.execution_state.ExecutionState",
        "rafcon.core.states.fancy.FancyState",
    );
    edit_file(
        &m.join("Count_up_COUNTU/core_data.json"),
        "rafcon.core.state_elements.logical_port.Outcome",
        "my.module.Outcome",
    );
    let l = rafcon_format::load(&m);
    let unknown: Vec<_> = l.diagnostics.iter().filter(|d| d.code == "unknown-class").collect();
    assert_eq!(unknown.len(), 2, "{:#?}", l.diagnostics);
    assert!(unknown.iter().any(|d| d.message.contains("FancyState")));
    assert!(unknown.iter().any(|d| d.message.contains("my.module.Outcome")));
}

#[test]
fn a_duplicate_state_id_and_ids_that_are_not_their_keys() {
    let (_t, m) = counting_loop_copy();
    copy_dir(&m.join("Count_up_COUNTU"), &m.join("Count_up_again_COUNTU"));
    // RAFCON refuses a port stored under another key than its id, but keeps such a data flow.
    edit_file(&m.join("Init_INITST/core_data.json"), "\"data_port_id\": 0", "\"data_port_id\": 7");
    edit_file(&m.join("core_data.json"), "\"data_flow_id\": 1,", "\"data_flow_id\": 9,");
    let l = rafcon_format::load(&m);
    let d = find(&l, "state-id-duplicate");
    assert!(d.message.contains("COUNTU"));
    let mismatches: Vec<_> = l.diagnostics.iter().filter(|d| d.code == "id-key-mismatch").collect();
    assert_eq!(mismatches.len(), 2, "{mismatches:#?}");
    let port = mismatches.iter().find(|d| d.message.contains("_data_ports")).expect("the port's");
    assert_eq!(port.severity, Severity::Error);
    assert!(port.file.as_ref().unwrap().ends_with("Init_INITST/core_data.json"));
    assert_eq!(port.state_path.as_ref().unwrap().to_string(), "LOOPRT/INITST");
    let flow = mismatches.iter().find(|d| d.message.contains("data flow")).expect("the data flow's");
    assert_eq!(flow.severity, Severity::Warning);
    assert!(l.has_errors());
}

#[test]
fn dangling_ids_and_a_transition_to_a_non_sibling() {
    let (_t, m) = counting_loop_copy();
    let root = m.join("core_data.json");
    // A transition into a state that is not a child (here: a grandchild id elsewhere), and a data flow to
    // a port that does not exist.
    edit_file(
        &root,
        "\"to_state\": \"CHECKS\", \n            \"transition_id\"",
        "\"to_state\": \"NOSUCH\", \n            \"transition_id\"",
    );
    edit_file(
        &root,
        "\"to_key\": 1, \n            \"to_state\": \"CHECKS\"",
        "\"to_key\": 99, \n            \"to_state\": \"CHECKS\"",
    );
    let l = rafcon_format::load(&m);
    let t = find(&l, "transition-target-missing");
    assert_eq!(t.file.as_deref(), Some(root.as_path()));
    assert_eq!(t.state_path.as_ref().unwrap().to_string(), "LOOPRT");
    find(&l, "data-flow-dangling");
}

#[test]
fn wrong_json_types_are_reported_not_trusted() {
    let (_t, m) = counting_loop_copy();
    edit_file(&m.join("Init_INITST/core_data.json"), "\"state_id\": \"INITST\"", "\"state_id\": 17");
    edit_file(&m.join("Count_up_COUNTU/core_data.json"), "\"outcome_id\": 0", "\"outcome_id\": \"zero\"");
    edit_file(&m.join("Done_n__limit_CHECKS/core_data.json"), "\"default_value\": 3", "\"default_value\": \"three\"");
    let l = rafcon_format::load(&m);
    find(&l, "state-id-invalid");
    find(&l, "default-value-invalid");
    assert!(l.machine.is_some());
}

#[test]
fn files_that_are_not_utf8() {
    let (_t, m) = counting_loop_copy();
    let file = m.join("Init_INITST/core_data.json");
    let mut bytes = std::fs::read(&file).unwrap();
    bytes.splice(20..20, [0xff, 0xfe]);
    std::fs::write(&file, bytes).unwrap();
    let l = rafcon_format::load(&m);
    let d = find(&l, "file-not-utf8");
    assert_eq!(d.file.as_deref(), Some(file.as_path()));
}

#[cfg(unix)]
#[test]
fn folder_names_that_are_not_utf8_still_load() {
    use std::os::unix::ffi::OsStrExt;
    let (_t, m) = counting_loop_copy();
    let weird = m.join(std::ffi::OsStr::from_bytes(b"Count_\xff_COUNTU"));
    std::fs::rename(m.join("Count_up_COUNTU"), &weird).unwrap();
    let l = rafcon_format::load(&m);
    assert!(!l.has_errors(), "{:#?}", l.diagnostics);
    find(&l, "folder-name-not-utf8");
    let out = tempfile::tempdir().unwrap();
    rafcon_format::save(l.machine.as_ref().unwrap(), out.path()).unwrap();
    assert!(out.path().join("Count_up_COUNTU/core_data.json").is_file(), "saving renames it to NAME_ID");
}

#[cfg(unix)]
#[test]
fn a_symlink_loop_is_not_followed() {
    let (_t, m) = counting_loop_copy();
    std::os::unix::fs::symlink(&m, m.join("Loop_LOOPRT")).unwrap();
    let l = rafcon_format::load(&m);
    find(&l, "symlink-loop");
    assert!(l.machine.is_some());
}

#[test]
fn a_missing_library_names_the_library_and_the_state_using_it() {
    let l = rafcon_format::load(&rafcon_saved("library_user"));
    let d = find(&l, "library-missing");
    assert!(d.message.contains("fixtures/counting_loop"), "{}", d.message);
    assert!(d.message.contains("LIBINS"), "{}", d.message);
    assert_eq!(d.state_path.as_ref().unwrap().to_string(), "LIBUSR/LIBINS");
    assert!(d.file.as_ref().unwrap().ends_with("counting_loop_instance_LIBINS/core_data.json"));
    // The reference survives a save.
    let out = tempfile::tempdir().unwrap();
    rafcon_format::save(l.machine.as_ref().unwrap(), out.path()).unwrap();
    assert_same_tree(&rafcon_saved("library_user"), out.path());
}

#[test]
fn cycles_in_library_references_are_found() {
    let dir = tempfile::tempdir().unwrap();
    let libs = dir.path().join("libs");
    // Library a uses library b, which uses library a.
    for (name, other) in [("a", "b"), ("b", "a")] {
        let d = libs.join(name);
        std::fs::create_dir_all(d.join(format!("use_{other}_USE{}", other.to_uppercase()))).unwrap();
        std::fs::write(d.join("statemachine.json"), r#"{"creation_time": "2024-01-01 00:00:00", "state_machine_version": null, "used_rafcon_version": "2.4.0"}"#).unwrap();
        std::fs::write(
            d.join("core_data.json"),
            format!(r#"{{"__jsonqualname__": "rafcon.core.states.hierarchy_state.HierarchyState", "state_id": "ROOT{}", "name": "{name}", "outcomes": {{}}, "input_data_ports": {{}}, "output_data_ports": {{}}, "scoped_variables": {{}}, "transitions": {{"1": {{"__jsonqualname__": "rafcon.core.state_elements.transition.Transition", "transition_id": 1, "from_state": null, "from_outcome": null, "to_state": "USE{}", "to_outcome": null}}}}, "data_flows": {{}}}}"#, name.to_uppercase(), other.to_uppercase()),
        )
        .unwrap();
        std::fs::write(
            d.join(format!("use_{other}_USE{}/core_data.json", other.to_uppercase())),
            format!(r#"{{"__jsonqualname__": "rafcon.core.states.library_state.LibraryState", "state_id": "USE{}", "name": "use {other}", "library_path": "loop", "library_name": "{other}", "version": null, "outcomes": {{}}, "input_data_port_runtime_values": {{}}, "use_runtime_value_input_data_ports": {{}}, "output_data_port_runtime_values": {{}}, "use_runtime_value_output_data_ports": {{}}}}"#, other.to_uppercase()),
        )
        .unwrap();
    }
    let mut lp = rafcon_format::LibraryPaths::new();
    lp.mount("loop", std::fs::canonicalize(&libs).unwrap());
    let l = rafcon_format::Loader::new(lp).load(&libs.join("a"));
    let d = find(&l, "library-cycle");
    assert!(d.message.contains("includes itself"), "{}", d.message);
}

#[test]
fn a_library_with_another_version_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let libroot = dir.path().join("libs");
    copy_dir(&rafcon_saved("counting_loop"), &libroot.join("counting_loop"));
    edit_file(
        &libroot.join("counting_loop/statemachine.json"),
        "\"state_machine_version\": null",
        "\"state_machine_version\": \"2.0\"",
    );
    let mut lp = rafcon_format::LibraryPaths::new();
    lp.mount("fixtures", std::fs::canonicalize(&libroot).unwrap());
    let l = rafcon_format::Loader::new(lp).load(&rafcon_saved("library_user"));
    let d = find(&l, "library-version-mismatch");
    assert!(d.message.contains("2.0"));
}

#[test]
fn runtime_values_of_ports_the_library_no_longer_has_are_dropped_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let user = dir.path().join("user");
    copy_dir(&rafcon_saved("library_user"), &user);
    edit_file(
        &user.join("counting_loop_instance_LIBINS/core_data.json"),
        "\"input_data_port_runtime_values\": {",
        "\"input_data_port_runtime_values\": {\n        \"42\": 1, ",
    );
    let l = fixture_loader().load(&user);
    let d = find(&l, "library-port-removed");
    assert_eq!(d.severity, Severity::Warning);
    assert!(!l.has_errors(), "{:#?}", l.diagnostics);
    let lib = l.machine.as_ref().unwrap().root.children().next().unwrap().library().unwrap().clone();
    assert!(!lib.input_data_port_runtime_values.contains_key(&rafcon_model::DataPortId(42)));
}

#[test]
fn the_diagnostics_of_reading_the_files_are_told_apart_from_the_checks_of_the_model() {
    // A broken meta_data.json is the files' problem; a script without `execute` is the model's.
    let (_dir, m) = counting_loop_copy();
    std::fs::write(m.join("Init_INITST/meta_data.json"), "{ not json").unwrap();
    std::fs::write(m.join("Init_INITST/script.py"), "x = 1\n").unwrap();
    let loaded = rafcon_format::load(&m);
    let sm = loaded.machine.as_ref().unwrap();
    let files = loaded.file_diagnostics();
    let checks = &loaded.diagnostics[files.len()..];
    assert_eq!(checks.len(), loaded.checks);
    assert!(files.iter().any(|d| d.file.as_ref().is_some_and(|f| f.ends_with("meta_data.json"))), "{files:#?}");
    assert!(checks.iter().any(|d| d.code == "script-no-execute"), "{checks:#?}");
    let again = rafcon_format::checked(sm, &loaded.folders);
    assert_eq!(checks, &again[..], "the rest are the model's checks");
    assert!(files.iter().all(|d| !again.contains(d)), "none of the files' diagnostics is a check: {files:#?}");
}
