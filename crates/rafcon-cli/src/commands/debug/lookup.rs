//! State paths in `rafcon debug`: the PATH arguments resolved as every command resolves typed paths
//! ([`StateLookup`]), and the names of states for the readable lines, looked up once per machine.

use super::grammar::CommandError;
use rafcon_model::{StateLookup, StateMachine, StatePath};
use std::collections::HashMap;

/// Every state of the machine (library contents included) with its path of names, for resolving the
/// PATH arguments and naming states in the output.
pub(super) struct StateIndex {
    /// Path → (name, names joined by `/`).
    names: HashMap<StatePath, (String, String)>,
    lookup: StateLookup,
}

impl StateIndex {
    pub(super) fn new(sm: &StateMachine) -> StateIndex {
        let lookup = StateLookup::new(sm);
        let names = lookup.states().map(|(p, name, joined)| (p.clone(), (name.to_string(), joined))).collect();
        StateIndex { names, lookup }
    }

    pub(super) fn name(&self, path: &StatePath) -> &str {
        self.names.get(path).map_or("?", |(n, _)| n.as_str())
    }

    pub(super) fn names(&self, path: &StatePath) -> &str {
        self.names.get(path).map_or("?", |(_, n)| n.as_str())
    }

    /// `Check [ROOT/A/CHECK]`.
    pub(super) fn label(&self, path: &StatePath) -> String {
        format!("{} [{path}]", self.name(path))
    }

    /// Resolves a PATH argument as every command does ([`StateLookup`]).
    pub(super) fn resolve(&self, text: &str) -> Result<StatePath, CommandError> {
        self.lookup.resolve(text).map_err(CommandError::Path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rafcon_model::LookupError;
    use rafcon_model::StateType;
    use rafcon_model::builder::Builder;

    /// root → Init, Counter (a hierarchy with Count and Check), Report; Count also at the root.
    fn machine() -> StateMachine {
        let mut b = Builder::new(StateType::Hierarchy, "debugged");
        let root = b.root();
        for n in ["Init", "Report", "Count"] {
            let _ = b.state(&root, StateType::Execution, n);
        }
        if let Ok(h) = b.state(&root, StateType::Hierarchy, "Counter") {
            let _ = b.state(&h, StateType::Execution, "Count");
            let _ = b.state(&h, StateType::Execution, "Check");
        }
        b.finish()
    }

    fn names_of(idx: &StateIndex, r: Result<StatePath, CommandError>) -> Result<String, String> {
        r.map(|p| idx.names(&p).to_string()).map_err(|e| e.to_string())
    }

    #[test]
    fn paths_resolve_by_ids_names_and_unique_names_anywhere() {
        let sm = machine();
        let idx = StateIndex::new(&sm);
        let check = idx.resolve("Counter/Check").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(idx.names(&check), "debugged/Counter/Check");
        // the same state by ids from the root, by ids below the root, with the root's name, or alone
        let below: Vec<&str> = check.ids()[1..].iter().map(|i| i.as_str()).collect();
        assert_eq!(idx.resolve(&check.to_string()).ok(), Some(check.clone()));
        assert_eq!(idx.resolve(&below.join("/")).ok(), Some(check.clone()));
        assert_eq!(idx.resolve("debugged/Counter/Check").ok(), Some(check.clone()));
        assert_eq!(idx.resolve("Check").ok(), Some(check.clone()));
        assert_eq!(names_of(&idx, idx.resolve("Count")), Ok("debugged/Count".into()), "from the root first");
    }

    #[test]
    fn unknown_and_ambiguous_paths_are_named_in_the_error() {
        let sm = machine();
        let idx = StateIndex::new(&sm);
        let e = idx.resolve("Counter/Nope").err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("no state matches \"Counter/Nope\""), "{e}");
        assert!(matches!(idx.resolve("a//b"), Err(CommandError::Path(LookupError::Empty))));
        let mut b = Builder::from_machine(sm);
        let root = b.root();
        let _ = b.state(&root, StateType::Execution, "Init");
        let sm = b.finish();
        let idx = StateIndex::new(&sm);
        let e = idx.resolve("Init").err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("matches several states") && e.matches("debugged/Init").count() == 2, "{e}");
    }
}
