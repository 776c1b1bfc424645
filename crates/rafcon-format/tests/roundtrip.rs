//! A machine RAFCON saved, loaded and saved again unchanged, comes out byte-identical.

#![allow(clippy::unwrap_used)]

mod common;

use common::*;

fn round_trip(name: &str) {
    let src = rafcon_saved(name);
    let loaded = fixture_loader().load(&src);
    assert!(!loaded.has_errors(), "{:#?}", loaded.diagnostics);
    let out = tempfile::tempdir().unwrap();
    rafcon_format::save(loaded.machine.as_ref().unwrap(), out.path()).unwrap();
    assert_same_tree(&src, out.path());
}

#[test]
fn a_hierarchy_with_scoped_variables_semantic_data_and_unicode_names_round_trips() {
    round_trip("counting_loop");
}

#[test]
fn every_state_type_and_unusual_values_round_trip() {
    round_trip("all_types");
}

#[test]
fn a_machine_using_a_library_round_trips_without_copying_the_library() {
    round_trip("library_user");
}

#[test]
fn meta_data_is_written_back_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m");
    copy_dir(&rafcon_saved("counting_loop"), &m);
    let meta = "{\n    \"gui\": {\n        \"editor_gaphas\": {\n            \"rel_pos\": {\n                \"__jsonqualname__\": \"__builtin__.tuple\", \n                \"items\": [\n                    0, \n                    0.5\n                ]\n            }, \n            \"size\": {}\n        }\n    }, \n    \"outcome-1\": {\n        \"gui\": {}\n    }, \n    \"stale_junk\": 12345678901234567890123\n}";
    std::fs::write(m.join("meta_data.json"), meta).unwrap();
    std::fs::write(m.join("sm_meta_data.json"), "{\n    \"x\": 1\n}").unwrap();
    let loaded = rafcon_format::load(&m);
    let out = dir.path().join("out");
    rafcon_format::save(loaded.machine.as_ref().unwrap(), &out).unwrap();
    assert_same_tree(&m, &out);
}

#[test]
fn number_keys_in_meta_data_stay_strings_in_the_order_rafcons_editor_writes_them() {
    // RAFCON's editor keys outcome positions by the outcome id as a string and writes them sorted as
    // strings: -1, -2, 0, 10, 2 (core data sorts its int keys numerically instead).
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m");
    copy_dir(&rafcon_saved("counting_loop"), &m);
    let pos = |x: i32| {
        format!(
            "{{\n                    \"__jsonqualname__\": \"__builtin__.tuple\", \n                    \"items\": [\n                        {x}.5, \n                        0\n                    ]\n                }}"
        )
    };
    let keys = ["-1", "-2", "0", "10", "2"];
    let entries: Vec<String> =
        keys.iter().enumerate().map(|(i, k)| format!("                \"{k}\": {}", pos(i as i32))).collect();
    let meta = format!(
        "{{\n    \"gui\": {{\n        \"editor_gaphas\": {{\n            \"outcome_pos\": {{\n{}\n            }}\n        }}\n    }}\n}}",
        entries.join(", \n")
    );
    std::fs::write(m.join("meta_data.json"), &meta).unwrap();
    let loaded = rafcon_format::load(&m);
    let out = dir.path().join("out");
    rafcon_format::save(loaded.machine.as_ref().unwrap(), &out).unwrap();
    assert_eq!(std::fs::read_to_string(out.join("meta_data.json")).unwrap(), meta);
    assert_same_tree(&m, &out);
}

#[test]
fn saving_into_an_existing_machine_removes_folders_of_states_that_are_gone() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m");
    copy_dir(&rafcon_saved("counting_loop"), &m);
    std::fs::create_dir_all(m.join("Old_OLDOLD")).unwrap();
    std::fs::write(m.join("Old_OLDOLD/core_data.json"), "{}").unwrap();
    std::fs::create_dir_all(m.join("notes")).unwrap();
    std::fs::write(m.join("notes/readme.txt"), "mine").unwrap();
    let loaded = rafcon_format::load(&rafcon_saved("counting_loop"));
    rafcon_format::save(loaded.machine.as_ref().unwrap(), &m).unwrap();
    assert!(!m.join("Old_OLDOLD").exists(), "an obsolete state folder is deleted");
    assert!(m.join("notes/readme.txt").exists(), "other folders are left alone");
}

#[test]
fn folder_names_follow_the_storage_options() {
    let loaded = rafcon_format::load(&rafcon_saved("counting_loop"));
    let out = tempfile::tempdir().unwrap();
    let opts = rafcon_format::SaveOptions { with_state_name: false, max_name_len: None };
    rafcon_format::save_with(loaded.machine.as_ref().unwrap(), out.path(), opts).unwrap();
    assert!(out.path().join("CHECKS/core_data.json").is_file());
    let opts = rafcon_format::SaveOptions { with_state_name: true, max_name_len: Some(3) };
    let out2 = tempfile::tempdir().unwrap();
    rafcon_format::save_with(loaded.machine.as_ref().unwrap(), out2.path(), opts).unwrap();
    assert!(out2.path().join("C_p_COUNTU/core_data.json").is_file(), "{:?}", files(out2.path()));
}
