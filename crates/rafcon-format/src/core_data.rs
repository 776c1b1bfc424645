//! `core_data.json` ⇄ [`State`] (spec 2.3, 2.5), including the legacy spellings RAFCON still reads.

use rafcon_model::{
    Container, DataFlow, DataFlowId, DataPort, DataPortId, DataType, Diagnostic, IdMap, Json, LibraryState, Outcome,
    OutcomeId, State, StateId, StateKind, StateType, Transition, TransitionId, Value, reserved_outcomes,
    value::{convert_default, parse_python_int},
};
use std::collections::BTreeMap;
use std::path::Path;

const QUALNAME: &str = "__jsonqualname__";
const Q_INCOME: &str = "rafcon.core.state_elements.logical_port.Income";
const Q_OUTCOME: &str = "rafcon.core.state_elements.logical_port.Outcome";
const Q_INPUT: &str = "rafcon.core.state_elements.data_port.InputDataPort";
const Q_OUTPUT: &str = "rafcon.core.state_elements.data_port.OutputDataPort";
const Q_SCOPED: &str = "rafcon.core.state_elements.scope.ScopedVariable";
const Q_TRANSITION: &str = "rafcon.core.state_elements.transition.Transition";
const Q_DATA_FLOW: &str = "rafcon.core.state_elements.data_flow.DataFlow";

/// Collects the problems of one file.
pub(crate) struct Reader<'a> {
    pub file: &'a Path,
    pub diags: Vec<Diagnostic>,
    pub fatal: bool,
}

impl<'a> Reader<'a> {
    pub fn new(file: &'a Path) -> Reader<'a> {
        Reader { file, diags: Vec::new(), fatal: false }
    }

    pub fn error(&mut self, code: &str, msg: String) {
        self.diags.push(Diagnostic::error(code, msg).in_file(self.file));
        self.fatal = true;
    }

    pub fn warn(&mut self, code: &str, msg: String) {
        self.diags.push(Diagnostic::warning(code, msg).in_file(self.file));
    }
}

/// The class name of a `__jsonqualname__` of RAFCON's own modules, also the legacy `rafcon.statemachine.*`
/// spellings (spec 2.3).
fn rafcon_class(q: &str) -> Option<&str> {
    if !(q.starts_with("rafcon.core.") || q.starts_with("rafcon.statemachine.")) {
        return None;
    }
    q.rsplit('.').next()
}

/// The state type a `__jsonqualname__` names.
pub(crate) fn state_type_of(q: &str) -> Option<StateType> {
    let class = rafcon_class(q)?;
    if !q.contains(".states.") {
        return None;
    }
    Some(match class {
        "ExecutionState" | "State" => StateType::Execution,
        "HierarchyState" | "ContainerState" => StateType::Hierarchy,
        "PreemptiveConcurrencyState" | "ConcurrencyState" => StateType::PreemptiveConcurrency,
        "BarrierConcurrencyState" => StateType::BarrierConcurrency,
        "DeciderState" => StateType::Decider,
        "LibraryState" => StateType::Library,
        _ => return None,
    })
}

fn obj_entries(j: &Json) -> Option<&[(String, Json)]> {
    match j {
        Json::Object(e) => Some(e),
        _ => None,
    }
}

/// Python's `int` for an id: JSON ints only (bools are not ids).
fn int_of(j: &Json) -> Option<i64> {
    match j {
        Json::Int(i) => Some(*i),
        _ => None,
    }
}

fn opt_int(j: Option<&Json>) -> Result<Option<i64>, ()> {
    match j {
        None | Some(Json::Null) => Ok(None),
        Some(Json::Int(i)) => Ok(Some(*i)),
        _ => Err(()),
    }
}

fn opt_str(j: Option<&Json>) -> Result<Option<String>, ()> {
    match j {
        None | Some(Json::Null) => Ok(None),
        Some(Json::Str(s)) => Ok(Some(s.clone())),
        _ => Err(()),
    }
}

impl Reader<'_> {
    fn element_class(&mut self, j: &Json, what: &str, expected: &[&str]) -> bool {
        match j.get(QUALNAME).and_then(Json::as_str) {
            Some(q) => match rafcon_class(q) {
                Some(c) if expected.contains(&c) => true,
                _ => {
                    self.error("unknown-class", format!("{what}: unknown __jsonqualname__ {q:?}"));
                    false
                }
            },
            // Elements without a qualname are accepted as plain objects.
            None => true,
        }
    }

    /// Checks that an element's id agrees with its key and is not used twice in the map; returns whether the
    /// element may be inserted.
    fn check_id(&mut self, taken: bool, key: &str, id: i64, what: &str) -> bool {
        if parse_python_int(key) != Some(id) {
            self.warn("id-key-mismatch", format!("{what} is stored under key {key:?} but has id {id}; the id is used"));
        }
        if taken {
            self.error("id-duplicate", format!("{what}: id {id} is used twice; the second element is ignored"));
            return false;
        }
        true
    }

    fn entries<'j>(&mut self, j: Option<&'j Json>, what: &str) -> Vec<(String, &'j Json)> {
        match j {
            None | Some(Json::Null) => Vec::new(),
            Some(Json::Object(e)) => e.iter().map(|(k, v)| (k.clone(), v)).collect(),
            Some(other) => {
                self.error("wrong-type", format!("{what} must be an object, found {}", other.kind()));
                Vec::new()
            }
        }
    }

    fn outcomes(&mut self, j: Option<&Json>, state_name: &str) -> IdMap<OutcomeId, Outcome> {
        let mut out = IdMap::new();
        for (key, o) in self.entries(j, "outcomes") {
            let what = format!("outcome {key:?} of state {state_name:?}");
            if !self.element_class(o, &what, &["Outcome"]) {
                continue;
            }
            let id = o.get("outcome_id").and_then(int_of).or_else(|| parse_python_int(&key));
            let name = o.get("name").and_then(Json::as_str);
            match (id, name) {
                (Some(id), Some(name)) => {
                    if self.check_id(out.contains_key(&OutcomeId(id)), &key, id, &what) {
                        out.insert(OutcomeId(id), Outcome { id: OutcomeId(id), name: name.to_string() });
                    }
                }
                _ => self.error("outcome-invalid", format!("{what} needs an integer outcome_id and a string name")),
            }
        }
        // RAFCON compat (spec 1.3): the reserved outcomes are always there.
        for (id, o) in reserved_outcomes() {
            out.entry(id).or_insert(o);
        }
        out
    }

    fn data_type(&mut self, j: Option<&Json>, what: &str) -> DataType {
        match j {
            Some(t) if t.get("__type__").is_some() => match t.get("__type__").and_then(Json::as_str) {
                Some(s) => DataType::from_type_string(s),
                None => {
                    self.error("data-type-invalid", format!("{what}: __type__ must be a string"));
                    DataType::none_type()
                }
            },
            Some(Json::Str(s)) => DataType::from_type_string(s),
            None | Some(Json::Null) => DataType::none_type(),
            Some(other) => {
                self.error("data-type-invalid", format!("{what}: data_type must be a type, found {}", other.kind()));
                DataType::none_type()
            }
        }
    }

    fn ports(
        &mut self,
        j: Option<&Json>,
        group: &str,
        classes: &[&str],
        state_name: &str,
    ) -> IdMap<DataPortId, DataPort> {
        let mut out = IdMap::new();
        for (key, p) in self.entries(j, group) {
            let what = format!("{group} {key:?} of state {state_name:?}");
            if !self.element_class(p, &what, classes) {
                continue;
            }
            let id = p
                .get("data_port_id")
                .or_else(|| p.get("scoped_variable_id"))
                .and_then(int_of)
                .or_else(|| parse_python_int(&key));
            let Some(id) = id else {
                self.error("port-invalid", format!("{what} needs an integer data_port_id"));
                continue;
            };
            let Some(name) = p.get("name").and_then(Json::as_str) else {
                self.error("port-invalid", format!("{what} needs a string name"));
                continue;
            };
            let data_type = self.data_type(p.get("data_type"), &what);
            let default_value = match p.get("default_value").cloned().map(Value::from_json).unwrap_or_default() {
                // RAFCON compat (spec 1.4, 2.10): a string default is converted; failing that, the load fails.
                Value::Str(s) => match convert_default(&s, &data_type) {
                    Ok(v) => v,
                    Err(e) => {
                        self.error("default-value-invalid", format!("{what}: {e}"));
                        Value::Str(s)
                    }
                },
                v => v,
            };
            if self.check_id(out.contains_key(&DataPortId(id)), &key, id, &what) {
                out.insert(
                    DataPortId(id),
                    DataPort { id: DataPortId(id), name: name.to_string(), data_type, default_value },
                );
            }
        }
        out
    }

    fn transitions(&mut self, j: Option<&Json>, own: &StateId, state_name: &str) -> BTreeMap<TransitionId, Transition> {
        let mut out = BTreeMap::new();
        for (key, t) in self.entries(j, "transitions") {
            let what = format!("transition {key:?} of state {state_name:?}");
            if !self.element_class(t, &what, &["Transition"]) {
                continue;
            }
            let id = t.get("transition_id").and_then(int_of).or_else(|| parse_python_int(&key));
            let fields = (
                opt_str(t.get("from_state")),
                opt_int(t.get("from_outcome")),
                opt_str(t.get("to_state")),
                opt_int(t.get("to_outcome")),
            );
            match (id, fields) {
                (Some(id), (Ok(fs), Ok(fo), Ok(ts), Ok(to))) => {
                    let mut from_state = fs.map(StateId::new);
                    // RAFCON compat (spec 1.7): from the container itself without outcome = start transition.
                    if from_state.as_ref() == Some(own) && fo.is_none() {
                        from_state = None;
                    }
                    if !self.check_id(out.contains_key(&TransitionId(id)), &key, id, &what) {
                        continue;
                    }
                    let id = TransitionId(id);
                    out.insert(
                        id,
                        Transition { id, from_state, from_outcome: fo.map(OutcomeId), to_state: ts.map(StateId::new), to_outcome: to.map(OutcomeId) },
                    );
                }
                _ => self.error(
                    "transition-invalid",
                    format!("{what} needs an integer transition_id, state ids as strings or null and outcome ids as integers or null"),
                ),
            }
        }
        out
    }

    fn data_flows(&mut self, j: Option<&Json>, state_name: &str) -> BTreeMap<DataFlowId, DataFlow> {
        let mut out = BTreeMap::new();
        for (key, f) in self.entries(j, "data_flows") {
            let what = format!("data flow {key:?} of state {state_name:?}");
            if !self.element_class(f, &what, &["DataFlow"]) {
                continue;
            }
            let id = f.get("data_flow_id").and_then(int_of).or_else(|| parse_python_int(&key));
            let fs = f.get("from_state").and_then(Json::as_str);
            let fk = f.get("from_key").and_then(int_of);
            let ts = f.get("to_state").and_then(Json::as_str);
            let tk = f.get("to_key").and_then(int_of);
            match (id, fs, fk, ts, tk) {
                (Some(id), Some(fs), Some(fk), Some(ts), Some(tk)) => {
                    if !self.check_id(out.contains_key(&DataFlowId(id)), &key, id, &what) {
                        continue;
                    }
                    let id = DataFlowId(id);
                    out.insert(
                        id,
                        DataFlow {
                            id,
                            from_state: StateId::new(fs),
                            from_key: DataPortId(fk),
                            to_state: StateId::new(ts),
                            to_key: DataPortId(tk),
                        },
                    );
                }
                _ => self.error(
                    "data-flow-invalid",
                    format!(
                        "{what} needs an integer data_flow_id, from_key and to_key and string from_state and to_state"
                    ),
                ),
            }
        }
        out
    }

    fn runtime_values(&mut self, j: Option<&Json>, what: &str) -> IdMap<DataPortId, Value> {
        let mut out = IdMap::new();
        for (key, v) in self.entries(j, what) {
            match parse_python_int(&key) {
                Some(id) => {
                    out.insert(DataPortId(id), Value::from_json(v.clone()));
                }
                None => self.warn("runtime-value-invalid", format!("{what}: key {key:?} is not a port id; ignored")),
            }
        }
        out
    }

    fn flags(&mut self, j: Option<&Json>, what: &str) -> IdMap<DataPortId, bool> {
        let mut out = IdMap::new();
        for (key, v) in self.entries(j, what) {
            match (parse_python_int(&key), v) {
                (Some(id), Json::Bool(b)) => {
                    out.insert(DataPortId(id), *b);
                }
                _ => self.warn(
                    "runtime-value-invalid",
                    format!("{what}: entry {key:?} must map a port id to true or false; ignored"),
                ),
            }
        }
        out
    }
}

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

/// Builds a state (without children, script, meta or semantic data) from a parsed `core_data.json`.
/// Returns `None` if the state cannot be built; the reasons are in `r.diags`.
pub(crate) fn decode_state(j: &Json, r: &mut Reader) -> Option<State> {
    let Some(entries) = obj_entries(j) else {
        r.error("wrong-type", format!("core_data.json must hold an object, found {}", j.kind()));
        return None;
    };
    for (k, _) in entries {
        if !STATE_KEYS.contains(&k.as_str()) {
            r.warn("unknown-key", format!("unknown key {k:?} ignored"));
        }
    }
    let Some(q) = j.get(QUALNAME).and_then(Json::as_str) else {
        r.error("unknown-class", "core_data.json has no __jsonqualname__ naming the state class".into());
        return None;
    };
    let Some(state_type) = state_type_of(q) else {
        r.error("unknown-class", format!("unknown state class __jsonqualname__ {q:?}"));
        return None;
    };
    let Some(id) = j.get("state_id").and_then(Json::as_str) else {
        r.error("state-id-invalid", "state_id must be a string".into());
        return None;
    };
    let id = StateId::new(id);
    let name = match j.get("name") {
        Some(Json::Str(s)) => s.clone(),
        other => {
            r.error(
                "state-name-invalid",
                format!("state {id}: name must be a string, found {}", other.map_or("nothing", Json::kind)),
            );
            return None;
        }
    };
    let description = match opt_str(j.get("description")) {
        Ok(d) => d.filter(|d| !d.is_empty()),
        Err(()) => {
            r.warn("description-invalid", format!("state {id}: description must be a string or null; ignored"));
            None
        }
    };
    if let Some(income) = j.get("income") {
        r.element_class(income, "income", &["Income"]);
    }
    let outcomes = r.outcomes(j.get("outcomes"), &name);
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
            let mut lib = LibraryState::new(
                j.get("library_path").and_then(Json::as_str).unwrap_or_default(),
                j.get("library_name").and_then(Json::as_str).unwrap_or_default(),
            );
            if lib.library_path.is_empty() || lib.library_name.is_empty() {
                r.error(
                    "library-reference-invalid",
                    format!("library state {id} ({name:?}) needs string library_path and library_name"),
                );
            }
            lib.version = match j.get("version") {
                None | Some(Json::Null) => None,
                Some(Json::Str(v)) => Some(v.clone()),
                Some(other) => Some(Value::from_json(other.clone()).repr()),
            };
            lib.input_data_port_runtime_values =
                r.runtime_values(j.get("input_data_port_runtime_values"), "input_data_port_runtime_values");
            lib.use_runtime_value_input_data_ports =
                r.flags(j.get("use_runtime_value_input_data_ports"), "use_runtime_value_input_data_ports");
            lib.output_data_port_runtime_values =
                r.runtime_values(j.get("output_data_port_runtime_values"), "output_data_port_runtime_values");
            lib.use_runtime_value_output_data_ports =
                r.flags(j.get("use_runtime_value_output_data_ports"), "use_runtime_value_output_data_ports");
            // Legacy library files list ports: their defaults become runtime values in use.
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
                if j.get(group).is_some() {
                    for (pid, p) in
                        r.ports(j.get(group), group, &["InputDataPort", "OutputDataPort", "DataPort"], &name)
                    {
                        values.entry(pid).or_insert(p.default_value);
                        flags.entry(pid).or_insert(true);
                    }
                }
            }
            s.kind = StateKind::Library(Box::new(lib));
        }
        _ => {
            s.input_data_ports =
                r.ports(j.get("input_data_ports"), "input_data_ports", &["InputDataPort", "DataPort"], &name);
            s.output_data_ports =
                r.ports(j.get("output_data_ports"), "output_data_ports", &["OutputDataPort", "DataPort"], &name);
            if state_type.is_container() {
                let c = Container {
                    states: Default::default(),
                    transitions: r.transitions(j.get("transitions"), &id, &name),
                    data_flows: r.data_flows(j.get("data_flows"), &name),
                    scoped_variables: r.ports(
                        j.get("scoped_variables"),
                        "scoped_variables",
                        &["ScopedVariable"],
                        &name,
                    ),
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

fn q(name: &str) -> (String, Json) {
    (QUALNAME.to_string(), Json::Str(name.to_string()))
}

fn id_map<'m, K: Copy + Into<i64> + 'm, V: 'm>(
    m: impl IntoIterator<Item = (&'m K, &'m V)>,
    f: impl Fn(&V) -> Json,
) -> Json {
    // Both maps keep the integer ids in order, which is RAFCON's numeric key order.
    Json::Object(m.into_iter().map(|(k, v)| ((*k).into().to_string(), f(v))).collect())
}

fn opt_state(s: &Option<StateId>) -> Json {
    s.as_ref().map_or(Json::Null, |s| Json::Str(s.as_str().to_string()))
}

fn opt_num(n: Option<i64>) -> Json {
    n.map_or(Json::Null, Json::Int)
}

fn port_json(p: &DataPort, class: &str) -> Json {
    Json::sorted_object(vec![
        q(class),
        ("data_port_id".into(), Json::Int(p.id.0)),
        ("data_type".into(), Json::Object(vec![("__type__".into(), Json::Str(p.data_type.to_type_string()))])),
        ("default_value".into(), p.default_value.to_json()),
        ("name".into(), Json::Str(p.name.clone())),
    ])
}

/// The `core_data.json` RAFCON writes for `s` (children are not part of it).
pub(crate) fn encode_state(s: &State) -> Json {
    let outcomes = id_map(&s.outcomes, |o: &Outcome| {
        Json::sorted_object(vec![
            q(Q_OUTCOME),
            ("name".into(), Json::Str(o.name.clone())),
            ("outcome_id".into(), Json::Int(o.id.0)),
        ])
    });
    let mut e = vec![
        q(s.state_type().qualname()),
        ("name".into(), Json::Str(s.name.clone())),
        ("outcomes".into(), outcomes),
        ("state_id".into(), Json::Str(s.id.as_str().to_string())),
    ];
    if let StateKind::Library(l) = &s.kind {
        let values = |m: &IdMap<DataPortId, Value>| id_map(m, Value::to_json);
        let flags = |m: &IdMap<DataPortId, bool>| id_map(m, |b: &bool| Json::Bool(*b));
        e.extend([
            ("library_path".into(), Json::Str(l.library_path.clone())),
            ("library_name".into(), Json::Str(l.library_name.clone())),
            ("version".into(), l.version.as_ref().map_or(Json::Null, |v| Json::Str(v.clone()))),
            ("input_data_port_runtime_values".into(), values(&l.input_data_port_runtime_values)),
            ("use_runtime_value_input_data_ports".into(), flags(&l.use_runtime_value_input_data_ports)),
            ("output_data_port_runtime_values".into(), values(&l.output_data_port_runtime_values)),
            ("use_runtime_value_output_data_ports".into(), flags(&l.use_runtime_value_output_data_ports)),
        ]);
        return Json::sorted_object(e);
    }
    e.extend([
        ("description".into(), s.description.as_ref().map_or(Json::Null, |d| Json::Str(d.clone()))),
        ("income".into(), Json::Object(vec![q(Q_INCOME)])),
        ("input_data_ports".into(), id_map(&s.input_data_ports, |p| port_json(p, Q_INPUT))),
        ("output_data_ports".into(), id_map(&s.output_data_ports, |p| port_json(p, Q_OUTPUT))),
    ]);
    if let Some(c) = s.container() {
        e.extend([
            ("scoped_variables".into(), id_map(&c.scoped_variables, |p| port_json(p, Q_SCOPED))),
            (
                "transitions".into(),
                id_map(&c.transitions, |t: &Transition| {
                    Json::sorted_object(vec![
                        q(Q_TRANSITION),
                        ("from_outcome".into(), opt_num(t.from_outcome.map(|o| o.0))),
                        ("from_state".into(), opt_state(&t.from_state)),
                        ("to_outcome".into(), opt_num(t.to_outcome.map(|o| o.0))),
                        ("to_state".into(), opt_state(&t.to_state)),
                        ("transition_id".into(), Json::Int(t.id.0)),
                    ])
                }),
            ),
            (
                "data_flows".into(),
                id_map(&c.data_flows, |f: &DataFlow| {
                    Json::sorted_object(vec![
                        q(Q_DATA_FLOW),
                        ("data_flow_id".into(), Json::Int(f.id.0)),
                        ("from_key".into(), Json::Int(f.from_key.0)),
                        ("from_state".into(), Json::Str(f.from_state.as_str().to_string())),
                        ("to_key".into(), Json::Int(f.to_key.0)),
                        ("to_state".into(), Json::Str(f.to_state.as_str().to_string())),
                    ])
                }),
            ),
        ]);
    }
    Json::sorted_object(e)
}
