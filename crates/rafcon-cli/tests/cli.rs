//! The `rafcon` command from the outside: exit codes, human and JSON output of validate, tree and save.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn rafcon(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rafcon"))
        .args(args)
        .env_remove("RAFCON_LIBRARY_PATH")
        .env("HOME", std::env::temp_dir().join("rafcon-cli-test-no-home"))
        .output()
        .unwrap()
}

fn testdata(rel: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata").join(rel).to_string_lossy().to_string()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).to_string()
}

fn copy_dir(src: &Path, dst: &Path) {
    std::fs::create_dir_all(dst).unwrap();
    for e in std::fs::read_dir(src).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &dst.join(e.file_name()));
        } else {
            std::fs::copy(e.path(), dst.join(e.file_name())).unwrap();
        }
    }
}

#[test]
fn validate_exits_0_for_a_valid_machine() {
    let o = rafcon(&["validate", &testdata("rafcon_saved/counting_loop")]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    assert!(stdout(&o).contains("valid (4 states, 0 errors, 0 warnings)"), "{}", stdout(&o));
}

#[test]
fn validate_exits_1_with_json_diagnostics_for_a_broken_machine() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m");
    copy_dir(Path::new(&testdata("rafcon_saved/counting_loop")), &m);
    std::fs::write(m.join("Count_up_COUNTU/script.py"), "def run(self):\n    pass\n").unwrap();
    let o = rafcon(&["validate", "--json", m.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let diags: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let d = diags.as_array().unwrap().iter().find(|d| d["code"] == "script-no-execute").expect("script diagnostic");
    assert_eq!(d["severity"], "error");
    assert_eq!(d["state_path"], "LOOPRT/COUNTU");
    assert!(d["file"].as_str().unwrap().ends_with("Count_up_COUNTU/script.py"));
    assert!(d["message"].as_str().unwrap().contains("execute"));
}

#[test]
fn validate_compiles_every_script_and_reports_a_syntax_error_with_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m");
    copy_dir(Path::new(&testdata("rafcon_saved/counting_loop")), &m);
    std::fs::write(m.join("Count_up_COUNTU/script.py"), "def execute(self, inputs, outputs, gvm):\n    return (0\n\n")
        .unwrap();
    let o = rafcon(&["validate", "--json", m.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    let diags: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let d = diags.as_array().unwrap().iter().find(|d| d["code"] == "script-syntax-error").expect("syntax diagnostic");
    assert_eq!(d["severity"], "error");
    assert_eq!(d["state_path"], "LOOPRT/COUNTU");
    assert!(d["file"].as_str().unwrap().ends_with("Count_up_COUNTU/script.py"));
    let msg = d["message"].as_str().unwrap();
    assert!(msg.contains("SyntaxError") && msg.contains("line 2"), "{msg}");
    let human = rafcon(&["validate", m.to_str().unwrap()]);
    assert!(stdout(&human).contains("Count_up_COUNTU/script.py"), "{}", stdout(&human));
}

#[test]
fn validate_exits_2_for_an_unreadable_folder_or_bad_options() {
    assert_eq!(rafcon(&["validate", "/definitely/not/here"]).status.code(), Some(2));
    assert_eq!(
        rafcon(&["validate", "--library-path", "noequals", &testdata("rafcon_saved/counting_loop")]).status.code(),
        Some(2)
    );
    assert_eq!(rafcon(&["validate"]).status.code(), Some(2));
}

#[test]
fn validate_finds_libraries_through_library_path_and_config() {
    let user = testdata("rafcon_saved/library_user");
    assert_eq!(rafcon(&["validate", &user]).status.code(), Some(1), "without the library root the library is missing");
    let root = format!("fixtures={}", testdata("rafcon_saved"));
    assert_eq!(rafcon(&["validate", "--library-path", &root, &user]).status.code(), Some(0));
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("config.yaml");
    std::fs::write(&cfg, format!("TYPE: SM_CONFIG\nLIBRARY_PATHS:\n  fixtures: {}\n", testdata("rafcon_saved")))
        .unwrap();
    assert_eq!(rafcon(&["validate", "--config", cfg.to_str().unwrap(), &user]).status.code(), Some(0));
    std::fs::write(&cfg, "LIBRARY_PATHS: {}\n").unwrap();
    let o = rafcon(&["validate", "--config", cfg.to_str().unwrap(), &user]);
    assert_eq!(o.status.code(), Some(2), "a config without TYPE: SM_CONFIG is a usage error");
    let o = Command::new(env!("CARGO_BIN_EXE_rafcon"))
        .args(["validate", &user])
        .env("RAFCON_LIBRARY_PATH", PathBuf::from(testdata("rafcon_saved")))
        .env("HOME", dir.path())
        .output()
        .unwrap();
    // RAFCON_LIBRARY_PATH mounts the folder under its last component, here "rafcon_saved", not "fixtures".
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
}

#[test]
fn tree_shows_every_state_with_its_interface() {
    let o = rafcon(&["tree", &testdata("rafcon_saved/counting_loop")]);
    assert_eq!(o.status.code(), Some(0));
    let out = stdout(&o);
    assert!(out.starts_with("counting loop [LOOPRT] HierarchyState  outcomes success(0)  in limit:int=3  out result:int  scoped count:int=0\n"), "{out}");
    assert!(out.contains("├── ▶ Init [INITST] ExecutionState"), "{out}");
    assert!(
        out.contains("Done? (n ≥ limit) [CHECKS] ExecutionState  outcomes done(0), again(1)  in n:int=0, limit:int=3"),
        "{out}"
    );
    assert!(out.ends_with("4 states, 2 levels\n"), "{out}");
    let o = rafcon(&["tree", "--json", &testdata("rafcon_saved/counting_loop")]);
    let model: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(model["root"]["kind"]["type"], "hierarchy");
    assert_eq!(model["root"]["kind"]["states"]["CHECKS"]["outcomes"]["1"]["name"], "again");
}

#[test]
fn save_writes_the_current_format_and_refuses_foreign_folders() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("copy");
    let o = rafcon(&["save", &testdata("rafcon_saved/all_types"), out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("barrier_BARRIR/Decider_unique_decider_state_id/script.py").is_file());
    let foreign = dir.path().join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("precious.txt"), "x").unwrap();
    let o = rafcon(&["save", &testdata("rafcon_saved/all_types"), foreign.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!foreign.join("statemachine.json").exists());
    let o = rafcon(&["save", &testdata("rafcon_saved/library_user"), dir.path().join("x").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "a machine with errors is not saved without --force");
}
