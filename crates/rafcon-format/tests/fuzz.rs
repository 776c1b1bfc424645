//! Property tests: arbitrary bytes and arbitrary trees given to the loader never make it panic, and what
//! loads without errors saves and loads back unchanged.

#![allow(clippy::unwrap_used)]

mod common;

use common::*;
use proptest::prelude::*;
use rafcon_model::Json;
use std::path::Path;

/// JSON values with RAFCON-ish keys, so that the decoder gets past its first checks often.
fn json() -> impl Strategy<Value = Json> {
    let keys = prop::sample::select(vec![
        "__jsonqualname__",
        "state_id",
        "name",
        "outcomes",
        "outcome_id",
        "input_data_ports",
        "output_data_ports",
        "data_port_id",
        "data_type",
        "__type__",
        "default_value",
        "transitions",
        "transition_id",
        "from_state",
        "from_outcome",
        "to_state",
        "to_outcome",
        "data_flows",
        "data_flow_id",
        "from_key",
        "to_key",
        "scoped_variables",
        "library_path",
        "library_name",
        "items",
        "0",
        "-1",
        "1",
        "x",
    ])
    .prop_map(String::from);
    let leaf = prop_oneof![
        Just(Json::Null),
        any::<bool>().prop_map(Json::Bool),
        any::<i64>().prop_map(Json::Int),
        (-4i64..4).prop_map(Json::Int),
        any::<f64>().prop_map(Json::Float),
        prop::sample::select(vec![
            "rafcon.core.states.execution_state.ExecutionState",
            "rafcon.core.states.hierarchy_state.HierarchyState",
            "rafcon.core.states.barrier_concurrency_state.BarrierConcurrencyState",
            "rafcon.core.states.library_state.LibraryState",
            "rafcon.core.state_elements.logical_port.Outcome",
            "rafcon.core.state_elements.transition.Transition",
            "__builtin__.tuple",
            "__builtin__.int",
            "AAAAAA",
            "BBBBBB",
            "",
            "é\u{1F600}",
        ])
        .prop_map(|s| Json::Str(s.to_string())),
    ];
    leaf.prop_recursive(5, 64, 6, move |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(Json::Array),
            prop::collection::vec((keys.clone(), inner), 0..6).prop_map(Json::Object),
        ]
    })
}

fn write_machine(dir: &Path, root: &Json, children: &[Json]) {
    std::fs::write(dir.join("statemachine.json"), r#"{"creation_time": "2024-01-01 00:00:00"}"#).unwrap();
    std::fs::write(dir.join("core_data.json"), rafcon_format::json_text::write(root)).unwrap();
    for (i, c) in children.iter().enumerate() {
        let d = dir.join(format!("child_{i}"));
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("core_data.json"), rafcon_format::json_text::write(c)).unwrap();
        std::fs::write(d.join("meta_data.json"), rafcon_format::json_text::write(c)).unwrap();
    }
}

/// What loads without errors survives a save and a reload unchanged.
fn check_save_reload(dir: &Path) {
    let l = rafcon_format::load(dir);
    if let (Some(sm), false) = (&l.machine, l.has_errors()) {
        let out = tempfile::tempdir().unwrap();
        rafcon_format::save(sm, out.path()).unwrap();
        let again = rafcon_format::load(out.path());
        assert_eq!(again.machine.as_ref().map(|m| &m.root), Some(&sm.root));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic_the_json_parser(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = rafcon_format::json_text::parse(&text);
    }

    #[test]
    fn written_json_parses_back_to_the_same_tree(j in json()) {
        let text = rafcon_format::json_text::write(&j);
        let back = rafcon_format::json_text::parse(&text).unwrap();
        // NaN != NaN, so compare the texts.
        prop_assert_eq!(rafcon_format::json_text::write(&back), text);
    }

    #[test]
    fn arbitrary_state_files_never_panic_the_loader(root in json(), children in prop::collection::vec(json(), 0..3)) {
        let dir = tempfile::tempdir().unwrap();
        write_machine(dir.path(), &root, &children);
        check_save_reload(dir.path());
    }

    #[test]
    fn mutated_real_files_never_panic_the_loader(file in 0usize..64, at in any::<prop::sample::Index>(), cut in any::<bool>(), byte in any::<u8>()) {
        let dir = tempfile::tempdir().unwrap();
        let m = dir.path().join("m");
        copy_dir(&rafcon_saved("all_types"), &m);
        let all = files(&m);
        let target = m.join(&all[file % all.len()]);
        let mut bytes = std::fs::read(&target).unwrap();
        if !bytes.is_empty() {
            let i = at.index(bytes.len());
            if cut { bytes.truncate(i) } else { bytes[i] = byte }
        }
        std::fs::write(&target, bytes).unwrap();
        check_save_reload(&m);
    }
}
