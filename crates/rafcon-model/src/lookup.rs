//! Finding a state from what a user typed, the same way for every command that takes a state path (`run
//! --start-from`, `history --state`, `debug`, the server's execution commands): a path of state ids or of
//! names or a mix of both, from the root or from below it, or a unique tail of names ending anywhere. A
//! library's content root may be left out of a path of names. A wrong path gets the closest paths suggested.

use crate::{StateId, StateKind, StateMachine, StatePath};
use std::collections::BTreeSet;
use std::sync::Arc;

/// One state: its path and, per component, the id, the name and whether it is a library's content root.
#[derive(Clone, Debug)]
struct Entry {
    path: StatePath,
    parts: Vec<Part>,
}

#[derive(Clone, Debug)]
struct Part {
    id: String,
    name: String,
    content: bool,
}

/// Why a typed path names no single state.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum LookupError {
    #[error("no state path given")]
    Empty,
    #[error("no state matches {text:?} (a path of ids or names from the root, or a unique name){}", suggest(.suggestions))]
    NotFound { text: String, suggestions: Vec<String> },
    #[error("{text:?} matches several states: {}; give more of the path", .matches.join(", "))]
    Ambiguous { text: String, matches: Vec<String> },
}

fn suggest(s: &[String]) -> String {
    if s.is_empty() { String::new() } else { format!("; did you mean {}?", s.join(", ")) }
}

/// Every state of a machine (library contents included) or of a history, to resolve typed paths against.
#[derive(Clone, Debug, Default)]
pub struct StateLookup {
    entries: Vec<Entry>,
}

impl StateLookup {
    pub fn new(sm: &StateMachine) -> StateLookup {
        let mut entries = Vec::new();
        let part = |s: &crate::State, content| Part { id: s.id.as_str().to_string(), name: s.name.clone(), content };
        // An explicit stack: no recursion depth limit on deep machines.
        let mut stack = vec![(sm.root.clone(), StatePath::root(sm.root.id.clone()), vec![part(&sm.root, false)])];
        while let Some((state, path, parts)) = stack.pop() {
            let mut push = |child: &Arc<crate::State>, content: bool| {
                let mut p = parts.clone();
                p.push(part(child, content));
                stack.push((child.clone(), path.child(&child.id), p));
            };
            match &state.kind {
                StateKind::Library(l) => {
                    if let Some(c) = &l.content {
                        push(c, true);
                    }
                }
                _ => state.children().for_each(|c| push(c, false)),
            }
            entries.push(Entry { path, parts });
        }
        entries.sort_by(|a, b| a.path.cmp(&b.path));
        StateLookup { entries }
    }

    /// From known paths with their names (e.g. the records of an execution history: path of ids, path of
    /// names, one name per id).
    pub fn from_paths(paths: impl IntoIterator<Item = (StatePath, String)>) -> StateLookup {
        let mut seen = BTreeSet::new();
        let mut entries = Vec::new();
        for (path, names) in paths {
            if path.is_empty() || !seen.insert(path.clone()) {
                continue;
            }
            let names: Vec<&str> = names.split('/').collect();
            let parts = path
                .0
                .iter()
                .enumerate()
                .map(|(i, id)| Part {
                    id: id.as_str().to_string(),
                    name: names.get(i).map_or_else(String::new, |n| n.to_string()),
                    content: false,
                })
                .collect();
            entries.push(Entry { path, parts });
        }
        entries.sort_by(|a, b| a.path.cmp(&b.path));
        StateLookup { entries }
    }

    /// Every state: its path, its name and its path of names joined by `/`.
    pub fn states(&self) -> impl Iterator<Item = (&StatePath, &str, String)> {
        self.entries.iter().map(|e| {
            let joined = e.parts.iter().map(|p| p.name.as_str()).collect::<Vec<_>>().join("/");
            (&e.path, e.parts.last().map_or("", |p| p.name.as_str()), joined)
        })
    }

    /// The names of the state at `path`, joined by `/`.
    pub fn names(&self, path: &StatePath) -> Option<String> {
        let i = self.entries.binary_search_by(|e| e.path.cmp(path)).ok()?;
        Some(self.entries[i].parts.iter().map(|p| p.name.as_str()).collect::<Vec<_>>().join("/"))
    }

    fn label(e: &Entry) -> String {
        let names: Vec<&str> = e.parts.iter().map(|p| p.name.as_str()).collect();
        format!("{} [{}]", names.join("/"), e.path)
    }

    /// The one state `text` names: ids from the root, ids below the root, names (or ids, mixed) from or
    /// below the root; failing those, a unique tail of names ending anywhere in the machine.
    pub fn resolve(&self, text: &str) -> Result<StatePath, LookupError> {
        let text = text.trim().trim_end_matches('/');
        let comps: Vec<&str> = text.split('/').map(str::trim).collect();
        if text.is_empty() || comps.iter().any(|c| c.is_empty()) {
            return Err(LookupError::Empty);
        }
        let mut found: Vec<&Entry> = self
            .entries
            .iter()
            .filter(|e| parts_match(&e.parts, &comps) || parts_match(&e.parts[1..], &comps))
            .collect();
        // An exact path of ids wins over names that happen to spell it too.
        if found.len() > 1
            && let Some(exact) = found.iter().find(|e| {
                e.path.to_string() == text || e.path.0[1..].iter().map(StateId::as_str).eq(comps.iter().copied())
            })
        {
            found = vec![*exact];
        }
        if found.is_empty() {
            found = self
                .entries
                .iter()
                .filter(|e| (1..e.parts.len()).any(|i| parts_match(&e.parts[i..], &comps)))
                .collect();
        }
        match found.as_slice() {
            [] => Err(LookupError::NotFound { text: text.to_string(), suggestions: self.closest(text) }),
            [one] => Ok(one.path.clone()),
            many => Err(LookupError::Ambiguous {
                text: text.to_string(),
                matches: many.iter().map(|e| Self::label(e)).collect(),
            }),
        }
    }

    /// Up to three states whose path of names, last name or path of ids is closest to `text`.
    fn closest(&self, text: &str) -> Vec<String> {
        let t = text.to_lowercase();
        let mut scored: Vec<(usize, &Entry)> = self
            .entries
            .iter()
            .map(|e| {
                let names: Vec<&str> = e.parts.iter().map(|p| p.name.as_str()).collect();
                let ids = e.path.to_string();
                let candidates = [
                    names.join("/"),
                    names[1..].join("/"),
                    names.last().copied().unwrap_or_default().to_string(),
                    ids.clone(),
                    ids.split_once('/').map_or(String::new(), |(_, r)| r.to_string()),
                ];
                let d = candidates.iter().filter(|c| !c.is_empty()).map(|c| distance(&t, &c.to_lowercase())).min();
                (d.unwrap_or(usize::MAX), e)
            })
            .collect();
        scored.sort_by_key(|(d, e)| (*d, e.path.clone()));
        // Close enough to be a typo, and nearly as close as the best.
        let limit = (t.chars().count() / 3).max(2);
        let best = scored.first().map_or(usize::MAX, |(d, _)| *d);
        scored
            .into_iter()
            .filter(|(d, _)| *d <= limit && *d <= best.saturating_add(2))
            .take(3)
            .map(|(_, e)| Self::label(e))
            .collect()
    }
}

/// Whether `comps` spell the path `parts` (the state itself last), each component its id or its name;
/// library content roots may be left out, the state itself never.
fn parts_match(parts: &[Part], comps: &[&str]) -> bool {
    let Some((p, rest)) = parts.split_first() else { return comps.is_empty() };
    (p.content && !rest.is_empty() && parts_match(rest, comps))
        || comps.split_first().is_some_and(|(c, more)| (*c == p.name || *c == p.id) && parts_match(rest, more))
}

/// Levenshtein distance over characters.
fn distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != cb)).min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builder::Builder;
    use crate::{State, StateId, StateType};

    fn machine() -> StateMachine {
        let mut root = State::new(StateType::Hierarchy, "bottles");
        root.id = StateId::new("BOTTLE");
        let mut b = Builder::from_machine(StateMachine::new(root));
        for (name, id) in [("Fill the fridge", "FILLUP"), ("Sing a verse", "SINGER")] {
            let mut s = State::new(StateType::Execution, name);
            s.id = StateId::new(id);
            b.add(&b.root(), s).unwrap();
        }
        b.finish()
    }

    #[test]
    fn ids_names_and_mixes_from_or_below_the_root_name_the_same_state() {
        let l = StateLookup::new(&machine());
        let singer = StatePath::parse("BOTTLE/SINGER").unwrap();
        for text in
            ["BOTTLE/SINGER", "SINGER", "bottles/Sing a verse", "Sing a verse", "BOTTLE/Sing a verse", "bottles/SINGER"]
        {
            assert_eq!(l.resolve(text), Ok(singer.clone()), "{text}");
        }
        assert_eq!(l.resolve("BOTTLE"), Ok(StatePath::parse("BOTTLE").unwrap()));
        assert_eq!(l.resolve(" "), Err(LookupError::Empty));
    }

    #[test]
    fn a_wrong_path_gets_the_closest_states_suggested() {
        let l = StateLookup::new(&machine());
        let e = l.resolve("Sing a vers").unwrap_err();
        assert!(
            matches!(&e, LookupError::NotFound { suggestions, .. } if suggestions[0] == "bottles/Sing a verse [BOTTLE/SINGER]"),
            "{e}"
        );
        assert!(e.to_string().contains("did you mean"), "{e}");
        let e = l.resolve("completely different").unwrap_err();
        assert!(matches!(&e, LookupError::NotFound { suggestions, .. } if suggestions.is_empty()), "{e}");
    }

    #[test]
    fn history_paths_resolve_by_ids_or_names() {
        let l = StateLookup::from_paths([
            (StatePath::parse("R/A").unwrap(), "root/Child A".to_string()),
            (StatePath::parse("R/A/B").unwrap(), "root/Child A/inner".to_string()),
        ]);
        assert_eq!(l.resolve("Child A/inner"), Ok(StatePath::parse("R/A/B").unwrap()));
        assert_eq!(l.resolve("R/A"), Ok(StatePath::parse("R/A").unwrap()));
        assert_eq!(l.names(&StatePath::parse("R/A/B").unwrap()).as_deref(), Some("root/Child A/inner"));
    }
}
