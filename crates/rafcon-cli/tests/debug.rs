//! `rafcon debug`: scripted sessions through a pipe to the real binary (embedded Python), in `--json` and in
//! text mode, on a machine with a library whose content is a loop.
#![allow(clippy::unwrap_used)] // helpers outside #[test] functions build fixtures; a failure is a test failure

use rafcon_model::builder::Builder;
use rafcon_model::{LibraryState, StatePath, StateType, Value};
use serde_json::{Value as J, json};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The library `fixtures/counter`: a hierarchy `Counter` (input `limit`, output `count`, scoped `n`) whose
/// `Count` adds one to `n` and whose `Check` says `again` until `n` reaches `limit`.
fn counter_library(dir: &Path) {
    let mut b = Builder::new(StateType::Hierarchy, "Counter");
    let root = b.root();
    let limit = b.input(&root, "limit", "int", Value::Int(5)).unwrap();
    let count = b.output(&root, "count", "int", Value::Int(0)).unwrap();
    let n = b.scoped_variable(&root, "n", "int", Value::Int(0)).unwrap();
    let c = b.state(&root, StateType::Execution, "Count").unwrap();
    let c_in = b.input(&c, "n", "int", Value::Int(0)).unwrap();
    let c_out = b.output(&c, "n", "int", Value::Int(0)).unwrap();
    b.script(&c, "def execute(self, inputs, outputs, gvm):\n    outputs['n'] = inputs['n'] + 1\n    return 0\n")
        .unwrap();
    let k = b.state(&root, StateType::Execution, "Check").unwrap();
    let k_n = b.input(&k, "n", "int", Value::Int(0)).unwrap();
    let k_limit = b.input(&k, "limit", "int", Value::Int(0)).unwrap();
    let k_out = b.output(&k, "n", "int", Value::Int(0)).unwrap();
    b.rename_outcome(&k, "success", "done").unwrap();
    b.outcome(&k, "again").unwrap();
    b.script(
        &k,
        "def execute(self, inputs, outputs, gvm):\n    outputs['n'] = inputs['n']\n    \
         return 'done' if inputs['n'] >= inputs['limit'] else 'again'\n",
    )
    .unwrap();
    b.start(&root, &c).unwrap();
    b.transition(&c, "success", &k).unwrap();
    b.transition(&k, "again", &c).unwrap();
    b.exit(&k, "done", "success").unwrap();
    b.data_flow(&root, n, &c, c_in).unwrap();
    b.data_flow(&c, c_out, &root, n).unwrap();
    b.data_flow(&root, n, &k, k_n).unwrap();
    b.data_flow(&root, limit, &k, k_limit).unwrap();
    b.data_flow(&k, k_out, &root, count).unwrap();
    rafcon_format::save(&b.finish(), &dir.join("counter")).unwrap();
}

/// The machine `debugged`: `Init` (sets `limit` = 2, and waits `init_wait` seconds if that global variable
/// exists) → `Counter` (the library) → `Report` (logs the count, sets the global variable `reported`).
fn machine(tmp: &Path) -> PathBuf {
    let libs = tmp.join("libs");
    counter_library(&libs);
    let content = rafcon_format::Loader::default().load(&libs.join("counter")).machine.unwrap().root;
    let mut b = Builder::new(StateType::Hierarchy, "debugged");
    let root = b.root();
    let out = b.output(&root, "count", "int", Value::Int(0)).unwrap();
    let init = b.state(&root, StateType::Execution, "Init").unwrap();
    let init_limit = b.output(&init, "limit", "int", Value::Int(0)).unwrap();
    b.script(
        &init,
        "def execute(self, inputs, outputs, gvm):\n    if gvm.variable_exists('init_wait'):\n        \
         self.preemptive_wait(gvm.get_variable('init_wait'))\n    outputs['limit'] = 2\n    return 0\n",
    )
    .unwrap();
    let lib = rafcon_model::edit::library_state("Counter", LibraryState::new("fixtures", "counter"), content);
    let counter = b.add(&root, lib).unwrap();
    let report = b.state(&root, StateType::Execution, "Report").unwrap();
    let r_in = b.input(&report, "count", "int", Value::Int(0)).unwrap();
    let r_out = b.output(&report, "count", "int", Value::Int(0)).unwrap();
    b.script(
        &report,
        "def execute(self, inputs, outputs, gvm):\n    self.logger.info('counted %d' % inputs['count'])\n    \
         gvm.set_variable('reported', inputs['count'])\n    outputs['count'] = inputs['count']\n    return 0\n",
    )
    .unwrap();
    let port = |b: &Builder, p: &StatePath, input: bool, name: &str| {
        let s = b.machine().state(p).unwrap();
        let ports = if input { &s.input_data_ports } else { &s.output_data_ports };
        *ports.iter().find(|(_, d)| d.name == name).unwrap().0
    };
    let (c_limit, c_count) = (port(&b, &counter, true, "limit"), port(&b, &counter, false, "count"));
    b.start(&root, &init).unwrap();
    b.transition(&init, "success", &counter).unwrap();
    b.transition(&counter, "success", &report).unwrap();
    b.exit(&report, "success", "success").unwrap();
    b.data_flow(&init, init_limit, &counter, c_limit).unwrap();
    b.data_flow(&counter, c_count, &report, r_in).unwrap();
    b.data_flow(&report, r_out, &root, out).unwrap();
    let dir = tmp.join("debugged");
    rafcon_format::save(&b.finish(), &dir).unwrap();
    dir
}

/// Runs `rafcon debug` on the machine with `script` piped to stdin; returns stdout's lines.
fn session(machine: &Path, extra: &[&str], script: &str) -> Vec<String> {
    let libs = machine.parent().unwrap().join("libs");
    let mut child = Command::new(env!("CARGO_BIN_EXE_rafcon"))
        .arg("debug")
        .arg(machine)
        .arg("--library-path")
        .arg(format!("fixtures={}", libs.display()))
        .args(extra)
        .env_remove("RAFCON_LIBRARY_PATH")
        .env("HOME", std::env::temp_dir().join("rafcon-cli-test-no-home"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(script.as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    String::from_utf8_lossy(&out.stdout).lines().map(str::to_string).collect()
}

/// Every stdout line of a `--json` session is one JSON object.
fn json_session(machine: &Path, script: &str) -> Vec<J> {
    session(machine, &["--json"], script)
        .iter()
        .map(|l| serde_json::from_str::<J>(l).unwrap_or_else(|e| panic!("not one JSON object: {l:?}: {e}")))
        .inspect(|j| assert!(j.is_object(), "{j}"))
        .collect()
}

/// The replies (results and errors) to the commands, in order.
fn replies(lines: &[J]) -> Vec<&J> {
    lines.iter().filter(|j| j["type"] == "result" || j["type"] == "error").collect()
}

/// The name of the state an event or result is about: its `name`, or for events without one (`held`,
/// `state_left`) the name another line gives its `path` (events and results carry both).
fn name_of(lines: &[J], j: &J) -> String {
    if let Some(n) = j["name"].as_str() {
        return n.to_string();
    }
    fn find(v: &J, path: &J) -> Option<String> {
        match v {
            J::Object(o) if o.get("path") == Some(path) && o.get("name").is_some_and(J::is_string) => {
                o["name"].as_str().map(str::to_string)
            }
            J::Object(o) => o.values().find_map(|x| find(x, path)),
            J::Array(a) => a.iter().find_map(|x| find(x, path)),
            _ => None,
        }
    }
    lines.iter().find_map(|l| find(l, &j["path"])).unwrap_or_else(|| panic!("no line names {}", j["path"]))
}

/// The names of the states entered before each `wait` returned, one list per `wait`.
fn entered_per_wait(lines: &[J]) -> Vec<Vec<String>> {
    let mut all = Vec::new();
    let mut cur = Vec::new();
    for j in lines {
        if j["kind"] == "state_entered" {
            cur.push(j["name"].as_str().unwrap().to_string());
        } else if j["command"] == "wait" {
            all.push(std::mem::take(&mut cur));
        }
    }
    all
}

fn result_of<'a>(lines: &'a [J], command: &str, nth: usize) -> &'a J {
    lines
        .iter()
        .filter(|j| j["type"] == "result" && j["command"] == command)
        .nth(nth)
        .unwrap_or_else(|| panic!("no reply {nth} to {command}: {lines:#?}"))
}

#[test]
fn a_breakpoint_in_a_library_holds_and_step_next_finish_continue_follow_rafcon() {
    let tmp = tempfile::tempdir().unwrap();
    let m = machine(tmp.path());
    let lines = json_session(
        &m,
        "break Counter/Count\nstart\nwait 20\nstatus\ninputs Counter\ninputs Count\ndelete Counter/Count\n\
         step\nwait 20\ninputs Count\nnext\nwait 20\nfinish\nwait 20\ninputs Check\ncontinue\nwait 20\ngvm reported\n",
    );
    let bp = result_of(&lines, "break", 0);
    assert_eq!(bp["ok"], json!(true), "{bp}");
    // The library content's states have the library state's id and the content root's id in their path.
    let count_path = bp["path"].as_str().unwrap().to_string();
    assert_eq!(count_path.split('/').count(), 4, "{count_path}");

    // The breakpoint holds before Count, paused, before it ran.
    let w = result_of(&lines, "wait", 0);
    assert_eq!(
        (w["stopped"].clone(), w["path"].clone(), w["breakpoint"].clone()),
        (json!("held"), json!(count_path), json!(true))
    );
    assert_eq!(w["mode"], json!("PAUSED"));
    let held = lines.iter().find(|j| j["kind"] == "held").unwrap();
    assert_eq!((held["path"].clone(), held["breakpoint"].clone()), (json!(count_path), json!(true)));
    assert_eq!((name_of(&lines, held), w["names"].clone()), ("Count".into(), json!("debugged/Counter/Counter/Count")));
    let status = result_of(&lines, "status", 0);
    assert_eq!(status["mode"], json!("PAUSED"));
    assert_eq!(status["holding"][0]["path"], json!(count_path));
    assert_eq!(status["breakpoints"][0]["paths"], json!([count_path]));
    let active: Vec<&str> = status["active"].as_array().unwrap().iter().map(|a| a["name"].as_str().unwrap()).collect();
    // Count has not started: its container holds before it.
    assert_eq!(active, ["debugged", "Counter", "Counter"]);
    // The library state runs with the limit Init gave it; Count has not run yet.
    let inputs = result_of(&lines, "inputs", 0);
    assert_eq!((inputs["inputs"].clone(), inputs["running"].clone()), (json!({"limit": 2}), json!(true)));
    // Held at its breakpoint, Count shows the inputs it is about to start with.
    let upcoming = replies(&lines)[5];
    assert_eq!((upcoming["type"].clone(), upcoming["command"].clone()), (json!("result"), json!("inputs")));
    assert_eq!(
        (upcoming["inputs"].clone(), upcoming["running"].clone(), upcoming["held_before"].clone()),
        (json!({"n": 0}), json!(false), json!(true))
    );
    assert_eq!(held["inputs"], json!({"n": 0}), "the hold carries them too");

    // step: the held state runs and is the step; next: Check runs whole; finish: out of the library's
    // content through the library state, holding in the root before Report; continue: to the end.
    assert_eq!(
        entered_per_wait(&lines),
        [
            vec!["debugged", "Init", "Counter", "Counter"],
            vec!["Count"],
            vec!["Check"],
            vec!["Count", "Check"],
            vec!["Report"],
        ]
    );
    let holds: Vec<(&str, &str)> = replies(&lines)
        .iter()
        .filter(|j| j["command"] == "wait")
        .map(|j| (j["name"].as_str().unwrap_or("-"), j["mode"].as_str().unwrap()))
        .collect();
    assert_eq!(
        holds,
        [
            ("Count", "PAUSED"),
            ("Check", "FORWARD_INTO"),
            ("Count", "FORWARD_OVER"),
            ("Report", "FORWARD_OUT"),
            ("-", "FINISHED")
        ]
    );
    // (`inputs` 1 was Count's upcoming inputs at the breakpoint)
    assert_eq!(result_of(&lines, "inputs", 2)["inputs"], json!({"n": 0}));
    assert_eq!(result_of(&lines, "inputs", 2)["running"], json!(false));
    assert_eq!(result_of(&lines, "inputs", 2)["held_before"], json!(false));
    assert_eq!(result_of(&lines, "inputs", 3)["inputs"], json!({"n": 2, "limit": 2}));
    let end = result_of(&lines, "wait", 4);
    assert_eq!(end["outcome"], json!({"id": 0, "name": "success"}));
    assert_eq!(result_of(&lines, "gvm", 0)["value"], json!(2));

    // Events carry paths, names, port values and outcomes; log lines come as events too.
    let left = lines.iter().rfind(|j| j["kind"] == "state_left" && name_of(&lines, j) == "Check").unwrap();
    assert_eq!((left["outcome"].clone(), left["outputs"].clone()), (json!({"id": 0, "name": "done"}), json!({"n": 2})));
    assert!(lines.iter().any(|j| j["kind"] == "log" && j["message"] == "counted 2" && j["logger"] == "rafcon.Report"));
    assert!(
        lines.iter().any(|j| j["kind"] == "execution_mode" && j["mode"] == "FORWARD_OVER" && j["mode_number"] == 7)
    );
    assert!(lines.iter().any(|j| j["kind"] == "run_finished" && j["states_executed"] == 8));
    assert_eq!(lines.last().unwrap(), &json!({"type": "result", "command": "quit", "ok": true}));
}

#[test]
fn run_to_start_from_and_run_only_and_errors_let_the_session_go_on() {
    let tmp = tempfile::tempdir().unwrap();
    let m = machine(tmp.path());
    let lines = json_session(
        &m,
        "run-to Report\nwait 20\nfly away\nbreak Nope\nbreak Count/Check\nstep twice\ngvm x = {bad\ngvm x = [1, 2]\n\
         continue\nwait 20\nstart-from Report\nwait 20\nrun-only Check\nwait 20\ngvm\n",
    );
    let entered = entered_per_wait(&lines);
    // run-to holds before Report, which has not run
    let w = result_of(&lines, "wait", 0);
    assert_eq!((w["name"].clone(), w["mode"].clone()), (json!("Report"), json!("RUN_TO_SELECTED_STATE")));
    assert_eq!(entered[0], ["debugged", "Init", "Counter", "Counter", "Count", "Check", "Count", "Check"]);
    assert_eq!(entered[1], ["Report"]);
    // start-from skips everything before the entry point; Report gets its input's default
    assert_eq!(entered[2], ["debugged", "Report"]);
    assert!(
        lines
            .iter()
            .any(|j| j["kind"] == "state_entered" && j["name"] == "Report" && j["inputs"] == json!({"count": 0}))
    );
    // run-only runs Check alone (inside the library) and stops
    assert_eq!(entered[3], ["debugged", "Counter", "Counter", "Check"]);
    assert_eq!(result_of(&lines, "wait", 3)["stopped"], json!("finished"));

    let errors: Vec<(&str, &str)> = lines
        .iter()
        .filter(|j| j["type"] == "error")
        .map(|j| (j["command"].as_str().unwrap(), j["message"].as_str().unwrap()))
        .collect();
    assert_eq!(errors.len(), 5, "{errors:?}");
    assert_eq!(errors[0].0, "fly");
    assert!(errors[0].1.contains("unknown command \"fly\""), "{}", errors[0].1);
    assert!(errors[1].0 == "break" && errors[1].1.contains("no state matches \"Nope\""), "{:?}", errors[1]);
    assert!(errors[2].0 == "break" && errors[2].1.contains("no state matches \"Count/Check\""), "{:?}", errors[2]);
    assert!(errors[3].0 == "step" && errors[3].1.contains("takes no argument"), "{:?}", errors[3]);
    assert!(errors[4].0 == "gvm" && errors[4].1.contains("not a JSON value"), "{:?}", errors[4]);
    let gvm = result_of(&lines, "gvm", 1);
    assert_eq!(gvm["global_variables"]["x"], json!([1, 2]));
    assert_eq!(gvm["global_variables"]["reported"], json!(0), "start-from's Report saw the default");
}

#[test]
fn a_step_while_running_freely_is_refused_and_end_of_input_stops_the_machine() {
    let tmp = tempfile::tempdir().unwrap();
    let m = machine(tmp.path());
    // Init waits for a minute; the end of input stops it (the run ends preempted, below).
    let lines: Vec<J> =
        session(&m, &["--json", "--gvm", "init_wait=60"], "wait\nstart\nstep\nnext\nwait 1\npause\nwait 0.3\nstatus\n")
            .iter()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
    let r = replies(&lines);
    let kinds: Vec<(&str, &str)> =
        r.iter().map(|j| (j["command"].as_str().unwrap(), j["type"].as_str().unwrap())).collect();
    assert_eq!(
        kinds,
        [
            ("wait", "error"),
            ("start", "result"),
            ("step", "error"),
            ("next", "error"),
            ("wait", "error"),
            ("pause", "result"),
            ("wait", "error"),
            ("status", "result"),
            ("quit", "result")
        ],
        "{lines:#?}"
    );
    assert!(r[0]["message"].as_str().unwrap().contains("start the machine first"));
    assert!(r[2]["message"].as_str().unwrap().contains("does not hold anywhere (mode STARTED)"), "{}", r[2]);
    // Init runs meanwhile (it waits for a minute) ...
    assert!(r[4]["message"].as_str().unwrap().contains("neither held nor ended within 1 s"), "{}", r[4]);
    // ... so a pause holds nothing until it returns: paused, but holding nowhere
    assert!(r[6]["message"].as_str().unwrap().contains("neither held nor ended within 0.3 s"), "{}", r[6]);
    assert_eq!(r[7]["mode"], json!("PAUSED"));
    assert_eq!(r[7]["holding"], json!([]));
    let active: Vec<&str> = r[7]["active"].as_array().unwrap().iter().map(|a| a["name"].as_str().unwrap()).collect();
    assert_eq!(active, ["debugged", "Init"]);
    let end = lines.iter().find(|j| j["kind"] == "run_finished").expect("the run ended before the session");
    assert_eq!(end["outcome"]["name"], json!("preempted"));
}

#[test]
fn text_mode_prints_readable_lines() {
    let tmp = tempfile::tempdir().unwrap();
    let m = machine(tmp.path());
    let out = session(
        &m,
        &[],
        "break Check\nstart\nwait 20\nstatus\ncontinue\nwait 20\ninputs Check\ncontinue\nwait 20\nnope\nhelp\n",
    );
    let text = out.join("\n");
    let check = out.iter().find(|l| l.starts_with("■ holding before Check [")).unwrap_or_else(|| panic!("{text}"));
    assert!(check.ends_with("] (breakpoint) inputs {n: 1, limit: 2}"), "{check}");
    assert!(out.iter().any(|l| l.starts_with("→ entered Count [") && l.ends_with("] inputs {n: 0}")), "{text}");
    assert!(out.iter().any(|l| l == "← left Check: outcome again outputs {n: 1}"), "{text}");
    assert!(out.iter().any(|l| l == "◆ mode PAUSED"), "{text}");
    // held at the breakpoint before Check's second run: `inputs` shows what it starts with
    let inputs = out.iter().find(|l| l.starts_with("Check [")).unwrap_or_else(|| panic!("{text}"));
    assert!(inputs.ends_with("] (about to start; held at its breakpoint) inputs {n: 2, limit: 2}"), "{inputs}");
    assert!(
        out.iter().any(|l| l.starts_with("holds before Check [") && l.ends_with("(mode PAUSED, breakpoint)")),
        "{text}"
    );
    assert!(out.iter().any(|l| l.starts_with("● run 1 finished on outcome success (0) after 8 states")), "{text}");
    assert!(out.iter().any(|l| l == "error: unknown command \"nope\"; `help` lists the commands"), "{text}");
    assert!(text.contains("wait [SECONDS]"), "help describes wait: {text}");
    // status lists mode, hold, active states and breakpoints
    let at = out.iter().position(|l| l == "mode PAUSED").unwrap_or_else(|| panic!("{text}"));
    assert!(out[at + 1].starts_with("holding before Check ["), "{text}");
    assert!(out.iter().any(|l| l == "breakpoints:"), "{text}");
    assert_eq!(out.last().map(String::as_str), Some("bye"));
}

#[test]
fn back_steps_into_the_library_and_the_state_stepped_back_runs_again_on_the_restored_data() {
    let tmp = tempfile::tempdir().unwrap();
    let m = machine(tmp.path());
    let lines =
        json_session(&m, "run-to Report\nwait 20\nback\nwait 20\nback\nwait 20\nstep\nwait 20\ncontinue\nwait 20\n");
    let stepped: Vec<&str> =
        lines.iter().filter(|j| j["kind"] == "stepped_back").map(|j| j["name"].as_str().unwrap()).collect();
    // the library state's content is re-entered at its end, then its last child, Check, is taken back
    assert_eq!(stepped, ["Counter", "Check"], "{lines:#?}");
    let holds: Vec<String> = lines.iter().filter(|j| j["kind"] == "held").map(|j| name_of(&lines, j)).collect();
    assert_eq!(holds[..3], ["Report", "Counter", "Check"]);
    // Check runs again with the count it had: the scoped data was restored
    let entered = entered_per_wait(&lines);
    assert_eq!(entered[3], ["Check"]);
    let check = lines.iter().rev().find(|j| j["kind"] == "state_entered" && j["name"] == "Check").unwrap();
    assert_eq!(check["inputs"], json!({"n": 2, "limit": 2}));
    assert_eq!(entered[4], ["Report"]);
    assert_eq!(result_of(&lines, "wait", 4)["stopped"], json!("finished"));
}

#[test]
fn any_input_line_gets_an_answer_and_never_ends_the_session() {
    let tmp = tempfile::tempdir().unwrap();
    let m = machine(tmp.path());
    let words = [
        "start",
        "pause",
        "continue",
        "stop",
        "step",
        "next",
        "finish",
        "back",
        "run-to",
        "run-only",
        "start-from",
        "break",
        "delete",
        "disable",
        "enable",
        "status",
        "inputs",
        "gvm",
        "wait",
        "help",
        "Counter",
        "Count",
        "Counter/Check",
        "=",
        "{",
        "[1,",
        "\"",
        "0.01",
        "-1",
        "ÿ",
        "//",
        "/",
        "debugged/Init",
        "x = 3",
    ];
    let mut rng = fastrand::Rng::with_seed(11);
    let mut script = String::new();
    for _ in 0..300 {
        let n = rng.usize(0..4);
        let line: Vec<&str> = (0..n).map(|_| words[rng.usize(..words.len())]).collect();
        // `wait` without a limit could wait for a long-running state; give it one
        let line = line.join(" ").replace("wait", "wait 0.05");
        script.push_str(&line);
        script.push('\n');
    }
    script.push_str("stop\nwait 5\nstatus\n");
    let lines = json_session(&m, &script);
    let answered = replies(&lines).len();
    let commands = script.lines().filter(|l| !l.trim().is_empty()).count();
    assert!(answered >= commands, "every command is answered: {answered} replies to {commands} commands");
    assert_eq!(lines.last().unwrap()["command"], json!("quit"), "the session ends only with the input");
}

/// Every state's script: counts its runs in the global variable `ran_<name>`; its `backward_execute` sets
/// `back_<name>` (one variable per state, so that concurrent branches never write the same one).
const COUNTING: &str = "def execute(self, inputs, outputs, gvm):\n    key = 'ran_' + self.name\n    \
    gvm.set_variable(key, (gvm.get_variable(key) if gvm.variable_exists(key) else 0) + 1)\n    return 0\n\n\
    def backward_execute(self, inputs, outputs, gvm):\n    gvm.set_variable('back_' + self.name, True)\n";

/// The machine `branches`: `First` → the barrier `Both` (branches `Left`: L1 → L2, `Right`: R1 → R2 → R3)
/// → `Last`, every script [`COUNTING`].
fn branches(tmp: &Path) -> PathBuf {
    let mut b = Builder::new(StateType::Hierarchy, "branches");
    let root = b.root();
    let chain = |b: &mut Builder, parent: &StatePath, names: &[&str]| {
        let kids: Vec<StatePath> = names.iter().map(|n| b.state(parent, StateType::Execution, n).unwrap()).collect();
        for k in &kids {
            b.script(k, COUNTING).unwrap();
        }
        b.start(parent, &kids[0]).unwrap();
        for pair in kids.windows(2) {
            b.transition(&pair[0], "success", &pair[1]).unwrap();
        }
        b.exit(kids.last().unwrap(), "success", "success").unwrap();
        kids
    };
    let first = b.state(&root, StateType::Execution, "First").unwrap();
    let both = b.state(&root, StateType::BarrierConcurrency, "Both").unwrap();
    let last = b.state(&root, StateType::Execution, "Last").unwrap();
    for s in [&first, &last] {
        b.script(s, COUNTING).unwrap();
    }
    b.start(&root, &first).unwrap();
    b.transition(&first, "success", &both).unwrap();
    b.transition(&both, "success", &last).unwrap();
    b.exit(&last, "success", "success").unwrap();
    let left = b.state(&both, StateType::Hierarchy, "Left").unwrap();
    chain(&mut b, &left, &["L1", "L2"]);
    let right = b.state(&both, StateType::Hierarchy, "Right").unwrap();
    chain(&mut b, &right, &["R1", "R2", "R3"]);
    let decider = both.child(&rafcon_model::StateId::decider());
    b.script(&decider, "def execute(self, inputs, outputs, gvm):\n    return 0\n").unwrap();
    b.exit(&decider, "success", "success").unwrap();
    let dir = tmp.join("branches");
    rafcon_format::save(&b.finish(), &dir).unwrap();
    std::fs::create_dir_all(tmp.join("libs")).unwrap();
    dir
}

/// The names of the states held before, sorted, per `wait` (none when the run ended).
fn holds_per_wait(lines: &[J]) -> Vec<Vec<String>> {
    lines
        .iter()
        .filter(|j| j["type"] == "result" && j["command"] == "wait")
        .map(|j| {
            let mut names: Vec<String> = j["holding"]
                .as_array()
                .map(|a| a.iter().map(|h| h["name"].as_str().unwrap().to_string()).collect())
                .unwrap_or_default();
            names.sort();
            names
        })
        .collect()
}

/// The live history records as `Call EXECUTE L1`, from the reply to `history` number `nth`.
fn history_of(lines: &[J], nth: usize) -> Vec<String> {
    result_of(lines, "history", nth)["records"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let name = r["names"].as_str().unwrap().rsplit('/').next().unwrap().to_string();
            format!("{} {} {name}", r["kind"].as_str().unwrap(), r["call_type"].as_str().unwrap())
        })
        .collect()
}

#[test]
fn with_concurrent_branches_wait_returns_once_every_branch_holds_and_next_and_finish_step_every_branch() {
    let tmp = tempfile::tempdir().unwrap();
    let m = branches(tmp.path());
    let lines = json_session(
        &m,
        "run-to Both\nwait 20\nstep\nwait 20\nnext\nwait 20\nfinish\nwait 20\ncontinue\nwait 20\ngvm\n",
    );
    assert_eq!(
        holds_per_wait(&lines),
        [
            vec!["Both"],
            // entering the barrier is the step: both branches hold before their first state
            vec!["L1", "R1"],
            // step over: each branch ran its next state and holds again
            vec!["L2", "R2"],
            // step out of the branches: the root holds after the barrier
            vec!["Last"],
            vec![],
        ]
    );
    let modes: Vec<&str> =
        replies(&lines).iter().filter(|j| j["command"] == "wait").map(|j| j["mode"].as_str().unwrap()).collect();
    assert_eq!(modes, ["RUN_TO_SELECTED_STATE", "FORWARD_INTO", "FORWARD_OVER", "FORWARD_OUT", "FINISHED"]);
    let gvm = &result_of(&lines, "gvm", 0)["global_variables"];
    for name in ["First", "L1", "L2", "R1", "R2", "R3", "Last"] {
        assert_eq!(gvm[format!("ran_{name}")], json!(1), "{name} ran once: {gvm}");
    }
}

#[test]
fn stepping_back_into_a_barrier_takes_back_one_state_per_branch_and_every_branch_holds() {
    let tmp = tempfile::tempdir().unwrap();
    let m = branches(tmp.path());
    let lines = json_session(&m, "run-to Last\nwait 20\nback\nwait 20\nback\nwait 20\nhistory\ngvm\nback\nwait 20\n");
    assert_eq!(
        holds_per_wait(&lines),
        [
            vec!["Last"],
            // the barrier is re-entered: each branch holds at its end
            vec!["Left", "Right"],
            // one state taken back in each branch
            vec!["L2", "R3"],
            // Left took back its first state and left; Right holds before R2
            vec!["R2"],
        ]
    );
    let gvm = &result_of(&lines, "gvm", 0)["global_variables"];
    assert_eq!((gvm["back_L2"].clone(), gvm["back_R3"].clone()), (json!(true), json!(true)), "{gvm}");
    assert_eq!(gvm.get("back_L1"), None, "{gvm}");
    // the history leaves out what was taken back
    let history = history_of(&lines, 0);
    assert!(history.contains(&"Return EXECUTE L1".to_string()), "{history:?}");
    assert!(!history.iter().any(|r| r.ends_with(" L2") || r.ends_with(" R3")), "{history:?}");
    assert!(!history.contains(&"Return CONTAINER Both".to_string()), "{history:?}");
}

#[test]
fn a_stop_at_a_breakpoint_never_starts_the_held_state() {
    let tmp = tempfile::tempdir().unwrap();
    let m = machine(tmp.path());
    let lines = json_session(&m, "break Report\nstart\nwait 20\nstop\nwait 20\ngvm\nhistory\n");
    let end = result_of(&lines, "wait", 1);
    assert_eq!((end["stopped"].clone(), end["outcome"]["name"].clone()), (json!("finished"), json!("preempted")));
    // Report's script never ran, it was never entered nor counted (8 states run to the end)
    assert_eq!(result_of(&lines, "gvm", 0)["global_variables"].get("reported"), None);
    assert!(!lines.iter().any(|j| j["kind"] == "state_entered" && j["name"] == "Report"));
    assert_eq!(end["states_executed"], json!(7));
    let history = history_of(&lines, 0);
    assert!(!history.iter().any(|r| r.ends_with(" Report")), "{history:?}");
    assert_eq!(history.last().map(String::as_str), Some("Return CONTAINER debugged"));
}

#[test]
fn start_from_history_holds_before_the_recorded_state_with_the_data_it_had() {
    let tmp = tempfile::tempdir().unwrap();
    let m = machine(tmp.path());
    let file = tmp.path().join("first.sqlite");
    let libs = format!("fixtures={}", tmp.path().join("libs").display());
    let run = Command::new(env!("CARGO_BIN_EXE_rafcon"))
        .args(["run", &m.to_string_lossy(), "--library-path", &libs, "--history", &file.to_string_lossy()])
        .env_remove("RAFCON_LIBRARY_PATH")
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stderr));
    let listed = Command::new(env!("CARGO_BIN_EXE_rafcon")).arg("history").arg(&file).arg("--json").output().unwrap();
    let records: Vec<J> =
        String::from_utf8_lossy(&listed.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let call = records
        .iter()
        .find(|r| r["item_type"] == "CallItem" && r["call_type"] == "EXECUTE" && r["state_name"] == "Report")
        .unwrap();
    let item = call["history_item_id"].as_u64().unwrap();
    let script = format!(
        "start-from-history {0}:{item}\nwait 20\nstatus\ninputs Report\ncontinue\nwait 20\ngvm reported\n\
         start-from-history {0}:99999\n",
        file.display()
    );
    let lines = json_session(&m, &script);
    let held = result_of(&lines, "wait", 0);
    assert_eq!((held["name"].clone(), held["mode"].clone()), (json!("Report"), json!("RUN_TO_SELECTED_STATE")));
    // Report gets the count the library state gave it in the first run; nothing before it runs again
    assert_eq!(entered_per_wait(&lines), [vec!["debugged"], vec!["Report"]]);
    let report = lines.iter().find(|j| j["kind"] == "state_entered" && j["name"] == "Report").unwrap();
    assert_eq!(report["inputs"], json!({"count": 2}));
    assert_eq!(result_of(&lines, "gvm", 0)["value"], json!(2));
    let bad = lines.iter().rfind(|j| j["type"] == "error").unwrap();
    assert_eq!(bad["command"], json!("start-from-history"));
    assert!(bad["message"].as_str().unwrap().contains("99999"), "{bad}");
}
