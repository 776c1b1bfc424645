//! Helpers of the tests that run the `rafcon` binary: the command, the repository, JSON output, machines
//! saved into a folder.
#![allow(clippy::unwrap_used, dead_code)]

use rafcon_model::StateMachine;
use serde_json::Value as J;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The binary, with its temporary folder (where `rafcon run` writes its execution histories by default)
/// inside the build's target folder rather than the system's.
pub fn rafcon() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_rafcon"));
    c.env("TMPDIR", env!("CARGO_TARGET_TMPDIR"));
    c
}

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub fn json_of(out: &Output) -> J {
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(text.trim())
        .unwrap_or_else(|e| panic!("{e}: {text:?} / {}", String::from_utf8_lossy(&out.stderr)))
}

pub fn save(sm: StateMachine, dir: &Path) -> PathBuf {
    let path = dir.join("machine");
    rafcon_format::save(&sm, &path).unwrap();
    path
}
