//! The crash-safe execution history (spec 5.13): RAFCON's history records in an append-only SQLite
//! database in WAL mode, one file per `rafcon run`. [`HistoryWriter`] takes the records from the engine
//! (its consumer only queues them) and writes them on its own thread in transactions a few milliseconds
//! apart, so that a killed process leaves a file readable up to the last committed record. [`HistoryFile`] reads a file
//! back, filters it by state and turns one of its records into a start point (spec 5.10.2).
//!
//! Architecture Invariant: the engine never waits for the file. The consumer pushes onto an unbounded
//! queue (waking the writer once per transaction, not per record); all encoding and SQL happen on the
//! writer thread.
//!
//! Architecture Invariant: append-only. Nothing here updates or deletes a record once written; a file
//! given again gets further runs appended.

mod reader;
mod record;
mod schema;
mod writer;

pub use reader::{HistoryFile, HistoryPoint};
pub use record::{HistoryRecord, ItemType, RunInfo};
pub use writer::{HistoryWriter, WriterStats, log_file_name};

use std::path::PathBuf;

/// What went wrong with a history file; every variant names the file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HistoryError {
    #[error("cannot create the execution history {}: {reason}", file.display())]
    Create { file: PathBuf, reason: String },
    #[error("cannot open {}: {reason}", file.display())]
    Open { file: PathBuf, reason: String },
    #[error("{} is not a rafcon-rs execution history: {reason}", file.display())]
    NotAHistory { file: PathBuf, reason: String },
    #[error("the execution history {} is corrupt: {reason}", file.display())]
    Corrupt { file: PathBuf, reason: String },
    #[error("cannot write the execution history {}: {reason}", file.display())]
    Write { file: PathBuf, reason: String },
    #[error("{}: {reason}", file.display())]
    NoSuchPoint { file: PathBuf, reason: String },
    #[error("{}: {source}", file.display())]
    Replay { file: PathBuf, source: rafcon_engine::ReplayError },
}
