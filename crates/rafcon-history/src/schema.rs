//! The layout of a history file: a `meta` table that identifies it, one row per run, one row per record.

/// `meta.format` of every history file.
pub const FORMAT: &str = "rafcon-rs execution history";
/// `meta.version`: bumped when the layout changes incompatibly.
pub const VERSION: i64 = 1;

/// Tables of a new file. Record columns follow RAFCON's shelve keys (spec 5.13); `data` and `changes` are
/// JSON (values in RAFCON's jsonconversion encoding).
pub const CREATE: &str = "
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
    run INTEGER PRIMARY KEY,
    machine_path TEXT NOT NULL,
    root_name TEXT NOT NULL,
    start_time REAL NOT NULL,
    rafcon_version TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS records (
    run INTEGER NOT NULL,
    id INTEGER NOT NULL,
    prev_id INTEGER,
    item_type TEXT NOT NULL,
    call_type TEXT,
    path TEXT NOT NULL,
    path_by_name TEXT NOT NULL,
    state_name TEXT NOT NULL,
    state_type TEXT NOT NULL,
    run_id INTEGER NOT NULL,
    timestamp REAL NOT NULL,
    data TEXT NOT NULL,
    outcome_id INTEGER,
    outcome_name TEXT,
    scope INTEGER NOT NULL,
    changes TEXT NOT NULL,
    PRIMARY KEY (run, id)
);
";

pub const INSERT_RECORD: &str = "INSERT INTO records (run, id, prev_id, item_type, call_type, path, path_by_name,
    state_name, state_type, run_id, timestamp, data, outcome_id, outcome_name, scope, changes)
    VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16)";

pub const SELECT_RECORDS: &str = "SELECT run, id, prev_id, item_type, call_type, path, path_by_name, state_name,
    state_type, run_id, timestamp, data, outcome_id, outcome_name, scope, changes FROM records ORDER BY run, id";
