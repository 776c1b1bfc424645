//! The machine folders of the GUI's end-to-end tests (testdata/gui/counter, deep, self_editing) are the GUI's
//! fixture models (gui/tests/fixtures/*.json, the protocol's model form, which the unit tests read) saved by
//! rafcon-format: this test saves each model into a temporary folder and fails when the checked-in folder differs.
//! `RAFCON_WRITE_GUI_FIXTURES=1 cargo test -p rafcon-server --test gui_fixtures` writes the folders anew.

#![allow(clippy::unwrap_used)]

use rafcon_model::StateMachine;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Every file under `dir` by its path relative to `dir`, with its content.
fn tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.insert(p.strip_prefix(root).unwrap().to_path_buf(), std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    if dir.is_dir() {
        walk(dir, dir, &mut out);
    }
    out
}

#[test]
fn the_gui_test_folders_are_the_fixture_models_saved() {
    for name in ["counter", "deep", "self_editing"] {
        let json = repo().join(format!("gui/tests/fixtures/{name}.json"));
        let model: StateMachine = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let saved = tmp.path().join(name);
        rafcon_format::save(&model, &saved).unwrap();
        let checked_in = repo().join("testdata/gui").join(name);
        if std::env::var_os("RAFCON_WRITE_GUI_FIXTURES").is_some() {
            if checked_in.exists() {
                std::fs::remove_dir_all(&checked_in).unwrap();
            }
            rafcon_format::save(&model, &checked_in).unwrap();
        }
        let (want, have) = (tree(&saved), tree(&checked_in));
        assert_eq!(
            have.keys().collect::<Vec<_>>(),
            want.keys().collect::<Vec<_>>(),
            "{} is not {} saved; RAFCON_WRITE_GUI_FIXTURES=1 cargo test -p rafcon-server --test gui_fixtures writes it",
            checked_in.display(),
            json.display()
        );
        for (file, text) in &want {
            assert!(have[file] == *text, "{name}/{} differs from the fixture model saved", file.display());
        }
    }
}
