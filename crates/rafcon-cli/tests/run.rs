//! `rafcon run` and the execution part of `rafcon bench`, through the binary.
#![allow(clippy::unwrap_used)] // helpers outside #[test] functions build fixtures; a failure is a test failure

mod common;

use common::{json_of, rafcon, repo, save};
use rafcon_model::builder::Builder;
use rafcon_model::{StateType, Value};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

/// A machine saved in RAFCON's format: root hierarchy with one execution state running `script`.
fn one_state(dir: &Path, script: &str, connect_aborted: bool) -> PathBuf {
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let out = b.output(&root, "out", "object", Value::None).unwrap();
    let s = b.state(&root, StateType::Execution, "Work").unwrap();
    let so = b.output(&s, "out", "object", Value::None).unwrap();
    b.script(&s, script).unwrap();
    b.start(&root, &s).unwrap();
    b.exit(&s, "success", "success").unwrap();
    if connect_aborted {
        b.exit(&s, "aborted", "aborted").unwrap();
    }
    b.data_flow(&s, so, &root, out).unwrap();
    save(b.finish(), dir)
}

#[test]
fn json_output_has_outcome_outputs_global_variables_and_the_state_count() {
    let out = rafcon().arg("run").arg(repo().join("examples/bottles")).arg("--json").output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let j = json_of(&out);
    assert_eq!(j["outcome"], json!({"id": 0, "name": "success"}));
    assert_eq!(j["outputs"], json!({"verses": 5}));
    assert_eq!(j["global_variables"], json!({"bottles_drunk": 5}));
    assert_eq!(j["states_executed"], json!(17));
    assert!(j["exec_s"].as_f64().unwrap() > 0.0);
    // Script log lines go to stderr, tagged with the state's logger.
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("INFO - rafcon.Sing a verse:  5 bottles of lemonade in the fridge"), "{err}");
}

#[test]
fn inputs_global_variables_and_a_start_state_can_be_given() {
    let out = rafcon()
        .arg("run")
        .arg(repo().join("examples/bottles"))
        .args(["--json", "--input", "bottles=2", "--gvm", "bottles_drunk=40", "--gvm", "note=\"hi\""])
        .output()
        .unwrap();
    let j = json_of(&out);
    assert_eq!(j["outputs"], json!({"verses": 2}));
    assert_eq!(j["global_variables"], json!({"bottles_drunk": 42, "note": "hi"}));
    // Starting at "Sing a verse" skips filling the fridge: the scoped variable keeps its default 0.
    let out = rafcon()
        .arg("run")
        .arg(repo().join("examples/bottles"))
        .args(["--json", "--start-from", "BOTTLE/SINGER"])
        .output()
        .unwrap();
    let j = json_of(&out);
    assert_eq!(j["outputs"], json!({"verses": 1}));
    assert_eq!(j["states_executed"], json!(4));
}

#[test]
fn exit_codes_tell_aborted_preempted_and_invalid_machines_apart() {
    let tmp = tempfile::tempdir().unwrap();
    let aborts = one_state(
        &tmp.path().join("a"),
        "def execute(self, inputs, outputs, gvm):\n    raise ValueError('no')\n",
        false,
    );
    let out = rafcon().arg("run").arg(&aborts).arg("--json").output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let j = json_of(&out);
    assert_eq!(j["outcome"], json!({"id": -1, "name": "aborted"}));
    assert_eq!(j["outputs"]["error"], json!("ValueError('no')"));
    assert!(String::from_utf8_lossy(&out.stderr).contains("raise ValueError('no')"), "the traceback is logged");

    let preempted =
        one_state(&tmp.path().join("p"), "def execute(self, inputs, outputs, gvm):\n    return 'preempted'\n", false);
    assert_eq!(rafcon().arg("run").arg(&preempted).output().unwrap().status.code(), Some(2));

    let missing = rafcon().arg("run").arg(tmp.path().join("nothing here")).output().unwrap();
    assert_eq!(missing.status.code(), Some(3));
    let bad_start = rafcon().arg("run").arg(&aborts).args(["--start-from", "NOPE/NOPE"]).output().unwrap();
    assert_eq!(bad_start.status.code(), Some(3));
}

/// `rafcon run DIR --json` with the test fixtures as library root `fixtures`; it must succeed.
fn run_with_fixture_libraries(dir: &Path) -> serde_json::Value {
    let out = rafcon()
        .arg("run")
        .arg(dir)
        .arg("--library-path")
        .arg(format!("fixtures={}", repo().join("testdata/rafcon_saved").display()))
        .arg("--json")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let j = json_of(&out);
    assert_eq!(j["outcome"]["name"], json!("success"));
    j
}

#[test]
fn library_machines_run_with_a_library_path() {
    let j = run_with_fixture_libraries(&repo().join("testdata/rafcon_saved/library_user"));
    // As RAFCON counts: the library state itself does not count, its content's states do.
    assert_eq!(j["states_executed"], json!(13));
}

#[test]
fn the_binary_finds_its_python_without_any_environment_variable() {
    let tmp = tempfile::tempdir().unwrap();
    let m = one_state(
        tmp.path(),
        "import sys, json\n\ndef execute(self, inputs, outputs, gvm):\n    outputs['out'] = sys.version.split()[0]\n    return 0\n",
        false,
    );
    let out = rafcon().env_clear().arg("run").arg(&m).arg("--json").output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let version = json_of(&out)["outputs"]["out"].as_str().unwrap().to_string();
    assert!(version.starts_with("3."), "{version}");
}

#[test]
fn ctrl_c_stops_the_machine_runs_preemption_handlers_and_exits_with_2() {
    let tmp = tempfile::tempdir().unwrap();
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let wait = b.state(&root, StateType::Execution, "Wait").unwrap();
    b.script(&wait, "def execute(self, inputs, outputs, gvm):\n    print('waiting', flush=True)\n    self.preemptive_wait()\n    return 0\n").unwrap();
    let handler = b.state(&root, StateType::Execution, "Handler").unwrap();
    b.script(
        &handler,
        "def execute(self, inputs, outputs, gvm):\n    gvm.set_variable('cleaned_up', True)\n    return 0\n",
    )
    .unwrap();
    b.start(&root, &wait).unwrap();
    b.exit(&wait, "success", "success").unwrap();
    b.transition(&wait, "preempted", &handler).unwrap();
    b.exit(&handler, "success", "success").unwrap();
    let m = save(b.finish(), tmp.path());
    let child =
        rafcon().arg("run").arg(&m).arg("--json").stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    // Wait until the script runs, then interrupt.
    std::thread::sleep(Duration::from_millis(1500));
    let killed = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(killed.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    let j = json_of(&out);
    assert_eq!(j["outcome"]["name"], json!("preempted"));
    assert_eq!(j["global_variables"]["cleaned_up"], json!(true));
}

#[test]
fn bench_runs_a_workload_and_checks_it_against_its_manifest() {
    let tmp = tempfile::tempdir().unwrap();
    let mut b = Builder::new(StateType::Hierarchy, "chain_3");
    let root = b.root();
    let x = b.input(&root, "x", "int", Value::Int(0)).unwrap();
    let y = b.output(&root, "y", "int", Value::Int(0)).unwrap();
    let mut prev: Option<(rafcon_model::StatePath, rafcon_model::DataPortId)> = None;
    for i in 0..3 {
        let s = b.state(&root, StateType::Execution, &format!("add_{i}")).unwrap();
        b.script(&s, "def execute(self, inputs, outputs, gvm):\n    outputs['y'] = inputs['x'] + 1\n    return 0\n")
            .unwrap();
        let sx = b.input(&s, "x", "int", Value::Int(0)).unwrap();
        let sy = b.output(&s, "y", "int", Value::Int(0)).unwrap();
        match &prev {
            None => {
                b.start(&root, &s).unwrap();
                b.data_flow(&root, x, &s, sx).unwrap();
            }
            Some((p, py)) => {
                b.transition(p, "success", &s).unwrap();
                b.data_flow(p, *py, &s, sx).unwrap();
            }
        }
        prev = Some((s, sy));
    }
    let (last, ly) = prev.unwrap();
    b.exit(&last, "success", "success").unwrap();
    b.data_flow(&last, ly, &root, y).unwrap();
    let dir = save(b.finish(), tmp.path());
    let manifest = json!({"name": "chain-3", "workload": "chain", "states_expected_executed": 4,
        "expected_outcome": "success", "output_port": "y", "expected_output": 3, "check": "equals"});
    std::fs::write(dir.join("bench_manifest.json"), manifest.to_string()).unwrap();
    let out = rafcon().arg("bench").arg(&dir).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stdout));
    let j = json_of(&out);
    assert_eq!(j["status"], json!("ok"));
    assert_eq!(j["states_executed"], json!(4));
    assert_eq!(j["output"], json!(3));
    assert_eq!(j["correct"], json!(true));
}

#[test]
fn scripts_import_modules_from_pythonpath() {
    let tmp = tempfile::tempdir().unwrap();
    let lib = tmp.path().join("pylib");
    std::fs::create_dir_all(&lib).unwrap();
    std::fs::write(lib.join("robot_helpers.py"), "def speed():\n    return 42\n").unwrap();
    let m = one_state(
        tmp.path(),
        "import robot_helpers\n\ndef execute(self, inputs, outputs, gvm):\n    outputs['out'] = robot_helpers.speed()\n    return 0\n",
        false,
    );
    let out = rafcon().env("PYTHONPATH", &lib).arg("run").arg(&m).arg("--json").output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(json_of(&out)["outputs"]["out"], json!(42));
}

#[test]
fn a_script_inserts_a_library_state_from_the_library_path_and_it_runs() {
    // The script's state has no successor: it inserts the library after itself, wires it to the root's
    // outcome and output, and the hierarchy goes on into it.
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    b.output(&root, "out", "object", Value::None).unwrap();
    let s = b.state(&root, StateType::Execution, "Inserter").unwrap();
    b.script(
        &s,
        r#"
from rafcon.core.states.library_state import LibraryState

def execute(self, inputs, outputs, gvm):
    lib = LibraryState("fixtures", "counting_loop", state_name="inserted")
    lid = self.parent.add_state(lib)
    self.parent.add_transition(self.state_id, 0, lid, None)
    self.parent.add_transition(lid, 0, self.parent.state_id, 0)
    self.parent.add_data_flow(lid, 1, self.parent.state_id, 0)  # the library's output "result"
    return 0
"#,
    )
    .unwrap();
    b.start(&root, &s).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let j = run_with_fixture_libraries(&save(b.finish(), dir.path()));
    let alone =
        rafcon().arg("run").arg(repo().join("testdata/rafcon_saved/counting_loop")).arg("--json").output().unwrap();
    let alone = json_of(&alone);
    assert_eq!(j["outputs"]["out"], alone["outputs"]["result"], "the inserted library computed its result");
    assert_eq!(
        j["states_executed"].as_u64().unwrap(),
        2 + alone["states_executed"].as_u64().unwrap(),
        "root and inserter, and the library's content as it counts alone (the library state itself does not count)"
    );
}

#[test]
fn a_syntax_error_fails_only_its_state_when_the_machine_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let m = one_state(tmp.path(), "def execute(self, inputs, outputs, gvm):\n    return (0\n", true);
    let out = rafcon().arg("run").arg(&m).arg("--json").output().unwrap();
    assert_eq!(out.status.code(), Some(1), "aborted: {}", String::from_utf8_lossy(&out.stderr));
    let j = json_of(&out);
    assert_eq!(j["outcome"]["name"], json!("aborted"));
    assert!(String::from_utf8_lossy(&out.stderr).contains("SyntaxError"));
}

/// A virtual environment made by the embedded interpreter (without pip, for speed), with a package of our
/// own in its site-packages.
fn venv_with_package(dir: &Path) -> PathBuf {
    let venv = dir.join("venv");
    let made =
        Command::new(rafcon_python::build_python()).args(["-m", "venv", "--without-pip"]).arg(&venv).output().unwrap();
    assert!(made.status.success(), "{}", String::from_utf8_lossy(&made.stderr));
    let site = venv.join("lib").join(format!("python{}", rafcon_python::build_version())).join("site-packages");
    std::fs::create_dir_all(site.join("robot_arm")).unwrap();
    std::fs::write(site.join("robot_arm/__init__.py"), "def reach():\n    return 'from the venv'\n").unwrap();
    venv
}

const IMPORTS_ROBOT_ARM: &str = "import sys, robot_arm\n\ndef execute(self, inputs, outputs, gvm):\n    outputs['out'] = [robot_arm.reach(), sys.prefix]\n    return 0\n";

#[test]
fn scripts_import_from_the_activated_virtual_environment_without_pythonpath() {
    let tmp = tempfile::tempdir().unwrap();
    let venv = venv_with_package(tmp.path());
    let m = one_state(tmp.path(), IMPORTS_ROBOT_ARM, false);
    let run = |cmd: &mut Command| {
        let out = cmd.env_remove("PYTHONPATH").arg("run").arg(&m).arg("--json").output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        json_of(&out)["outputs"]["out"].clone()
    };
    let expected = json!(["from the venv", venv.display().to_string()]);
    assert_eq!(run(rafcon().env("VIRTUAL_ENV", &venv)), expected, "VIRTUAL_ENV");
    // a venv's bin first on PATH, as `source venv/bin/activate` leaves it without VIRTUAL_ENV in a container
    let path = std::env::join_paths(
        std::iter::once(venv.join("bin")).chain(std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default())),
    )
    .unwrap();
    assert_eq!(run(rafcon().env_remove("VIRTUAL_ENV").env("PATH", &path)), expected, "python3 on PATH");
    let version = rafcon().env("VIRTUAL_ENV", &venv).arg("--version").output().unwrap();
    let text = String::from_utf8_lossy(&version.stdout);
    assert!(text.contains(&venv.join("lib").display().to_string()), "--version names the venv's site-packages: {text}");
    let doctor = rafcon().env("VIRTUAL_ENV", &venv).args(["doctor", "--json"]).output().unwrap();
    assert_eq!(doctor.status.code(), Some(0));
    let d = json_of(&doctor);
    assert_eq!(d["virtual_env"], json!(venv.display().to_string()));
    assert_eq!(d["virtual_env_used"], json!(true));
}

#[test]
fn a_virtual_environment_of_another_python_version_is_a_warning_naming_both() {
    let tmp = tempfile::tempdir().unwrap();
    let venv = tmp.path().join("old");
    std::fs::create_dir_all(venv.join("bin")).unwrap();
    std::fs::write(
        venv.join("pyvenv.cfg"),
        "home = /nowhere/bin\ninclude-system-site-packages = false\nversion = 3.1.4\n",
    )
    .unwrap();
    let m = one_state(tmp.path(), "def execute(self, inputs, outputs, gvm):\n    return 0\n", false);
    let out = rafcon().env("VIRTUAL_ENV", &venv).arg("run").arg(&m).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "the machine still runs");
    let err = String::from_utf8_lossy(&out.stderr);
    let warning = err.lines().find(|l| l.contains("warning") && l.contains("3.1.4")).unwrap_or_else(|| panic!("{err}"));
    assert!(warning.contains(&format!("Python {}", rafcon_python::build_version())), "{warning}");
    let doctor = rafcon().env("VIRTUAL_ENV", &venv).arg("doctor").output().unwrap();
    assert_eq!(doctor.status.code(), Some(1), "doctor reports the problem");
    assert!(String::from_utf8_lossy(&doctor.stdout).contains("NOT USED"));
}

#[test]
fn a_state_without_script_or_execute_runs_and_aborts_where_its_aborted_transition_handles_it() {
    let dir = tempfile::tempdir().unwrap();
    // RAFCON compat (spec 4.1): not a reason to refuse the machine; the state fails when it is reached.
    for (script, error) in [(None, "TypeError"), (Some("x = 1\n"), "AttributeError")] {
        let m = one_state(&dir.path().join(error), "def execute(self, inputs, outputs, gvm):\n    return 0\n", true);
        let work = std::fs::read_dir(&m).unwrap().map(|e| e.unwrap().path()).find(|p| p.is_dir()).unwrap();
        match script {
            None => std::fs::remove_file(work.join("script.py")).unwrap(),
            Some(s) => std::fs::write(work.join("script.py"), s).unwrap(),
        }
        let out = rafcon().arg("run").arg(&m).args(["--json", "--no-history"]).output().unwrap();
        assert_eq!(out.status.code(), Some(1), "aborted: {}", String::from_utf8_lossy(&out.stderr));
        let j = json_of(&out);
        assert_eq!(j["outcome"]["name"], "aborted");
        assert!(j["outputs"]["error"].as_str().unwrap().starts_with(error), "{j}");
    }
}

#[test]
fn a_container_output_fed_from_a_state_that_is_no_child_ends_it_aborted_with_a_key_error() {
    let dir = tempfile::tempdir().unwrap();
    let m =
        one_state(dir.path(), "def execute(self, inputs, outputs, gvm):\n    outputs['out'] = 3\n    return 0\n", true);
    let core = m.join("core_data.json");
    let text = std::fs::read_to_string(&core).unwrap();
    // The root's only data flow (Work.out → root.out) now starts at a state that is no child.
    let work = std::fs::read_dir(&m).unwrap().map(|e| e.unwrap().file_name()).find(|n| m.join(n).is_dir()).unwrap();
    let work_id = work.to_str().unwrap().rsplit('_').next().unwrap().to_string();
    let lines: Vec<&str> = text.split('\n').collect();
    let from_work = format!("\"from_state\": \"{work_id}\"");
    let broken: Vec<String> = (0..lines.len())
        .map(|i| match i > 0 && lines[i - 1].contains("\"from_key\"") && lines[i].contains(&from_work) {
            true => lines[i].replace(&work_id, "NOSUCH"),
            false => lines[i].to_string(),
        })
        .collect();
    let broken = broken.join("\n");
    assert_ne!(text, broken);
    std::fs::write(&core, broken).unwrap();
    let v = rafcon().arg("validate").arg(&m).output().unwrap();
    assert_eq!(v.status.code(), Some(0), "a warning: {}", String::from_utf8_lossy(&v.stdout));
    assert!(String::from_utf8_lossy(&v.stdout).contains("aborts with a KeyError"));
    let out = rafcon().arg("run").arg(&m).args(["--json", "--no-history"]).output().unwrap();
    let j = json_of(&out);
    assert_eq!(j["outcome"]["name"], "aborted");
    assert_eq!(j["outputs"]["error"], "KeyError('NOSUCH')");
}
