//! Writing a history file: the engine's consumer queues records, a writer thread inserts them in
//! transactions. The first record of a transaction wakes the writer; it lets the records of the next few
//! milliseconds gather, then writes and commits all that is queued. So the file is committed up to a few
//! milliseconds before now, and a run costs one wake-up and one commit per batch, not per record.

use crate::record::{Encoder, encode_changes, encode_data};
use crate::schema::{CREATE, FORMAT, INSERT_RECORD, VERSION};
use crate::{HistoryError, HistoryRecord};
use rafcon_engine::{Record, RecordConsumer, RunId};
use rusqlite::{Connection, OptionalExtension, params};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// How long the writer lets records gather after the first one of a transaction. A killed process loses
/// at most the records of this span and of the transaction being written.
const GATHER: Duration = Duration::from_millis(5);
/// Records per transaction at most; a full batch is written without waiting for the rest of [`GATHER`].
const BATCH: usize = 4096;

/// What the writer did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WriterStats {
    pub records: u64,
    pub transactions: u64,
}

/// The records handed over and not yet taken by the writer.
#[derive(Default)]
struct Queue {
    records: Vec<(RunId, Record)>,
    finish: bool,
    /// The writer waits for a first record: the next one wakes it.
    idle: bool,
    /// The writer lets records gather: the one that fills a batch wakes it.
    gathering: bool,
}

#[derive(Default)]
struct Shared {
    queue: Mutex<Queue>,
    wake: Condvar,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, Queue> {
        self.queue.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// Writes the records of one process's runs into one file.
pub struct HistoryWriter {
    file: PathBuf,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<Result<WriterStats, HistoryError>>>,
}

/// RAFCON's file name for a history started at `time`:
/// `<YYYY-MM-DD_HH-MM-SS.ffffff>_rafcon_execution_log_<root name>.sqlite`, spaces (and path separators) of
/// the root name replaced by `-`. The time is UTC (RAFCON uses local time; see docs/compatibility.md).
pub fn log_file_name(root_name: &str, time: SystemTime) -> String {
    let d = time.duration_since(UNIX_EPOCH).unwrap_or_default();
    // "YYYY-MM-DD HH:MM:SS" → "YYYY-MM-DD_HH-MM-SS"
    let when = rafcon_format::utc_time(d.as_secs() as i64).replace(' ', "_").replace(':', "-");
    let name: String =
        root_name.chars().map(|c| if c == ' ' || c == '/' || c == '\\' || c == '\0' { '-' } else { c }).collect();
    format!("{when}.{:06}_rafcon_execution_log_{name}.sqlite", d.subsec_micros())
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
        Self::create_with(file, machine_path, root_name, || {})
    }

    /// [`HistoryWriter::create`], with `thread_start` called first on the writer thread (the CLI lowers
    /// the thread's CPU priority there, so that on a busy machine the file waits, not the engine).
    pub fn create_with(
        file: &Path,
        machine_path: &str,
        root_name: &str,
        thread_start: impl FnOnce() + Send + 'static,
    ) -> Result<HistoryWriter, HistoryError> {
        let (conn, next_run) = open_for_append(file)?;
        let shared = Arc::new(Shared::default());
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
            .spawn({
                let shared = shared.clone();
                move || {
                    thread_start();
                    w.run(&shared)
                }
            })
            .map_err(|e| HistoryError::Create { file: file.to_path_buf(), reason: format!("no writer thread: {e}") })?;
        Ok(HistoryWriter { file: file.to_path_buf(), shared, thread: Some(thread) })
    }

    pub fn file(&self) -> &Path {
        &self.file
    }

    /// The engine's record consumer (`EngineConfig::record_consumer`): it only queues the record, and
    /// wakes the writer for the first record of a transaction and for a full batch.
    pub fn consumer(&self) -> RecordConsumer {
        let shared = self.shared.clone();
        RecordConsumer(Arc::new(move |run, record| {
            let mut q = shared.lock();
            // After `finish` the writer is gone; records of a run that outlives it are dropped.
            if q.finish {
                return;
            }
            q.records.push((run, record.clone()));
            let wake = q.idle || q.gathering && q.records.len() >= BATCH;
            if wake {
                (q.idle, q.gathering) = (false, false);
                drop(q);
                shared.wake.notify_one();
            }
        }))
    }

    /// Writes what is queued, commits and ends the writer thread.
    pub fn finish(mut self) -> Result<WriterStats, HistoryError> {
        self.finish_inner()
    }

    fn finish_inner(&mut self) -> Result<WriterStats, HistoryError> {
        self.shared.lock().finish = true;
        self.shared.wake.notify_one();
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
    fn run(mut self, shared: &Shared) -> Result<WriterStats, HistoryError> {
        let mut failed: Option<HistoryError> = None;
        // The queue and this batch swap their buffers, so that neither grows again from nothing.
        let mut records = Vec::with_capacity(BATCH);
        while Self::next_batch(shared, &mut records) {
            // After a failure (disk full, file removed) the queue is still emptied so that it does not grow.
            for chunk in records.chunks(BATCH) {
                if failed.is_none()
                    && let Err(e) = self.write(chunk)
                {
                    failed = Some(HistoryError::Write { file: self.file.clone(), reason: e.to_string() });
                }
            }
            records.clear();
        }
        match failed {
            Some(e) => Err(e),
            None => Ok(self.stats),
        }
    }

    /// Waits for a first record, lets more gather for [`GATHER`] (less when a batch is full or the writer
    /// finishes) and swaps everything queued into `records` (empty); `false` once finished and empty.
    fn next_batch(shared: &Shared, records: &mut Vec<(RunId, Record)>) -> bool {
        let mut q = shared.lock();
        while q.records.is_empty() && !q.finish {
            q.idle = true;
            q = shared.wake.wait(q).unwrap_or_else(PoisonError::into_inner);
        }
        let deadline = Instant::now() + GATHER;
        while !q.finish && q.records.len() < BATCH {
            let now = Instant::now();
            if now >= deadline {
                break;
            }
            q.gathering = true;
            q = shared.wake.wait_timeout(q, deadline - now).unwrap_or_else(PoisonError::into_inner).0;
        }
        (q.idle, q.gathering) = (false, false);
        std::mem::swap(&mut q.records, records);
        !records.is_empty()
    }

    fn write(&mut self, records: &[(RunId, Record)]) -> rusqlite::Result<()> {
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
