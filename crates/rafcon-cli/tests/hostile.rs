//! The binary under hostile conditions (issue #11): a script that floods its output, a script that will not
//! stop, a stdout or stderr that is closed by its reader — real processes, real Python, real pipes.
#![allow(clippy::unwrap_used)] // helpers outside #[test] functions build fixtures; a failure is a test failure

mod common;

use common::{json_of, rafcon, save};
use rafcon_model::builder::Builder;
use rafcon_model::{StateType, Value};
use serde_json::json;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc;

/// A machine saved in RAFCON's format: root hierarchy with one execution state "Work" running `script`,
/// whose outcomes `success` and `aborted` end the root.
fn one_state(dir: &Path, script: &str) -> PathBuf {
    let mut b = Builder::new(StateType::Hierarchy, "root");
    let root = b.root();
    let s = b.state(&root, StateType::Execution, "Work").unwrap();
    b.script(&s, script).unwrap();
    b.start(&root, &s).unwrap();
    b.exit(&s, "success", "success").unwrap();
    b.exit(&s, "aborted", "aborted").unwrap();
    let _ = b.output(&root, "out", "object", Value::None).unwrap();
    save(b.finish(), dir)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Reads the child's stderr on a thread: every line is sent on, and all of it is returned at the end.
fn watch_stderr(child: &mut Child) -> (mpsc::Receiver<String>, std::thread::JoinHandle<String>) {
    let err = child.stderr.take().unwrap();
    let (tx, rx) = mpsc::channel();
    let t = std::thread::spawn(move || {
        let mut all = String::new();
        for line in BufReader::new(err).lines() {
            let Ok(line) = line else { break };
            all.push_str(&line);
            all.push('\n');
            let _ = tx.send(line);
        }
        all
    });
    (rx, t)
}

/// Waits (without a time limit of its own: the test harness has one) for a line containing `text`.
fn wait_for_line(lines: &mpsc::Receiver<String>, text: &str) {
    for line in lines.iter() {
        if line.contains(text) {
            return;
        }
    }
    panic!("stderr ended without a line containing {text:?}");
}

fn interrupt(child: &Child) {
    let sent = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(sent.success());
}

#[test]
fn a_script_that_prints_300000_lines_gets_every_line_to_stderr_in_order() {
    let tmp = tempfile::tempdir().unwrap();
    let m = one_state(
        tmp.path(),
        "def execute(self, inputs, outputs, gvm):\n    for i in range(300000):\n        print('line', i)\n    return 0\n",
    );
    let out = rafcon().arg("run").arg(&m).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", &stderr(&out)[..2000.min(out.stderr.len())]);
    let text = stderr(&out);
    let numbers: Vec<u64> = text
        .lines()
        .filter_map(|l| l.split_once("rafcon.Work:  line ").map(|(_, n)| n.trim().parse().unwrap()))
        .collect();
    assert_eq!(numbers.len(), 300_000, "every printed line is on stderr");
    assert!(numbers.iter().enumerate().all(|(i, n)| *n == i as u64), "in the order printed");
    assert!(!text.contains("fell behind"), "no line is replaced by a marker");
}

/// The script records how its wait ended in the global variable `ended_by`, then lets it go on.
fn blocking_machine(dir: &Path, wait: &str) -> PathBuf {
    one_state(
        dir,
        &format!(
            "import time, ctypes, os, select\n\
             def execute(self, inputs, outputs, gvm):\n    \
             print('blocking now', flush=True)\n    \
             try:\n        {wait}\n    \
             except BaseException as e:\n        \
             gvm.set_variable('ended_by', type(e).__name__)\n        \
             raise\n    \
             gvm.set_variable('ended_by', 'returned')\n    \
             return 0\n"
        ),
    )
}

/// Runs `machine` with `--json`, stops it with Ctrl-C once the script blocks, and returns the output.
fn run_and_stop(machine: &Path) -> (Output, String) {
    let mut child = rafcon()
        .arg("run")
        .arg(machine)
        .args(["--json", "--preemption-grace", "0.3"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (lines, all) = watch_stderr(&mut child);
    wait_for_line(&lines, "blocking now");
    interrupt(&child);
    let out = child.wait_with_output().unwrap();
    (out, all.join().unwrap())
}

#[test]
fn a_script_asleep_in_time_sleep_is_interrupted_by_the_stop() {
    let tmp = tempfile::tempdir().unwrap();
    let m = blocking_machine(tmp.path(), "time.sleep(100)");
    let (out, err) = run_and_stop(&m);
    assert_eq!(out.status.code(), Some(2), "{err}");
    let j = json_of(&out);
    assert_eq!(j["outcome"]["name"], json!("preempted"));
    assert_eq!(j["global_variables"]["ended_by"], json!("PreemptedError"), "the sleep ended with the interrupt");
    assert!(err.contains("its script is being interrupted"), "{err}");
}

#[test]
fn a_script_blocked_in_a_c_call_that_returns_on_a_signal_is_interrupted() {
    let tmp = tempfile::tempdir().unwrap();
    // libc's sleep returns early when a signal arrives; Python then raises the pending PreemptedError.
    let m = blocking_machine(tmp.path(), "ctypes.CDLL(None).sleep(100)");
    let (out, err) = run_and_stop(&m);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(json_of(&out)["global_variables"]["ended_by"], json!("PreemptedError"), "{err}");
}

#[test]
fn a_script_in_a_call_python_cannot_interrupt_is_reported_so_and_a_second_ctrl_c_still_prints_the_result() {
    let tmp = tempfile::tempdir().unwrap();
    // select() on a pipe nobody writes to: CPython retries it after a signal on any thread but the main one.
    let m = blocking_machine(tmp.path(), "r, w = os.pipe()\n        select.select([r], [], [], 100)");
    let mut child = rafcon()
        .arg("run")
        .arg(&m)
        .args(["--json", "--preemption-grace", "0.3"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (lines, all) = watch_stderr(&mut child);
    wait_for_line(&lines, "blocking now");
    interrupt(&child);
    wait_for_line(&lines, "blocked in a call that cannot be interrupted");
    interrupt(&child);
    let out = child.wait_with_output().unwrap();
    let err = all.join().unwrap();
    assert_eq!(out.status.code(), Some(2), "{err}");
    let j = json_of(&out);
    assert_eq!(j["outcome"], json!({"id": -2, "name": "preempted"}));
    assert_eq!(j["left_running"].as_array().unwrap().len(), 2, "the root and Work still ran: {j}");
    assert!(!err.contains("was interrupted"), "nothing claims an interrupt that did not happen: {err}");
}

/// Runs `rafcon ARGS` with its stdout a pipe whose reader has gone, stdin from `input`.
fn with_closed_stdout(args: &[&str], input: &str) -> Output {
    let mut child =
        rafcon().args(args).stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    drop(child.stdout.take());
    let mut stdin = child.stdin.take().unwrap();
    let _ = stdin.write_all(input.as_bytes());
    drop(stdin);
    child.wait_with_output().unwrap()
}

#[test]
fn every_subcommand_ends_quietly_when_its_stdout_is_closed() {
    let tmp = tempfile::tempdir().unwrap();
    let m = one_state(tmp.path(), "def execute(self, inputs, outputs, gvm):\n    return 0\n");
    let m = m.to_str().unwrap();
    let history = tmp.path().join("run.rafcon-history");
    let h = history.to_str().unwrap();
    let made = rafcon().args(["run", m, "--history", h]).output().unwrap();
    assert_eq!(made.status.code(), Some(0), "{}", stderr(&made));
    let bench_manifest = json!({"name": "one", "workload": "one", "states_expected_executed": 2,
        "expected_outcome": "success", "check": "none"});
    std::fs::write(Path::new(m).join("bench_manifest.json"), bench_manifest.to_string()).unwrap();
    let copy = tmp.path().join("copy");
    let cases: Vec<(Vec<&str>, &str, i32)> = vec![
        (vec!["validate", m], "", 141),
        (vec!["validate", m, "--json"], "", 141),
        (vec!["tree", m], "", 141),
        (vec!["save", m, copy.to_str().unwrap()], "", 141),
        // A run's status is its outcome's, whoever reads its result.
        (vec!["run", m, "--json"], "", 0),
        (vec!["debug", m], "run\nwait\nquit\n", 141),
        (vec!["debug", m, "--json"], "run\nwait\nquit\n", 141),
        (vec!["history", h], "", 141),
        (vec!["history", h, "--json"], "", 141),
        (vec!["serve", m, "--bind", "127.0.0.1:0"], "", 141),
        (vec!["bench", m], "", 141),
    ];
    for (args, input, code) in cases {
        let out = with_closed_stdout(&args, input);
        let err = stderr(&out);
        assert!(!err.contains("panicked"), "rafcon {args:?}: {err}");
        assert_eq!(out.status.code(), Some(code), "rafcon {args:?}: {err}");
    }
}

#[test]
fn a_closed_stderr_does_not_end_a_run_with_a_panic() {
    let tmp = tempfile::tempdir().unwrap();
    let m = one_state(
        tmp.path(),
        "def execute(self, inputs, outputs, gvm):\n    for i in range(20000):\n        print(i)\n    self.logger.warning('done')\n    return 0\n",
    );
    let mut child =
        rafcon().arg("run").arg(&m).arg("--json").stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    drop(child.stderr.take());
    let mut stdout = String::new();
    child.stdout.take().unwrap().read_to_string(&mut stdout).unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0));
    let j: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(j["outcome"]["name"], json!("success"));
}
