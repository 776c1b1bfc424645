//! Checks beyond RAFCON's own rules, for `rafcon validate`: unreachable states, outcomes that would make a
//! container block, scripts that cannot run.

use crate::diagnostic::{Diagnostic, Element};
use crate::ids::{OutcomeId, StateId, StatePath};
use crate::machine::StateMachine;
use crate::rules;
use crate::state::{State, StateKind, StateType};
use std::collections::{HashMap, HashSet, VecDeque};

/// All rule violations (spec 3) and lints of a machine, library contents excluded.
pub fn check_machine(sm: &StateMachine) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    let root_path = sm.root_path();
    rules::check_tree(&sm.root, &root_path, &mut out);
    lint_tree(&sm.root, &root_path, &mut out);
    for d in &mut out {
        if let Some(p) = &d.state_path {
            d.state_names = Some(sm.names_of(p));
        }
    }
    out
}

fn lint_tree(s: &State, path: &StatePath, out: &mut Vec<Diagnostic>) {
    lint_state(s, path, out);
    for c in s.children() {
        lint_tree(c, &path.child(&c.id), out);
    }
}

/// Whether `script` defines a module-level `execute` (a `def`, an assignment or an import of that name).
pub fn script_defines_execute(script: &str) -> bool {
    script.lines().any(|line| {
        let l = line.trim_end();
        if let Some(rest) = l.strip_prefix("def ").or_else(|| l.strip_prefix("async def ")) {
            return rest.trim_start().strip_prefix("execute").is_some_and(|r| r.trim_start().starts_with('('));
        }
        if let Some(rest) = l.strip_prefix("execute") {
            let rest = rest.trim_start();
            return rest.starts_with('=') && !rest.starts_with("==");
        }
        if let Some((_, names)) = l.strip_prefix("from ").and_then(|r| r.split_once(" import ")) {
            return names
                .trim_matches(|c| c == '(' || c == ')')
                .split(',')
                .any(|n| n.split_whitespace().last() == Some("execute"));
        }
        false
    })
}

fn lint_state(s: &State, path: &StatePath, out: &mut Vec<Diagnostic>) {
    // (from_state, from_outcome) pairs that have a transition, looked up per child outcome.
    let connected: HashSet<(&StateId, OutcomeId)> = s
        .container()
        .into_iter()
        .flat_map(|c| c.transitions.values())
        .filter_map(|t| Some((t.from_state.as_ref()?, t.from_outcome?)))
        .collect();
    match &s.kind {
        // RAFCON compat (spec 4.1): such a state loads and runs, and fails when it is reached.
        StateKind::Execution { script } | StateKind::Decider { script } => match script {
            None => out.push(
                Diagnostic::warning(
                    "script-missing",
                    format!("state {} ({:?}) has no script.py: it aborts with a TypeError when it runs", s.id, s.name),
                )
                .at(path)
                .on(Element::Script),
            ),
            Some(src) if !script_defines_execute(src) => out.push(
                Diagnostic::warning(
                    "script-no-execute",
                    format!(
                        "script.py of state {} ({:?}) defines no execute(self, inputs, outputs, gvm) function: it aborts with an AttributeError when it runs",
                        s.id, s.name
                    ),
                )
                .at(path)
                .on(Element::Script),
            ),
            Some(_) => {}
        },
        StateKind::Hierarchy(c) => {
            let start = c.start_transition();
            if start.is_none() && !c.states.is_empty() {
                out.push(
                    Diagnostic::warning(
                        "start-state-missing",
                        format!(
                            "hierarchy state {} ({:?}) has no start state: it waits forever when it runs",
                            s.id, s.name
                        ),
                    )
                    .at(path),
                );
            }
            // Reachability along transitions from the start state.
            let mut reached: HashSet<StateId> = HashSet::new();
            let mut queue: VecDeque<StateId> = VecDeque::new();
            if let Some(to) = start.and_then(|t| t.to_state.clone())
                && to != s.id
            {
                queue.push_back(to);
            }
            // Successors by state, built once: machines with thousands of children in one container exist.
            let mut successors: HashMap<&StateId, Vec<&StateId>> = HashMap::new();
            for t in c.transitions.values() {
                if let (Some(from), Some(to)) = (&t.from_state, &t.to_state) {
                    successors.entry(from).or_default().push(to);
                }
            }
            while let Some(id) = queue.pop_front() {
                if !reached.insert(id.clone()) {
                    continue;
                }
                for to in successors.get(&id).into_iter().flatten() {
                    if **to != s.id && !reached.contains(*to) {
                        queue.push_back((*to).clone());
                    }
                }
            }
            for child in c.states.values() {
                if start.is_some() && !reached.contains(&child.id) {
                    out.push(
                        Diagnostic::warning(
                            "state-unreachable",
                            format!(
                                "state {} ({:?}) is never reached from the start state of {:?}",
                                child.id, child.name, s.name
                            ),
                        )
                        .at(&path.child(&child.id)),
                    );
                } else {
                    unconnected_outcomes(s, child, path, &connected, out);
                }
            }
        }
        StateKind::PreemptiveConcurrency(c) => {
            for child in c.states.values() {
                unconnected_outcomes(s, child, path, &connected, out);
            }
        }
        StateKind::BarrierConcurrency(c) => {
            // Only the decider's transitions are followed at run time.
            if let Some(d) = c.states.get(&StateId::decider()) {
                unconnected_outcomes(s, d, path, &connected, out);
            }
        }
        StateKind::Library(_) => {}
    }
}

/// RAFCON compat (spec 5.5 step 2.8): an ordinary outcome without a transition makes the container wait
/// for one to be created.
fn unconnected_outcomes(
    parent: &State,
    child: &State,
    parent_path: &StatePath,
    connected: &HashSet<(&StateId, OutcomeId)>,
    out: &mut Vec<Diagnostic>,
) {
    for o in child.outcomes.values() {
        if o.id.is_reserved() || connected.contains(&(&child.id, o.id)) {
            continue;
        }
        let kind = match parent.state_type() {
            StateType::Hierarchy => "hierarchy",
            StateType::PreemptiveConcurrency => "preemptive concurrency",
            _ => "barrier concurrency",
        };
        out.push(
            Diagnostic::warning(
                "outcome-unconnected",
                format!(
                    "outcome {} {:?} of state {} ({:?}) has no transition: the {kind} state {:?} blocks when it is taken",
                    o.id, o.name, child.id, child.name, parent.name
                ),
            )
            .at(&parent_path.child(&child.id))
            .on(Element::Outcome(o.id)),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn execute_functions_are_recognised_in_their_common_forms() {
        assert!(script_defines_execute("def execute(self, inputs, outputs, gvm):\n    return 0\n"));
        assert!(script_defines_execute("import time\n\ndef execute (self, i, o, g):\n    pass"));
        assert!(script_defines_execute("from helpers import run as x, execute\n"));
        assert!(script_defines_execute("execute = make_execute()\n"));
        assert!(!script_defines_execute("def executes(self):\n    pass\n"));
        assert!(!script_defines_execute("    def execute(self):\n        pass\n"));
        assert!(!script_defines_execute("# def execute(self, inputs, outputs, gvm):\n"));
    }
}
