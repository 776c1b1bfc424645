//! The validity rules of spec section 3, checked per state. Edits use them to refuse changes that would
//! introduce a violation; `rafcon validate` reports them for whole machines.

use crate::diagnostic::{Diagnostic, Element, Severity};
use crate::fxhash::FxHashMap;
use crate::ids::{OutcomeId, StateId, StatePath};
use crate::state::{DataPort, PortKind, State, StateKind, StateType};
use std::collections::{BTreeMap, HashSet};

/// Checks one state and, if it is a container, its own elements (transitions, data flows, scoped variables
/// and how they refer to the children). Children are not descended into.
pub fn check_state(state: &State, path: &StatePath, out: &mut Vec<Diagnostic>) {
    let mut c = Checker { path, out };
    c.state_itself(state);
    if let Some(container) = state.container() {
        c.container(state, container);
    }
}

/// [`check_state`] for a whole subtree (library contents excluded: a library is checked where it is loaded).
pub fn check_tree(state: &State, path: &StatePath, out: &mut Vec<Diagnostic>) {
    check_state(state, path, out);
    for child in state.children() {
        check_tree(child, &path.child(&child.id), out);
    }
}

struct Checker<'a> {
    path: &'a StatePath,
    out: &'a mut Vec<Diagnostic>,
}

fn quote(s: &State) -> String {
    format!("{} ({:?})", s.id, s.name)
}

/// A value's rendering in a message, cut when it is long (a default may be a list of millions).
fn clipped(repr: String) -> String {
    const MAX: usize = 200;
    match repr.char_indices().nth(MAX) {
        Some((cut, _)) => format!("{}…", &repr[..cut]),
        None => repr,
    }
}

impl Checker<'_> {
    fn push(&mut self, severity: Severity, code: &str, element: Element, message: String) {
        self.out.push(Diagnostic::new(severity, code, message).at(self.path).on(element));
    }

    fn err(&mut self, code: &str, element: Element, message: String) {
        self.push(Severity::Error, code, element, message);
    }

    fn state_itself(&mut self, s: &State) {
        if s.name.is_empty() {
            self.err("state-name-invalid", Element::State, format!("state {} has an empty name", s.id));
        } else if s.name.contains('/') {
            self.err("state-name-invalid", Element::State, format!("state name {:?} contains '/'", s.name));
        }
        for (reserved, name) in [(OutcomeId::ABORTED, "aborted"), (OutcomeId::PREEMPTED, "preempted")] {
            if !s.outcomes.contains_key(&reserved) {
                self.err(
                    "outcome-reserved-missing",
                    Element::Outcome(reserved),
                    format!("state {} lacks the reserved outcome {} {name}", quote(s), reserved),
                );
            }
        }
        let mut names: FxHashMap<&str, OutcomeId> = FxHashMap::default();
        for (id, o) in &s.outcomes {
            if *id != o.id {
                self.err(
                    "outcome-id-mismatch",
                    Element::Outcome(*id),
                    format!("outcome key {id} holds outcome id {}", o.id),
                );
            }
            if o.name.is_empty() {
                self.err(
                    "outcome-name-invalid",
                    Element::Outcome(*id),
                    format!("outcome {id} of state {} has an empty name", quote(s)),
                );
            }
            if let Some(other) = names.insert(&o.name, *id) {
                self.err(
                    "outcome-name-duplicate",
                    Element::Outcome(*id),
                    format!("outcomes {other} and {id} of state {} are both named {:?}", quote(s), o.name),
                );
            }
        }
        let mut ids: FxHashMap<i64, PortKind> = FxHashMap::default();
        for kind in [PortKind::Input, PortKind::Output, PortKind::Scoped] {
            let Some(ports) = s.ports(kind) else { continue };
            let mut names: FxHashMap<&str, i64> = FxHashMap::default();
            for (id, p) in ports {
                let el = Element::Port(kind, *id);
                if *id != p.id {
                    self.err(
                        "port-id-mismatch",
                        el.clone(),
                        format!("{} key {id} holds port id {}", kind.label(), p.id),
                    );
                }
                if let Some(other) = ids.insert(id.0, kind) {
                    self.err(
                        "port-id-duplicate",
                        el.clone(),
                        format!(
                            "port id {id} of state {} is used by an {} and a {}",
                            quote(s),
                            other.label(),
                            kind.label()
                        ),
                    );
                }
                if p.name.is_empty() {
                    self.err(
                        "port-name-invalid",
                        el.clone(),
                        format!("{} {id} of state {} has an empty name", kind.label(), quote(s)),
                    );
                }
                if let Some(other) = names.insert(&p.name, id.0) {
                    self.err(
                        "port-name-duplicate",
                        el.clone(),
                        format!("{}s {other} and {id} of state {} are both named {:?}", kind.label(), quote(s), p.name),
                    );
                }
                self.port_type(s, kind, p);
            }
        }
        if let StateKind::Library(l) = &s.kind
            && let Some(content) = &l.content
        {
            if content.outcomes != s.outcomes {
                self.err(
                    "library-interface-changed",
                    Element::Library,
                    format!("library state {} must have the outcomes of its library {}", quote(s), l.reference()),
                );
            }
            if content.input_data_ports != s.input_data_ports || content.output_data_ports != s.output_data_ports {
                self.err(
                    "library-interface-changed",
                    Element::Library,
                    format!("library state {} must have the data ports of its library {}", quote(s), l.reference()),
                );
            }
        }
    }

    fn port_type(&mut self, s: &State, kind: PortKind, p: &DataPort) {
        let el = Element::Port(kind, p.id);
        if !p.data_type.is_resolvable() {
            self.err(
                "data-type-unknown",
                el,
                format!(
                    "{} {:?} of state {} has the unknown data type {:?}",
                    kind.label(),
                    p.name,
                    quote(s),
                    p.data_type.name()
                ),
            );
            return;
        }
        // A `$name` default of an input is a global variable reference, resolved when the state runs.
        let gvm_ref = matches!(&p.default_value, crate::Value::Str(v) if kind == PortKind::Input && v.len() > 1 && v.starts_with('$'));
        if !gvm_ref && p.default_value.fits_type(&p.data_type) == Some(false) {
            self.push(
                Severity::Warning,
                "default-type-mismatch",
                el,
                format!(
                    "default value {} of {} {:?} of state {} is not of type {}",
                    clipped(p.default_value.repr()),
                    kind.label(),
                    p.name,
                    quote(s),
                    p.data_type
                ),
            );
        }
    }

    fn container(&mut self, s: &State, c: &crate::Container) {
        let st = s.state_type();
        for (id, child) in &c.states {
            if *id != child.id {
                self.err(
                    "child-id-mismatch",
                    Element::Child(id.clone()),
                    format!("child key {id} holds state id {}", child.id),
                );
            }
            if child.id == s.id {
                self.err(
                    "state-id-clash",
                    Element::Child(id.clone()),
                    format!("child {} has the id of its parent {}", quote(child), quote(s)),
                );
            }
        }
        // RAFCON compat: a DeciderState is an ExecutionState with the decider's extras; only the child
        // `unique_decider_state_id` of a barrier state decides, a DeciderState elsewhere runs as a script state.
        if st == StateType::BarrierConcurrency {
            match c.states.get(&StateId::decider()) {
                Some(d) if d.state_type() == StateType::Decider => {}
                _ => self.err(
                    "decider-missing",
                    Element::State,
                    format!("barrier concurrency state {} has no decider child {}", quote(s), StateId::DECIDER),
                ),
            }
        }
        self.transitions(s, c);
        self.data_flows(s, c);
    }

    fn transitions(&mut self, s: &State, c: &crate::Container) {
        let st = s.state_type();
        let mut starts = 0;
        let mut sources: FxHashMap<(Option<StateId>, Option<OutcomeId>), crate::TransitionId> = FxHashMap::default();
        for (id, t) in &c.transitions {
            let el = Element::Transition(*id);
            let what = format!("transition {id} of {}", quote(s));
            if *id != t.id {
                self.err(
                    "transition-id-mismatch",
                    el.clone(),
                    format!("transition key {id} holds transition id {}", t.id),
                );
            }
            if t.from_state.is_none() {
                if t.from_outcome.is_some() {
                    self.err(
                        "transition-source-invalid",
                        el.clone(),
                        format!("{what} has an outcome but no source state"),
                    );
                    continue;
                }
                starts += 1;
                if st.is_concurrency() {
                    self.err(
                        "start-transition-in-concurrency",
                        el.clone(),
                        format!("{what}: concurrency states have no start transition"),
                    );
                }
                if starts > 1 {
                    self.err("start-transition-duplicate", el.clone(), format!("{what} is a second start transition"));
                }
            } else if let Some(from) = &t.from_state {
                if *from == s.id {
                    self.err("transition-source-invalid", el.clone(), format!("{what} starts at the container itself"));
                    continue;
                }
                let Some(child) = c.states.get(from) else {
                    self.err(
                        "transition-source-missing",
                        el.clone(),
                        format!("{what} starts at {from}, which is not a child"),
                    );
                    continue;
                };
                match t.from_outcome {
                    None => {
                        self.err(
                            "transition-source-invalid",
                            el.clone(),
                            format!("{what} starts at {} without an outcome", quote(child)),
                        );
                        continue;
                    }
                    Some(o) if !child.outcomes.contains_key(&o) => {
                        self.err(
                            "transition-outcome-missing",
                            el.clone(),
                            format!("{what}: {o} is not an outcome of {}", quote(child)),
                        );
                        continue;
                    }
                    _ => {}
                }
            }
            if let Some(prev) = sources.insert((t.from_state.clone(), t.from_outcome), *id)
                && t.from_state.is_some()
            {
                self.err(
                    "transition-duplicate-source",
                    el.clone(),
                    format!(
                        "{what} and transition {prev} both start at outcome {:?} of {:?}",
                        t.from_outcome, t.from_state
                    ),
                );
            }
            // Target.
            let Some(to) = &t.to_state else {
                self.err("transition-target-invalid", el.clone(), format!("{what} has no target state"));
                continue;
            };
            if *to == s.id {
                match t.to_outcome {
                    Some(o) if s.outcomes.contains_key(&o) => {}
                    Some(o) => {
                        self.err(
                            "transition-target-invalid",
                            el.clone(),
                            format!("{what}: {o} is not an outcome of {}", quote(s)),
                        );
                        continue;
                    }
                    None => {
                        self.err(
                            "transition-target-invalid",
                            el.clone(),
                            format!("{what} targets its container without an outcome"),
                        );
                        continue;
                    }
                }
            } else {
                if !c.states.contains_key(to) {
                    self.err(
                        "transition-target-missing",
                        el.clone(),
                        format!("{what} targets {to}, which is not a child"),
                    );
                    continue;
                }
                if t.to_outcome.is_some() {
                    self.err(
                        "transition-target-invalid",
                        el.clone(),
                        format!("{what} targets child {to} but also names an outcome"),
                    );
                    continue;
                }
            }
            match st {
                StateType::PreemptiveConcurrency if *to != s.id => {
                    self.err(
                        "transition-target-invalid",
                        el.clone(),
                        format!(
                            "{what}: in a preemptive concurrency state transitions must end in the container's outcomes"
                        ),
                    );
                }
                StateType::BarrierConcurrency => {
                    let from_decider = t.from_state.as_ref().is_some_and(|f| f.is_decider());
                    let reserved_pair = t.from_outcome.is_some_and(|o| o.is_reserved())
                        && t.to_outcome.is_some_and(|o| o.is_reserved())
                        && *to == s.id;
                    if from_decider && *to != s.id {
                        self.err(
                            "transition-target-invalid",
                            el.clone(),
                            format!("{what}: the decider's transitions must end in the container's outcomes"),
                        );
                    } else if !from_decider && t.from_state.is_some() && !to.is_decider() && !reserved_pair {
                        self.err(
                            "transition-target-invalid",
                            el.clone(),
                            format!("{what}: in a barrier concurrency state children connect to the decider (only aborted/preempted may go to the container's aborted/preempted)"),
                        );
                    }
                }
                _ => {}
            }
        }
    }

    /// The port at one end of a data flow, or `None` after reporting why there is none. A source is the
    /// container's input or scoped variable, or a child's output; a target the container's output or scoped
    /// variable, or a child's input.
    #[allow(clippy::too_many_arguments)]
    fn flow_end<'s>(
        &mut self,
        s: &'s State,
        c: &'s crate::Container,
        el: &Element,
        what: &str,
        state: &StateId,
        key: crate::DataPortId,
        end: End,
    ) -> Option<(PortKind, &'s DataPort)> {
        let (verb, wrong_own, child_kind, code) = match end {
            End::Source => ("starts", PortKind::Output, PortKind::Output, "data-flow-source-invalid"),
            End::Target => ("ends", PortKind::Input, PortKind::Input, "data-flow-target-invalid"),
        };
        if *state == s.id {
            return match s.port(key) {
                Some((k, _)) if k == wrong_own => {
                    self.err(code, el.clone(), format!("{what} {verb} at the container's own {} {key}", k.label()));
                    None
                }
                Some(found) => Some(found),
                None => {
                    self.err(
                        "data-flow-dangling",
                        el.clone(),
                        format!("{what} {verb} at port {key} which {} does not have", quote(s)),
                    );
                    None
                }
            };
        }
        let Some(child) = c.states.get(state) else {
            self.err("data-flow-dangling", el.clone(), format!("{what} {verb} at {state}, which is not a child"));
            return None;
        };
        match child.ports(child_kind).and_then(|m| m.get(&key)) {
            Some(p) => Some((child_kind, p)),
            None => {
                let code = if child.port(key).is_some() { code } else { "data-flow-dangling" };
                self.err(
                    code,
                    el.clone(),
                    format!("{what} {verb} at {key} of {}, which is not an {}", quote(child), child_kind.label()),
                );
                None
            }
        }
    }

    /// RAFCON compat (spec 2.10, 3.5): RAFCON attaches data flows without checks when it loads a machine, so
    /// a broken data flow is a warning that says what it does at run time; edits refuse to add one all the
    /// same (they refuse every new diagnostic).
    fn data_flows(&mut self, s: &State, c: &crate::Container) {
        let first = self.out.len();
        self.data_flow_rules(s, c);
        for d in &mut self.out[first..] {
            if d.code != "data-flow-id-mismatch" {
                d.severity = Severity::Warning;
            }
        }
    }

    fn data_flow_rules(&mut self, s: &State, c: &crate::Container) {
        let mut seen: HashSet<(StateId, i64, StateId, i64), crate::fxhash::FxBuildHasher> = Default::default();
        for (id, f) in &c.data_flows {
            let el = Element::DataFlow(*id);
            let what = format!("data flow {id} of {}", quote(s));
            if *id != f.id {
                self.err(
                    "data-flow-id-mismatch",
                    el.clone(),
                    format!("data flow key {id} holds data flow id {}", f.id),
                );
            }
            let into_output = f.to_state == s.id && s.output_data_ports.contains_key(&f.to_key);
            // RAFCON compat (spec 5.4): such a source is looked up among the children when it offers no value.
            let aborts = into_output
                && !c.states.contains_key(&f.from_state)
                && !(f.from_state == s.id
                    && (s.input_data_ports.contains_key(&f.from_key) || c.scoped_variables.contains_key(&f.from_key)));
            let effect = if aborts {
                format!(": {} aborts with a KeyError when it computes its outputs", quote(s))
            } else {
                ": it delivers nothing".to_string()
            };
            let Some(source) = self.flow_end(s, c, &el, &what, &f.from_state, f.from_key, End::Source) else {
                self.add_effect(&effect);
                continue;
            };
            let Some(target) = self.flow_end(s, c, &el, &what, &f.to_state, f.to_key, End::Target) else {
                self.add_effect(&effect);
                continue;
            };
            if f.from_state == f.to_state && f.from_key == f.to_key {
                self.err("data-flow-self", el.clone(), format!("{what} connects a port to itself"));
                continue;
            }
            if source.0 == PortKind::Scoped && target.0 == PortKind::Scoped {
                self.err(
                    "data-flow-scoped-to-scoped",
                    el.clone(),
                    format!("{what} connects two scoped variables: it delivers nothing"),
                );
                continue;
            }
            if !seen.insert((f.from_state.clone(), f.from_key.0, f.to_state.clone(), f.to_key.0)) {
                self.err(
                    "data-flow-duplicate",
                    el.clone(),
                    format!("{what} duplicates another data flow between the same ports"),
                );
                continue;
            }
            if source.1.data_type.flows_into(&target.1.data_type) == Some(false) {
                self.push(
                    Severity::Warning,
                    "data-flow-type-mismatch",
                    el.clone(),
                    format!(
                        "{what} carries {} ({:?}) into {} ({:?}): the types cannot match",
                        source.1.data_type, source.1.name, target.1.data_type, target.1.name
                    ),
                );
            }
        }
    }
}

impl Checker<'_> {
    /// Appends what a broken data flow does at run time to the diagnostic just reported.
    fn add_effect(&mut self, effect: &str) {
        if let Some(d) = self.out.last_mut() {
            d.message.push_str(effect);
        }
    }
}

/// Which end of a data flow is checked.
#[derive(Clone, Copy)]
enum End {
    Source,
    Target,
}

/// Diagnostics of `after` that `before` did not have (by code, state path and element).
pub fn new_violations(before: &[Diagnostic], after: Vec<Diagnostic>) -> Vec<Diagnostic> {
    let mut old: BTreeMap<String, usize> = BTreeMap::new();
    for d in before {
        *old.entry(format!("{:?}", d.identity())).or_default() += 1;
    }
    after
        .into_iter()
        .filter(|d| {
            let k = format!("{:?}", d.identity());
            match old.get_mut(&k) {
                Some(n) if *n > 0 => {
                    *n -= 1;
                    false
                }
                _ => true,
            }
        })
        .collect()
}
