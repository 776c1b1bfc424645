//! The execution history through the binary: `rafcon run` writes it (crash-safe), `rafcon history` lists
//! it, `rafcon run --start-from-history` starts from one of its records.
#![allow(clippy::unwrap_used)] // helpers outside #[test] functions build fixtures; a failure is a test failure

mod common;

use common::{json_of, rafcon, save};
use rafcon_model::builder::Builder;
use rafcon_model::{StateType, Value};
use serde_json::{Value as J, json};
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

/// Root "relay" (scoped variable `carry`) → Produce (42 into `carry`, notes `produced` in the global
/// variables) → Consume (input `x` from `carry`, passed to the root's output `out`).
fn relay(dir: &Path) -> PathBuf {
    let mut b = Builder::new(StateType::Hierarchy, "relay");
    let root = b.root();
    let out = b.output(&root, "out", "int", Value::None).unwrap();
    let carry = b.scoped_variable(&root, "carry", "int", Value::Int(0)).unwrap();
    let p = b.state(&root, StateType::Execution, "Produce").unwrap();
    let p_y = b.output(&p, "y", "int", Value::Int(0)).unwrap();
    b.script(
        &p,
        "def execute(self, inputs, outputs, gvm):\n    gvm.set_variable('produced', True)\n    outputs['y'] = 40 + 2\n    return 0\n",
    )
    .unwrap();
    let c = b.state(&root, StateType::Execution, "Consume").unwrap();
    let c_x = b.input(&c, "x", "int", Value::Int(-1)).unwrap();
    let c_out = b.output(&c, "out", "int", Value::Int(0)).unwrap();
    b.script(&c, "def execute(self, inputs, outputs, gvm):\n    outputs['out'] = inputs['x']\n    return 0\n").unwrap();
    b.start(&root, &p).unwrap();
    b.transition(&p, "success", &c).unwrap();
    b.exit(&c, "success", "success").unwrap();
    b.data_flow(&p, p_y, &root, carry).unwrap();
    b.data_flow(&root, carry, &c, c_x).unwrap();
    b.data_flow(&c, c_out, &root, out).unwrap();
    save(b.finish(), dir)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `rafcon history FILE --json [extra]`: the records as JSON values.
fn history_json(file: &Path, extra: &[&str]) -> Vec<J> {
    let out = rafcon().arg("history").arg(file).arg("--json").args(extra).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    String::from_utf8_lossy(&out.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

/// `Call EXECUTE Produce`, `StateMachineStartItem`, …
fn kind(r: &J) -> String {
    let t = r["item_type"].as_str().unwrap();
    match t {
        "CallItem" | "ReturnItem" => format!(
            "{} {} {}",
            if t == "CallItem" { "Call" } else { "Return" },
            r["call_type"].as_str().unwrap(),
            r["state_name"].as_str().unwrap()
        ),
        other => other.to_string(),
    }
}

#[test]
fn a_run_writes_a_history_that_lists_in_rafcons_recording_order() {
    let tmp = tempfile::tempdir().unwrap();
    let m = relay(tmp.path());
    let file = tmp.path().join("relay.sqlite");
    let out = rafcon().arg("run").arg(&m).arg("--history").arg(&file).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(stderr(&out).contains(&format!("execution history: {}", file.display())), "{}", stderr(&out));
    let records = history_json(&file, &[]);
    let kinds: Vec<String> = records.iter().map(kind).collect();
    assert_eq!(
        kinds,
        [
            "StateMachineStartItem",
            "Call CONTAINER relay",
            "Call EXECUTE Produce",
            "Return EXECUTE Produce",
            "Call EXECUTE Consume",
            "Return EXECUTE Consume",
            "Return CONTAINER relay",
        ]
    );
    let ids: Vec<J> = records.iter().map(|r| r["history_item_id"].clone()).collect();
    assert_eq!(ids, (0..7).map(|i| json!(i)).collect::<Vec<_>>());
    assert_eq!(records[4]["input_output_data"], json!({"x": 42}));
    assert_eq!(records[4]["path_by_name"], json!("relay/Consume"));
    assert_eq!(records[5]["outcome_name"], json!("success"));
    assert_eq!(records[3]["scoped_data_changes"]["carry"], json!(42));
    // The call and the return of one activation share RAFCON's run id.
    assert_eq!(records[2]["run_id"], records[3]["run_id"]);

    // --state: the state and everything below it, by id path or by names.
    let consume = records[4]["path"].as_str().unwrap().to_string();
    let only: Vec<String> = history_json(&file, &["--state", &consume]).iter().map(kind).collect();
    assert_eq!(only, ["Call EXECUTE Consume", "Return EXECUTE Consume"]);
    assert_eq!(history_json(&file, &["--state", "relay/Produce"]).len(), 2);
    assert_eq!(history_json(&file, &["--state", "relay"]).len(), 6);

    // The text listing has the same records, one line each, under a line about the run.
    let text = rafcon().arg("history").arg(&file).output().unwrap();
    let text = String::from_utf8_lossy(&text.stdout).into_owned();
    assert!(text.lines().next().unwrap().starts_with("run 1: "), "{text}");
    assert_eq!(text.lines().count(), 8, "{text}");
    assert!(text.contains("Call EXECUTE") && text.contains("inputs: x=42"), "{text}");
}

#[test]
fn a_killed_run_leaves_a_history_readable_up_to_its_last_record() {
    let tmp = tempfile::tempdir().unwrap();
    let mut b = Builder::new(StateType::Hierarchy, "ticker");
    let root = b.root();
    let tick = b.state(&root, StateType::Execution, "Tick").unwrap();
    b.script(&tick, "import time\n\ndef execute(self, inputs, outputs, gvm):\n    time.sleep(0.02)\n    return 0\n")
        .unwrap();
    b.start(&root, &tick).unwrap();
    b.transition(&tick, "success", &tick).unwrap();
    let m = save(b.finish(), tmp.path());
    let file = tmp.path().join("ticker.sqlite");
    let mut child = rafcon()
        .arg("run")
        .arg(&m)
        .arg("--history")
        .arg(&file)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the file shows a good number of ticks, then kill the process without warning.
    let deadline = Instant::now() + Duration::from_secs(30);
    let seen = loop {
        let n = rafcon_history::HistoryFile::open(&file).map(|h| h.records().len()).unwrap_or(0);
        if n >= 20 || Instant::now() > deadline {
            break n;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(seen >= 20, "the run writes its history while it runs ({seen} records)");
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();

    let records = history_json(&file, &[]);
    assert!(records.len() >= seen, "{} records after the kill, {seen} seen before", records.len());
    let kinds: Vec<String> = records.iter().map(kind).collect();
    assert_eq!(kinds[..2], ["StateMachineStartItem", "Call CONTAINER ticker"]);
    for (i, k) in kinds.iter().enumerate().skip(2) {
        let expected = if i % 2 == 0 { "Call EXECUTE Tick" } else { "Return EXECUTE Tick" };
        assert_eq!(k, expected, "record {i}");
    }
    for (i, r) in records.iter().enumerate() {
        assert_eq!(r["history_item_id"], json!(i), "no record is missing");
    }
}

#[test]
fn a_run_started_from_a_history_point_gets_the_inputs_of_that_moment_and_skips_what_came_before() {
    let tmp = tempfile::tempdir().unwrap();
    let m = relay(tmp.path());
    let file = tmp.path().join("first.sqlite");
    let first = rafcon().arg("run").arg(&m).arg("--json").arg("--history").arg(&file).output().unwrap();
    assert_eq!(json_of(&first)["outputs"], json!({"out": 42}));
    let records = history_json(&file, &[]);
    let call_consume = records.iter().find(|r| kind(r) == "Call EXECUTE Consume").unwrap();
    let item = call_consume["history_item_id"].as_u64().unwrap();

    let second_file = tmp.path().join("second.sqlite");
    let second = rafcon()
        .arg("run")
        .arg(&m)
        .arg("--json")
        .arg("--start-from-history")
        .arg(format!("{}:{item}", file.display()))
        .arg("--history")
        .arg(&second_file)
        .output()
        .unwrap();
    assert_eq!(second.status.code(), Some(0), "{}", stderr(&second));
    let j = json_of(&second);
    // 42 came from the scoped variable Produce wrote in the first run; Produce itself did not run.
    assert_eq!(j["outputs"], json!({"out": 42}));
    assert_eq!(j["global_variables"].get("produced"), None);
    assert_eq!(j["states_executed"], json!(2), "the root and Consume");
    let again: Vec<String> = history_json(&second_file, &[]).iter().map(kind).collect();
    assert_eq!(
        again,
        [
            "StateMachineStartItem",
            "Call CONTAINER relay",
            "Call EXECUTE Consume",
            "Return EXECUTE Consume",
            "Return CONTAINER relay"
        ]
    );
    // A plain --start-from (spec 5.10.1) restores nothing: Consume gets the scoped variable's default.
    let plain = rafcon()
        .arg("run")
        .arg(&m)
        .arg("--json")
        .arg("--no-history")
        .arg("--start-from")
        .arg(call_consume["path"].as_str().unwrap())
        .output()
        .unwrap();
    assert_eq!(json_of(&plain)["outputs"], json!({"out": 0}));

    // Only a Call EXECUTE record is a start point; the refusal says why.
    let ret = records.iter().find(|r| kind(r) == "Return EXECUTE Consume").unwrap();
    let bad = rafcon()
        .arg("run")
        .arg(&m)
        .arg("--no-history")
        .arg("--start-from-history")
        .arg(format!("{}:{}", file.display(), ret["history_item_id"]))
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(3));
    assert!(stderr(&bad).contains("Return EXECUTE"), "{}", stderr(&bad));
}

#[test]
fn the_history_goes_to_the_configured_folder_under_rafcons_file_name_unless_switched_off() {
    let tmp = tempfile::tempdir().unwrap();
    let m = relay(tmp.path());
    let logs = tmp.path().join("logs");
    let config = tmp.path().join("config.yaml");
    std::fs::write(&config, format!("TYPE: SM_CONFIG\nEXECUTION_LOG_PATH: {}\n", logs.display())).unwrap();
    let out = rafcon().arg("run").arg(&m).arg("--config").arg(&config).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let files: Vec<PathBuf> = std::fs::read_dir(&logs).unwrap().map(|e| e.unwrap().path()).collect();
    let sqlite: Vec<&PathBuf> = files.iter().filter(|f| f.extension().is_some_and(|e| e == "sqlite")).collect();
    assert_eq!(sqlite.len(), 1, "{files:?}");
    let name = sqlite[0].file_name().unwrap().to_string_lossy().into_owned();
    // <YYYY-MM-DD_HH-MM-SS.ffffff>_rafcon_execution_log_<root name>.sqlite
    assert_eq!(name.len(), "2026-01-01_00-00-00.000000".len() + "_rafcon_execution_log_relay.sqlite".len());
    assert!(name.ends_with("_rafcon_execution_log_relay.sqlite") && name.as_bytes()[10] == b'_', "{name}");
    assert!(stderr(&out).contains(&format!("execution history: {}", sqlite[0].display())), "{}", stderr(&out));
    assert_eq!(history_json(sqlite[0], &[]).len(), 7);

    // --no-history, or the config's FILE_SYSTEM_EXECUTION_HISTORY_ENABLE: False, write nothing.
    let out = rafcon().arg("run").arg(&m).arg("--config").arg(&config).arg("--no-history").output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(!stderr(&out).contains("execution history"), "{}", stderr(&out));
    std::fs::write(
        &config,
        format!(
            "TYPE: SM_CONFIG\nFILE_SYSTEM_EXECUTION_HISTORY_ENABLE: False\nEXECUTION_LOG_PATH: {}\n",
            logs.display()
        ),
    )
    .unwrap();
    let out = rafcon().arg("run").arg(&m).arg("--config").arg(&config).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let count = std::fs::read_dir(&logs)
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "sqlite"))
        .count();
    assert_eq!(count, 1, "no new file");
}

#[test]
fn files_that_are_not_readable_histories_exit_2_naming_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let junk = tmp.path().join("junk.sqlite");
    std::fs::write(&junk, vec![0x42u8; 4096]).unwrap();
    for file in [junk, tmp.path().join("missing.sqlite")] {
        let out = rafcon().arg("history").arg(&file).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
        assert!(stderr(&out).contains(&file.display().to_string()), "{}", stderr(&out));
        assert!(out.stdout.is_empty());
    }
}
