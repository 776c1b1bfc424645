//! Grouping children into a new hierarchy state, and ungrouping a hierarchy state into its parent, with
//! every transition and data flow that crosses the boundary reconnected.

use super::{EditError, container_mut, fresh_id, refuse};
use crate::Edit;
use crate::ids::{DataFlowId, DataPortId, OutcomeId, StateId, StatePath, TransitionId};
use crate::machine::StateMachine;
use crate::state::{
    Container, DataFlow, DataPort, Outcome, PortKind, State, StateKind, StateType, Transition, reserved_outcomes,
};
use std::collections::{BTreeMap, HashMap, HashSet};
use std::sync::Arc;

/// A port end of a data flow.
type End = (StateId, DataPortId);

fn unique_name(taken: &mut HashSet<String>, base: &str) -> String {
    let mut name = base.to_string();
    let mut n = 1;
    while taken.contains(&name) {
        name = format!("{base}_{n}");
        n += 1;
    }
    taken.insert(name.clone());
    name
}

pub(super) fn group(
    sm: &mut StateMachine,
    container: StatePath,
    ids: Vec<StateId>,
    scoped: Vec<DataPortId>,
    new_id: Option<StateId>,
    name: Option<String>,
) -> Result<Edit, EditError> {
    let cs = sm.state(&container)?;
    let own = cs.id.clone();
    let Some(c) = cs.container() else { return refuse(format!("state {container} is not a container state")) };
    let mut set: Vec<StateId> = Vec::new();
    for id in &ids {
        if id.is_decider() {
            return refuse("the decider of a barrier concurrency state cannot be grouped");
        }
        if !c.states.contains_key(id) {
            return refuse(format!("{id} is not a child of {container}"));
        }
        if !set.contains(id) {
            set.push(id.clone());
        }
    }
    if set.is_empty() {
        return refuse("nothing to group: name at least one child state");
    }
    for sv in &scoped {
        if !c.scoped_variables.contains_key(sv) {
            return refuse(format!("{container} has no scoped variable {sv}"));
        }
    }
    let gid = match new_id {
        Some(id) if id == own || c.states.contains_key(&id) => {
            return refuse(format!("state id {id} is already taken in {container}"));
        }
        Some(id) => id,
        None => fresh_id(&own, &|id| c.states.contains_key(id)),
    };
    let in_set = |id: &StateId| set.contains(id);
    let inside_end = |(s, k): &End| in_set(s) || (*s == own && scoped.contains(k));

    let mut g = State::new(StateType::Hierarchy, name.clone().unwrap_or_else(|| "Group".into()));
    g.id = gid.clone();
    g.outcomes = reserved_outcomes();
    let mut gc = Container::default();
    let mut nc = Container { transitions: BTreeMap::new(), data_flows: BTreeMap::new(), ..c.clone() };
    nc.states.clear();
    let mut inserted = false;
    for (id, child) in &c.states {
        if in_set(id) {
            gc.states.insert(id.clone(), child.clone());
            if !inserted {
                nc.states.insert(gid.clone(), Arc::new(State::new(StateType::Hierarchy, "placeholder")));
                inserted = true;
            }
        } else {
            nc.states.insert(id.clone(), child.clone());
        }
    }
    for sv in &scoped {
        if let Some(p) = nc.scoped_variables.remove(sv) {
            gc.scoped_variables.insert(*sv, p);
        }
    }
    // The moved scoped variables take part in choosing new port ids.
    g.kind = StateKind::Hierarchy(Container { scoped_variables: gc.scoped_variables.clone(), ..Default::default() });

    // Transitions.
    let mut outcome_names: HashSet<String> = g.outcomes.values().map(|o| o.name.clone()).collect();
    let mut exits: HashMap<(Option<StateId>, Option<OutcomeId>), OutcomeId> = HashMap::new();
    let mut inner_t: Vec<Transition> = Vec::new();
    for t in c.transitions.values() {
        let from_in = t.from_state.as_ref().is_some_and(in_set);
        let to_in = t.to_state.as_ref().is_some_and(in_set);
        match (from_in, to_in) {
            (true, true) => inner_t.push(t.clone()),
            (false, true) => {
                // Entering the group: the group's start state is the first child entered.
                if !inner_t.iter().any(Transition::is_start) {
                    inner_t.push(Transition {
                        id: TransitionId(0),
                        from_state: None,
                        from_outcome: None,
                        to_state: t.to_state.clone(),
                        to_outcome: None,
                    });
                }
                nc.transitions.insert(t.id, Transition { to_state: Some(gid.clone()), ..t.clone() });
            }
            (true, false) => {
                let target = (t.to_state.clone(), t.to_outcome);
                let k = match exits.get(&target) {
                    Some(k) => *k,
                    None => {
                        let k = match t.to_outcome {
                            Some(o) if o.is_reserved() && t.to_state.as_ref() == Some(&own) => o,
                            _ => {
                                let src_name = t
                                    .from_state
                                    .as_ref()
                                    .and_then(|f| c.states.get(f))
                                    .and_then(|s| t.from_outcome.and_then(|o| s.outcomes.get(&o)))
                                    .map(|o| o.name.clone())
                                    .unwrap_or_else(|| "outcome".into());
                                let id = g.new_outcome_id();
                                let name = unique_name(&mut outcome_names, &src_name);
                                g.outcomes.insert(id, Outcome { id, name });
                                id
                            }
                        };
                        exits.insert(target.clone(), k);
                        nc.transitions.insert(
                            t.id,
                            Transition {
                                id: t.id,
                                from_state: Some(gid.clone()),
                                from_outcome: Some(k),
                                to_state: t.to_state.clone(),
                                to_outcome: t.to_outcome,
                            },
                        );
                        k
                    }
                };
                inner_t.push(Transition {
                    id: TransitionId(0),
                    from_state: t.from_state.clone(),
                    from_outcome: t.from_outcome,
                    to_state: Some(gid.clone()),
                    to_outcome: Some(k),
                });
            }
            (false, false) => {
                nc.transitions.insert(t.id, t.clone());
            }
        }
    }
    // Keep the ids of moved transitions where they are free, number the new ones.
    for t in inner_t {
        let id = if t.id.0 > 0 && !gc.transitions.contains_key(&t.id) { t.id } else { gc.new_transition_id() };
        gc.transitions.insert(id, Transition { id, ..t });
    }

    // Data flows.
    let port_of = |(s, k): &End| -> Option<DataPort> {
        if *s == own {
            cs.port(*k).map(|(_, p)| p.clone())
        } else {
            c.states.get(s).and_then(|st| st.port(*k)).map(|(_, p)| p.clone())
        }
    };
    let mut port_names: HashMap<PortKind, HashSet<String>> = HashMap::new();
    let mut g_inputs: HashMap<End, DataPortId> = HashMap::new();
    let mut g_outputs: HashMap<End, DataPortId> = HashMap::new();
    let mut inner_f: Vec<DataFlow> = Vec::new();
    let relabel = |(s, k): End| -> End { if s == own { (gid.clone(), k) } else { (s, k) } };
    for f in c.data_flows.values() {
        let from: End = (f.from_state.clone(), f.from_key);
        let to: End = (f.to_state.clone(), f.to_key);
        match (inside_end(&from), inside_end(&to)) {
            (true, true) => {
                let (fs, fk) = relabel(from);
                let (ts, tk) = relabel(to);
                inner_f.push(DataFlow { id: f.id, from_state: fs, from_key: fk, to_state: ts, to_key: tk });
            }
            (false, true) => {
                let first = !g_inputs.contains_key(&from);
                let pid = match g_inputs.get(&from) {
                    Some(p) => *p,
                    None => {
                        let proto = port_of(&to).or_else(|| port_of(&from));
                        let id = g.new_port_id();
                        let base = proto.as_ref().map(|p| p.name.clone()).unwrap_or_else(|| "input".into());
                        let name = unique_name(port_names.entry(PortKind::Input).or_default(), &base);
                        let (data_type, default_value) = proto
                            .map(|p| (p.data_type, p.default_value))
                            .unwrap_or((crate::DataType::object(), crate::Value::None));
                        g.input_data_ports.insert(id, DataPort { id, name, data_type, default_value });
                        g_inputs.insert(from.clone(), id);
                        id
                    }
                };
                if first {
                    nc.data_flows.insert(
                        f.id,
                        DataFlow {
                            id: f.id,
                            from_state: f.from_state.clone(),
                            from_key: f.from_key,
                            to_state: gid.clone(),
                            to_key: pid,
                        },
                    );
                }
                let (ts, tk) = relabel(to);
                inner_f.push(DataFlow {
                    id: DataFlowId(0),
                    from_state: gid.clone(),
                    from_key: pid,
                    to_state: ts,
                    to_key: tk,
                });
            }
            (true, false) => {
                let pid = match g_outputs.get(&from) {
                    Some(p) => *p,
                    None => {
                        let proto = port_of(&from);
                        let id = g.new_port_id();
                        let base = proto.as_ref().map(|p| p.name.clone()).unwrap_or_else(|| "output".into());
                        let name = unique_name(port_names.entry(PortKind::Output).or_default(), &base);
                        let (data_type, default_value) = proto
                            .map(|p| (p.data_type, p.default_value))
                            .unwrap_or((crate::DataType::object(), crate::Value::None));
                        g.output_data_ports.insert(id, DataPort { id, name, data_type, default_value });
                        g_outputs.insert(from.clone(), id);
                        let (fs, fk) = relabel(from);
                        inner_f.push(DataFlow {
                            id: DataFlowId(0),
                            from_state: fs,
                            from_key: fk,
                            to_state: gid.clone(),
                            to_key: id,
                        });
                        id
                    }
                };
                nc.data_flows.insert(
                    f.id,
                    DataFlow {
                        id: f.id,
                        from_state: gid.clone(),
                        from_key: pid,
                        to_state: f.to_state.clone(),
                        to_key: f.to_key,
                    },
                );
            }
            (false, false) => {
                nc.data_flows.insert(f.id, f.clone());
            }
        }
    }
    for f in inner_f {
        let id = if f.id.0 > 0 && !gc.data_flows.contains_key(&f.id) { f.id } else { gc.new_data_flow_id() };
        gc.data_flows.insert(id, DataFlow { id, ..f });
    }
    g.kind = StateKind::Hierarchy(gc);
    if let Some(slot) = nc.states.get_mut(&gid) {
        *slot = Arc::new(g);
    }
    let cm = container_mut(sm, &container)?;
    *cm = nc;
    Ok(Edit::Group { container, states: set, scoped_variables: scoped, new_state_id: Some(gid), name })
}

pub(super) fn ungroup(sm: &mut StateMachine, path: StatePath) -> Result<Edit, EditError> {
    let Some(parent) = path.parent() else { return refuse("the root state cannot be ungrouped") };
    let cs = sm.state(&parent)?;
    let own = cs.id.clone();
    let Some(c) = cs.container() else { return refuse(format!("state {parent} is not a container state")) };
    let gid = path.last().cloned().ok_or(crate::PathError::Empty)?;
    let Some(g) = c.states.get(&gid) else { return refuse(format!("{gid} is not a child of {parent}")) };
    let Some(gc) = (match &g.kind {
        StateKind::Hierarchy(gc) => Some(gc),
        _ => None,
    }) else {
        return refuse(format!("only hierarchy states can be ungrouped; {path} is a {}", g.state_type().class_name()));
    };

    // Children move up; ids that clash in the parent are re-drawn.
    let mut rename: HashMap<StateId, StateId> = HashMap::new();
    let taken = |id: &StateId| c.states.contains_key(id) && *id != gid;
    for id in gc.states.keys() {
        if taken(id) || *id == own || *id == gid {
            let new = fresh_id(&own, &|x| c.states.contains_key(x) || gc.states.contains_key(x));
            rename.insert(id.clone(), new);
        }
    }
    let child = |id: &StateId| rename.get(id).cloned().unwrap_or_else(|| id.clone());

    let mut nc = Container {
        states: Default::default(),
        transitions: BTreeMap::new(),
        data_flows: BTreeMap::new(),
        scoped_variables: c.scoped_variables.clone(),
    };
    for (id, s) in &c.states {
        if *id == gid {
            for (cid, cst) in &gc.states {
                let new_id = child(cid);
                let st = if new_id != *cid {
                    let mut copy = State::clone(cst);
                    let old = copy.id.clone();
                    copy.id = new_id.clone();
                    super::rename_self_references(&mut copy, &old);
                    Arc::new(copy)
                } else {
                    cst.clone()
                };
                nc.states.insert(new_id, st);
            }
        } else {
            nc.states.insert(id.clone(), s.clone());
        }
    }

    // Scoped variables move up; ids and names that clash are changed.
    let mut sv_map: HashMap<DataPortId, DataPortId> = HashMap::new();
    let mut sv_names: HashSet<String> = nc.scoped_variables.values().map(|p| p.name.clone()).collect();
    for (id, p) in &gc.scoped_variables {
        let used = |x: &DataPortId| cs.port(*x).is_some() || nc.scoped_variables.contains_key(x);
        let new_id = if used(id) {
            let mut n = DataPortId(0);
            while used(&n) {
                n = DataPortId(n.0 + 1);
            }
            n
        } else {
            *id
        };
        let name = unique_name(&mut sv_names, &p.name);
        nc.scoped_variables.insert(new_id, DataPort { id: new_id, name, ..p.clone() });
        sv_map.insert(*id, new_id);
    }

    // Transitions: what leaves the group's outcome k in the parent.
    let exit_of = |k: OutcomeId| -> Option<(Option<StateId>, Option<OutcomeId>)> {
        c.transitions
            .values()
            .find(|t| t.from_state.as_ref() == Some(&gid) && t.from_outcome == Some(k))
            .map(|t| (t.to_state.clone(), t.to_outcome))
    };
    let resolve_exit = |k: OutcomeId| -> Option<(Option<StateId>, Option<OutcomeId>)> {
        exit_of(k).or_else(|| if k.is_reserved() { Some((Some(own.clone()), Some(k))) } else { None })
    };
    let entry: Option<(Option<StateId>, Option<OutcomeId>)> = gc.start_transition().and_then(|t| match &t.to_state {
        Some(to) if *to == gid => t.to_outcome.and_then(resolve_exit),
        Some(to) => Some((Some(child(to)), None)),
        None => None,
    });
    let mut new_t: Vec<Transition> = Vec::new();
    for t in c.transitions.values() {
        if t.from_state.as_ref() == Some(&gid) {
            continue;
        }
        if t.to_state.as_ref() == Some(&gid) {
            if let Some((to_state, to_outcome)) = &entry {
                new_t.push(Transition { to_state: to_state.clone(), to_outcome: *to_outcome, ..t.clone() });
            }
            continue;
        }
        new_t.push(t.clone());
    }
    for t in new_t {
        nc.transitions.insert(t.id, t);
    }
    for t in gc.transitions.values() {
        if t.is_start() {
            continue;
        }
        let from_state = t.from_state.as_ref().map(child);
        let target = match &t.to_state {
            Some(to) if *to == gid => t.to_outcome.and_then(resolve_exit),
            Some(to) => Some((Some(child(to)), None)),
            None => None,
        };
        if let Some((to_state, to_outcome)) = target {
            let id = nc.new_transition_id();
            nc.transitions
                .insert(id, Transition { id, from_state, from_outcome: t.from_outcome, to_state, to_outcome });
        }
    }

    // Data flows: the group's ports are bridged.
    let outer_sources = |p: DataPortId| -> Vec<End> {
        c.data_flows
            .values()
            .filter(|f| f.to_state == gid && f.to_key == p)
            .map(|f| (f.from_state.clone(), f.from_key))
            .collect()
    };
    let outer_targets = |p: DataPortId| -> Vec<End> {
        c.data_flows
            .values()
            .filter(|f| f.from_state == gid && f.from_key == p)
            .map(|f| (f.to_state.clone(), f.to_key))
            .collect()
    };
    for f in c.data_flows.values() {
        if f.from_state != gid && f.to_state != gid {
            nc.data_flows.insert(f.id, f.clone());
        }
    }
    let mut seen: HashSet<(End, End)> =
        nc.data_flows.values().map(|f| ((f.from_state.clone(), f.from_key), (f.to_state.clone(), f.to_key))).collect();
    for f in gc.data_flows.values() {
        let sources: Vec<End> = if f.from_state == gid {
            if let Some(sv) = sv_map.get(&f.from_key) { vec![(own.clone(), *sv)] } else { outer_sources(f.from_key) }
        } else {
            vec![(child(&f.from_state), f.from_key)]
        };
        let targets: Vec<End> = if f.to_state == gid {
            if let Some(sv) = sv_map.get(&f.to_key) { vec![(own.clone(), *sv)] } else { outer_targets(f.to_key) }
        } else {
            vec![(child(&f.to_state), f.to_key)]
        };
        for s in &sources {
            for t in &targets {
                let is_sv = |e: &End| e.0 == own && nc.scoped_variables.contains_key(&e.1);
                if (is_sv(s) && is_sv(t)) || s == t || !seen.insert((s.clone(), t.clone())) {
                    continue;
                }
                let id = nc.new_data_flow_id();
                nc.data_flows.insert(
                    id,
                    DataFlow { id, from_state: s.0.clone(), from_key: s.1, to_state: t.0.clone(), to_key: t.1 },
                );
            }
        }
    }
    *container_mut(sm, &parent)? = nc;
    Ok(Edit::Ungroup { path })
}
