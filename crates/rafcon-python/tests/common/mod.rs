//! Helpers of the script tests: engines with the real Python host, runs, outputs and log lines.
#![allow(clippy::unwrap_used, dead_code)]

use rafcon_engine::{Engine, EngineConfig, EventKind, GlobalVariableManager, LogLevel, RunResult, StartOptions};
use rafcon_model::Value;
use rafcon_python::PythonHost;
use std::sync::Arc;
use std::time::Duration;

pub fn engine_with(sm: rafcon_model::StateMachine, config: EngineConfig) -> Engine {
    let host = PythonHost::shared().expect("the embedded Python starts");
    Engine::new(sm, host, Arc::new(GlobalVariableManager::new()), config)
}

pub fn run(sm: rafcon_model::StateMachine) -> (RunResult, Engine) {
    let e = engine_with(sm, EngineConfig::default());
    e.start(StartOptions::default()).unwrap();
    let r = e.join(Some(Duration::from_secs(30))).expect("the run finishes");
    (r, e)
}

pub fn output(r: &RunResult, name: &str) -> Value {
    r.outputs.iter().find(|(n, _)| n == name).map(|(_, v)| v.clone()).unwrap_or_else(|| panic!("no output {name}"))
}

/// A value as plain data (Python objects made of plain data included).
pub fn plain(v: &Value) -> Value {
    match v {
        Value::Opaque(o) => o.0.to_value().unwrap_or_else(|| Value::Str(o.0.repr())),
        v => v.clone(),
    }
}

/// A global variable as plain data.
pub fn global(e: &Engine, key: &str) -> Value {
    plain(&e.gvm().get(key).unwrap_or_else(|| panic!("no global variable {key}")))
}

/// (level, logger, state path, message) of every log line of the engine's runs.
pub fn logs(e: &Engine) -> Vec<(LogLevel, String, Option<String>, String)> {
    e.subscribe(0)
        .drain()
        .unwrap()
        .iter()
        .filter_map(|ev| match &ev.kind {
            EventKind::Log { level, logger, path, message } => {
                Some((*level, logger.clone(), path.as_ref().map(|p| p.to_string()), message.clone()))
            }
            _ => None,
        })
        .collect()
}

/// A script whose body is `body` (lines indented by the caller's four spaces).
pub fn script(body: &str) -> String {
    let mut s = String::from("def execute(self, inputs, outputs, gvm):\n");
    for l in body.lines() {
        s.push_str("    ");
        s.push_str(l);
        s.push('\n');
    }
    s
}

pub fn list(items: Vec<Value>) -> Value {
    Value::List(items)
}

pub fn s(text: &str) -> Value {
    Value::str(text)
}
