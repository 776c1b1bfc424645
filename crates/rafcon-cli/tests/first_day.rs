//! What a RAFCON user meets on the first day, from the outside: RAFCON's config read, the generic libraries
//! found without setting anything, dialogs without a terminal, state paths by name with suggestions,
//! `--input` values, `tree`'s counts, the history folder without `$USER`.

#![allow(clippy::unwrap_used)]

use serde_json::{Value as J, json};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn rafcon_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rafcon"))
        .args(args)
        .current_dir(dir)
        .env_remove("RAFCON_LIBRARY_PATH")
        .env_remove("RAFCON_LIB_PATH")
        .env("HOME", dir.join("home"))
        .stdin(Stdio::null())
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples").join(name)
}

fn outcome(id: i64, name: &str) -> J {
    json!({"__jsonqualname__": "rafcon.core.state_elements.logical_port.Outcome", "name": name, "outcome_id": id})
}

fn outcomes(own: &[(i64, &str)]) -> J {
    let mut m = serde_json::Map::new();
    for (id, name) in [(-2, "preempted"), (-1, "aborted")].iter().chain(own) {
        m.insert(id.to_string(), outcome(*id, name));
    }
    J::Object(m)
}

/// A library state: id, library_path, library_name, its outcomes, runtime values of its inputs by port id.
type Use<'a> = (&'a str, &'a str, &'a str, &'a [(i64, &'a str)], J);

/// A machine as RAFCON saves it: a hierarchy running library states one after the other (each on its
/// outcome 0), with runtime values for their inputs.
fn library_sequence(dir: &Path, children: &[Use<'_>]) {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(
        dir.join("statemachine.json"),
        r#"{"creation_time": "2026-01-01 00:00:00", "state_machine_version": null, "used_rafcon_version": "2.5.2"}"#,
    )
    .unwrap();
    let mut transitions = serde_json::Map::new();
    let mut add = |from: Option<&str>, outcome: Option<i64>, to: &str, to_outcome: Option<i64>| {
        let id = transitions.len() + 1;
        transitions.insert(
            id.to_string(),
            json!({"__jsonqualname__": "rafcon.core.state_elements.transition.Transition", "transition_id": id,
                   "from_state": from, "from_outcome": outcome, "to_state": to, "to_outcome": to_outcome}),
        );
    };
    for (i, (id, path, name, outs, runtime)) in children.iter().enumerate() {
        let prev = if i == 0 { None } else { Some(children[i - 1].0) };
        add(prev, prev.map(|_| 0), id, None);
        let use_runtime: serde_json::Map<String, J> =
            runtime.as_object().unwrap().keys().map(|k| (k.clone(), J::Bool(true))).collect();
        let state = json!({
            "__jsonqualname__": "rafcon.core.states.library_state.LibraryState",
            "state_id": id, "name": format!("use {name}"), "library_path": path, "library_name": name, "version": "None",
            "outcomes": outcomes(outs),
            "input_data_port_runtime_values": runtime, "use_runtime_value_input_data_ports": use_runtime,
            "output_data_port_runtime_values": {}, "use_runtime_value_output_data_ports": {},
        });
        let folder = dir.join(format!("use_{}_{id}", name.replace(' ', "_")));
        std::fs::create_dir_all(&folder).unwrap();
        std::fs::write(folder.join("core_data.json"), serde_json::to_string_pretty(&state).unwrap()).unwrap();
    }
    let last = children.last().unwrap().0;
    add(Some(last), Some(0), "ROOTST", Some(0));
    let root = json!({
        "__jsonqualname__": "rafcon.core.states.hierarchy_state.HierarchyState",
        "state_id": "ROOTST", "name": "uses generic", "description": null,
        "income": {"__jsonqualname__": "rafcon.core.state_elements.logical_port.Income"},
        "input_data_ports": {}, "output_data_ports": {}, "scoped_variables": {},
        "outcomes": outcomes(&[(0, "success")]), "transitions": transitions, "data_flows": {},
    });
    std::fs::write(dir.join("core_data.json"), serde_json::to_string_pretty(&root).unwrap()).unwrap();
}

#[test]
fn a_rafcon_machine_using_generic_libraries_runs_with_ours_mounted_without_any_setting() {
    let tmp = tempfile::tempdir().unwrap();
    let m = tmp.path().join("m");
    library_sequence(
        &m,
        &[
            ("HELLOS", "generic", "print_info", &[(0, "success")], json!({"0": "hi from print_info"})),
            ("WAITAB", "generic", "wait", &[(0, "end")], json!({"27": 0.05})),
        ],
    );
    let o = rafcon_in(tmp.path(), &["run", "m", "--no-history", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("INFO - rafcon.print info:  hi from print_info"), "{}", text(&o));
    let result: J = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(result["states_executed"], 3, "the root and two library states: {result}");
    assert!(!text(&o).contains("warning"), "no warning without a config: {}", text(&o));
}

#[test]
fn stop_state_machine_stops_the_machine_it_runs_in() {
    let tmp = tempfile::tempdir().unwrap();
    let m = tmp.path().join("m");
    library_sequence(
        &m,
        &[
            ("STOPIT", "generic/execution_control", "stop_state_machine", &[(0, "success")], json!({})),
            ("WAITIN", "generic", "wait infinitely", &[(0, "end")], json!({})),
        ],
    );
    let o = rafcon_in(tmp.path(), &["run", "m", "--no-history"]);
    assert_eq!(o.status.code(), Some(2), "preempted: {}", text(&o));
    assert!(text(&o).contains("Stopping the state machine"), "{}", text(&o));
}

#[test]
fn a_dialog_without_a_terminal_is_closed_unanswered_with_a_warning() {
    let tmp = tempfile::tempdir().unwrap();
    let o = rafcon_in(tmp.path(), &["run", example("ask_the_operator").to_str().unwrap(), "--no-history"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("dialog \"Go on?\": no one to answer it"), "{}", text(&o));
    assert!(text(&o).contains("finished on outcome stopped (1)"), "closed = aborted, led to stopped: {}", text(&o));
}

#[test]
fn rafcons_own_config_shape_is_read_and_its_library_paths_expanded() {
    let tmp = tempfile::tempdir().unwrap();
    library_sequence(
        &tmp.path().join("libs/tools/greet"),
        &[("HELLOS", "generic", "print_info", &[(0, "success")], json!({"0": "inner"}))],
    );
    let m = tmp.path().join("m");
    library_sequence(&m, &[("GREETS", "mine/tools", "greet", &[(0, "success")], json!({}))]);
    // RAFCON's config.yaml: a flow mapping whose closing brace is at column 1, YAML 1.1 booleans.
    let config = tmp.path().join("config.yaml");
    std::fs::write(
        &config,
        "TYPE: SM_CONFIG\n\nLIBRARY_PATHS: {\n\"generic\": \"${RAFCON_LIB_PATH}/generic\",\n\"mine\": \"$RELATIVE_PATH{libs}\"\n}\nLOAD_SM_WITH_CHECKS: yes\n",
    )
    .unwrap();
    let o = rafcon_in(tmp.path(), &["run", "m", "--config", config.to_str().unwrap(), "--no-history"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("rafcon.print info:  inner"), "{}", text(&o));
    // a root whose variable is unset: kept as written, and the warning says what to set
    std::fs::write(
        &config,
        "TYPE: SM_CONFIG\nLIBRARY_PATHS: {generic: \"${RAFCON_LIB_PATH}/generic\", x: \"$NO_SUCH_VAR_RAFCON/x\"}\n",
    )
    .unwrap();
    let o = rafcon_in(tmp.path(), &["validate", "m", "--config", config.to_str().unwrap()]);
    assert!(text(&o).contains("$NO_SUCH_VAR_RAFCON is not set"), "{}", text(&o));
}

#[test]
fn state_paths_take_names_and_a_wrong_one_gets_the_closest_suggested() {
    let tmp = tempfile::tempdir().unwrap();
    let bottles = example("bottles");
    let b = bottles.to_str().unwrap();
    let o = rafcon_in(tmp.path(), &["run", b, "--start-from", "Take one out", "--no-history", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let o = rafcon_in(tmp.path(), &["run", b, "--start-from", "bottles of lemonade/Tke one out", "--no-history"]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    assert!(
        text(&o).contains("; did you mean bottles of lemonade/Take one out [BOTTLE/DRINKS]?"),
        "only the close one: {}",
        text(&o)
    );
    let history = tmp.path().join("h.sqlite");
    let o = rafcon_in(tmp.path(), &["run", b, "--input", "bottles=1", "--history", history.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let h = history.to_str().unwrap();
    let by_name = rafcon_in(tmp.path(), &["history", h, "--state", "Sing a verse", "--json"]);
    let by_mix = rafcon_in(tmp.path(), &["history", h, "--state", "BOTTLE/Sing a verse", "--json"]);
    assert_eq!(String::from_utf8_lossy(&by_name.stdout).lines().count(), 2, "{}", text(&by_name));
    assert_eq!(by_name.stdout, by_mix.stdout);
    let o = rafcon_in(tmp.path(), &["history", h, "--state", "Sing"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("did you mean"), "{}", text(&o));
}

#[test]
fn an_input_that_is_not_json_is_refused_with_the_quoting_that_makes_it_a_string() {
    let tmp = tempfile::tempdir().unwrap();
    let o = rafcon_in(tmp.path(), &["run", example("bottles").to_str().unwrap(), "--input", "bottles=two"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains(r#"'bottles="two"'"#), "{}", text(&o));
}

#[test]
fn tree_counts_the_states_it_prints() {
    let tmp = tempfile::tempdir().unwrap();
    let m = example("ask_the_operator");
    for extra in [&[][..], &["--libraries"][..], &["--depth", "0"][..]] {
        let mut args = vec!["tree", m.to_str().unwrap()];
        args.extend(extra);
        let o = rafcon_in(tmp.path(), &args);
        let out = String::from_utf8_lossy(&o.stdout).to_string();
        let lines = out.lines().take_while(|l| !l.is_empty()).count();
        let summary = out.lines().last().unwrap_or_default();
        assert!(summary.starts_with(&format!("{lines} states")), "{extra:?}: {lines} lines, {summary:?}");
    }
}

#[test]
fn the_history_folder_has_a_user_name_even_without_user_variables() {
    let tmp = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_rafcon"))
        .args(["run", example("bottles").to_str().unwrap(), "--input", "bottles=1"])
        .env_remove("USER")
        .env_remove("LOGNAME")
        .env_remove("LNAME")
        .env_remove("USERNAME")
        .env("TMPDIR", tmp.path())
        .env("HOME", tmp.path().join("home"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let folder = std::fs::read_dir(tmp.path())
        .unwrap()
        .flatten()
        .find(|e| e.file_name().to_string_lossy().starts_with("rafcon-"));
    let name = folder.map(|e| e.file_name().to_string_lossy().into_owned()).unwrap_or_default();
    assert!(name.len() > "rafcon-".len() && name != "rafcon-unknown", "{name:?}: {}", text(&o));
}
