//! The GUI's protocol types (gui/src/net/protocol/*.ts) are the ones ts-rs generates from the protocol's Rust
//! types: this test generates them into a temporary folder and fails when the checked-in files differ.
//! `RAFCON_WRITE_TS=1 cargo test -p rafcon-server --test protocol_ts` writes them anew instead.

#![allow(clippy::unwrap_used)]

use rafcon_server::protocol::{Command, CommandResults, ServerMessage};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use ts_rs::{Config, TS};

fn checked_in() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../gui/src/net/protocol")
}

/// The `.ts` files of a folder by name, with their text.
fn ts_files(dir: &Path) -> BTreeMap<String, String> {
    let Ok(entries) = std::fs::read_dir(dir) else { return BTreeMap::new() };
    entries
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "ts"))
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read_to_string(&p).unwrap()))
        .collect()
}

/// Every type of the protocol as TypeScript: one file per type (ts-rs's), and `index.ts` exporting all.
fn generate(dir: &Path) -> BTreeMap<String, String> {
    // Every integer of the protocol fits a JavaScript number (ids, counts, sequence numbers).
    let cfg = Config::new().with_large_int("number").with_out_dir(dir);
    ServerMessage::export_all(&cfg).unwrap();
    Command::export_all(&cfg).unwrap();
    CommandResults::export_all(&cfg).unwrap();
    let mut files = ts_files(dir);
    let mut index = String::from(
        "// The protocol's types (docs/protocol.md), generated from crates/rafcon-server/src/protocol by ts-rs:\n\
         // RAFCON_WRITE_TS=1 cargo test -p rafcon-server --test protocol_ts\n",
    );
    for name in files.keys() {
        index.push_str(&format!("export type * from './{}';\n", name.trim_end_matches(".ts")));
    }
    files.insert("index.ts".into(), index);
    files
}

#[test]
fn the_guis_protocol_types_are_the_ones_generated_from_the_rust_types() {
    let tmp = tempfile::tempdir().unwrap();
    let generated = generate(tmp.path());
    let dir = checked_in();
    if std::env::var_os("RAFCON_WRITE_TS").is_some() {
        std::fs::create_dir_all(&dir).unwrap();
        for stale in ts_files(&dir).keys() {
            std::fs::remove_file(dir.join(stale)).unwrap();
        }
        for (name, text) in &generated {
            std::fs::write(dir.join(name), text).unwrap();
        }
    }
    let present = ts_files(&dir);
    let names = |m: &BTreeMap<String, String>| m.keys().cloned().collect::<Vec<_>>();
    assert_eq!(
        names(&present),
        names(&generated),
        "{} holds other files than the protocol's types; regenerate them with RAFCON_WRITE_TS=1 cargo test -p rafcon-server --test protocol_ts",
        dir.display()
    );
    for (name, text) in &generated {
        assert_eq!(
            &present[name], text,
            "{name} is stale; regenerate with RAFCON_WRITE_TS=1 cargo test -p rafcon-server --test protocol_ts"
        );
    }
}
