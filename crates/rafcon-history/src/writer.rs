//! Writing a history file: the engine's consumer queues records, a writer thread inserts them in
//! transactions that end whenever the queue is empty (or after a few hundred records), so the file is
//! committed up to the last record that was handed over before a pause.

use crate::record::{Encoder, encode_changes, encode_data};
use crate::schema::{CREATE, FORMAT, INSERT_RECORD, VERSION};
use crate::{HistoryError, HistoryRecord};
use rafcon_engine::{Record, RecordConsumer, RunId};
use rusqlite::{Connection, OptionalExtension, params};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, TryRecvError, channel};
use std::thread::JoinHandle;
use std::time::{SystemTime, UNIX_EPOCH};

/// Records per transaction at most: long enough to make fast runs cheap, short enough that a crash in a
/// burst loses little.
const BATCH: usize = 512;

/// What the writer did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WriterStats {
    pub records: u64,
    pub transactions: u64,
}

enum Msg {
    Record(RunId, Box<Record>),
    Finish,
}

/// Writes the records of one process's runs into one file.
pub struct HistoryWriter {
    file: PathBuf,
    tx: Sender<Msg>,
    thread: Option<JoinHandle<Result<WriterStats, HistoryError>>>,
}

/// RAFCON's file name for a history started at `time`:
/// `<YYYY-MM-DD_HH-MM-SS.ffffff>_rafcon_execution_log_<root name>.sqlite`, spaces (and path separators) of
/// the root name replaced by `-`. The time is UTC (RAFCON uses local time; see docs/compatibility.md).
pub fn log_file_name(root_name: &str, time: SystemTime) -> String {
    let d = time.duration_since(UNIX_EPOCH).unwrap_or_default();
    let secs = d.as_secs() as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + (month <= 2) as i64;
    let name: String =
        root_name.chars().map(|c| if c == ' ' || c == '/' || c == '\\' || c == '\0' { '-' } else { c }).collect();
    format!(
        "{year:04}-{month:02}-{day:02}_{:02}-{:02}-{:02}.{:06}_rafcon_execution_log_{name}.sqlite",
        rem / 3600,
        rem / 60 % 60,
        rem % 60,
        d.subsec_micros()
    )
}

fn sql_err(file: &Path) -> impl Fn(rusqlite::Error) -> HistoryError + '_ {
    move |e| HistoryError::Create { file: file.to_path_buf(), reason: e.to_string() }
}

/// Opens (or creates) `file` for appending: WAL mode, our tables; refuses a file that is something else.
fn open_for_append(file: &Path) -> Result<(Connection, u64), HistoryError> {
    if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| HistoryError::Create {
            file: file.to_path_buf(),
            reason: format!("cannot create folder {}: {e}", dir.display()),
        })?;
    }
    let conn = Connection::open(file).map_err(sql_err(file))?;
    let not_ours = |reason: String| HistoryError::NotAHistory { file: file.to_path_buf(), reason };
    // The first statement reads the header: a file that is not SQLite fails here, unchanged.
    let tables: Vec<String> = conn
        .prepare("SELECT name FROM sqlite_master WHERE type = 'table'")
        .and_then(|mut s| s.query_map([], |r| r.get(0))?.collect())
        .map_err(|e| not_ours(e.to_string()))?;
    if !tables.is_empty() {
        let format: Option<String> = if tables.iter().any(|t| t == "meta") {
            conn.query_row("SELECT value FROM meta WHERE key = 'format'", [], |r| r.get(0))
                .optional()
                .map_err(|e| not_ours(e.to_string()))?
        } else {
            None
        };
        if format.as_deref() != Some(FORMAT) {
            return Err(not_ours("it is an SQLite database of something else; it is left alone".into()));
        }
    }
    let mode: String = conn.query_row("PRAGMA journal_mode = WAL", [], |r| r.get(0)).map_err(sql_err(file))?;
    if !mode.eq_ignore_ascii_case("wal") {
        return Err(HistoryError::Create { file: file.to_path_buf(), reason: format!("WAL mode refused ({mode})") });
    }
    // In WAL mode a committed transaction survives a crash of the process with `NORMAL`; only a crash of
    // the operating system may lose the last ones.
    conn.execute_batch("PRAGMA synchronous = NORMAL;").map_err(sql_err(file))?;
    conn.execute_batch(CREATE).map_err(sql_err(file))?;
    conn.execute("INSERT OR IGNORE INTO meta (key, value) VALUES ('format', ?1)", [FORMAT]).map_err(sql_err(file))?;
    conn.execute("INSERT OR IGNORE INTO meta (key, value) VALUES ('version', ?1)", [VERSION.to_string()])
        .map_err(sql_err(file))?;
    let last: Option<i64> = conn.query_row("SELECT MAX(run) FROM runs", [], |r| r.get(0)).map_err(sql_err(file))?;
    Ok((conn, last.unwrap_or(0).max(0) as u64 + 1))
}

impl HistoryWriter {
    /// Opens `file` (creating it and its folder if needed; an existing history gets further runs appended)
    /// and starts the writer thread. `machine_path` and `root_name` describe the runs it will hold.
    pub fn create(file: &Path, machine_path: &str, root_name: &str) -> Result<HistoryWriter, HistoryError> {
        let (conn, next_run) = open_for_append(file)?;
        let (tx, rx) = channel();
        let w = Worker {
            file: file.to_path_buf(),
            conn,
            machine_path: machine_path.to_string(),
            root_name: root_name.to_string(),
            next_run,
            runs: HashMap::new(),
            encoder: Encoder::default(),
            stats: WriterStats::default(),
        };
        let thread = std::thread::Builder::new()
            .name("rafcon-history".into())
            .spawn(move || w.run(rx))
            .map_err(|e| HistoryError::Create { file: file.to_path_buf(), reason: format!("no writer thread: {e}") })?;
        Ok(HistoryWriter { file: file.to_path_buf(), tx, thread: Some(thread) })
    }

    pub fn file(&self) -> &Path {
        &self.file
    }

    /// The engine's record consumer (`EngineConfig::record_consumer`): it only queues the record.
    pub fn consumer(&self) -> RecordConsumer {
        let tx = self.tx.clone();
        RecordConsumer(Arc::new(move |run, record| {
            // After `finish` the writer is gone; records of a run that outlives it are dropped.
            let _ = tx.send(Msg::Record(run, Box::new(record.clone())));
        }))
    }

    /// Writes what is queued, commits and ends the writer thread.
    pub fn finish(mut self) -> Result<WriterStats, HistoryError> {
        self.finish_inner()
    }

    fn finish_inner(&mut self) -> Result<WriterStats, HistoryError> {
        let _ = self.tx.send(Msg::Finish);
        match self.thread.take() {
            Some(t) => t.join().unwrap_or_else(|_| {
                Err(HistoryError::Write { file: self.file.clone(), reason: "the writer thread failed".into() })
            }),
            None => Ok(WriterStats::default()),
        }
    }
}

impl Drop for HistoryWriter {
    fn drop(&mut self) {
        let _ = self.finish_inner();
    }
}

struct Worker {
    file: PathBuf,
    conn: Connection,
    machine_path: String,
    root_name: String,
    next_run: u64,
    /// Engine run → run number in the file.
    runs: HashMap<u64, u64>,
    encoder: Encoder,
    stats: WriterStats,
}

impl Worker {
    fn run(mut self, rx: Receiver<Msg>) -> Result<WriterStats, HistoryError> {
        let mut failed: Option<HistoryError> = None;
        let mut done = false;
        while !done {
            let Ok(first) = rx.recv() else { break };
            let mut batch = vec![first];
            while batch.len() < BATCH {
                match rx.try_recv() {
                    Ok(m) => batch.push(m),
                    Err(TryRecvError::Empty) => break,
                    Err(TryRecvError::Disconnected) => {
                        done = true;
                        break;
                    }
                }
            }
            let mut records = Vec::with_capacity(batch.len());
            for m in batch {
                match m {
                    Msg::Record(run, r) => records.push((run, r)),
                    Msg::Finish => done = true,
                }
            }
            // After a failure (disk full, file removed) the queue is still drained so that it does not grow.
            if failed.is_none()
                && !records.is_empty()
                && let Err(e) = self.write(&records)
            {
                failed = Some(HistoryError::Write { file: self.file.clone(), reason: e.to_string() });
            }
        }
        match failed {
            Some(e) => Err(e),
            None => Ok(self.stats),
        }
    }

    fn write(&mut self, records: &[(RunId, Box<Record>)]) -> rusqlite::Result<()> {
        let tx = self.conn.transaction()?;
        {
            let mut insert = tx.prepare_cached(INSERT_RECORD)?;
            for (run, r) in records {
                let file_run = match self.runs.get(&run.0) {
                    Some(n) => *n,
                    None => {
                        let n = self.next_run;
                        self.next_run += 1;
                        tx.execute(
                            "INSERT INTO runs (run, machine_path, root_name, start_time, rafcon_version)
                             VALUES (?1, ?2, ?3, ?4, ?5)",
                            params![n as i64, self.machine_path, self.root_name, r.time, env!("CARGO_PKG_VERSION")],
                        )?;
                        self.runs.insert(run.0, n);
                        n
                    }
                };
                let h: HistoryRecord = self.encoder.encode(file_run, r);
                insert.execute(params![
                    h.run as i64,
                    h.id,
                    h.prev,
                    h.item_type.name(),
                    h.call_type.name(),
                    h.path.to_string(),
                    h.path_by_name,
                    h.state_name,
                    h.state_type,
                    h.activation as i64,
                    h.timestamp,
                    encode_data(&h.data),
                    h.outcome.as_ref().map(|o| o.0),
                    h.outcome.as_ref().map(|o| o.1.as_str()),
                    h.scope as i64,
                    encode_changes(&h.changes, &h.change_names),
                ])?;
            }
        }
        tx.commit()?;
        self.stats.records += records.len() as u64;
        self.stats.transactions += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn file_names_follow_rafcons_pattern_with_a_sqlite_suffix() {
        let t = UNIX_EPOCH + Duration::from_micros(1_700_000_000_123_456);
        assert_eq!(
            log_file_name("my machine/v2", t),
            "2023-11-14_22-13-20.123456_rafcon_execution_log_my-machine-v2.sqlite"
        );
    }
}
