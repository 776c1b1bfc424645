//! One state of a `core_data.json`: its class and keys ([`decode_state`]), its elements through the
//! [`Reader`](super::read::Reader).

use super::read::*;
use crate::classes::{self, Class, Resolved};
use rafcon_model::{Container, IdMap, Json, LibraryState, State, StateId, StateKind, StateType, Value};

const STATE_KEYS: &[&str] = &[
    QUALNAME,
    "state_id",
    "name",
    "description",
    "income",
    "outcomes",
    "input_data_ports",
    "output_data_ports",
    "scoped_variables",
    "transitions",
    "data_flows",
    "library_path",
    "library_name",
    "version",
    "input_data_port_runtime_values",
    "use_runtime_value_input_data_ports",
    "output_data_port_runtime_values",
    "use_runtime_value_output_data_ports",
    "semantic_data",
];

/// The id of the state a parsed `core_data.json` describes, if it has a readable one.
pub(crate) fn state_id_of(j: &Json) -> Option<StateId> {
    j.get("state_id").and_then(Json::as_str).map(StateId::new)
}

/// Builds a state (without children, script, meta or semantic data) from a parsed `core_data.json`, taking
/// its values (large default values are moved, not copied). Returns `None` if RAFCON could not build the
/// state; the reasons are in `r.diags`. `root`: the machine's root state.
pub(crate) fn decode_state(j: Json, r: &mut Reader, root: bool) -> Option<State> {
    r.decoder_problems(&j);
    let Json::Object(entries) = j else {
        r.error("wrong-type", format!("core_data.json must hold an object, found {}", j.kind()));
        return None;
    };
    let mut f = Fields(entries);
    for (k, _) in &f.0 {
        if !STATE_KEYS.contains(&k.as_str()) {
            r.warn("unknown-key", format!("unknown key {k:?} ignored"));
        }
    }
    let q = match f.get(QUALNAME) {
        Some(Json::Str(q)) => q.clone(),
        // Not a string: reported by the decoder check.
        Some(_) => return None,
        None => {
            r.error("unknown-class", "core_data.json has no __jsonqualname__ naming the state class".into());
            return None;
        }
    };
    let state_type = match classes::resolve(&q) {
        Ok(Resolved::Rafcon(Class::ContainerState)) if root => {
            r.error("abstract-class", format!("the root state is a ContainerState ({q:?}), which RAFCON cannot run"));
            return None;
        }
        // RAFCON compat (spec 1.5): a child of the abstract ContainerState loads in RAFCON, but fails its
        // parent when it runs.
        Ok(Resolved::Rafcon(Class::ContainerState)) => {
            r.error("abstract-class", format!("the state is a ContainerState ({q:?}), which RAFCON cannot run"));
            return None;
        }
        Ok(Resolved::Rafcon(Class::State | Class::ConcurrencyState)) => {
            r.error("abstract-class", format!("{q:?} is an abstract state class, which RAFCON cannot load"));
            return None;
        }
        Ok(_) => match state_type_of(&q) {
            Some(t) => t,
            None => {
                r.error("unknown-class", format!("__jsonqualname__ {q:?} names no state class"));
                return None;
            }
        },
        // Reported by the decoder check.
        Err(_) => return None,
    };
    let Some(id) = f.get("state_id").and_then(Json::as_str).map(StateId::new) else {
        r.error("state-id-invalid", "state_id must be a string".into());
        return None;
    };
    let name = match f.get("name") {
        Some(Json::Str(s)) if !s.is_empty() && !s.contains('/') => s.clone(),
        // RAFCON compat (spec 2.5): a number as a name is turned into its `str`.
        Some(n @ (Json::Int(_) | Json::Float(_) | Json::Bool(_))) if !matches!(state_type, StateType::Library) => {
            Value::from_json(n.clone()).repr()
        }
        other => {
            r.error(
                "state-name-invalid",
                format!(
                    "state {id}: name must be a non-empty string without '/', found {}",
                    other.map_or("nothing".to_string(), |o| match o {
                        Json::Str(s) => format!("{s:?}"),
                        o => o.kind().to_string(),
                    })
                ),
            );
            return None;
        }
    };
    let label = format!("{id} ({name:?})");
    let description = match opt_str(f.get("description")) {
        Ok(d) => d.filter(|d| !d.is_empty()),
        Err(()) => {
            r.warn("description-invalid", format!("state {label}: description must be a string or null; ignored"));
            None
        }
    };
    match f.take("income") {
        None | Some(Json::Null) => {}
        // A library state's income is not read (RAFCON builds library states without checks).
        Some(_) if state_type == StateType::Library => {}
        Some(income) => {
            r.element(income, &format!("income of state {label}"), &[Class::Income]);
        }
    }
    let outcomes = match f.take("outcomes") {
        // RAFCON compat (spec 1.3): no outcomes means the default ones.
        Some(Json::Null) => rafcon_model::default_outcomes(),
        outcomes => r.outcomes(outcomes, &label, state_type != StateType::Library),
    };
    let mut s = State {
        id: id.clone(),
        name: name.clone(),
        description,
        outcomes,
        input_data_ports: IdMap::new(),
        output_data_ports: IdMap::new(),
        semantic_data: Value::empty_dict(),
        meta: Value::None,
        kind: StateKind::Execution { script: None },
    };
    match state_type {
        StateType::Library => {
            let reference = |key: &str, r: &mut Reader| match r.required(&f, key, &format!("library state {label}")) {
                Some(Json::Str(s)) if !s.is_empty() => s.clone(),
                Some(_) => {
                    r.error("library-reference-invalid", format!("library state {label} needs a string {key}"));
                    String::new()
                }
                None => String::new(),
            };
            let (path, lib_name) = (reference("library_path", r), reference("library_name", r));
            let mut lib = LibraryState::new(path, lib_name);
            lib.version = match r.required(&f, "version", &format!("library state {label}")) {
                None | Some(Json::Null) => None,
                Some(Json::Str(v)) => Some(v.clone()),
                Some(n @ (Json::Int(_) | Json::BigInt(_) | Json::Float(_) | Json::Bool(_))) => {
                    Some(Value::from_json(n.clone()).repr())
                }
                Some(other) => {
                    r.error(
                        "library-reference-invalid",
                        format!("library state {label}: version must be a string, found {}", other.kind()),
                    );
                    None
                }
            };
            if f.has("input_data_ports") {
                // RAFCON compat (spec 2.5): legacy library files list ports; their defaults become runtime
                // values in use.
                for (group, values, flags) in [
                    (
                        "input_data_ports",
                        &mut lib.input_data_port_runtime_values,
                        &mut lib.use_runtime_value_input_data_ports,
                    ),
                    (
                        "output_data_ports",
                        &mut lib.output_data_port_runtime_values,
                        &mut lib.use_runtime_value_output_data_ports,
                    ),
                ] {
                    for (pid, p) in r.ports(f.take(group), group, false, &label, true) {
                        values.entry(pid).or_insert(p.default_value);
                        flags.entry(pid).or_insert(true);
                    }
                }
            } else {
                lib.input_data_port_runtime_values = r.runtime_values(
                    f.take("input_data_port_runtime_values"),
                    "input_data_port_runtime_values",
                    &label,
                );
                lib.use_runtime_value_input_data_ports =
                    r.flags(f.take("use_runtime_value_input_data_ports"), "use_runtime_value_input_data_ports", &label);
                lib.output_data_port_runtime_values = r.runtime_values(
                    f.take("output_data_port_runtime_values"),
                    "output_data_port_runtime_values",
                    &label,
                );
                lib.use_runtime_value_output_data_ports = r.flags(
                    f.take("use_runtime_value_output_data_ports"),
                    "use_runtime_value_output_data_ports",
                    &label,
                );
            }
            s.kind = StateKind::Library(Box::new(lib));
        }
        _ => {
            s.input_data_ports = r.ports(f.take("input_data_ports"), "input_data_ports", false, &label, true);
            s.output_data_ports = r.ports(f.take("output_data_ports"), "output_data_ports", false, &label, true);
            if state_type.is_container() {
                let c = Container {
                    states: Default::default(),
                    transitions: r.transitions(f.take("transitions"), &id, &label),
                    data_flows: r.data_flows(f.take("data_flows"), &label),
                    scoped_variables: r.ports(f.take("scoped_variables"), "scoped_variables", true, &label, true),
                };
                s.kind = match state_type {
                    StateType::Hierarchy => StateKind::Hierarchy(c),
                    StateType::PreemptiveConcurrency => StateKind::PreemptiveConcurrency(c),
                    _ => StateKind::BarrierConcurrency(c),
                };
            } else if state_type == StateType::Decider {
                s.kind = StateKind::Decider { script: None };
            }
        }
    }
    if r.fatal { None } else { Some(s) }
}
