//! docs/protocol.md and the protocol's types say the same: every command and event example of the page
//! parses as a `Command` or `Event` and loses none of its fields, every command and event kind its tables
//! name exists, and every command exists on the page. Fails when the page or the types drift.

#![allow(clippy::unwrap_used)]

use rafcon_server::protocol::{Command, CommandName, Event, HistoryItem};
use serde_json::Value as J;
use strum::IntoEnumIterator;

fn page() -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/protocol.md");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The lines of the page's code blocks, without the `→`/`←` of the worked session.
fn code_lines(page: &str) -> Vec<String> {
    let mut inside = false;
    let mut out = Vec::new();
    for line in page.lines() {
        if line.trim_start().starts_with("```") {
            inside = !inside;
            continue;
        }
        if inside {
            out.push(line.trim().trim_start_matches('→').trim_start_matches('←').trim().to_string());
        }
    }
    out
}

/// Every field of the example is in what the parsed value writes, with the same value (`id` is the session's).
fn loses_nothing(example: &J, parsed: &J, what: &str) {
    for (k, v) in example.as_object().unwrap() {
        if k != "id" {
            assert_eq!(parsed.get(k), Some(v), "{what}: field `{k}` of the example is not what the type writes");
        }
    }
}

#[test]
fn every_command_and_event_example_of_the_page_parses_as_the_protocols_types() {
    let (mut commands, mut events) = (0, 0);
    for line in code_lines(&page()) {
        let is_command = line.contains("\"cmd\"");
        let is_event = line.contains("\"type\": \"event\"")
            || line.contains("\"type\":\"event\"")
            || line.starts_with("{\"kind\"");
        if !is_command && !is_event {
            continue;
        }
        let j: J = serde_json::from_str(&line).unwrap_or_else(|e| panic!("not JSON: {line}: {e}"));
        if is_command {
            let cmd = Command::from_message(j.clone()).unwrap_or_else(|e| panic!("not a command: {line}: {e}"));
            loses_nothing(&j, &serde_json::to_value(&cmd).unwrap(), &line);
            commands += 1;
        } else {
            let ev = if j.get("type").is_some() { j["event"].clone() } else { j.clone() };
            let event: Event =
                serde_json::from_value(ev.clone()).unwrap_or_else(|e| panic!("not an event: {line}: {e}"));
            loses_nothing(&ev, &serde_json::to_value(&event).unwrap(), &line);
            events += 1;
        }
    }
    assert!(commands >= 5 && events >= 10, "found {commands} commands and {events} events on the page");
}

/// The names in the first column of the tables headed `| HEADER |` of one section (`| `a` / `b` | …`).
fn table_names(page: &str, section: &str, next: &str, header: &str) -> Vec<String> {
    let start = page.find(section).unwrap();
    let end = start + page[start..].find(next).unwrap();
    let mut names = Vec::new();
    let mut in_table = false;
    for line in page[start..end].lines() {
        if !line.starts_with('|') {
            in_table = false;
        } else if line.starts_with(&format!("| {header} |")) {
            in_table = true;
        } else if let (true, Some(row)) = (in_table, line.strip_prefix("| `")) {
            let cell = row.split(" |").next().unwrap_or_default();
            names.extend(cell.split('/').map(|n| n.trim().trim_matches('`').to_string()));
        }
    }
    names
}

#[test]
fn every_command_the_page_names_exists_and_every_command_is_on_the_page() {
    let page = page();
    let documented = table_names(&page, "## 6. Commands", "### History items", "cmd");
    for name in &documented {
        assert!(CommandName::parse(name).is_some(), "docs/protocol.md names command {name:?}, which does not exist");
    }
    for name in CommandName::iter() {
        assert!(documented.iter().any(|d| d == name.as_str()), "command {} is not in docs/protocol.md", name.as_str());
    }
}

#[test]
fn every_event_kind_of_the_page_is_an_event() {
    let page = page();
    let kinds = table_names(&page, "## 5. Events", "`DIALOG`:", "kind");
    assert!(kinds.len() >= 20, "{kinds:?}");
    for kind in kinds {
        let e = serde_json::from_value::<Event>(serde_json::json!({"kind": kind})).unwrap_err().to_string();
        assert!(!e.contains("unknown variant"), "docs/protocol.md names event {kind:?}, which does not exist: {e}");
    }
}

#[test]
fn the_history_items_of_the_page_parse_as_history_items() {
    let page = page();
    let section = &page[page.find("### History items").unwrap()..];
    let items: Vec<String> =
        code_lines(&section[..section.find("## 7.").unwrap()]).into_iter().filter(|l| l.starts_with('{')).collect();
    assert!(items.len() >= 2, "{items:?}");
    for line in items {
        let j: J = serde_json::from_str(&line).unwrap_or_else(|e| panic!("not JSON: {line}: {e}"));
        let item: HistoryItem =
            serde_json::from_value(j.clone()).unwrap_or_else(|e| panic!("not an item: {line}: {e}"));
        loses_nothing(&j, &serde_json::to_value(&item).unwrap(), &line);
    }
}
