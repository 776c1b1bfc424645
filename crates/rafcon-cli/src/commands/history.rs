//! `rafcon history FILE`: lists the records of an execution history file, readably or as JSON lines; and
//! the history options of `rafcon run` (where the file goes, whether there is one, start points).

use crate::execution::{timestamp, value_json};
use rafcon_engine::Replay;
use rafcon_format::Config;
use rafcon_history::{HistoryFile, HistoryPoint, HistoryRecord, HistoryWriter, ItemType, log_file_name};
use rafcon_model::{StateLookup, StatePath, Value};
use serde_json::{Value as J, json};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Exit code for a file that cannot be read as a history.
pub const EXIT_UNREADABLE: u8 = 2;

#[derive(clap::Args)]
pub struct Args {
    /// The history file (`rafcon run` prints where it wrote it).
    pub file: PathBuf,
    /// Only the records of this state and of the states inside it: a path of state ids (ROOT/A, A) or
    /// of state names (root/Child A, Child A), or a mix, as every command takes state paths.
    #[arg(long, value_name = "STATE_PATH")]
    pub state: Option<String>,
    /// One JSON object per record (RAFCON's record keys) instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> u8 {
    let file = match HistoryFile::open(&args.file) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("rafcon history: {e}");
            return EXIT_UNREADABLE;
        }
    };
    let records: Vec<&HistoryRecord> = match &args.state {
        Some(s) => {
            let lookup =
                StateLookup::from_paths(file.records().iter().map(|r| (r.path.clone(), r.path_by_name.clone())));
            match lookup.resolve(s) {
                Ok(path) => file.records_under(&path.to_string()).collect(),
                Err(e) => {
                    eprintln!("rafcon history: {}: --state: {e}", args.file.display());
                    return EXIT_UNREADABLE;
                }
            }
        }
        None => file.records().iter().collect(),
    };
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let mut run = 0;
    for r in &records {
        if args.json {
            if let Err(e) = writeln!(out, "{}", record_json(r)) {
                crate::output::closed_stdout(&e);
            }
            continue;
        }
        if r.run != run {
            run = r.run;
            if let Some(info) = file.runs().iter().find(|i| i.run == run) {
                let header = writeln!(
                    out,
                    "run {run}: {} (root {:?}), started {} UTC, rafcon-rs {}",
                    info.machine_path,
                    info.root_name,
                    timestamp(info.start_time),
                    info.rafcon_version
                );
                if let Err(e) = header {
                    crate::output::closed_stdout(&e);
                }
            }
        }
        if let Err(e) = writeln!(out, "{}", record_line(r, file.runs().len() > 1)) {
            crate::output::closed_stdout(&e);
        }
    }
    if let Err(e) = out.flush() {
        crate::output::closed_stdout(&e);
    }
    if let (Some(s), true) = (&args.state, records.is_empty()) {
        eprintln!("rafcon history: {} has no records of state {s:?}", args.file.display());
    }
    0
}

fn named(data: &[(String, Value)]) -> String {
    data.iter().map(|(n, v)| format!("{n}={}", v.repr())).collect::<Vec<_>>().join(", ")
}

/// `  12  Return EXECUTE    ROOT/A  "root/Child A"  → success (0)  outputs: x=1  scoped: x=1`
fn record_line(r: &HistoryRecord, with_run: bool) -> String {
    let id = if with_run { format!("{}.{}", r.run, r.id) } else { r.id.to_string() };
    let mut line = format!("{id:>6}  {:<16}", r.kind_name());
    if r.item_type != ItemType::StateMachineStart {
        line.push_str(&format!("  {}  {:?}", r.path, r.path_by_name));
    }
    if let Some((oid, name)) = &r.outcome {
        line.push_str(&format!("  → {name} ({oid})"));
    }
    if !r.data.is_empty() {
        let what = if r.item_type == ItemType::Return { "outputs" } else { "inputs" };
        line.push_str(&format!("  {what}: {}", named(&r.data)));
    }
    if !r.changes.is_empty() {
        let scoped: Vec<String> = r.named_changes().iter().map(|(n, v)| format!("{n}={}", v.repr())).collect();
        line.push_str(&format!("  scoped: {}", scoped.join(", ")));
    }
    line
}

/// A record as JSON, with the keys of RAFCON's shelve records (spec 5.13) plus `run`, `scope` and the
/// scoped data it changed.
fn record_json(r: &HistoryRecord) -> J {
    let data: serde_json::Map<String, J> = r.data.iter().map(|(n, v)| (n.clone(), value_json(v))).collect();
    let scoped: serde_json::Map<String, J> = r.named_changes().into_iter().map(|(n, v)| (n, value_json(v))).collect();
    let mut j = json!({
        "run": r.run,
        "history_item_id": r.id,
        "prev_history_item_id": r.prev,
        "item_type": r.item_type.name(),
        "call_type": r.call_type.name(),
        "path": r.path.to_string(),
        "path_by_name": r.path_by_name,
        "state_name": r.state_name,
        "state_type": r.state_type,
        "run_id": r.activation,
        "timestamp": r.timestamp,
        "input_output_data": data,
        "scope": r.scope,
        "scoped_data_changes": scoped,
    });
    if r.item_type == ItemType::Return {
        let (id, name) = r.outcome.clone().unwrap_or((-1, "None".into()));
        j["outcome_id"] = json!(id);
        j["outcome_name"] = json!(name);
    }
    j
}

/// The history options of `rafcon run`.
#[derive(clap::Args, Debug, Clone)]
pub struct RunHistoryArgs {
    /// Write the execution history to this file (default: a new file in the config's EXECUTION_LOG_PATH,
    /// else in <temp>/rafcon-<user>/execution_logs).
    #[arg(long, value_name = "FILE", conflicts_with = "no_history")]
    pub history: Option<PathBuf>,
    /// Do not write an execution history (also off when the config sets
    /// FILE_SYSTEM_EXECUTION_HISTORY_ENABLE: False).
    #[arg(long)]
    pub no_history: bool,
    /// Start at a recorded state with the data it had then (RAFCON's "start from here"): FILE:ITEM, ITEM
    /// a Call EXECUTE record's id (RUN.ITEM in a file with several runs), as `rafcon history` lists them.
    #[arg(long, value_name = "FILE:ITEM", conflicts_with = "start_from")]
    pub start_from_history: Option<String>,
}

/// The state of history point `FILE:ITEM` (ITEM a Call EXECUTE record's id, `RUN.ITEM` in a file with several
/// runs) and the scoped data to start it with (spec 5.10.2); RAFCON's "start from here" holds before it.
pub fn history_point(arg: &str) -> Result<(StatePath, Replay), String> {
    let parsed = arg.rsplit_once(':').and_then(|(f, item)| Some((PathBuf::from(f), HistoryPoint::parse(item)?)));
    let Some((file, point)) = parsed else {
        return Err(format!("{arg:?}: expected FILE:ITEM (ITEM a record id)"));
    };
    HistoryFile::open(&file).and_then(|h| h.replay_point(point)).map_err(|e| format!("{arg:?}: {e}"))
}

/// RAFCON's `getpass.getuser()`: the first of these variables that is set, else the name of the process's
/// user in the password database, else its uid (a container user may have neither).
fn user_name() -> String {
    ["LOGNAME", "USER", "LNAME", "USERNAME"]
        .iter()
        .find_map(|v| std::env::var(v).ok().filter(|s| !s.is_empty()))
        .or_else(password_name)
        .unwrap_or_else(|| format!("uid{}", current_uid()))
}

fn current_uid() -> libc::uid_t {
    // SAFETY: getuid has no preconditions and cannot fail.
    unsafe { libc::getuid() }
}

/// The login name of the process's user (`getpwuid_r`).
fn password_name() -> Option<String> {
    let mut buf = vec![0 as libc::c_char; 4096];
    let mut pwd = std::mem::MaybeUninit::<libc::passwd>::uninit();
    let mut result: *mut libc::passwd = std::ptr::null_mut();
    // SAFETY: every pointer is valid for the call and `buf` outlives the read of `pw_name` below.
    let rc = unsafe { libc::getpwuid_r(current_uid(), pwd.as_mut_ptr(), buf.as_mut_ptr(), buf.len(), &mut result) };
    if rc != 0 || result.is_null() {
        return None;
    }
    // SAFETY: on success `result` points to `pwd`, whose `pw_name` is a NUL-terminated string in `buf`.
    let name = unsafe { std::ffi::CStr::from_ptr((*result).pw_name) };
    Some(name.to_string_lossy().into_owned()).filter(|n| !n.is_empty())
}

/// `<system temp>/rafcon-<user>`: RAFCON's `%RAFCON_TEMP_PATH_BASE` without its per-process folder, so
/// that the logs of all runs are found in one place.
fn temp_base() -> PathBuf {
    std::env::temp_dir().join(format!("rafcon-{}", user_name()))
}

/// The folder new history files go to.
fn log_dir(config: &Config) -> PathBuf {
    match &config.execution_log_path {
        Some(p) => PathBuf::from(p.replace("%RAFCON_TEMP_PATH_BASE", &temp_base().to_string_lossy())),
        None => temp_base().join("execution_logs"),
    }
}

impl RunHistoryArgs {
    /// The writer for this run, if there is to be a history.
    pub fn writer(&self, config: &Config, machine: &Path, root_name: &str) -> Result<Option<HistoryWriter>, String> {
        let file = match &self.history {
            Some(f) => f.clone(),
            None if self.no_history || config.file_system_execution_history_enable == Some(false) => return Ok(None),
            None => log_dir(config).join(log_file_name(root_name, std::time::SystemTime::now())),
        };
        let w = HistoryWriter::create(&file, &machine.to_string_lossy(), root_name).map_err(|e| e.to_string())?;
        Ok(Some(w))
    }

    /// The writer of `rafcon run`, announced on stderr. A file named with `--history` that cannot be
    /// written is an error; the default location failing only costs the history (with a warning).
    pub fn writer_for_run(
        &self,
        config: &Config,
        machine: &Path,
        root_name: &str,
    ) -> Result<Option<HistoryWriter>, String> {
        match self.writer(config, machine, root_name) {
            Ok(Some(w)) => {
                eprintln!("rafcon run: execution history: {}", w.file().display());
                Ok(Some(w))
            }
            Ok(None) => Ok(None),
            Err(e) if self.history.is_some() => Err(e),
            Err(e) => {
                eprintln!("rafcon run: warning: running without an execution history: {e}");
                Ok(None)
            }
        }
    }

    /// The state and data of `--start-from-history FILE:ITEM`: the run goes on to the end from there.
    pub fn replay(&self) -> Result<Option<(StatePath, Replay)>, String> {
        let Some(arg) = &self.start_from_history else { return Ok(None) };
        let (path, replay) = history_point(arg).map_err(|e| format!("--start-from-history {e}"))?;
        Ok(Some((path, Replay { hold: false, ..replay })))
    }
}
