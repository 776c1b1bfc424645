//! Grouping children into a new hierarchy state, and ungrouping a hierarchy state into its parent, with
//! every transition and data flow that crosses the boundary reconnected — RAFCON compat (spec 4.3,
//! `ContainerState.group_states` / `ungroup_state` of 2.5.2): the same new ports, outcomes and connections,
//! kept and new ids as RAFCON gives them (new transition and data flow ids drawn from its process-wide
//! counters, [`IdCounters`]). Where RAFCON fails half-way (an id it re-adds is still taken), the edit is
//! refused and nothing changes.

use super::access::{container_mut, fresh_id, refuse, rename_self_references};
use super::kinds::Edit;
use super::kinds::{EditError, IdCounters};
use crate::ids::{DataFlowId, DataPortId, OutcomeId, StateId, StatePath, TransitionId};
use crate::machine::StateMachine;
use crate::state::{Container, DataFlow, DataPort, Outcome, State, StateKind, StateType, Transition, smallest_free};
use std::collections::BTreeMap;
use std::sync::Arc;

/// A port end of a data flow.
type End = (StateId, DataPortId);

/// RAFCON's `create_name`: `name`, else `name_0`, `name_1`, … — the first not in `used`.
fn create_name(name: &str, used: &[String]) -> String {
    let mut candidate = name.to_string();
    let mut n = 0;
    while used.contains(&candidate) {
        candidate = format!("{name}_{n}");
        n += 1;
    }
    candidate
}

/// RAFCON's `generate_transition_id` / `generate_data_flow_id` as a container uses them: the counter goes
/// up until it names an id the container does not hold.
fn draw<K: Ord, V>(counter: &mut u64, taken: &BTreeMap<K, V>, key: impl Fn(i64) -> K) -> i64 {
    loop {
        *counter += 1;
        let id = *counter as i64;
        if !taken.contains_key(&key(id)) {
            return id;
        }
    }
}

/// The counters to draw from: the ones given (RAFCON's process-wide counters) or, without them, the
/// highest ids the container holds.
fn counters_for(given: Option<IdCounters>, c: &Container) -> IdCounters {
    given.unwrap_or_else(|| IdCounters {
        transition: c.transitions.keys().next_back().map_or(0, |k| k.0.max(0) as u64),
        data_flow: c.data_flows.keys().next_back().map_or(0, |k| k.0.max(0) as u64),
    })
}

fn add_transition(c: &mut Container, t: Transition) -> Result<(), EditError> {
    if c.transitions.contains_key(&t.id) {
        return refuse(format!("transition id {} is already taken", t.id));
    }
    c.transitions.insert(t.id, t);
    Ok(())
}

fn add_flow(c: &mut Container, f: DataFlow) -> Result<(), EditError> {
    if c.data_flows.contains_key(&f.id) {
        return refuse(format!("data flow id {} is already taken", f.id));
    }
    c.data_flows.insert(f.id, f);
    Ok(())
}

/// The data linkage of one port as RAFCON's `group_states` collects it: the flows outside the group
/// (`external`) and inside it (`internal`) that meet at the port.
#[derive(Clone, Debug)]
struct Linkage {
    external: Vec<DataFlow>,
    internal: Vec<DataFlow>,
}

/// Port end → linkage, in insertion order.
type Linkages = Vec<(End, Linkage)>;

/// Where a transition leads: a sibling (`to_outcome` `None`) or an outcome of the container.
type Goal = (Option<StateId>, Option<OutcomeId>);

fn entry<'a>(l: &'a mut Linkages, key: &End) -> Option<&'a mut Linkage> {
    l.iter_mut().find(|(k, _)| k == key).map(|(_, v)| v)
}

/// RAFCON's `reduce_dfs`: drops the flow from every linkage; a linkage left without flows goes.
fn reduce(l: &mut Linkages, id: DataFlowId) {
    for (_, v) in l.iter_mut() {
        v.internal.retain(|f| f.id != id);
        v.external.retain(|f| f.id != id);
    }
    l.retain(|(_, v)| !v.internal.is_empty() || !v.external.is_empty());
}

/// The linkages of the flows crossing the boundary, keyed by their target (`to`) and source (`from`)
/// ports (RAFCON's `assign_ingoing_outgoing`): a flow that meets a known target port adds to that
/// port's flows on the side away from the group, one that meets a known source port to the flows on the
/// side towards it.
fn linkages(flows: &[DataFlow], ingoing: bool) -> (Linkages, Linkages) {
    let (mut to, mut from): (Linkages, Linkages) = (Vec::new(), Vec::new());
    for f in flows {
        let t = (f.to_state.clone(), f.to_key);
        match entry(&mut to, &t) {
            Some(l) if ingoing => l.external.push(f.clone()),
            Some(l) => l.internal.push(f.clone()),
            None => to.push((t, Linkage { external: vec![f.clone()], internal: vec![f.clone()] })),
        }
        let s = (f.from_state.clone(), f.from_key);
        match entry(&mut from, &s) {
            Some(l) if ingoing => l.internal.push(f.clone()),
            Some(l) => l.external.push(f.clone()),
            None => from.push((s, Linkage { external: vec![f.clone()], internal: vec![f.clone()] })),
        }
    }
    (to, from)
}

/// RAFCON's `do_prior_in_out_going`: ports where several flows meet absorb the linkages of their other
/// ends, so that one group port serves them all. `prior` is the side whose multiple `external` flows win.
fn merge(prior: &mut Linkages, minor: &mut Linkages) {
    let many: Vec<DataFlowId> =
        prior.iter().filter(|(_, l)| l.external.len() > 1).flat_map(|(_, l)| l.external.iter().map(|f| f.id)).collect();
    for id in many {
        reduce(minor, id);
    }
    let many: Vec<DataFlowId> =
        minor.iter().filter(|(_, l)| l.internal.len() > 1).flat_map(|(_, l)| l.internal.iter().map(|f| f.id)).collect();
    for id in many {
        reduce(prior, id);
    }
    let single: Vec<DataFlowId> = prior
        .iter()
        .filter(|(_, l)| l.external.len() == 1)
        .flat_map(|(_, l)| l.external.iter().map(|f| f.id))
        .collect();
    for id in single {
        reduce(minor, id);
    }
}

/// The port a linkage's group port copies (name, type, default).
fn port_at(cs: &State, (s, k): &End) -> Option<DataPort> {
    if *s == cs.id {
        cs.port(*k).map(|(_, p)| p.clone())
    } else {
        cs.child(s).and_then(|st| st.port(*k)).map(|(_, p)| p.clone())
    }
}

/// The group ports of one direction: `(port prototype, linkage)` for the `from` linkages first, then the
/// `to` ones (RAFCON's `full_linkage = copy(from); full_linkage.update(to)`), their names made unique in
/// RAFCON's order (`to` first, then `from`).
fn group_ports(cs: &State, to: Linkages, from: Linkages) -> Result<Vec<(DataPort, Linkage)>, EditError> {
    let mut names: Vec<String> = Vec::new();
    let mut name = |list: Linkages| -> Result<Vec<(End, DataPort, Linkage)>, EditError> {
        let mut out = Vec::new();
        for (key, l) in list {
            let Some(mut p) = port_at(cs, &key) else { return refuse(format!("no port {} of {}", key.1, key.0)) };
            p.name = create_name(&p.name, &names);
            names.push(p.name.clone());
            out.push((key, p, l));
        }
        Ok(out)
    };
    let to = name(to)?;
    let mut ordered = name(from)?;
    for e in to {
        match ordered.iter_mut().find(|(k, ..)| *k == e.0) {
            Some(slot) => *slot = e,
            None => ordered.push(e),
        }
    }
    Ok(ordered.into_iter().map(|(_, p, l)| (p, l)).collect())
}

/// Transitions grouped by where they lead, in order of first appearance.
fn by_destination(ts: &[Transition]) -> Vec<(Goal, Vec<Transition>)> {
    let mut out: Vec<(Goal, Vec<Transition>)> = Vec::new();
    for t in ts {
        let goal = (t.to_state.clone(), t.to_outcome);
        match out.iter_mut().find(|(g, _)| *g == goal) {
            Some((_, list)) => list.push(t.clone()),
            None => out.push((goal, vec![t.clone()])),
        }
    }
    out
}

#[allow(clippy::too_many_arguments)]
pub(super) fn group(
    sm: &mut StateMachine,
    container: StatePath,
    ids: Vec<StateId>,
    scoped: Vec<DataPortId>,
    new_id: Option<StateId>,
    name: Option<String>,
    counters: Option<IdCounters>,
) -> Result<Edit, EditError> {
    let cs = sm.state(&container)?.clone();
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
    let mut ctr = counters_for(counters, c);
    let inside = |id: &Option<StateId>| id.as_ref().is_some_and(|i| set.contains(i));
    let in_set = |id: &StateId| set.contains(id);
    let own_sv = |s: &StateId, k: DataPortId| *s == own && scoped.contains(&k);

    // RAFCON's get_connections_for_state_and_scoped_variables
    let (mut enclosed_t, mut ingoing_t, mut outgoing_t) = (Vec::new(), Vec::new(), Vec::new());
    for t in c.transitions.values() {
        if inside(&t.from_state) && inside(&t.to_state) {
            enclosed_t.push(t.clone());
        } else if inside(&t.to_state) {
            ingoing_t.push(t.clone());
        } else if inside(&t.from_state) {
            outgoing_t.push(t.clone());
        }
    }
    let (mut enclosed_f, mut ingoing_f, mut outgoing_f) = (Vec::new(), Vec::new(), Vec::new());
    for f in c.data_flows.values() {
        if (in_set(&f.from_state) && in_set(&f.to_state))
            || (in_set(&f.from_state) && own_sv(&f.to_state, f.to_key))
            || (own_sv(&f.from_state, f.from_key) && in_set(&f.to_state))
        {
            enclosed_f.push(f.clone());
        } else if in_set(&f.to_state) || own_sv(&f.to_state, f.to_key) {
            ingoing_f.push(f.clone());
        } else if in_set(&f.from_state) || own_sv(&f.from_state, f.from_key) {
            outgoing_f.push(f.clone());
        }
    }
    let (mut in_to, mut in_from) = linkages(&ingoing_f, true);
    merge(&mut in_to, &mut in_from);
    let ingoing_ports = group_ports(&cs, in_to, in_from)?;
    let (mut out_to, mut out_from) = linkages(&outgoing_f, false);
    merge(&mut out_from, &mut out_to);
    let outgoing_ports = group_ports(&cs, out_to, out_from)?;

    // The parent without the grouped states (and everything connected to them) and scoped variables.
    let mut nc = c.clone();
    nc.states.retain(|id, _| !in_set(id));
    nc.transitions.retain(|_, t| !inside(&t.from_state) && !inside(&t.to_state));
    nc.data_flows.retain(|_, f| !in_set(&f.from_state) && !in_set(&f.to_state));
    for e in &enclosed_f {
        nc.data_flows.remove(&e.id);
    }
    for sv in &scoped {
        nc.scoped_variables.remove(sv);
    }

    // The new hierarchy: its states in the order given, the enclosed transitions and data flows (those of
    // a grouped scoped variable now name the group).
    let mut gc = Container::default();
    for id in &set {
        if let Some(st) = c.states.get(id) {
            gc.states.insert(id.clone(), st.clone());
        }
    }
    for t in enclosed_t.drain(..) {
        gc.transitions.insert(t.id, t);
    }
    let relabel = |s: &StateId| if *s == own { gid.clone() } else { s.clone() };
    for f in &enclosed_f {
        let f = DataFlow { from_state: relabel(&f.from_state), to_state: relabel(&f.to_state), ..f.clone() };
        gc.data_flows.insert(f.id, f);
    }
    for sv in &scoped {
        if let Some(p) = c.scoped_variables.get(sv) {
            gc.scoped_variables.insert(*sv, p.clone());
        }
    }
    let mut g = State::new(StateType::Hierarchy, name.clone().unwrap_or_else(|| "Group".into()));
    g.id = gid.clone();
    g.kind = StateKind::Hierarchy(gc);

    // Transitions: into the group only those to its first destination (RAFCON warns and drops the rest).
    let ingoing = by_destination(&ingoing_t).into_iter().next().map(|(_, list)| list);
    if let Some(list) = &ingoing {
        let first = &list[0];
        let gcm = g.container_mut().ok_or(EditError::Refused("the group is no container".into()))?;
        let id = draw(&mut ctr.transition, &gcm.transitions, TransitionId);
        let start = Transition {
            id: TransitionId(id),
            from_state: None,
            from_outcome: None,
            to_state: first.to_state.clone(),
            to_outcome: first.to_outcome,
        };
        add_transition(gcm, start)?;
        for t in list {
            let id = draw(&mut ctr.transition, &nc.transitions, TransitionId);
            add_transition(
                &mut nc,
                Transition {
                    id: TransitionId(id),
                    from_state: t.from_state.clone(),
                    from_outcome: t.from_outcome,
                    to_state: Some(gid.clone()),
                    to_outcome: None,
                },
            )?;
        }
    }
    // The group's outcomes: one per destination of the transitions leaving it, named after the outcome of
    // the first of them (an outcome of the group with that name is reused).
    let mut outcome_of_goal: Vec<(Goal, String)> = Vec::new();
    let mut new_outcomes: Vec<(String, OutcomeId)> = Vec::new();
    for (goal, list) in by_destination(&outgoing_t) {
        let t = &list[0];
        let src = t
            .from_state
            .as_ref()
            .and_then(|f| c.states.get(f))
            .and_then(|s| t.from_outcome.and_then(|o| s.outcomes.get(&o)))
            .map(|o| o.name.clone())
            .unwrap_or_else(|| "outcome".into());
        let used: Vec<String> = new_outcomes.iter().map(|(n, _)| n.clone()).collect();
        let oname = create_name(&src, &used);
        outcome_of_goal.push((goal, oname.clone()));
        if !new_outcomes.iter().any(|(n, _)| *n == oname) {
            let existing = g.outcomes.values().find(|o| o.name == oname).map(|o| o.id);
            let id = match existing {
                Some(id) => id,
                None => {
                    let id = g.new_outcome_id();
                    g.outcomes.insert(id, Outcome { id, name: oname.clone() });
                    id
                }
            };
            new_outcomes.push((oname, id));
        }
    }
    let outcome_id = |n: &str| new_outcomes.iter().find(|(m, _)| m == n).map(|(_, id)| *id);
    for (goal, oname) in &outcome_of_goal {
        let Some(k) = outcome_id(oname) else { continue };
        if nc.transitions.values().any(|t| t.from_state.as_ref() == Some(&gid) && t.from_outcome == Some(k)) {
            continue;
        }
        let id = draw(&mut ctr.transition, &nc.transitions, TransitionId);
        add_transition(
            &mut nc,
            Transition {
                id: TransitionId(id),
                from_state: Some(gid.clone()),
                from_outcome: Some(k),
                to_state: goal.0.clone(),
                to_outcome: goal.1,
            },
        )?;
    }
    for t in &outgoing_t {
        let goal = (t.to_state.clone(), t.to_outcome);
        let Some(k) = outcome_of_goal.iter().find(|(g, _)| *g == goal).and_then(|(_, n)| outcome_id(n)) else {
            continue;
        };
        let gcm = g.container_mut().ok_or(EditError::Refused("the group is no container".into()))?;
        add_transition(gcm, Transition { to_state: Some(gid.clone()), to_outcome: Some(k), ..t.clone() })?;
    }

    // Data flows: a group port per linkage, the flows keep their ids inside and outside.
    for (proto, l) in ingoing_ports {
        let pid = g.new_port_id();
        g.input_data_ports.insert(pid, DataPort { id: pid, ..proto });
        let gcm = g.container_mut().ok_or(EditError::Refused("the group is no container".into()))?;
        for f in &l.internal {
            let to_state = if f.to_state == own { gid.clone() } else { f.to_state.clone() };
            add_flow(gcm, DataFlow { id: f.id, from_state: gid.clone(), from_key: pid, to_state, to_key: f.to_key })?;
        }
        for f in &l.external {
            add_flow(&mut nc, DataFlow { to_state: gid.clone(), to_key: pid, ..f.clone() })?;
        }
    }
    for (proto, l) in outgoing_ports {
        let pid = g.new_port_id();
        g.output_data_ports.insert(pid, DataPort { id: pid, ..proto });
        let gcm = g.container_mut().ok_or(EditError::Refused("the group is no container".into()))?;
        for f in &l.internal {
            let from_state = if f.from_state == own { gid.clone() } else { f.from_state.clone() };
            add_flow(gcm, DataFlow { id: f.id, from_state, from_key: f.from_key, to_state: gid.clone(), to_key: pid })?;
        }
        for f in &l.external {
            add_flow(&mut nc, DataFlow { from_state: gid.clone(), from_key: pid, ..f.clone() })?;
        }
    }
    nc.states.insert(gid.clone(), Arc::new(g));
    *container_mut(sm, &container)? = nc;
    Ok(Edit::Group {
        container,
        states: set,
        scoped_variables: scoped,
        new_state_id: Some(gid),
        name,
        counters,
        counters_after: Some(ctr),
    })
}

pub(super) fn ungroup(sm: &mut StateMachine, path: StatePath, counters: Option<IdCounters>) -> Result<Edit, EditError> {
    let Some(parent) = path.parent() else { return refuse("the root state cannot be ungrouped") };
    let cs = sm.state(&parent)?.clone();
    let own = cs.id.clone();
    let Some(c) = cs.container() else { return refuse(format!("state {parent} is not a container state")) };
    let gid = path.last().cloned().ok_or(crate::PathError::Empty)?;
    let Some(g) = c.states.get(&gid) else { return refuse(format!("{gid} is not a child of {parent}")) };
    let Some(gc) = g.container() else {
        return refuse(format!("only container states can be ungrouped; {path} is a {}", g.state_type().class_name()));
    };
    let mut ctr = counters_for(counters, c);
    // RAFCON removes a barrier's decider first.
    let children: Vec<(StateId, Arc<State>)> =
        gc.states.iter().filter(|(id, _)| !id.is_decider()).map(|(id, s)| (id.clone(), s.clone())).collect();
    let child = |id: &Option<StateId>| id.as_ref().is_some_and(|i| children.iter().any(|(c, _)| c == i));
    let is_child = |id: &StateId| children.iter().any(|(c, _)| c == id);
    let g_sv = |k: DataPortId| gc.scoped_variables.contains_key(&k);

    // RAFCON's get_connections_for_state
    let ext_in: Vec<Transition> = c
        .transitions
        .values()
        .filter(|t| t.from_state.as_ref() != Some(&gid) && t.to_state.as_ref() == Some(&gid))
        .cloned()
        .collect();
    let ext_out: Vec<Transition> = c
        .transitions
        .values()
        .filter(|t| t.from_state.as_ref() == Some(&gid) && t.to_state.as_ref() != Some(&gid))
        .cloned()
        .collect();
    let (mut int_enclosed, mut int_in, mut int_out) = (Vec::new(), Vec::new(), Vec::new());
    for t in gc.transitions.values() {
        if t.from_state.as_ref() == Some(&gid) && t.to_state.as_ref() == Some(&gid) {
            continue;
        } else if child(&t.from_state) && child(&t.to_state) {
            int_enclosed.push(t.clone());
        } else if child(&t.to_state) {
            int_in.push(t.clone());
        } else if child(&t.from_state) {
            int_out.push(t.clone());
        }
    }
    let (mut f_enclosed, mut f_in, mut f_out) = (Vec::new(), Vec::new(), Vec::new());
    for f in gc.data_flows.values() {
        if f.from_state == gid && f.to_state == gid {
            continue;
        } else if (is_child(&f.from_state) && is_child(&f.to_state))
            || (is_child(&f.from_state) && f.to_state == gid && g_sv(f.to_key))
            || (f.from_state == gid && g_sv(f.from_key) && is_child(&f.to_state))
        {
            f_enclosed.push(f.clone());
        } else if is_child(&f.to_state) {
            f_in.push(f.clone());
        } else if is_child(&f.from_state) {
            f_out.push(f.clone());
        }
    }
    // Per port of the group: the flows inside it, and the flows of the parent at that port.
    let mut in_links: Vec<(End, Linkage)> = Vec::new();
    for f in &f_in {
        let key = (f.from_state.clone(), f.from_key);
        match entry(&mut in_links, &key) {
            Some(l) => l.internal.push(f.clone()),
            None => {
                let external =
                    c.data_flows.values().filter(|e| (e.to_state.clone(), e.to_key) == key).cloned().collect();
                in_links.push((key, Linkage { external, internal: vec![f.clone()] }));
            }
        }
    }
    let mut out_links: Vec<(End, Linkage)> = Vec::new();
    for f in &f_out {
        let key = (f.to_state.clone(), f.to_key);
        match entry(&mut out_links, &key) {
            Some(l) => l.internal.push(f.clone()),
            None => {
                let external =
                    c.data_flows.values().filter(|e| (e.from_state.clone(), e.from_key) == key).cloned().collect();
                out_links.push((key, Linkage { external, internal: vec![f.clone()] }));
            }
        }
    }

    // RAFCON goes through the group's flows in the order they were added; the model keeps them by id. A
    // group `group_states` made added them port by port, so the group's port order stands for that order.
    in_links.sort_by_key(|(key, _)| key.1);
    out_links.sort_by_key(|(key, _)| key.1);

    // The parent without the group and what was connected to it.
    let mut nc = c.clone();
    nc.states.shift_remove(&gid);
    nc.transitions.retain(|_, t| t.from_state.as_ref() != Some(&gid) && t.to_state.as_ref() != Some(&gid));
    nc.data_flows.retain(|_, f| f.from_state != gid && f.to_state != gid);
    // Children move up; ids that clash in the parent are re-drawn.
    let old_ids: Vec<StateId> = children.iter().map(|(id, _)| id.clone()).collect();
    let mut ids: Vec<(StateId, StateId)> = Vec::new();
    for (id, st) in &children {
        let new_id = if nc.states.contains_key(id) || *id == own {
            fresh_id(&own, &|x| nc.states.contains_key(x) || old_ids.contains(x))
        } else {
            id.clone()
        };
        let st = if new_id != *id {
            let mut copy = State::clone(st);
            copy.id = new_id.clone();
            rename_self_references(&mut copy, id);
            Arc::new(copy)
        } else {
            st.clone()
        };
        nc.states.insert(new_id.clone(), st);
        ids.push((id.clone(), new_id));
    }
    let moved = |id: &StateId| ids.iter().find(|(o, _)| o == id).map_or_else(|| id.clone(), |(_, n)| n.clone());
    // Scoped variables move up with new ids; a name the parent has gets the group's id in front.
    let mut sv_ids: Vec<(DataPortId, DataPortId)> = Vec::new();
    for p in gc.scoped_variables.values() {
        let used = cs.input_data_ports.keys().chain(cs.output_data_ports.keys()).chain(nc.scoped_variables.keys());
        let new_id = DataPortId(smallest_free(used.map(|k| k.0), 0));
        let name = if nc.scoped_variables.values().any(|q| q.name == p.name) {
            format!("{}{}", gid.as_str(), p.name)
        } else {
            p.name.clone()
        };
        nc.scoped_variables.insert(new_id, DataPort { id: new_id, name, ..p.clone() });
        sv_ids.push((p.id, new_id));
    }
    let sv = |k: DataPortId| sv_ids.iter().find(|(o, _)| *o == k).map_or(k, |(_, n)| *n);

    // Transitions, each with a new id.
    let mut new_transition = |nc: &mut Container, t: Transition| -> Result<(), EditError> {
        let id = draw(&mut ctr.transition, &nc.transitions, TransitionId);
        add_transition(nc, Transition { id: TransitionId(id), ..t })
    };
    for t in &int_enclosed {
        new_transition(
            &mut nc,
            Transition {
                from_state: t.from_state.as_ref().map(&moved),
                to_state: t.to_state.as_ref().map(&moved),
                ..t.clone()
            },
        )?;
    }
    if int_in.len() > 1 {
        return refuse(format!("{path} has more than one transition into its children"));
    }
    if let Some(entry_t) = int_in.first() {
        for t in &ext_in {
            new_transition(
                &mut nc,
                Transition {
                    to_state: entry_t.to_state.as_ref().map(&moved),
                    to_outcome: entry_t.to_outcome,
                    ..t.clone()
                },
            )?;
        }
    }
    for e in &ext_out {
        for t in &int_out {
            if (t.to_state.as_ref(), t.to_outcome) == (e.from_state.as_ref(), e.from_outcome) {
                let from_state = t.from_state.as_ref().map(&moved);
                // RAFCON logs a transition it cannot add and goes on
                let taken =
                    nc.transitions.values().any(|x| x.from_state == from_state && x.from_outcome == t.from_outcome);
                if taken {
                    continue;
                }
                new_transition(
                    &mut nc,
                    Transition { from_state, to_state: e.to_state.clone(), to_outcome: e.to_outcome, ..t.clone() },
                )?;
            }
        }
    }
    // Data flows, each with a new id.
    let mut new_flow = |nc: &mut Container, from: End, to: End| -> Result<(), EditError> {
        let id = draw(&mut ctr.data_flow, &nc.data_flows, DataFlowId);
        add_flow(
            nc,
            DataFlow { id: DataFlowId(id), from_state: from.0, from_key: from.1, to_state: to.0, to_key: to.1 },
        )
    };
    for f in &f_enclosed {
        let from = if f.from_state == gid { (own.clone(), sv(f.from_key)) } else { (moved(&f.from_state), f.from_key) };
        let to = if f.to_state == gid { (own.clone(), sv(f.to_key)) } else { (moved(&f.to_state), f.to_key) };
        new_flow(&mut nc, from, to)?;
    }
    for (_, l) in &in_links {
        for e in &l.external {
            for f in &l.internal {
                new_flow(&mut nc, (e.from_state.clone(), e.from_key), (moved(&f.to_state), f.to_key))?;
            }
        }
    }
    for (_, l) in &out_links {
        for e in &l.external {
            for f in &l.internal {
                new_flow(&mut nc, (moved(&f.from_state), f.from_key), (e.to_state.clone(), e.to_key))?;
            }
        }
    }
    *container_mut(sm, &parent)? = nc;
    Ok(Edit::Ungroup { path, counters, counters_after: Some(ctr) })
}
