//! Wiring for the commands that run machines: the Python script host, the engine, log lines on stderr,
//! and values as JSON.

use crate::machine_args::{LibraryArgs, Runnable};
use rafcon_engine::{Engine, EngineConfig, Event, EventBus, EventKind, LibraryResolver, LogLevel, PacedId};
use rafcon_format::Config;
use rafcon_model::{Key, StateMachine, StatePath, Value};
use serde_json::{Value as J, json};
use std::collections::HashMap;
use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

/// The options of the commands that run a machine (`run`, `debug`).
#[derive(clap::Args)]
pub struct RunArgs {
    /// The state machine folder.
    pub dir: PathBuf,
    #[command(flatten)]
    pub libs: LibraryArgs,
    /// A value for an input of the root state, as JSON (repeatable), e.g. --input limit=5.
    #[arg(long = "input", value_name = "NAME=JSON", value_parser = parse_assignment)]
    pub inputs: Vec<(String, Value)>,
    /// A global variable set before the machine runs, as JSON (repeatable).
    #[arg(long = "gvm", value_name = "NAME=JSON", value_parser = parse_assignment)]
    pub gvm: Vec<(String, Value)>,
    /// Lowest level of log lines printed on stderr: verbose, debug, info, warning, error.
    #[arg(long, default_value = "info", value_parser = parse_level)]
    pub log_level: LogLevel,
    /// Seconds a preempted script may keep running before it is interrupted.
    #[arg(long, default_value = "2", value_name = "SECONDS", value_parser = parse_seconds)]
    pub preemption_grace: Duration,
}

impl RunArgs {
    /// The engine `rafcon run` and `rafcon debug` run `machine` with: [`python_engine`], library states that
    /// scripts make resolved from the machine's `loader`, the `--gvm` values set.
    pub fn engine(
        &self,
        machine: StateMachine,
        folders: HashMap<StatePath, PathBuf>,
        config: EngineConfig,
        loader: rafcon_format::Loader,
    ) -> Result<Arc<Engine>, String> {
        let engine = python_engine(machine, folders, config)?;
        engine.set_library_resolver(library_resolver(loader));
        for (name, v) in &self.gvm {
            engine.gvm().set(name, v.clone());
        }
        Ok(Arc::new(engine))
    }

    /// Loads the machine to run it, diagnostics on stderr (warnings from `--log-level warning` down).
    pub fn load(&self, command: &str) -> Result<Runnable, String> {
        self.libs.load_runnable(&self.dir, self.log_level <= LogLevel::WARNING, command)
    }

    /// The engine's settings: these options and what RAFCON's config decides.
    pub fn engine_config(&self, rafcon: &Config) -> EngineConfig {
        EngineConfig { escalation_grace: self.preemption_grace, log_level: self.log_level, ..engine_config(rafcon) }
    }
}

/// The engine settings RAFCON's config decides: the in-memory history and script recompilation.
pub fn engine_config(rafcon: &Config) -> EngineConfig {
    EngineConfig {
        in_memory_history: rafcon.in_memory_execution_history_enable,
        recompile_scripts: rafcon.script_recompilation_on_state_execution,
        ..EngineConfig::default()
    }
}

pub(crate) fn parse_assignment(s: &str) -> Result<(String, Value), String> {
    let (name, text) = s.split_once('=').ok_or_else(|| format!("expected NAME=JSON, got {s:?}"))?;
    if name.is_empty() {
        return Err(format!("expected NAME=JSON, got {s:?}"));
    }
    // A value that is not JSON is refused rather than guessed at (`True`, `5x`, `fast` would all have
    // become strings): the message shows how to quote a string for the shell.
    let json: J = serde_json::from_str(text).map_err(|_| {
        let quoted = serde_json::to_string(text).unwrap_or_default();
        format!(
            "{name}={text}: {text:?} is not JSON; a string needs JSON's double quotes inside the shell's quotes: '{name}={quoted}' (numbers: 5, 0.5; booleans: true, false; none: null; lists: [1, 2])"
        )
    })?;
    let value = serde_json::from_value::<Value>(json).map_err(|e| e.to_string())?;
    Ok((name.to_string(), value))
}

/// A duration in seconds (`0.5`, `2`), at most a day.
pub(crate) fn parse_seconds(s: &str) -> Result<Duration, String> {
    let secs: f64 = s.trim().parse().map_err(|_| format!("{s:?} is not a number of seconds"))?;
    if !(0.0..=86_400.0).contains(&secs) {
        return Err(format!("{s} s is not between 0 and 86400 seconds"));
    }
    Ok(Duration::from_secs_f64(secs))
}

pub(crate) fn parse_level(s: &str) -> Result<LogLevel, String> {
    LogLevel::parse(s).ok_or_else(|| format!("unknown log level {s:?}"))
}

/// The process's Python script host; a virtual environment that cannot be used is said on stderr.
pub fn python_host() -> Result<Arc<rafcon_python::PythonHost>, String> {
    if let Some(w) = &rafcon_python::environment().warning {
        static SAID: std::sync::Once = std::sync::Once::new();
        SAID.call_once(|| eprintln!("rafcon: warning: {w}"));
    }
    rafcon_python::PythonHost::shared().map_err(|e| e.to_string())
}

/// An engine for `machine` with the Python host and the process's global variables.
pub fn python_engine(
    machine: StateMachine,
    folders: HashMap<StatePath, PathBuf>,
    config: EngineConfig,
) -> Result<Engine, String> {
    let host = python_host()?;
    host.set_log_level(config.log_level);
    let engine = Engine::new(machine, host, rafcon_python::shared_gvm(), config);
    engine.set_state_folders(folders);
    engine.prepare_scripts();
    Ok(engine)
}

/// Where library states that scripts make (`self.parent.add_state(LibraryState(...))`) come from: the
/// library roots the machine was loaded with.
fn library_resolver(loader: rafcon_format::Loader) -> LibraryResolver {
    let loader = Arc::new(loader);
    Arc::new(move |library_path: &str, library_name: &str| {
        loader.library_content(library_path, library_name).map_err(|e| e.to_string().into())
    })
}

/// A value as JSON, the way Python's `json.dumps(value, default=repr)` would write it (what `rafcon run
/// --json` and `rafcon history` print, as a script of RAFCON's would; the protocol and `rafcon debug --json`
/// write values as `rafcon_server::protocol::value_json`): tuples as arrays,
/// int keys as strings; what JSON cannot hold (sets, objects, NaN) as its Python `repr`.
pub fn python_json(v: &Value) -> J {
    match v {
        Value::None => J::Null,
        Value::Bool(b) => json!(b),
        Value::Int(i) => json!(i),
        Value::Float(f) if f.is_finite() => json!(f),
        Value::Str(s) => json!(s),
        Value::List(items) | Value::Tuple(items) => J::Array(items.iter().map(python_json).collect()),
        Value::Numbers(n) => J::Array(n.iter().map(|v| python_json(&v)).collect()),
        Value::Dict(d) => J::Object(
            d.iter()
                .map(|(k, v)| {
                    let key = match k {
                        Key::Int(i) => i.to_string(),
                        Key::Str(s) => s.clone(),
                    };
                    (key, python_json(v))
                })
                .collect(),
        ),
        Value::Opaque(o) => match o.0.to_value() {
            Some(plain) => python_json(&plain),
            None => json!(o.0.repr()),
        },
        other => json!(other.repr()),
    }
}

/// `<YYYY-mm-dd HH:MM:SS>` in UTC.
pub fn timestamp(t: f64) -> String {
    rafcon_format::utc_time(t as i64)
}

/// Prints log events at or above `level` to stderr in RAFCON's format, on its own thread, until finished.
/// It is a paced reader that picks the lines it prints (a script whose output it cannot keep up with waits
/// for it, see `ScriptContext::output_backlog`), so no line is lost, while the engine's other events (three
/// per state) wake nothing; it counts the states entered as they are published.
pub struct LogPrinter {
    events: Arc<EventBus>,
    reader: Option<PacedId>,
    states: Arc<AtomicU64>,
    thread: Option<JoinHandle<()>>,
}

fn print_event(ev: &Event, out: &mut impl Write) {
    if let EventKind::Log { level, logger, message, .. } = &ev.kind {
        let _ = writeln!(out, "{}: {:>8} - {logger}:  {message}", timestamp(ev.time), level.name());
    }
}

impl LogPrinter {
    pub fn start(engine: &Engine, level: LogLevel) -> LogPrinter {
        let states = Arc::new(AtomicU64::new(0));
        let n = states.clone();
        let events = engine.events().clone();
        let lines = events.subscribe_picked(move |ev| match &ev.kind {
            EventKind::StateEntered { .. } => {
                n.fetch_add(1, Ordering::Relaxed);
                false
            }
            EventKind::Log { level: l, .. } => *l >= level,
            _ => false,
        });
        let reader = lines.id();
        let thread = std::thread::Builder::new()
            .name("rafcon-log".into())
            .spawn(move || {
                // An observer, like the server's threads: on a busy machine the lines wait, not the engine.
                rafcon_server::priority::lower_this_thread();
                // Buffered, flushed whenever no line waits: a flood is written in large pieces.
                let mut out = std::io::BufWriter::with_capacity(64 * 1024, std::io::stderr());
                loop {
                    let ev = match lines.try_recv() {
                        Ok(ev) => ev,
                        Err(_) => {
                            let _ = out.flush();
                            // Ends once `finish` has unsubscribed and every line before is printed.
                            match lines.recv() {
                                Ok(ev) => ev,
                                Err(_) => break,
                            }
                        }
                    };
                    print_event(&ev, &mut out);
                }
                let _ = out.flush();
            })
            .ok();
        if thread.is_none() {
            events.unsubscribe_paced(reader);
        }
        LogPrinter { events, reader: Some(reader), states, thread }
    }

    /// How many states were entered so far (for a result printed before the run ended).
    pub fn states_entered(&self) -> Arc<AtomicU64> {
        self.states.clone()
    }

    /// Prints what is left and ends the thread.
    pub fn finish(mut self) {
        if let Some(reader) = self.reader.take() {
            self.events.unsubscribe_paced(reader);
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rafcon_model::Dict;

    #[test]
    fn values_render_as_python_json_dumps_with_repr_fallback() {
        let d =
            Dict::from_entries(vec![(Key::Int(1), Value::Tuple(vec![Value::Int(2)])), (Key::from("a"), Value::None)]);
        assert_eq!(python_json(&Value::Dict(d)), json!({"1": [2], "a": null}));
        assert_eq!(python_json(&Value::Float(f64::NAN)), json!("nan"));
        assert_eq!(python_json(&Value::Set(vec![Value::Int(1)])), json!("{1}"));
    }
}
