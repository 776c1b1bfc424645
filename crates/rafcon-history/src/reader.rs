//! Reading a history file: its runs and records, filtered by state, and start points from its records.

use crate::HistoryError;
use crate::record::{HistoryRecord, ItemType, RunInfo, decode_changes, decode_data, parse_call_type};
use crate::schema::{FORMAT, SELECT_RECORDS, VERSION};
use rafcon_engine::{RecordId, Replay, ReplayItem, replay_point};
use rafcon_model::StatePath;
use rusqlite::{Connection, OpenFlags, OptionalExtension};
use std::path::{Path, PathBuf};

/// A history file, read completely.
#[derive(Clone, Debug)]
pub struct HistoryFile {
    path: PathBuf,
    runs: Vec<RunInfo>,
    records: Vec<HistoryRecord>,
}

/// A record named on the command line: `ITEM` (in a file with one run) or `RUN.ITEM`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HistoryPoint {
    pub run: Option<u64>,
    pub id: u32,
}

impl HistoryPoint {
    pub fn parse(s: &str) -> Option<HistoryPoint> {
        match s.split_once('.') {
            Some((run, id)) => Some(HistoryPoint { run: Some(run.parse().ok()?), id: id.parse().ok()? }),
            None => Some(HistoryPoint { run: None, id: s.parse().ok()? }),
        }
    }
}

impl std::fmt::Display for HistoryPoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.run {
            Some(r) => write!(f, "{r}.{}", self.id),
            None => write!(f, "{}", self.id),
        }
    }
}

/// Opens without creating; a file left by a killed writer may need its WAL recovered, which needs write
/// access, so read-only is the fallback.
fn connect(path: &Path) -> Result<Connection, HistoryError> {
    if !path.is_file() {
        let reason = if path.exists() { "it is not a file" } else { "no such file" };
        return Err(HistoryError::Open { file: path.to_path_buf(), reason: reason.into() });
    }
    let rw = OpenFlags::SQLITE_OPEN_READ_WRITE | OpenFlags::SQLITE_OPEN_NO_MUTEX;
    Connection::open_with_flags(path, rw)
        .or_else(|_| {
            Connection::open_with_flags(path, OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX)
        })
        .map_err(|e| HistoryError::Open { file: path.to_path_buf(), reason: e.to_string() })
}

fn corrupt(path: &Path, reason: impl Into<String>) -> HistoryError {
    HistoryError::Corrupt { file: path.to_path_buf(), reason: reason.into() }
}

/// One row as stored, before decoding.
struct Row {
    run: i64,
    id: i64,
    prev: Option<i64>,
    item_type: String,
    call_type: Option<String>,
    path: String,
    path_by_name: String,
    state_name: String,
    state_type: String,
    activation: i64,
    timestamp: f64,
    data: String,
    outcome_id: Option<i64>,
    outcome_name: Option<String>,
    scope: i64,
    changes: String,
}

fn decode(row: Row) -> Result<HistoryRecord, String> {
    let item_type = ItemType::parse(&row.item_type).ok_or_else(|| format!("unknown item type {:?}", row.item_type))?;
    let call_type = row.call_type.as_deref().unwrap_or("EXECUTE");
    let call_type = parse_call_type(call_type).ok_or_else(|| format!("unknown call type {call_type:?}"))?;
    let path = if row.path.is_empty() {
        StatePath::default()
    } else {
        StatePath::parse(&row.path).ok_or_else(|| format!("bad state path {:?}", row.path))?
    };
    let (changes, change_names) = decode_changes(&row.changes)?;
    let number = |v: i64, what: &str| u64::try_from(v).map_err(|_| format!("negative {what} {v}"));
    let id = |v: i64| u32::try_from(v).map_err(|_| format!("bad record id {v}"));
    Ok(HistoryRecord {
        run: number(row.run, "run")?,
        id: id(row.id)?,
        prev: row.prev.map(id).transpose()?,
        item_type,
        call_type,
        path,
        path_by_name: row.path_by_name,
        state_name: row.state_name,
        state_type: row.state_type,
        activation: number(row.activation, "run id")?,
        timestamp: row.timestamp,
        data: decode_data(&row.data)?,
        outcome: row.outcome_id.map(|i| (i, row.outcome_name.unwrap_or_default())),
        scope: number(row.scope, "scope")?,
        changes,
        change_names,
    })
}

impl HistoryFile {
    /// Reads a history file. A missing file, a file that is not a history and a damaged one give errors
    /// that name it.
    pub fn open(path: &Path) -> Result<HistoryFile, HistoryError> {
        let conn = connect(path)?;
        let not_ours = |reason: String| HistoryError::NotAHistory { file: path.to_path_buf(), reason };
        let format: Option<String> = conn
            .query_row("SELECT value FROM meta WHERE key = 'format'", [], |r| r.get(0))
            .optional()
            .map_err(|e| not_ours(e.to_string()))?;
        if format.as_deref() != Some(FORMAT) {
            return Err(not_ours("it has no history format mark".into()));
        }
        let version: Option<String> = conn
            .query_row("SELECT value FROM meta WHERE key = 'version'", [], |r| r.get(0))
            .optional()
            .map_err(|e| corrupt(path, e.to_string()))?;
        match version.as_deref().and_then(|v| v.parse::<i64>().ok()) {
            Some(v) if v <= VERSION => {}
            Some(v) => return Err(not_ours(format!("it has format version {v}; this rafcon reads up to {VERSION}"))),
            None => return Err(corrupt(path, "no format version")),
        }
        let runs = Self::read_runs(&conn).map_err(|e| corrupt(path, e.to_string()))?;
        let rows = Self::read_rows(&conn).map_err(|e| corrupt(path, e.to_string()))?;
        let mut records = Vec::with_capacity(rows.len());
        for row in rows {
            let (run, id) = (row.run, row.id);
            records.push(decode(row).map_err(|e| corrupt(path, format!("record {run}.{id}: {e}")))?);
        }
        Ok(HistoryFile { path: path.to_path_buf(), runs, records })
    }

    fn read_runs(conn: &Connection) -> rusqlite::Result<Vec<RunInfo>> {
        let mut s =
            conn.prepare("SELECT run, machine_path, root_name, start_time, rafcon_version FROM runs ORDER BY run")?;
        s.query_map([], |r| {
            Ok(RunInfo {
                run: r.get::<_, i64>(0)?.max(0) as u64,
                machine_path: r.get(1)?,
                root_name: r.get(2)?,
                start_time: r.get(3)?,
                rafcon_version: r.get(4)?,
            })
        })?
        .collect()
    }

    fn read_rows(conn: &Connection) -> rusqlite::Result<Vec<Row>> {
        let mut s = conn.prepare(SELECT_RECORDS)?;
        s.query_map([], |r| {
            Ok(Row {
                run: r.get(0)?,
                id: r.get(1)?,
                prev: r.get(2)?,
                item_type: r.get(3)?,
                call_type: r.get(4)?,
                path: r.get(5)?,
                path_by_name: r.get(6)?,
                state_name: r.get(7)?,
                state_type: r.get(8)?,
                activation: r.get(9)?,
                timestamp: r.get(10)?,
                data: r.get(11)?,
                outcome_id: r.get(12)?,
                outcome_name: r.get(13)?,
                scope: r.get(14)?,
                changes: r.get(15)?,
            })
        })?
        .collect()
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn runs(&self) -> &[RunInfo] {
        &self.runs
    }

    /// Every record, run by run, in writing order.
    pub fn records(&self) -> &[HistoryRecord] {
        &self.records
    }

    /// The records of the state at `state` and of everything below it. `state` is a path of state ids
    /// (`ROOT/A`) or of state names (`root/Child A`).
    pub fn records_under<'a>(&'a self, state: &str) -> impl Iterator<Item = &'a HistoryRecord> + 'a {
        let ids = StatePath::parse(state);
        let names: Vec<String> = state.trim().split('/').map(str::to_string).collect();
        self.records.iter().filter(move |r| {
            let by_id = ids.as_ref().is_some_and(|p| !r.path.is_empty() && p.is_prefix_of(&r.path));
            let by_name = !r.path.is_empty() && {
                let have: Vec<&str> = r.path_by_name.split('/').collect();
                have.len() >= names.len() && have.iter().zip(&names).all(|(a, b)| a == b)
            };
            by_id || by_name
        })
    }

    /// The run a point refers to: the one named, or the only one.
    fn run_of(&self, point: HistoryPoint) -> Result<u64, HistoryError> {
        let no_point = |reason: String| HistoryError::NoSuchPoint { file: self.path.clone(), reason };
        match point.run {
            Some(r) => Ok(r),
            None => match self.runs.as_slice() {
                [one] => Ok(one.run),
                [] => Err(no_point("the history has no runs".into())),
                many => Err(no_point(format!(
                    "the history has {} runs; name the record as RUN.ITEM (e.g. {}.{})",
                    many.len(),
                    many[many.len() - 1].run,
                    point.id
                ))),
            },
        }
    }

    /// The record a point names.
    pub fn find(&self, point: HistoryPoint) -> Result<&HistoryRecord, HistoryError> {
        let run = self.run_of(point)?;
        self.records.iter().find(|r| r.run == run && r.id == point.id).ok_or_else(|| HistoryError::NoSuchPoint {
            file: self.path.clone(),
            reason: format!("the history has no record {point}"),
        })
    }

    /// The state recorded by the Call EXECUTE record at `point` and the scoped data to start it with (spec
    /// 5.10.2).
    pub fn replay_point(&self, point: HistoryPoint) -> Result<(StatePath, Replay), HistoryError> {
        let run = self.run_of(point)?;
        self.find(point)?;
        let items: Vec<ReplayItem<'_>> =
            self.records.iter().filter(|r| r.run == run).map(HistoryRecord::replay_item).collect();
        replay_point(&items, RecordId(point.id))
            .map_err(|source| HistoryError::Replay { file: self.path.clone(), source })
    }
}
